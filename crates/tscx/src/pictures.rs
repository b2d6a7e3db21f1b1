//! `tscx render`, `tscx explain` and `tscx report`.

use std::io::Write;

use crate::args::{spec_path, Common, Error, EXIT_OK, EXIT_SPEC};
use crate::spec::{self, Loaded, Need};

fn model(c: &Common) -> Result<Option<Box<tscx_model::Model>>, Error> {
    let path = spec_path(c)?;
    Ok(match spec::load(path, &c.params, true, Need::Model)? {
        Loaded::SpecErrors => None,
        Loaded::Run(r) => Some(Box::new(r.model)),
    })
}

pub fn render(c: &Common) -> Result<u8, Error> {
    let Some(model) = model(c)? else {
        return Ok(EXIT_SPEC);
    };
    let dir = c
        .out
        .as_deref()
        .ok_or_else(|| "render needs --out DIR".to_string())?;
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create `{dir}`: {e}"))?;
    let mut pictures = tscx_render::all(&model);
    // The explanation model's "what comes next", decided with the solver.
    let next: Vec<(usize, String, Vec<usize>)> =
        tscx_analysis::next_contexts(&model, &tscx_analysis::Options::default())
            .into_iter()
            .map(|n| (n.explanation, n.manoeuvre, n.next))
            .collect();
    if !next.is_empty() {
        pictures.push(("next".to_string(), tscx_render::next_graph(&model, &next)));
    }
    let write = |name: &str, bytes: &[u8]| {
        let p = std::path::Path::new(dir).join(name);
        std::fs::write(&p, bytes).map_err(|e| format!("cannot write `{}`: {e}", p.display()))
    };
    let raster = c.png.then(tscx_render::Rasterizer::default);
    for (stem, p) in &pictures {
        let doc = p.document();
        write(&format!("{stem}.svg"), doc.as_bytes())?;
        if let Some(r) = &raster {
            let png = r.png(&doc, 2.0).map_err(|e| format!("{stem}: {e}"))?;
            write(&format!("{stem}.png"), &png)?;
        }
    }
    write(
        "index.html",
        tscx_render::gallery(&model, &pictures).as_bytes(),
    )?;
    println!(
        "{dir}: {} pictures{} and index.html",
        pictures.len(),
        if c.png { " (SVG and PNG)" } else { "" }
    );
    Ok(EXIT_OK)
}

pub fn explain(c: &Common) -> Result<u8, Error> {
    let Some(m) = model(c)? else {
        return Ok(EXIT_SPEC);
    };
    let name = c.rest.first().ok_or_else(|| {
        "explain needs the NAME of an explanation, manoeuvre, situation or node".to_string()
    })?;
    let audience = c.audience.unwrap_or(tscx_words::Audience::Engineer);
    let lang = c.lang.unwrap_or(tscx_words::Lang::En);
    let words = tscx_words::Words::new(&m, lang, audience);
    let formulas = audience != tscx_words::Audience::Passenger;
    // What is printed, and what is spoken.
    let (lines, spoken): (Vec<String>, String) =
        if let Some(i) = m.explanations.iter().position(|e| &e.name == name) {
            let e = &m.explanations[i];
            let x = words.explanation(i);
            let mut lines = Vec::new();
            if formulas {
                lines.push(format!(
                    "{} — {}",
                    e.name,
                    e.description.as_deref().unwrap_or("")
                ));
                lines.push(String::new());
            }
            lines.extend(x.sentences.iter().cloned());
            if formulas {
                let s = &m.situations[e.context.0];
                lines.push(String::new());
                lines.push(format!(
                    "{} = {}",
                    s.name,
                    m.node_to_lines(s.node).join("\n     ")
                ));
            }
            (lines, x.spoken)
        } else if let Some(mi) = m.manoeuvres.iter().position(|x| &x.name == name) {
            let man = &m.manoeuvres[mi];
            let said = words.sentence(&words.chart_sentence(&man.chart));
            let mut lines = vec![said.clone()];
            if formulas {
                lines.push(format!(
                    "{} = {}",
                    man.name,
                    m.chart_to_lines(&man.chart).join("\n     ")
                ));
            }
            (lines, said)
        } else {
            let node = (m.situations.iter().position(|s| &s.name == name))
                .map(|s| (m.situations[s].node, Some(tscx_model::SituationId(s))))
                .or_else(|| {
                    (m.nodes.iter().position(|n| n.name.as_deref() == Some(name)))
                        .map(|n| (tscx_model::NodeId(n), None))
                });
            let Some((n, situation)) = node else {
                let mut names: Vec<&str> = m.explanations.iter().map(|e| e.name.as_str()).collect();
                names.extend(m.manoeuvres.iter().map(|x| x.name.as_str()));
                names.extend(m.situations.iter().map(|x| x.name.as_str()));
                names.extend(m.nodes.iter().filter_map(|x| x.name.as_deref()));
                return Err(format!(
                    "`{name}` names nothing in the spec: {}",
                    tscx_reporting::suggestion("name", name, names.iter().copied())
                )
                .into());
            };
            let said = match situation {
                Some(s) => words.context(s),
                None => {
                    let parts = words.node_clauses(n);
                    let and = if lang == tscx_words::Lang::En {
                        "and"
                    } else {
                        "und"
                    };
                    let joined = match parts.len() {
                        0 => String::new(),
                        1 => parts[0].clone(),
                        k => format!("{} {and} {}", parts[..k - 1].join(", "), parts[k - 1]),
                    };
                    words.sentence(&joined)
                }
            };
            let mut lines = vec![said.clone()];
            if formulas {
                lines.push(format!("{name} = {}", m.node_to_lines(n).join("\n     ")));
            }
            (lines, said)
        };
    if let Some(wav) = &c.speak_to {
        crate::speech::to_wav(&spoken, lang, std::path::Path::new(wav)).map_err(Error::from)?;
    }
    let mut out = std::io::stdout().lock();
    for l in lines {
        writeln!(out, "{l}")?;
    }
    Ok(EXIT_OK)
}

/// A recorder of the signals of `--plot` for a drive report.
pub fn recorder(
    c: &Common,
    layout: &tscx_monitor::Layout,
) -> Result<tscx_render::report::Recorder, Error> {
    tscx_render::report::Recorder::new(c.plot.as_deref(), layout)
        .map_err(|e| Error::Usage(e.to_string()))
}

/// Write a page or picture, naming the file when that fails.
pub fn write(path: &str, content: &str) -> Result<(), Error> {
    std::fs::write(path, content).map_err(|e| format!("cannot write `{path}`: {e}").into())
}

/// What the report is made of: every event, each frame for the figure, and ego's
/// map-frame path when a map places the positions on roads.
pub struct Seen {
    /// The figure's recorder, when a report is made.
    pub rec: Option<tscx_render::report::Recorder>,
    /// Every event of the drive, in order.
    pub all: Vec<tscx_monitor::Event>,
    /// Ego's map-frame position at each frame, with its time, when a map places it.
    pub path: Vec<(f64, (f64, f64))>,
}

impl tscx_pipeline::Sink for Seen {
    fn step(&mut self, step: &tscx_pipeline::Step<'_>) -> std::io::Result<()> {
        if let Some(f) = step.frame {
            if let Some(r) = self.rec.as_mut() {
                r.record(f);
            }
            if let Some(road) = step.road {
                self.path.push((f.t, road.ego_map()));
            }
        }
        self.all.extend_from_slice(step.events);
        Ok(())
    }

    fn warning(&mut self, message: &str) -> std::io::Result<()> {
        eprintln!("warning: {message}");
        Ok(())
    }
}

pub fn report(c: &Common) -> Result<u8, Error> {
    let path = spec_path(c)?;
    let (model, file, facts) = match spec::load(path, &c.params, true, Need::Run)? {
        Loaded::SpecErrors => return Ok(EXIT_SPEC),
        Loaded::Run(r) => spec::parts(r),
    };
    let out_path = c
        .out
        .as_deref()
        .ok_or_else(|| "report needs --out report.html".to_string())?;
    let mut opts = crate::monitor::options_for(&facts, c);
    opts.timing = true;
    let em = crate::monitor::error_model(c, &model)?;
    let monitor = match crate::monitor::any_monitor(c, &model, None, &em, opts) {
        Ok(m) => m,
        Err(e) => {
            eprintln!("error: {e}");
            return Ok(EXIT_SPEC);
        }
    };
    let mut src = crate::monitor::open_input(c, &model, monitor.layout())?;
    let predictor = crate::monitor::predictor(c, &model, &facts, &*monitor)?;
    let layout = monitor.layout().clone();
    let mut seen = Seen {
        rec: Some(recorder(c, &layout)?),
        all: Vec::new(),
        path: Vec::new(),
    };
    let mut history = crate::history::open(c, &model, &file, path, &crate::history::source_of(c))?;
    let drive = crate::history::recorder(&mut history, &model, &layout)?;
    let mut pipeline = tscx_pipeline::Pipeline::new(monitor)
        .predictor(predictor)
        .history(drive)
        .sink(&mut seen);
    pipeline.run(&mut src)?;
    pipeline.finish(&mut src)?;
    let stats = pipeline.monitor().statistics().clone();
    let predictions =
        (pipeline.look_ahead()).map(|p| tscx_render::report::predictions_section(&p.scores));
    drop(pipeline);
    let Seen {
        rec,
        all,
        path: ego_path,
    } = seen;
    let rec = rec.ok_or_else(|| "the report's recorder is gone".to_string())?;
    let title = format!("{} on {}", spec_path(c)?, c.input.as_deref().unwrap_or("?"));
    let plan = src
        .road()
        .and_then(|r| plan_svg(r.network(), &ego_path, &all));
    let mut html = rec.html(&model, title, &all, &stats, plan);
    if let Some(section) = predictions {
        html = tscx_render::report::with_section(&html, &section);
    }
    if let Some(h) = history {
        let section = crate::history::report_section(h, &model)?;
        html = tscx_render::report::with_section(&html, &section);
    }
    if c.audience.is_some() || c.lang.is_some() || c.speak {
        let section = words_section(&model, c, &all)?;
        html = tscx_render::report::with_section(&html, &section);
    }
    write(out_path, &html)?;
    println!("{out_path}: {} frames, {} events", stats.frames, all.len());
    Ok(EXIT_OK)
}

/// What was said to whom: every explanation shown, in the words of `--for` (a
/// passenger's by default) and `--lang`; with `--speak`, when its utterance ended, when
/// the manoeuvre it announced began, and whether it was heard before.
pub fn words_section(
    model: &tscx_model::Model,
    c: &Common,
    all: &[tscx_monitor::Event],
) -> Result<String, Error> {
    use std::fmt::Write as _;
    let lang = c.lang.unwrap_or(tscx_words::Lang::En);
    let audience = c.audience.unwrap_or(tscx_words::Audience::Passenger);
    let labels = crate::demo::Labels::of(c, model);
    let esc = tscx_render::escape;
    let timed = if c.speak && crate::speech::available() {
        Some(crate::demo::heard(model, lang, &labels, all).map_err(Error::from)?)
    } else {
        None
    };
    let mut h = String::from("<section class=\"words\" id=\"words\"><h2>What was said</h2>\n");
    if c.speak && timed.is_none() {
        h.push_str(
            "<p class=\"muted\">espeak-ng is not installed: the utterances are not timed.</p>\n",
        );
    }
    h.push_str("<table><tr><th>shown at</th><th>explanation</th><th>in words</th>");
    if timed.is_some() {
        h.push_str("<th>utterance ended</th><th>manoeuvre began</th><th>heard before it</th>");
    }
    h.push_str("</tr>\n");
    let mut k = 0;
    for e in all
        .iter()
        .filter(|e| e.kind == tscx_monitor::event::Kind::Enter)
    {
        let (Some(name), Some(t)) = (e.explanation.as_deref(), e.t) else {
            continue;
        };
        let Some(i) = model.explanations.iter().position(|x| x.name == name) else {
            continue;
        };
        let text = match audience {
            tscx_words::Audience::Passenger => {
                let (_, x) = crate::demo::passenger_words(model, lang, &labels, i, &e.binding);
                x.sentences.join(" ")
            }
            a => tscx_words::Words::new(model, lang, a)
                .explanation(i)
                .sentences
                .join(" "),
        };
        let _ = write!(
            h,
            "<tr><td>{t:.2} s</td><td>{}</td><td>{}</td>",
            esc(name),
            esc(&text)
        );
        if let Some(rows) = &timed {
            if let Some(r) = rows.get(k) {
                let (began, before) = match r.began {
                    Some(b) if r.ends <= b => {
                        (format!("{b:.2} s"), "<span class=\"expectable\">yes</span>")
                    }
                    Some(b) => (
                        format!("{b:.2} s"),
                        "<span class=\"unexpectable\">no</span>",
                    ),
                    None => ("no onset".to_string(), "–"),
                };
                let _ = write!(
                    h,
                    "<td>{:.2} s</td><td>{began}</td><td>{before}</td>",
                    r.ends
                );
            }
        }
        h.push_str("</tr>\n");
        k += 1;
    }
    h.push_str("</table></section>\n");
    Ok(h)
}

/// The drive on its map, as SVG: the outer edges and lane lines of every road near ego's
/// path (sampled every 5 m), the path itself, and a dot where each explanation was
/// entered. `None` when ego was never on the map.
pub fn plan_svg(
    net: &tscx_map::Network,
    path: &[(f64, (f64, f64))],
    events: &[tscx_monitor::Event],
) -> Option<String> {
    use std::fmt::Write as _;
    let pts: Vec<(f64, f64, f64)> = (path.iter())
        .filter(|(_, p)| p.0.is_finite() && p.1.is_finite())
        .map(|(t, p)| (*t, p.0, p.1))
        .collect();
    let first = pts.first()?;
    let margin = 40.0;
    let (mut x0, mut x1, mut y0, mut y1) = (first.1, first.1, first.2, first.2);
    for p in &pts {
        (x0, x1, y0, y1) = (x0.min(p.1), x1.max(p.1), y0.min(p.2), y1.max(p.2));
    }
    let (x0, x1, y0, y1) = (x0 - margin, x1 + margin, y0 - margin, y1 + margin);
    let w = 1100.0;
    let k = w / (x1 - x0).max(1.0);
    let h = ((y1 - y0) * k).clamp(120.0, 900.0);
    let k = k.min(h / (y1 - y0).max(1.0));
    let sx = |x: f64| (x - x0) * k;
    let sy = |y: f64| (y1 - y) * k;
    let inside = |(x, y): (f64, f64)| x >= x0 && x <= x1 && y >= y0 && y <= y1;
    let mut svg = format!(
        "<svg class=\"plan\" xmlns=\"http://www.w3.org/2000/svg\" viewBox=\"0 0 {w:.0} {h:.0}\" width=\"{w:.0}\" height=\"{h:.0}\"><rect width=\"100%\" height=\"100%\" fill=\"#cfe3c4\"/>"
    );
    for ri in 0..net.road_count() {
        let len = net.road(ri).length;
        let n = (len / 5.0).ceil().max(1.0) as usize;
        // Each edge and line of the road's lanes, as runs of points inside the view.
        let mut lines: Vec<(bool, Vec<(f64, f64)>)> = Vec::new();
        for i in 0..=n {
            let s = len * i as f64 / n as f64;
            let edges = net.driving_edges(ri, s, None);
            let last = edges.len().saturating_sub(1);
            for (j, t) in edges.iter().enumerate() {
                let p = net.to_map(ri, s, *t);
                let dashed = j > 0 && j < last;
                match lines.get_mut(j) {
                    Some(l) if l.1.len() < 100_000 => l.1.push(p),
                    Some(_) => {}
                    None => lines.push((dashed, vec![p])),
                }
            }
        }
        for (dashed, line) in &lines {
            let mut d = String::new();
            let mut pen = false;
            for &p in line {
                if inside(p) {
                    let _ = write!(
                        d,
                        "{}{:.1},{:.1} ",
                        if pen { "L" } else { "M" },
                        sx(p.0),
                        sy(p.1)
                    );
                    pen = true;
                } else {
                    pen = false;
                }
            }
            if !d.is_empty() {
                let style = if *dashed {
                    "stroke=\"#9aa0a8\" stroke-width=\"1\" stroke-dasharray=\"4 4\""
                } else {
                    "stroke=\"#4a4f57\" stroke-width=\"2\""
                };
                let _ = write!(
                    svg,
                    "<path class=\"lane-line\" d=\"{d}\" fill=\"none\" {style}/>"
                );
            }
        }
    }
    let mut d = String::new();
    for (i, p) in pts.iter().enumerate() {
        let _ = write!(
            d,
            "{}{:.1},{:.1} ",
            if i == 0 { "M" } else { "L" },
            sx(p.1),
            sy(p.2)
        );
    }
    let _ = write!(svg, "<path class=\"ego-path\" d=\"{d}\" fill=\"none\" stroke=\"#1f6feb\" stroke-width=\"2.5\"/>");
    // Labels alternate above and below their dots: entries come close together.
    for (k, e) in events
        .iter()
        .filter(|e| e.kind == tscx_monitor::Kind::Enter)
        .enumerate()
    {
        let dy = if k % 2 == 0 { -8.0 } else { 20.0 };
        let (Some(t), Some(name)) = (e.t, &e.explanation) else {
            continue;
        };
        let Some(p) = pts
            .iter()
            .min_by(|a, b| (a.0 - t).abs().total_cmp(&(b.0 - t).abs()))
        else {
            continue;
        };
        let _ = write!(
            svg,
            "<circle class=\"enter\" cx=\"{:.1}\" cy=\"{:.1}\" r=\"5\" fill=\"#d1242f\"/><text x=\"{:.1}\" y=\"{:.1}\" font-size=\"13\" font-family=\"system-ui, sans-serif\" fill=\"#1d2330\">{} ({t:.1} s)</text>",
            sx(p.1), sy(p.2), sx(p.1) + 8.0, sy(p.2) + dy, tscx_render::escape(name)
        );
    }
    svg.push_str("</svg>");
    Some(svg)
}
