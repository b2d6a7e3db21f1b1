//! A ROS 2 bag of any bytes, through the highway-env mapping: reading it to the end gives
//! frames, bad messages and warnings, or an error naming the file; nothing panics, and a
//! reader never loops without end.
#![no_main]

use std::sync::OnceLock;

use libfuzzer_sys::fuzz_target;
use tscx_model::{load, Model, SourceFile};
use tscx_ros2::{BagSource, RosMapping};

const SPEC: &str = include_str!("../../examples/overtaking.tsc");
const MAPPING: &str = include_str!("../../tests/fixtures/ros2/highway-env.toml");

fn model() -> &'static Model {
    static M: OnceLock<Model> = OnceLock::new();
    M.get_or_init(|| {
        let model = load(&SourceFile::new("overtaking.tsc", SPEC)).model;
        model.expect("the case study loads")
    })
}

fuzz_target!(|data: &[u8]| {
    // One file per process, rewritten for every input.
    let path = std::env::temp_dir().join(format!("tscx-fuzz-{}.mcap", std::process::id()));
    if std::fs::write(&path, data).is_err() {
        return;
    }
    let mapping = RosMapping::parse("highway-env.toml", MAPPING, model()).expect("the mapping");
    let Ok(mut source) = BagSource::open(&path, mapping) else {
        return;
    };
    // Every item takes bytes from the file; far more items than bytes means a loop.
    for _ in 0..(data.len() + 16) * 4 {
        match source.next_item() {
            Ok(Some(_)) => {}
            Ok(None) => return,
            Err(e) => {
                assert!(e.to_string().contains("tscx-fuzz-"), "{e}");
                return;
            }
        }
    }
    panic!(
        "no end after {} items from {} bytes",
        (data.len() + 16) * 4,
        data.len()
    );
});
