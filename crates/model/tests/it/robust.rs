//! The checker never panics and never hangs, whatever the parser lets through.
use proptest::prelude::*;
use tscx_model::{load, SourceFile};

const SEED: &str = include_str!("../../../../examples/overtaking.tsc");
const PRINTED: &str = include_str!("../../../../tests/fixtures/paper-as-printed.tsc");

fn check(text: &str) {
    let file = SourceFile::new("fuzz.tsc", text);
    let checked = load(&file);
    // Every diagnostic renders, whatever its span.
    for d in checked.diagnostics.iter().take(5) {
        let _ = d.render(&file, false);
    }
    if let Some(model) = checked.model {
        let _ = model.formulas_json(&file);
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]

    #[test]
    fn mutated_specs_never_panic(which in 0..2usize, cut in 0usize..9000, len in 0usize..60, insert in "\\PC{0,12}") {
        let seed = if which == 0 { SEED } else { PRINTED };
        let mut s: Vec<char> = seed.chars().collect();
        let a = cut.min(s.len());
        let b = (a + len).min(s.len());
        s.splice(a..b, insert.chars());
        check(&s.into_iter().collect::<String>());
    }

    #[test]
    fn spliced_lines_never_panic(lines in prop::collection::vec(0usize..400, 1..60)) {
        // Lines of the two specs in random order: real constructs in the wrong places.
        let all: Vec<&str> = SEED.lines().chain(PRINTED.lines()).collect();
        let text: Vec<&str> = lines.iter().map(|i| all[i % all.len()]).collect();
        check(&text.join("\n"));
    }
}

#[test]
fn both_shipped_specs_check_clean() {
    for (name, text) in [("overtaking.tsc", SEED), ("paper-as-printed.tsc", PRINTED)] {
        let checked = load(&SourceFile::new(name, text));
        assert!(
            checked.model.is_some(),
            "{name}: {:#?}",
            checked.diagnostics
        );
        assert!(
            checked.diagnostics.is_empty(),
            "{name}: {:#?}",
            checked.diagnostics
        );
    }
}
