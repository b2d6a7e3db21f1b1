//! Run statistics in constant memory: per-frame evaluation time in a log-scale histogram.

use crate::event::Kind;

/// Buckets per doubling of the time: quantiles are exact to about 9 %.
const SUB: f64 = 8.0;
const BUCKETS: usize = 8 * 48;

/// What a monitor saw: frames, events by kind, evaluation times.
#[derive(Clone, Debug)]
pub struct Stats {
    /// Frames evaluated.
    pub frames: u64,
    /// Lines or messages that were not frames.
    pub bad_frames: u64,
    /// Events by kind (`Kind::ALL`'s order).
    pub events: [u64; Kind::ALL.len()],
    hist: Vec<u64>,
    /// The longest evaluation of one frame, nanoseconds.
    pub max_ns: u64,
    /// Frames timed.
    pub timed: u64,
    /// Seconds of stream time in which no explanation was active.
    pub uncovered_time: f64,
    /// The first frame's time stamp.
    pub first_t: Option<f64>,
    /// The last frame's time stamp.
    pub last_t: Option<f64>,
}

impl Default for Stats {
    fn default() -> Self {
        Stats {
            frames: 0,
            bad_frames: 0,
            events: [0; Kind::ALL.len()],
            hist: vec![0; BUCKETS],
            max_ns: 0,
            timed: 0,
            uncovered_time: 0.0,
            first_t: None,
            last_t: None,
        }
    }
}

impl Stats {
    /// Add one frame's evaluation time.
    pub fn record_time(&mut self, ns: u64) {
        let b = if ns <= 1 {
            0
        } else {
            ((ns as f64).log2() * SUB) as usize
        };
        self.hist[b.min(BUCKETS - 1)] += 1;
        self.max_ns = self.max_ns.max(ns);
        self.timed += 1;
    }

    /// Count one event.
    pub fn count(&mut self, k: Kind) {
        let i = Kind::ALL.iter().position(|x| *x == k).unwrap_or(0);
        self.events[i] += 1;
    }

    /// The q-quantile of the per-frame evaluation time, in nanoseconds (bucket upper edge).
    pub fn quantile_ns(&self, q: f64) -> u64 {
        if self.timed == 0 {
            return 0;
        }
        let target = ((self.timed as f64) * q).ceil().max(1.0) as u64;
        let mut seen = 0;
        for (b, &n) in self.hist.iter().enumerate() {
            seen += n;
            if seen >= target {
                let upper = 2f64.powf((b + 1) as f64 / SUB) as u64;
                return upper.min(self.max_ns);
            }
        }
        self.max_ns
    }

    /// Seconds from the first frame to the last.
    pub fn duration(&self) -> f64 {
        match (self.first_t, self.last_t) {
            (Some(a), Some(b)) if b > a => b - a,
            _ => 0.0,
        }
    }

    /// The share of the drive's time no context held (⊥).
    pub fn uncovered_share(&self) -> f64 {
        let d = self.duration();
        if d > 0.0 {
            (self.uncovered_time / d).clamp(0.0, 1.0)
        } else {
            0.0
        }
    }

    /// As a `stats` event (jsonl) with wall-clock throughput.
    pub fn to_json(&self, wall_seconds: f64) -> serde_json::Value {
        let events: serde_json::Map<String, serde_json::Value> = Kind::ALL
            .iter()
            .zip(self.events)
            .map(|(k, n)| (k.name().to_string(), n.into()))
            .collect();
        serde_json::json!({
            "event": "stats",
            "frames": self.frames,
            "bad_frames": self.bad_frames,
            "frames_per_second": if wall_seconds > 0.0 { (self.frames as f64 / wall_seconds).round() } else { 0.0 },
            "eval_ns": {"p50": self.quantile_ns(0.5), "p99": self.quantile_ns(0.99), "max": self.max_ns},
            "events": events,
            "uncovered_share": (self.uncovered_share() * 1e4).round() / 1e4,
            "stream_seconds": (self.duration() * 1e3).round() / 1e3,
        })
    }

    /// The statistics in words, for `--stats` on a terminal.
    pub fn to_text(&self, wall_seconds: f64) -> String {
        let fps = if wall_seconds > 0.0 {
            self.frames as f64 / wall_seconds
        } else {
            0.0
        };
        let events: Vec<String> = Kind::ALL
            .iter()
            .zip(self.events)
            .filter(|(_, n)| *n > 0)
            .map(|(k, n)| format!("{} {n}", k.name()))
            .collect();
        format!(
            "frames: {} ({} bad), {:.0} frames/s\nevaluation per frame: p50 {} ns, p99 {} ns, max {} ns\nevents: {}\nuncovered: {:.1} % of {:.2} s",
            self.frames,
            self.bad_frames,
            fps,
            self.quantile_ns(0.5),
            self.quantile_ns(0.99),
            self.max_ns,
            if events.is_empty() { "none".to_string() } else { events.join(", ") },
            self.uncovered_share() * 100.0,
            self.duration()
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_come_from_the_histogram() {
        let mut s = Stats::default();
        for ns in 1..=1000u64 {
            s.record_time(ns);
        }
        let p50 = s.quantile_ns(0.5) as f64;
        assert!((460.0..=560.0).contains(&p50), "{p50}");
        assert!(s.quantile_ns(0.99) >= 900);
        assert_eq!(s.max_ns, 1000);
    }
}
