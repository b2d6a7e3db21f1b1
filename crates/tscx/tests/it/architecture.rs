//! ARCHITECTURE.md's dependency rules hold: every library depends (outside its tests)
//! only on the workspace crates its row allows. The rules are read from the document, so
//! that changing one without the other fails here.

use std::collections::{BTreeMap, BTreeSet};

use crate::common::root;

/// `crate → allowed dependencies`, from the table under "## Dependency rules".
fn rules() -> BTreeMap<String, Option<BTreeSet<String>>> {
    let text = std::fs::read_to_string(root().join("ARCHITECTURE.md")).expect("ARCHITECTURE.md");
    let section = text
        .split("## Dependency rules")
        .nth(1)
        .expect("a section of dependency rules");
    let section = section.split("\n## ").next().unwrap_or("");
    let mut out = BTreeMap::new();
    for line in section.lines().filter(|l| l.starts_with("| `tscx")) {
        let cells: Vec<&str> = line.split('|').map(str::trim).collect();
        let name = cells[1].trim_matches('`').to_string();
        let allowed = cells[2];
        let set = if allowed == "every crate" {
            None
        } else {
            Some(
                allowed
                    .split(',')
                    .map(|c| c.trim().trim_matches('`').to_string())
                    .filter(|c| c.starts_with("tscx"))
                    .collect(),
            )
        };
        out.insert(name, set);
    }
    out
}

#[test]
fn no_crate_depends_against_its_stated_direction() {
    let out = std::process::Command::new(env!("CARGO"))
        .args([
            "metadata",
            "--format-version",
            "1",
            "--no-deps",
            "--offline",
        ])
        .current_dir(root())
        .output()
        .expect("cargo metadata runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let meta: serde_json::Value = serde_json::from_slice(&out.stdout).expect("metadata is JSON");
    let rules = rules();
    let packages = meta["packages"].as_array().expect("packages");
    let names: BTreeSet<String> = packages
        .iter()
        .filter_map(|p| p["name"].as_str().map(str::to_string))
        .collect();
    // Every crate of the workspace has a row, and every row a crate.
    assert_eq!(
        names,
        rules.keys().cloned().collect::<BTreeSet<_>>(),
        "ARCHITECTURE.md's rules name exactly the workspace's crates"
    );
    for p in packages {
        let name = p["name"].as_str().unwrap_or("");
        let Some(Some(allowed)) = rules.get(name) else {
            continue;
        };
        for d in p["dependencies"].as_array().into_iter().flatten() {
            let dep = d["name"].as_str().unwrap_or("");
            if !names.contains(dep) || d["kind"].as_str() == Some("dev") {
                continue;
            }
            assert!(
                allowed.contains(dep),
                "{name} depends on {dep}, which ARCHITECTURE.md does not allow it"
            );
        }
    }
    // Nothing depends on the binary.
    for p in packages {
        for d in p["dependencies"].as_array().into_iter().flatten() {
            assert_ne!(
                d["name"].as_str(),
                Some("tscx"),
                "{} depends on tscx",
                p["name"]
            );
        }
    }
}

/// The run time (plans and the pipeline, and everything they build on) never needs the
/// solver: no z3 and no analysis in its normal dependencies for this machine, so a plan
/// runs where libz3 is not installed.
#[test]
fn the_run_time_crates_build_without_the_solver() {
    for run_time in ["tscx-plan", "tscx-pipeline"] {
        let out = std::process::Command::new(env!("CARGO"))
            .args([
                "tree",
                "-p",
                run_time,
                "-e",
                "normal",
                "--prefix",
                "none",
                "--offline",
            ])
            .current_dir(root())
            .output()
            .expect("cargo tree runs");
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let text = String::from_utf8_lossy(&out.stdout);
        let names: BTreeSet<&str> = text.lines().filter_map(|l| l.split(' ').next()).collect();
        assert!(names.contains("tscx-model"), "{run_time}: {names:?}");
        assert!(run_time == "tscx-plan" || names.contains("tscx-monitor"));
        for solver in ["z3", "z3-sys", "tscx-analysis"] {
            assert!(
                !names.contains(solver),
                "{run_time} needs {solver} to run: {names:?}"
            );
        }
    }
}

/// Every file ARCHITECTURE.md names exists, and every type (and `Type::item`) it names
/// is declared somewhere in the workspace's code: the map stays true as code moves.
#[test]
fn every_path_and_type_the_architecture_names_exists() {
    let text = std::fs::read_to_string(root().join("ARCHITECTURE.md")).expect("ARCHITECTURE.md");
    // Every name the code declares: after a keyword, or first on a line (an enum's
    // variant, a struct's field).
    let mut declared = BTreeSet::new();
    let mut stack = vec![
        root().join("crates"),
        root().join("python/src"),
        root().join("fuzz"),
    ];
    let ident = |s: &str| -> String {
        s.chars()
            .take_while(|c| c.is_alphanumeric() || *c == '_')
            .collect()
    };
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).into_iter().flatten().flatten() {
            let p = e.path();
            if p.is_dir() && !p.ends_with("target") {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "rs") {
                let src = std::fs::read_to_string(&p).unwrap_or_default();
                for line in src.lines() {
                    let line = line
                        .trim_start()
                        .trim_start_matches("pub(crate) ")
                        .trim_start_matches("pub ");
                    declared.insert(ident(line));
                    let words: Vec<&str> = line.split_whitespace().collect();
                    for w in words.windows(2) {
                        if [
                            "struct",
                            "enum",
                            "trait",
                            "type",
                            "fn",
                            "mod",
                            "const",
                            "static",
                            "macro_rules!",
                        ]
                        .contains(&w[0])
                        {
                            declared.insert(ident(w[1]));
                        }
                    }
                }
            }
        }
    }
    // Names of other projects' code that the text explains tscx by.
    let foreign = [
        "LinearReader",
        "DeserializeSeed",
        "Host",
        "Real",
        "from_rational",
        "MSG",
    ];
    let crates: Vec<std::path::PathBuf> = (std::fs::read_dir(root().join("crates"))
        .into_iter()
        .flatten()
        .flatten())
    .map(|e| e.path())
    .collect();
    let mut wrong = Vec::new();
    for token in text.split('`').skip(1).step_by(2) {
        let token = token.trim();
        let path_like = token.contains('/')
            && !token.contains(' ')
            && [
                "crates/",
                "tests/",
                "docs/",
                "examples/",
                "fuzz/",
                "python/",
                ".ci/",
            ]
            .iter()
            .any(|p| token.starts_with(p));
        if path_like {
            let p = token.trim_end_matches('/');
            // A path inside every crate (`tests/it/main.rs`) is said of crates in general.
            let somewhere = root().join(p).exists() || crates.iter().any(|c| c.join(p).exists());
            if !somewhere {
                wrong.push(format!("no file `{token}`"));
            }
            continue;
        }
        // `Type`, `Type::item`, `module::Type::item`, `crate_name::item`.
        let code_like = !token.contains(' ')
            && token
                .chars()
                .all(|c| c.is_alphanumeric() || c == '_' || c == ':')
            && (token.contains("::") || token.chars().next().is_some_and(char::is_uppercase));
        if !code_like || token.chars().all(|c| c.is_uppercase() || c == '_') {
            continue;
        }
        for part in (token.split("::").map(|p| p.trim_matches(':'))).filter(|p| !p.is_empty()) {
            if part.starts_with("tscx_")
                || ["std", "serde", "z3", "crate", "self"].contains(&part)
                || foreign.contains(&part)
            {
                continue;
            }
            if !declared.contains(part) {
                wrong.push(format!("`{part}` of `{token}` is declared nowhere"));
            }
        }
    }
    assert!(
        wrong.is_empty(),
        "ARCHITECTURE.md names what is not there:\n{}",
        wrong.join("\n")
    );
}
