//! Projection on a network of more than 20 km with junctions: 24 roads of 1 km (arcs and
//! clothoids, three lanes each way) linked through junctions by 30 m connecting roads.
// criterion_group! and criterion_main! define public functions without docs.
#![allow(missing_docs)]

use criterion::{black_box, criterion_group, criterion_main, Criterion, Throughput};
use tscx_map::{parse, Network};

fn network() -> Network {
    let lanes = r#"<lanes><laneSection s="0">
<left><lane id="1" type="driving"><width sOffset="0" a="3.5"/></lane><lane id="2" type="driving"><width sOffset="0" a="3.5"/></lane><lane id="3" type="driving"><width sOffset="0" a="3.5"/></lane></left>
<right><lane id="-1" type="driving"><width sOffset="0" a="3.5"/></lane><lane id="-2" type="driving"><width sOffset="0" a="3.5"/></lane><lane id="-3" type="driving"><width sOffset="0" a="3.5"/></lane></right>
</laneSection></lanes>"#;
    let (mut x, mut y, mut hdg) = (0.0f64, 0.0f64, 0.0f64);
    let mut roads = String::new();
    let mut junctions = String::new();
    for i in 0..24 {
        let k = if i % 2 == 0 {
            1.0 / 1500.0
        } else {
            -1.0 / 1500.0
        };
        let pieces = [
            (300.0, tscx_map::geometry::Kind::Line, "<line/>".to_string()),
            (
                200.0,
                tscx_map::geometry::Kind::Spiral { start: 0.0, end: k },
                format!("<spiral curvStart=\"0\" curvEnd=\"{k}\"/>"),
            ),
            (
                300.0,
                tscx_map::geometry::Kind::Arc { curvature: k },
                format!("<arc curvature=\"{k}\"/>"),
            ),
            (
                200.0,
                tscx_map::geometry::Kind::Spiral { start: k, end: 0.0 },
                format!("<spiral curvStart=\"{k}\" curvEnd=\"0\"/>"),
            ),
        ];
        let mut geoms = String::new();
        let mut s = 0.0;
        for (len, kind, xml) in pieces {
            geoms += &format!("<geometry s=\"{s}\" x=\"{x}\" y=\"{y}\" hdg=\"{hdg}\" length=\"{len}\">{xml}</geometry>");
            let g = tscx_map::geometry::Geometry {
                s,
                x,
                y,
                hdg,
                length: len,
                kind,
            };
            let e = g.pose(len);
            (x, y, hdg, s) = (e.x, e.y, e.hdg, s + len);
        }
        let (pred, succ) = (
            format!("<predecessor elementType=\"junction\" elementId=\"j{i}\"/>"),
            format!(
                "<successor elementType=\"junction\" elementId=\"j{}\"/>",
                i + 1
            ),
        );
        roads += &format!("<road id=\"r{i}\" length=\"{s}\" junction=\"-1\"><link>{}{succ}</link><planView>{geoms}</planView>{lanes}</road>\n", if i > 0 { pred } else { String::new() });
        // The connecting road across the next junction.
        roads += &format!(
            "<road id=\"c{i}\" length=\"30\" junction=\"j{}\"><link><predecessor elementType=\"road\" elementId=\"r{i}\" contactPoint=\"end\"/><successor elementType=\"road\" elementId=\"r{}\" contactPoint=\"start\"/></link><planView><geometry s=\"0\" x=\"{x}\" y=\"{y}\" hdg=\"{hdg}\" length=\"30\"><line/></geometry></planView>{lanes}</road>\n",
            i + 1,
            i + 1
        );
        junctions += &format!("<junction id=\"j{}\"><connection id=\"0\" incomingRoad=\"r{i}\" connectingRoad=\"c{i}\" contactPoint=\"start\"/></junction>\n", i + 1);
        x += 30.0 * hdg.cos();
        y += 30.0 * hdg.sin();
    }
    let text =
        format!("<OpenDRIVE><header revMajor=\"1\" revMinor=\"6\"/>{roads}{junctions}</OpenDRIVE>");
    Network::new(parse("bench.xodr", &text).expect("the generated map parses"))
        .expect("the generated map indexes")
}

fn projection(c: &mut Criterion) {
    let net = network();
    assert!(net.length > 20_000.0, "{} m", net.length);
    // Points in every lane along the whole network.
    let mut points = Vec::new();
    for r in 0..net.road_count() {
        let len = net.road(r).length;
        for k in 0..200 {
            let s = len * (k as f64 + 0.5) / 200.0;
            let t = -9.0 + 18.0 * ((k * 7919) % 100) as f64 / 100.0;
            points.push(net.to_map(r, s, t));
        }
    }
    let mut g = c.benchmark_group("map");
    g.throughput(Throughput::Elements(1));
    g.bench_function("locate_one_object_24_km_with_junctions", |b| {
        let mut next = points.iter().cycle();
        b.iter(|| {
            let Some(&(x, y)) = next.next() else { return };
            black_box(net.locate(x, y));
        })
    });
    g.finish();
}

criterion_group!(benches, projection);
criterion_main!(benches);
