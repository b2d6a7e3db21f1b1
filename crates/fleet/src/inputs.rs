//! The drives a batch monitors: what the user named, expanded.

use std::collections::HashSet;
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

/// The drives found so far and what gave none, with the directories walked and the
/// drives taken, by canonical path: a drive is taken once however it is spelt or linked,
/// and a directory walked once, so that a link back up the tree ends the walk there.
#[derive(Default)]
struct Found {
    out: Vec<Input>,
    unused: Vec<Unused>,
    walked: HashSet<PathBuf>,
    taken: HashSet<PathBuf>,
    /// Recordings found, those taken before included.
    recordings: usize,
}

/// The path with links, `.` and `..` resolved, or as it is when that fails (a pipe that
/// `<(…)` names, a path that went away meanwhile).
fn canonical(p: &Path) -> PathBuf {
    std::fs::canonicalize(p).unwrap_or_else(|_| p.to_path_buf())
}

/// What a `std::fs::FileType` that is no regular file is, in words, for a note.
fn what(t: std::fs::FileType) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_fifo() {
            return "a FIFO";
        } else if t.is_socket() {
            return "a socket";
        } else if t.is_char_device() || t.is_block_device() {
            return "a device";
        }
    }
    if t.is_dir() {
        "a directory"
    } else {
        "not a regular file"
    }
}

impl Found {
    fn note(&mut self, p: &Path, why: String) {
        self.unused.push(Unused {
            named: p.display().to_string(),
            why,
        });
    }

    /// A drive, unless it was taken already (at its first place).
    fn take(&mut self, path: PathBuf, kind: InputKind) {
        self.recordings += 1;
        if self.taken.insert(canonical(&path)) {
            self.out.push(Input { path, kind });
        }
    }

    /// A path found inside a directory or by a pattern: a recording is taken if it is
    /// a regular file (or a rosbag2 directory), a directory is walked, anything else is
    /// passed over (a recording's name on what is not a file, with a note). `inside`: in
    /// a directory's walk, where a directory walked before is noted (a link to it).
    fn found(&mut self, p: PathBuf, inside: bool) {
        let meta = match std::fs::metadata(&p) {
            Ok(m) => m,
            Err(e) => {
                if InputKind::of(&p).is_some() || p.is_symlink() {
                    self.note(&p, format!("cannot read it: {e}"));
                }
                return;
            }
        };
        match InputKind::of(&p) {
            // A rosbag2 directory is one drive; its .mcap files are not walked again.
            Some(kind) if meta.is_file() || (kind == InputKind::Bag && meta.is_dir()) => {
                self.take(p, kind)
            }
            Some(_) => {
                let why = format!("{}, not a recording: passed over", what(meta.file_type()));
                self.note(&p, why)
            }
            None if meta.is_dir() => self.walk(&p, inside),
            None => {}
        }
    }

    /// Walk directory `dir`, unless it was walked already (then, `inside` another walk,
    /// with a note: a link to a directory walked before).
    fn walk(&mut self, dir: &Path, inside: bool) {
        let real = canonical(dir);
        if !self.walked.insert(real.clone()) {
            if inside {
                let why = format!(
                    "the directory {} is walked once: passed over here",
                    real.display()
                );
                self.note(dir, why);
            }
            return;
        }
        let entries = match std::fs::read_dir(dir) {
            Ok(e) => e,
            Err(e) => {
                self.note(dir, format!("cannot read the directory: {e}"));
                return;
            }
        };
        let mut paths: Vec<PathBuf> = entries.filter_map(|e| e.ok().map(|e| e.path())).collect();
        paths.sort();
        for p in paths {
            self.found(p, true);
        }
    }
}

/// The paths a glob pattern matches, sorted. A `**` is not left to the glob crate, which
/// follows links to directories with no end but the length of a path: glob expands the
/// pattern up to its first `**`, and the rest is matched against what a walk of each
/// directory so found reaches, each directory once.
fn expand(n: &str) -> Result<Vec<PathBuf>, glob::PatternError> {
    let parts: Vec<&str> = n.split('/').collect();
    let Some(at) = parts.iter().position(|c| *c == "**") else {
        let mut found: Vec<PathBuf> = glob::glob(n)?.filter_map(Result::ok).collect();
        found.sort();
        return Ok(found);
    };
    let rest = glob::Pattern::new(&parts[at..].join("/"))?;
    let prefix = match parts[..at].join("/") {
        p if p.is_empty() && n.starts_with('/') => "/".to_string(),
        p => p,
    };
    let bases: Vec<PathBuf> = if prefix.contains(['*', '?', '[']) {
        glob::glob(&prefix)?.filter_map(Result::ok).collect()
    } else {
        vec![PathBuf::from(prefix)]
    };
    if parts.len() == at + 1 {
        // A trailing `**` matches every directory below: walking the bases finds them.
        let here = |b: PathBuf| {
            if b.as_os_str().is_empty() {
                PathBuf::from(".")
            } else {
                b
            }
        };
        return Ok(bases.into_iter().map(here).filter(|b| b.is_dir()).collect());
    }
    let options = glob::MatchOptions {
        require_literal_separator: true,
        ..glob::MatchOptions::new()
    };
    let mut found = Vec::new();
    for base in bases {
        let mut walked = HashSet::new();
        let mut todo = vec![base.clone()];
        while let Some(dir) = todo.pop() {
            if !walked.insert(canonical(&dir)) {
                continue;
            }
            // A pattern starting with `**` is relative to the working directory.
            let at = if dir.as_os_str().is_empty() {
                Path::new(".")
            } else {
                &dir
            };
            let Ok(entries) = std::fs::read_dir(at) else {
                continue;
            };
            for e in entries.filter_map(Result::ok) {
                let p = dir.join(e.file_name());
                let rel = p.strip_prefix(&base).unwrap_or(&p);
                if rest.matches_path_with(rel, options) {
                    found.push(p.clone());
                }
                if p.is_dir() {
                    todo.push(p);
                }
            }
        }
    }
    found.sort();
    found.dedup();
    Ok(found)
}

/// The drives that files, directories and glob patterns name, in the order named
/// (directories and patterns sorted by path), each once: however its path is spelt,
/// through whatever links (paths are compared canonical). Every directory is walked
/// once, so a link back up the tree does not repeat it. A file of an unknown kind named
/// on its own is taken as JSON Lines (and a pipe named on its own is read); inside a
/// directory or a pattern's matches, only regular files are drives: a FIFO, a socket or
/// a device is passed over with a note.
pub fn discover(named: &[String]) -> (Vec<Input>, Vec<Unused>) {
    let mut f = Found::default();
    for n in named {
        let p = Path::new(n);
        if p.exists() {
            match InputKind::of(p) {
                Some(kind) => f.take(p.to_path_buf(), kind),
                None if p.is_dir() => {
                    if f.walked.contains(&canonical(p)) {
                        // Named again: walked once.
                        continue;
                    }
                    let before = f.recordings;
                    f.walk(p, false);
                    if f.recordings == before {
                        f.note(p, "no recording in the directory (.jsonl, .csv, .mcap or a rosbag2 directory)".into());
                    }
                }
                None => f.take(p.to_path_buf(), InputKind::Jsonl),
            }
            continue;
        }
        if !n.contains(['*', '?', '[']) {
            f.note(p, "no such file or directory".into());
            continue;
        }
        match expand(n) {
            Err(e) => f.note(p, format!("not a pattern: {e}")),
            Ok(found) => {
                let before = f.recordings;
                for m in found {
                    f.found(m, false);
                }
                if f.recordings == before {
                    f.note(p, "the pattern matches no recording".into());
                }
            }
        }
    }
    (f.out, f.unused)
}
