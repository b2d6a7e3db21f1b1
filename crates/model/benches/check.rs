//! Checking a spec scales linearly with its size: the case study with 10,000 and with
//! 40,000 more parameters (names are looked up by hash, not by a scan per parameter).
// criterion_group! and criterion_main! define public functions without docs.
#![allow(missing_docs)]

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use tscx_model::{load, SourceFile};

fn spec(params: usize) -> String {
    let mut s = include_str!("../../../examples/overtaking.tsc").to_string();
    for i in 0..params {
        s.push_str(&format!("param p{i} = {i} m\n"));
    }
    s
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("check");
    g.sample_size(10);
    for n in [10_000, 40_000] {
        let text = spec(n);
        g.throughput(Throughput::Elements(n as u64));
        g.bench_function(format!("case study + {n} parameters"), |b| {
            b.iter(|| {
                let checked = load(&SourceFile::new("many.tsc", text.as_str()));
                assert!(checked.model.is_some());
                checked
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
