//! Write a JSON Lines trace over and over with shifted time stamps: an endless (or very
//! long) stream for measuring the monitor's throughput and memory.
//!
//! cargo run --release -p tscx-io --example repeat_trace -- tests/fixtures/overtaking-nominal.jsonl 10000000 \
//!   | /usr/bin/time -v target/release/tscx monitor examples/overtaking.tsc --input - --stats

use std::io::{BufWriter, Write};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let path = args
        .next()
        .ok_or("usage: repeat_trace TRACE.jsonl FRAMES")?;
    let frames: u64 = args
        .next()
        .ok_or("usage: repeat_trace TRACE.jsonl FRAMES")?
        .parse()?;
    let text = std::fs::read_to_string(&path)?;
    // Split each line into its time stamp and the rest, once.
    let mut lines = Vec::new();
    for (i, l) in text.lines().enumerate() {
        let v: serde_json::Value =
            serde_json::from_str(l).map_err(|e| format!("{path}:{}: {e}", i + 1))?;
        let t = v["t"]
            .as_f64()
            .ok_or_else(|| format!("{path}:{}: no time stamp", i + 1))?;
        let rest = l
            .split_once(',')
            .map(|(_, r)| r.to_string())
            .ok_or("a frame has more than its time stamp")?;
        lines.push((t, rest));
    }
    let period = lines.last().map_or(0.0, |l| l.0) + 1.0;
    let out = std::io::stdout();
    let mut out = BufWriter::with_capacity(1 << 20, out.lock());
    let mut n = 0;
    let mut rep = 0u64;
    while n < frames && !lines.is_empty() {
        for (t, rest) in &lines {
            if n == frames {
                break;
            }
            // A closed pipe ends the stream quietly.
            if writeln!(out, "{{\"t\":{:.3},{rest}", t + rep as f64 * period).is_err() {
                return Ok(());
            }
            n += 1;
        }
        rep += 1;
    }
    let _ = out.flush();
    Ok(())
}
