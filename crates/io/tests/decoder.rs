//! The JSON Lines decoder: on valid frames it agrees with the reference decoder of
//! `tscx-model`; on anything else it returns an error, never a panic.

use proptest::prelude::*;
use tscx_io::Decoder;
use tscx_model::frame::Frame;
use tscx_model::{load, SourceFile};
use tscx_monitor::layout::{Layout, SlotFrame};

fn layout() -> Layout {
    let m = load(&SourceFile::new(
        "o.tsc",
        include_str!("../../../examples/overtaking.tsc"),
    ))
    .model
    .unwrap();
    Layout::new(&m)
}

const SEED: &str = r#"{"t":1.5,"ego":"ego","objects":[{"id":"ego","class":"Car","pos":{"x":1.0,"y":-1.75},"v":27.0,"indicators_left":true,"indicators_right":false},{"class":"Car","pos":{"y":2.0,"x":3.0},"id":"van\"1","v":null},{"id":"road","class":"DoubleLane","yR":-3.5,"yM":0,"yL":3.5}],"note":"ignored"}"#;

fn same(a: &SlotFrame, b: &SlotFrame) -> bool {
    a.t == b.t
        && a.ego == b.ego
        && a.objects.len() == b.objects.len()
        && (0..a.objects.len())
            .all(|i| a.id(i) == b.id(i) && a.objects[i].class == b.objects[i].class)
        && a.slots.len() == b.slots.len()
        && a.slots
            .iter()
            .zip(&b.slots)
            .all(|(x, y)| x == y || (x.is_nan() && y.is_nan()))
}

#[test]
fn the_fast_path_takes_the_common_line() {
    let l = layout();
    let line = include_str!("../../../tests/fixtures/overtaking-nominal.jsonl")
        .lines()
        .nth(10)
        .unwrap();
    let mut fast = SlotFrame::default();
    assert!(tscx_io::scan::decode(&l, line, &mut fast, &mut Default::default()).is_ok());
    let mut full = SlotFrame::default();
    Decoder::default().decode_full(&l, line, &mut full).unwrap();
    assert!(same(&fast, &full));
    // An escape in a string sends the line to the full decoder, which reads it.
    let escaped = line.replacen("\"van\"", "\"v\\u0061n\"", 1);
    assert!(tscx_io::scan::decode(&l, &escaped, &mut fast, &mut Default::default()).is_err());
    let mut d = Decoder::default();
    d.decode(&l, &escaped, &mut full).unwrap();
    assert_eq!(full.id(1), "van");
}

#[test]
fn decodes_the_contract_in_any_key_order() {
    let l = layout();
    let mut d = Decoder::default();
    let mut fast = SlotFrame::default();
    d.decode(&l, SEED, &mut fast).unwrap();
    let mut slow = SlotFrame::default();
    slow.fill(&l, &Frame::from_json(SEED).unwrap()).unwrap();
    assert!(same(&fast, &slow), "{fast:?}\n{slow:?}");
    assert_eq!(fast.id(1), "van\"1");
    assert!(fast.slot(1, 2).is_nan(), "null is a missing signal");
    // Signals the model does not use are skipped, whatever their shape.
    let extra = SEED.replacen("\"v\":null", "\"v\":null,\"extra\":[1,2,{\"a\":3}]", 1);
    assert_ne!(extra, SEED);
    let mut again = SlotFrame::default();
    d.decode(&l, &extra, &mut again).unwrap();
    assert!(same(&fast, &again));
}

/// Ids of every length up to 20 with a character that needs a look at every place:
/// the fast path reads strings eight bytes at a time, and must still stop at the first
/// quote, backslash or control character, and pass multi-byte characters through.
#[test]
fn strings_are_read_alike_at_every_offset() {
    let l = layout();
    for len in 0..20 {
        for at in 0..=len {
            for special in [
                "\\\"", "\\\\", "\\u0041", "\u{1}", "\u{1f}", "ä", "é€", "\u{7f}",
            ] {
                let mut id: String = "v".repeat(len);
                id.insert_str(at, special);
                let line = format!(
                    r#"{{"t":1.5,"ego":"{id}","objects":[{{"id":"{id}","class":"Car","pos":{{"x":1.0,"y":-1.75}},"v":27.0}},{{"id":"road","class":"DoubleLane","yR":-3.5,"yM":0,"yL":3.5}}]}}"#
                );
                let mut fast = SlotFrame::default();
                let took = tscx_io::scan::decode(&l, &line, &mut fast, &mut Default::default());
                let mut full = SlotFrame::default();
                let r = Decoder::default().decode_full(&l, &line, &mut full);
                let escaped = special.starts_with('\\');
                let control = special.chars().any(|c| c < ' ');
                // Escapes are the full decoder's; raw control characters are not JSON.
                assert_eq!(took.is_ok(), !escaped && !control, "{line:?}");
                assert_eq!(r.is_ok(), !control, "{line:?}");
                if took.is_ok() {
                    assert!(same(&fast, &full), "{line:?}");
                    assert_eq!(fast.id(0), id);
                    assert_eq!(fast.ego, Some(0));
                }
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 1000, ..ProptestConfig::default() })]

    #[test]
    fn mutated_frames_never_panic_and_agree_when_valid(cut in 0usize..400, len in 0usize..12, insert in "[\\PC\"{}\\[\\],:0-9.e-]{0,6}") {
        let mut s: Vec<char> = SEED.chars().collect();
        let a = cut.min(s.len());
        let b = (a + len).min(s.len());
        s.splice(a..b, insert.chars());
        let line: String = s.into_iter().collect();
        let l = layout();
        let mut d = Decoder::default();
        let mut fast = SlotFrame::default();
        let got = d.decode(&l, &line, &mut fast);
        // Whenever the reference reads the line, the fast decoder reads the same frame.
        if let Ok(f) = Frame::from_json(&line) {
            let mut slow = SlotFrame::default();
            if slow.fill(&l, &f).is_ok() && got.is_ok() {
                prop_assert!(same(&fast, &slow));
            }
        }
    }

    /// The fast path accepts a line only if the full decoder does, with the same frame.
    #[test]
    fn the_fast_path_accepts_only_what_the_full_decoder_accepts(which in 0..2usize, cut in 0usize..400, len in 0usize..12, insert in "[\\PC\"{}\\[\\],:0-9.eE+-]{0,6}") {
        // A line of the fixture (no escapes: the fast path's own ground) and the seed.
        let fixture = include_str!("../../../tests/fixtures/overtaking-nominal.jsonl").lines().nth(200).unwrap();
        let seed = if which == 0 { fixture } else { SEED };
        let mut s: Vec<char> = seed.chars().collect();
        let a = cut.min(s.len());
        let b = (a + len).min(s.len());
        s.splice(a..b, insert.chars());
        let line: String = s.into_iter().collect();
        let l = layout();
        let mut fast = SlotFrame::default();
        if tscx_io::scan::decode(&l, &line, &mut fast, &mut Default::default()).is_ok() {
            let mut full = SlotFrame::default();
            let r = Decoder::default().decode_full(&l, &line, &mut full);
            prop_assert!(r.is_ok(), "fast accepted what the full decoder refuses: {line}: {r:?}");
            prop_assert!(same(&fast, &full), "{line}");
        }
    }

    #[test]
    fn arbitrary_text_never_panics(line in "\\PC{0,300}") {
        let l = layout();
        let mut d = Decoder::default();
        let mut out = SlotFrame::default();
        let _ = d.decode(&l, &line, &mut out);
    }
}
