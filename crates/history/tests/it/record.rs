//! Recording drives: the summary equals the aggregate of the event streams; recurrence
//! and presentation follow the history and the policy.

use proptest::prelude::*;
use tscx_history::{query, Bands, Policy, Presentation, Recorder, Store};
use tscx_monitor::{Event, Kind, OutcomeKind};

use crate::{aggregate, drive, info, spec, summary_aggregate, temp};

#[test]
fn three_drives_give_a_summary_that_matches_their_event_streams() {
    let path = temp("three");
    let mut store = Store::open(&path).expect("a new history");
    let streams: Vec<Vec<Event>> = ["overtaking", "abort", "overtake-right"]
        .iter()
        .map(|s| drive(&mut store, "overtaking", s, None, Policy::default()))
        .collect();
    let want = aggregate(&streams);
    assert!(want.values().any(|a| a.unexpectable > 0), "{want:?}");
    assert_eq!(summary_aggregate(&mut store), want);
    // Every explanation of the spec is in the summary, also those never entered, and
    // each has its sentence.
    let (model, _) = spec("overtaking");
    let summary = query::summary(&mut store).expect("a summary");
    assert_eq!(summary.len(), model.explanations.len());
    for s in &summary {
        let sentence = s.sentence();
        assert!(sentence.contains(&s.explanation), "{sentence}");
        if s.occurrences > 0 {
            assert!(
                sentence.starts_with(&format!("In {} of {}", s.expectable, s.occurrences))
                    || sentence.starts_with("In none of"),
                "{sentence}"
            );
        }
    }
    // The drives table: three finished drives, with their frames.
    let drives = query::drives(&mut store).expect("drives");
    assert_eq!(drives.rows.len(), 3);
    for r in &drives.rows {
        assert_eq!(r[7], serde_json::json!(true));
        assert!(r[5].as_i64().unwrap_or(0) > 100, "{r:?}");
    }
    // The events listing has one enter per enter event, and the unexpectable filter
    // finds exactly the unexpectable outcomes.
    let all = query::events(&mut store, &query::EventFilter::default()).expect("events");
    let enters = streams
        .iter()
        .flatten()
        .filter(|e| e.kind == Kind::Enter)
        .count();
    assert_eq!(all.rows.iter().filter(|r| r[2] == "enter").count(), enters);
    let bad = query::events(
        &mut store,
        &query::EventFilter {
            kind: Some("unexpectable".into()),
            ..Default::default()
        },
    )
    .expect("events");
    let unexpectable = (streams.iter().flatten())
        .filter(|e| e.outcome == Some(OutcomeKind::Unexpectable))
        .count();
    assert_eq!(bad.rows.len(), unexpectable);
}

#[test]
fn later_occurrences_carry_their_recurrence_and_the_policy_chooses_their_form() {
    let path = temp("recurrence");
    let mut store = Store::open(&path).expect("a new history");
    let policy = Policy {
        full_first: 2,
        suppress_within: 0.0,
    };
    let first = drive(&mut store, "overtaking", "overtaking", None, policy);
    let second = drive(&mut store, "overtaking", "overtaking", None, policy);
    let third = drive(&mut store, "overtaking", "overtaking", None, policy);
    let enters = |s: &[Event]| -> Vec<Event> {
        s.iter()
            .filter(|e| e.kind == Kind::Enter)
            .cloned()
            .collect()
    };
    let (first, second, third) = (enters(&first), enters(&second), enters(&third));
    assert!(!first.is_empty());
    assert_eq!(first.len(), second.len());
    for e in &first {
        assert!(e.recurrence.is_none(), "{e:?}");
        assert_eq!(e.presentation, Some(Presentation::Full));
    }
    for e in &second {
        let r = e.recurrence.as_ref().expect("a recurrence");
        assert_eq!(r.before, 1);
        assert_eq!(r.last_drive, 1);
        // Drives recorded faster than real time lie end to end on the occurrence clock.
        assert!(r.ago >= 30.0, "{r:?}");
        assert_eq!(r.then, Some(OutcomeKind::Expectable), "{e:?}");
        assert!(r.then_manoeuvre.is_some());
        assert_eq!(
            e.presentation,
            Some(Presentation::Full),
            "full the first 2 times"
        );
        assert!(e.to_json()["recurrence"]["before"] == 1);
    }
    for e in &third {
        let r = e.recurrence.as_ref().expect("a recurrence");
        assert_eq!((r.before, r.last_drive), (2, 2));
        assert_eq!(e.presentation, Some(Presentation::Short));
        assert_eq!(e.to_json()["presentation"], "short");
    }
    // Within the quiet time the repetition is suppressed.
    let quiet = Policy {
        full_first: 1,
        suppress_within: 1e6,
    };
    let fourth = drive(&mut store, "overtaking", "overtaking", None, quiet);
    for e in enters(&fourth) {
        assert_eq!(e.presentation, Some(Presentation::Suppressed));
    }
    // The history says which form each occurrence was shown in.
    let d = query::explanation(
        &mut store,
        &first[0].explanation.clone().unwrap_or_default(),
    )
    .expect("the explanation");
    let forms: Vec<&str> = d
        .occurrences
        .rows
        .iter()
        .filter_map(|r| r[3].as_str())
        .collect();
    assert_eq!(forms, ["full", "full", "short", "suppressed"]);
}

#[test]
fn the_policy_decides_by_count_and_time() {
    let p = Policy {
        full_first: 3,
        suppress_within: 10.0,
    };
    assert_eq!(p.decide(0, None), Presentation::Full);
    assert_eq!(p.decide(1, Some(5.0)), Presentation::Suppressed);
    assert_eq!(p.decide(2, Some(50.0)), Presentation::Full);
    assert_eq!(p.decide(3, Some(50.0)), Presentation::Short);
    assert_eq!(p.decide(3, Some(10.0)), Presentation::Suppressed);
}

#[test]
fn bands_make_situations_similar_and_refuse_unknown_keys() {
    let (model, _) = spec("overtaking");
    let layout = tscx_model::layout::Layout::new(&model);
    let keys = tscx_history::Keys::new(&model, &layout);
    // The case study's approach names its distance line and both speeds.
    let i = (model.explanations.iter())
        .position(|e| model.situations[e.context.0].name == "S1")
        .expect("S1");
    let names: Vec<&str> = keys.of[i].iter().map(|k| k.name.as_str()).collect();
    assert!(names.contains(&"distance.ego.other"), "{names:?}");
    assert!(
        names.contains(&"ego.v") && names.contains(&"other.v"),
        "{names:?}"
    );
    let e = model.explanations[i].name.clone();
    let vals = |d: f64| -> Vec<(String, f64)> {
        (keys.of[i].iter())
            .map(|k| {
                let v = match k.name.as_str() {
                    "distance.ego.other" => d,
                    "ego.v" => 30.0,
                    _ => 20.0,
                };
                (k.name.clone(), v)
            })
            .collect()
    };
    let b = Bands::default();
    assert_eq!(
        b.signature(&e, &keys.of[i], &vals(31.0)),
        b.signature(&e, &keys.of[i], &vals(39.0))
    );
    assert_ne!(
        b.signature(&e, &keys.of[i], &vals(31.0)),
        b.signature(&e, &keys.of[i], &vals(41.0))
    );
    let mut wide = Bands::default();
    wide.push(&format!("{e}:distance.ego.other=100"))
        .expect("an entry");
    wide.check(&model, &keys).expect("known names");
    assert_eq!(
        wide.signature(&e, &keys.of[i], &vals(31.0)),
        wide.signature(&e, &keys.of[i], &vals(41.0))
    );
    let mut off = Bands::default();
    off.push("distance.ego.other=off").expect("an entry");
    assert!(!off
        .signature(&e, &keys.of[i], &vals(31.0))
        .contains("distance"));
    for bad in ["distance.ego.other", "x=0", "x=-1", ":x=1"] {
        assert!(Bands::default().push(bad).is_err(), "{bad}");
    }
    let mut unknown = Bands::default();
    unknown.push("distanse.ego.other=5").expect("read");
    let err = unknown.check(&model, &keys).expect_err("an unknown key");
    assert!(
        err.message.contains("did you mean `distance.ego.other`"),
        "{}",
        err.message
    );
    let mut unknown = Bands::default();
    unknown.push("nosuch:ego.v=5").expect("read");
    assert!(unknown.check(&model, &keys).is_err());
}

/// A synthetic stream: episodes of (explanation, outcome, manoeuvre, lead time), some
/// with an uncovered stretch after them and some outcomes without an entry.
fn stream(episodes: &[(usize, u8, usize, f64, bool, bool)]) -> Vec<Event> {
    let (model, _) = spec("overtaking");
    let mut out = Vec::new();
    let mut t = 0.0;
    for &(ex, kind, m, lead, gap, entered) in episodes {
        let x = &model.explanations[ex % model.explanations.len()];
        let ev = |kind: Kind, t: f64| {
            let mut e = Event::new(kind, Some(t), 0);
            e.explanation = Some(x.name.clone());
            e.context = Some(model.situations[x.context.0].name.clone());
            e.binding = vec![("other".into(), "van".into())];
            e
        };
        if entered {
            out.push(ev(Kind::Enter, t));
        }
        t += 1.0;
        if entered {
            out.push(ev(Kind::Leave, t));
        }
        let mut o = ev(Kind::Outcome, t + 0.5);
        let (k, list) = match kind % 3 {
            0 => (OutcomeKind::Expectable, &x.expectable),
            1 => (OutcomeKind::Unexpectable, &x.unexpectable),
            _ => (OutcomeKind::None, &x.expectable),
        };
        o.outcome = Some(k);
        if k != OutcomeKind::None && !list.is_empty() {
            o.manoeuvre = Some(model.manoeuvres[list[m % list.len()].0].name.clone());
            o.lead_time = Some(lead);
        }
        out.push(o);
        t += 1.0;
        if gap {
            out.push(Event::new(Kind::Uncovered, Some(t), 0));
            t += 2.0;
            out.push(Event::new(Kind::Covered, Some(t), 0));
        }
    }
    out
}

fn record_stream(store: &mut Store, events: &[Event]) -> Vec<Event> {
    let (model, text) = spec("overtaking");
    let layout = tscx_model::layout::Layout::new(&model);
    let mut rec = Recorder::new(
        store,
        &info("overtaking", text, "synthetic"),
        &model,
        &layout,
        Bands::default(),
        Policy::default(),
    )
    .expect("a drive starts");
    let mut out = Vec::new();
    for e in events {
        let mut one = vec![e.clone()];
        rec.step(None, &mut one).expect("recorded");
        out.extend(one);
    }
    rec.finish().expect("finished");
    out
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    /// The summary of synthetic streams equals their aggregate, quantiles included.
    #[test]
    fn the_summary_of_synthetic_streams_is_their_aggregate(
        drives in prop::collection::vec(
            prop::collection::vec((0usize..8, 0u8..3, 0usize..4, 0.0f64..12.0, any::<bool>(), prop::bool::weighted(0.9)), 0..12),
            1..4,
        )
    ) {
        let path = temp("synthetic");
        let mut store = Store::open(&path).expect("a new history");
        let streams: Vec<Vec<Event>> = drives.iter().map(|d| record_stream(&mut store, &stream(d))).collect();
        let want = aggregate(&streams);
        let got = summary_aggregate(&mut store);
        prop_assert_eq!(&got, &want);
        for s in query::summary(&mut store).expect("a summary") {
            let (p5, p50, p95) = s.lead_time_quantiles();
            let lt = &want.get(&s.explanation).map(|a| a.lead_times.clone()).unwrap_or_default();
            prop_assert_eq!(p50, query::quantile(lt, 0.5));
            if let (Some(a), Some(b), Some(c)) = (p5, p50, p95) {
                prop_assert!(a <= b && b <= c);
                prop_assert!(lt.first().is_some_and(|f| *f <= a) && lt.last().is_some_and(|l| c <= *l));
            }
        }
        // Uncovered stretches: as many as the streams opened, each closed.
        let events = query::events(&mut store, &query::EventFilter::default()).expect("events");
        let opened = streams.iter().flatten().filter(|e| e.kind == Kind::Uncovered).count();
        prop_assert_eq!(events.rows.iter().filter(|r| r[2] == "uncovered").count(), opened);
        prop_assert_eq!(events.rows.iter().filter(|r| r[2] == "covered").count(), opened);
        let left = streams.iter().flatten().filter(|e| e.kind == Kind::Leave).count();
        prop_assert_eq!(events.rows.iter().filter(|r| r[2] == "leave").count(), left);
        drop(store);
        let _ = std::fs::remove_file(&path);
    }

    /// Simulated drives of the library's models, with noise: the summary is the
    /// aggregate of the monitor's event streams.
    #[test]
    fn the_summary_of_simulated_drives_is_their_aggregate(
        picks in prop::collection::vec((0usize..64, prop::option::of(0u64..1000)), 1..4)
    ) {
        let path = temp("simulated");
        let mut store = Store::open(&path).expect("a new history");
        let mut streams = Vec::new();
        for (pick, seed) in picks {
            let cases: Vec<(&str, &str)> = (tscx_library::MODELS.iter())
                .flat_map(|m| m.cases.iter().filter(|c| c.debounce == 0.0).map(|c| (m.name, c.scenario)))
                .collect();
            let (m, s) = cases[pick % cases.len()];
            streams.push(drive(&mut store, m, s, seed, Policy::default()));
        }
        let want = aggregate(&streams);
        prop_assert_eq!(summary_aggregate(&mut store), want);
        drop(store);
        let _ = std::fs::remove_file(&path);
    }
}

#[test]
fn quantiles_interpolate_between_ranks() {
    assert_eq!(query::quantile(&[], 0.5), None);
    assert_eq!(query::quantile(&[3.0], 0.05), Some(3.0));
    assert_eq!(query::quantile(&[1.0, 2.0, 3.0, 4.0], 0.5), Some(2.5));
    let v: Vec<f64> = (0..=100).map(f64::from).collect();
    assert_eq!(query::quantile(&v, 0.05), Some(5.0));
    assert_eq!(query::quantile(&v, 0.95), Some(95.0));
}
