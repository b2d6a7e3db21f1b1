//! `tscx compile` and plans in place of specs: the same events as the spec, without the
//! solver; damaged, stale and misused plans refused with the file and the reason.

use crate::common::{temp, tscx};

fn compiled(name: &str, spec: &str, extra: &[&str]) -> String {
    let out = temp(name).to_string_lossy().into_owned();
    let mut args = vec!["compile", spec, "--out", &out];
    args.extend_from_slice(extra);
    let (code, _, err) = tscx(&args);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("plan of"), "{err}");
    out
}

#[test]
fn a_plan_gives_the_events_of_its_spec() {
    let plan = compiled("overtaking.tscp", "examples/overtaking.tsc", &[]);
    for extra in [&[][..], &["--look-ahead", "4"][..], &["--every-frame"][..]] {
        let run = |spec: &str| {
            let mut args = vec![
                "monitor",
                spec,
                "--input",
                "tests/fixtures/overtaking-nominal.jsonl",
                "--format",
                "jsonl",
            ];
            args.extend_from_slice(extra);
            let (code, out, err) = tscx(&args);
            assert_eq!(code, 0, "{err}");
            out
        };
        let (from_spec, from_plan) = (run("examples/overtaking.tsc"), run(&plan));
        assert!(from_spec.lines().count() > 10, "{extra:?}");
        assert_eq!(from_plan, from_spec, "{extra:?}");
    }
    // The look-ahead's model predictions come from the plan's "what comes next".
    let (_, out, _) = tscx(&[
        "monitor",
        &plan,
        "--input",
        "tests/fixtures/overtaking-nominal.jsonl",
        "--look-ahead",
        "4",
    ]);
    assert!(
        out.contains(r#""event":"predict""#) && out.contains(r#""kind":"model""#),
        "{out}"
    );
}

#[test]
fn a_plan_runs_wherever_a_spec_does() {
    let plan = compiled(
        "params.tscp",
        "builtin:overtaking",
        &["--param", "safe_dist=30"],
    );
    let report = temp("plan-report.html").to_string_lossy().into_owned();
    let (code, _, err) = tscx(&[
        "report",
        &plan,
        "--input",
        "tests/fixtures/overtaking-nominal.jsonl",
        "--out",
        &report,
    ]);
    assert_eq!(code, 0, "{err}");
    let (code, out, err) = tscx(&["demo", "--headless", "--spec", &plan]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("summary of scenario"), "{out}");
    let (code, out, err) = tscx(&[
        "frames",
        &plan,
        "--input",
        "tests/fixtures/overtaking-nominal.jsonl",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(out.lines().count() > 100);
    // Its parameters are its own: the spec's default would give other events.
    let events = |spec: &str, params: &[&str]| {
        let mut args = vec![
            "monitor",
            spec,
            "--input",
            "tests/fixtures/overtaking-nominal.jsonl",
        ];
        args.extend_from_slice(params);
        tscx(&args).1
    };
    assert_eq!(
        events(&plan, &[]),
        events("builtin:overtaking", &["--param", "safe_dist=30"])
    );
    let (code, _, err) = tscx(&["monitor", &plan, "--param", "safe_dist=20", "--input", "-"]);
    assert_eq!(code, 2);
    assert!(err.contains("fixed when it was compiled"), "{err}");
}

#[test]
fn damaged_foreign_and_misnamed_plans_are_refused() {
    let plan = compiled("damaged.tscp", "examples/overtaking.tsc", &[]);
    let mut bytes = std::fs::read(&plan).expect("plan");
    let n = bytes.len();
    bytes[n / 2] ^= 1;
    std::fs::write(&plan, &bytes).expect("damaged");
    let (code, out, err) = tscx(&[
        "monitor",
        &plan,
        "--input",
        "tests/fixtures/overtaking-nominal.jsonl",
    ]);
    assert_eq!(code, 2);
    assert!(out.is_empty());
    assert!(err.contains(&plan) && err.contains("checksum"), "{err}");

    let not_a_plan = temp("events.tscp");
    std::fs::write(&not_a_plan, "{}\n").expect("written");
    let (code, _, err) = tscx(&["monitor", &not_a_plan.to_string_lossy(), "--input", "-"]);
    assert_eq!(code, 2);
    assert!(err.contains("does not begin as a plan does"), "{err}");

    let (code, _, err) = tscx(&["compile", "examples/overtaking.tsc", "--out", "x.plan"]);
    assert_eq!(code, 2);
    assert!(err.contains(".tscp"), "{err}");
    let (code, _, err) = tscx(&[
        "compile",
        "examples/overtaking.tsc",
        "--emit",
        "c",
        "--out",
        "x.tscp",
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("--emit takes plan"), "{err}");
    let (code, _, err) = tscx(&["compile", "examples/overtaking.tsc"]);
    assert_eq!(code, 2);
    assert!(err.contains("--out"), "{err}");
    // A spec with errors is refused as check refuses it, and no plan is written.
    let bad = temp("bad.tsc");
    std::fs::write(&bad, "class Car {\n  pos: vec2\n").expect("written");
    let out = temp("bad.tscp");
    let (code, _, err) = tscx(&[
        "compile",
        &bad.to_string_lossy(),
        "--out",
        &out.to_string_lossy(),
    ]);
    assert_eq!(code, 1, "{err}");
    assert!(!out.exists());
}

#[test]
fn a_plan_whose_spec_changed_is_refused_until_compiled_again() {
    let spec = temp("edited.tsc");
    let text = std::fs::read_to_string(crate::common::root().join("examples/overtaking.tsc"))
        .expect("case study");
    std::fs::write(&spec, &text).expect("written");
    let spec = spec.to_string_lossy().into_owned();
    let plan = compiled("edited.tscp", &spec, &[]);
    std::fs::write(
        &spec,
        text.replace("param safe_dist = 20 m", "param safe_dist = 22 m"),
    )
    .expect("edited");
    let args = [
        "monitor",
        &plan,
        "--input",
        "tests/fixtures/overtaking-nominal.jsonl",
    ];
    let (code, _, err) = tscx(&args);
    assert_eq!(code, 2);
    assert!(
        err.contains("has changed since") && err.contains("tscx compile"),
        "{err}"
    );
    compiled("edited.tscp", &spec, &[]);
    assert_eq!(tscx(&args).0, 0);
}
