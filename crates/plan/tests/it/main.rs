//! Plans: written and read back, refused when damaged, of another version, or no longer
//! the spec's; run without a solver.

use std::cell::Cell;

use tscx_model::{Model, NodeId};
use tscx_plan::{format, open, Facts, Plan, PlanError, Solver};

/// Facts as a solver would give them, made up from the model's shape, counting calls.
struct Counting(Cell<usize>);

impl Solver for Counting {
    fn facts(&self, model: &Model) -> Facts {
        self.0.set(self.0.get() + 1);
        let n = model.explanations.len();
        Facts {
            implied: (0..n).map(|e| (e, NodeId(e % model.nodes.len()))).collect(),
            next: (0..n).map(|e| vec![(e + 1) % n]).collect(),
        }
    }
}

/// A solver that must not be asked.
struct Never;

impl Solver for Never {
    fn facts(&self, _: &Model) -> Facts {
        panic!("a plan was run through the solver")
    }
}

fn temp(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("tscx-plan-{}", std::process::id()));
    std::fs::create_dir_all(&d).expect("temp dir");
    d.join(name)
}

fn plan_of(spec: &str, params: &[(String, String)]) -> Plan {
    let solver = Counting(Cell::new(0));
    let run = open(spec, params, Some(&solver)).expect("the spec runs");
    assert_eq!(solver.0.get(), 1, "a spec's facts are decided once");
    Plan::new(&run, spec, params)
}

fn write(plan: &Plan, name: &str) -> String {
    let p = temp(name);
    std::fs::write(&p, plan.to_bytes()).expect("plan written");
    p.to_string_lossy().into_owned()
}

#[test]
fn a_plan_reads_back_as_written_and_runs_the_same_model_without_the_solver() {
    for m in tscx_library::MODELS {
        let spec = format!("builtin:{}", m.name);
        let plan = plan_of(&spec, &[]);
        let bytes = plan.to_bytes();
        assert_eq!(&bytes[..8], format::MAGIC);
        let back = Plan::from_bytes("p.tscp", &bytes).expect("it reads back");
        assert_eq!(back, plan, "{spec}");
        let path = write(&plan, &format!("{}.tscp", m.name));
        let run = open(&path, &[], Some(&Never)).expect("the plan runs");
        assert!(run.from_plan);
        assert_eq!(run.facts, plan.facts);
        let direct = open(&spec, &[], None).expect("the spec runs");
        assert_eq!(
            tscx_plan::model_hash(&run.model),
            tscx_plan::model_hash(&direct.model)
        );
        assert_eq!(run.file.text(), m.spec);
    }
}

#[test]
fn every_truncation_and_every_flipped_byte_is_refused() {
    let plan = plan_of("builtin:overtaking", &[]);
    let bytes = plan.to_bytes();
    for n in 0..bytes.len() {
        match Plan::from_bytes("p.tscp", &bytes[..n]) {
            Err(PlanError::Damaged { message, .. }) => assert!(!message.is_empty()),
            other => panic!("{n} bytes of {}: {other:?}", bytes.len()),
        }
    }
    // Every byte after the magic is covered by the checksum, the format number and the
    // checksum itself too.
    for i in 8..bytes.len() {
        let mut b = bytes.clone();
        b[i] ^= 0x20;
        assert!(
            matches!(
                Plan::from_bytes("p.tscp", &b),
                Err(PlanError::Damaged { .. })
            ),
            "byte {i} flipped"
        );
    }
    let e = Plan::from_bytes("drive.jsonl", b"{\"t\": 0.0}").expect_err("not a plan");
    assert!(
        e.to_string().starts_with("drive.jsonl: not a usable plan"),
        "{e}"
    );
}

#[test]
fn a_plan_of_another_format_or_tscx_version_is_refused_with_both_versions() {
    let plan = plan_of("builtin:overtaking", &[]);
    let mut b = plan.to_bytes();
    b[8..12].copy_from_slice(&7u32.to_le_bytes());
    // A plan of format 7 as its writer would close it: the checksum over its bytes.
    let n = b.len() - 8;
    let sum = tscx_plan::fnv1a(&b[..n]);
    b[n..].copy_from_slice(&sum.to_le_bytes());
    let e = Plan::from_bytes("old.tscp", &b).expect_err("format 7");
    assert!(matches!(e, PlanError::Version { .. }), "{e:?}");
    assert!(
        e.to_string().contains("format 7") && e.to_string().contains("format 1"),
        "{e}"
    );

    let other = Plan {
        tscx_version: "0.0.9".into(),
        ..plan.clone()
    };
    let e = Plan::from_bytes("old.tscp", &other.to_bytes()).expect_err("another tscx");
    assert!(matches!(e, PlanError::Version { .. }), "{e:?}");
    assert!(e.to_string().contains("tscx 0.0.9"), "{e}");
}

#[test]
fn a_plan_whose_spec_has_changed_is_refused_and_one_whose_spec_is_gone_runs() {
    let spec = temp("changing.tsc");
    let text = tscx_library::model("overtaking").expect("case study").spec;
    std::fs::write(&spec, text).expect("spec written");
    let spec = spec.to_string_lossy().into_owned();
    let plan = plan_of(&spec, &[]);
    let path = write(&plan, "changing.tscp");
    assert!(open(&path, &[], Some(&Never)).is_ok());

    std::fs::write(&spec, format!("{text}\n// edited\n")).expect("spec edited");
    let e = open(&path, &[], Some(&Never)).expect_err("stale");
    assert!(matches!(e, PlanError::Stale { .. }), "{e:?}");
    assert!(e.to_string().contains("has changed since"), "{e}");

    std::fs::remove_file(&spec).expect("spec removed");
    let run = open(&path, &[], Some(&Never)).expect("a plan without its spec runs");
    assert_eq!(run.file.text(), text);
}

#[test]
fn a_plan_that_this_tscx_checks_into_another_model_is_refused() {
    let plan = plan_of("builtin:overtaking", &[]);
    for tamper in [
        Plan {
            model_hash: plan.model_hash ^ 1,
            ..plan.clone()
        },
        Plan {
            layout_hash: plan.layout_hash ^ 1,
            ..plan.clone()
        },
    ] {
        let e = tamper.runnable("t.tscp").expect_err("another model");
        assert!(matches!(e, PlanError::Stale { .. }), "{e:?}");
    }
    let wrong = Plan {
        facts: Facts {
            implied: vec![(99, NodeId(0))],
            ..plan.facts.clone()
        },
        ..plan.clone()
    };
    let e = wrong.runnable("t.tscp").expect_err("facts out of range");
    assert!(matches!(e, PlanError::Damaged { .. }), "{e:?}");
}

#[test]
fn parameters_are_fixed_in_the_plan() {
    let params = vec![("safe_dist".to_string(), "30".to_string())];
    let plan = plan_of("builtin:overtaking", &params);
    let path = write(&plan, "params.tscp");
    let run = open(&path, &[], Some(&Never)).expect("runs");
    let with = open("builtin:overtaking", &params, None).expect("spec runs");
    assert_eq!(
        tscx_plan::model_hash(&run.model),
        tscx_plan::model_hash(&with.model)
    );
    let without = open("builtin:overtaking", &[], None).expect("spec runs");
    assert_ne!(
        tscx_plan::model_hash(&run.model),
        tscx_plan::model_hash(&without.model),
        "the parameter's value is part of the model"
    );
    let e = open(&path, &params, None).expect_err("params on a plan");
    assert!(e.to_string().contains("fixed when it was compiled"), "{e}");
}

#[test]
fn a_plan_remembers_the_spec_it_came_from_and_compares_only_that() {
    // A built-in is compared with the library's model, never with a file of its path.
    let plan = plan_of("builtin:overtaking", &[]);
    assert_eq!(plan.origin, "builtin:overtaking");
    assert_eq!(
        plan.spec_name, "examples/overtaking.tsc",
        "places name the library's file"
    );
    // A file by its absolute path.
    let spec = temp("origin.tsc");
    let text = tscx_library::model("overtaking").expect("case study").spec;
    std::fs::write(&spec, text).expect("written");
    let plan = plan_of(&spec.to_string_lossy(), &[]);
    let canonical = std::fs::canonicalize(&spec).expect("canonical");
    assert_eq!(plan.origin, canonical.to_string_lossy());
    let path = write(&plan, "origin.tscp");
    // What stands at that path now and is no regular file is not read.
    std::fs::remove_file(&spec).expect("removed");
    std::fs::create_dir_all(&spec).expect("a directory in its place");
    assert!(open(&path, &[], Some(&Never)).is_ok());
}
