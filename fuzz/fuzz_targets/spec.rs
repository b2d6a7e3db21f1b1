//! The spec front end on any bytes: reading as UTF-8, parsing, checking, and rendering
//! every diagnostic never panic, and every diagnostic's span lies inside the file.
#![no_main]

use libfuzzer_sys::fuzz_target;
use tscx_model::{load, SourceFile};

fuzz_target!(|data: &[u8]| {
    let Ok(file) = SourceFile::from_bytes("fuzz.tsc", data.to_vec()) else {
        return;
    };
    let checked = load(&file);
    for d in &checked.diagnostics {
        assert!(d.span.end as usize <= file.text().len(), "{d:?}");
        let _ = d.headline(&file);
        let _ = d.render(&file, false);
    }
});
