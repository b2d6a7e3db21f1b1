//! `tscx check` with the SMT analysis, as a user runs it: findings as JSON lines and as
//! reports, witnesses that `tscx monitor` replays, SMT-LIB files, exit codes.

use std::path::PathBuf;

use crate::common::{root, tscx};

use serde_json::Value;

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("tscx-analysis-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

const ANNEX: &str = "tests/fixtures/paper-as-printed.tsc";

#[test]
fn the_annex_as_json_findings_whose_witnesses_the_monitor_replays() {
    let (code, out, err) = tscx(&["check", ANNEX, "--format", "json"]);
    assert_eq!(code, 0, "warnings only: {err}");
    let findings: Vec<Value> = out
        .lines()
        .map(|l| serde_json::from_str(l).expect("JSON line"))
        .collect();
    let kinds: Vec<(&str, Vec<&str>)> = findings
        .iter()
        .map(|f| {
            (
                f["kind"].as_str().unwrap_or(""),
                f["subjects"]
                    .as_array()
                    .into_iter()
                    .flatten()
                    .filter_map(Value::as_str)
                    .collect(),
            )
        })
        .collect();
    assert_eq!(
        kinds,
        vec![
            ("overlap", vec!["S1", "C3"]),
            ("overlap", vec!["S2", "C3"]),
            ("overlap", vec!["C3", "C4"]),
            ("jump", vec!["P1_FV1"]),
            ("cannot-start", vec!["approaching", "P1_FV1"]),
        ]
    );
    let names = |ctx: &str| match ctx {
        "S1" => "approaching",
        "S2" => "closing_gap",
        "C3" => "lane_change",
        _ => "overtaking",
    };
    let dir = temp_dir("replay");
    for (k, f) in findings
        .iter()
        .filter(|f| f["kind"] == "overlap")
        .enumerate()
    {
        // The witness goes into the monitor as it is: both explanations are entered.
        let trace = dir.join(format!("witness{k}.jsonl"));
        std::fs::write(&trace, format!("{}\n", f["witness"])).expect("write witness");
        let (code, events, err) = tscx(&[
            "monitor",
            ANNEX,
            "--input",
            trace.to_str().expect("path"),
            "--format",
            "jsonl",
        ]);
        assert_eq!(code, 0, "{err}");
        let entered: Vec<String> = events
            .lines()
            .filter_map(|l| serde_json::from_str::<Value>(l).ok())
            .filter(|e| e["event"] == "enter")
            .filter_map(|e| e["explanation"].as_str().map(String::from))
            .collect();
        for ctx in f["subjects"].as_array().into_iter().flatten() {
            let want = names(ctx.as_str().unwrap_or(""));
            assert!(
                entered.iter().any(|e| e == want),
                "{want} not entered on {}: {events}",
                f["witness"]
            );
        }
    }
}

#[test]
fn strict_makes_the_annex_fail_with_reports_that_name_file_line_and_column() {
    let (code, out, err) = tscx(&["check", ANNEX, "--strict"]);
    assert_eq!(code, 1, "{out}{err}");
    assert!(
        out.contains("analysis: 3 overlap, 1 jump, 1 cannot-start ("),
        "{out}"
    );
    assert!(
        err.contains("[overlap] Error: contexts S1 (approaching) and C3 (lane_change)"),
        "{err}"
    );
    assert!(
        err.contains("tests/fixtures/paper-as-printed.tsc:36:11"),
        "{err}"
    );
    assert!(err.contains("[jump] Warning"), "{err}");
    assert!(
        err.contains("[cannot-start] Warning: explanation approaching"),
        "{err}"
    );
    assert!(err.contains("witness frame"), "{err}");
}

#[test]
fn emit_smt2_writes_every_query() {
    let dir = temp_dir("smt2");
    let d = dir.to_str().expect("path");
    let (code, out, err) = tscx(&["check", ANNEX, "--emit-smt2", d]);
    assert_eq!(code, 0, "{err}");
    let files: Vec<String> = std::fs::read_dir(&dir)
        .expect("dir")
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    assert!(
        out.contains(&format!("{} queries written to {d}", files.len())),
        "{out}"
    );
    assert!(files.iter().any(|f| f == "overlap-S1-C3.smt2"), "{files:?}");
    assert!(files.iter().all(|f| f.ends_with(".smt2")));
    let s = std::fs::read_to_string(dir.join("overlap-S1-C3.smt2")).expect("file");
    assert!(
        s.contains("; z3 answered: sat") && s.contains("(check-sat)"),
        "{s}"
    );
}

#[test]
fn a_vacuous_context_is_an_error() {
    let dir = temp_dir("vacuous");
    let spec = dir.join("never.tsc");
    let text = std::fs::read_to_string(root().join("examples/overtaking.tsc"))
        .expect("example")
        .replacen(
            "  ego faster than other\n",
            "  ego faster than other\n  ego.v < other.v\n",
            1,
        );
    std::fs::write(&spec, text).expect("write spec");
    let (code, out, err) = tscx(&["check", spec.to_str().expect("path")]);
    assert_eq!(code, 1, "{out}{err}");
    assert!(
        err.contains("[vacuous] Error: context S1 holds in no situation"),
        "{err}"
    );
    assert!(err.contains("ego.v < other.v"), "{err}");
    assert!(out.contains("analysis: 1 vacuous"), "{out}");
}

#[test]
fn no_analysis_skips_the_solver() {
    let (code, out, _) = tscx(&["check", ANNEX, "--no-analysis"]);
    assert_eq!(code, 0);
    assert!(!out.contains("analysis:"), "{out}");
    let (code, _, err) = tscx(&["check", ANNEX, "--extra-objects", "many"]);
    assert_eq!(code, 2);
    assert!(
        err.contains("--extra-objects takes a whole number"),
        "{err}"
    );
}
