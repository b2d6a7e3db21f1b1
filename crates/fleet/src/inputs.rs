//! The drives a batch monitors: what the user named, expanded.

use std::path::{Path, PathBuf};

/// What kind of recording a drive is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InputKind {
    /// JSON Lines frames in the frame contract.
    Jsonl,
    /// Wide CSV, read through a CSV mapping.
    Csv,
    /// A ROS 2 bag (`.mcap` or a rosbag2 directory), read through a ROS 2 mapping.
    Bag,
}

impl InputKind {
    /// Its name in the drives table.
    pub fn name(self) -> &'static str {
        match self {
            InputKind::Jsonl => "jsonl",
            InputKind::Csv => "csv",
            InputKind::Bag => "bag",
        }
    }

    /// The kind of a path by its name, `None` for a file that is no recording.
    pub fn of(path: &Path) -> Option<InputKind> {
        let s = path.to_string_lossy();
        if tscx_ros2::is_bag(&s) {
            return Some(InputKind::Bag);
        }
        match path.extension().and_then(|e| e.to_str()) {
            Some("jsonl") | Some("ndjson") | Some("json") => Some(InputKind::Jsonl),
            Some("csv") => Some(InputKind::Csv),
            _ => None,
        }
    }
}

/// One drive to monitor.
#[derive(Clone, Debug, PartialEq)]
pub struct Input {
    /// Its path.
    pub path: PathBuf,
    /// What it is.
    pub kind: InputKind,
}

/// Something named that gives no drive, and why.
#[derive(Clone, Debug, PartialEq)]
pub struct Unused {
    /// As the user wrote it.
    pub named: String,
    /// Why it gives no drive.
    pub why: String,
}

fn walk(dir: &Path, out: &mut Vec<Input>, unused: &mut Vec<Unused>) {
    let entries = match std::fs::read_dir(dir) {
        Ok(e) => e,
        Err(e) => {
            unused.push(Unused {
                named: dir.display().to_string(),
                why: format!("cannot read the directory: {e}"),
            });
            return;
        }
    };
    let mut paths: Vec<PathBuf> = entries.filter_map(|e| e.ok().map(|e| e.path())).collect();
    paths.sort();
    for p in paths {
        if let Some(kind) = InputKind::of(&p) {
            // A rosbag2 directory is one drive; its .mcap files are not walked again.
            out.push(Input { path: p, kind });
        } else if p.is_dir() {
            walk(&p, out, unused);
        }
    }
}

/// The drives that files, directories and glob patterns name, in the order named
/// (directories and patterns sorted by path), each once. A file of an unknown kind
/// named on its own is taken as JSON Lines; inside a directory it is passed over.
pub fn discover(named: &[String]) -> (Vec<Input>, Vec<Unused>) {
    let mut out: Vec<Input> = Vec::new();
    let mut unused = Vec::new();
    for n in named {
        let p = Path::new(n);
        if p.exists() {
            match InputKind::of(p) {
                Some(kind) => out.push(Input {
                    path: p.to_path_buf(),
                    kind,
                }),
                None if p.is_dir() => {
                    let before = out.len();
                    walk(p, &mut out, &mut unused);
                    if out.len() == before {
                        unused.push(Unused {
                            named: n.clone(),
                            why: "no recording in the directory (.jsonl, .csv, .mcap or a rosbag2 directory)".into(),
                        });
                    }
                }
                None => out.push(Input {
                    path: p.to_path_buf(),
                    kind: InputKind::Jsonl,
                }),
            }
            continue;
        }
        if !n.contains(['*', '?', '[']) {
            unused.push(Unused {
                named: n.clone(),
                why: "no such file or directory".into(),
            });
            continue;
        }
        match glob::glob(n) {
            Err(e) => unused.push(Unused {
                named: n.clone(),
                why: format!("not a pattern: {e}"),
            }),
            Ok(paths) => {
                let mut found: Vec<PathBuf> = paths.filter_map(Result::ok).collect();
                found.sort();
                let before = out.len();
                for p in found {
                    match InputKind::of(&p) {
                        Some(kind) => out.push(Input { path: p, kind }),
                        None if p.is_dir() => walk(&p, &mut out, &mut unused),
                        None => {}
                    }
                }
                if out.len() == before {
                    unused.push(Unused {
                        named: n.clone(),
                        why: "the pattern matches no recording".into(),
                    });
                }
            }
        }
    }
    // Each drive once, at its first place.
    let mut seen = std::collections::HashSet::new();
    out.retain(|i| seen.insert(i.path.clone()));
    (out, unused)
}
