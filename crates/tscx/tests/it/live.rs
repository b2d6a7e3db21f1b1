//! Live ROS 2, end to end: the simulator publishes the CARLA bridge's topics in one
//! process, `tscx monitor --ros2` monitors them in another, and the events equal those of
//! the same run read from a file. (That every event also arrives on /tscx/events is
//! checked by `.ci/run` with an independent listener, `tests/interop/cyclonedds_events.py`.)
//!
//! DDS discovery uses multicast, which must never leave the machine: these tests run
//! only inside a network namespace with nothing but loopback, which `.ci/run` creates
//! (`ip netns add tscx-test`) and names in `TSCX_NETNS`. They are marked ignored, so that
//! `cargo test` shows them as skipped; `.ci/run` runs them with `--include-ignored` in the
//! namespace, and run anywhere else they fail rather than touch the network.
#![cfg(feature = "ros2")]

use crate::common::{command as tscx, root, temp};

use std::path::PathBuf;
use std::process::Stdio;

/// One test at a time: they share the ROS 2 graph of the namespace.
static GRAPH: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn serial() -> std::sync::MutexGuard<'static, ()> {
    GRAPH.lock().unwrap_or_else(|p| p.into_inner())
}

/// Panics unless in an isolated namespace: `TSCX_NETNS` set and no interface but `lo`.
fn isolated() {
    assert!(
        std::env::var_os("TSCX_NETNS").is_some(),
        "live ROS 2 tests run only in the namespace .ci/run creates (TSCX_NETNS)"
    );
    let dev = std::fs::read_to_string("/proc/net/dev").expect("/proc/net/dev");
    let ifaces: Vec<&str> = dev
        .lines()
        .skip(2)
        .filter_map(|l| l.split(':').next())
        .map(str::trim)
        .collect();
    assert_eq!(
        ifaces,
        vec!["lo"],
        "TSCX_NETNS is set, but this namespace has more than loopback"
    );
}

/// carla.toml with the simulator's actor ids named, as `simulate --ros2` prints them.
fn mapping(names: &[(&str, &str)]) -> PathBuf {
    let text = std::fs::read_to_string(root().join("examples/carla.toml")).expect("carla.toml");
    let list: String = names
        .iter()
        .map(|(k, v)| format!("{k} = \"{v}\"\n"))
        .collect();
    let text = text.replace("# 42 = \"other\"\n", &list);
    let p = temp("carla-named.toml");
    std::fs::write(&p, text).expect("mapping");
    p
}

/// `tscx simulate --ros2` at 10× real time, once the monitor is discovered.
fn publish(scenario: &str) -> std::process::Output {
    tscx()
        .args([
            "simulate",
            "--scenario",
            scenario,
            "--ros2",
            "--speed",
            "10",
            "--wait",
            "20",
        ])
        .output()
        .expect("simulate --ros2")
}

fn file_events(scenario: &str) -> String {
    let jsonl = temp(&format!("{scenario}.jsonl"));
    let s = tscx()
        .args(["simulate", "--scenario", scenario, "--out"])
        .arg(&jsonl)
        .status()
        .expect("simulate");
    assert!(s.success());
    let out = tscx()
        .args([
            "monitor",
            "examples/overtaking.tsc",
            "--format",
            "jsonl",
            "--input",
        ])
        .arg(&jsonl)
        .output()
        .expect("monitor");
    String::from_utf8_lossy(&out.stdout).into_owned()
}

#[test]
#[ignore = "live ROS 2 runs only in the network namespace .ci/run creates"]
fn live_topics_give_the_events_of_the_same_run_from_a_file() {
    isolated();
    let _graph = serial();
    for (scenario, names) in [
        ("overtaking", vec![("1", "van")]),
        ("blocked", vec![("1", "van"), ("2", "car")]),
    ] {
        let map = mapping(&names);
        let monitor = tscx()
            .args([
                "monitor",
                "examples/overtaking.tsc",
                "--ros2",
                "--idle",
                "3",
                "--format",
                "jsonl",
                "--map",
            ])
            .arg(&map)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("monitor --ros2");
        let sim = publish(scenario);
        let sim_err = String::from_utf8_lossy(&sim.stderr).into_owned();
        assert!(sim.status.success(), "{sim_err}");
        assert!(
            !sim_err.contains("publishing anyway"),
            "the monitor was not discovered: {sim_err}"
        );
        let out = monitor
            .wait_with_output()
            .expect("monitor ends after --idle");
        let live = String::from_utf8_lossy(&out.stdout).into_owned();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert_eq!(live, file_events(scenario), "{scenario}");
    }
}

#[test]
#[ignore = "live ROS 2 runs only in the network namespace .ci/run creates"]
fn live_mode_needs_a_mapping_and_names_missing_types() {
    isolated();
    let _graph = serial();
    let out = tscx()
        .args(["monitor", "examples/overtaking.tsc", "--ros2"])
        .output()
        .expect("runs");
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--map"));
    let text = std::fs::read_to_string(root().join("examples/carla.toml"))
        .expect("carla.toml")
        .replace("/carla/ego_vehicle/light_state", "/my/lights");
    let map = temp("unknown-type.toml");
    std::fs::write(&map, text).expect("mapping");
    let out = tscx()
        .args([
            "monitor",
            "examples/overtaking.tsc",
            "--ros2",
            "--idle",
            "1",
            "--map",
        ])
        .arg(&map)
        .output()
        .expect("runs");
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("/my/lights") && err.contains("type ="),
        "{err}"
    );
}

#[test]
#[ignore = "live ROS 2 runs only in the network namespace .ci/run creates"]
fn the_demo_page_shows_live_topics() {
    isolated();
    let _graph = serial();
    let map = mapping(&[("1", "van")]);
    let demo = tscx()
        .args(["demo", "--ros2", "--idle", "3", "--port", "8097", "--map"])
        .arg(&map)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("demo --ros2");
    let sim = publish("overtaking");
    assert!(
        sim.status.success(),
        "{}",
        String::from_utf8_lossy(&sim.stderr)
    );
    // The page's history holds every event, numbered, while the demo still serves.
    let history = http_get("127.0.0.1:8097", "/api/history");
    let events: Vec<serde_json::Value> = serde_json::from_str(&history).expect("history JSON");
    let want: Vec<serde_json::Value> = file_events("overtaking")
        .lines()
        .map(|l| serde_json::from_str(l).expect("event"))
        .collect();
    // The page's events carry the passenger's words besides the monitor's fields.
    let words = events
        .iter()
        .filter(|e| e["event"] == "enter")
        .all(|e| e["words"]["will"].is_array());
    assert!(words, "every enter event on the page carries its words");
    let strip = |mut e: serde_json::Value| {
        if let Some(o) = e.as_object_mut() {
            for page_only in ["seq", "words", "announcement", "audio"] {
                o.remove(page_only);
            }
        }
        e
    };
    let got: Vec<serde_json::Value> = events.into_iter().map(strip).collect();
    // Outcomes at the end of the stream come after the page was read; the rest match.
    assert!(
        got.len() >= want.len() - 2,
        "{} of {} events",
        got.len(),
        want.len()
    );
    assert_eq!(got[..], want[..got.len()]);
    let out = demo.wait_with_output().expect("demo ends after --idle");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

fn http_get(addr: &str, path: &str) -> String {
    use std::io::{Read, Write};
    let mut s = std::net::TcpStream::connect(addr).expect("the demo serves");
    write!(
        s,
        "GET {path} HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\n\r\n"
    )
    .expect("request");
    let mut body = String::new();
    s.read_to_string(&mut body).expect("response");
    body.split_once("\r\n\r\n")
        .map(|(_, b)| b.to_string())
        .unwrap_or_default()
}
