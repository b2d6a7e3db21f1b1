//! Loading what a command runs: a spec (`.tsc`, `builtin:NAME`), checked, its
//! diagnostics printed and `--param` overrides applied, or a plan (`.tscp`) that
//! `tscx compile` wrote. The solver's facts of a spec are decided here, with z3; a
//! plan brings its own, and no solver is asked.

use std::io::IsTerminal;

use tscx_model::{Diagnostic, Model, SourceFile};
use tscx_plan::{Facts, PlanError, Runnable};

pub enum Loaded {
    Run(Box<Runnable>),
    /// The spec has errors; they were printed. Exit code 1.
    SpecErrors,
}

pub fn read(path: &str) -> Result<SourceFile, String> {
    tscx_plan::read_spec(path).map_err(|e| e.to_string())
}

/// Print diagnostics to stderr, in colour when stderr is a terminal.
pub fn print_diagnostics(file: &SourceFile, diags: &[Diagnostic]) {
    let color = std::io::stderr().is_terminal();
    for d in diags {
        crate::output::raw_err(&d.render(file, color), "");
    }
}

/// How much of a spec a command needs.
#[derive(Clone, Copy, PartialEq, Eq)]
pub enum Need {
    /// The checked model only (pictures, words, the analysis itself).
    Model,
    /// The model and the solver's facts, to run it (monitor, demo, report, batch).
    Run,
}

/// Load and check a spec or a plan; `Err` is a usage or I/O error (exit 2).
pub fn load(
    path: &str,
    params: &[(String, String)],
    quiet_warnings: bool,
    need: Need,
) -> Result<Loaded, String> {
    let solver =
        (need == Need::Run).then_some(&tscx_analysis::PlanSolver as &dyn tscx_plan::Solver);
    match tscx_plan::open(path, params, solver) {
        Ok(r) => {
            if !quiet_warnings {
                print_diagnostics(&r.file, &r.warnings);
            }
            Ok(Loaded::Run(Box::new(r)))
        }
        Err(PlanError::NotUtf8(e)) => {
            eprintln!("{e}");
            Ok(Loaded::SpecErrors)
        }
        Err(e @ PlanError::Spec { .. }) => {
            if let PlanError::Spec { file, diagnostics } = &e {
                print_diagnostics(file, diagnostics);
            }
            eprintln!("{e}");
            Ok(Loaded::SpecErrors)
        }
        Err(e) => Err(e.to_string()),
    }
}

/// A loaded spec's model, source and facts, as the commands hold them.
pub fn parts(r: Box<Runnable>) -> (Box<Model>, SourceFile, Facts) {
    let r = *r;
    (Box::new(r.model), r.file, r.facts)
}
