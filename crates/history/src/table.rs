//! A query's answer as a table of typed cells, written as aligned text, CSV (RFC 4180)
//! or JSON.

use serde_json::Value;

/// Columns and rows; every row has a cell per column.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Table {
    /// Column names.
    pub columns: Vec<&'static str>,
    /// The rows.
    pub rows: Vec<Vec<Value>>,
}

fn text_of(v: &Value) -> String {
    match v {
        Value::Null => String::new(),
        Value::String(s) => s.clone(),
        Value::Number(n) => match n.as_f64() {
            Some(x) if n.is_f64() => format!("{}", (x * 1e3).round() / 1e3),
            _ => n.to_string(),
        },
        other => other.to_string(),
    }
}

impl Table {
    /// A table with these columns and no rows.
    pub fn new(columns: &[&'static str]) -> Table {
        Table {
            columns: columns.to_vec(),
            rows: Vec::new(),
        }
    }

    /// Aligned columns for people; empty cells for unknown values.
    pub fn to_text(&self) -> String {
        let cells: Vec<Vec<String>> = self
            .rows
            .iter()
            .map(|r| r.iter().map(text_of).collect())
            .collect();
        let mut width: Vec<usize> = self.columns.iter().map(|c| c.chars().count()).collect();
        for r in &cells {
            for (w, c) in width.iter_mut().zip(r) {
                *w = (*w).max(c.chars().count());
            }
        }
        let line = |r: &[String]| -> String {
            let mut s = String::new();
            for (i, (c, w)) in r.iter().zip(&width).enumerate() {
                if i + 1 == r.len() {
                    s.push_str(c);
                } else {
                    s.push_str(c);
                    s.extend(std::iter::repeat_n(' ', w - c.chars().count() + 2));
                }
            }
            s.trim_end().to_string()
        };
        let head: Vec<String> = self.columns.iter().map(|c| c.to_string()).collect();
        let mut out = line(&head);
        out.push('\n');
        for r in &cells {
            out.push_str(&line(r));
            out.push('\n');
        }
        out
    }

    /// CSV: a header, then one line per row; fields with a comma, quote or line break
    /// are quoted, quotes doubled; objects and lists as JSON text.
    pub fn to_csv(&self) -> String {
        let field = |s: &str| -> String {
            if s.contains([',', '"', '\n', '\r']) {
                format!("\"{}\"", s.replace('"', "\"\""))
            } else {
                s.to_string()
            }
        };
        let mut out = String::new();
        let head: Vec<String> = self.columns.iter().map(|c| field(c)).collect();
        out.push_str(&head.join(","));
        out.push_str("\r\n");
        for r in &self.rows {
            let cells: Vec<String> = r
                .iter()
                .map(|v| match v {
                    Value::Null => String::new(),
                    Value::String(s) => field(s),
                    other => field(&other.to_string()),
                })
                .collect();
            out.push_str(&cells.join(","));
            out.push_str("\r\n");
        }
        out
    }

    /// A JSON array of objects, one per row.
    pub fn to_json(&self) -> Value {
        Value::Array(
            self.rows
                .iter()
                .map(|r| {
                    Value::Object(
                        self.columns
                            .iter()
                            .zip(r)
                            .map(|(c, v)| (c.to_string(), v.clone()))
                            .collect(),
                    )
                })
                .collect(),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn csv_quotes_what_needs_it() {
        let t = Table {
            columns: vec!["a", "b"],
            rows: vec![
                vec![json!("x, \"y\""), json!(1.5)],
                vec![Value::Null, json!({"k": 1})],
            ],
        };
        assert_eq!(
            t.to_csv(),
            "a,b\r\n\"x, \"\"y\"\"\",1.5\r\n,\"{\"\"k\"\":1}\"\r\n"
        );
        assert_eq!(t.to_json()[1]["b"]["k"], 1);
        assert!(t
            .to_text()
            .lines()
            .nth(1)
            .is_some_and(|l| l.starts_with("x, \"y\"  1.5")));
    }
}
