//! The native part of the `tscx` Python package: a spec loaded and checked, drives
//! monitored into the same Parquet events table as `tscx batch` writes (which the
//! Python side reads with pyarrow), the checker's findings and the formulas as JSON.
//! Errors are `tscx.TscxError` with the command line's messages.

use pyo3::prelude::*;
use pyo3::types::PyBytes;
use tscx_fleet::table::event_parquet;
use tscx_fleet::{Batch, Input, InputKind, Maps};
use tscx_model::Model;

pyo3::create_exception!(_tscx, TscxError, pyo3::exceptions::PyException);

fn fail(message: impl Into<String>) -> PyErr {
    TscxError::new_err(message.into())
}

/// A spec or plan that cannot run: every diagnostic as the command line renders it, or
/// the reason.
fn failed(e: tscx_plan::PlanError) -> PyErr {
    match e {
        tscx_plan::PlanError::Spec { file, diagnostics } => fail(
            (diagnostics.iter())
                .map(|d| d.render(&file, false))
                .collect::<String>(),
        ),
        other => fail(other.to_string()),
    }
}

/// The checked model and the solver's facts of a spec (a `.tsc` file or `builtin:NAME`,
/// decided with z3) or of a plan that `tscx compile` wrote (no solver asked); or every
/// diagnostic as the command line renders it.
fn load(spec: &str, params: &[(String, String)]) -> PyResult<tscx_plan::Runnable> {
    tscx_plan::open(spec, params, Some(&tscx_analysis::PlanSolver)).map_err(failed)
}

/// A spec ready to monitor drives.
#[pyclass(module = "tscx._tscx", frozen)]
struct Monitor {
    model: Model,
    options: tscx_monitor::Options,
    maps: Maps,
}

#[pymethods]
impl Monitor {
    #[new]
    #[pyo3(signature = (spec, map=None, params=Vec::new(), horizon=None, debounce=None, hysteresis=None, max_gap=None))]
    fn new(
        spec: &str,
        map: Option<String>,
        params: Vec<(String, String)>,
        horizon: Option<f64>,
        debounce: Option<f64>,
        hysteresis: Option<f64>,
        max_gap: Option<f64>,
    ) -> PyResult<Monitor> {
        let run = load(spec, &params)?;
        let model = run.model;
        let d = tscx_monitor::Options::default();
        for (name, v) in [
            ("horizon", horizon),
            ("debounce", debounce),
            ("hysteresis", hysteresis),
            ("max_gap", max_gap),
        ] {
            if let Some(x) = v {
                if !(x >= 0.0) {
                    return Err(fail(format!(
                        "{name} must be a number of seconds ≥ 0, not {x}"
                    )));
                }
            }
        }
        let options = tscx_monitor::Options {
            horizon: horizon.unwrap_or(d.horizon),
            debounce: debounce.unwrap_or(d.debounce),
            hysteresis: hysteresis.unwrap_or(d.hysteresis),
            max_gap: max_gap.unwrap_or(d.max_gap),
            exact: hysteresis.is_some_and(|h| h > 0.0),
            implied: run.facts.implied,
            ..d
        };
        // A mapping that reads as a ROS 2 mapping serves bags; any other, CSV files.
        let mut maps = Maps::default();
        if let Some(path) = map {
            maps.add(&path).map_err(|e| fail(e.to_string()))?;
        }
        Ok(Monitor {
            model,
            options,
            maps,
        })
    }

    /// The events of one drive (JSON Lines, CSV or a bag, by its name) as Parquet bytes
    /// in the events table of `tscx batch`.
    #[pyo3(signature = (path, kind=None))]
    fn run_parquet<'py>(
        &self,
        py: Python<'py>,
        path: &str,
        kind: Option<&str>,
    ) -> PyResult<Bound<'py, PyBytes>> {
        let p = std::path::PathBuf::from(path);
        let kind = match kind {
            Some("jsonl") => InputKind::Jsonl,
            Some("csv") => InputKind::Csv,
            Some("bag") => InputKind::Bag,
            Some(other) => return Err(fail(format!("kind is jsonl, csv or bag, not `{other}`"))),
            None => InputKind::of(&p).unwrap_or(InputKind::Jsonl),
        };
        if !p.exists() {
            return Err(fail(format!(
                "cannot read `{path}`: no such file or directory"
            )));
        }
        let batch = Batch {
            model: &self.model,
            options: self.options.clone(),
            maps: self.maps.clone(),
            rate: None,
            keep_frames: false,
            progress: Default::default(),
        };
        let drive = batch.monitor(0, &Input { path: p, kind });
        if let Some(e) = &drive.error {
            return Err(fail(e.clone()));
        }
        let bytes = event_parquet(&drive).map_err(|e| fail(e.to_string()))?;
        Ok(PyBytes::new(py, &bytes))
    }

    /// The explanations' names, in the spec's order.
    fn explanations(&self) -> Vec<String> {
        self.model
            .explanations
            .iter()
            .map(|e| e.name.clone())
            .collect()
    }
}

/// The checker's and the analysis's findings as a JSON list: each with its severity,
/// message, place and, for the analysis, its kind and witness.
#[pyfunction]
fn check(spec: &str) -> PyResult<String> {
    let file = tscx_plan::read_spec(spec).map_err(|e| fail(e.to_string()))?;
    let checked = tscx_model::load(&file);
    let mut out: Vec<serde_json::Value> = (checked.diagnostics.iter())
        .map(|d| {
            serde_json::json!({
                "severity": if d.is_error() { "error" } else { "warning" },
                "message": d.headline(&file),
                "report": d.render(&file, false),
            })
        })
        .collect();
    if let Some(model) = &checked.model {
        let a = tscx_analysis::analyse(model, &tscx_analysis::Options::default());
        out.extend(a.findings.iter().map(|f| f.to_json(&file)));
    }
    Ok(serde_json::Value::Array(out).to_string())
}

/// Every context and manoeuvre as a formula in the paper's notation, as JSON.
#[pyfunction]
fn formulas(spec: &str) -> PyResult<String> {
    let file = tscx_plan::read_spec(spec).map_err(|e| fail(e.to_string()))?;
    let run = tscx_plan::check(&file, &[]).map_err(failed)?;
    Ok(run.model.formulas_json(&file).to_string())
}

#[pymodule]
fn _tscx(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Monitor>()?;
    m.add_function(wrap_pyfunction!(check, m)?)?;
    m.add_function(wrap_pyfunction!(formulas, m)?)?;
    m.add("TscxError", m.py().get_type::<TscxError>())?;
    Ok(())
}
