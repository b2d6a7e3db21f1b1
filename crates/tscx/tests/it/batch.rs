//! `tscx batch` through the binary: mixed inputs with a broken one, the exit code and the
//! summary, plain progress lines without a terminal, and a history recorded in input
//! order whatever the jobs.

use crate::common::{temp, tscx};

fn fleet(name: &str) -> String {
    let d = temp(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(d.join("bags")).expect("a directory");
    let s = d.display().to_string();
    for (scenario, out) in [
        ("overtaking", format!("{s}/a.jsonl")),
        ("abort", format!("{s}/b.jsonl")),
        ("overtake-right", format!("{s}/c.csv")),
        ("overtaking", format!("{s}/bags/d.mcap")),
        ("abort", format!("{s}/e.jsonl")),
    ] {
        let (code, _, err) = tscx(&["simulate", "--scenario", scenario, "--out", &out]);
        assert_eq!(code, 0, "{err}");
    }
    s
}

#[test]
fn a_directory_of_mixed_drives_with_a_broken_one() {
    let d = fleet("batch-mixed");
    std::fs::write(format!("{d}/bags/broken.mcap"), b"\x89MCAP0\r\nnot really").expect("written");
    let out = format!("{d}/events.parquet");
    let (code, stdout, stderr) = tscx(&[
        "batch",
        "examples/overtaking.tsc",
        &d,
        "--map",
        "examples/simulated.toml",
        "--map",
        "examples/carla.toml",
        "--out",
        &out,
        "--jobs",
        "2",
    ]);
    assert_eq!(code, 3, "{stdout}{stderr}");
    assert!(stdout.starts_with("6 drives (1 failed)"), "{stdout}");
    assert!(
        stdout.contains("failed: ") && stdout.contains("broken.mcap"),
        "{stdout}"
    );
    assert!(
        stdout.contains("unexpectable outcomes: 4")
            && stdout.contains("b.jsonl at 20.45 s: lane_change: change_abort"),
        "{stdout}"
    );
    assert!(
        stdout.contains("c.csv at 19.65 s: approaching: approach_pass_right"),
        "{stdout}"
    );
    assert!(stdout.contains("every explanation was entered"), "{stdout}");
    // No terminal: plain progress lines on standard error.
    assert!(
        stderr
            .lines()
            .any(|l| l.starts_with("6/6 drives") && l.contains("1 failed")),
        "{stderr}"
    );
    assert!(std::path::Path::new(&out).is_file());
    assert!(std::path::Path::new(&format!("{d}/events.drives.parquet")).is_file());
}

#[test]
fn refusals_and_inputs_that_give_no_drive() {
    let d = fleet("batch-refusals");
    let out = format!("{d}/x.parquet");
    for (args, says) in [
        (
            vec!["batch", "examples/overtaking.tsc", d.as_str()],
            "needs --out",
        ),
        (
            vec!["batch", "examples/overtaking.tsc", "--out", out.as_str()],
            "name the drives",
        ),
        (
            vec![
                "batch",
                "examples/overtaking.tsc",
                "/nonexistent/dir",
                "--out",
                out.as_str(),
            ],
            "no drive to monitor",
        ),
        (
            vec![
                "batch",
                "examples/overtaking.tsc",
                d.as_str(),
                "--out",
                out.as_str(),
                "--jobs",
                "0",
            ],
            "at least 1",
        ),
        (
            vec![
                "batch",
                "examples/overtaking.tsc",
                d.as_str(),
                "--out",
                out.as_str(),
                "--map",
                "examples/simulated.toml",
                "--map",
                "examples/simulated.toml",
            ],
            "a CSV mapping is given already",
        ),
        (
            vec![
                "monitor",
                "examples/overtaking.tsc",
                "--map",
                "a.toml",
                "--map",
                "b.toml",
            ],
            "--map is given twice",
        ),
        (
            vec![
                "batch",
                "examples/overtaking.tsc",
                d.as_str(),
                "--out",
                out.as_str(),
                "--every-frame",
            ],
            "does not use --every-frame",
        ),
    ] {
        let (code, _, err) = tscx(&args);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(err.contains(says), "{args:?}: {err}");
    }
}

#[test]
fn a_history_of_a_batch_is_recorded_in_input_order_whatever_the_jobs() {
    let d = fleet("batch-history");
    let mut answers = Vec::new();
    for jobs in ["1", "2"] {
        let h = format!("{d}/h{jobs}.sqlite");
        let out = format!("{d}/e{jobs}.parquet");
        let (code, _, err) = tscx(&[
            "batch",
            "examples/overtaking.tsc",
            &format!("{d}/*.jsonl"),
            "--out",
            &out,
            "--jobs",
            jobs,
            "--history",
            &h,
        ]);
        assert_eq!(code, 0, "{err}");
        let (code, events, err) = tscx(&["history", &h, "events", "--format", "csv"]);
        assert_eq!(code, 0, "{err}");
        let (_, drives, _) = tscx(&["history", &h, "drives", "--format", "json"]);
        let drives: Vec<serde_json::Value> = serde_json::from_str(&drives).expect("JSON");
        let sources: Vec<String> = drives
            .iter()
            .map(|x| x["source"].as_str().unwrap_or("").to_string())
            .collect();
        answers.push((events, sources));
    }
    assert_eq!(answers[0], answers[1]);
    let (events, sources) = &answers[0];
    assert_eq!(sources.len(), 3);
    assert!(
        sources[0].ends_with("a.jsonl") && sources[2].ends_with("e.jsonl"),
        "{sources:?}"
    );
    // The third drive repeats the second: its explanations are not shown in full.
    assert!(
        events
            .lines()
            .filter(|l| l.starts_with("3,") && l.contains(",enter,"))
            .all(|l| !l.contains(",full,")),
        "{events}"
    );
}

#[test]
fn tables_are_replaced_whole_or_not_at_all() {
    let d = fleet("batch-atomic");
    let out = format!("{d}/events.parquet");
    let drives = format!("{d}/events.drives.parquet");
    let args = |out: &str| -> Vec<String> {
        [
            "batch",
            "examples/overtaking.tsc",
            &d,
            "--map",
            "examples/simulated.toml",
            "--map",
            "examples/carla.toml",
            "--out",
            out,
            "--jobs",
            "1",
        ]
        .map(String::from)
        .to_vec()
    };
    let run = |a: &[String]| {
        let a: Vec<&str> = a.iter().map(String::as_str).collect();
        tscx(&a)
    };
    let (code, stdout, stderr) = run(&args(&out));
    assert_eq!(code, 0, "{stdout}{stderr}");
    let before = (
        std::fs::read(&out).expect("events"),
        std::fs::read(&drives).expect("drives"),
    );
    let hidden = || -> Vec<String> {
        std::fs::read_dir(&d)
            .expect("the directory")
            .filter_map(|e| e.ok())
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .filter(|n| n.starts_with('.'))
            .collect()
    };
    // A disk that fills: a file size limit of 1 KB, its signal ignored, so that a write
    // fails as on a full disk.
    let o = std::process::Command::new("sh")
        .current_dir(crate::common::root())
        .arg("-c")
        .arg("trap '' XFSZ; ulimit -f 2; exec \"$@\"")
        .arg("sh")
        .arg(env!("CARGO_BIN_EXE_tscx"))
        .args(args(&out))
        .output()
        .expect("sh runs");
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("events.parquet") || stderr.contains("events.drives.parquet"),
        "{stderr}"
    );
    assert!(
        (
            std::fs::read(&out).expect("events"),
            std::fs::read(&drives).expect("drives")
        ) == before,
        "a batch that failed changed the tables"
    );
    assert_eq!(
        hidden(),
        Vec::<String>::new(),
        "its temporary files are gone"
    );
    // An output that is an input, or a device.
    let input = format!("{d}/a.jsonl");
    let recording = std::fs::read(&input).expect("a drive");
    for (out, says) in [
        (input.as_str(), "is the input"),
        ("/dev/full", "is a device"),
    ] {
        let (code, stdout, stderr) = run(&args(out));
        assert_eq!(code, 2, "{stdout}{stderr}");
        assert!(stderr.contains(says), "{stderr}");
    }
    assert_eq!(std::fs::read(&input).expect("a drive"), recording);
    assert!(!std::path::Path::new("/dev/full.drives.parquet").exists());
}

#[test]
fn jobs_beyond_what_the_cores_can_use_are_lowered_with_a_warning() {
    let d = fleet("batch-jobs");
    let out = format!("{d}/events.parquet");
    let started = std::time::Instant::now();
    let (code, stdout, stderr) = tscx(&[
        "batch",
        "examples/overtaking.tsc",
        &format!("{d}/a.jsonl"),
        "--out",
        &out,
        "--jobs",
        "5000",
    ]);
    assert_eq!(code, 0, "{stdout}{stderr}");
    assert!(stdout.starts_with("1 drives (0 failed)"), "{stdout}");
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let want = format!(
        "warning: --jobs 5000: at most 4 threads per core help; this machine has {cores}, so {} threads",
        4 * cores
    );
    assert!(stderr.contains(&want), "{stderr}");
    assert!(
        started.elapsed() < std::time::Duration::from_secs(20),
        "{:?}",
        started.elapsed()
    );
}

#[test]
fn a_drive_of_garbage_lines_is_counted_whole_and_kept_in_part() {
    let dir = crate::common::temp("garbage-batch");
    std::fs::create_dir_all(&dir).unwrap();
    let input = dir.join("garbage.jsonl");
    std::fs::write(&input, "{\"t\": oops}\n".repeat(3000)).unwrap();
    let out = dir.join("g.parquet");
    let (code, stdout, stderr) = crate::common::tscx(&[
        "batch",
        "examples/overtaking.tsc",
        &input.to_string_lossy(),
        "--out",
        &out.to_string_lossy(),
    ]);
    assert_eq!(code, 0, "{stderr}");
    assert!(stdout.contains("bad_frame 3000"), "{stdout}");
    assert!(
        stderr
            .contains("garbage.jsonl: 2000 more lines that were no frame are counted but not kept"),
        "{stderr}"
    );
}
