//! Every model of the library holds what it declares: its spec checks and the analysis
//! finds nothing even when strict, and each scenario, simulated and monitored, gives
//! exactly the outcomes listed for it.

use tscx_library::MODELS;
use tscx_model::{load, Model, SourceFile};
use tscx_monitor::{Event, Kind, Monitor, Options, SlotFrame};

fn spec(m: &tscx_library::Model) -> Model {
    let checked = load(&SourceFile::new(m.path, m.spec));
    assert!(
        checked.diagnostics.is_empty(),
        "{}: {:?}",
        m.path,
        checked.diagnostics
    );
    checked.model.expect("the spec checks")
}

#[test]
fn every_spec_is_clean_under_the_strict_analysis() {
    for m in MODELS {
        let model = spec(m);
        let options = tscx_analysis::Options {
            strict: true,
            ..tscx_analysis::Options::default()
        };
        let a = tscx_analysis::analyse(&model, &options);
        let found: Vec<&str> = a.findings.iter().map(|f| f.message.as_str()).collect();
        assert!(found.is_empty(), "{}: {found:#?}", m.name);
        assert!(a.skipped.is_empty(), "{}: {:?}", m.name, a.skipped);
    }
}

#[test]
fn every_scenario_gives_the_outcomes_its_model_declares() {
    assert!(MODELS.len() >= 2);
    for m in MODELS {
        let model = spec(m);
        assert!(!m.cases.is_empty(), "{} has no scenario", m.name);
        for c in m.cases {
            let scenario = tscx_sim::Scenario::builtin(c.scenario)
                .unwrap_or_else(|| panic!("no built-in scenario `{}`", c.scenario));
            let options = Options {
                debounce: c.debounce,
                hysteresis: c.hysteresis,
                exact: c.hysteresis > 0.0,
                ..Options::default()
            };
            let mut monitor = Monitor::new(&model, options).expect("compiles");
            let (mut sf, mut events): (SlotFrame, Vec<Event>) = Default::default();
            let mut all = Vec::new();
            for f in tscx_sim::run(&scenario, None) {
                sf.fill(monitor.layout(), &f).expect("a frame of the model");
                monitor.step(&sf, &mut events);
                all.append(&mut events);
            }
            monitor.finish(&mut all);
            let got: Vec<(String, String, String)> = all
                .iter()
                .filter(|e| e.kind == Kind::Outcome)
                .map(|e| {
                    (
                        e.explanation.clone().unwrap_or_default(),
                        e.outcome.map(|o| o.name()).unwrap_or("").to_string(),
                        e.manoeuvre.clone().unwrap_or_default(),
                    )
                })
                .collect();
            let want: Vec<(String, String, String)> = c
                .outcomes
                .iter()
                .map(|(e, k, m)| (e.to_string(), k.to_string(), m.to_string()))
                .collect();
            assert_eq!(got, want, "{} / {}", m.name, c.scenario);
            // Ante-hoc: no manoeuvre began before its explanation was shown.
            for e in all.iter().filter(|e| e.kind == Kind::Outcome) {
                if let Some(lead) = e.lead_time {
                    assert!(lead >= 0.0, "{} / {}: {e:?}", m.name, c.scenario);
                }
            }
        }
    }
}
