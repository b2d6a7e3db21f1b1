//! `--history FILE`: a drive recorded into an explanation history, whose recurrence and
//! presentation go onto the enter events; `tscx history FILE …`: the history asked.

use tscx_history::{query, Bands, DriveInfo, Keys, Policy, Recorder, Store};
use tscx_model::{Model, SourceFile};

use crate::args::{Common, Error, Format, EXIT_OK};

impl From<tscx_history::Error> for Error {
    fn from(e: tscx_history::Error) -> Error {
        Error::Usage(e.to_string())
    }
}

/// An open history and how this command records into it.
pub struct History {
    store: Store,
    bands: Bands,
    policy: Policy,
    info: DriveInfo,
}

/// The spec's name in a history: its file name without directories and `.tsc`, or the
/// built-in model's name.
fn spec_name(path: &str) -> String {
    let name = path.strip_prefix("builtin:").unwrap_or(path);
    let base = std::path::Path::new(name)
        .file_name()
        .map_or(name.to_string(), |f| f.to_string_lossy().into_owned());
    base.strip_suffix(".tsc").unwrap_or(&base).to_string()
}

/// The command's history, if it asks for one (`--history`, with `--band`,
/// `--full-first` and `--suppress-within`), checked against the spec.
pub fn open(
    c: &Common,
    model: &Model,
    file: &SourceFile,
    spec_path: &str,
    source: &str,
) -> Result<Option<History>, Error> {
    let Some(path) = &c.history else {
        let policy_given =
            !c.bands.is_empty() || c.full_first.is_some() || c.suppress_within.is_some();
        if policy_given {
            return Err(String::from(
                "--band, --full-first and --suppress-within say how an explanation history presents recurring explanations: give one with --history FILE.sqlite",
            )
            .into());
        }
        return Ok(None);
    };
    let mut bands = Bands::default();
    for b in &c.bands {
        bands
            .push(b)
            .map_err(|e| format!("--band {}: {}", e.entry, e.message))?;
    }
    let layout = tscx_model::layout::Layout::new(model);
    bands
        .check(model, &Keys::new(model, &layout))
        .map_err(|e| format!("--band {}: {}", e.entry, e.message))?;
    let d = Policy::default();
    let policy = Policy {
        full_first: c.full_first.unwrap_or(d.full_first),
        suppress_within: c.suppress_within.unwrap_or(d.suppress_within),
    };
    let options = serde_json::json!({
        "command": c.command,
        "horizon": c.horizon,
        "debounce": c.debounce,
        "hysteresis": c.hysteresis,
        "error": c.errors,
        "look_ahead": c.look_ahead,
        "map": c.map,
        "full_first": policy.full_first,
        "suppress_within": policy.suppress_within,
        "band": c.bands,
    });
    Ok(Some(History {
        store: Store::open(path)?,
        bands,
        policy,
        info: DriveInfo {
            source: source.to_string(),
            spec_name: spec_name(spec_path),
            spec_text: file.text().to_string(),
            options,
        },
    }))
}

impl History {
    /// Start recording a drive.
    pub fn recorder(
        &mut self,
        model: &Model,
        layout: &tscx_monitor::Layout,
    ) -> Result<Recorder<'_>, Error> {
        Ok(Recorder::new(
            &mut self.store,
            &self.info,
            model,
            layout,
            self.bands.clone(),
            self.policy,
        )?)
    }

    /// Start recording a drive from `source` (a batch's file).
    pub fn recorder_for(
        &mut self,
        model: &Model,
        layout: &tscx_monitor::Layout,
        source: &str,
    ) -> Result<Recorder<'_>, Error> {
        self.info.source = source.to_string();
        self.recorder(model, layout)
    }

    /// Commit and close.
    pub fn close(self) -> Result<(), Error> {
        Ok(self.store.close()?)
    }
}

/// The report's section on the history, this drive included: the summary of the spec's
/// explanations with their lead-time distributions. Closes the history.
pub fn report_section(mut h: History, model: &Model) -> Result<String, Error> {
    let rows = query::summary(&mut h.store)?;
    let drives = query::drives(&mut h.store)?
        .rows
        .iter()
        .filter(|r| r[3] == h.info.spec_name.as_str())
        .count();
    let path = h.store.path().to_string();
    let mine: Vec<&query::Summary> = (rows.iter())
        .filter(|s| s.spec == h.info.spec_name)
        .filter(|s| model.explanations.iter().any(|e| e.name == s.explanation))
        .collect();
    let view: Vec<tscx_render::report::HistoryRow> = mine
        .iter()
        .map(|s| tscx_render::report::HistoryRow {
            explanation: &s.explanation,
            context: &s.context,
            occurrences: s.occurrences,
            outcomes: [s.expectable, s.unexpectable, s.none],
            lead_times: &s.lead_times,
            quantiles: s.lead_time_quantiles(),
            sentence: s.sentence(),
        })
        .collect();
    let section = tscx_render::report::history_section(&path, drives, &view);
    h.close()?;
    Ok(section)
}

/// Start a drive's recorder when the command has a history.
pub fn recorder<'h>(
    h: &'h mut Option<History>,
    model: &Model,
    layout: &tscx_monitor::Layout,
) -> Result<Option<Recorder<'h>>, Error> {
    match h {
        Some(h) => Ok(Some(h.recorder(model, layout)?)),
        None => Ok(None),
    }
}

/// Where a command's frames come from, as a history names the drive's source.
pub fn source_of(c: &Common) -> String {
    match (&c.input, c.ros2) {
        (Some(i), _) => i.clone(),
        (None, true) => "ros2:live".into(),
        (None, false) => format!(
            "simulator:{}{}",
            c.scenario.as_deref().unwrap_or("overtaking"),
            c.seed.map_or(String::new(), |s| format!(" seed {s}"))
        ),
    }
}

fn print_table(c: &Common, t: &tscx_history::table::Table) {
    match c.format {
        Format::Text => print!("{}", t.to_text()),
        Format::Json => println!("{}", t.to_json()),
        Format::Csv => print!("{}", t.to_csv()),
    }
}

fn opt(x: Option<f64>) -> String {
    x.map_or("–".into(), |x| format!("{x:.2} s"))
}

fn summary_text(rows: &[query::Summary]) -> String {
    let specs: std::collections::BTreeSet<&str> = rows.iter().map(|s| s.spec.as_str()).collect();
    let mut out = String::new();
    for s in rows {
        let (p5, p50, p95) = s.lead_time_quantiles();
        let spec = if specs.len() > 1 {
            format!("{} / ", s.spec)
        } else {
            String::new()
        };
        out.push_str(&format!(
            "{spec}{} ({}): {} occurrence(s); expectable {}, unexpectable {}, none {}; lead time p5 {}, median {}, p95 {}\n  {}\n",
            s.explanation,
            s.context,
            s.occurrences,
            s.expectable,
            s.unexpectable,
            s.none,
            opt(p5),
            opt(p50),
            opt(p95),
            s.sentence()
        ));
    }
    out
}

/// `tscx history FILE summary|drives|events|explanation NAME`.
pub fn run(c: &Common) -> Result<u8, Error> {
    let usage = "usage: tscx history FILE.sqlite summary|drives|events|explanation NAME";
    let (Some(path), Some(what)) = (c.rest.first(), c.rest.get(1)) else {
        return Err(usage.to_string().into());
    };
    let what = what.as_str();
    let questions = ["summary", "drives", "events", "explanation"];
    if !questions.contains(&what) {
        let hint = tscx_reporting::suggestion("question", what, questions);
        return Err(format!("unknown question `{what}`: {hint}; {usage}").into());
    }
    if what != "events" && (c.explanation.is_some() || c.kind.is_some()) {
        return Err(String::from(
            "--explanation and --kind choose which events `tscx history FILE events` lists",
        )
        .into());
    }
    let name = c.rest.get(2);
    if name.is_some() != (what == "explanation") {
        return Err(match what {
            "explanation" => "tscx history FILE explanation NAME: name the explanation".to_string(),
            _ => format!("tscx history FILE {what} takes no further argument; {usage}"),
        }
        .into());
    }
    let mut store = Store::open_existing(path)?;
    match what {
        "summary" => {
            let rows = query::summary(&mut store)?;
            match c.format {
                Format::Text => print!("{}", summary_text(&rows)),
                _ => print_table(c, &query::summary_table(&rows)),
            }
        }
        "drives" => print_table(c, &query::drives(&mut store)?),
        "events" => {
            let filter = query::EventFilter {
                explanation: c.explanation.clone(),
                kind: c.kind.clone(),
            };
            print_table(c, &query::events(&mut store, &filter)?);
        }
        // The questions were checked above: the last is `explanation`.
        _ => {
            let name = name.map(String::as_str).unwrap_or_default();
            let d = query::explanation(&mut store, name)?;
            match c.format {
                Format::Text => {
                    print!("{}", summary_text(&d.summaries));
                    println!("\nby band:");
                    print!("{}", d.bands.to_text());
                    println!("\noccurrences:");
                    print!("{}", d.occurrences.to_text());
                }
                Format::Json => println!(
                    "{}",
                    serde_json::json!({
                        "summary": query::summary_table(&d.summaries).to_json(),
                        "bands": d.bands.to_json(),
                        "occurrences": d.occurrences.to_json(),
                    })
                ),
                Format::Csv => print!("{}", d.occurrences.to_csv()),
            }
        }
    }
    store.close()?;
    Ok(EXIT_OK)
}
