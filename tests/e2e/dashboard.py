#!/usr/bin/env python3
"""End-to-end test of the dashboard in headless Chromium, over WebDriver (chromedriver).

Starts `tscx demo --speed 10`, opens the page, waits until the closing_gap explanation is
shown with its expectable manoeuvre in a green frame (one expectable manoeuvre, as in the
paper), saves a screenshot, and fails on any error in the browser console.

Then replays the SUMO overtaking on its curved OpenDRIVE map (`demo --input … --map …`):
the page must draw the map's lanes, and the scrubber must jump back in the recording
(the timeline rebuilt up to the time chosen); a second screenshot is saved beside the
first.

Last, a model of the explanation library on the simulator's three-lane road
(`--spec builtin:rescue-lane --scenario rescue-lane`): the page must draw the road's four
lane lines, show the rescue-lane explanation while the ambulance comes up, and draw it
with its siren; a third screenshot. And the COLREG model at sea
(`--spec builtin:colreg --scenario colreg-head-on`): the page must draw the plot round
the own ship and show the head-on explanation; a fourth screenshot. Last, the nominal
drive under an error model (`--error pos=0.6`): between approaching and closing the gap
the page must say "Probably: …" in its hedged style, and with `--look-ahead 5` show
closing the gap as coming up with a countdown; a fifth screenshot.

usage: dashboard.py TSCX_BINARY SCREENSHOT.png
Needs only Python's standard library, chromium and chromium-driver (Debian packages).
"""
import base64, json, os, shutil, socket, subprocess, sys, tempfile, time, urllib.request

CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update",
                 "--disable-sync", "--window-size=1440,1000"]


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def call(base, method, path, body=None):
    data = None if body is None else json.dumps(body).encode()
    req = urllib.request.Request(base + path, data=data, method=method,
                                 headers={"Content-Type": "application/json"})
    with urllib.request.urlopen(req, timeout=60) as r:
        return json.loads(r.read().decode() or "null")


def main():
    tscx, shot = sys.argv[1], sys.argv[2]
    simulated(tscx, shot)
    root, ext = os.path.splitext(shot)
    replayed(tscx, f"{root}-replay{ext}")
    three_lanes(tscx, f"{root}-rescue-lane{ext}")
    at_sea(tscx, f"{root}-colreg{ext}")
    hedged(tscx, f"{root}-possible{ext}")


def session_for(demo_port, driver_port, profile):
    base = f"http://127.0.0.1:{driver_port}"
    for _ in range(100):
        try:
            call(base, "GET", "/status")
            break
        except OSError:
            time.sleep(0.1)
    caps = {"capabilities": {"alwaysMatch": {
        "browserName": "chrome",
        "goog:chromeOptions": {"binary": shutil.which("chromium") or "/usr/bin/chromium",
                               "args": CHROMIUM_ARGS + [f"--user-data-dir={profile}"]},
        "goog:loggingPrefs": {"browser": "ALL"},
    }}}
    session = call(base, "POST", "/session", caps)["value"]["sessionId"]
    call(base, "POST", f"/session/{session}/url", {"url": f"http://127.0.0.1:{demo_port}/"})
    return base, session


def replayed(tscx, shot):
    demo_port, driver_port = free_port(), free_port()
    profile = tempfile.mkdtemp(prefix="tscx-chromium-")
    demo = subprocess.Popen([tscx, "demo", "--port", str(demo_port), "--speed", "4",
                             "--input", "tests/fixtures/maps/sumo-overtake-curved-2.csv",
                             "--map", "tests/fixtures/maps/sumo-curved.toml"],
                            stdout=subprocess.PIPE, text=True)
    driver = subprocess.Popen(["chromedriver", f"--port={driver_port}"],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    session = None
    try:
        first = demo.stdout.readline()
        assert "replaying" in first, first
        base, session = session_for(demo_port, driver_port, profile)
        s = f"/session/{session}"
        probe = ("const st = window.tscx.state; const f = st.frame;"
                 "return [f ? f.t : null, !!(f && f.map && f.map.lines.length >= 3),"
                 " !document.getElementById('scrub').hidden, st.bands.length];")
        run = lambda script: call(base, "POST", s + "/execute/sync", {"script": script, "args": []})["value"]
        deadline = time.time() + 60
        seen = None
        while time.time() < deadline:
            seen = run(probe)
            if seen[0] is not None and seen[0] > 16 and seen[3] >= 3:
                break
            time.sleep(0.2)
        assert seen and seen[1], f"the map's lanes are not drawn: {seen}"
        assert seen[2], "the scrubber is not shown for a recording"
        assert seen[3] >= 3, f"three explanations by 16 s: {seen}"
        # Back to 5 s with the scrubber: the replay starts over there, and the timeline
        # holds only what was shown by then (approaching).
        run("const r = document.getElementById('scrub'); r.value = '5';"
            "r.dispatchEvent(new Event('change'));")
        deadline = time.time() + 30
        while time.time() < deadline:
            seen = run(probe)
            if seen[0] is not None and seen[0] < 8:
                break
            time.sleep(0.1)
        assert seen[0] is not None and 5 <= seen[0] < 8, f"no jump back to 5 s: {seen}"
        assert seen[3] == 1, f"the timeline was not rebuilt up to 5 s: {seen}"
        run("window.tscx.pause();")
        png = base64.b64decode(call(base, "GET", s + "/screenshot")["value"])
        with open(shot, "wb") as f:
            f.write(png)
        logs = call(base, "POST", s + "/se/log", {"type": "browser"})["value"]
        errors = [l for l in logs if l.get("level") == "SEVERE"]
        assert not errors, f"console errors: {errors}"
        print(f"dashboard replay: the curved map's lanes drawn, the scrubber jumped back to "
              f"{seen[0]:.2f} s; screenshot {shot} ({len(png)} bytes); no console errors")
    finally:
        if session:
            try:
                call(f"http://127.0.0.1:{driver_port}", "DELETE", f"/session/{session}")
            except OSError:
                pass
        driver.kill()
        demo.kill()
        shutil.rmtree(profile, ignore_errors=True)


def three_lanes(tscx, shot):
    demo_port, driver_port = free_port(), free_port()
    profile = tempfile.mkdtemp(prefix="tscx-chromium-")
    demo = subprocess.Popen([tscx, "demo", "--speed", "4", "--port", str(demo_port),
                             "--spec", "builtin:rescue-lane", "--scenario", "rescue-lane"],
                            stdout=subprocess.PIPE, text=True)
    driver = subprocess.Popen(["chromedriver", f"--port={driver_port}"],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    session = None
    base = f"http://127.0.0.1:{driver_port}"
    try:
        first = demo.stdout.readline()
        assert f"http://127.0.0.1:{demo_port}/" in first, first
        base, session = session_for(demo_port, driver_port, profile)
        s = f"/session/{session}"
        # Once the ambulance is close behind ego (within the 25 m the view shows behind
        # it), with the explanation shown, pause and look.
        probe = ("const st = window.tscx.state, f = st.frame;"
                 "if (!f) return null;"
                 "const ego = f.objects.find((o) => o.id === 'ego'),"
                 " amb = f.objects.find((o) => o.id === 'ambulance');"
                 "const seen = [f.t, window.tscx.roadLines(f), document.getElementById('now').dataset.explanation,"
                 " amb ? ego.x - amb.x : null, amb ? amb.siren : null];"
                 "if (seen[2] === 'rescue_lane_middle' && seen[3] !== null && seen[3] < 20) window.tscx.pause();"
                 "return seen;")
        deadline = time.time() + 60
        seen = None
        while time.time() < deadline:
            seen = call(base, "POST", s + "/execute/sync", {"script": probe, "args": []})["value"]
            if seen and seen[2] == "rescue_lane_middle" and seen[3] is not None and seen[3] < 20:
                break
            time.sleep(0.1)
        assert seen and seen[2] == "rescue_lane_middle", f"the rescue lane is never explained: {seen}"
        assert seen[1] == [-3.5, 0, 3.5, 7], f"not the three-lane road's lines: {seen}"
        assert seen[3] is not None and seen[3] < 20 and seen[4] is True, f"no ambulance with its siren near: {seen}"
        png = base64.b64decode(call(base, "GET", s + "/screenshot")["value"])
        with open(shot, "wb") as f:
            f.write(png)
        logs = call(base, "POST", s + "/se/log", {"type": "browser"})["value"]
        errors = [l for l in logs if l.get("level") == "SEVERE"]
        assert not errors, f"console errors: {errors}"
        print(f"dashboard, three lanes: four lane lines, rescue_lane_middle shown with the "
              f"ambulance {seen[3]:.1f} m behind; screenshot {shot} ({len(png)} bytes); no console errors")
    finally:
        if session:
            try:
                call(base, "DELETE", f"/session/{session}")
            except OSError:
                pass
        driver.kill()
        demo.kill()
        shutil.rmtree(profile, ignore_errors=True)


def at_sea(tscx, shot):
    demo_port, driver_port = free_port(), free_port()
    profile = tempfile.mkdtemp(prefix="tscx-chromium-")
    demo = subprocess.Popen([tscx, "demo", "--speed", "20", "--port", str(demo_port),
                             "--spec", "builtin:colreg", "--scenario", "colreg-head-on"],
                            stdout=subprocess.PIPE, text=True)
    driver = subprocess.Popen(["chromedriver", f"--port={driver_port}"],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    session = None
    base = f"http://127.0.0.1:{driver_port}"
    try:
        first = demo.stdout.readline()
        assert f"http://127.0.0.1:{demo_port}/" in first, first
        base, session = session_for(demo_port, driver_port, profile)
        s = f"/session/{session}"
        probe = ("const st = window.tscx.state, f = st.frame;"
                 "if (!f || !st.spec) return null;"
                 "const t = f.objects.find((o) => o.id === 'tanker');"
                 "const seen = [f.t, st.spec.sea, document.getElementById('now').dataset.explanation,"
                 " t ? t.course : null, t ? t.x : null];"
                 "if (seen[2] === 'head_on') window.tscx.pause();"
                 "return seen;")
        deadline = time.time() + 60
        seen = None
        while time.time() < deadline:
            seen = call(base, "POST", s + "/execute/sync", {"script": probe, "args": []})["value"]
            if seen and seen[2] == "head_on":
                break
            time.sleep(0.1)
        assert seen and seen[2] == "head_on", f"the head-on meeting is never explained: {seen}"
        assert seen[1] is True, f"the page does not know it is at sea: {seen}"
        assert seen[3] is not None and abs(seen[3] - 3.14159) < 0.11, f"not a reciprocal course: {seen}"
        assert seen[4] is not None and 1500 < seen[4] <= 3000, f"the tanker is not ahead within range: {seen}"
        png = base64.b64decode(call(base, "GET", s + "/screenshot")["value"])
        with open(shot, "wb") as f:
            f.write(png)
        logs = call(base, "POST", s + "/se/log", {"type": "browser"})["value"]
        errors = [l for l in logs if l.get("level") == "SEVERE"]
        assert not errors, f"console errors: {errors}"
        print(f"dashboard, at sea: head_on shown with the tanker {seen[4]:.0f} m ahead on a "
              f"reciprocal course; screenshot {shot} ({len(png)} bytes); no console errors")
    finally:
        if session:
            try:
                call(base, "DELETE", f"/session/{session}")
            except OSError:
                pass
        driver.kill()
        demo.kill()
        shutil.rmtree(profile, ignore_errors=True)


def hedged(tscx, shot):
    demo_port, driver_port = free_port(), free_port()
    profile = tempfile.mkdtemp(prefix="tscx-chromium-")
    demo = subprocess.Popen([tscx, "demo", "--speed", "2", "--port", str(demo_port),
                             "--error", "pos=0.6", "--look-ahead", "5"], stdout=subprocess.PIPE, text=True)
    driver = subprocess.Popen(["chromedriver", f"--port={driver_port}"],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    session = None
    base = f"http://127.0.0.1:{driver_port}"
    try:
        first = demo.stdout.readline()
        assert f"http://127.0.0.1:{demo_port}/" in first, first
        base, session = session_for(demo_port, driver_port, profile)
        s = f"/session/{session}"
        # First, what is coming up: closing the gap, with a countdown.
        coming = ("const c = document.getElementById('coming');"
                  "return [c.hidden, c.textContent];")
        deadline = time.time() + 40
        seen = None
        while time.time() < deadline:
            seen = call(base, "POST", s + "/execute/sync", {"script": coming, "args": []})["value"]
            if seen and not seen[0] and "Coming up in" in seen[1]:
                break
            time.sleep(0.1)
        assert seen and not seen[0] and "Coming up in" in seen[1] and "Closing Gap" in seen[1], f"no countdown: {seen}"
        print(f"dashboard, look-ahead: {seen[1]!r}")
        probe = ("const n = document.getElementById('now'), f = window.tscx.state.frame;"
                 "const seen = [f ? f.t : null, n.classList.contains('possible'),"
                 " document.getElementById('title').textContent, n.dataset.explanation];"
                 "if (seen[1]) window.tscx.pause();"
                 "return seen;")
        deadline = time.time() + 60
        seen = None
        while time.time() < deadline:
            seen = call(base, "POST", s + "/execute/sync", {"script": probe, "args": []})["value"]
            if seen and seen[1]:
                break
            time.sleep(0.05)
        assert seen and seen[1], f"no hedged explanation shown: {seen}"
        assert seen[2].startswith("Probably: "), f"not in hedged words: {seen}"
        assert seen[3] in ("approaching", "closing_gap"), f"not a possible context: {seen}"
        png = base64.b64decode(call(base, "GET", s + "/screenshot")["value"])
        with open(shot, "wb") as f:
            f.write(png)
        logs = call(base, "POST", s + "/se/log", {"type": "browser"})["value"]
        errors = [l for l in logs if l.get("level") == "SEVERE"]
        assert not errors, f"console errors: {errors}"
        print(f"dashboard, error model: \"{seen[2]}\" at {seen[0]:.2f} s in the hedged style; "
              f"screenshot {shot} ({len(png)} bytes); no console errors")
    finally:
        if session:
            try:
                call(base, "DELETE", f"/session/{session}")
            except OSError:
                pass
        driver.kill()
        demo.kill()
        shutil.rmtree(profile, ignore_errors=True)


def simulated(tscx, shot):
    demo_port, driver_port = free_port(), free_port()
    profile = tempfile.mkdtemp(prefix="tscx-chromium-")
    demo = subprocess.Popen([tscx, "demo", "--speed", "10", "--port", str(demo_port)],
                            stdout=subprocess.PIPE, text=True)
    driver = subprocess.Popen(["chromedriver", f"--port={driver_port}"],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    session = None
    base = f"http://127.0.0.1:{driver_port}"
    try:
        first = demo.stdout.readline()
        assert f"http://127.0.0.1:{demo_port}/" in first, first
        base, session = session_for(demo_port, driver_port, profile)
        s = f"/session/{session}"
        # When closing_gap shows in green, freeze the view (the presenter's pause) so that
        # the screenshot shows it, at ten times real speed.
        probe = ("const n = document.getElementById('now');"
                 "const e = document.getElementById('expectable');"
                 "const seen = [n.dataset.explanation, getComputedStyle(e).borderTopColor,"
                 " document.getElementById('expectable-list').children.length];"
                 "if (seen[0] === 'closing_gap' && seen[1] === 'rgb(46, 139, 61)') window.tscx.pause();"
                 "return seen;")
        deadline = time.time() + 90
        seen = None
        while time.time() < deadline:
            seen = call(base, "POST", s + "/execute/sync", {"script": probe, "args": []})["value"]
            # The frame colour fades in over 0.3 s.
            if seen[0] == "closing_gap" and seen[1] == "rgb(46, 139, 61)":
                break
            time.sleep(0.1)
        assert seen and seen[0] == "closing_gap", f"closing_gap never shown: {seen}"
        assert seen[1] == "rgb(46, 139, 61)", f"its expectable manoeuvre is not in a green frame: {seen}"
        assert seen[2] == 1, seen
        png = base64.b64decode(call(base, "GET", s + "/screenshot")["value"])
        os.makedirs(os.path.dirname(os.path.abspath(shot)), exist_ok=True)
        with open(shot, "wb") as f:
            f.write(png)
        logs = call(base, "POST", s + "/se/log", {"type": "browser"})["value"]
        errors = [l for l in logs if l.get("level") == "SEVERE"]
        assert not errors, f"console errors: {errors}"
        print(f"dashboard end-to-end: closing_gap shown in its green frame; screenshot {shot} "
              f"({len(png)} bytes); {len(logs)} console messages, no errors")
    finally:
        if session:
            try:
                call(base, "DELETE", f"/session/{session}")
            except OSError:
                pass
        driver.kill()
        demo.kill()
        shutil.rmtree(profile, ignore_errors=True)


if __name__ == "__main__":
    main()
