//! The JSON Lines decoder: on valid frames it agrees with the reference decoder of
//! `tscx-model`; on anything else it returns an error, never a panic.

use proptest::prelude::*;
use tscx_io::Decoder;
use tscx_model::frame::Frame;
use tscx_model::layout::{Layout, SlotFrame};
use tscx_model::{load, SourceFile};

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
    a.same_frame(b)
}

#[test]
fn the_fast_path_takes_the_common_line() {
    let l = layout();
    let line = include_str!("../../../tests/fixtures/overtaking-nominal.jsonl")
        .lines()
        .nth(10)
        .unwrap();
    let mut fast = SlotFrame::default();
    assert!(tscx_io::scan::decode(&l, line, &mut fast, &mut Default::default(), false).is_ok());
    let mut full = SlotFrame::default();
    Decoder::default().decode_full(&l, line, &mut full).unwrap();
    assert!(same(&fast, &full));
    // An escape in a string sends the line to the full decoder, which reads it.
    let escaped = line.replacen("\"van\"", "\"v\\u0061n\"", 1);
    assert!(
        tscx_io::scan::decode(&l, &escaped, &mut fast, &mut Default::default(), false).is_err()
    );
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
                let took =
                    tscx_io::scan::decode(&l, &line, &mut fast, &mut Default::default(), false);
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
        if tscx_io::scan::decode(&l, &line, &mut fast, &mut Default::default(), false).is_ok() {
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

/// A scalar of the seed replaced by another token: what a learnt shape must read (a
/// number, `null`, a boolean) or send on (a string, a number out of range, a malformed
/// one) to the paths that decide.
fn replaced(seed: &str, which: usize, token: &str) -> String {
    let b = seed.as_bytes();
    let (mut in_string, mut escaped) = (false, false);
    let mut scalars = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let c = b[i];
        if in_string {
            match c {
                _ if escaped => escaped = false,
                b'\\' => escaped = true,
                b'"' => in_string = false,
                _ => {}
            }
            i += 1;
            continue;
        }
        if c == b'"' {
            in_string = true;
            i += 1;
            continue;
        }
        if c == b'-' || c.is_ascii_alphanumeric() {
            let start = i;
            while i < b.len()
                && (b[i] == b'.' || b[i] == b'-' || b[i] == b'+' || b[i].is_ascii_alphanumeric())
            {
                i += 1;
            }
            scalars.push((start, i));
            continue;
        }
        i += 1;
    }
    let (a, e) = scalars[which % scalars.len()];
    format!("{}{}{}", &seed[..a], token, &seed[e..])
}

const TOKENS: &[&str] = &[
    "0",
    "-0",
    "1",
    "7.25",
    "-3.5",
    "1e3",
    "2.5E-2",
    "123456789012345678",
    "null",
    "true",
    "false",
    "\"s\"",
    "1e999",
    "01",
    "1.",
    "-",
    "nul",
    "truex",
    "[1]",
    "{}",
    " 4",
];

proptest! {
    #![proptest_config(ProptestConfig { cases: 1000, ..ProptestConfig::default() })]

    /// After learning a line's shape, the decoder reads every line as the full decoder
    /// does: the same frame, or an error where it gives one; whether the line kept the
    /// shape (a value replaced) or not (any other edit), into the same frame or another.
    #[test]
    fn a_learnt_shape_reads_lines_as_the_full_decoder_does(
        which in 0..3usize,
        edit in prop_oneof![
            (0usize..64, prop::sample::select(TOKENS)).prop_map(|(k, t)| (k, t.to_string(), true)),
            (0usize..400, "[\\PC\"{}\\[\\],:0-9.eE+-]{0,6}").prop_map(|(k, t)| (k, t, false)),
        ],
        reuse in any::<bool>(),
    ) {
        let fixture = include_str!("../../../tests/fixtures/overtaking-nominal.jsonl").lines().nth(200).unwrap();
        let plain = SEED.replace("van\\\"1", "van1");
        // A vector attribute missing as a whole, too.
        let no_pos = plain.replace(r#""pos":{"y":2.0,"x":3.0}"#, r#""pos":null"#);
        let seed = [fixture, plain.as_str(), no_pos.as_str()][which];
        let (k, token, value) = edit;
        let line = if value {
            replaced(seed, k, &token)
        } else {
            let mut s: Vec<char> = seed.chars().collect();
            let a = k.min(s.len());
            s.splice(a..a, token.chars());
            s.into_iter().collect()
        };
        let l = layout();
        let mut d = Decoder::default();
        let mut f = SlotFrame::default();
        d.decode(&l, seed, &mut f).unwrap();
        d.decode(&l, seed, &mut f).unwrap();
        prop_assert_eq!(d.read_by_shape(), 1, "the seed's shape is learnt");
        let mut other = SlotFrame::default();
        let got = d.decode(&l, &line, if reuse { &mut f } else { &mut other });
        let mut full = SlotFrame::default();
        let want = Decoder::default().decode_full(&l, &line, &mut full);
        prop_assert_eq!(got.is_ok(), want.is_ok(), "{}: {:?} {:?}", line, got, want);
        if got.is_ok() {
            prop_assert!(same(if reuse { &f } else { &other }, &full), "{}", line);
        }
    }
}

#[test]
fn lines_of_one_shape_are_read_by_their_values() {
    let l = layout();
    let lines: Vec<&str> = include_str!("../../../tests/fixtures/overtaking-nominal.jsonl")
        .lines()
        .collect();
    let mut d = Decoder::default();
    let mut f = SlotFrame::default();
    for line in &lines {
        d.decode(&l, line, &mut f).unwrap();
        let mut full = SlotFrame::default();
        Decoder::default().decode_full(&l, line, &mut full).unwrap();
        assert!(same(&f, &full), "{line}");
    }
    // Every line after the first has the first one's shape.
    assert_eq!(d.read_by_shape() as usize, lines.len() - 1);
    // Another layout (another model, or the same model compiled again) is not the one
    // the shape was learnt for.
    let again = layout();
    d.decode(&again, lines[1], &mut f).unwrap();
    assert_eq!(d.read_by_shape() as usize, lines.len() - 1);
    // Lines of changing shapes, one of them with an escape (the full decoder's), then
    // two shapes in turn for long enough that learning backs off: each line is read as
    // the full decoder reads it.
    let plain = SEED.replace("van\\\"1", "van1");
    let mut turns = vec![lines[5], SEED, lines[7], &plain, lines[9], &plain, SEED];
    turns.extend((0..64).map(|i| if i % 2 == 0 { lines[5] } else { plain.as_str() }));
    for (i, line) in turns.iter().enumerate() {
        d.decode(&again, line, &mut f).unwrap();
        let mut full = SlotFrame::default();
        Decoder::default()
            .decode_full(&again, line, &mut full)
            .unwrap();
        assert!(same(&f, &full), "{i}: {line}");
    }
}

/// A valid frame of the case study's object model: ego, up to three other cars with
/// any subset of their attributes, and the road; finite numbers of any magnitude.
fn valid_frame() -> impl Strategy<Value = Frame> {
    use tscx_model::frame::{Object, Value as V};
    let num = prop_oneof![
        -1e6f64..1e6,
        -1.0f64..1.0,
        (-300i32..300).prop_map(|e| 1.5 * 10f64.powi(e)),
        Just(0.0),
        (-1000i64..1000).prop_map(|n| n as f64),
    ];
    let car = (
        "[a-z][a-z0-9_]{0,7}",
        proptest::option::of((num.clone(), num.clone())),
        proptest::option::of(num.clone()),
        proptest::option::of(any::<bool>()),
        proptest::option::of(any::<bool>()),
    )
        .prop_map(|(id, pos, v, l, r)| {
            let mut attrs = Vec::new();
            if let Some((x, y)) = pos {
                attrs.push(("pos".to_string(), V::Vec2(x, y)));
            }
            if let Some(v) = v {
                attrs.push(("v".to_string(), V::Num(v)));
            }
            if let Some(l) = l {
                attrs.push(("indicators_left".to_string(), V::Bool(l)));
            }
            if let Some(r) = r {
                attrs.push(("indicators_right".to_string(), V::Bool(r)));
            }
            Object {
                id,
                class: "Car".into(),
                attrs,
            }
        });
    (
        num.clone(),
        car.clone(),
        proptest::collection::vec(car, 0..4),
        (num.clone(), num.clone(), num),
    )
        .prop_map(|(t, mut ego, others, (r, m, l))| {
            ego.id = "ego".into();
            let mut objects = vec![ego];
            for (i, mut o) in others.into_iter().enumerate() {
                o.id = format!("{}{i}", o.id);
                objects.push(o);
            }
            objects.push(Object {
                id: "road".into(),
                class: "DoubleLane".into(),
                attrs: vec![
                    ("yR".into(), V::Num(r)),
                    ("yM".into(), V::Num(m)),
                    ("yL".into(), V::Num(l)),
                ],
            });
            Frame {
                t: t.abs(),
                ego: "ego".into(),
                objects,
            }
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

    /// The other way round: a frame in the native contract, as tscx and the interop
    /// scripts write it (compact JSON, no escapes), is always taken by the fast path, and
    /// it reads what the full decoder reads. A fast path that gave up on such lines would
    /// still be correct, and slow; this property makes that a failure.
    #[test]
    fn the_fast_path_takes_every_frame_in_the_native_contract(f in valid_frame()) {
        let l = layout();
        let line = f.to_json().to_string();
        let mut full = SlotFrame::default();
        let r = Decoder::default().decode_full(&l, &line, &mut full);
        prop_assert!(r.is_ok(), "the full decoder refuses a valid frame: {line}: {r:?}");
        let mut fast = SlotFrame::default();
        let took = tscx_io::scan::decode(&l, &line, &mut fast, &mut Default::default(), false).is_ok();
        prop_assert!(took, "the fast path gave up on a native line: {line}");
        prop_assert!(same(&fast, &full), "{line}");
    }
}
