//! Loading a spec for a command: read the file, check it, print its diagnostics, apply
//! `--param` overrides.

use std::io::IsTerminal;

use tscx_model::{Diagnostic, Model, SourceFile};

pub enum Loaded {
    Model(Box<Model>, SourceFile, Vec<Diagnostic>),
    /// The spec has errors; they were printed. Exit code 1.
    SpecErrors,
}

pub fn read(path: &str) -> Result<SourceFile, String> {
    // The library's models need no file: `builtin:overtaking`, `builtin:cut-in`, …
    if let Some(name) = path.strip_prefix("builtin:") {
        return match tscx_library::model(name) {
            Some(m) => Ok(SourceFile::new(m.path, m.spec)),
            None => {
                let names: Vec<&str> = tscx_library::MODELS.iter().map(|m| m.name).collect();
                let help = tscx_reporting::suggestion("model", name, names.iter().copied());
                Err(format!(
                    "no built-in spec `{name}`: {help} (`tscx library` lists them)"
                ))
            }
        };
    }
    let bytes = std::fs::read(path).map_err(|e| format!("cannot read `{path}`: {e}"))?;
    SourceFile::from_bytes(path, bytes).map_err(|e| e.to_string())
}

/// Print diagnostics to stderr, in colour when stderr is a terminal.
pub fn print_diagnostics(file: &SourceFile, diags: &[Diagnostic]) {
    let color = std::io::stderr().is_terminal();
    for d in diags {
        eprint!("{}", d.render(file, color));
    }
}

/// Load and check a spec; `Err` is a usage or I/O error (exit 2).
pub fn load(
    path: &str,
    params: &[(String, String)],
    quiet_warnings: bool,
) -> Result<Loaded, String> {
    let file = match read(path) {
        Ok(f) => f,
        Err(e) if e.contains("error[not-utf8]") => {
            eprintln!("{e}");
            return Ok(Loaded::SpecErrors);
        }
        Err(e) => return Err(e),
    };
    let checked = tscx_model::load(&file);
    let Some(mut model) = checked.model else {
        print_diagnostics(&file, &checked.diagnostics);
        let n = checked.diagnostics.iter().filter(|d| d.is_error()).count();
        eprintln!("{}: {n} error(s)", file.name());
        return Ok(Loaded::SpecErrors);
    };
    if !quiet_warnings {
        print_diagnostics(&file, &checked.diagnostics);
    }
    for (k, v) in params {
        model.set_param(k, v).map_err(|e| e.to_string())?;
    }
    Ok(Loaded::Model(Box::new(model), file, checked.diagnostics))
}
