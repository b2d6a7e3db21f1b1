//! `tscx library`: the worked explanation models built into tscx, each with its spec and
//! its scenarios, and the outcomes each scenario must give.

use crate::args::{Common, Error, EXIT_OK};

/// The library as JSON: one object per model.
fn json(m: &tscx_library::Model) -> serde_json::Value {
    let scenarios: Vec<serde_json::Value> = m
        .cases
        .iter()
        .map(|c| {
            let outcomes: Vec<serde_json::Value> = (c.outcomes.iter())
                .map(|(e, k, man)| {
                    serde_json::json!({"explanation": e, "kind": k, "manoeuvre": (!man.is_empty()).then_some(*man)})
                })
                .collect();
            serde_json::json!({
                "name": c.scenario,
                "debounce": c.debounce,
                "hysteresis": c.hysteresis,
                "outcomes": outcomes,
            })
        })
        .collect();
    serde_json::json!({
        "name": m.name,
        "description": m.description,
        "spec": m.path,
        "builtin": format!("builtin:{}", m.name),
        "scenarios": scenarios,
    })
}

pub fn run(c: &Common) -> Result<u8, Error> {
    for m in tscx_library::MODELS {
        if c.json() {
            println!("{}", json(m));
            continue;
        }
        println!("{}: {}", m.name, m.description);
        println!("  spec: {} (builtin:{})", m.path, m.name);
        for case in m.cases {
            let options = if case.debounce > 0.0 || case.hysteresis > 0.0 {
                format!(
                    " (--debounce {} --hysteresis {})",
                    case.debounce, case.hysteresis
                )
            } else {
                String::new()
            };
            let outcomes: Vec<String> = (case.outcomes.iter())
                .map(|(e, k, man)| match *man {
                    "" => format!("{e} {k}"),
                    man => format!("{e} {k} ({man})"),
                })
                .collect();
            println!(
                "  scenario {}{options}: {}",
                case.scenario,
                outcomes.join(", ")
            );
        }
    }
    Ok(EXIT_OK)
}
