//! `tscx simulate`: the embedded simulator, writing frames every other command can read.

use std::io::{BufWriter, Write};

use tscx_sim::{Scenario, BUILTIN};

use crate::args::{Common, Error, EXIT_OK};

/// A built-in scenario by name, or a scenario file.
pub fn scenario(c: &Common, default: &str) -> Result<Scenario, Error> {
    let name = c.scenario.as_deref().unwrap_or(default);
    let mut s = if let Some((n, text)) = BUILTIN.iter().find(|(n, _)| *n == name) {
        Scenario::parse(n, text).map_err(|e| e.to_string())?
    } else if name.ends_with(".toml") {
        let text =
            std::fs::read_to_string(name).map_err(|e| format!("cannot read `{name}`: {e}"))?;
        let dir = std::path::Path::new(name)
            .parent()
            .unwrap_or(std::path::Path::new(""));
        Scenario::parse_in(name, &text, dir).map_err(|e| e.to_string())?
    } else {
        let names: Vec<&str> = BUILTIN.iter().map(|(n, _)| *n).collect();
        return Err(format!(
            "unknown scenario `{name}`: use one of {} or a .toml file",
            names.join(", ")
        )
        .into());
    };
    if let Some(r) = c.rate {
        if !(r > 0.0 && r <= 1000.0) {
            return Err(format!("--rate {r} must be between 0 and 1000").into());
        }
        s.rate = r;
    }
    if let Some(d) = c.duration {
        s.duration = d;
    }
    Ok(s)
}

pub fn run(c: &Common) -> Result<u8, Error> {
    let s = scenario(c, "overtaking")?;
    if c.ros2 {
        #[cfg(feature = "ros2")]
        return crate::live::simulate(c, s);
        #[cfg(not(feature = "ros2"))]
        return Err(crate::live::unavailable());
    }
    let out = c
        .out
        .as_deref()
        .ok_or_else(|| "simulate needs --out FILE (.jsonl, .csv or .mcap)".to_string())?;
    if out.ends_with(".mcap") {
        // A ROS 2 bag of the CARLA bridge's topics; read it back with examples/carla.toml.
        // The bridge speaks of cars on roads: vessels have no topic there.
        if !s.vessels.is_empty() {
            return Err(format!("scenario `{}` is at sea: a ROS 2 bag is written with the CARLA bridge's topics, which have no vessels; write JSON Lines or CSV instead", s.name).into());
        }
        let mut sim = tscx_sim::Simulation::new(s, c.seed);
        let name = sim.scenario().name.clone();
        let frames = std::iter::from_fn(|| sim.next_frame());
        let n = tscx_ros2::write_carla_bag(std::path::Path::new(out), frames)
            .map_err(|e| e.to_string())?;
        eprintln!("{out}: {n} frames of scenario `{name}` as a ROS 2 bag (CARLA bridge topics)");
        return Ok(EXIT_OK);
    }
    // `-` is standard output (JSON Lines), for `simulate --out - | monitor --input -`.
    let sink: Box<dyn Write> = if out == "-" {
        Box::new(std::io::stdout().lock())
    } else {
        Box::new(std::fs::File::create(out).map_err(|e| format!("cannot write `{out}`: {e}"))?)
    };
    let mut w = BufWriter::new(sink);
    let mut sim = tscx_sim::Simulation::new(s, c.seed);
    let mut n = 0u64;
    if out.ends_with(".csv") {
        let mut writer = None;
        while let Some(f) = sim.next_frame() {
            let cw = match &writer {
                Some(cw) => cw,
                None => writer.insert(tscx_io::write::CsvWriter::new(&f, &mut w)?),
            };
            cw.write(&mut w, &f)?;
            n += 1;
        }
    } else {
        while let Some(f) = sim.next_frame() {
            tscx_io::write::write_jsonl(&mut w, &f)?;
            n += 1;
        }
    }
    w.flush()
        .map_err(|e| format!("cannot write `{out}`: {e}"))?;
    eprintln!("{out}: {n} frames of scenario `{}`", sim.scenario().name);
    Ok(EXIT_OK)
}
