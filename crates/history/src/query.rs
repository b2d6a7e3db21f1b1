//! Questions asked of a history: its drives, its events, one explanation, and the
//! global explanation of each explanation (the summary).

use std::collections::BTreeMap;

use rusqlite::params;
use serde_json::{json, Value};

use crate::store::Store;
use crate::table::Table;
use crate::Error;

/// The `q`-quantile of sorted values, interpolated linearly between the closest ranks
/// (the "type 7" definition of R and NumPy); `None` for no values.
pub fn quantile(sorted: &[f64], q: f64) -> Option<f64> {
    let n = sorted.len();
    if n == 0 {
        return None;
    }
    let h = (n - 1) as f64 * q.clamp(0.0, 1.0);
    let (lo, hi) = (h.floor() as usize, h.ceil() as usize);
    Some(sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo]))
}

/// What happened under one explanation over every drive of a history.
#[derive(Clone, Debug, PartialEq)]
pub struct Summary {
    /// The spec's name.
    pub spec: String,
    /// The explanation.
    pub explanation: String,
    /// Its context.
    pub context: String,
    /// What the spec says it means, if it says.
    pub description: Option<String>,
    /// How often it was entered.
    pub occurrences: u64,
    /// Outcomes: expectable, unexpectable, none.
    pub expectable: u64,
    /// Unexpectable outcomes.
    pub unexpectable: u64,
    /// Outcomes with neither within the horizon.
    pub none: u64,
    /// Per manoeuvre performed: (manoeuvre, kind, count), most frequent first.
    pub manoeuvres: Vec<(String, String, u64)>,
    /// The spec's expectable manoeuvres.
    pub f_e: Vec<String>,
    /// The spec's unexpectable manoeuvres.
    pub f_v: Vec<String>,
    /// Every outcome's lead time, sorted.
    pub lead_times: Vec<f64>,
}

impl Summary {
    /// The 5th percentile, the median and the 95th percentile of the lead times.
    pub fn lead_time_quantiles(&self) -> (Option<f64>, Option<f64>, Option<f64>) {
        (
            quantile(&self.lead_times, 0.05),
            quantile(&self.lead_times, 0.5),
            quantile(&self.lead_times, 0.95),
        )
    }

    /// One sentence that generalises over the occurrences.
    pub fn sentence(&self) -> String {
        let what = match &self.description {
            Some(d) => format!("“{d}” ({})", self.explanation),
            None => format!("{} (context {})", self.explanation, self.context),
        };
        let n = self.occurrences;
        if n == 0 {
            return format!("{what} never occurred.");
        }
        let times = |k: u64| {
            if k == 1 {
                "once".to_string()
            } else {
                format!("{k} times")
            }
        };
        let list = |kind: &str| -> String {
            let parts: Vec<String> = (self.manoeuvres.iter())
                .filter(|(_, k, _)| k == kind)
                .map(|(m, _, c)| format!("{m} {}", times(*c)))
                .collect();
            parts.join(", ")
        };
        let occ = if n == 1 { "occurrence" } else { "occurrences" };
        let mut s = if self.expectable > 0 {
            format!(
                "In {} of {n} {occ} of {what} the vehicle did what was expectable ({})",
                self.expectable,
                list("expectable")
            )
        } else {
            format!("In none of {n} {occ} of {what} did the vehicle do what was expectable")
        };
        let never: Vec<&str> = (self.f_v.iter())
            .filter(|m| !self.manoeuvres.iter().any(|(x, _, _)| x == *m))
            .map(String::as_str)
            .collect();
        if self.unexpectable > 0 {
            s.push_str(&format!(
                "; in {} it did what was unexpectable ({})",
                self.unexpectable,
                list("unexpectable")
            ));
            if !never.is_empty() {
                s.push_str(&format!("; it never did {}", or_list(&never)));
            }
        } else if !never.is_empty() {
            s.push_str(&format!("; it never did {}", or_list(&never)));
        }
        if self.none > 0 {
            s.push_str(&format!(
                "; {} ended with neither within the horizon",
                if self.none == 1 {
                    "one".to_string()
                } else {
                    self.none.to_string()
                }
            ));
        }
        let pending = n.saturating_sub(self.expectable + self.unexpectable + self.none);
        if pending > 0 {
            s.push_str(&format!("; {pending} have no outcome recorded"));
        }
        s.push('.');
        s
    }
}

/// A time or value to the microsecond, as the event stream writes them; null if unknown.
fn num(x: Option<f64>) -> Value {
    x.filter(|x| x.is_finite())
        .map_or(Value::Null, |x| json!(tscx_monitor::event::round(x)))
}

fn or_list(xs: &[&str]) -> String {
    match xs {
        [] => String::new(),
        [one] => one.to_string(),
        [init @ .., last] => format!("{} or {last}", init.join(", ")),
    }
}

/// Add the names of a JSON list that `to` lacks.
fn add_all(to: &mut Vec<String>, json: &str) {
    for m in serde_json::from_str::<Vec<String>>(json).unwrap_or_default() {
        if !to.contains(&m) {
            to.push(m);
        }
    }
}

/// Run a query and give each row to `f`.
fn each(
    store: &Store,
    sql: &str,
    mut f: impl FnMut(&rusqlite::Row<'_>) -> rusqlite::Result<()>,
) -> Result<(), Error> {
    let e = |x| store.err(x);
    let mut st = store.conn().prepare(sql).map_err(e)?;
    let mut rows = st.query([]).map_err(e)?;
    while let Some(r) = rows.next().map_err(e)? {
        f(r).map_err(e)?;
    }
    Ok(())
}

/// The summary of the row's spec (column 0) and explanation (column 1), new if need be.
fn entry<'a>(
    by: &'a mut BTreeMap<(String, String), Summary>,
    r: &rusqlite::Row<'_>,
) -> rusqlite::Result<&'a mut Summary> {
    let (spec, explanation): (String, String) = (r.get(0)?, r.get(1)?);
    Ok(by
        .entry((spec.clone(), explanation.clone()))
        .or_insert_with(|| Summary {
            spec,
            explanation,
            context: String::new(),
            description: None,
            occurrences: 0,
            expectable: 0,
            unexpectable: 0,
            none: 0,
            manoeuvres: Vec::new(),
            f_e: Vec::new(),
            f_v: Vec::new(),
            lead_times: Vec::new(),
        }))
}

/// The summary of every explanation of every spec the history has seen, sorted by spec
/// and explanation; explanations of the catalogue that never occurred are included.
pub fn summary(store: &mut Store) -> Result<Vec<Summary>, Error> {
    store.flush()?;
    let store: &Store = store;
    let mut by: BTreeMap<(String, String), Summary> = BTreeMap::new();
    // The catalogue of every version of each spec; the newest version's words win.
    each(store, "SELECT d.spec_name, k.explanation, k.context, k.description, k.expectable, k.unexpectable FROM catalogue k JOIN (SELECT spec_name, spec_hash, max(id) AS newest FROM drive GROUP BY spec_name, spec_hash) d ON d.spec_hash = k.spec_hash ORDER BY d.newest", |r| {
        let s = entry(&mut by, r)?;
        s.context = r.get(2)?;
        s.description = r.get(3)?;
        add_all(&mut s.f_e, &r.get::<_, String>(4)?);
        add_all(&mut s.f_v, &r.get::<_, String>(5)?);
        Ok(())
    })?;
    each(store, "SELECT d.spec_name, s.explanation, min(s.context), count(*) FROM shown s JOIN drive d ON d.id = s.drive GROUP BY d.spec_name, s.explanation", |r| {
        let s = entry(&mut by, r)?;
        if s.context.is_empty() {
            s.context = r.get(2)?;
        }
        s.occurrences = r.get::<_, i64>(3)?.max(0) as u64;
        Ok(())
    })?;
    each(store, "SELECT d.spec_name, o.explanation, o.kind, o.manoeuvre, count(*) FROM outcome o JOIN drive d ON d.id = o.drive GROUP BY d.spec_name, o.explanation, o.kind, o.manoeuvre", |r| {
        let kind: String = r.get(2)?;
        let manoeuvre: Option<String> = r.get(3)?;
        let n = r.get::<_, i64>(4)?.max(0) as u64;
        let s = entry(&mut by, r)?;
        match kind.as_str() {
            "expectable" => s.expectable += n,
            "unexpectable" => s.unexpectable += n,
            _ => s.none += n,
        }
        if let Some(m) = manoeuvre {
            s.manoeuvres.push((m, kind, n));
        }
        Ok(())
    })?;
    each(store, "SELECT d.spec_name, o.explanation, o.lead_time FROM outcome o JOIN drive d ON d.id = o.drive WHERE o.lead_time IS NOT NULL ORDER BY o.lead_time", |r| {
        let lt: f64 = r.get(2)?;
        entry(&mut by, r)?.lead_times.push(lt);
        Ok(())
    })?;
    let mut out: Vec<Summary> = by.into_values().collect();
    for s in &mut out {
        s.manoeuvres
            .sort_by(|a, b| b.2.cmp(&a.2).then_with(|| a.0.cmp(&b.0)));
    }
    Ok(out)
}

/// The summary as a table.
pub fn summary_table(rows: &[Summary]) -> Table {
    let mut t = Table::new(&[
        "spec",
        "explanation",
        "context",
        "occurrences",
        "expectable",
        "unexpectable",
        "none",
        "lead_time_p5",
        "lead_time_median",
        "lead_time_p95",
        "manoeuvres",
        "sentence",
    ]);
    for s in rows {
        let (p5, p50, p95) = s.lead_time_quantiles();
        let r = |x: Option<f64>| {
            x.map(|x| json!((x * 1e6).round() / 1e6))
                .unwrap_or(Value::Null)
        };
        t.rows.push(vec![
            json!(s.spec),
            json!(s.explanation),
            json!(s.context),
            json!(s.occurrences),
            json!(s.expectable),
            json!(s.unexpectable),
            json!(s.none),
            r(p5),
            r(p50),
            r(p95),
            Value::Object(
                s.manoeuvres
                    .iter()
                    .map(|(m, _, n)| (m.clone(), json!(n)))
                    .collect(),
            ),
            json!(s.sentence()),
        ]);
    }
    t
}

/// Every drive: its number, source, start, spec, frames, duration, whether it finished,
/// explanations shown, unexpectable outcomes, and seconds uncovered.
pub fn drives(store: &mut Store) -> Result<Table, Error> {
    store.flush()?;
    let e = |x| store.err(x);
    let mut t = Table::new(&[
        "drive",
        "source",
        "started",
        "spec",
        "spec_hash",
        "frames",
        "duration",
        "finished",
        "shown",
        "unexpectable",
        "uncovered_s",
        "params",
    ]);
    let mut st = store
        .conn()
        .prepare("SELECT d.id, d.source, d.started, d.spec_name, d.spec_hash, d.frames, d.t_last - d.t_first, d.finished IS NOT NULL, coalesce(s.n, 0), coalesce(o.n, 0), coalesce(u.total, 0.0), d.params FROM drive d
            LEFT JOIN (SELECT drive, count(*) AS n FROM shown GROUP BY drive) s ON s.drive = d.id
            LEFT JOIN (SELECT drive, count(*) AS n FROM outcome WHERE kind = 'unexpectable' GROUP BY drive) o ON o.drive = d.id
            LEFT JOIN (SELECT u.drive, total(coalesce(u.end, x.t_last) - u.start) AS total FROM uncovered u JOIN drive x ON x.id = u.drive WHERE u.unknown = 0 GROUP BY u.drive) u ON u.drive = d.id
            ORDER BY d.id")
        .map_err(e)?;
    let mut rows = st.query([]).map_err(e)?;
    while let Some(r) = rows.next().map_err(e)? {
        let params: String = r.get(11).map_err(e)?;
        t.rows.push(vec![
            json!(r.get::<_, i64>(0).map_err(e)?),
            json!(r.get::<_, String>(1).map_err(e)?),
            json!(r.get::<_, String>(2).map_err(e)?),
            json!(r.get::<_, String>(3).map_err(e)?),
            json!(r.get::<_, String>(4).map_err(e)?),
            json!(r.get::<_, i64>(5).map_err(e)?),
            num(r.get(6).map_err(e)?),
            json!(r.get::<_, bool>(7).map_err(e)?),
            json!(r.get::<_, i64>(8).map_err(e)?),
            json!(r.get::<_, i64>(9).map_err(e)?),
            num(r.get(10).map_err(e)?),
            serde_json::from_str(&params).unwrap_or(Value::String(params)),
        ]);
    }
    Ok(t)
}

/// Which events to list.
#[derive(Clone, Debug, Default)]
pub struct EventFilter {
    /// Only this explanation's.
    pub explanation: Option<String>,
    /// Only outcomes of this kind (`expectable`, `unexpectable`, `none`).
    pub kind: Option<String>,
}

/// The events of every drive, in order: `enter` and `leave` of each explanation shown
/// (with its key values and presentation), `outcome`, and `uncovered` / `covered`.
pub fn events(store: &mut Store, filter: &EventFilter) -> Result<Table, Error> {
    store.flush()?;
    let e = |x| store.err(x);
    if let Some(k) = &filter.kind {
        if !matches!(k.as_str(), "expectable" | "unexpectable" | "none") {
            return Err(Error::Unknown {
                message: format!("--kind takes expectable, unexpectable or none, not `{k}`"),
            });
        }
    }
    let mut t = Table::new(&[
        "drive",
        "t",
        "event",
        "explanation",
        "context",
        "binding",
        "manoeuvre",
        "kind",
        "lead_time",
        "presentation",
        "band",
        "key_values",
    ]);
    let ex = filter.explanation.as_deref();
    let kind = filter.kind.as_deref();
    // One union, ordered by drive, time and the stream's order within a frame.
    let sql = "SELECT drive, t, event, explanation, context, binding, manoeuvre, kind, lead_time, presentation, band, key_values FROM (
        SELECT drive, entered AS t, 1 AS o, id AS i, 'enter' AS event, explanation, context, binding, NULL AS manoeuvre, NULL AS kind, NULL AS lead_time, presentation, band, key_values FROM shown WHERE ?2 IS NULL AND (?1 IS NULL OR explanation = ?1)
        UNION ALL SELECT drive, left, 0, id, 'leave', explanation, context, binding, NULL, NULL, NULL, NULL, NULL, NULL FROM shown WHERE left IS NOT NULL AND ?2 IS NULL AND (?1 IS NULL OR explanation = ?1)
        UNION ALL SELECT drive, t, 2, id, 'outcome', explanation, NULL, NULL, manoeuvre, kind, lead_time, NULL, NULL, NULL FROM outcome WHERE (?1 IS NULL OR explanation = ?1) AND (?2 IS NULL OR kind = ?2)
        UNION ALL SELECT drive, start, 1, id, CASE unknown WHEN 1 THEN 'uncovered_unknown' ELSE 'uncovered' END, NULL, NULL, NULL, NULL, NULL, NULL, NULL, NULL, NULL FROM uncovered WHERE ?1 IS NULL AND ?2 IS NULL
        UNION ALL SELECT drive, end, 0, id, 'covered', NULL, NULL, NULL, NULL, NULL, NULL, NULL, NULL, NULL FROM uncovered WHERE end IS NOT NULL AND ?1 IS NULL AND ?2 IS NULL
    ) ORDER BY drive, t, o, i";
    let mut st = store.conn().prepare(sql).map_err(e)?;
    let mut rows = st.query(params![ex, kind]).map_err(e)?;
    let js = |s: Option<String>| -> Value {
        match s {
            None => Value::Null,
            Some(s) => serde_json::from_str(&s).unwrap_or(Value::String(s)),
        }
    };
    while let Some(r) = rows.next().map_err(e)? {
        t.rows.push(vec![
            json!(r.get::<_, i64>(0).map_err(e)?),
            num(r.get(1).map_err(e)?),
            json!(r.get::<_, String>(2).map_err(e)?),
            json!(r.get::<_, Option<String>>(3).map_err(e)?),
            json!(r.get::<_, Option<String>>(4).map_err(e)?),
            js(r.get(5).map_err(e)?),
            json!(r.get::<_, Option<String>>(6).map_err(e)?),
            json!(r.get::<_, Option<String>>(7).map_err(e)?),
            num(r.get(8).map_err(e)?),
            json!(r.get::<_, Option<String>>(9).map_err(e)?),
            json!(r.get::<_, Option<String>>(10).map_err(e)?),
            js(r.get(11).map_err(e)?),
        ]);
    }
    Ok(t)
}

/// One explanation: its summary, its occurrences per band, and every occurrence with
/// its key values, presentation and outcome.
pub struct Detail {
    /// The explanation's summary, once per spec that has it.
    pub summaries: Vec<Summary>,
    /// (band, occurrences, expectable, unexpectable, none).
    pub bands: Table,
    /// Every occurrence.
    pub occurrences: Table,
}

/// The detail of one explanation; an explanation the history never saw is an error
/// that names the ones it has.
pub fn explanation(store: &mut Store, name: &str) -> Result<Detail, Error> {
    let all = summary(store)?;
    let store: &Store = store;
    let e = |x| store.err(x);
    let summaries: Vec<Summary> = (all.iter())
        .filter(|s| s.explanation == name)
        .cloned()
        .collect();
    if summaries.is_empty() {
        let mut names: Vec<&str> = all.iter().map(|s| s.explanation.as_str()).collect();
        names.dedup();
        return Err(Error::Unknown {
            message: format!(
                "{}: no explanation `{name}` in the history: {}",
                store.path(),
                tscx_reporting::suggestion("explanation", name, names.iter().copied())
            ),
        });
    }
    let mut bands = Table::new(&["band", "occurrences", "expectable", "unexpectable", "none"]);
    let mut st = store
        .conn()
        .prepare("SELECT s.band, count(*), sum(o.kind = 'expectable'), sum(o.kind = 'unexpectable'), sum(o.kind = 'none') FROM shown s LEFT JOIN outcome o ON o.shown = s.id WHERE s.explanation = ?1 GROUP BY s.band ORDER BY count(*) DESC, s.band")
        .map_err(e)?;
    let mut rows = st.query(params![name]).map_err(e)?;
    while let Some(r) = rows.next().map_err(e)? {
        bands.rows.push(vec![
            json!(r.get::<_, String>(0).map_err(e)?),
            json!(r.get::<_, i64>(1).map_err(e)?),
            json!(r.get::<_, Option<i64>>(2).map_err(e)?.unwrap_or(0)),
            json!(r.get::<_, Option<i64>>(3).map_err(e)?.unwrap_or(0)),
            json!(r.get::<_, Option<i64>>(4).map_err(e)?.unwrap_or(0)),
        ]);
    }
    let mut occurrences = Table::new(&[
        "drive",
        "entered",
        "left",
        "presentation",
        "band",
        "key_values",
        "outcome",
        "manoeuvre",
        "lead_time",
    ]);
    let mut st = store
        .conn()
        .prepare("SELECT s.drive, s.entered, s.left, s.presentation, s.band, s.key_values, o.kind, o.manoeuvre, o.lead_time FROM shown s LEFT JOIN outcome o ON o.shown = s.id WHERE s.explanation = ?1 ORDER BY s.drive, s.entered, s.id")
        .map_err(e)?;
    let mut rows = st.query(params![name]).map_err(e)?;
    while let Some(r) = rows.next().map_err(e)? {
        let kv: String = r.get(5).map_err(e)?;
        occurrences.rows.push(vec![
            json!(r.get::<_, i64>(0).map_err(e)?),
            num(r.get(1).map_err(e)?),
            num(r.get(2).map_err(e)?),
            json!(r.get::<_, String>(3).map_err(e)?),
            json!(r.get::<_, String>(4).map_err(e)?),
            serde_json::from_str(&kv).unwrap_or(Value::String(kv)),
            json!(r.get::<_, Option<String>>(6).map_err(e)?),
            json!(r.get::<_, Option<String>>(7).map_err(e)?),
            num(r.get(8).map_err(e)?),
        ]);
    }
    Ok(Detail {
        summaries,
        bands,
        occurrences,
    })
}
