//! Every picture of a spec and the gallery page that links them.

use std::collections::BTreeMap;

use tscx_model::{Model, NodeId};

use crate::{chart, escape, explanation, node, Picture};

/// Every picture of a spec: (file stem, picture). Nodes by name, or by the situation or
/// manoeuvre they belong to; charts of manoeuvres; explanations.
pub fn all(model: &Model) -> Vec<(String, Picture)> {
    let mut out = Vec::new();
    let mut named: BTreeMap<usize, String> = BTreeMap::new();
    for s in &model.situations {
        named.insert(s.node.0, format!("context-{}", s.name));
    }
    for m in &model.manoeuvres {
        let mut nodes = Vec::new();
        m.chart.nodes(&mut nodes);
        for (i, n) in nodes.iter().enumerate() {
            named
                .entry(n.0)
                .or_insert_with(|| match &model.nodes[n.0].name {
                    Some(name) => format!("node-{name}"),
                    None => format!("node-{}-{}", m.name, i + 1),
                });
        }
    }
    for (i, n) in model.nodes.iter().enumerate() {
        let stem = named.get(&i).cloned().unwrap_or_else(|| match &n.name {
            Some(name) => format!("node-{name}"),
            None => format!("node-{i}"),
        });
        out.push((stem, node(model, NodeId(i))));
    }
    for m in &model.manoeuvres {
        out.push((format!("chart-{}", m.name), chart(model, &m.chart)));
    }
    for e in &model.explanations {
        out.push((format!("explanation-{}", e.name), explanation(model, e)));
    }
    out
}

/// The gallery page linking every picture.
pub fn gallery(model: &Model, pictures: &[(String, Picture)]) -> String {
    let mut h = String::from("<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>tscx pictures</title>\n<style>body{font-family:system-ui,sans-serif;margin:24px;background:#f3f5f8;color:#1d2330}section{background:#fff;border-radius:12px;padding:16px;margin-bottom:18px}img{max-width:100%;display:block;margin:8px 0 18px}h2{margin-top:0}p{color:#5d6778}</style></head><body>\n<h1>Explanations</h1>\n");
    for e in &model.explanations {
        h.push_str(&format!(
            "<section><h2>{}</h2><p>{}</p><img src=\"explanation-{}.svg\" alt=\"explanation {}\"></section>\n",
            escape(&e.name),
            escape(e.description.as_deref().unwrap_or("")),
            escape(&e.name),
            escape(&e.name)
        ));
    }
    h.push_str("<h1>Charts and nodes</h1>\n<section>\n");
    for (stem, _) in pictures
        .iter()
        .filter(|(s, _)| !s.starts_with("explanation-"))
    {
        h.push_str(&format!(
            "<h3>{}</h3><img src=\"{}.svg\" alt=\"{}\">\n",
            escape(stem),
            escape(stem),
            escape(stem)
        ));
    }
    h.push_str("</section></body></html>\n");
    h
}
