//! The analysis on the case study, overlap checking of 200 contexts pairwise (19,900
//! pairs), and of contexts that all overlap (findings streamed). Figures in the README.
// criterion_group! and criterion_main! define public functions without docs.
#![allow(missing_docs)]

use criterion::{criterion_group, criterion_main, Criterion};
use tscx_analysis::{analyse, analyse_each, Kind, Options};
use tscx_model::{Model, SourceFile};

fn load(name: &str, text: &str) -> Model {
    let checked = tscx_model::load(&SourceFile::new(name, text));
    checked.model.expect("the benchmark spec checks")
}

/// 200 contexts: ego in one of two lanes, the other car in a 5 m band of distance ahead.
/// Neighbouring bands share their boundary (≤ then ≥), so 198 pairs overlap.
pub fn many_contexts(n: usize) -> String {
    let mut s = String::from(
        "class Car { pos: vec2 [m]  v: real [m/s]  invariant v >= 0 }
class DoubleLane { yR, yM, yL: real [m]  lane right = yR .. yM  lane left = yM .. yL  invariant yR < yM < yL }
ego: Car
role other: Car
role lane: DoubleLane
manoeuvre keep = node { ego in lane right }
manoeuvre leave = node { ego in lane left }
",
    );
    for k in 0..n {
        let lane = if k % 2 == 0 { "right" } else { "left" };
        let lo = 5 * (k / 2);
        s.push_str(&format!(
            "situation C{k} {{ ego in lane {lane}  other in lane right  distance ego -> other >= {lo} m  distance ego -> other <= {} m }}\n\
             explanation e{k} {{ context C{k}  expectable keep  unexpectable leave }}\n",
            lo + 5
        ));
    }
    s
}

fn bench(c: &mut Criterion) {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../../");
    let example = load(
        "overtaking.tsc",
        &std::fs::read_to_string(format!("{root}examples/overtaking.tsc")).expect("example"),
    );
    let annex = load(
        "paper-as-printed.tsc",
        &std::fs::read_to_string(format!("{root}tests/fixtures/paper-as-printed.tsc"))
            .expect("annex"),
    );
    let mut g = c.benchmark_group("analysis");
    g.sample_size(10);
    g.bench_function("case study (example), all checks", |b| {
        b.iter(|| analyse(&example, &Options::default()))
    });
    g.bench_function("case study (printed annex), all checks", |b| {
        b.iter(|| analyse(&annex, &Options::default()))
    });
    let many = load("many.tsc", &many_contexts(200));
    let overlap_only = Options {
        checks: vec![Kind::Overlap],
        ..Options::default()
    };
    g.bench_function("200 contexts, overlap pairwise", |b| {
        b.iter(|| {
            let a = analyse(&many, &overlap_only);
            assert_eq!(a.findings.len(), 198);
            a
        })
    });
    // Every pair overlaps: the findings grow with the square of the contexts, and are
    // handed on as found, none kept (the memory of `tscx check` stays flat).
    for n in [50, 100] {
        let all = load("all.tsc", &mutually_overlapping(n));
        g.bench_function(
            format!("{n} mutually overlapping contexts, findings streamed"),
            |b| {
                b.iter(|| {
                    let mut count = 0usize;
                    analyse_each(&all, &overlap_only, &mut |_| count += 1);
                    assert_eq!(count, n * (n - 1) / 2);
                    count
                })
            },
        );
    }
    g.finish();
}

/// `n` contexts that all hold when the other car is 20 m to 30 m ahead in ego's lane.
pub fn mutually_overlapping(n: usize) -> String {
    let mut s = many_contexts(0);
    for k in 0..n {
        s.push_str(&format!(
            "situation A{k} {{ ego in lane right  other in lane right  distance ego -> other >= {} m  distance ego -> other <= {} m }}\n\
             explanation a{k} {{ context A{k}  expectable keep  unexpectable leave }}\n",
            k % 10,
            30 + k % 10
        ));
    }
    s
}

criterion_group!(benches, bench);
criterion_main!(benches);
