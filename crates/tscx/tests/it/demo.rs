//! `tscx demo`: the page, its assets and the live stream all answer; `--headless` runs
//! the drive to the end and summarises it.

use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

struct Demo(Child);

impl Drop for Demo {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// Start the demo on a free port and return it with the port from its first line.
fn start(speed: &str) -> (Demo, u16, BufReader<std::process::ChildStdout>) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_tscx"))
        .args(["demo", "--port", "0", "--speed", speed])
        .current_dir(root())
        .stdout(Stdio::piped())
        .spawn()
        .expect("tscx demo starts");
    let mut out = BufReader::new(child.stdout.take().unwrap());
    let mut line = String::new();
    out.read_line(&mut line).unwrap();
    let url = line
        .split_whitespace()
        .find(|w| w.starts_with("http://"))
        .unwrap_or_else(|| panic!("no URL in {line}"));
    assert!(
        url.starts_with("http://127.0.0.1:"),
        "listens on loopback only: {url}"
    );
    let port = url
        .trim_end_matches('/')
        .rsplit(':')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    (Demo(child), port, out)
}

fn get(port: u16, path: &str) -> (String, String) {
    let mut s = TcpStream::connect(("127.0.0.1", port)).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
    write!(s, "GET {path} HTTP/1.1\r\nHost: localhost\r\n\r\n").unwrap();
    let mut text = String::new();
    s.read_to_string(&mut text).unwrap();
    let (head, body) = text.split_once("\r\n\r\n").unwrap();
    (head.to_string(), body.to_string())
}

#[test]
fn the_page_its_assets_and_the_live_stream_answer() {
    let (_demo, port, _out) = start("20");
    let (head, body) = get(port, "/");
    assert!(head.starts_with("HTTP/1.1 200"), "{head}");
    assert!(head.contains("text/html"));
    assert!(body.contains("<canvas id=\"road\""));
    // Every asset the page loads is served by the binary itself: no CDN.
    for (path, kind) in [("/app.js", "javascript"), ("/style.css", "text/css")] {
        let (head, body) = get(port, path);
        assert!(
            head.starts_with("HTTP/1.1 200") && head.contains(kind),
            "{path}: {head}"
        );
        assert!(body.len() > 1000);
    }
    assert!(
        !body.contains("https://") && !body.contains("http://"),
        "the page loads nothing from elsewhere"
    );
    let (_, spec) = get(port, "/api/spec");
    let spec: serde_json::Value = serde_json::from_str(&spec).unwrap();
    assert_eq!(spec["explanations"].as_array().unwrap().len(), 4);
    assert_eq!(
        spec["explanations"][1]["expectable"][0]["name"],
        "close_overtake"
    );
    assert!(spec["explanations"][1]["context"]["text"]
        .as_str()
        .unwrap()
        .contains("at most 25 m behind other"));
    assert_eq!(
        get(port, "/nothing").0.lines().next().unwrap(),
        "HTTP/1.1 404 Not Found"
    );

    // The stream carries frames and events.
    let mut s = TcpStream::connect(("127.0.0.1", port)).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
    write!(s, "GET /events HTTP/1.1\r\nHost: localhost\r\n\r\n").unwrap();
    let mut r = BufReader::new(s);
    let (mut frames, mut events, mut parsed) = (0, 0, 0);
    let deadline = Instant::now() + Duration::from_secs(20);
    let mut line = String::new();
    let mut kind = String::new();
    while (frames < 5 || parsed < 1) && Instant::now() < deadline {
        line.clear();
        if r.read_line(&mut line).unwrap_or(0) == 0 {
            break;
        }
        if let Some(k) = line.strip_prefix("event: ") {
            kind = k.trim().to_string();
            frames += usize::from(kind == "frame");
            events += usize::from(kind == "tscx");
        } else if let Some(data) = line.strip_prefix("data: ") {
            // Every message is JSON: an event of the monitor carries its kind and its
            // number in the run, a frame its time and objects.
            let v: serde_json::Value = serde_json::from_str(data).expect("JSON data");
            if kind == "tscx" {
                assert!(v["event"].is_string() && v["seq"].is_u64(), "{v}");
                parsed += 1;
            } else if kind == "frame" {
                assert!(v["t"].is_number() && v["objects"].is_array(), "{v}");
            }
        }
    }
    assert!(
        frames >= 5 && events >= 1 && parsed == events,
        "frames {frames}, events {events}, parsed {parsed}"
    );
    // The scrubber's request: a time is taken, anything else refused.
    let ask = |q: &str| {
        let mut s = TcpStream::connect(("127.0.0.1", port)).unwrap();
        write!(s, "GET /api/seek{q} HTTP/1.1\r\nHost: localhost\r\n\r\n").unwrap();
        let mut status = String::new();
        BufReader::new(s).read_line(&mut status).unwrap();
        status.trim().to_string()
    };
    assert_eq!(ask("?t=3.5"), "HTTP/1.1 204 No Content");
    assert_eq!(ask("?t=soon"), "HTTP/1.1 400 Bad Request");
    assert_eq!(ask(""), "HTTP/1.1 400 Bad Request");
    // The history holds the events so far, for pages that open late.
    let (_, history) = get(port, "/api/history");
    let history: serde_json::Value = serde_json::from_str(&history).unwrap();
    assert!(history.as_array().is_some_and(|h| !h.is_empty()));
}

#[test]
fn a_slow_client_never_stalls_the_drive() {
    let (_demo, port, mut out) = start("40");
    // Open the stream and never read it.
    let mut idle = TcpStream::connect(("127.0.0.1", port)).unwrap();
    write!(idle, "GET /events HTTP/1.1\r\nHost: localhost\r\n\r\n").unwrap();
    // The drive still runs to the outcomes at 40× (34 s in under a second or so).
    let deadline = Instant::now() + Duration::from_secs(20);
    let mut outcomes = 0;
    let mut line = String::new();
    while outcomes < 4 && Instant::now() < deadline {
        line.clear();
        if out.read_line(&mut line).unwrap_or(0) == 0 {
            break;
        }
        if line.contains("outcome") {
            outcomes += 1;
        }
    }
    assert_eq!(outcomes, 4);
}

#[test]
fn a_library_scenario_is_explained_by_its_own_model() {
    for (scenario, explanation) in [
        ("rescue-lane", "rescue_lane_middle"),
        ("cut-in", "cut_in"),
        ("merge-let-in", "merging"),
    ] {
        let out = Command::new(env!("CARGO_BIN_EXE_tscx"))
            .args(["demo", "--headless", "--scenario", scenario])
            .current_dir(root())
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let text = String::from_utf8_lossy(&out.stdout);
        // The case study's explanations are not the ones summarised.
        assert!(
            !text.contains("approaching    entered"),
            "{scenario}: {text}"
        );
        let line = (text.lines())
            .find(|l| l.trim_start().starts_with(explanation))
            .unwrap_or_else(|| panic!("{scenario}: no {explanation} in {text}"));
        assert!(line.contains("entered at"), "{scenario}: {line}");
    }
    // --spec still chooses.
    let out = Command::new(env!("CARGO_BIN_EXE_tscx"))
        .args([
            "demo",
            "--headless",
            "--scenario",
            "abort",
            "--spec",
            "builtin:overtaking",
        ])
        .current_dir(root())
        .output()
        .unwrap();
    assert!(String::from_utf8_lossy(&out.stdout).contains("lane_change"));
}

#[test]
fn headless_runs_the_drive_and_summarises_it() {
    let out = Command::new(env!("CARGO_BIN_EXE_tscx"))
        .args(["demo", "--headless"])
        .current_dir(root())
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    for e in ["approaching", "closing_gap", "lane_change", "overtaking"] {
        let line = text
            .lines()
            .find(|l| l.trim_start().starts_with(e) && l.contains("entered at"))
            .unwrap_or_else(|| panic!("{e} in {text}"));
        assert!(line.contains("expectable ("), "{line}");
    }
    let out = Command::new(env!("CARGO_BIN_EXE_tscx"))
        .args(["demo", "--headless", "--scenario", "abort"])
        .current_dir(root())
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.lines()
            .any(|l| l.trim_start().starts_with("lane_change")
                && l.contains("unexpectable (change_abort")),
        "{text}"
    );
}

#[test]
fn simulate_writes_frames_every_command_reads_in_jsonl_and_csv() {
    let dir = std::env::temp_dir().join(format!("tscx-sim-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let jsonl = dir.join("run.jsonl");
    let csv = dir.join("run.csv");
    for f in [&jsonl, &csv] {
        let st = Command::new(env!("CARGO_BIN_EXE_tscx"))
            .args([
                "simulate",
                "--scenario",
                "overtaking",
                "--seed",
                "3",
                "--out",
                f.to_str().unwrap(),
            ])
            .current_dir(root())
            .status()
            .unwrap();
        assert!(st.success());
    }
    let events = |args: &[&str]| {
        let out = Command::new(env!("CARGO_BIN_EXE_tscx"))
            .args(["monitor", "examples/overtaking.tsc", "--format", "jsonl"])
            .args(args)
            .current_dir(root())
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        String::from_utf8_lossy(&out.stdout).into_owned()
    };
    let a = events(&["--input", jsonl.to_str().unwrap()]);
    let b = events(&[
        "--input",
        csv.to_str().unwrap(),
        "--map",
        "examples/simulated.toml",
    ]);
    assert_eq!(a, b, "the CSV carries the same drive");
    assert_eq!(a.lines().filter(|l| l.contains("\"enter\"")).count(), 4);
    let st = Command::new(env!("CARGO_BIN_EXE_tscx"))
        .args(["simulate", "--scenario", "nope", "--out", "/dev/null"])
        .status()
        .unwrap();
    assert_eq!(st.code(), Some(2));
}

#[test]
fn headless_demo_writes_the_report_of_its_drive() {
    let path = std::env::temp_dir().join(format!("tscx-demo-report-{}.html", std::process::id()));
    let out = Command::new(env!("CARGO_BIN_EXE_tscx"))
        .args(["demo", "--headless", "--report", path.to_str().unwrap()])
        .current_dir(root())
        .output()
        .unwrap();
    assert!(out.status.success());
    let html = std::fs::read_to_string(&path).unwrap();
    let bands: Vec<&str> = html
        .match_indices("<g class=\"band\" data-explanation=\"")
        .map(|(i, m)| {
            let rest = &html[i + m.len()..];
            &rest[..rest.find('"').unwrap()]
        })
        .collect();
    assert_eq!(
        bands,
        ["approaching", "closing_gap", "lane_change", "overtaking"]
    );
}
