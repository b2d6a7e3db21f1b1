//! Charts: nodes left to right joined by arrows; `alt`, `par` and `not` framed and
//! labelled.

use tscx_model::{Chart, Model};

use crate::layout::PAD;
use crate::style::palette::*;
use crate::style::{Paint, Rect, Stroke, Text};
use crate::svg::Svg;
use crate::{node, Picture};

/// A chart: nodes left to right joined by arrows; `alt`, `par`, `not` framed and labelled.
pub fn chart(model: &Model, c: &Chart) -> Picture {
    match c {
        Chart::Node(n) => node(model, *n),
        Chart::Seq(parts) => {
            let pics: Vec<Picture> = parts.iter().map(|p| chart(model, p)).collect();
            let gap = 44.0;
            let h = pics.iter().map(|p| p.height).fold(0.0, f64::max);
            // Nodes side by side share the tallest one's height, their tops aligned.
            let pics: Vec<Picture> = (parts.iter().zip(pics))
                .map(|(c, p)| match c {
                    Chart::Node(n) if p.height < h => crate::node::node_at_least(model, *n, h),
                    _ => p,
                })
                .collect();
            let mut s = Svg::default();
            s.open_group("seq", &[]);
            let mut x = 0.0;
            for (i, p) in pics.iter().enumerate() {
                if i > 0 {
                    s.arrow(
                        (x - gap + 8.0, h / 2.0),
                        (x - 8.0, h / 2.0),
                        INK,
                        "seq-arrow",
                    );
                }
                s.embed(x, (h - p.height) / 2.0, &p.svg);
                // An inline node has no name: it is called by its place in the sequence,
                // where a named node's name stands.
                if let Chart::Node(n) = &parts[i] {
                    if model.nodes[n.0].name.is_none() {
                        let at = (x + p.width - PAD, (h + p.height) / 2.0 - 9.0);
                        let step = format!("step {} of {}", i + 1, parts.len());
                        s.text(at, &step, Text::new(12.0, MUTED).end(), "node-name");
                    }
                }
                x += p.width + gap;
            }
            s.close_group();
            Picture {
                svg: s.finish(),
                width: x - gap,
                height: h,
            }
        }
        Chart::Alt(parts) | Chart::Par(parts) => {
            let label = if matches!(c, Chart::Alt(_)) {
                "alt"
            } else {
                "par"
            };
            let pics: Vec<Picture> = parts.iter().map(|p| chart(model, p)).collect();
            let w = pics.iter().map(|p| p.width).fold(0.0, f64::max) + 2.0 * PAD;
            let mut s = Svg::default();
            s.open_group(label, &[]);
            let mut y = 28.0;
            let mut inner = Svg::default();
            for (i, p) in pics.iter().enumerate() {
                if i > 0 {
                    inner.line(
                        (6.0, y - 8.0),
                        (w - 6.0, y - 8.0),
                        Stroke::new(SLATE, 1.5).dash("8,5"),
                        "separator",
                    );
                }
                inner.embed(PAD, y, &p.svg);
                y += p.height + 16.0;
            }
            s.rect(
                Rect::new(1.0, 1.0, w - 2.0, y - 2.0),
                Paint::NONE.stroke(Stroke::new(SLATE, 1.5)).radius(8.0),
                "operator-frame",
            );
            s.text((10.0, 19.0), label, Text::new(14.0, INK), "operator");
            s.embed(0.0, 0.0, &inner.finish());
            s.close_group();
            Picture {
                svg: s.finish(),
                width: w,
                height: y,
            }
        }
        Chart::Not(inner) => {
            let p = chart(model, inner);
            let mut s = Svg::default();
            s.open_group("not", &[]);
            s.rect(
                Rect::new(
                    1.0,
                    1.0,
                    p.width + 2.0 * PAD - 2.0,
                    p.height + 28.0 + PAD - 2.0,
                ),
                Paint::NONE.stroke(Stroke::new(RED, 2.0)).radius(8.0),
                "operator-frame",
            );
            s.text((10.0, 19.0), "not", Text::new(14.0, RED), "operator");
            s.embed(PAD, 28.0, &p.svg);
            s.close_group();
            Picture {
                svg: s.finish(),
                width: p.width + 2.0 * PAD,
                height: p.height + 28.0 + PAD,
            }
        }
    }
}
