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
closing the gap as coming up with a countdown; a fifth screenshot. And with an
explanation history (`--history`), the second drive's explanations come in their short
form with what happened last time, and "always in full" brings the full form back; a
sixth screenshot.

usage: dashboard.py TSCX_BINARY SCREENSHOT.png
Needs only Python's standard library, chromium and chromium-driver (Debian packages).
"""
import base64, contextlib, json, os, shutil, socket, subprocess, sys, tempfile, time, urllib.request

CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update",
                 "--disable-sync"]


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
    recurring(tscx, f"{root}-recurring{ext}")
    for size in [(1280, 720), (1400, 900)]:
        for lang in ["en", "de"]:
            passenger(tscx, root, ext, size, lang)
    announced(tscx, f"{root}-passenger-abort{ext}")
    road_labels(tscx)
    library_views(tscx, root, ext)


def session_for(demo_port, driver_port, profile, view="engineer", size=(1440, 1000)):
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
                               "args": CHROMIUM_ARGS + [f"--window-size={size[0]},{size[1]}",
                                                        f"--user-data-dir={profile}"]},
        "goog:loggingPrefs": {"browser": "ALL"},
    }}}
    session = call(base, "POST", "/session", caps)["value"]["sessionId"]
    if size != (1440, 1000):
        # The viewport, not the window: the page must fit the screen it is shown on.
        call(base, "POST", f"/session/{session}/window/rect", {"width": size[0], "height": size[1]})
    call(base, "POST", f"/session/{session}/url", {"url": f"http://127.0.0.1:{demo_port}/?view={view}"})
    return base, session


class Page:
    """A demo served on a free port and opened in headless Chromium over WebDriver."""

    def __init__(self, base, session):
        self.base, self.s = base, f"/session/{session}"

    def run(self, script):
        return call(self.base, "POST", self.s + "/execute/sync", {"script": script, "args": []})["value"]

    def wait(self, script, done, seconds, pause=0.1):
        """Run `script` until `done(value)` holds or `seconds` pass; the last value."""
        deadline = time.time() + seconds
        seen = None
        while time.time() < deadline:
            seen = self.run(script)
            if done(seen):
                break
            time.sleep(pause)
        return seen

    def screenshot(self, shot):
        png = base64.b64decode(call(self.base, "GET", self.s + "/screenshot")["value"])
        os.makedirs(os.path.dirname(os.path.abspath(shot)), exist_ok=True)
        with open(shot, "wb") as f:
            f.write(png)
        return len(png)

    def console(self):
        """The browser's console messages; fails on an error among them."""
        logs = call(self.base, "POST", self.s + "/se/log", {"type": "browser"})["value"]
        errors = [l for l in logs if l.get("level") == "SEVERE"]
        assert not errors, f"console errors: {errors}"
        return logs


@contextlib.contextmanager
def page(tscx, args, first, view="engineer", size=(1440, 1000)):
    """`tscx demo ARGS --port P` and a browser on its page; `first` must be in the demo's
    first line of output (`{port}` is replaced by the port)."""
    demo_port, driver_port = free_port(), free_port()
    profile = tempfile.mkdtemp(prefix="tscx-chromium-")
    demo = subprocess.Popen([tscx, "demo", "--port", str(demo_port)] + args,
                            stdout=subprocess.PIPE, text=True)
    driver = subprocess.Popen(["chromedriver", f"--port={driver_port}"],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    session = None
    base = f"http://127.0.0.1:{driver_port}"
    try:
        line = demo.stdout.readline()
        assert first.replace("{port}", str(demo_port)) in line, line
        base, session = session_for(demo_port, driver_port, profile, view, size)
        yield Page(base, session)
    finally:
        if session:
            try:
                call(base, "DELETE", f"/session/{session}")
            except OSError:
                pass
        driver.kill()
        demo.kill()
        shutil.rmtree(profile, ignore_errors=True)


def replayed(tscx, shot):
    with page(tscx, ["--speed", "4", "--input", "tests/fixtures/maps/sumo-overtake-curved-2.csv",
                     "--map", "tests/fixtures/maps/sumo-curved.toml"], "replaying") as p:
        probe = ("const st = window.tscx.state; const f = st.frame;"
                 "return [f ? f.t : null, !!(f && f.map && f.map.lines.length >= 3),"
                 " !document.getElementById('scrub').hidden, st.bands.length];")
        seen = p.wait(probe, lambda v: v[0] is not None and v[0] > 16 and v[3] >= 3, 60, 0.2)
        assert seen and seen[1], f"the map's lanes are not drawn: {seen}"
        assert seen[2], "the scrubber is not shown for a recording"
        assert seen[3] >= 3, f"three explanations by 16 s: {seen}"
        # Back to 5 s with the scrubber: the replay starts over there, and the timeline
        # holds only what was shown by then (approaching).
        p.run("const r = document.getElementById('scrub'); r.value = '5';"
              "r.dispatchEvent(new Event('change'));")
        seen = p.wait(probe, lambda v: v[0] is not None and v[0] < 8, 30)
        assert seen[0] is not None and 5 <= seen[0] < 8, f"no jump back to 5 s: {seen}"
        assert seen[3] == 1, f"the timeline was not rebuilt up to 5 s: {seen}"
        p.run("window.tscx.pause();")
        n = p.screenshot(shot)
        p.console()
        print(f"dashboard replay: the curved map's lanes drawn, the scrubber jumped back to "
              f"{seen[0]:.2f} s; screenshot {shot} ({n} bytes); no console errors")


def three_lanes(tscx, shot):
    with page(tscx, ["--speed", "4", "--spec", "builtin:rescue-lane", "--scenario", "rescue-lane"],
              "http://127.0.0.1:{port}/") as p:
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
        seen = p.wait(probe, lambda v: v and v[2] == "rescue_lane_middle" and v[3] is not None and v[3] < 20, 60)
        assert seen and seen[2] == "rescue_lane_middle", f"the rescue lane is never explained: {seen}"
        assert seen[1] == [-3.5, 0, 3.5, 7], f"not the three-lane road's lines: {seen}"
        assert seen[3] is not None and seen[3] < 20 and seen[4] is True, f"no ambulance with its siren near: {seen}"
        n = p.screenshot(shot)
        p.console()
        print(f"dashboard, three lanes: four lane lines, rescue_lane_middle shown with the "
              f"ambulance {seen[3]:.1f} m behind; screenshot {shot} ({n} bytes); no console errors")


def at_sea(tscx, shot):
    with page(tscx, ["--speed", "20", "--spec", "builtin:colreg", "--scenario", "colreg-head-on"],
              "http://127.0.0.1:{port}/") as p:
        probe = ("const st = window.tscx.state, f = st.frame;"
                 "if (!f || !st.spec) return null;"
                 "const t = f.objects.find((o) => o.id === 'tanker');"
                 "const seen = [f.t, st.spec.sea, document.getElementById('now').dataset.explanation,"
                 " t ? t.course : null, t ? t.x : null];"
                 "if (seen[2] === 'head_on') window.tscx.pause();"
                 "return seen;")
        seen = p.wait(probe, lambda v: v and v[2] == "head_on", 60)
        assert seen and seen[2] == "head_on", f"the head-on meeting is never explained: {seen}"
        assert seen[1] is True, f"the page does not know it is at sea: {seen}"
        assert seen[3] is not None and abs(seen[3] - 3.14159) < 0.11, f"not a reciprocal course: {seen}"
        assert seen[4] is not None and 1500 < seen[4] <= 3000, f"the tanker is not ahead within range: {seen}"
        n = p.screenshot(shot)
        p.console()
        print(f"dashboard, at sea: head_on shown with the tanker {seen[4]:.0f} m ahead on a "
              f"reciprocal course; screenshot {shot} ({n} bytes); no console errors")


def hedged(tscx, shot):
    with page(tscx, ["--speed", "2", "--error", "pos=0.6", "--look-ahead", "5"],
              "http://127.0.0.1:{port}/") as p:
        # First, what is coming up: closing the gap, with a countdown.
        coming = ("const c = document.getElementById('coming');"
                  "return [c.hidden, c.textContent];")
        seen = p.wait(coming, lambda v: v and not v[0] and "Coming up in" in v[1], 40)
        assert seen and not seen[0] and "Coming up in" in seen[1] and "Closing Gap" in seen[1], f"no countdown: {seen}"
        print(f"dashboard, look-ahead: {seen[1]!r}")
        probe = ("const n = document.getElementById('now'), f = window.tscx.state.frame;"
                 "const seen = [f ? f.t : null, n.classList.contains('possible'),"
                 " document.getElementById('title').textContent, n.dataset.explanation];"
                 "if (seen[1]) window.tscx.pause();"
                 "return seen;")
        seen = p.wait(probe, lambda v: v and v[1], 60, 0.05)
        assert seen and seen[1], f"no hedged explanation shown: {seen}"
        assert seen[2].startswith("Probably: "), f"not in hedged words: {seen}"
        assert seen[3] in ("approaching", "closing_gap"), f"not a possible context: {seen}"
        n = p.screenshot(shot)
        p.console()
        print(f"dashboard, error model: \"{seen[2]}\" at {seen[0]:.2f} s in the hedged style; "
              f"screenshot {shot} ({n} bytes); no console errors")


def recurring(tscx, shot):
    history = os.path.join(tempfile.mkdtemp(prefix="tscx-history-"), "h.sqlite")
    with page(tscx, ["--speed", "20", "--history", history],
              "http://127.0.0.1:{port}/") as p:
        probe = ("const n = document.getElementById('now'), r = document.getElementById('recurrence');"
                 "const seen = [n.dataset.explanation, n.dataset.form, r.hidden, r.textContent,"
                 " document.getElementById('expectable').offsetHeight];"
                 "if (seen[0] === 'closing_gap' && seen[1] === 'short') window.tscx.pause();"
                 "return seen;")
        # The first drive (in full) is over before the browser has connected at this
        # speed; the recorder's tests check its form.
        seen = p.wait(probe, lambda v: v and v[0] == "closing_gap" and v[1] == "short", 60, 0.05)
        assert seen and seen[1] == "short", f"no short form on the second drive: {seen}"
        assert not seen[2] and "came up once before" in seen[3], f"no recurrence: {seen}"
        pictures = "return document.querySelectorAll('#now .picture.chart svg').length > 0 && getComputedStyle(document.querySelector('#now .picture.chart')).display;"
        assert p.run(pictures) == "none", "the short form still shows the pictures"
        n = p.screenshot(shot)
        p.run("document.getElementById('full').click();")
        assert p.run("return document.getElementById('now').dataset.form;") == "full", "always in full"
        assert p.run(pictures) not in ("none", False), "always in full shows no pictures"
        p.console()
        print(f"dashboard, history: \"{seen[3]}\" in the short form; screenshot {shot} ({n} bytes); "
              "always in full brings the pictures back; no console errors")


# What the passenger view reports of itself on each sample: its state, explanation,
# drive time, the boxes of its three parts, the viewport, and its text.
PASSENGER = ("const r = document.getElementById('passenger'), st = window.tscx.state;"
             "const box = (id) => { const b = document.getElementById(id).getBoundingClientRect();"
             " return [b.left, b.top, b.right, b.bottom]; };"
             "return [r.dataset.state, r.dataset.explanation, st.now,"
             " [box('p-situation'), box('p-will'), box('p-wont')], [innerWidth, innerHeight],"
             " r.innerText, document.getElementById('p-sentence').textContent,"
             " !document.getElementById('p-alert').hidden, st.frame ? st.frame.t : null];")

# Text boxes that overlap: the road view's labels (their boxes, as the page placed them)
# and the text of every picture on the page, picture by picture.
OVERLAPS = ("const hit = (a, b) => a.x < b.x + b.w - 0.5 && b.x < a.x + a.w - 0.5 && a.y < b.y + b.h - 0.5 && b.y < a.y + a.h - 0.5;"
            "const pairs = (boxes) => { const out = []; for (let i = 0; i < boxes.length; i++)"
            " for (let j = i + 1; j < boxes.length; j++) if (hit(boxes[i], boxes[j])) out.push([boxes[i].text, boxes[j].text]); return out; };"
            "const road = pairs(window.tscx.labels || []);"
            "const pics = [];"
            "for (const svg of document.querySelectorAll(SCOPE + ' svg')) {"
            " if (!svg.getBoundingClientRect().width) continue;"
            " const boxes = [...svg.querySelectorAll('text')].filter((t) => t.textContent.trim()).map((t) => {"
            "  const b = t.getBBox(); return { x: b.x, y: b.y, w: b.width, h: b.height, text: t.textContent }; });"
            " pics.push(...pairs(boxes)); }"
            "return [road, pics];")


def overlaps(p, scope):
    return p.run(OVERLAPS.replace("SCOPE", repr(scope)))


# Words a passenger must not see: the spec's role and object ids, line anchors, context
# names, identifiers, ⊥.
FORBIDDEN = ["ego", "yR", "yM", "yL", "S1", "S2", "C3", "C4", "⊥", "safe_dist", "lca_range"]


def passenger_text_ok(text, forbidden=FORBIDDEN):
    """The words of `forbidden`, ⊥, and identifiers (with `_`) the text holds."""
    words = set(text.replace("\n", " ").replace(".", " ").replace(",", " ").split())
    bad = [w for w in forbidden if w in words] + (["⊥"] if "⊥" in text else [])
    ids = [w for w in words if "_" in w]
    return bad + ids


def blank_or_outside(sample, parts_shown):
    """Whether a sample of PASSENGER is blank after the drive began, and the boxes of its
    parts that leave the viewport while it is in one of the states `parts_shown`."""
    state, _, _, boxes, (vw, vh), _, sentence, _, ft = sample
    blank = ft is not None and (state == "waiting" or not sentence.strip())
    outside = [b for b in boxes if state in parts_shown
               and (b[0] < 0 or b[1] < 0 or b[2] > vw + 0.5 or b[3] > vh + 0.5)]
    return blank, outside


def passenger(tscx, root, ext, size, lang):
    """The passenger's view of the nominal drive at one screen size and language: every
    part above the fold, never blank, no ids; a screenshot of every phase."""
    w, h = size
    with page(tscx, ["--speed", "2", "--lang", lang], "http://127.0.0.1:{port}/",
              view="passenger", size=size) as p:
        shots, phases, blank, outside, leaks, crowded = [], [], [], [], [], []
        deadline = time.time() + 40
        last = None
        while time.time() < deadline:
            v = p.run(PASSENGER)
            state, name, now, boxes, (vw, vh), text, sentence, _, ft = v
            if ft is not None and ft > 29:
                break
            is_blank, out = blank_or_outside(v, ("explaining", "in-progress"))
            if is_blank:
                blank.append((now, state))
            outside.extend((now, name, b, (vw, vh)) for b in out)
            bad = passenger_text_ok(text)
            if bad:
                leaks.append((now, bad))
            _, pics = overlaps(p, "#passenger")
            if pics:
                crowded.append((now, name, pics[:3]))
            key = (state, name)
            if key != last and state != "waiting":
                last = key
                phases.append(key)
                time.sleep(0.4)  # let the pictures settle for the screenshot
                shot = f"{root}-passenger-{w}x{h}-{lang}-{len(phases):02}-{state}-{name or 'none'}{ext}"
                p.screenshot(shot)
                shots.append(shot)
                if (w, lang) == (1280, "en"):
                    # The engineer's view of the same moment, one click away.
                    p.run("document.getElementById('view').click();")
                    time.sleep(0.2)
                    eng = f"{root}-engineer-{w}x{h}-{len(phases):02}-{state}-{name or 'none'}{ext}"
                    p.screenshot(eng)
                    shots.append(eng)
                    assert p.run("return document.body.classList.contains('view-engineer');")
                    p.run("document.getElementById('view').click();")
            time.sleep(0.1)
        p.console()
        names = [n for s, n in phases if s == "explaining"]
        assert names == ["approaching", "closing_gap", "lane_change", "overtaking"], phases
        assert ("driving-on", "") in phases or ("in-progress", "overtaking") in phases, phases
        assert not blank, f"blank between contexts at {blank[:3]}"
        assert not outside, f"parts below the fold at {w}x{h}: {outside[:3]}"
        assert not leaks, f"ids in the passenger's text: {leaks[:3]}"
        assert not crowded, f"text labels overlap in the passenger's pictures: {crowded[:3]}"
        print(f"dashboard, passenger view {w}x{h} ({lang}): {' → '.join(f'{s} {n}' for s, n in phases)}; "
              f"situation, will and will not inside the viewport, never blank, no ids; "
              f"{len(shots)} screenshots ({os.path.basename(shots[0])} …)")


def announced(tscx, shot):
    """The abort scenario: the unexpectable outcome is announced at once, in red, in words."""
    with page(tscx, ["--speed", "1", "--scenario", "abort"], "http://127.0.0.1:{port}/",
              view="passenger", size=(1280, 720)) as p:
        probe = ("const st = window.tscx.state;"
                 "const u = st.outcomes.find((o) => o.kind === 'unexpectable');"
                 "return [u ? u.t : null, st.now, !document.getElementById('p-alert').hidden,"
                 " document.getElementById('p-alert').textContent];")
        seen = p.wait(probe, lambda v: v[0] is not None, 60, 0.05)
        assert seen[0] is not None, f"no unexpectable outcome in the abort scenario: {seen}"
        assert seen[2], f"the outcome at {seen[0]:.2f} s is not announced (page at {seen[1]:.2f} s): {seen}"
        assert seen[1] - seen[0] <= 0.5, f"announced {seen[1] - seen[0]:.2f} s after the outcome"
        assert seen[3].startswith("Unexpected: our car did not"), seen[3]
        # The spec's phrase for the manoeuvre it did (examples/overtaking.tsc).
        assert "It chose to abort the lane change" in seen[3], seen[3]
        p.run("window.tscx.pause();")
        n = p.screenshot(shot)
        p.console()
        print(f"dashboard, abort: unexpectable outcome at {seen[0]:.2f} s announced by {seen[1]:.2f} s: "
              f"\"{seen[3]}\"; screenshot {shot} ({n} bytes)")


# The library's models, each on one of its scenarios: (spec, scenario, ids of the spec).
LIBRARY = [
    ("builtin:cut-in", "cut-in", ["ego"]),
    ("builtin:rural-overtaking", "rural-pull-out", ["ego", "oncoming_car"]),
    ("builtin:crossing", "crossing-drive", ["ego", "walker", "x0", "x1"]),
    ("builtin:merge", "merge-let-in", ["ego"]),
    ("builtin:rescue-lane", "rescue-lane", ["ego", "ev", "yC"]),
    ("builtin:colreg", "colreg-head-on", ["ego"]),
]


def library_views(tscx, root, ext):
    """Every model of the library on a 1280×720 screen, in the passenger's view: each
    explanation shown inside the viewport, never blank, no ids; a screenshot of each."""
    for spec, scenario, ids in LIBRARY:
        with page(tscx, ["--speed", "8", "--spec", spec, "--scenario", scenario], "http://127.0.0.1:{port}/",
                  view="passenger", size=(1280, 720)) as p:
            seen, blank, outside, leaks = [], [], [], []
            deadline = time.time() + 25
            while time.time() < deadline:
                v = p.run(PASSENGER)
                state, name, now, _, _, text, _, _, _ = v
                is_blank, out = blank_or_outside(v, ("explaining",))
                if is_blank:
                    blank.append((now, state))
                outside.extend((now, name, b) for b in out)
                if state == "explaining":
                    if name not in seen:
                        seen.append(name)
                        time.sleep(0.3)
                        p.screenshot(f"{root}-passenger-{scenario}-{name}{ext}")
                bad = passenger_text_ok(text, ids)
                if bad:
                    leaks.append((now, bad))
                if seen and state == "driving-on":
                    break
                time.sleep(0.1)
            p.console()
            assert seen, f"{spec} on {scenario}: no explanation shown"
            assert not blank, f"{spec}: blank at {blank[:3]}"
            assert not outside, f"{spec}: below the fold: {outside[:3]}"
            assert not leaks, f"{spec}: ids in the passenger's text: {leaks[:3]}"
            print(f"dashboard, passenger view of {spec} ({scenario}) at 1280x720: {', '.join(seen)} shown "
                  f"inside the viewport, never blank, no ids")


def road_labels(tscx):
    """Over the whole nominal drive, the road view's labels (speeds, the distance) never
    overlap and never leave the canvas."""
    with page(tscx, ["--speed", "4"], "http://127.0.0.1:{port}/") as p:
        probe = ("const c = document.getElementById('road'), st = window.tscx.state;"
                 "return [st.frame ? st.frame.t : null, c.width, (window.tscx.labels || []).map((l) => [l.x, l.w, l.text])];")
        crowded, outside, samples = [], [], 0
        deadline = time.time() + 30
        while time.time() < deadline:
            t, width, labels = p.run(probe)
            if t is not None and t > 29:
                break
            road, _ = overlaps(p, "#road-none")
            samples += 1
            if road:
                crowded.append((t, road))
            for x, w, text in labels:
                if x < 0 or x + w > width:
                    outside.append((t, text))
            time.sleep(0.1)
        p.console()
        assert samples > 20, samples
        assert not crowded, f"road labels overlap: {crowded[:3]}"
        assert not outside, f"road labels leave the canvas: {outside[:3]}"
        print(f"dashboard, road view: {samples} samples over the drive, no two labels overlap, none leaves the canvas")


def simulated(tscx, shot):
    with page(tscx, ["--speed", "10"], "http://127.0.0.1:{port}/") as p:
        # When closing_gap shows in green, freeze the view (the presenter's pause) so that
        # the screenshot shows it, at ten times real speed.
        probe = ("const n = document.getElementById('now');"
                 "const e = document.getElementById('expectable');"
                 "const seen = [n.dataset.explanation, getComputedStyle(e).borderTopColor,"
                 " document.getElementById('expectable-list').children.length];"
                 "if (seen[0] === 'closing_gap' && seen[1] === 'rgb(46, 139, 61)') window.tscx.pause();"
                 "return seen;")
        # The frame colour fades in over 0.3 s.
        seen = p.wait(probe, lambda v: v[0] == "closing_gap" and v[1] == "rgb(46, 139, 61)", 90)
        assert seen and seen[0] == "closing_gap", f"closing_gap never shown: {seen}"
        assert seen[1] == "rgb(46, 139, 61)", f"its expectable manoeuvre is not in a green frame: {seen}"
        assert seen[2] == 1, seen
        n = p.screenshot(shot)
        logs = p.console()
        print(f"dashboard end-to-end: closing_gap shown in its green frame; screenshot {shot} "
              f"({n} bytes); {len(logs)} console messages, no errors")


if __name__ == "__main__":
    main()
