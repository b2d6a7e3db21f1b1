//! Damaged data never panics: mutated CDR payloads decode to a value or an error, with
//! both decoders agreeing on what they read; mutated and truncated bags give frames,
//! reported bad messages, or an error.

use std::path::PathBuf;

use proptest::prelude::*;
use tscx_model::SourceFile;
use tscx_ros2::assemble::BagSource;
use tscx_ros2::carla;
use tscx_ros2::schema::{get, number};
use tscx_ros2::RosMapping;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn payload() -> Vec<u8> {
    static PAYLOAD: std::sync::OnceLock<Vec<u8>> = std::sync::OnceLock::new();
    PAYLOAD.get_or_init(make_payload).clone()
}

fn make_payload() -> Vec<u8> {
    let sc = tscx_sim::BUILTIN
        .iter()
        .find(|(n, _)| *n == "blocked")
        .expect("scenario");
    let frames = tscx_sim::run(
        &tscx_sim::Scenario::parse(sc.0, sc.1).expect("parses"),
        None,
    );
    let schemas = carla::TOPICS.map(|(_, ty)| carla::schema(ty));
    let m = carla::messages(&schemas, &frames[10], 500_000_000, &|_| 2);
    schemas[1].encode(&m.objects).expect("encodes")
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, ..ProptestConfig::default() })]

    #[test]
    fn mutated_payloads_decode_or_fail_cleanly(
        edits in proptest::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 1..6),
        cut in any::<prop::sample::Index>(),
    ) {
        let s = carla::schema("derived_object_msgs/msg/ObjectArray");
        let mut bytes = payload();
        for (at, b) in &edits {
            let i = at.index(bytes.len());
            bytes[i] = *b;
        }
        let n = cut.index(bytes.len() + 1);
        let bytes = &bytes[..n.max(bytes.len() / 2)];
        let a = s.decode(bytes);
        let b = s.decode_direct(bytes);
        prop_assert_eq!(a.is_ok(), b.is_ok(), "{:?} / {:?}", a.as_ref().err(), b.as_ref().err());
        if let (Ok(a), Ok(b)) = (a, b) {
            prop_assert_eq!(get(&a, "header.stamp.sec").and_then(number), get(&b, "header.stamp.sec").and_then(number));
        }
    }

}

proptest! {
    // Each case reads a whole bag (600 frames), so fewer of them.
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    #[test]
    fn mutated_bags_never_panic(
        edits in proptest::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 1..4),
        cut in any::<prop::sample::Index>(),
    ) {
        let mut bytes = std::fs::read(root().join("tests/fixtures/ros2/highway_overtake.mcap")).expect("fixture");
        for (at, b) in &edits {
            let i = at.index(bytes.len());
            bytes[i] = *b;
        }
        let n = cut.index(bytes.len() + 1);
        let path = std::env::temp_dir().join(format!("tscx-robust-{}.mcap", std::process::id()));
        std::fs::write(&path, &bytes[..n]).expect("write");
        let text = std::fs::read_to_string(root().join("tests/fixtures/ros2/highway-env.toml")).expect("map");
        let spec = std::fs::read_to_string(root().join("examples/overtaking.tsc")).expect("spec");
        let model = tscx_model::load(&SourceFile::new("o.tsc", spec)).model.expect("checks");
        let map = RosMapping::parse("m.toml", &text, &model).expect("mapping");
        let mut src = BagSource::open(&path, map).expect("opens");
        let mut items = 0;
        while let Ok(Some(_)) = src.next_item() {
            items += 1;
            prop_assert!(items < 100_000);
        }
    }
}
