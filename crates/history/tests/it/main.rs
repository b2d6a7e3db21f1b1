//! The history on real SQLite files: recording simulated drives, the summary against the
//! aggregate of the event streams, recurrence and presentation, migration from the first
//! schema, two writers, damaged files.

#![allow(missing_docs)]

mod files;
mod record;

use std::sync::atomic::{AtomicU32, Ordering};

use tscx_history::{Bands, DriveInfo, Policy, Recorder, Store};
use tscx_model::{load, Model, SourceFile};
use tscx_monitor::{Event, Kind, Monitor, Options, SlotFrame};

/// A fresh path in the temporary directory (removed first, with its WAL files).
pub fn temp(name: &str) -> String {
    static N: AtomicU32 = AtomicU32::new(0);
    let n = N.fetch_add(1, Ordering::Relaxed);
    let p = std::env::temp_dir().join(format!(
        "tscx-history-{}-{n}-{name}.sqlite",
        std::process::id()
    ));
    let p = p.to_string_lossy().into_owned();
    for suffix in ["", "-wal", "-shm"] {
        let _ = std::fs::remove_file(format!("{p}{suffix}"));
    }
    p
}

pub fn spec(name: &str) -> (Model, &'static str) {
    let m = tscx_library::model(name).expect("a library model");
    let checked = load(&SourceFile::new(m.path, m.spec));
    (checked.model.expect("the spec checks"), m.spec)
}

pub fn info(spec_name: &str, text: &str, source: &str) -> DriveInfo {
    DriveInfo {
        source: source.to_string(),
        spec_name: spec_name.to_string(),
        spec_text: text.to_string(),
        options: serde_json::json!({}),
    }
}

/// Simulate `scenario`, monitor it and record it into `store`: the events as the
/// recorder annotated them.
pub fn drive(
    store: &mut Store,
    model_name: &str,
    scenario: &str,
    seed: Option<u64>,
    policy: Policy,
) -> Vec<Event> {
    let (model, text) = spec(model_name);
    let scenario = tscx_sim::Scenario::builtin(scenario).expect("a built-in scenario");
    let mut monitor = Monitor::new(&model, Options::default()).expect("compiles");
    let layout = monitor.layout().clone();
    let mut rec = Recorder::new(
        store,
        &info(model_name, text, &format!("simulator:{}", scenario.name)),
        &model,
        &layout,
        Bands::default(),
        policy,
    )
    .expect("a drive starts");
    let (mut sf, mut events): (SlotFrame, Vec<Event>) = Default::default();
    let mut all = Vec::new();
    for f in tscx_sim::run(&scenario, seed) {
        sf.fill(&layout, &f).expect("a frame of the model");
        events.clear();
        monitor.step(&sf, &mut events);
        rec.step(Some(&sf), &mut events).expect("recorded");
        all.extend(events.iter().cloned());
    }
    events.clear();
    monitor.finish(&mut events);
    rec.step(None, &mut events).expect("recorded");
    all.extend(events);
    rec.finish().expect("finished");
    all
}

/// The aggregate of event streams, computed from the events alone: per explanation,
/// (occurrences, expectable, unexpectable, none, sorted lead times, manoeuvres).
#[derive(Debug, Default, PartialEq)]
pub struct Aggregate {
    pub occurrences: u64,
    pub expectable: u64,
    pub unexpectable: u64,
    pub none: u64,
    pub lead_times: Vec<f64>,
    pub manoeuvres: Vec<(String, String, u64)>,
}

pub fn aggregate(streams: &[Vec<Event>]) -> std::collections::BTreeMap<String, Aggregate> {
    let mut out: std::collections::BTreeMap<String, Aggregate> = Default::default();
    for e in streams.iter().flatten() {
        let Some(name) = &e.explanation else { continue };
        match e.kind {
            Kind::Enter => out.entry(name.clone()).or_default().occurrences += 1,
            Kind::Outcome => {
                let a = out.entry(name.clone()).or_default();
                let kind = e.outcome.map_or("none", |k| k.name());
                match kind {
                    "expectable" => a.expectable += 1,
                    "unexpectable" => a.unexpectable += 1,
                    _ => a.none += 1,
                }
                if let Some(l) = e.lead_time {
                    a.lead_times.push(l);
                }
                if let Some(m) = &e.manoeuvre {
                    match a.manoeuvres.iter_mut().find(|x| &x.0 == m && x.1 == kind) {
                        Some(x) => x.2 += 1,
                        None => a.manoeuvres.push((m.clone(), kind.to_string(), 1)),
                    }
                }
            }
            _ => {}
        }
    }
    for a in out.values_mut() {
        a.lead_times.sort_by(f64::total_cmp);
        a.manoeuvres.sort();
    }
    out
}

/// The summary of a history in the aggregate's terms (explanations that occurred or
/// had an outcome).
pub fn summary_aggregate(store: &mut Store) -> std::collections::BTreeMap<String, Aggregate> {
    let mut out: std::collections::BTreeMap<String, Aggregate> = Default::default();
    for s in tscx_history::query::summary(store).expect("a summary") {
        if s.occurrences == 0 && s.expectable + s.unexpectable + s.none == 0 {
            continue;
        }
        // Specs that share an explanation's name are merged, as the streams' aggregate does.
        let a = out.entry(s.explanation.clone()).or_default();
        a.occurrences += s.occurrences;
        a.expectable += s.expectable;
        a.unexpectable += s.unexpectable;
        a.none += s.none;
        a.lead_times.extend(&s.lead_times);
        for m in &s.manoeuvres {
            match a.manoeuvres.iter_mut().find(|x| x.0 == m.0 && x.1 == m.1) {
                Some(x) => x.2 += m.2,
                None => a.manoeuvres.push(m.clone()),
            }
        }
    }
    for a in out.values_mut() {
        a.lead_times.sort_by(f64::total_cmp);
        a.manoeuvres.sort();
    }
    out
}
