//! The frame decoder differentially: a line read through the learnt shape and the fast
//! byte scanner (after a valid line of the case study has taught the shape) must give
//! exactly what the full serde decoder gives, frame or error; nothing panics.
#![no_main]

use std::sync::OnceLock;

use libfuzzer_sys::fuzz_target;
use tscx_io::Decoder;
use tscx_model::layout::{Layout, SlotFrame};
use tscx_model::{load, SourceFile};

const SPEC: &str = include_str!("../../examples/overtaking.tsc");
const SEED: &str = include_str!("../../tests/fixtures/overtaking-nominal.jsonl");

fn layout() -> &'static Layout {
    static L: OnceLock<Layout> = OnceLock::new();
    L.get_or_init(|| {
        let model = load(&SourceFile::new("overtaking.tsc", SPEC)).model;
        Layout::new(&model.expect("the case study loads"))
    })
}

fuzz_target!(|data: &[u8]| {
    let Ok(line) = std::str::from_utf8(data) else {
        return;
    };
    let l = layout();
    let seed = SEED.lines().nth(100).unwrap_or_default();
    let mut fast = Decoder::default();
    let mut frame = SlotFrame::default();
    // Twice, so that the second seed line is read by its learnt shape.
    for _ in 0..2 {
        assert!(fast.decode(l, seed, &mut frame).is_ok());
    }
    let got = fast.decode(l, line, &mut frame);
    let mut full = SlotFrame::default();
    let want = Decoder::default().decode_full(l, line, &mut full);
    assert_eq!(got.is_ok(), want.is_ok(), "{line}: {got:?} vs {want:?}");
    if got.is_ok() {
        assert!(frame.same_frame(&full), "{line}");
    } else if let (Err(a), Err(b)) = (&got, &want) {
        assert_eq!(a.field, b.field, "{line}");
    }
});
