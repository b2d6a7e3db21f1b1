//! `tscx`: context-aware, ante-hoc explanations of driving behaviour from Traffic
//! Sequence Charts. A thin command line over the library crates; it is the only place
//! where errors become reports and exit codes.

/// Output that never panics: `println!` and `eprintln!` of the standard library panic
/// when the output cannot be written (a closed pipe, a full disk). Here a failed write to
/// standard output is remembered, and the command ends with it as its error; a failed
/// write to standard error has nowhere to be reported and is dropped.
mod output {
    use std::io::Write;
    use std::sync::Mutex;

    static FAILED: Mutex<Option<std::io::ErrorKind>> = Mutex::new(None);

    /// `args` on standard output, then `end` (a newline for `println!`, nothing for
    /// `print!`); control characters from the data escaped, as on standard error.
    pub fn out(args: std::fmt::Arguments, end: &str) {
        let Ok(mut failed) = FAILED.lock() else {
            return;
        };
        if failed.is_some() {
            return;
        }
        let text = std::fmt::format(args);
        let mut o = std::io::stdout().lock();
        let text = tscx_reporting::printable(&text);
        if let Err(e) = o
            .write_all(text.as_bytes())
            .and_then(|()| o.write_all(end.as_bytes()))
        {
            *failed = Some(e.kind());
        }
    }

    /// `args` on standard error, then `end`; control characters from the data (a
    /// path, a column's name, a line of the input) escaped.
    pub fn err(args: std::fmt::Arguments, end: &str) {
        raw_err(&tscx_reporting::printable(&std::fmt::format(args)), end);
    }

    /// Text on standard error as it is: a report rendered with its own colours, whose
    /// echo of the source is made printable where it is rendered.
    pub fn raw_err(text: &str, end: &str) {
        let mut e = std::io::stderr().lock();
        let _ = e
            .write_all(text.as_bytes())
            .and_then(|()| e.write_all(end.as_bytes()));
    }

    /// Why standard output could not be written, if it could not; flushing it first.
    pub fn failure() -> Option<std::io::ErrorKind> {
        let flushed = std::io::stdout().lock().flush().err().map(|e| e.kind());
        FAILED.lock().ok().and_then(|f| *f).or(flushed)
    }
}

macro_rules! println {
    ($($t:tt)*) => { $crate::output::out(format_args!($($t)*), "\n") };
}

macro_rules! print {
    ($($t:tt)*) => { $crate::output::out(format_args!($($t)*), "") };
}

macro_rules! eprintln {
    ($($t:tt)*) => { $crate::output::err(format_args!($($t)*), "\n") };
}

// Defined so that `eprint!` in this crate never means the standard library's, which
// panics on a closed standard error; reports go through `output::raw_err`.
#[allow(unused_macros)]
macro_rules! eprint {
    ($($t:tt)*) => { $crate::output::err(format_args!($($t)*), "") };
}

mod analysis;
mod args;
mod batch;
mod cli;
mod compile;
mod demo;
mod formulas;
mod history;
mod library;
mod live;
mod monitor;
mod pictures;
mod simulate;
mod spec;
mod speech;

use std::process::ExitCode;

fn main() -> ExitCode {
    let result = cli::run(std::env::args_os().skip(1).collect());
    // A reader that went away (`tscx check … | head -1`) ends the command quietly.
    let closed = |k: std::io::ErrorKind| k == std::io::ErrorKind::BrokenPipe;
    match (result, output::failure()) {
        (Err(args::Error::Io(e)), _) if closed(e.kind()) => ExitCode::SUCCESS,
        (_, Some(k)) if closed(k) => ExitCode::SUCCESS,
        (_, Some(k)) => {
            eprintln!(
                "error: cannot write to standard output: {}",
                std::io::Error::from(k)
            );
            ExitCode::from(args::EXIT_USAGE)
        }
        (Ok(code), None) => ExitCode::from(code),
        (Err(args::Error::Io(e)), None) => {
            eprintln!("error: cannot write the output: {e}");
            ExitCode::from(args::EXIT_USAGE)
        }
        (Err(e), None) => {
            eprintln!("error: {e}");
            ExitCode::from(args::EXIT_USAGE)
        }
    }
}
