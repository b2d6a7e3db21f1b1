use tscx_syntax::ast::*;
use tscx_syntax::parse;

const SMALL: &str = r#"
class Car {
  pos: vec2 [m]
  v: real [m/s]
  indicators_left, indicators_right: bool
  invariant v >= 0
  function inRange(side) = Car in lane side within lca_range
}
class DoubleLane {
  yR, yM, yL: real [m]
  lane right = yR .. yM
  lane left = yM .. yL
  invariant yR < yM < yL
}
ego: Car
role other: Car
role lane: DoubleLane
param lca_range = 50 m
symbols {
  Car { shape car; colour grey; anchor centre at pos; blob indicators_left at front-left yellow }
  ego blue
}
situation S2 "closing in" {
  ego in lane right
  distance ego -> other <= 25 m
  ego faster than other
  ego not ahead of other
  nowhere Car in lane left within lca_range of ego
  not ego.indicators_left
  ego.pos.x + 25 <= other.pos.x
}
manoeuvre go "go left" = node for at least 0.5 s { ego in lane right..left; ego.indicators_left } ; node { ego in lane left }
explanation e "E" {
  context S2
  expectable go
  unexpectable go
}
"#;

#[test]
fn parses_every_construct_of_a_small_spec() {
    let (file, diags) = parse(SMALL);
    assert!(diags.is_empty(), "{diags:?}");
    assert_eq!(file.items.len(), 10);
    let Item::Situation(s) = &file.items[7] else {
        panic!("not a situation: {:?}", file.items[7])
    };
    assert_eq!(s.name.name, "S2");
    assert_eq!(s.description.as_deref(), Some("closing in"));
    let kinds: Vec<_> = s
        .body
        .elements
        .iter()
        .map(|e| std::mem::discriminant(&e.kind))
        .collect();
    assert_eq!(kinds.len(), 7);
    assert!(matches!(
        s.body.elements[3].kind,
        ElementKind::Order {
            rel: OrderRel::NotAhead,
            ..
        }
    ));
    assert!(matches!(&s.body.elements[4].kind, ElementKind::Nowhere(r) if r.within.is_some()));
    let ElementKind::Distance { op, bound, .. } = &s.body.elements[1].kind else {
        panic!()
    };
    assert_eq!(*op, CmpOp::Le);
    assert!(
        matches!(&bound.kind, ExprKind::Number(q) if q.value == 25.0 && q.unit.as_ref().map(|u| u.num.as_str()) == Some("m"))
    );
    let Item::Manoeuvre(m) = &file.items[8] else {
        panic!()
    };
    let Chart::Seq(parts, _) = &m.chart else {
        panic!("{:?}", m.chart)
    };
    assert_eq!(parts.len(), 2);
    let Chart::Node(n) = &parts[0] else { panic!() };
    assert_eq!(n.min_duration.as_ref().map(|q| q.value), Some(0.5));
    assert_eq!(n.elements.len(), 2);
}

#[test]
fn reports_every_syntax_error_of_a_file_in_one_run() {
    let src = "situation A {\n  ego in\n  ego.v > \n}\nrole : Car\nsituation B { ego.v > 1 }\n";
    let (file, diags) = parse(src);
    assert_eq!(diags.len(), 3, "{diags:?}");
    // B still parses after the errors.
    assert!(file
        .items
        .iter()
        .any(|i| matches!(i, Item::Situation(s) if s.name.name == "B")));
}

#[test]
fn chained_comparison_and_paper_symbols() {
    let (file, diags) =
        parse("situation A { lane.yR < ego.pos.y ≤ lane.yM ∧ ¬ego.indicators_left }");
    assert!(diags.is_empty(), "{diags:?}");
    let Item::Situation(s) = &file.items[0] else {
        panic!()
    };
    let ElementKind::Clause(e) = &s.body.elements[0].kind else {
        panic!()
    };
    let ExprKind::Binary(BinOp::And, l, r) = &e.kind else {
        panic!("{e:?}")
    };
    assert!(matches!(&l.kind, ExprKind::Compare(_, rest) if rest.len() == 2));
    assert!(matches!(&r.kind, ExprKind::Not(_)));
}

#[test]
fn deep_nesting_is_an_error_not_a_stack_overflow() {
    let src = format!(
        "situation A {{ {}ego.v{} > 0 }}",
        "(".repeat(10_000),
        ")".repeat(10_000)
    );
    let (_, diags) = parse(&src);
    assert!(diags.iter().any(|d| d.code == "too-deep"), "{diags:?}");
    let src = format!(
        "manoeuvre M = {}node {{ ego.v > 0 }}",
        "not ".repeat(10_000)
    );
    let (_, diags) = parse(&src);
    assert!(diags.iter().any(|d| d.code == "too-deep"), "{diags:?}");
}

#[test]
fn reserved_words_cannot_name_things() {
    let (_, diags) = parse("role behind: Car\n");
    assert_eq!(diags.len(), 1);
    assert!(
        diags[0].message.contains("keyword `behind`"),
        "{}",
        diags[0].message
    );
}
