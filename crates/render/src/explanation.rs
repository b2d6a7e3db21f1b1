//! Explanations as in the paper's table: the context, then the expectable manoeuvres in
//! their frame, then the unexpectable ones in red.

use tscx_model::{Explanation, Model};

use crate::layout::PAD;
use crate::style::palette::*;
use crate::style::{text_width, Paint, Rect, Stroke, Text};
use crate::svg::Svg;
use crate::{chart, node, Picture};

/// The frame colour of an explanation's expectable manoeuvres: blue for several, green
/// for one (the paper's rule); unexpectable ones are always red.
pub fn expectable_colour(e: &Explanation) -> &'static str {
    if e.expectable.len() > 1 {
        BLUE
    } else {
        GREEN
    }
}

/// An explanation as in the paper's table: the context, then the expectable manoeuvres
/// in their frame, then the unexpectable ones in red.
pub fn explanation(model: &Model, e: &Explanation) -> Picture {
    let ctx = &model.situations[e.context.0];
    let context = node(model, ctx.node);
    let mut s = Svg::default();
    s.open_group("explanation", &[("data-explanation", &e.name)]);
    let mut y = 30.0;
    let title = format!("{} — {}", e.name, e.description.as_deref().unwrap_or(""));
    s.text((PAD, y), &title, Text::new(19.0, INK), "explanation-title");
    y += 26.0;
    let context_title = format!(
        "Context {}: {}",
        ctx.name,
        ctx.description.as_deref().unwrap_or("")
    );
    s.text(
        (PAD, y),
        &context_title,
        Text::new(14.0, SLATE),
        "context-title",
    );
    y += 10.0;
    s.embed(PAD, y, &context.svg);
    // Wide enough for the titles too: a long description is not cut off.
    let mut width = (context.width + 2.0 * PAD)
        .max(text_width(&title, 19.0) + 2.0 * PAD)
        .max(text_width(&context_title, 14.0) + 2.0 * PAD);
    y += context.height + 24.0;
    for (kind, set, stroke, title) in [
        (
            "expectable",
            &e.expectable,
            expectable_colour(e),
            "expectable manoeuvres",
        ),
        (
            "unexpectable",
            &e.unexpectable,
            RED,
            "unexpectable manoeuvres",
        ),
    ] {
        let top = y;
        let mut inner = Svg::default();
        let mut iy = 44.0;
        let mut iw: f64 = 300.0;
        for m in set {
            let man = &model.manoeuvres[m.0];
            let title = format!(
                "{} — {}",
                man.name,
                man.description.as_deref().unwrap_or("")
            );
            iw = iw.max(text_width(&title, 14.0) + 2.0 * PAD);
            inner.text((PAD, iy), &title, Text::new(14.0, INK), "manoeuvre-title");
            iy += 10.0;
            let p = chart(model, &man.chart);
            inner.embed(PAD, iy, &p.svg);
            iw = iw.max(p.width + 2.0 * PAD);
            iy += p.height + 22.0;
        }
        let fw = iw + 8.0;
        s.rect(
            Rect::new(PAD, top, fw, iy),
            Paint::NONE.stroke(Stroke::new(stroke, 4.0)).radius(12.0),
            &format!("frame {kind}"),
        );
        s.text(
            (PAD + 14.0, top + 20.0),
            title,
            Text::new(13.0, stroke),
            "frame-title",
        );
        s.embed(PAD + 4.0, top + 4.0, &inner.finish());
        width = width.max(fw + 2.0 * PAD);
        y = top + iy + 20.0;
    }
    s.close_group();
    Picture {
        svg: s.finish(),
        width,
        height: y,
    }
}
