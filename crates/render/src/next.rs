//! The explanation model's "what comes next" graph: one box per explanation, left to
//! right in the spec's order, and an arrow from each explanation to each one its
//! expectable manoeuvres end in, labelled with the manoeuvre. Forward arrows arc above
//! the boxes, backward ones below, the longer the higher, so that they do not cross the
//! boxes.

use tscx_model::Model;

use crate::style::palette::*;
use crate::style::{text_width, Paint, Rect, Stroke, Text};
use crate::svg::Svg;
use crate::Picture;

/// The graph of `edges`: (explanation, manoeuvre, the explanations it leads into), by
/// index into the model's explanations.
pub fn next_graph(model: &Model, edges: &[(usize, String, Vec<usize>)]) -> Picture {
    let names: Vec<&str> = model.explanations.iter().map(|e| e.name.as_str()).collect();
    // One arrow per pair, naming every manoeuvre that makes it.
    let mut arrows: Vec<(usize, usize, Vec<&str>)> = Vec::new();
    for (i, m, to) in edges {
        for &j in to {
            match arrows.iter_mut().find(|a| a.0 == *i && a.1 == j) {
                Some(a) => a.2.push(m),
                None => arrows.push((*i, j, vec![m])),
            }
        }
    }
    let backward = arrows.iter().any(|a| a.1 < a.0);
    let box_w = names
        .iter()
        .map(|n| text_width(n, 14.0) + 28.0)
        .fold(120.0, f64::max);
    let (gap, pad, box_h) = (70.0, 20.0, 44.0);
    let n = names.len().max(1);
    let span = |a: usize, b: usize| a.abs_diff(b) as f64;
    let max_span = arrows.iter().map(|a| span(a.0, a.1)).fold(1.0, f64::max);
    let lift = |d: f64| 26.0 + 30.0 * d;
    let top = pad + 24.0 + lift(max_span);
    let width = 2.0 * pad + n as f64 * box_w + (n - 1) as f64 * gap;
    let height = top + box_h + if backward { lift(max_span) + 30.0 } else { pad };
    let cx = |i: usize| pad + i as f64 * (box_w + gap) + box_w / 2.0;
    let mut s = Svg::default();
    s.text(
        (pad, pad + 4.0),
        "what comes next: each expectable manoeuvre ends in these contexts",
        Text::new(13.0, SLATE),
        "title",
    );
    for (i, name) in names.iter().enumerate() {
        let x = cx(i) - box_w / 2.0;
        s.rect(
            Rect::new(x, top, box_w, box_h),
            Paint::fill(WHITE).stroke(Stroke::new(INK, 1.5)).radius(8.0),
            "explanation",
        );
        s.text(
            (cx(i), top + 27.0),
            name,
            Text::new(14.0, INK).middle(),
            "name",
        );
    }
    let mut labels_at: Vec<(f64, f64)> = Vec::new();
    let mut labels: Vec<(f64, f64, String)> = Vec::new();
    for (i, j, ms) in &arrows {
        let (i, j, m) = (i, *j, ms.join(", "));
        {
            let forward = j > *i;
            let d = span(*i, j);
            let (x0, x1) = (cx(*i) + if forward { 10.0 } else { -10.0 }, cx(j));
            let (y0, ctrl) = if forward {
                (top, top - 2.0 * lift(d))
            } else {
                (top + box_h, top + box_h + 2.0 * lift(d))
            };
            let mid = (x0 + x1) / 2.0;
            s.path(
                &format!("M{x0:.1},{y0:.1} Q{mid:.1},{ctrl:.1} {x1:.1},{y0:.1}"),
                GREEN,
                "next",
            );
            // The arrowhead at the end, pointing into the box.
            let dir = if forward { 1.0 } else { -1.0 };
            s.filled_path(
                &format!(
                    "M{x1:.1},{y0:.1} l{:.1},{:.1} l{:.1},0 Z",
                    -5.0,
                    -9.0 * dir,
                    10.0
                ),
                GREEN,
                "arrowhead",
            );
            // Just outside the curve's apex (halfway to its control point).
            let mut ly = (y0 + ctrl) / 2.0 + if forward { -6.0 } else { 16.0 };
            while labels_at
                .iter()
                .any(|&(x, y)| (x - mid).abs() < 90.0 && (y - ly).abs() < 14.0)
            {
                ly += if forward { -14.0 } else { 14.0 };
            }
            labels_at.push((mid, ly));
            labels.push((mid, ly, m));
        }
    }
    // Labels last, on a white ground, so that no arc runs through one.
    for (x, y, m) in &labels {
        let w = text_width(m, 11.5);
        s.rect(
            Rect::new(x - w / 2.0 - 3.0, y - 11.0, w + 6.0, 15.0),
            Paint::fill(WHITE),
            "label-ground",
        );
        s.text((*x, *y), m, Text::new(11.5, GREEN).middle(), "manoeuvre");
    }
    Picture {
        svg: s.finish(),
        width,
        height,
    }
}
