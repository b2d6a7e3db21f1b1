//! Spoken explanations: espeak-ng renders an utterance to a WAV file (offline, no
//! network), and the page plays it; without espeak-ng the page speaks through the
//! browser's speech synthesis. The alarm for an unexpectable outcome is a tone tscx
//! writes itself, so that it sounds the same everywhere.

use std::path::Path;
use std::process::{Command, Stdio};

use tscx_words::Lang;

/// Whether espeak-ng can be run.
pub fn available() -> bool {
    Command::new("espeak-ng")
        .arg("--version")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

/// Speak `text` into a WAV file with espeak-ng's voice for the language.
pub fn to_wav(text: &str, lang: Lang, path: &Path) -> Result<(), String> {
    let out = Command::new("espeak-ng")
        .args(["-v", lang.code(), "-s", "190", "-w"])
        .arg(path)
        .arg("--")
        .arg(text)
        .output()
        .map_err(|e| {
            format!("espeak-ng cannot be run ({e}); install it (Debian: apt install espeak-ng) to speak explanations")
        })?;
    if !out.status.success() {
        return Err(format!(
            "espeak-ng failed on `{}`: {}",
            path.display(),
            String::from_utf8_lossy(&out.stderr).trim()
        ));
    }
    Ok(())
}

/// A name for an utterance: its text and voice hashed (FNV-1a, 64 bits).
pub fn key(text: &str, lang: Lang) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in text.bytes().chain(lang.code().bytes()) {
        h = (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3);
    }
    format!("{h:016x}")
}

/// The utterance as WAV bytes.
pub fn wav_bytes(text: &str, lang: Lang) -> Result<Vec<u8>, String> {
    let dir = std::env::temp_dir().join(format!("tscx-speech-{}", std::process::id()));
    std::fs::create_dir_all(&dir).map_err(|e| format!("cannot make `{}`: {e}", dir.display()))?;
    // One file per utterance text, so that concurrent requests do not share one.
    let path = dir.join(format!("{}.wav", key(text, lang)));
    to_wav(text, lang, &path)?;
    let bytes =
        std::fs::read(&path).map_err(|e| format!("cannot read `{}`: {e}", path.display()))?;
    let _ = std::fs::remove_file(&path);
    Ok(bytes)
}

/// How long a PCM WAV file plays, seconds: its data chunk's length over its byte rate.
pub fn duration(wav: &[u8]) -> Option<f64> {
    if wav.len() < 12 || &wav[0..4] != b"RIFF" || &wav[8..12] != b"WAVE" {
        return None;
    }
    let mut at = 12;
    let mut byte_rate = None;
    while at + 8 <= wav.len() {
        let id = &wav[at..at + 4];
        let len = u32::from_le_bytes(wav[at + 4..at + 8].try_into().ok()?) as usize;
        let body = wav.get(at + 8..)?;
        if id == b"fmt " && body.len() >= 12 {
            byte_rate = Some(u32::from_le_bytes(body[8..12].try_into().ok()?));
        }
        if id == b"data" {
            let rate = f64::from(byte_rate?);
            // espeak-ng writing to a pipe leaves the length unset: take what is there.
            let n = if len == 0 || len == 0xffff_ffff || len > body.len() {
                body.len()
            } else {
                len
            };
            return (rate > 0.0).then(|| n as f64 / rate);
        }
        at += 8 + len + (len & 1);
    }
    None
}

/// The alarm for an unexpectable outcome: three falling tones, 16-bit mono PCM.
pub fn alarm() -> Vec<u8> {
    let rate = 22_050u32;
    let mut samples: Vec<i16> = Vec::new();
    for (freq, ms) in [
        (988.0f64, 160u32),
        (0.0, 60),
        (784.0, 160),
        (0.0, 60),
        (587.0, 260),
    ] {
        let n = rate * ms / 1000;
        for i in 0..n {
            let t = f64::from(i) / f64::from(rate);
            // A short fade at both ends keeps the tones from clicking.
            let edge = (f64::from(i.min(n - i)) / (f64::from(rate) * 0.01)).min(1.0);
            let v = if freq > 0.0 {
                (t * freq * std::f64::consts::TAU).sin() * 0.45 * edge
            } else {
                0.0
            };
            samples.push((v * f64::from(i16::MAX)) as i16);
        }
    }
    let data_len = (samples.len() * 2) as u32;
    let mut out = Vec::with_capacity(44 + data_len as usize);
    out.extend_from_slice(b"RIFF");
    out.extend_from_slice(&(36 + data_len).to_le_bytes());
    out.extend_from_slice(b"WAVEfmt ");
    out.extend_from_slice(&16u32.to_le_bytes());
    out.extend_from_slice(&1u16.to_le_bytes()); // PCM
    out.extend_from_slice(&1u16.to_le_bytes()); // mono
    out.extend_from_slice(&rate.to_le_bytes());
    out.extend_from_slice(&(rate * 2).to_le_bytes());
    out.extend_from_slice(&2u16.to_le_bytes());
    out.extend_from_slice(&16u16.to_le_bytes());
    out.extend_from_slice(b"data");
    out.extend_from_slice(&data_len.to_le_bytes());
    for s in samples {
        out.extend_from_slice(&s.to_le_bytes());
    }
    out
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_alarm_is_a_wav_of_its_length() {
        let a = super::alarm();
        let d = super::duration(&a).expect("a WAV file");
        assert!((d - 0.70).abs() < 0.01, "{d}");
    }
}
