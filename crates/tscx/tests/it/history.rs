//! `--history` and `tscx history` through the binary: three drives and their summary,
//! recurrence on later drives, a process killed mid-drive, two processes on one file,
//! and files that are not histories.

use std::io::Write;
use std::process::Stdio;
use std::time::Duration;

use serde_json::Value;

use crate::common::{command, temp, tscx};

fn fresh(name: &str) -> String {
    let p = temp(name).to_string_lossy().into_owned();
    for s in ["", "-wal", "-shm"] {
        let _ = std::fs::remove_file(format!("{p}{s}"));
    }
    p
}

fn simulate(scenario: &str) -> String {
    let out = temp(&format!("{scenario}.jsonl"))
        .to_string_lossy()
        .into_owned();
    let (code, _, err) = tscx(&["simulate", "--scenario", scenario, "--out", &out]);
    assert_eq!(code, 0, "{err}");
    out
}

fn events(stdout: &str) -> Vec<Value> {
    stdout
        .lines()
        .map(|l| serde_json::from_str(l).expect("a JSON event"))
        .collect()
}

#[test]
fn three_drives_give_a_summary_whose_figures_match_their_event_streams() {
    let h = fresh("three.sqlite");
    let mut streams = Vec::new();
    for s in ["overtaking", "abort", "overtaking"] {
        let input = simulate(s);
        let (code, out, err) = tscx(&[
            "monitor",
            "examples/overtaking.tsc",
            "--input",
            &input,
            "--history",
            &h,
            "--format",
            "jsonl",
        ]);
        assert_eq!(code, 0, "{err}");
        streams.push(events(&out));
    }
    let (code, out, err) = tscx(&["history", &h, "summary", "--format", "json"]);
    assert_eq!(code, 0, "{err}");
    let summary: Vec<Value> = serde_json::from_str(&out).expect("JSON");
    assert_eq!(summary.len(), 4, "{out}");
    for s in &summary {
        let name = s["explanation"].as_str().expect("a name");
        let of = |kind: &str| -> Vec<&Value> {
            (streams.iter().flatten())
                .filter(|e| e["event"] == kind && e["explanation"] == name)
                .collect()
        };
        assert_eq!(s["occurrences"], of("enter").len(), "{name}");
        for k in ["expectable", "unexpectable", "none"] {
            let n = of("outcome").iter().filter(|e| e["kind"] == k).count();
            assert_eq!(s[k], n, "{name} {k}");
        }
        let mut lead: Vec<f64> = (of("outcome").iter())
            .filter_map(|e| e["lead_time"].as_f64())
            .collect();
        lead.sort_by(f64::total_cmp);
        let median = tscx_history::query::quantile(&lead, 0.5);
        assert_eq!(s["lead_time_median"].as_f64(), median, "{name}");
        assert!(s["sentence"].as_str().is_some_and(|t| t.ends_with('.')));
    }
    // Every enter of the second and third drive carries its recurrence; the first's none.
    for e in streams[0].iter().filter(|e| e["event"] == "enter") {
        assert!(e.get("recurrence").is_none(), "{e}");
        assert_eq!(e["presentation"], "full");
    }
    for e in streams[2].iter().filter(|e| e["event"] == "enter") {
        let r = &e["recurrence"];
        assert!(r["before"].as_u64().is_some_and(|n| n >= 1), "{e}");
        assert!(
            r["last"]["drive"]
                .as_i64()
                .is_some_and(|d| d == 1 || d == 2),
            "{e}"
        );
        assert!(
            e["presentation"] == "short" || e["presentation"] == "suppressed",
            "{e}"
        );
    }
    // The other questions, in each format.
    for q in [
        &["drives"][..],
        &["events", "--kind", "unexpectable"],
        &["explanation", "lane_change"],
    ] {
        for f in ["text", "json", "csv"] {
            let mut args = vec!["history", h.as_str()];
            args.extend(q);
            args.extend(["--format", f]);
            let (code, out, err) = tscx(&args);
            assert_eq!(code, 0, "{args:?}: {err}");
            assert!(!out.is_empty(), "{args:?}");
            if f == "json" {
                serde_json::from_str::<Value>(&out).expect("JSON");
            }
        }
    }
    let (_, out, _) = tscx(&[
        "history",
        &h,
        "events",
        "--kind",
        "unexpectable",
        "--format",
        "csv",
    ]);
    let rows: Vec<&str> = out.lines().collect();
    assert_eq!(rows.len(), 2, "{out}");
    assert!(rows[1].contains("change_abort"), "{out}");
}

#[test]
fn a_drive_killed_mid_way_keeps_all_but_its_last_second() {
    let h = fresh("killed.sqlite");
    let input = std::fs::read_to_string(simulate("overtaking")).expect("frames");
    let lines: Vec<&str> = input.lines().collect();
    let mut child = command()
        .args([
            "monitor",
            "examples/overtaking.tsc",
            "--input",
            "-",
            "--history",
            &h,
            "--format",
            "jsonl",
        ])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("tscx runs");
    let mut stdin = child.stdin.take().expect("stdin");
    // Frames up to 17 s (three explanations entered), then a pause of more than a second
    // with a frame now and then, as a live drive has.
    for l in &lines[..340] {
        writeln!(stdin, "{l}").expect("written");
    }
    stdin.flush().expect("flushed");
    for l in &lines[340..346] {
        std::thread::sleep(Duration::from_millis(300));
        writeln!(stdin, "{l}").expect("written");
        stdin.flush().expect("flushed");
    }
    std::thread::sleep(Duration::from_millis(200));
    child.kill().expect("killed"); // SIGKILL
    let out = child.wait_with_output().expect("ended");
    let printed: Vec<Value> = events(&String::from_utf8_lossy(&out.stdout));
    let entered: Vec<&Value> = printed.iter().filter(|e| e["event"] == "enter").collect();
    assert!(entered.len() >= 3, "{printed:?}");
    let (code, rows, err) = tscx(&["history", &h, "events", "--format", "json"]);
    assert_eq!(code, 0, "{err}");
    let rows: Vec<Value> = serde_json::from_str(&rows).expect("JSON");
    // Everything printed more than a second before the kill is in the file.
    for e in &entered {
        assert!(
            rows.iter().any(|r| r["event"] == "enter"
                && r["explanation"] == e["explanation"]
                && r["t"] == e["t"]),
            "{e} is lost: {rows:?}"
        );
    }
    let (code, drives, _) = tscx(&["history", &h, "drives", "--format", "json"]);
    assert_eq!(code, 0);
    let drives: Vec<Value> = serde_json::from_str(&drives).expect("JSON");
    assert_eq!(drives.len(), 1);
    assert_eq!(drives[0]["finished"], false, "{drives:?}");
    // The frame count goes to the writer with each step's events, or every 64 frames.
    assert!(
        drives[0]["frames"].as_i64().is_some_and(|n| n >= 300),
        "{drives:?}"
    );
}

#[test]
fn two_processes_write_one_history() {
    let h = fresh("two.sqlite");
    let inputs = [simulate("overtaking"), simulate("abort")];
    let children: Vec<_> = (0..4)
        .map(|i| {
            command()
                .args([
                    "monitor",
                    "examples/overtaking.tsc",
                    "--input",
                    &inputs[i % 2],
                    "--history",
                    &h,
                    "--format",
                    "jsonl",
                ])
                .stdout(Stdio::null())
                .stderr(Stdio::piped())
                .spawn()
                .expect("tscx runs")
        })
        .collect();
    for c in children {
        let out = c.wait_with_output().expect("ended");
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let (code, out, err) = tscx(&["history", &h, "drives", "--format", "json"]);
    assert_eq!(code, 0, "{err}");
    let drives: Vec<Value> = serde_json::from_str(&out).expect("JSON");
    assert_eq!(drives.len(), 4);
    assert!(
        drives
            .iter()
            .all(|d| d["finished"] == true && d["shown"].as_i64() == Some(4)),
        "{out}"
    );
}

#[test]
fn files_that_are_no_history_and_options_out_of_place_are_refused() {
    let junk = fresh("junk.sqlite");
    std::fs::write(&junk, "no database here, only words".repeat(300)).expect("written");
    let input = simulate("overtaking");
    for args in [
        vec!["history", junk.as_str(), "summary"],
        vec![
            "monitor",
            "examples/overtaking.tsc",
            "--input",
            &input,
            "--history",
            &junk,
        ],
    ] {
        let (code, _, err) = tscx(&args);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(
            err.contains(&junk) && err.contains("damaged or not an SQLite file"),
            "{err}"
        );
        assert!(!err.contains("panicked"), "{err}");
    }
    let missing = fresh("missing.sqlite");
    let (code, _, err) = tscx(&["history", &missing, "summary"]);
    assert_eq!(code, 2);
    assert!(err.contains("no such history file"), "{err}");
    assert!(
        !std::path::Path::new(&missing).exists(),
        "a query made a file"
    );
    for (args, says) in [
        (
            vec![
                "monitor",
                "examples/overtaking.tsc",
                "--input",
                &input,
                "--band",
                "ego.v=5",
            ],
            "give one with --history",
        ),
        (
            vec![
                "monitor",
                "examples/overtaking.tsc",
                "--input",
                &input,
                "--format",
                "csv",
            ],
            "unknown format `csv`",
        ),
        (
            vec!["history", missing.as_str(), "summary", "--kind", "none"],
            "--explanation and --kind choose",
        ),
        (
            vec!["history", missing.as_str(), "sumary"],
            "did you mean `summary`",
        ),
        (
            vec!["history", missing.as_str(), "explanation"],
            "name the explanation",
        ),
        (
            vec!["check", "examples/overtaking.tsc", "--history", "x.sqlite"],
            "does not use --history",
        ),
    ] {
        let (code, _, err) = tscx(&args);
        assert_eq!(code, 2, "{args:?}");
        assert!(err.contains(says), "{args:?}: {err}");
    }
    let h = fresh("bands.sqlite");
    let (code, _, err) = tscx(&[
        "monitor",
        "examples/overtaking.tsc",
        "--input",
        &input,
        "--history",
        &h,
        "--band",
        "approaching:distance.ego.otter=5",
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("did you mean `distance.ego.other`"), "{err}");
}

#[test]
fn the_report_shows_the_history_with_its_lead_time_plots() {
    let h = fresh("report.sqlite");
    let input = simulate("overtaking");
    let out = temp("history-report.html").to_string_lossy().into_owned();
    for _ in 0..2 {
        let (code, _, err) = tscx(&[
            "report",
            "examples/overtaking.tsc",
            "--input",
            &input,
            "--history",
            &h,
            "--out",
            &out,
        ]);
        assert_eq!(code, 0, "{err}");
    }
    let html = std::fs::read_to_string(&out).expect("a report");
    assert!(
        html.contains("Explanation history") && html.contains("2 drive(s)"),
        "no section"
    );
    assert_eq!(html.matches("class=\"lead-times\"").count(), 4);
    assert!(html.contains("In 2 of 2 occurrences"), "no sentence");
}

#[test]
fn a_history_on_a_read_only_file_system_can_be_asked() {
    let dir = temp("read-only-mount");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("a directory");
    let h = dir.join("h.sqlite").to_string_lossy().into_owned();
    let input = simulate("overtaking");
    let (code, _, err) = tscx(&[
        "monitor",
        "examples/overtaking.tsc",
        "--input",
        &input,
        "--history",
        &h,
    ]);
    assert_eq!(code, 0, "{err}");
    let (code, want, err) = tscx(&["history", &h, "drives", "--format", "csv"]);
    assert_eq!(code, 0, "{err}");
    // The directory mounted read-only over itself, in a mount namespace of its own.
    let d = dir.to_string_lossy();
    let script = format!(
        "mount --bind '{d}' '{d}' && mount -o remount,bind,ro '{d}' || exit 99; touch '{d}/x' 2>/dev/null && exit 98; exec \"$@\""
    );
    let o = std::process::Command::new("unshare")
        .current_dir(crate::common::root())
        .args(["-m", "sh", "-c", &script, "sh", env!("CARGO_BIN_EXE_tscx")])
        .args(["history", &h, "drives", "--format", "csv"])
        .output();
    let o = match o {
        Ok(o) if !matches!(o.status.code(), Some(98 | 99)) => o,
        _ => {
            eprintln!("skipped: no mount namespace here (unshare -m needs CAP_SYS_ADMIN)");
            return;
        }
    };
    let (stdout, stderr) = (
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr),
    );
    assert_eq!(o.status.code(), Some(0), "{stderr}");
    assert_eq!(stdout, want);
}
