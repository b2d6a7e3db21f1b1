//! Shared by the command-line tests: the repository root and running `tscx` in it.
#![allow(dead_code)]

use std::path::PathBuf;
use std::process::Command;

pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// `tscx` in the repository root, to be given arguments.
pub fn command() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_tscx"));
    c.current_dir(root());
    c
}

/// Run `tscx ARGS…`: (exit code, stdout, stderr).
pub fn tscx(args: &[&str]) -> (i32, String, String) {
    let out = command().args(args).output().expect("tscx runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// A path in a directory of this test process's own.
pub fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("tscx-cli-{}", std::process::id()));
    std::fs::create_dir_all(&d).expect("temp dir");
    d.join(name)
}
