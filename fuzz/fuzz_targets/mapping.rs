//! A mapping file of any text, read as a CSV mapping and as a ROS 2 mapping against the
//! case study: accepted, or an error naming the file (and a line and column inside it when
//! it gives one); nothing panics.
#![no_main]

use std::sync::OnceLock;

use libfuzzer_sys::fuzz_target;
use tscx_io::Mapping;
use tscx_model::layout::Layout;
use tscx_model::{load, Model, SourceFile};
use tscx_ros2::RosMapping;

const SPEC: &str = include_str!("../../examples/overtaking.tsc");

fn model() -> &'static (Model, Layout) {
    static M: OnceLock<(Model, Layout)> = OnceLock::new();
    M.get_or_init(|| {
        let model = load(&SourceFile::new("overtaking.tsc", SPEC)).model;
        let model = model.expect("the case study loads");
        let layout = Layout::new(&model);
        (model, layout)
    })
}

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let (model, layout) = model();
    for e in [
        Mapping::parse("m.toml", text, layout).err(),
        RosMapping::parse("m.toml", text, model).err(),
    ]
    .into_iter()
    .flatten()
    {
        assert_eq!(e.file, "m.toml");
        if let Some((line, col)) = e.at {
            assert!(line >= 1 && col >= 1, "{e}");
            assert!(line <= text.lines().count().max(1) + 1, "{e}");
        }
        let _ = e.to_string();
    }
});
