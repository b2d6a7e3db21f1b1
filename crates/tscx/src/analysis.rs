//! `tscx check`: the checker's diagnostics, then the SMT analysis's findings, as text
//! reports or as JSON lines.

use std::io::Write;
use std::time::Instant;

use tscx_analysis::{Analysis, Kind, Options};
use tscx_model::{Model, SourceFile};

use crate::args::{spec_path, Common, Error, EXIT_OK, EXIT_SPEC};
use crate::spec::{self, Loaded};

fn options(c: &Common) -> Options {
    let mut o = Options {
        strict: c.strict,
        emit_smt2: c.emit_smt2.is_some(),
        ..Options::default()
    };
    if let Some(n) = c.extra_objects {
        o.extra_objects = n;
    }
    if let Some(n) = c.overlap_objects {
        o.overlap_objects = n;
    }
    o
}

/// Run the analysis and write the queries when asked.
fn analyse(c: &Common, model: &Model) -> Result<(Analysis, f64), Error> {
    let started = Instant::now();
    let analysis = tscx_analysis::analyse(model, &options(c));
    let secs = started.elapsed().as_secs_f64();
    if let Some(dir) = &c.emit_smt2 {
        std::fs::create_dir_all(dir)
            .map_err(|e| format!("cannot create `{dir}` for --emit-smt2: {e}"))?;
        for q in &analysis.queries {
            let path = std::path::Path::new(dir).join(format!("{}.smt2", q.name));
            std::fs::write(&path, &q.smt2)
                .map_err(|e| format!("cannot write `{}`: {e}", path.display()))?;
        }
    }
    Ok((analysis, secs))
}

pub fn check(c: &Common, json: bool) -> Result<u8, Error> {
    let path = spec_path(c)?;
    if json {
        return check_json(c, path);
    }
    let (model, file, diags) = match spec::load(path, &c.params, false)? {
        Loaded::SpecErrors => return Ok(EXIT_SPEC),
        Loaded::Model(m, f, d) => (m, f, d),
    };
    let mut line = format!(
        "{}: ok: {} explanations, {} manoeuvres, {} nodes",
        file.name(),
        model.explanations.len(),
        model.manoeuvres.len(),
        model.node_count()
    );
    if !diags.is_empty() {
        line.push_str(&format!(", {} warning(s)", diags.len()));
    }
    if c.no_analysis {
        println!("{line}");
        return Ok(EXIT_OK);
    }
    let (analysis, secs) = analyse(c, &model)?;
    let diagnostics: Vec<_> = analysis.findings.iter().map(|f| f.diagnostic()).collect();
    spec::print_diagnostics(&file, &diagnostics);
    for s in &analysis.skipped {
        eprintln!("note: not analysed: {s}");
    }
    for (q, why) in &analysis.undecided {
        eprintln!("note: the solver could not decide {q} ({why}); a finding may be missing there");
    }
    println!("{line}");
    println!("{}", summary(&analysis, secs));
    if let Some(dir) = &c.emit_smt2 {
        println!("{} queries written to {dir}", analysis.queries.len());
    }
    Ok(if analysis.has_errors() {
        EXIT_SPEC
    } else {
        EXIT_OK
    })
}

/// `analysis: no findings (47 queries, 0.08 s)` or the count of each kind.
fn summary(a: &Analysis, secs: f64) -> String {
    let parts: Vec<String> = Kind::ALL
        .iter()
        .filter_map(|k| {
            let n = a.findings.iter().filter(|f| f.kind == *k).count();
            (n > 0).then(|| format!("{n} {}", k.name()))
        })
        .collect();
    let what = if parts.is_empty() {
        "no findings".to_string()
    } else {
        parts.join(", ")
    };
    format!("analysis: {what} ({} queries, {secs:.2} s)", a.query_count)
}

fn check_json(c: &Common, path: &str) -> Result<u8, Error> {
    let file = match spec::read(path) {
        Ok(f) => f,
        Err(e) if e.contains("error[not-utf8]") => {
            println!(
                "{}",
                serde_json::json!({"kind": "not-utf8", "severity": "error", "message": e})
            );
            return Ok(EXIT_SPEC);
        }
        Err(e) => return Err(e.into()),
    };
    let checked = tscx_model::load(&file);
    let mut out = std::io::stdout().lock();
    for d in &checked.diagnostics {
        writeln!(out, "{}", diagnostic_json(&file, d))?;
    }
    let Some(mut model) = checked.model else {
        return Ok(EXIT_SPEC);
    };
    for (k, v) in &c.params {
        model.set_param(k, v).map_err(|e| e.to_string())?;
    }
    if c.no_analysis {
        return Ok(EXIT_OK);
    }
    let (analysis, _) = analyse(c, &model)?;
    for f in &analysis.findings {
        writeln!(out, "{}", f.to_json(&file))?;
    }
    Ok(if analysis.has_errors() {
        EXIT_SPEC
    } else {
        EXIT_OK
    })
}

fn diagnostic_json(file: &SourceFile, d: &tscx_model::Diagnostic) -> serde_json::Value {
    let lc = file.line_col(d.span.start);
    let end = file.line_col(d.span.end);
    serde_json::json!({
        "kind": d.code,
        "severity": d.severity.to_string(),
        "message": d.message,
        "help": d.help,
        "file": file.name(),
        "clauses": [{"line": lc.line, "col": lc.col, "end_line": end.line, "end_col": end.col}],
    })
}
