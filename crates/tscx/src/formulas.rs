//! `tscx formulas`: every context and manoeuvre in the paper's notation, with the
//! manoeuvre nodes each context implies marked.

use std::io::Write;

use crate::args::{spec_path, Common, Error, EXIT_OK, EXIT_SPEC};
use crate::spec::{self, Loaded, Need};

pub fn formulas(c: &Common) -> Result<u8, Error> {
    let path = spec_path(c)?;
    let (model, file) = match spec::load(path, &c.params, true, Need::Model)? {
        Loaded::SpecErrors => return Ok(EXIT_SPEC),
        Loaded::Run(r) => (r.model, r.file),
    };
    let mut out = std::io::stdout().lock();
    let w = |out: &mut std::io::StdoutLock, s: String| writeln!(out, "{s}");
    // Which of each explanation's manoeuvre nodes its context implies (the onset skips
    // them), as 1-based positions in the manoeuvre's chart.
    let implied = tscx_analysis::implied(&model, &tscx_analysis::Options::default());
    // What comes next after each expectable manoeuvre, decided with the solver.
    let next = tscx_analysis::next_contexts(&model, &tscx_analysis::Options::default());
    let implied_in = |e: usize, m: &tscx_model::Manoeuvre| -> (Vec<usize>, usize) {
        let mut nodes = Vec::new();
        m.chart.nodes(&mut nodes);
        let pos = (nodes.iter().enumerate())
            .filter(|(_, n)| implied.contains(&(e, **n)))
            .map(|(k, _)| k + 1)
            .collect();
        (pos, nodes.len())
    };
    if c.json() {
        let mut v = model.formulas_json(&file);
        if let Some(ms) = v["manoeuvres"].as_array_mut() {
            for (mi, mv) in ms.iter_mut().enumerate() {
                let Some(of) = mv["explanations"].as_array_mut() else {
                    continue;
                };
                for x in of {
                    let Some(ei) = (model.explanations.iter())
                        .position(|e| x["explanation"] == e.name.as_str())
                    else {
                        continue;
                    };
                    x["implied_nodes"] = implied_in(ei, &model.manoeuvres[mi]).0.into();
                }
            }
        }
        v["next"] = next
            .iter()
            .map(|n| {
                serde_json::json!({
                    "explanation": model.explanations[n.explanation].name,
                    "manoeuvre": n.manoeuvre,
                    "next": n.next.iter().map(|&j| model.explanations[j].name.clone()).collect::<Vec<_>>(),
                })
            })
            .collect::<Vec<_>>()
            .into();
        w(&mut out, v.to_string())?;
        return Ok(EXIT_OK);
    }
    let block =
        |out: &mut std::io::StdoutLock, head: String, lines: Vec<String>| -> std::io::Result<()> {
            let indent = " ".repeat(head.chars().count() + 1);
            for (i, l) in lines.iter().enumerate() {
                if i == 0 {
                    writeln!(out, "{head} {l}")?;
                } else {
                    writeln!(out, "{indent}{l}")?;
                }
            }
            Ok(())
        };
    let mut listed_m = vec![false; model.manoeuvres.len()];
    let mut listed_s = vec![false; model.situations.len()];
    for (ei, e) in model.explanations.iter().enumerate() {
        w(
            &mut out,
            format!(
                "// explanation {}{}",
                e.name,
                e.description
                    .as_ref()
                    .map(|d| format!(": {d}"))
                    .unwrap_or_default()
            ),
        )?;
        let s = &model.situations[e.context.0];
        listed_s[e.context.0] = true;
        block(
            &mut out,
            format!("{} =", s.name),
            model.node_to_lines(s.node),
        )?;
        for (kind, set) in [("F_E", &e.expectable), ("F_V", &e.unexpectable)] {
            for m in set.iter() {
                listed_m[m.0] = true;
                let man = &model.manoeuvres[m.0];
                block(
                    &mut out,
                    format!("{kind} {} =", man.name),
                    model.chart_to_lines(&man.chart),
                )?;
                let (pos, n) = implied_in(ei, man);
                if !pos.is_empty() {
                    let list: Vec<String> = pos.iter().map(|p| p.to_string()).collect();
                    let onset = if pos.len() == n {
                        "it has no onset".to_string()
                    } else {
                        "its onset is the first frame of the first node it does not imply"
                            .to_string()
                    };
                    w(
                        &mut out,
                        format!(
                            "    // ⊨ {} implies node{} {} of {n}: {onset}",
                            s.name,
                            if pos.len() == 1 { "" } else { "s" },
                            list.join(", ")
                        ),
                    )?;
                }
            }
        }
        w(&mut out, String::new())?;
    }
    if !next.is_empty() {
        w(
            &mut out,
            "// what comes next: the explanations whose context each expectable manoeuvre ends in"
                .into(),
        )?;
        for n in &next {
            let to: Vec<&str> = (n.next.iter())
                .map(|&j| model.explanations[j].name.as_str())
                .collect();
            let to = if to.is_empty() {
                "(no other explanation)".to_string()
            } else {
                to.join(" | ")
            };
            w(
                &mut out,
                format!(
                    "{} --{}--> {to}",
                    model.explanations[n.explanation].name, n.manoeuvre
                ),
            )?;
        }
        w(&mut out, String::new())?;
    }
    for (_, s) in model
        .situations
        .iter()
        .enumerate()
        .filter(|(i, _)| !listed_s[*i])
    {
        w(&mut out, "// situation in no explanation".into())?;
        block(
            &mut out,
            format!("{} =", s.name),
            model.node_to_lines(s.node),
        )?;
    }
    for (_, m) in model
        .manoeuvres
        .iter()
        .enumerate()
        .filter(|(i, _)| !listed_m[*i])
    {
        w(&mut out, "// manoeuvre in no explanation".into())?;
        block(
            &mut out,
            format!("{} =", m.name),
            model.chart_to_lines(&m.chart),
        )?;
    }
    Ok(EXIT_OK)
}
