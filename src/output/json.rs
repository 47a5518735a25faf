//! `summary.json`: the [`Summary`] record, pretty-printed, its keys the record's fields, then
//! `backend` and `precision` (which engine computed the run, [`Engine`]).

use super::records::Summary;
use serde::Serialize;
use std::io::Write;
use std::path::Path;

/// The summary as pretty JSON text (non-finite numbers become `null`).
pub fn summary_json(summary: &Summary) -> String {
    serde_json::to_string_pretty(summary).expect("Summary serialises")
}

/// Which engine computed a run: `backend` "cpu" or "gpu", `precision` "f64" or "f32".
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Engine {
    pub backend: String,
    pub precision: String,
}

impl Engine {
    /// The CPU reference engine (f64).
    pub fn cpu() -> Engine {
        Engine {
            backend: "cpu".into(),
            precision: "f64".into(),
        }
    }
}

#[derive(Serialize)]
struct SummaryFile<'a> {
    #[serde(flatten)]
    summary: &'a Summary,
    #[serde(flatten)]
    engine: &'a Engine,
}

/// `summary.json`'s text: the summary's fields (as [`summary_json`]), then the engine's.
pub fn summary_file_json(summary: &Summary, engine: &Engine) -> String {
    serde_json::to_string_pretty(&SummaryFile { summary, engine }).expect("Summary serialises")
}

/// Writes `summary.json` (with a trailing newline), recording the engine.
pub fn write_summary_by(path: &Path, summary: &Summary, engine: &Engine) -> std::io::Result<()> {
    let mut f = std::io::BufWriter::new(std::fs::File::create(path)?);
    f.write_all(summary_file_json(summary, engine).as_bytes())?;
    f.write_all(b"\n")?;
    f.flush()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_engine_follows_the_summary_fields() {
        let s = Summary {
            max_tension_c_n: f64::NAN,
            ..Summary::default()
        };
        let text = summary_file_json(&s, &Engine::cpu());
        let v: serde_json::Value = serde_json::from_str(&text).unwrap();
        let plain: serde_json::Value = serde_json::from_str(&summary_json(&s)).unwrap();
        let (file, plain) = (v.as_object().unwrap(), plain.as_object().unwrap());
        for (k, x) in plain {
            assert_eq!(file.get(k), Some(x), "{k}");
        }
        assert_eq!(file.len(), plain.len() + 2);
        assert_eq!(v["max_tension_c_n"], serde_json::Value::Null);
        assert_eq!(v["backend"], "cpu");
        assert_eq!(v["precision"], "f64");
        // the summary's keys first, in order, then the engine's
        assert!(text.find("\"status\"").unwrap() < text.find("\"wall_s\"").unwrap());
        assert!(text.find("\"wall_s\"").unwrap() < text.find("\"backend\"").unwrap());
    }
}
