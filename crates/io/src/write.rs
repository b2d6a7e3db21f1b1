//! Writing frames: JSON Lines in the native contract, or wide CSV whose columns are named
//! `id.attribute` so that a mapping with only the classes reads them back.

use std::io::Write;

use tscx_model::frame::{Frame, Value};

/// Write one frame as a line of JSON Lines.
pub fn write_jsonl(w: &mut impl Write, frame: &Frame) -> std::io::Result<()> {
    writeln!(w, "{}", frame.to_json())
}

/// A CSV writer; the first frame fixes the columns.
pub struct CsvWriter {
    columns: Vec<(String, String, u8)>,
}

impl CsvWriter {
    /// A writer whose columns are those of `first`'s objects and attributes; writes the header.
    pub fn new(first: &Frame, w: &mut impl Write) -> std::io::Result<CsvWriter> {
        let mut columns = Vec::new();
        for o in &first.objects {
            for (k, v) in &o.attrs {
                match v {
                    Value::Vec2(..) => {
                        columns.push((o.id.clone(), k.clone(), 1));
                        columns.push((o.id.clone(), k.clone(), 2));
                    }
                    _ => columns.push((o.id.clone(), k.clone(), 0)),
                }
            }
        }
        let mut header = String::from("t");
        for (id, k, c) in &columns {
            let comp = match c {
                1 => ".x",
                2 => ".y",
                _ => "",
            };
            header.push_str(&format!(",{id}.{k}{comp}"));
        }
        writeln!(w, "{header}")?;
        Ok(CsvWriter { columns })
    }

    /// Write one frame as a row; objects and attributes the header lacks are left out.
    pub fn write(&self, w: &mut impl Write, frame: &Frame) -> std::io::Result<()> {
        let mut line = format!("{}", frame.t);
        for (id, k, c) in &self.columns {
            let v = frame
                .objects
                .iter()
                .find(|o| &o.id == id)
                .and_then(|o| o.get(k));
            line.push(',');
            match (v, c) {
                (Some(Value::Num(n)), _) => line.push_str(&n.to_string()),
                (Some(Value::Bool(b)), _) => line.push_str(if b { "1" } else { "0" }),
                (Some(Value::Vec2(x, _)), 1) => line.push_str(&x.to_string()),
                (Some(Value::Vec2(_, y)), _) => line.push_str(&y.to_string()),
                (None, _) => {}
            }
        }
        writeln!(w, "{line}")
    }
}
