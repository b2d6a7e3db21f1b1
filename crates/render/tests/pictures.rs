//! The pictures of the case study, parsed back: symbols, frame colours, distance labels,
//! layout order; snapshots of every explanation; the report's bands.

use tscx_model::{load, Model, SourceFile};
use tscx_render::{BLUE, GREEN, RED};

fn model() -> Model {
    load(&SourceFile::new(
        "overtaking.tsc",
        include_str!("../../../examples/overtaking.tsc"),
    ))
    .model
    .unwrap()
}

fn picture(stem: &str) -> String {
    let m = model();
    let (_, p) = tscx_render::all(&m)
        .into_iter()
        .find(|(s, _)| s == stem)
        .unwrap_or_else(|| panic!("no picture {stem}"));
    p.document()
}

fn with_class<'a>(doc: &'a roxmltree::Document, class: &str) -> Vec<roxmltree::Node<'a, 'a>> {
    doc.descendants()
        .filter(|n| {
            n.attribute("class")
                .is_some_and(|c| c.split_whitespace().any(|w| w == class))
        })
        .collect()
}

fn car_x(doc: &roxmltree::Document, role: &str) -> f64 {
    let n = with_class(doc, "symbol")
        .into_iter()
        .find(|n| n.attribute("data-role") == Some(role))
        .unwrap_or_else(|| panic!("no {role}"));
    n.attribute("data-x").unwrap().parse().unwrap()
}

#[test]
fn a_context_has_its_symbols_distance_line_and_boxes() {
    let svg = picture("context-S2");
    let doc = roxmltree::Document::parse(&svg).expect("valid SVG");
    // ego, other, and the crossed-out car of the nowhere-box.
    assert_eq!(with_class(&doc, "symbol").len(), 3);
    assert_eq!(with_class(&doc, "crossed").len(), 1);
    assert_eq!(with_class(&doc, "somewhere-box").len(), 2);
    assert_eq!(with_class(&doc, "nowhere-box").len(), 1);
    let labels: Vec<&str> = with_class(&doc, "distance-label")
        .iter()
        .filter_map(|n| n.text())
        .collect();
    assert_eq!(labels, ["≤ 25 m"]);
    // Three line anchors, the middle one dashed.
    let lines = with_class(&doc, "line-anchor");
    assert_eq!(lines.len(), 3);
    assert_eq!(
        lines
            .iter()
            .filter(|l| l.attribute("stroke-dasharray").is_some())
            .count(),
        1
    );
    // ego behind other: ego drawn left of other.
    assert!(car_x(&doc, "ego") < car_x(&doc, "other"));
    // The indicator must be off: no blob, and the clause is listed in words.
    assert!(with_class(&doc, "blob").is_empty());
    let clauses: Vec<&str> = with_class(&doc, "clause")
        .iter()
        .filter_map(|n| n.text())
        .collect();
    assert_eq!(clauses, ["ego's left indicator is off"]);
}

#[test]
fn distance_labels_and_layout_order_follow_the_elements() {
    let s1 = picture("context-S1");
    let doc = roxmltree::Document::parse(&s1).unwrap();
    let labels: Vec<&str> = with_class(&doc, "distance-label")
        .iter()
        .filter_map(|n| n.text())
        .collect();
    assert_eq!(labels, ["> 25 m"]);
    // In the chart of overtake_return ego is ahead of other in both nodes.
    let chart = picture("chart-overtake_return");
    let doc = roxmltree::Document::parse(&chart).unwrap();
    let egos: Vec<f64> = with_class(&doc, "symbol")
        .iter()
        .filter(|n| n.attribute("data-role") == Some("ego"))
        .map(|n| n.attribute("data-x").unwrap().parse().unwrap())
        .collect();
    let others: Vec<f64> = with_class(&doc, "symbol")
        .iter()
        .filter(|n| n.attribute("data-role") == Some("other"))
        .map(|n| n.attribute("data-x").unwrap().parse().unwrap())
        .collect();
    assert_eq!((egos.len(), others.len()), (2, 2));
    assert!(
        egos.iter().zip(&others).all(|(e, o)| e > o),
        "{egos:?} {others:?}"
    );
    // The second node requires the right indicator: one blob.
    assert_eq!(with_class(&doc, "blob").len(), 1);
    assert_eq!(with_class(&doc, "seq-arrow").len(), 1);
    // A raw clause `ego.pos.x + safe_dist ≤ other.pos.x` is drawn as a distance line.
    let abort = picture("chart-change_abort");
    let doc = roxmltree::Document::parse(&abort).unwrap();
    let labels: Vec<&str> = with_class(&doc, "distance-label")
        .iter()
        .filter_map(|n| n.text())
        .collect();
    assert_eq!(labels, ["≥ safe_dist"]);
}

#[test]
fn explanation_frames_follow_the_papers_colour_rule() {
    let m = model();
    for e in &m.explanations {
        let svg = tscx_render::explanation(&m, e).document();
        let doc = roxmltree::Document::parse(&svg).unwrap();
        let frame = |kind: &str| {
            doc.descendants()
                .find(|n| n.attribute("class") == Some(&format!("frame {kind}") as &str))
                .and_then(|n| n.attribute("stroke"))
                .map(str::to_string)
        };
        let want = if e.expectable.len() > 1 { BLUE } else { GREEN };
        assert_eq!(frame("expectable").as_deref(), Some(want), "{}", e.name);
        assert_eq!(frame("unexpectable").as_deref(), Some(RED), "{}", e.name);
        // The context first, then each manoeuvre with its name.
        let titles: Vec<&str> = with_class(&doc, "manoeuvre-title")
            .iter()
            .filter_map(|n| n.text())
            .collect();
        assert_eq!(titles.len(), e.expectable.len() + e.unexpectable.len());
    }
    // approaching has two expectable manoeuvres: blue.
    assert_eq!(m.explanations[0].expectable.len(), 2);
}

#[test]
fn every_explanation_matches_its_snapshot() {
    let m = model();
    for e in &m.explanations {
        insta::assert_snapshot!(
            format!("explanation-{}", e.name),
            tscx_render::explanation(&m, e).document()
        );
    }
}

#[test]
fn pictures_rasterise_to_png() {
    let png = tscx_render::png(&picture("context-C3"), 1.0).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    assert!(png.len() > 2000);
}

#[test]
fn the_report_of_the_nominal_drive_has_the_four_bands_in_order() {
    let m = model();
    let frames = tscx_sim::run(&tscx_sim::Scenario::builtin("overtaking").unwrap(), None);
    let mut mon = tscx_monitor::Monitor::new(&m, Default::default()).unwrap();
    let mut sf = tscx_monitor::SlotFrame::default();
    let mut events = Vec::new();
    let mut points = Vec::new();
    for f in &frames {
        sf.fill(mon.layout(), f).unwrap();
        mon.step(&sf, &mut events);
        points.push((f.t, 0.0));
    }
    mon.finish(&mut events);
    let series = vec![tscx_render::report::Series {
        name: "zero".into(),
        panel: 0,
        points,
    }];
    let drive = tscx_render::report::Drive {
        title: "nominal".into(),
        series,
        panels: vec!["p".into()],
        events: &events,
        stats: &mon.stats,
        plan: None,
        lanes: Vec::new(),
    };
    let html = tscx_render::report::html(&m, &drive);
    // Self-contained: no script, no stylesheet or image fetched from anywhere.
    for fetch in [
        "<script",
        "<link",
        "src=\"http",
        "href=\"http",
        "url(http",
        "@import",
    ] {
        assert!(
            !html.contains(fetch),
            "the report fetches something: {fetch}"
        );
    }
    let svg_start = html.find("<svg").unwrap();
    let svg_end = html[svg_start..].find("</svg>").unwrap() + svg_start + 6;
    let doc = roxmltree::Document::parse(&html[svg_start..svg_end]).unwrap();
    let bands: Vec<&str> = with_class(&doc, "band")
        .iter()
        .filter_map(|n| n.attribute("data-explanation"))
        .collect();
    assert_eq!(
        bands,
        ["approaching", "closing_gap", "lane_change", "overtaking"]
    );
    assert_eq!(with_class(&doc, "recognition").len(), 4);
    assert_eq!(with_class(&doc, "uncovered").len(), 1);
    // Every explanation shown is pictured.
    assert_eq!(html.matches("class=\"explanation\"").count(), 4);
}

#[test]
fn every_library_models_explanations_match_their_snapshots() {
    for lib in tscx_library::MODELS
        .iter()
        .filter(|m| m.name != "overtaking")
    {
        let checked = tscx_model::load(&SourceFile::new(lib.path, lib.spec));
        let m = checked.model.expect("the library's spec checks");
        for e in &m.explanations {
            let doc = tscx_render::explanation(&m, e).document();
            // Every symbol the spec names is drawn, in the explanation's frame colours.
            assert!(doc.contains("class=\"frame expectable\""), "{}", lib.name);
            // A class drawn as a person is a person, not a car.
            if m.symbols.classes.iter().any(|s| s.shape == "person") {
                assert!(
                    doc.contains("class=\"symbol person\"") && doc.contains("<ellipse"),
                    "{}",
                    lib.name
                );
            }
            insta::assert_snapshot!(format!("library-{}-{}", lib.name, e.name), doc);
        }
    }
}

#[test]
fn ships_stand_round_ego_at_the_bearing_and_on_the_course_their_clauses_allow() {
    let lib = tscx_library::model("colreg").expect("the COLREG model");
    let m = load(&SourceFile::new(lib.path, lib.spec))
        .model
        .expect("the library's spec checks");
    // data-x, data-y and data-heading of each role's symbol in a context's picture.
    let placed = |situation: &str| {
        let s = m.situations.iter().find(|s| s.name == situation).unwrap();
        let svg = tscx_render::node(&m, s.node).svg;
        assert!(
            svg.contains("class=\"sea\""),
            "{situation}: no open water drawn"
        );
        let attr = |g: &str, a: &str| -> f64 {
            let at = g.find(&format!("{a}=\"")).map(|i| i + a.len() + 2);
            at.and_then(|i| g[i..].split('"').next()?.parse().ok())
                .unwrap_or(f64::NAN)
        };
        let of = |role: &str| {
            let i = svg
                .find(&format!("class=\"symbol ship\" data-role=\"{role}\""))
                .unwrap_or_else(|| panic!("{situation}: no ship for {role}"));
            let g = &svg[i..svg[i..].find('>').map_or(svg.len(), |j| i + j)];
            (
                attr(g, "data-x"),
                attr(g, "data-y"),
                attr(g, "data-heading"),
            )
        };
        (of("ego"), of("other"))
    };
    // Head-on: the other ship ahead of ego on the heading line, coming towards it.
    let (ego, other) = placed("head_on_sector");
    assert_eq!(ego.2, 0.0, "ego heads right");
    assert!(
        other.0 > ego.0 && (other.1 - ego.1).abs() < 10.0,
        "{other:?}"
    );
    assert!(
        (other.2 - 180.0).abs() <= 6.0,
        "reciprocal course: {other:?}"
    );
    // Crossing from starboard: below ego's heading line (starboard is drawn below),
    // heading up the picture (to port).
    let (ego, other) = placed("starboard_crossing");
    assert!(other.1 > ego.1 + 20.0, "{other:?}");
    assert!(
        other.2 > 186.0 && other.2 < 340.0,
        "crossing to port: {other:?}"
    );
    // Being overtaken: astern, on a course near ours.
    let (ego, other) = placed("overtaken");
    assert!(other.0 < ego.0, "{other:?}");
    assert!(other.2 < 22.5 || other.2 > 337.5, "{other:?}");
}

/// Names a passenger's pictures use in the tests: "we" for ego, a long name for every
/// other role, and the nowhere-box's caption marked as this namer's.
struct Plain<'a>(&'a Model);

impl tscx_render::Plain for Plain<'_> {
    fn object(&self, role: tscx_model::RoleId) -> String {
        if role.0 == 0 {
            "we".into()
        } else {
            format!("the {} one", self.0.roles[role.0].name)
        }
    }
    fn nowhere(&self, class: tscx_model::ClassId, within: Option<&str>) -> String {
        format!(
            "none: {} {}",
            self.0.classes[class.0].name,
            within.unwrap_or("-")
        )
    }
}

#[test]
fn a_passengers_picture_names_objects_plainly_and_leaves_the_models_words_out() {
    let m = model();
    let plain = Plain(&m);
    let params: Vec<&str> = m.params.iter().map(|p| p.name.as_str()).collect();
    let sizes = |doc: &roxmltree::Document, class: &str| -> Vec<f64> {
        with_class(doc, class)
            .iter()
            .map(|n| n.attribute("font-size").unwrap().parse().unwrap())
            .collect()
    };
    let mut named_by_parameter = 0;
    for (i, n) in m.nodes.iter().enumerate() {
        let id = tscx_model::NodeId(i);
        let engineer = tscx_render::node(&m, id).document();
        let passenger =
            tscx_render::node_for(&m, id, 0.0, tscx_render::Audience::Passenger(&plain)).document();
        let (e, p) = (
            roxmltree::Document::parse(&engineer).unwrap(),
            roxmltree::Document::parse(&passenger).unwrap(),
        );
        let what = n.name.as_deref().unwrap_or("a node");
        // The model's own words stay in the engineer's picture.
        for class in ["node-name", "anchor-name", "clause", "velocity-label"] {
            assert!(with_class(&p, class).is_empty(), "{what}: {class}");
        }
        assert_eq!(
            with_class(&e, "line-anchor").len(),
            with_class(&p, "line-anchor").len()
        );
        // Bounds by value, the text 1.4 times as large.
        let (ed, pd) = (
            with_class(&e, "distance-label"),
            with_class(&p, "distance-label"),
        );
        assert_eq!(ed.len(), pd.len(), "{what}");
        for (a, b) in ed.iter().zip(&pd) {
            let (a, b) = (a.text().unwrap(), b.text().unwrap());
            named_by_parameter += usize::from(params.iter().any(|q| a.contains(q)));
            assert!(!params.iter().any(|q| b.contains(q)), "{what}: {b}");
            assert!(b.ends_with(" m"), "{what}: {b}");
        }
        let scaled: Vec<f64> = sizes(&e, "distance-label")
            .iter()
            .map(|s| s * 1.4)
            .collect();
        assert_eq!(sizes(&p, "distance-label"), scaled, "{what}");
        // The namer's captions on the nowhere-boxes.
        for c in with_class(&p, "nowhere-label") {
            assert!(c.text().unwrap().starts_with("none: Car"), "{what}");
        }
        // Ego is "we", on its car; a longer name goes under its car, in ink.
        for s in with_class(&p, "symbol")
            .into_iter()
            .filter(|s| s.has_attribute("data-role"))
        {
            let Some(label) = s.children().find(|c| c.has_tag_name("text")) else {
                continue;
            };
            let (y, car_y): (f64, f64) = (
                label.attribute("y").unwrap().parse().unwrap(),
                s.attribute("data-y").unwrap().parse().unwrap(),
            );
            let role = s.attribute("data-role").unwrap();
            if role == "ego" {
                assert_eq!(label.text(), Some("we"));
                assert!(y < car_y + 10.0, "{what}: on the car");
            } else {
                assert_eq!(label.text(), Some(format!("the {role} one").as_str()));
                assert!(y > car_y + 20.0, "{what}: under the car");
                assert_eq!(label.attribute("fill"), Some("#1d2330"));
            }
        }
    }
    // The case study names bounds by parameter somewhere, so the check above bites.
    assert!(named_by_parameter > 0);
}
