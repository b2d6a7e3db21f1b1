//! The drive report: one self-contained HTML file (inline SVG and CSS, no script, nothing
//! fetched) with the paper's evaluation figure for the drive, the events, each
//! explanation's outcome and lead time, the uncovered stretches, the run's statistics and
//! the pictures of every explanation that was shown.

use std::fmt::Write;

use tscx_model::layout::{Layout, SlotFrame};
use tscx_model::Model;
use tscx_monitor::{Event, Kind, Stats};

use crate::style::palette::*;
use crate::style::{Paint, Rect, Stroke, Text};
use crate::svg::{escape, Svg};
use crate::{explanation, FONT};

/// One plotted signal over time.
#[derive(Clone, Debug)]
pub struct Series {
    /// The legend's name of the series.
    pub name: String,
    /// Which panel: signals with the same unit share one.
    pub panel: usize,
    /// (time, value) per frame; NaN where the signal is missing.
    pub points: Vec<(f64, f64)>,
}

/// A recorded drive, for its report.
pub struct Drive<'a> {
    /// The report's heading.
    pub title: String,
    /// The figure's series.
    pub series: Vec<Series>,
    /// The title of each panel of the figure, by `Series::panel`.
    pub panels: Vec<String>,
    /// Every event of the drive.
    pub events: &'a [Event],
    /// The monitor's statistics.
    pub stats: &'a Stats,
    /// The drive on its map (an SVG), when the positions came through one.
    pub plan: Option<String>,
    /// The lane lines across the road (their y), drawn in the lateral panel (the panel
    /// whose title begins with "lateral").
    pub lanes: Vec<(String, f64)>,
}

const BANDS: [&str; 6] = [
    "#4c8df6", "#7a5af5", "#f08c2e", "#2aa876", "#c2417a", "#5b6b82",
];
const LINES: [&str; 6] = [
    "#1f6feb", "#d1242f", "#2e8b3d", "#8250df", "#e8790c", "#1b9aaa",
];

/// Intervals in which each explanation was active: (explanation, from, to).
pub fn bands(events: &[Event], end: f64) -> Vec<(String, f64, f64)> {
    let mut open: Vec<(String, f64)> = Vec::new();
    let mut out = Vec::new();
    for e in events {
        let (Some(name), Some(t)) = (&e.explanation, e.t) else {
            continue;
        };
        match e.kind {
            Kind::Enter => open.push((name.clone(), t)),
            Kind::Leave => {
                if let Some(i) = open.iter().position(|(n, _)| n == name) {
                    let (n, t0) = open.remove(i);
                    out.push((n, t0, t));
                }
            }
            _ => {}
        }
    }
    out.extend(open.into_iter().map(|(n, t0)| (n, t0, end)));
    out.sort_by(|a, b| a.1.total_cmp(&b.1));
    out
}

/// Uncovered stretches (⊥: every context false): (from, to). A stretch in which no
/// context holds for certain but some are unknown is not one.
pub fn uncovered(events: &[Event], end: f64) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    let mut start = None;
    for e in events {
        match (e.kind, e.t) {
            (Kind::Uncovered, Some(t)) => start = Some(t),
            (Kind::Covered | Kind::UncoveredUnknown, Some(t)) => {
                if let Some(s) = start.take() {
                    out.push((s, t));
                }
            }
            _ => {}
        }
    }
    if let Some(s) = start {
        out.push((s, end));
    }
    out
}

/// The evaluation figure: each panel's signals over time, a shaded band per recognised
/// context labelled with its explanation, a dashed line where a monitor first recognises
/// its context.
pub fn figure(model: &Model, d: &Drive) -> String {
    // Two rows of band labels above the panels; each panel's title and legend in the gap
    // above it, so that no data line crosses them.
    let (w, panel_h, left, top) = (1000.0, 170.0, 64.0, 62.0);
    let t0 = d
        .series
        .iter()
        .flat_map(|s| s.points.first())
        .map(|p| p.0)
        .fold(f64::INFINITY, f64::min);
    let t1 = d
        .series
        .iter()
        .flat_map(|s| s.points.last())
        .map(|p| p.0)
        .fold(f64::NEG_INFINITY, f64::max);
    let (t0, t1) = if t0.is_finite() && t1 > t0 {
        (t0, t1)
    } else {
        (0.0, 1.0)
    };
    let n = d.panels.len().max(1);
    let h = top + n as f64 * (panel_h + 26.0) + 30.0;
    let x = |t: f64| left + (t - t0) / (t1 - t0) * (w - left - 20.0);
    let mut s = Svg::default();
    s.open_group("evaluation-figure", &[]);
    let names: Vec<&str> = model.explanations.iter().map(|e| e.name.as_str()).collect();
    let bottom = top + n as f64 * (panel_h + 26.0) - 26.0;
    // Where each row of band labels is taken up to: a label goes on the first row it
    // fits, shortened with "…" when it fits on neither.
    let mut rows = [f64::NEG_INFINITY; 2];
    for (name, a, b) in bands(d.events, t1) {
        let colour = BANDS[names.iter().position(|x| *x == name).unwrap_or(0) % BANDS.len()];
        s.open_group("band", &[("data-explanation", &name)]);
        s.rect(
            Rect::new(x(a), top, (x(b) - x(a)).max(1.0), bottom - top),
            Paint::fill(colour).opacity(0.28),
            "band-area",
        );
        let centre = (x(a) + x(b)) / 2.0;
        let width = |t: &str| 7.0 * t.chars().count() as f64;
        let (k, label, at) = match rows
            .iter()
            .position(|&r| centre - width(&name) / 2.0 > r + 6.0)
        {
            Some(k) => (k, name.clone(), centre),
            None => {
                // On the freer row, as much of the name as fits in its band.
                let k = if rows[0] <= rows[1] { 0 } else { 1 };
                let room = ((x(b) - x(a)).max(14.0) / 7.0) as usize;
                let label = if name.chars().count() > room {
                    name.chars()
                        .take(room.saturating_sub(1).max(1))
                        .collect::<String>()
                        + "…"
                } else {
                    name.clone()
                };
                let at = centre.max(rows[k] + 6.0 + width(&label) / 2.0);
                (k, label, at)
            }
        };
        rows[k] = at + width(&label) / 2.0;
        s.text(
            (at, top - 36.0 + 16.0 * k as f64),
            &label,
            Text::new(12.0, INK).middle(),
            "band-label",
        );
        s.close_group();
    }
    for (a, b) in uncovered(d.events, t1) {
        s.rect(
            Rect::new(x(a), bottom + 2.0, (x(b) - x(a)).max(1.0), 8.0),
            Paint::fill(MUTED),
            "uncovered",
        );
    }
    for e in d.events.iter().filter(|e| e.kind == Kind::Enter) {
        if let Some(t) = e.t {
            s.line(
                (x(t), top),
                (x(t), bottom),
                Stroke::new(INK, 1.2).dash("5,4"),
                "recognition",
            );
        }
    }
    // Under an error model: where a context possibly held before it certainly did (or
    // without it ever certainly holding), a hollow marker on the ⊥ bar's row, clear of
    // the axis's numbers.
    for e in d.events.iter().filter(|e| e.kind == Kind::Possible) {
        if let Some(t) = e.t {
            s.circle((x(t), bottom + 6.0), 4.5, WHITE, POSSIBLE, "possible");
        }
    }
    for (p, title) in d.panels.iter().enumerate() {
        let py = top + p as f64 * (panel_h + 26.0);
        let pts: Vec<(f64, f64)> = d
            .series
            .iter()
            .filter(|s| s.panel == p)
            .flat_map(|s| s.points.iter().copied())
            .collect();
        let (mut lo, mut hi) = pts
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                (a.min(p.1), b.max(p.1))
            });
        if !lo.is_finite() {
            (lo, hi) = (0.0, 1.0);
        }
        // The lateral panel spans the road: its lane lines are drawn in it.
        if title.starts_with("lateral") {
            for (_, v) in &d.lanes {
                (lo, hi) = (lo.min(*v), hi.max(*v));
            }
        }
        if hi - lo < 1e-9 {
            hi = lo + 1.0;
        }
        let pad = (hi - lo) * 0.08;
        let (lo, hi) = (lo - pad, hi + pad);
        let y = |v: f64| py + panel_h - (v - lo) / (hi - lo) * panel_h;
        s.rect(
            Rect::new(left, py, w - left - 20.0, panel_h),
            Paint::NONE.stroke(Stroke::new(SLATE, 1.0)),
            "panel",
        );
        let step = nice_step((hi - lo) * 2.0);
        let mut v = (lo / step).ceil() * step;
        while v <= hi + 1e-9 {
            s.line(
                (left - 4.0, y(v)),
                (left, y(v)),
                Stroke::new(SLATE, 1.0),
                "tick",
            );
            s.line(
                (left, y(v)),
                (w - 20.0, y(v)),
                Stroke::new(GRID, 0.8),
                "grid",
            );
            s.text(
                (left - 6.0, y(v) + 4.0),
                &tscx_model::formula::fmt_num((v * 100.0).round() / 100.0),
                Text::new(11.0, SLATE).end(),
                "tick-label",
            );
            v += step;
        }
        s.text(
            (left, py - 6.0),
            title,
            Text::new(12.0, SLATE),
            "panel-title",
        );
        // The lateral panel: the road's lane lines, dashed, named at the right.
        if title.starts_with("lateral") {
            for (name, v) in &d.lanes {
                if *v < lo || *v > hi {
                    continue;
                }
                s.line(
                    (left, y(*v)),
                    (w - 20.0, y(*v)),
                    Stroke::new(SLATE, 1.0).dash("6,4"),
                    "lateral-lane",
                );
                s.text(
                    (w - 16.0, y(*v) + 4.0),
                    name,
                    Text::new(10.0, SLATE),
                    "lane-label",
                );
            }
        }
        let mut legend_x = w - 20.0;
        for (k, ser) in d.series.iter().enumerate().filter(|(_, s)| s.panel == p) {
            let c = LINES[k % LINES.len()];
            let mut path = String::new();
            let mut pen = false;
            for &(t, v) in &ser.points {
                if !v.is_finite() {
                    pen = false;
                    continue;
                }
                let _ = write!(
                    path,
                    "{}{:.1},{:.1} ",
                    if pen { "L" } else { "M" },
                    x(t),
                    y(v)
                );
                pen = true;
            }
            s.path(&path, c, "series");
            s.text(
                (legend_x, py - 6.0),
                &ser.name,
                Text::new(12.0, c).end(),
                "legend",
            );
            legend_x -= 12.0 + 7.0 * ser.name.chars().count() as f64;
        }
    }
    // Each outcome where it happened, on the top edge: green expectable, red
    // unexpectable, grey none.
    let mut outcomes: Vec<&Event> = d
        .events
        .iter()
        .filter(|e| e.kind == Kind::Outcome)
        .collect();
    // The unexpectable on top of the others.
    outcomes.sort_by_key(|e| match e.outcome {
        Some(tscx_monitor::OutcomeKind::Unexpectable) => 2,
        Some(tscx_monitor::OutcomeKind::Expectable) => 1,
        _ => 0,
    });
    for e in outcomes {
        if let Some(t) = e.t {
            let fill = match e.outcome {
                Some(tscx_monitor::OutcomeKind::Expectable) => GREEN,
                Some(tscx_monitor::OutcomeKind::Unexpectable) => RED,
                _ => MUTED,
            };
            s.circle((x(t), top), 5.5, fill, WHITE, "outcome");
        }
    }
    let ay = bottom + 26.0;
    let step = nice_step(t1 - t0);
    let mut t = (t0 / step).ceil() * step;
    while t <= t1 + 1e-9 {
        s.line(
            (x(t), bottom),
            (x(t), bottom + 4.0),
            Stroke::new(SLATE, 1.0),
            "tick",
        );
        s.text(
            (x(t), ay),
            &tscx_model::formula::fmt_num((t * 100.0).round() / 100.0),
            Text::new(11.0, SLATE).middle(),
            "tick-label",
        );
        t += step;
    }
    s.text(
        (w - 20.0, ay + 14.0),
        "t [s]",
        Text::new(11.0, SLATE).end(),
        "axis-title",
    );
    s.close_group();
    format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" viewBox=\"0 0 {w} {h}\" width=\"100%\" font-family=\"{FONT}\">\n{}</svg>",
        s.finish()
    )
}

fn nice_step(span: f64) -> f64 {
    let raw = span / 10.0;
    let mag = 10f64.powf(raw.log10().floor());
    let n = raw / mag;
    mag * if n < 1.5 {
        1.0
    } else if n < 3.5 {
        2.0
    } else if n < 7.5 {
        5.0
    } else {
        10.0
    }
}

/// The whole report.
pub fn html(model: &Model, d: &Drive) -> String {
    let mut h = String::new();
    let _ = write!(
        h,
        "<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{}</title>\n<style>\
body{{font-family:system-ui,-apple-system,'Segoe UI',Roboto,Arial,sans-serif;margin:0;background:#f3f5f8;color:#1d2330}}\
header{{background:#18202e;color:#fff;padding:18px 28px}}header h1{{margin:0;font-size:24px}}header p{{margin:4px 0 0;color:#b7c1d3}}\
main{{padding:18px 28px}}section{{background:#fff;border-radius:12px;padding:16px 20px;margin-bottom:18px;box-shadow:0 1px 3px rgba(20,30,50,.12)}}\
h2{{margin:0 0 10px;font-size:18px}}table{{border-collapse:collapse;width:100%;font-size:14px}}th,td{{text-align:left;padding:5px 8px;border-bottom:1px solid #e6e9ee}}\
th{{color:#5d6778;font-weight:600}}.expectable{{color:{GREEN}}}.unexpectable{{color:{RED}}}.none{{color:#5d6778}}\
.pictures svg{{max-width:100%;height:auto;display:block;margin:10px 0 24px}}.muted{{color:#5d6778}}\
</style></head><body>\n<header><h1>Drive report</h1><p>{}</p></header><main>\n",
        escape(&d.title),
        escape(&d.title)
    );
    // The figure.
    if let Some(plan) = &d.plan {
        let _ = write!(h, "<section class=\"plan\"><h2>The drive on the map</h2>\n<p class=\"muted\">The map's lanes around the drive (OpenDRIVE), ego's path in blue, a dot where each explanation was entered.</p>\n{plan}\n</section>\n");
    }
    let possible = if d.events.iter().any(|e| e.kind == Kind::Possible) {
        " Amber circle: a context possibly held, within the sensors' error bounds, but not certainly."
    } else {
        ""
    };
    let _ = write!(h, "<section><h2>Recognised contexts over the drive</h2>\n<p class=\"muted\">Shaded: the explanation shown while its context held. Dashed: where a monitor first recognised its context. Grey bar: no context held (⊥).{possible}</p>\n{}\n</section>\n", figure(model, d));
    // Outcomes.
    h.push_str("<section><h2>Outcomes</h2><table><tr><th>explanation</th><th>context</th><th>entered</th><th>outcome</th><th>manoeuvre</th><th>lead time</th></tr>\n");
    let mut entered: Vec<(String, f64)> = Vec::new();
    for e in d.events {
        match e.kind {
            Kind::Enter => entered.push((
                e.explanation.clone().unwrap_or_default(),
                e.t.unwrap_or(0.0),
            )),
            Kind::Outcome => {
                let name = e.explanation.clone().unwrap_or_default();
                let at = entered
                    .iter()
                    .position(|(n, _)| *n == name)
                    .map(|i| entered.remove(i).1);
                let kind = e.outcome.map_or("none", |k| k.name());
                let _ = writeln!(
                    h,
                    "<tr><td>{}</td><td>{}</td><td>{}</td><td class=\"{kind}\">{kind}</td><td>{}</td><td>{}</td></tr>",
                    escape(&name),
                    escape(e.context.as_deref().unwrap_or("")),
                    at.map_or("–".into(), |t| format!("{t:.2} s")),
                    escape(e.manoeuvre.as_deref().unwrap_or("–")),
                    e.lead_time.map_or("–".into(), |l| format!("{l:.2} s"))
                );
            }
            _ => {}
        }
    }
    h.push_str("</table></section>\n");
    // Uncovered.
    let end = d.stats.last_t.unwrap_or(0.0);
    let unc = uncovered(d.events, end);
    let _ = write!(h, "<section><h2>Uncovered stretches (⊥)</h2>");
    if unc.is_empty() {
        h.push_str("<p>None: some explanation applied throughout.</p>");
    } else {
        h.push_str("<table><tr><th>from</th><th>to</th><th>duration</th></tr>");
        for (a, b) in &unc {
            let _ = write!(
                h,
                "<tr><td>{a:.2} s</td><td>{b:.2} s</td><td>{:.2} s</td></tr>",
                b - a
            );
        }
        h.push_str("</table>");
    }
    h.push_str("</section>\n");
    // Events.
    h.push_str("<section><h2>Events</h2><table><tr><th>t</th><th>event</th><th>explanation</th><th>context</th><th>details</th></tr>\n");
    for e in d.events {
        let details = match e.kind {
            Kind::Enter | Kind::Leave => e
                .binding
                .iter()
                .map(|(r, o)| format!("{r}={o}"))
                .collect::<Vec<_>>()
                .join(" "),
            Kind::Outcome => format!(
                "{} {}{}",
                e.outcome.map_or("none", |k| k.name()),
                e.manoeuvre.as_deref().unwrap_or(""),
                e.lead_time
                    .map_or(String::new(), |l| format!(", lead time {l:.2} s"))
            ),
            Kind::BadFrame => format!(
                "line {}: {} {}",
                e.frame,
                e.field.as_deref().unwrap_or(""),
                e.message.as_deref().unwrap_or("")
            ),
            Kind::Unknown => format!("missing: {}", e.missing.join(", ")),
            Kind::Possible => format!(
                "{} possibly holds (for some ground truths within the error bounds), not certainly",
                e.binding
                    .iter()
                    .map(|(r, o)| format!("{r}={o}"))
                    .collect::<Vec<_>>()
                    .join(" ")
            ),
            _ => String::new(),
        };
        let _ = writeln!(
            h,
            "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            e.t.map_or("–".into(), |t| format!("{t:.2}")),
            e.kind.name(),
            escape(e.explanation.as_deref().unwrap_or("")),
            escape(e.context.as_deref().unwrap_or("")),
            escape(&details)
        );
    }
    h.push_str("</table></section>\n");
    // Statistics.
    let st = d.stats;
    let _ = write!(
        h,
        "<section><h2>Statistics</h2><table><tr><th>frames</th><td>{}</td></tr><tr><th>bad frames</th><td>{}</td></tr><tr><th>stream time</th><td>{:.2} s</td></tr><tr><th>evaluation per frame</th><td>p50 {} ns, p99 {} ns, max {} ns</td></tr><tr><th>uncovered</th><td>{:.1} % of the time</td></tr><tr><th>events</th><td>{}</td></tr></table></section>",
        st.frames,
        st.bad_frames,
        st.duration(),
        st.quantile_ns(0.5),
        st.quantile_ns(0.99),
        st.max_ns,
        st.uncovered_share() * 100.0,
        Kind::ALL.iter().zip(st.events).filter(|(_, n)| *n > 0).map(|(k, n)| format!("{} {n}", k.name())).collect::<Vec<_>>().join(", ")
    );
    h.push('\n');
    // Pictures of the explanations that were shown.
    h.push_str("<section class=\"pictures\"><h2>The explanations shown</h2>\n");
    for e in &model.explanations {
        if d.events
            .iter()
            .any(|x| x.kind == Kind::Enter && x.explanation.as_deref() == Some(&e.name))
        {
            let p = explanation(model, e);
            let doc = p.document();
            h.push_str(&doc);
        }
    }
    h.push_str("</section>\n</main></body></html>\n");
    h
}

/// A `--plot` item that is neither `distance` nor `ID.ATTRIBUTE[.x|.y]`.
#[derive(Debug, Clone, PartialEq)]
pub struct PlotError(pub String);

impl std::fmt::Display for PlotError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "--plot: `{}` is not `distance` or ID.ATTRIBUTE[.x|.y]",
            self.0
        )
    }
}

impl std::error::Error for PlotError {}

/// A plotted signal: `distance` (ego to the explained car, along x) or `ID.ATTR[.x|.y]`.
enum Signal {
    Distance,
    Attr {
        id: String,
        attr: String,
        comp: Option<String>,
    },
}

/// The signals of `--plot` (`distance`, `ID.ATTR[.x|.y]`, comma-separated), or the
/// default figure: distance to the explained car and both lateral positions.
fn signals(plot: Option<&str>) -> Result<Vec<(Signal, usize, String)>, PlotError> {
    match plot {
        None => Ok(vec![
            (Signal::Distance, 0, "distance ego → other".into()),
            (
                Signal::Attr {
                    id: "ego".into(),
                    attr: "pos".into(),
                    comp: Some("y".into()),
                },
                1,
                "ego.pos.y".into(),
            ),
            (
                Signal::Attr {
                    id: "".into(),
                    attr: "pos".into(),
                    comp: Some("y".into()),
                },
                1,
                "other.pos.y".into(),
            ),
        ]),
        Some(list) => list
            .split(',')
            .enumerate()
            .map(|(i, item)| {
                let item = item.trim();
                if item == "distance" {
                    return Ok((Signal::Distance, i, item.to_string()));
                }
                let mut parts = item.splitn(3, '.');
                let (Some(id), Some(attr)) = (parts.next(), parts.next()) else {
                    return Err(PlotError(item.to_string()));
                };
                let comp = parts.next().map(str::to_string);
                Ok((
                    Signal::Attr {
                        id: id.into(),
                        attr: attr.into(),
                        comp,
                    },
                    i,
                    item.to_string(),
                ))
            })
            .collect(),
    }
}

/// One frame for the figure: its time, every object's position, the custom signals.
type Sample = (f64, Vec<(String, f64, f64)>, Vec<f64>);

/// Collects what the report's figure plots, frame by frame.
pub struct Recorder {
    wanted: Vec<(Signal, usize, String)>,
    samples: Vec<Sample>,
    /// The first frame's scalar attributes of objects without a position (the road's
    /// lane lines among them).
    fixed: Vec<(String, String, f64)>,
    layout: Layout,
    plot_given: bool,
}

impl Recorder {
    /// A recorder of the signals `plot` names (see [`PlotError`] for the syntax), or of
    /// the default figure.
    pub fn new(plot: Option<&str>, layout: &Layout) -> Result<Recorder, PlotError> {
        Ok(Recorder {
            wanted: signals(plot)?,
            samples: Vec::new(),
            fixed: Vec::new(),
            layout: layout.clone(),
            plot_given: plot.is_some(),
        })
    }

    fn value(&self, f: &SlotFrame, id: &str, attr: &str, comp: &Option<String>) -> f64 {
        let Some(o) = f.find(id) else { return f64::NAN };
        let cl = &self.layout.classes[f.objects[o].class.0];
        let Some(a) = cl.attr_name.iter().position(|n| n == attr) else {
            return f64::NAN;
        };
        let slot = cl.attr_slot[a] + usize::from(comp.as_deref() == Some("y"));
        f.slot(o, slot)
    }

    /// Record the plotted values of one frame.
    pub fn record(&mut self, frame: &SlotFrame) {
        if self.samples.is_empty() {
            for (i, o) in frame.objects.iter().enumerate() {
                let cl = &self.layout.classes[o.class.0];
                if cl.attr_name.iter().any(|n| n == "pos") {
                    continue;
                }
                for (a, name) in cl.attr_name.iter().enumerate() {
                    let v = frame.slot(i, cl.attr_slot[a]);
                    if v.is_finite() {
                        self.fixed.push((cl.name.clone(), name.clone(), v));
                    }
                }
            }
        }
        let mut pos = Vec::new();
        for (i, o) in frame.objects.iter().enumerate() {
            let cl = &self.layout.classes[o.class.0];
            if let Some(a) = cl.attr_name.iter().position(|n| n == "pos") {
                let s = cl.attr_slot[a];
                pos.push((
                    frame.id(i).to_string(),
                    frame.slot(i, s),
                    frame.slot(i, s + 1),
                ));
            }
        }
        let custom = self
            .wanted
            .iter()
            .map(|(sig, _, _)| match sig {
                Signal::Attr { id, attr, comp } if !id.is_empty() => {
                    self.value(frame, id, attr, comp)
                }
                _ => f64::NAN,
            })
            .collect();
        self.samples.push((frame.t, pos, custom));
    }

    /// The report of the recorded drive, as a self-contained HTML page.
    pub fn html(
        &self,
        model: &Model,
        title: String,
        all: &[Event],
        stats: &Stats,
        plan: Option<String>,
    ) -> String {
        // The car the explanations are about: the first binding of `other`.
        let other = all
            .iter()
            .find_map(|e| {
                e.binding
                    .iter()
                    .find(|(r, _)| r == "other")
                    .map(|(_, o)| o.clone())
            })
            .or_else(|| {
                self.samples
                    .first()
                    .and_then(|s| s.1.iter().find(|p| p.0 != "ego").map(|p| p.0.clone()))
            })
            .unwrap_or_default();
        let find = |pos: &[(String, f64, f64)], id: &str| {
            pos.iter().find(|p| p.0 == id).map(|p| (p.1, p.2))
        };
        let panels: Vec<String> = if self.plot_given {
            self.wanted.iter().map(|(_, _, n)| n.clone()).collect()
        } else {
            vec![
                format!("distance ego → {other} along x [m]"),
                "lateral position y [m]".into(),
            ]
        };
        let mut series = Vec::new();
        for (k, (sig, panel, name)) in self.wanted.iter().enumerate() {
            let points = self
                .samples
                .iter()
                .map(|(t, pos, custom)| {
                    let v = match sig {
                        Signal::Distance => match (find(pos, "ego"), find(pos, &other)) {
                            (Some(e), Some(o)) => o.0 - e.0,
                            _ => f64::NAN,
                        },
                        Signal::Attr { id, .. } if id.is_empty() => {
                            find(pos, &other).map_or(f64::NAN, |p| p.1)
                        }
                        Signal::Attr { .. } => custom[k],
                    };
                    (*t, v)
                })
                .collect();
            let name = match name.as_str() {
                "other.pos.y" => format!("{other}.pos.y"),
                "distance ego → other" => format!("distance ego → {other}"),
                _ => name.clone(),
            };
            series.push(Series {
                name,
                panel: *panel,
                points,
            });
        }
        // The lane lines of the spec's road classes.
        let lanes = (self.fixed.iter())
            .filter(|(class, attr, _)| {
                model.classes.iter().any(|c| {
                    &c.name == class
                        && c.lanes
                            .iter()
                            .any(|l| c.attrs[l.lo.0].name == *attr || c.attrs[l.hi.0].name == *attr)
                })
            })
            .map(|(_, attr, v)| (attr.clone(), *v))
            .collect();
        let drive = Drive {
            title,
            series,
            panels,
            events: all,
            stats,
            plan,
            lanes,
        };
        html(model, &drive)
    }
}

/// The report's section on look-ahead predictions: how many came true, the false
/// alarms, the lead-time gain and the time error, and a plot of each announcement's
/// predicted against its actual time to the context (on the diagonal: exact). Goes
/// before the end of the page ([`with_section`]).
pub fn predictions_section(scores: &tscx_monitor::predict::Scores) -> String {
    let mut h = String::from("<section><h2>Predictions (look-ahead)</h2>\n");
    let _ = writeln!(h, "<p>{}</p>", escape(&scores.to_text()));
    if scores.pairs.is_empty() {
        h.push_str("<p>No prediction came true, so there is nothing to plot.</p></section>\n");
        return h;
    }
    let (w, hgt, pad) = (420.0, 320.0, 46.0);
    let max = scores
        .pairs
        .iter()
        .flat_map(|p| [p.0, p.1])
        .fold(1.0f64, f64::max)
        .ceil();
    let x = |v: f64| pad + v / max * (w - 2.0 * pad);
    let y = |v: f64| hgt - pad - v / max * (hgt - 2.0 * pad);
    let mut s = Svg::default();
    s.rect(
        Rect::new(0.0, 0.0, w, hgt),
        Paint::fill(WHITE),
        "background",
    );
    s.line(
        (x(0.0), y(0.0)),
        (x(max), y(max)),
        Stroke::new(GRID, 1.5),
        "diagonal",
    );
    s.line(
        (x(0.0), y(0.0)),
        (x(max), y(0.0)),
        Stroke::new(SLATE, 1.0),
        "axis",
    );
    s.line(
        (x(0.0), y(0.0)),
        (x(0.0), y(max)),
        Stroke::new(SLATE, 1.0),
        "axis",
    );
    for k in 0..=(max as i64) {
        let v = k as f64;
        s.text(
            (x(v) - 3.0, y(0.0) + 15.0),
            &format!("{k}"),
            Text::new(11.0, MUTED),
            "tick",
        );
        s.text(
            (x(0.0) - 16.0, y(v) + 4.0),
            &format!("{k}"),
            Text::new(11.0, MUTED),
            "tick",
        );
    }
    s.text(
        (w / 2.0 - 70.0, hgt - 8.0),
        "predicted time to context, s",
        Text::new(12.0, INK),
        "label",
    );
    s.text((6.0, 16.0), "actual, s", Text::new(12.0, INK), "label");
    for &(p, a) in &scores.pairs {
        s.circle((x(p), y(a)), 3.5, BLUE, INK, "pair");
    }
    let _ = write!(
        h,
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{hgt}\" viewBox=\"0 0 {w} {hgt}\" class=\"predictions\">{}</svg>",
        s.finish()
    );
    h.push_str("</section>\n");
    h
}

/// A report page with a section added before its end.
pub fn with_section(page: &str, section: &str) -> String {
    match page.rfind("</main>") {
        Some(i) => format!("{}{section}{}", &page[..i], &page[i..]),
        None => format!("{page}{section}"),
    }
}

/// One explanation of an explanation history, as the report's history section shows it.
#[derive(Clone, Debug)]
pub struct HistoryRow<'a> {
    /// The explanation.
    pub explanation: &'a str,
    /// Its context.
    pub context: &'a str,
    /// How often it occurred.
    pub occurrences: u64,
    /// Outcomes: expectable, unexpectable, none.
    pub outcomes: [u64; 3],
    /// Every lead time, sorted.
    pub lead_times: &'a [f64],
    /// The 5th percentile, the median and the 95th percentile of the lead times.
    pub quantiles: (Option<f64>, Option<f64>, Option<f64>),
    /// The global explanation in one sentence.
    pub sentence: String,
}

/// The lead times of one explanation on a shared axis from 0 to `max` seconds: every
/// lead time a dot, the 5th–95th percentile a bar, the median a tick.
pub fn lead_time_plot(row: &HistoryRow, max: f64) -> String {
    let (w, h, pad) = (520.0, 64.0, 28.0);
    let max = max.max(1.0).ceil();
    let x = |v: f64| pad + v.clamp(0.0, max) / max * (w - 2.0 * pad);
    let mid = 24.0;
    let mut s = Svg::default();
    s.rect(Rect::new(0.0, 0.0, w, h), Paint::fill(WHITE), "background");
    s.line(
        (x(0.0), mid + 14.0),
        (x(max), mid + 14.0),
        Stroke::new(SLATE, 1.0),
        "axis",
    );
    let step = if max > 20.0 {
        5.0
    } else if max > 8.0 {
        2.0
    } else {
        1.0
    };
    let mut k = 0.0;
    while k <= max + 1e-9 {
        s.line(
            (x(k), mid + 14.0),
            (x(k), mid + 18.0),
            Stroke::new(SLATE, 1.0),
            "tick",
        );
        s.text(
            (x(k), mid + 30.0),
            &format!("{k}"),
            Text::new(10.0, MUTED).middle(),
            "tick",
        );
        k += step;
    }
    s.text(
        (w - pad, 10.0),
        "lead time, s",
        Text::new(10.0, MUTED).end(),
        "label",
    );
    if let (Some(p5), Some(p50), Some(p95)) = row.quantiles {
        s.rect(
            Rect::new(x(p5), mid - 6.0, (x(p95) - x(p5)).max(1.5), 12.0),
            Paint::fill(GRID).stroke(Stroke::new(MUTED, 1.0)),
            "p5-p95",
        );
        s.line(
            (x(p50), mid - 9.0),
            (x(p50), mid + 9.0),
            Stroke::new(INK, 2.5),
            "median",
        );
    }
    // Dots of equal lead times are spread vertically so that each stays visible.
    let mut last: Option<(f64, usize)> = None;
    for &v in row.lead_times {
        let n = match last {
            Some((p, n)) if (x(p) - x(v)).abs() < 2.0 => n + 1,
            _ => 0,
        };
        last = Some((v, n));
        let dy = [0.0, -4.0, 4.0, -8.0, 8.0][n % 5];
        s.circle((x(v), mid + dy), 2.6, BLUE, WHITE, "lead-time");
    }
    format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\" class=\"lead-times\">{}</svg>",
        s.finish()
    )
}

/// The report's section on the explanation history: per explanation its occurrences,
/// outcomes, lead-time quantiles, the sentence that generalises over them, and the
/// distribution of its lead times (one axis for all, so that they compare).
pub fn history_section(file: &str, drives: usize, rows: &[HistoryRow]) -> String {
    let mut h =
        String::from("<section class=\"history\" id=\"history\"><h2>Explanation history</h2>\n");
    let _ = writeln!(
        h,
        "<p>{} drive(s) in <code>{}</code>, this one included.</p>",
        drives,
        escape(file)
    );
    let max = (rows.iter())
        .flat_map(|r| r.lead_times.iter().copied())
        .fold(0.0f64, f64::max);
    h.push_str("<table><tr><th>explanation</th><th>context</th><th>occurrences</th><th>expectable</th><th>unexpectable</th><th>none</th><th>lead time p5 / median / p95</th></tr>\n");
    let q = |x: Option<f64>| x.map_or("–".to_string(), |x| format!("{x:.2}"));
    for r in rows {
        let _ = writeln!(
            h,
            "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{} / {} / {} s</td></tr>",
            escape(r.explanation),
            escape(r.context),
            r.occurrences,
            r.outcomes[0],
            r.outcomes[1],
            r.outcomes[2],
            q(r.quantiles.0),
            q(r.quantiles.1),
            q(r.quantiles.2)
        );
    }
    h.push_str("</table>\n");
    for r in rows {
        let _ = writeln!(
            h,
            "<h3>{}</h3><p class=\"sentence\">{}</p>",
            escape(r.explanation),
            escape(&r.sentence)
        );
        if r.lead_times.is_empty() {
            h.push_str("<p>No outcome with a lead time yet.</p>\n");
        } else {
            h.push_str(&lead_time_plot(r, max));
            h.push('\n');
        }
    }
    h.push_str("</section>\n");
    h
}
