//! `tscx`: context-aware, ante-hoc explanations of driving behaviour from Traffic
//! Sequence Charts. A thin command line over the library crates; it is the only place
//! where errors become reports and exit codes.

mod analysis;
mod cli;
mod demo;
mod live;
mod monitor;
mod pictures;
mod simulate;
mod spec;

use std::process::ExitCode;

fn main() -> ExitCode {
    match cli::run(std::env::args_os().skip(1).collect()) {
        Ok(code) => ExitCode::from(code),
        // A reader that went away (`tscx formulas … | head`) is not an error.
        Err(cli::Error::Io(e)) if e.kind() == std::io::ErrorKind::BrokenPipe => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(cli::EXIT_USAGE)
        }
    }
}
