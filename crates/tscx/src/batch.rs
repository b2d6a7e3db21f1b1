//! `tscx batch`: many drives monitored in parallel into Parquet, with a progress bar,
//! surviving broken files.

use std::io::IsTerminal;
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

use tscx_fleet::table::Tables;
use tscx_fleet::{discover, Batch, Drive, Maps};
use tscx_monitor::{Kind, OutcomeKind};

use crate::args::{spec_path, Common, Error, EXIT_OK, EXIT_SPEC};
use crate::spec::{self, Loaded, Need};

/// How many unexpectable outcomes and failed drives the summary lists by name.
const SHOWN: usize = 20;

/// Some drives failed; the others were monitored.
pub const EXIT_FAILED_DRIVES: u8 = 3;

/// What the summary at the end says.
#[derive(Default)]
struct Totals {
    drives: u64,
    failed: Vec<(String, String)>,
    frames: u64,
    events: [u64; Kind::ALL.len()],
    /// The first [`SHOWN`] unexpectable outcomes, and how many there were.
    unexpectable: Vec<(String, Option<f64>, String, String)>,
    unexpectable_count: usize,
    entered: std::collections::BTreeSet<String>,
    /// Each drive's warnings, with its path.
    warnings: Vec<String>,
}

impl Totals {
    fn add(&mut self, d: &Drive) {
        let path = d.input.path.display().to_string();
        self.drives += 1;
        self.frames += d.frames;
        if let Some(e) = &d.error {
            self.failed.push((path.clone(), e.clone()));
        }
        // Printed once the progress display is done with the terminal.
        for w in &d.warnings {
            self.warnings.push(format!("{path}: {w}"));
        }
        // Every bad frame counts, kept as an event or not.
        let kept = d.events.iter().filter(|e| e.kind == Kind::BadFrame).count() as u64;
        if let Some(i) = Kind::ALL.iter().position(|k| *k == Kind::BadFrame) {
            self.events[i] += d.bad_frames.saturating_sub(kept);
        }
        for e in &d.events {
            if let Some(i) = Kind::ALL.iter().position(|k| *k == e.kind) {
                self.events[i] += 1;
            }
            match e.kind {
                Kind::Enter => {
                    if let Some(x) = &e.explanation {
                        self.entered.insert(x.clone());
                    }
                }
                Kind::Outcome if e.outcome == Some(OutcomeKind::Unexpectable) => {
                    self.unexpectable_count += 1;
                    if self.unexpectable.len() >= SHOWN {
                        continue;
                    }
                    self.unexpectable.push((
                        path.clone(),
                        e.t,
                        e.explanation.clone().unwrap_or_default(),
                        e.manoeuvre.clone().unwrap_or_default(),
                    ));
                }
                _ => {}
            }
        }
    }
}

/// Sort `--map` files into the CSV mapping and the ROS 2 mapping.
fn maps(c: &Common) -> Result<Maps, Error> {
    let mut m = Maps::default();
    for path in c.map.iter().chain(&c.more_maps) {
        m.add(path).map_err(|e| e.to_string())?;
    }
    Ok(m)
}

pub fn run(c: &Common) -> Result<u8, Error> {
    let path = spec_path(c)?;
    let (model, file, facts) = match spec::load(path, &c.params, true, Need::Run)? {
        Loaded::SpecErrors => return Ok(EXIT_SPEC),
        Loaded::Run(r) => spec::parts(r),
    };
    let out = c
        .out
        .as_deref()
        .ok_or_else(|| "tscx batch needs --out EVENTS.parquet".to_string())?;
    if c.rest.is_empty() {
        return Err(String::from(
            "tscx batch SPEC INPUT...: name the drives (files, directories or glob patterns)",
        )
        .into());
    }
    let (inputs, unused) = discover(&c.rest);
    for u in &unused {
        eprintln!("warning: {}: {}", u.named, u.why);
    }
    if inputs.is_empty() {
        return Err(String::from(
            "no drive to monitor: the inputs name no .jsonl, .csv, .mcap or rosbag2 directory",
        )
        .into());
    }
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let (jobs, lowered) = tscx_fleet::jobs(c.jobs, cores);
    if let Some(asked) = lowered {
        eprintln!(
            "warning: --jobs {asked}: at most {} threads per core help; this machine has {cores}, so {jobs} threads",
            tscx_fleet::JOBS_PER_CORE
        );
    }
    let mut history = crate::history::open(c, &model, &file, path, "batch")?;
    let batch = Batch {
        model: &model,
        options: crate::monitor::options_for(&facts, c),
        maps: maps(c)?,
        rate: c.rate,
        keep_frames: history.is_some(),
        progress: Default::default(),
    };
    let layout = tscx_monitor::Layout::new(&model);
    let mut tables = Tables::create(out, &inputs).map_err(|e| e.to_string())?;
    let mut totals = Totals::default();
    let total = inputs.len() as u64;
    let started = Instant::now();
    let tty = std::io::stderr().is_terminal();
    let done = std::sync::atomic::AtomicBool::new(false);
    let result = std::thread::scope(|scope| {
        // The progress display reads the workers' counters; it never slows them.
        let shown = scope.spawn(|| progress(&batch, total, started, tty, &done));
        let r = batch.run(
            &inputs,
            jobs,
            (8 * jobs).max(16),
            |mut d: Drive| -> Result<(), Error> {
                if let Some(h) = history.as_mut() {
                    record(h, &model, &layout, &mut d)?;
                }
                totals.add(&d);
                tables.push(&d).map_err(|e| Error::Usage(e.to_string()))
            },
        );
        done.store(true, Ordering::Relaxed);
        let _ = shown.join();
        r
    });
    result?;
    let drives_path = tables.drives_path().to_string();
    tables.close().map_err(|e| e.to_string())?;
    if let Some(h) = history {
        h.close()?;
    }
    let wall = started.elapsed().as_secs_f64();
    for w in &totals.warnings {
        eprintln!("warning: {w}");
    }
    print_summary(&model, &totals, wall, out, &drives_path);
    Ok(if totals.failed.is_empty() {
        EXIT_OK
    } else {
        EXIT_FAILED_DRIVES
    })
}

/// Record a drive into the history in input order (so that its recurrences do not
/// depend on the number of jobs), annotating its enter events.
fn record(
    h: &mut crate::history::History,
    model: &tscx_model::Model,
    layout: &tscx_monitor::Layout,
    d: &mut Drive,
) -> Result<(), Error> {
    let mut rec = h.recorder_for(model, layout, &d.input.path.display().to_string())?;
    rec.set_extent(0, d.t_first, None);
    let mut at = 0;
    for (frame, n) in &d.steps {
        let end = (at + n).min(d.events.len());
        rec.step(frame.as_ref(), &mut d.events[at..end])?;
        at = end;
    }
    rec.set_extent(d.frames, d.t_first, d.t_last);
    rec.finish()?;
    Ok(())
}

fn progress(
    batch: &Batch,
    total: u64,
    started: Instant,
    tty: bool,
    done: &std::sync::atomic::AtomicBool,
) {
    let p = &batch.progress;
    let bar = tty.then(|| {
        let bar = indicatif::ProgressBar::new(total);
        bar.set_style(
            indicatif::ProgressStyle::with_template(
                "{bar:32.cyan/blue} {pos}/{len} drives  {msg}  ETA {eta}",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        bar
    });
    let mut last_line = Instant::now();
    loop {
        let finished = done.load(Ordering::Relaxed);
        let (n, failed, frames) = (
            p.done.load(Ordering::Relaxed),
            p.failed.load(Ordering::Relaxed),
            p.frames.load(Ordering::Relaxed),
        );
        let rate = frames as f64 / started.elapsed().as_secs_f64().max(1e-3);
        let msg = format!("{:.2} M frames/s  {failed} failed", rate / 1e6);
        match &bar {
            Some(b) => {
                b.set_position(n);
                b.set_message(msg);
            }
            // Without a terminal, a plain line every 5 s.
            None if last_line.elapsed() >= Duration::from_secs(5) || finished => {
                eprintln!("{n}/{total} drives, {frames} frames, {msg}");
                last_line = Instant::now();
            }
            None => {}
        }
        if finished {
            if let Some(b) = &bar {
                b.finish_and_clear();
            }
            return;
        }
        std::thread::sleep(Duration::from_millis(100));
    }
}

fn print_summary(model: &tscx_model::Model, t: &Totals, wall: f64, out: &str, drives: &str) {
    println!(
        "{} drives ({} failed), {} frames in {wall:.2} s ({:.2} M frames/s)",
        t.drives,
        t.failed.len(),
        t.frames,
        t.frames as f64 / wall.max(1e-9) / 1e6
    );
    println!("events: {out}; drives: {drives}");
    let counts: Vec<String> = (Kind::ALL.iter().zip(&t.events))
        .filter(|(_, n)| **n > 0)
        .map(|(k, n)| format!("{} {n}", k.name()))
        .collect();
    println!("  {}", counts.join(", "));
    if t.unexpectable_count == 0 {
        println!("  no unexpectable outcome");
    } else {
        println!("  unexpectable outcomes: {}", t.unexpectable_count);
        for (path, time, e, m) in t.unexpectable.iter().take(SHOWN) {
            let time = time.map_or("?".into(), |x| format!("{x:.2} s"));
            println!("    {path} at {time}: {e}: {m}");
        }
        if t.unexpectable_count > SHOWN {
            println!(
                "    … and {} more (the events table has every one: kind = 'unexpectable')",
                t.unexpectable_count - SHOWN
            );
        }
    }
    let never: Vec<&str> = (model.explanations.iter())
        .map(|e| e.name.as_str())
        .filter(|n| !t.entered.contains(*n))
        .collect();
    if never.is_empty() {
        println!("  every explanation was entered");
    } else {
        println!("  never entered: {}", never.join(", "));
    }
    for (path, why) in t.failed.iter().take(SHOWN) {
        // Most reasons name their file already.
        match why.starts_with(path.as_str()) {
            true => println!("  failed: {why}"),
            false => println!("  failed: {path}: {why}"),
        }
    }
    if t.failed.len() > SHOWN {
        println!(
            "  … and {} more failed (the drives table has every one: failed = true)",
            t.failed.len() - SHOWN
        );
    }
}
