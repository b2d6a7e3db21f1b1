//! The parser never panics and never hangs, on random text and on mutations of a real spec.
use proptest::prelude::*;
use tscx_syntax::parse;

const SEED: &str = include_str!("../../../../examples/overtaking.tsc");

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn random_text_never_panics(s in "\\PC{0,200}") {
        let _ = parse(&s);
    }

    #[test]
    fn token_soup_never_panics(toks in prop::collection::vec(prop::sample::select(vec![
        "class", "situation", "manoeuvre", "node", "{", "}", "(", ")", "ego", "in", "lane", "right",
        "..", ";", "not", "alt", "par", "|", "&", "distance", "->", "<=", "25", "m", "nowhere",
        "Car", ".", "pos", "x", "\n", "\"", "explanation", "context", "=", "-", "for", "at", "least",
    ]), 0..80)) {
        let _ = parse(&toks.join(" "));
    }

    #[test]
    fn mutated_spec_never_panics(cut in 0usize..4000, len in 0usize..40, insert in "\\PC{0,8}") {
        let mut s: Vec<char> = SEED.chars().collect();
        let a = cut.min(s.len());
        let b = (a + len).min(s.len());
        s.splice(a..b, insert.chars());
        let text: String = s.into_iter().collect();
        let _ = parse(&text);
    }
}
