//! `tscx check`: the checker's diagnostics, then the SMT analysis's findings, as text
//! reports or as JSON lines.

use std::io::{IsTerminal, Write};
use std::time::Instant;

use tscx_analysis::{Analysis, Finding, Kind, Options};
use tscx_model::{Model, SourceFile};

use crate::args::{spec_path, Common, Error, EXIT_OK, EXIT_SPEC};
use crate::spec::{self, Loaded, Need};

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
    let (model, file, diags) = match spec::load(path, &c.params, false, Need::Model)? {
        Loaded::SpecErrors => return Ok(EXIT_SPEC),
        Loaded::Run(r) => (r.model, r.file, r.warnings),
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
    margins(c, &model, false)?;
    Ok(if run.errors { EXIT_SPEC } else { EXIT_OK })
}

/// `--margins`: how much measurement error the model tolerates, per pair of contexts
/// and per context against ⊥; with `--error`, in multiples of the declared bounds, and
/// which pairs the declared model can confuse.
fn margins(c: &Common, model: &tscx_model::Model, json: bool) -> Result<(), Error> {
    if !c.margins {
        if !c.errors.is_empty() {
            return Err(
                String::from("--error on check bounds the margins: give --margins too").into(),
            );
        }
        return Ok(());
    }
    let mut em = tscx_monitor::uncertain::ErrorModel::default();
    for e in &c.errors {
        em.push(e)
            .map_err(|e| format!("--error {}: {}", e.entry, e.message))?;
    }
    em.check(model)
        .map_err(|e| format!("--error {}: {}", e.entry, e.message))?;
    let declared = !em.is_empty();
    // In SI units (a limit of 100 m or m/s), or in multiples of the declared bounds.
    let weight = |obj: &str, attr: &str, k: usize| {
        if declared {
            em.absolute(obj, attr, k)
        } else {
            1.0
        }
    };
    let limit = if declared { 1000.0 } else { 100.0 };
    let started = std::time::Instant::now();
    let found = tscx_analysis::margins::margins(model, limit, &weight).map_err(|e| e.0)?;
    let secs = started.elapsed().as_secs_f64();
    let mut out = std::io::stdout().lock();
    if json {
        for m in &found {
            writeln!(
                out,
                "{}",
                serde_json::json!({
                    "kind": "margin",
                    "a": m.a,
                    "b": m.b,
                    "distance": m.distance,
                    "unit": if declared { "declared bounds" } else { "SI" },
                    "confused": declared.then(|| m.distance.is_some_and(|d| d <= 1.0)),
                    "witness": m.witness.as_ref().map(|(x, y)| [x.to_json(), y.to_json()]),
                })
            )?;
        }
        return Ok(());
    }
    if declared {
        writeln!(out, "margins, in multiples of the declared error bounds (at most 1: the error model can confuse them), {secs:.2} s:")?;
    } else {
        writeln!(out, "margins: the smallest measurement error (L∞ over positions and speeds, SI units) that can confuse two contexts, {secs:.2} s:")?;
    }
    for m in &found {
        let b = m.b.as_deref().unwrap_or("⊥ (no context)");
        let d = match m.distance {
            Some(d) if d <= 0.001 => {
                "< 0.001  (they touch: any error can confuse them)".to_string()
            }
            Some(d) if declared && d <= 1.0 => format!("{d:.3}  confused by the error model"),
            Some(d) => format!("{d:.3}"),
            None => format!(
                "none within {limit} (they differ in what is not measured: a boolean, a road)"
            ),
        };
        writeln!(out, "  {:<14} {:<18} {d}", m.a, b)?;
        if let Some((x, y)) = &m.witness {
            writeln!(out, "      witness: {}", x.to_json())?;
            writeln!(out, "               {}", y.to_json())?;
        }
    }
    Ok(())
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
    drop(out);
    margins(c, &model, true)?;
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
