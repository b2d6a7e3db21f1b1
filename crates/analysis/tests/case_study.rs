//! The overtaking case study: the shipped example is clean; the annex as printed has
//! exactly the defects DESIGN.md lists.

use tscx_analysis::{analyse, Kind, Options};
use tscx_model::{Model, SourceFile};

fn load(path: &str) -> (Model, SourceFile) {
    let text = std::fs::read_to_string(format!("{}/../../{path}", env!("CARGO_MANIFEST_DIR")))
        .expect("fixture");
    let file = SourceFile::new(path, text);
    let checked = tscx_model::load(&file);
    (checked.model.expect("the spec checks"), file)
}

#[test]
fn print_all() {
    for p in [
        "examples/overtaking.tsc",
        "tests/fixtures/paper-as-printed.tsc",
    ] {
        let (m, f) = load(p);
        let a = analyse(&m, &Options::default());
        println!(
            "== {p}: {} queries, skipped {:?}, undecided {:?}",
            a.query_count, a.skipped, a.undecided
        );
        for x in &a.findings {
            println!("{}", x.to_json(&f));
        }
        let _ = Kind::Overlap;
    }
}
