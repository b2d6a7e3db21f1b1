//! `tscx check`: the checker's diagnostics, then the SMT analysis's findings, as text
//! reports or as JSON lines.

use std::io::{IsTerminal, Write};
use std::time::Instant;

use tscx_analysis::{Analysis, Finding, Kind, Options};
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

/// What a streamed analysis leaves: the run's record, and how many findings of each kind
/// went out.
struct Run {
    analysis: Analysis,
    secs: f64,
    counts: Vec<(Kind, usize)>,
    errors: bool,
}

/// Run the analysis, handing each finding to `each` as it comes (none is kept), and
/// write the queries when asked.
fn analyse(
    c: &Common,
    model: &Model,
    each: &mut dyn FnMut(&Finding) -> std::io::Result<()>,
) -> Result<Run, Error> {
    let started = Instant::now();
    let mut counts: Vec<(Kind, usize)> = Kind::ALL.iter().map(|k| (*k, 0)).collect();
    let mut errors = false;
    let mut failed: Option<std::io::Error> = None;
    let analysis = tscx_analysis::analyse_each(model, &options(c), &mut |f| {
        if let Some(n) = counts.iter_mut().find(|(k, _)| *k == f.kind) {
            n.1 += 1;
        }
        errors |= f.severity == tscx_reporting::Severity::Error;
        if failed.is_none() {
            failed = each(&f).err();
        }
    });
    if let Some(e) = failed {
        return Err(e.into());
    }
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
    Ok(Run {
        analysis,
        secs,
        counts,
        errors,
    })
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
    let color = std::io::stderr().is_terminal();
    let run = analyse(c, &model, &mut |f| {
        let mut err = std::io::stderr().lock();
        err.write_all(f.diagnostic().render(&file, color).as_bytes())
    })?;
    let analysis = &run.analysis;
    for s in &analysis.skipped {
        eprintln!("note: not analysed: {s}");
    }
    for (q, why) in &analysis.undecided {
        eprintln!("note: the solver could not decide {q} ({why}); a finding may be missing there");
    }
    println!("{line}");
    println!("{}", summary(&run));
    if let Some(dir) = &c.emit_smt2 {
        println!("{} queries written to {dir}", analysis.queries.len());
    }
    Ok(if run.errors { EXIT_SPEC } else { EXIT_OK })
}

/// `analysis: no findings (47 queries, 0.08 s)` or the count of each kind.
fn summary(run: &Run) -> String {
    let (a, secs) = (&run.analysis, run.secs);
    let parts: Vec<String> = (run.counts.iter())
        .filter(|(_, n)| *n > 0)
        .map(|(k, n)| format!("{n} {}", k.name()))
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
    let run = analyse(c, &model, &mut |f| writeln!(out, "{}", f.to_json(&file)))?;
    Ok(if run.errors { EXIT_SPEC } else { EXIT_OK })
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
