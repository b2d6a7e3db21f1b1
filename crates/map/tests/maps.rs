//! The map reader and the projection: round trips, arc lengths, chains, lanes, errors,
//! and maps written by independent tools.

use proptest::prelude::*;
use tscx_map::geometry::{Geometry, Kind};
use tscx_map::{parse, Network};

/// One road of every geometry kind, each piece starting where the last one ended, with
/// two right lanes (3.5 m and a widening one) and a left lane, and a lane offset.
fn every_geometry() -> String {
    let pieces = [
        ("line", Kind::Line, 120.0, "<line/>".to_string()),
        ("arc", Kind::Arc { curvature: 0.004 }, 150.0, "<arc curvature=\"0.004\"/>".into()),
        (
            "spiral",
            Kind::Spiral { start: 0.004, end: -0.003 },
            180.0,
            "<spiral curvStart=\"0.004\" curvEnd=\"-0.003\"/>".into(),
        ),
        (
            "poly3",
            Kind::poly3(0.0, 0.0, 0.0004, -0.000002, 90.0),
            90.0,
            "<poly3 a=\"0\" b=\"0\" c=\"0.0004\" d=\"-0.000002\"/>".into(),
        ),
        (
            "paramPoly3",
            Kind::param_poly3([0.0, 30.0, 0.0, 0.0], [0.0, 0.0, 3.0, -1.0], true, 100.0),
            0.0,
            "<paramPoly3 aU=\"0\" bU=\"30\" cU=\"0\" dU=\"0\" aV=\"0\" bV=\"0\" cV=\"3\" dV=\"-1\" pRange=\"normalized\"/>".into(),
        ),
    ];
    let (mut x, mut y, mut hdg, mut s) = (10.0, -20.0, 0.2, 0.0);
    let mut geoms = String::new();
    for (_, kind, length, xml) in pieces {
        // A normalized paramPoly3's length is its arc length: integrate it.
        // A normalized paramPoly3's length is its arc length over p ∈ [0, 1]: its table's.
        let (length, kind) = match kind {
            Kind::ParamPoly3 { u, v, table } => {
                let len = table
                    .iter()
                    .take_while(|e| e.1 <= 1.0 + 1e-12)
                    .last()
                    .unwrap()
                    .0;
                (len, Kind::param_poly3(u, v, true, len))
            }
            k => (length, k),
        };
        geoms += &format!(
            "<geometry s=\"{s}\" x=\"{x}\" y=\"{y}\" hdg=\"{hdg}\" length=\"{length}\">{xml}</geometry>\n"
        );
        let g = Geometry {
            s,
            x,
            y,
            hdg,
            length,
            kind,
        };
        let end = g.pose(length);
        (x, y, hdg, s) = (end.x, end.y, end.hdg, s + length);
    }
    format!(
        r#"<?xml version="1.0"?>
<OpenDRIVE><header revMajor="1" revMinor="6"/>
<road id="1" length="{s}" junction="-1">
<planView>
{geoms}</planView>
<lanes>
<laneOffset s="0" a="0.5" b="0" c="0" d="0"/>
<laneSection s="0">
<left><lane id="1" type="driving"><width sOffset="0" a="3.5" b="0" c="0" d="0"/></lane></left>
<center><lane id="0" type="none"/></center>
<right>
<lane id="-1" type="driving"><width sOffset="0" a="3.5" b="0" c="0" d="0"/></lane>
<lane id="-2" type="driving"><width sOffset="0" a="3.0" b="0.002" c="0" d="0"/></lane>
</right>
</laneSection>
</lanes>
</road>
</OpenDRIVE>"#
    )
}

fn network(text: &str) -> Network {
    Network::new(parse("test.xodr", text).expect("parses")).expect("indexes")
}

/// The network of [`every_geometry`], built once for all cases.
fn shared() -> &'static Network {
    static NET: std::sync::OnceLock<Network> = std::sync::OnceLock::new();
    NET.get_or_init(|| network(&every_geometry()))
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 1000, ..ProptestConfig::default() })]

    /// A point at (s, t) on a road, into map coordinates and back, comes back within a
    /// millimetre (and in the right lane).
    #[test]
    fn st_to_map_and_back_within_a_millimetre(f in 0.0..1.0f64, t in -5.99..3.99f64) {
        let net = shared();
        let len = net.road(0).length;
        let s = f * len;
        let (x, y) = net.to_map(0, s, t);
        let p = net.locate(x, y).expect("on the road");
        prop_assert!((p.s - s).abs() < 1e-3, "s {} back as {}", s, p.s);
        prop_assert!((p.t - t).abs() < 1e-3, "t {} back as {}", t, p.t);
        let want = if t > 0.5 { 1 } else if t > -3.0 { -1 } else { -2 };
        let lanes = net.lanes_at(0, s);
        let edge = lanes.iter().any(|(_, _, a, b)| (t - a).abs() < 1e-6 || (t - b).abs() < 1e-6);
        prop_assert!(edge || p.lane == want || (p.lane == -2 && t <= -3.0), "lane {} at t {}", p.lane, t);
    }

    /// The distance along the road is the reference line's arc length, integrated
    /// numerically from its map coordinates.
    #[test]
    fn along_road_distance_is_the_arc_length(a in 0.0..1.0f64, b in 0.0..1.0f64) {
        let net = shared();
        let len = net.road(0).length;
        let (s0, s1) = ((a.min(b)) * len, (a.max(b)) * len);
        let n = 4000;
        let mut arc = 0.0;
        let mut prev = net.to_map(0, s0, 0.0);
        for i in 1..=n {
            let p = net.to_map(0, s0 + (s1 - s0) * i as f64 / n as f64, 0.0);
            arc += (p.0 - prev.0).hypot(p.1 - prev.1);
            prev = p;
        }
        let (x0, y0) = net.to_map(0, s0, -1.75);
        let (x1, y1) = net.to_map(0, s1, -1.75);
        let (p0, p1) = (net.locate(x0, y0).unwrap(), net.locate(x1, y1).unwrap());
        prop_assert!(((p1.chain_s - p0.chain_s) - arc).abs() < 1e-3 + 1e-5 * arc, "{} vs {}", p1.chain_s - p0.chain_s, arc);
    }
}

#[test]
fn lanes_widen_and_points_off_the_road_are_on_none() {
    let net = network(&every_geometry());
    let lanes = net.lanes_at(0, 100.0);
    let ids: Vec<i32> = lanes.iter().map(|l| l.0).collect();
    assert_eq!(ids, [-2, -1, 1]);
    // Offset 0.5, right lanes 3.5 and 3.0 + 0.002·s, left lane 3.5.
    assert!((lanes[1].2 - 0.5).abs() < 1e-9 && (lanes[1].3 + 3.0).abs() < 1e-9);
    assert!((lanes[0].3 - (-3.0 - 3.2)).abs() < 1e-9, "{lanes:?}");
    assert!((lanes[2].3 - 4.0).abs() < 1e-9);
    let (x, y) = net.to_map(0, 100.0, 9.0);
    assert_eq!(net.locate(x, y), None);
    assert_eq!(net.locate(1e6, 1e6), None);
}

/// Three roads: 1 ends where 2 ends (2 runs backwards), 2 starts where a junction's
/// connecting road 10 leads on to road 3.
fn linked() -> String {
    r#"<OpenDRIVE><header revMajor="1" revMinor="4"/>
<road id="1" length="100" junction="-1">
  <link><successor elementType="road" elementId="2" contactPoint="end"/></link>
  <planView><geometry s="0" x="0" y="0" hdg="0" length="100"><line/></geometry></planView>
  <lanes><laneSection s="0"><right><lane id="-1" type="driving"><width sOffset="0" a="3.5"/></lane></right></laneSection></lanes>
</road>
<road id="2" length="50" junction="-1">
  <link><successor elementType="road" elementId="1" contactPoint="end"/><predecessor elementType="junction" elementId="7"/></link>
  <planView><geometry s="0" x="150" y="0" hdg="3.141592653589793" length="50"><line/></geometry></planView>
  <lanes><laneSection s="0"><left><lane id="1" type="driving"><width sOffset="0" a="3.5"/></lane></left></laneSection></lanes>
</road>
<road id="10" length="30" junction="7">
  <link><predecessor elementType="road" elementId="2" contactPoint="start"/><successor elementType="road" elementId="3" contactPoint="start"/></link>
  <planView><geometry s="0" x="150" y="0" hdg="0" length="30"><line/></geometry></planView>
  <lanes><laneSection s="0"><right><lane id="-1" type="driving"><width sOffset="0" a="3.5"/></lane></right></laneSection></lanes>
</road>
<road id="3" length="40" junction="-1">
  <link><predecessor elementType="junction" elementId="7"/></link>
  <planView><geometry s="0" x="180" y="0" hdg="0" length="40"><line/></geometry></planView>
  <lanes><laneSection s="0"><right><lane id="-1" type="driving"><width sOffset="0" a="3.5"/></lane></right></laneSection></lanes>
</road>
<junction id="7"><connection id="0" incomingRoad="2" connectingRoad="10" contactPoint="start"/></junction>
</OpenDRIVE>"#
        .to_string()
}

#[test]
fn s_continues_across_linked_roads_and_junctions() {
    let net = network(&linked());
    // Along the chain 1 → 2 (backwards) → 10 → 3, a point 1.75 m right of the line.
    let xs = [10.0, 99.0, 101.0, 149.0, 151.0, 179.0, 181.0, 219.0];
    let mut last = f64::NEG_INFINITY;
    for x in xs {
        let p = net
            .locate(x, -1.75)
            .unwrap_or_else(|| panic!("{x} on the road"));
        assert!(
            (p.chain_s - x).abs() < 1e-6,
            "x {x}: chain s {} ({p:?})",
            p.chain_s
        );
        assert!(
            (p.chain_t + 1.75).abs() < 1e-6,
            "x {x}: chain t {}",
            p.chain_t
        );
        assert!(p.chain_s > last);
        last = p.chain_s;
    }
    let on2 = net.locate(120.0, -1.75).unwrap();
    assert_eq!(net.road(on2.road).id, "2");
    assert_eq!(on2.lane, 1, "right of road 1's line is left of road 2's");
}

#[test]
fn bad_maps_name_the_file_line_and_element() {
    let cases = [
        ("<OpenDRIVE><road", "test.xodr:1:"),
        (
            "<OpenDRIVE>\n<road id=\"5\" length=\"10\">\n<planView>\n<geometry s=\"0\" x=\"0\" y=\"0\" hdg=\"0\" length=\"10\"><clothoid/></geometry></planView></road></OpenDRIVE>",
            "test.xodr:4:",
        ),
        (
            "<OpenDRIVE><header revMajor=\"1\" revMinor=\"2\"/><road id=\"1\" length=\"1\"/></OpenDRIVE>",
            "OpenDRIVE 1.2 is not supported",
        ),
        (
            "<OpenDRIVE>\n<road id=\"5\" length=\"ten\"/></OpenDRIVE>",
            "test.xodr:2:1: <road> `5`: attribute `length` is `ten`",
        ),
    ];
    for (text, want) in cases {
        let e = parse("test.xodr", text).expect_err(want).to_string();
        assert!(e.contains(want), "{e}");
    }
    let e = parse("test.xodr", cases[1].0).unwrap_err();
    assert!(
        e.message.contains("geometry `clothoid` is not supported"),
        "{e}"
    );
    assert!(e.element.contains("road `5`"), "{e}");
}

fn fixture(name: &str) -> Network {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../tests/fixtures/maps")
        .join(name);
    tscx_map::load(&path).unwrap_or_else(|e| panic!("{e}"))
}

/// Each geometry of a map written by another tool ends where that tool put the next
/// one's start: its arcs, clothoids and cubics evaluate as ours do.
fn pieces_meet(net: &Network, tolerance: f64) -> usize {
    let mut checked = 0;
    for r in 0..net.road_count() {
        let gs = &net.road(r).geometries;
        for w in gs.windows(2) {
            let end = w[0].pose(w[0].length);
            let d = (end.x - w[1].x).hypot(end.y - w[1].y);
            assert!(
                d < tolerance,
                "road {} piece at s {}: ends {d} m from the next",
                net.road(r).id,
                w[0].s
            );
            let dh = (end.hdg - w[1].hdg + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
                - std::f64::consts::PI;
            assert!(
                dh.abs() < 1e-4,
                "road {} piece at s {}: heading off by {dh}",
                net.road(r).id,
                w[0].s
            );
            checked += 1;
        }
    }
    checked
}

#[test]
fn scenariogeneration_clothoids_and_arcs_end_where_it_says() {
    let net = fixture("three-lane-motorway.xodr");
    assert_eq!(pieces_meet(&net, 1e-3), 7);
    // Road 2 starts where road 1 ends, and s runs on across the link.
    let end = net.pose(0, net.road(0).length);
    let (x, y) = net.to_map(1, 0.0, -5.25);
    let start = net.pose(1, 0.0);
    assert!((end.x - start.x).hypot(end.y - start.y) < 1e-3);
    let p = net
        .locate(x + 0.01 * start.hdg.cos(), y + 0.01 * start.hdg.sin())
        .unwrap();
    assert!(
        (p.chain_s - (net.road(0).length + 0.01)).abs() < 1e-3,
        "{p:?}"
    );
    assert_eq!(p.lane, -2);
    let lanes = net.lanes_at(1, 50.0);
    assert_eq!(
        lanes.iter().map(|l| l.0).collect::<Vec<_>>(),
        [-3, -2, -1, 1, 2, 3]
    );
}

#[test]
fn netconverts_param_poly3s_end_where_it_says() {
    let net = fixture("curved-motorway-2.xodr");
    assert!(pieces_meet(&net, 1e-3) > 10);
    let lanes = net.lanes_at(0, 1000.0);
    let driving: Vec<i32> = lanes
        .iter()
        .filter(|l| l.1 == "driving")
        .map(|l| l.0)
        .collect();
    assert_eq!(driving, [-2, -1]);
}

/// A straight road with two left lanes and, listed before it, `narrow` narrow roads 8 m to
/// its left, so that every cell the road's lanes cross also holds them.
fn crowded(narrow: usize) -> String {
    let lane = |w: f64| {
        format!(
            r#"<lanes><laneSection s="0"><left><lane id="1" type="driving"><width sOffset="0" a="{w}"/></lane><lane id="2" type="driving"><width sOffset="0" a="{w}"/></lane></left></laneSection></lanes>"#
        )
    };
    let mut roads = String::new();
    for k in 0..narrow {
        let y = 8.0 + 0.05 * k as f64;
        roads += &format!(
            "<road id=\"n{k}\" length=\"200\" junction=\"-1\"><planView><geometry s=\"0\" x=\"0\" y=\"{y}\" hdg=\"0\" length=\"200\"><line/></geometry></planView>{}</road>\n",
            lane(0.02)
        );
    }
    roads += &format!(
        "<road id=\"main\" length=\"200\" junction=\"-1\"><planView><geometry s=\"0\" x=\"0\" y=\"0\" hdg=\"0\" length=\"200\"><line/></geometry></planView>{}</road>\n",
        lane(3.5)
    );
    format!("<OpenDRIVE><header revMajor=\"1\" revMinor=\"6\"/>{roads}</OpenDRIVE>")
}

#[test]
fn a_road_is_found_however_many_roads_share_its_cells() {
    for narrow in [8, 40] {
        let net = network(&crowded(narrow));
        let main = net.road_index("main").expect("the road");
        let mut missing = 0;
        let mut frames = 0;
        for i in 0..681 {
            let x = 0.5 + 199.0 * i as f64 / 680.0;
            for y in [1.0, 3.0, 5.0] {
                frames += 1;
                match net.locate(x, y) {
                    Some(p) if p.road == main => {
                        assert!((p.s - x).abs() < 1e-6 && (p.t - y).abs() < 1e-6, "{p:?}")
                    }
                    _ => missing += 1,
                }
            }
        }
        assert_eq!(
            missing, 0,
            "{narrow} narrow roads: {missing} of {frames} points lost"
        );
        // The narrow roads are found too.
        let p = net
            .locate(100.0, 8.0 + 0.01)
            .expect("on the first narrow road");
        assert_eq!(net.road(p.road).id, "n0");
    }
}

/// A map of one road whose plan view is `geoms` (one `<geometry>` a line, from line 3),
/// with a 3.5 m lane either side.
fn one_road(length: &str, geoms: &[String]) -> String {
    format!(
        "<OpenDRIVE><header revMajor=\"1\" revMinor=\"6\"/>\n<road id=\"7\" length=\"{length}\" junction=\"-1\"><planView>\n{}\n</planView><lanes><laneSection s=\"0\"><left><lane id=\"1\" type=\"driving\"><width sOffset=\"0\" a=\"3.5\"/></lane></left><right><lane id=\"-1\" type=\"driving\"><width sOffset=\"0\" a=\"3.5\"/></lane></right></laneSection></lanes></road>\n</OpenDRIVE>",
        geoms.join("\n")
    )
}

fn geometry(s: f64, x: &str, length: &str, shape: &str) -> String {
    format!(
        "<geometry s=\"{s}\" x=\"{x}\" y=\"0\" hdg=\"0\" length=\"{length}\">{shape}</geometry>"
    )
}

#[test]
fn maps_beyond_the_limits_are_refused_naming_the_element_and_its_line() {
    let line = |len: &str| geometry(0.0, "0", len, "<line/>");
    let cases = [
        // Too long to sample: a geometry, and the map's lines together.
        (
            one_road("10", &[line("1e7")]),
            "test.xodr:3:1: <geometry> of road `7`: with its length 10000000 m",
        ),
        (
            one_road("10", &[line("1e9")]),
            "test.xodr:3:1: <geometry> of road `7`",
        ),
        (one_road("10", &[line("1e300")]), "than 1e6 m"),
        (
            one_road("10", &[line("6e5"), geometry(6e5, "6e5", "6e5", "<line/>")]),
            "test.xodr:4:1: <geometry> of road `7`: with its length 600000 m",
        ),
        // Too far from the origin.
        (
            one_road("20", &[line("10"), geometry(10.0, "1e9", "10", "<line/>")]),
            "test.xodr:4:1: <geometry> of road `7`: x = 1000000000 is farther from the origin",
        ),
        // Declared lengths.
        (
            one_road("-5", &[line("10")]),
            "test.xodr:2:1: <road> `7`: negative length -5",
        ),
        (
            one_road("1e300", &[line("10")]),
            "test.xodr:2:1: <road> `7`: length",
        ),
        // A spiral too tight to integrate.
        (
            one_road(
                "10",
                &[geometry(
                    0.0,
                    "0",
                    "10",
                    "<spiral curvStart=\"0\" curvEnd=\"1e300\"/>",
                )],
            ),
            "test.xodr:3:",
        ),
    ];
    for (text, want) in &cases {
        let e = parse("test.xodr", text).expect_err(want).to_string();
        assert!(e.contains(want), "{e}\nwanted {want}");
    }
    // Within every limit of the reader, but a jump of 90,000 km between two pieces would
    // put 27 million chords into the grid.
    let jump = one_road("20", &[line("10"), geometry(10.0, "9e7", "10", "<line/>")]);
    let map = parse("test.xodr", &jump).expect("within the reader's limits");
    let e = Network::new(map).expect_err("too much grid").to_string();
    assert!(e.starts_with("test.xodr:2:1: <road> `7`: "), "{e}");
    assert!(e.contains("longest chord") && e.contains("limit"), "{e}");
    // Lanes a kilometre wide on a 10 km road do too.
    let lanes: String = (1..=40)
        .map(|i| {
            format!("<lane id=\"{i}\" type=\"driving\"><width sOffset=\"0\" a=\"50\"/></lane>")
        })
        .collect();
    let wide = one_road("10000", &[line("10000")]).replace(
        "<lane id=\"1\" type=\"driving\"><width sOffset=\"0\" a=\"3.5\"/></lane>",
        &lanes,
    );
    let e = Network::new(parse("test.xodr", &wide).expect("parses")).expect_err("too wide");
    assert_eq!((e.line, e.element.as_str()), (2, "<road> `7`"), "{e}");
    // At the limits, a map loads.
    let edge = one_road("1e6", &[geometry(0.0, "-1e8", "1e3", "<line/>")]);
    Network::new(parse("test.xodr", &edge).expect("parses")).expect("indexes");
}

#[test]
fn a_long_spiral_is_sampled_in_time_linear_in_its_length() {
    let len = 200_000.0;
    let text = one_road(
        &len.to_string(),
        &[geometry(
            0.0,
            "0",
            &len.to_string(),
            "<spiral curvStart=\"0\" curvEnd=\"0.001\"/>",
        )],
    );
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let net = network(&text);
        let _ = tx.send(net);
    });
    let net = rx
        .recv_timeout(std::time::Duration::from_secs(60))
        .expect("a 200 km spiral indexes within a minute");
    let g = &net.road(0).geometries[0];
    for s in [1000.5, 150_000.25, len] {
        let (want, got) = (g.pose(s), net.pose(0, s));
        assert!(
            (want.x - got.x).hypot(want.y - got.y) < 1e-6,
            "s {s}: {want:?} sampled as {got:?}"
        );
        let (x, y) = net.to_map(0, s.min(len - 1.0), -1.0);
        let p = net.locate(x, y).expect("on the spiral");
        assert!((p.t + 1.0).abs() < 1e-3, "{p:?}");
    }
}

#[test]
fn a_map_of_many_roads_loads_in_time_linear_in_its_size() {
    // 20,000 roads of 20 m on lines of their own, each naming its place for messages.
    let lanes = r#"<lanes><laneSection s="0"><right><lane id="-1" type="driving"><width sOffset="0" a="3.5"/></lane></right></laneSection></lanes>"#;
    let mut text = String::from("<OpenDRIVE>\n<header revMajor=\"1\" revMinor=\"6\"/>\n");
    for i in 0..20_000 {
        let (x, y) = (f64::from(i % 50) * 20.0, f64::from(i / 50) * 30.0);
        text += &format!(
            "<road id=\"{i}\" length=\"20\" junction=\"-1\">\n<planView>\n<geometry s=\"0\" x=\"{x}\" y=\"{y}\" hdg=\"0\" length=\"20\"><line/></geometry>\n</planView>\n{lanes}\n</road>\n"
        );
    }
    text += "</OpenDRIVE>\n";
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(network(&text));
    });
    // Counting lines from the start of the file for each road took minutes here.
    let net = rx
        .recv_timeout(std::time::Duration::from_secs(30))
        .expect("20,000 roads load within 30 s");
    assert_eq!(net.road_count(), 20_000);
    let last = net.road(19_999);
    assert_eq!((last.line, last.column), (3 + 6 * 19_999, 1));
}
