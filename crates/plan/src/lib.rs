//! A spec compiled once for the run time.
//!
//! A monitor needs two kinds of fact about a spec. What the checker derives (the typed
//! model, its slot layout, the programs and tapes the monitor compiles from it) is
//! decided in milliseconds and without a solver. What the solver decides — the nodes
//! each context implies (where a manoeuvre's onset is measured) and what comes next
//! after each explanation (the look-ahead's model prediction) — needs z3 and most of
//! the memory of a run. A [`Plan`] carries both: the spec's text and parameters, from
//! which the model is rebuilt on load and checked against the plan's fingerprints of
//! it, and the solver's [`Facts`]. `tscx compile` writes one (`.tscp`); every command
//! that runs a spec takes either the spec or its plan ([`open`]), and with a plan no
//! solver is asked.
//!
//! A plan is refused, with the reason, when it is damaged (its checksum), of another
//! format or tscx version, when the model rebuilt from it differs from the one it was
//! compiled with, or when the spec it names has changed since: a plan never silently
//! differs from its spec. The file format is in [`format`].

pub mod format;

use std::fmt;

use tscx_model::layout::Layout;
use tscx_model::{Diagnostic, Model, NodeId, SourceFile};

/// The extension of a plan file.
pub const EXTENSION: &str = "tscp";

/// The version of tscx that writes and reads plans; a plan of another is refused.
pub const TSCX_VERSION: &str = env!("CARGO_PKG_VERSION");

/// What the solver decided about a spec, which a monitor cannot decide cheaply.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Facts {
    /// The manoeuvre nodes each explanation's context implies, as (explanation, node):
    /// a manoeuvre's onset is its first node not among them.
    pub implied: Vec<(usize, NodeId)>,
    /// Per explanation, the explanations its expectable manoeuvres lead into.
    pub next: Vec<Vec<usize>>,
}

/// Decides a spec's [`Facts`]: the analysis, with z3, in the command line. A crate that
/// runs plans never holds one.
pub trait Solver {
    /// The facts of a checked model.
    fn facts(&self, model: &Model) -> Facts;
}

/// A spec compiled for the run time.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Plan {
    /// The version of tscx that wrote it.
    pub tscx_version: String,
    /// The spec's name in its diagnostics and in the places events cite (`file:line:col`).
    pub spec_name: String,
    /// What it was compiled from: `builtin:NAME`, or the spec file's absolute path; the
    /// spec a run compares the plan with.
    pub origin: String,
    /// The spec's text.
    pub spec_text: String,
    /// `--param` values set when it was compiled, in order.
    pub params: Vec<(String, String)>,
    /// [`text_hash`] of the spec's text.
    pub spec_hash: u64,
    /// [`model_hash`] of the model compiled.
    pub model_hash: u64,
    /// [`layout_hash`] of its slot layout.
    pub layout_hash: u64,
    /// The solver's facts.
    pub facts: Facts,
}

/// A spec ready to run: its checked model, its source (for the places of invariants and
/// diagnostics) and the solver's facts, from a plan or from the spec itself.
#[derive(Debug)]
pub struct Runnable {
    /// The checked model, `--param` values applied.
    pub model: Model,
    /// The spec's source.
    pub file: SourceFile,
    /// The checker's warnings (none for a plan: they were shown when it was compiled).
    pub warnings: Vec<Diagnostic>,
    /// What the solver decided; empty when a spec ran without a solver.
    pub facts: Facts,
    /// It came from a plan file (no solver was asked).
    pub from_plan: bool,
}

/// Why a spec or plan cannot run.
#[derive(Debug)]
pub enum PlanError {
    /// The file cannot be read.
    Read {
        /// The file.
        path: String,
        /// Why.
        message: String,
    },
    /// No such built-in model.
    Builtin {
        /// The name given.
        name: String,
        /// The closest names, as a sentence.
        help: String,
    },
    /// The spec is not UTF-8.
    NotUtf8(tscx_reporting::NotUtf8),
    /// The spec has errors: the diagnostics, with their source.
    Spec {
        /// The spec's source.
        file: Box<SourceFile>,
        /// Every diagnostic, errors among them.
        diagnostics: Vec<Diagnostic>,
    },
    /// A `--param` value is refused.
    Param {
        /// The parameter's name.
        name: String,
        /// Why, naming the parameter.
        message: String,
    },
    /// The plan file is damaged or not a plan.
    Damaged {
        /// The file.
        path: String,
        /// What is wrong, with the byte offset where it is known.
        message: String,
    },
    /// The plan is of another format or tscx version.
    Version {
        /// The file.
        path: String,
        /// What it is, and what this tscx reads.
        message: String,
    },
    /// The plan differs from its spec: the spec changed since, or this tscx checks the
    /// spec into another model than the one the plan was compiled with.
    Stale {
        /// The file.
        path: String,
        /// What differs, and what to do.
        message: String,
    },
}

impl fmt::Display for PlanError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PlanError::Read { path, message } => write!(f, "cannot read `{path}`: {message}"),
            PlanError::Builtin { name, help } => write!(
                f,
                "no built-in spec `{name}`: {help} (`tscx library` lists them)"
            ),
            PlanError::NotUtf8(e) => write!(f, "{e}"),
            PlanError::Spec { file, diagnostics } => {
                let n = diagnostics.iter().filter(|d| d.is_error()).count();
                write!(f, "{}: {n} error(s)", file.name())
            }
            PlanError::Param { message, .. } => f.write_str(message),
            PlanError::Damaged { path, message } => {
                write!(f, "{path}: not a usable plan: {message}")
            }
            PlanError::Version { path, message } | PlanError::Stale { path, message } => {
                write!(f, "{path}: {message}")
            }
        }
    }
}

impl std::error::Error for PlanError {}

/// Whether a spec argument names a plan file (by its extension).
pub fn is_plan(path: &str) -> bool {
    std::path::Path::new(path)
        .extension()
        .is_some_and(|e| e == EXTENSION)
}

/// A spec's source: a file, or `builtin:NAME` of the explanation library.
pub fn read_spec(path: &str) -> Result<SourceFile, PlanError> {
    if let Some(name) = path.strip_prefix("builtin:") {
        return match tscx_library::model(name) {
            Some(m) => Ok(SourceFile::new(m.path, m.spec)),
            None => {
                let names: Vec<&str> = tscx_library::MODELS.iter().map(|m| m.name).collect();
                Err(PlanError::Builtin {
                    name: name.to_string(),
                    help: tscx_reporting::suggestion("model", name, names.iter().copied()),
                })
            }
        };
    }
    let bytes = std::fs::read(path).map_err(|e| PlanError::Read {
        path: path.to_string(),
        message: e.to_string(),
    })?;
    SourceFile::from_bytes(path, bytes).map_err(PlanError::NotUtf8)
}

/// Check a spec's source and apply `params`.
pub fn check(file: &SourceFile, params: &[(String, String)]) -> Result<Runnable, PlanError> {
    let checked = tscx_model::load(file);
    let Some(mut model) = checked.model else {
        return Err(PlanError::Spec {
            file: Box::new(file.clone()),
            diagnostics: checked.diagnostics,
        });
    };
    for (k, v) in params {
        model.set_param(k, v).map_err(|e| PlanError::Param {
            name: k.clone(),
            message: e.to_string(),
        })?;
    }
    Ok(Runnable {
        model,
        file: file.clone(),
        warnings: checked.diagnostics,
        facts: Facts::default(),
        from_plan: false,
    })
}

/// Open what a command is given to run: a plan file (`.tscp`), whose facts it carries
/// and whose model is rebuilt and checked against it, or a spec (a `.tsc` file or
/// `builtin:NAME`), checked, `params` applied and its facts decided by `solver` (none
/// without one). A plan takes no `params`: they were fixed when it was compiled.
pub fn open(
    path: &str,
    params: &[(String, String)],
    solver: Option<&dyn Solver>,
) -> Result<Runnable, PlanError> {
    if is_plan(path) {
        if let Some((name, _)) = params.first() {
            return Err(PlanError::Param {
                name: name.clone(),
                message: format!(
                    "--param {name}: a plan's parameters were fixed when it was compiled (`{path}`): compile its spec again with --param"
                ),
            });
        }
        let bytes = std::fs::read(path).map_err(|e| PlanError::Read {
            path: path.to_string(),
            message: e.to_string(),
        })?;
        let plan = Plan::from_bytes(path, &bytes)?;
        return plan.runnable(path);
    }
    let file = read_spec(path)?;
    let mut r = check(&file, params)?;
    if let Some(s) = solver {
        r.facts = s.facts(&r.model);
    }
    Ok(r)
}

impl Plan {
    /// The plan of a checked spec: `run` as [`open`] gave it for `given` (the spec as
    /// the user named it: a path or `builtin:NAME`), with the facts of a solver.
    pub fn new(run: &Runnable, given: &str, params: &[(String, String)]) -> Plan {
        // A file is remembered by its absolute path, so that a run from another
        // directory compares the plan with the same file, not with one of the same name.
        let origin = if given.starts_with("builtin:") {
            given.to_string()
        } else {
            std::fs::canonicalize(given)
                .map_or(given.to_string(), |p| p.to_string_lossy().into_owned())
        };
        Plan {
            tscx_version: TSCX_VERSION.to_string(),
            spec_name: run.file.name().to_string(),
            origin,
            spec_text: run.file.text().to_string(),
            params: params.to_vec(),
            spec_hash: text_hash(run.file.text()),
            model_hash: model_hash(&run.model),
            layout_hash: layout_hash(&Layout::new(&run.model)),
            facts: run.facts.clone(),
        }
    }

    /// The plan read from a file's bytes; `path` names it in errors.
    pub fn from_bytes(path: &str, bytes: &[u8]) -> Result<Plan, PlanError> {
        format::decode(bytes).map_err(|e| match e {
            format::FormatError::Version(message) => PlanError::Version {
                path: path.to_string(),
                message,
            },
            format::FormatError::Damaged(message) => PlanError::Damaged {
                path: path.to_string(),
                message,
            },
        })
    }

    /// The plan as the bytes of a `.tscp` file.
    pub fn to_bytes(&self) -> Vec<u8> {
        format::encode(self)
    }

    /// The plan ready to run: its model rebuilt (no solver) and checked against the
    /// fingerprints it was compiled with; refused when the spec it names has changed.
    pub fn runnable(&self, path: &str) -> Result<Runnable, PlanError> {
        let stale = |message: String| PlanError::Stale {
            path: path.to_string(),
            message,
        };
        if text_hash(&self.spec_text) != self.spec_hash {
            return Err(PlanError::Damaged {
                path: path.to_string(),
                message: "its spec's text does not match the hash recorded with it".into(),
            });
        }
        // The spec it was compiled from, where it is still at hand, must be the same.
        if let Some(current) = current_text(&self.origin) {
            if text_hash(&current) != self.spec_hash {
                return Err(stale(format!(
                    "compiled from `{}`, which has changed since: compile it again (tscx compile {} --out {path})",
                    self.origin, self.origin
                )));
            }
        }
        let file = SourceFile::new(self.spec_name.clone(), self.spec_text.clone());
        let mut r = check(&file, &self.params).map_err(|e| match e {
            PlanError::Spec { .. } | PlanError::Param { .. } => stale(format!(
                "its spec `{}` no longer checks with this tscx: {e}; compile it again",
                self.spec_name
            )),
            other => other,
        })?;
        if layout_hash(&Layout::new(&r.model)) != self.layout_hash
            || model_hash(&r.model) != self.model_hash
        {
            return Err(stale(format!(
                "this tscx checks its spec `{}` into another model than the one it was compiled with: compile it again",
                self.spec_name
            )));
        }
        let (explanations, nodes) = (r.model.explanations.len(), r.model.nodes.len());
        let fits = self.facts.next.len() == explanations
            && self.facts.next.iter().flatten().all(|&j| j < explanations)
            && (self.facts.implied.iter()).all(|&(e, n)| e < explanations && n.0 < nodes);
        if !fits {
            return Err(PlanError::Damaged {
                path: path.to_string(),
                message: "its facts name explanations or nodes its model does not have".into(),
            });
        }
        r.facts = self.facts.clone();
        r.warnings.clear();
        r.from_plan = true;
        Ok(r)
    }
}

/// The text of the spec a plan was compiled from, where it can still be read: the
/// library's model for `builtin:NAME`, or that very file while it is a regular file
/// (`None` when it is gone, as on a vehicle that carries only the plan).
fn current_text(origin: &str) -> Option<String> {
    if origin.starts_with("builtin:") {
        return read_spec(origin).ok().map(|f| f.text().to_string());
    }
    let regular = std::fs::metadata(origin).is_ok_and(|m| m.is_file());
    regular
        .then(|| std::fs::read_to_string(origin).ok())
        .flatten()
}

/// FNV-1a, 64 bits: a fingerprint against accidents, not against an adversary.
pub fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    h
}

/// The fingerprint of a spec's text.
pub fn text_hash(text: &str) -> u64 {
    fnv1a(text.as_bytes())
}

/// The fingerprint of a checked model: of everything the checker derived (classes,
/// nodes with their formulas and spans, charts, parameters' values, phrases), so that a
/// tscx that checks a spec differently refuses the plan rather than run another model.
pub fn model_hash(model: &Model) -> u64 {
    fnv1a(format!("{model:?}").as_bytes())
}

/// The fingerprint of a slot layout: every class's attributes, types and slots.
pub fn layout_hash(layout: &Layout) -> u64 {
    let mut s = String::new();
    for c in &layout.classes {
        s.push_str(&c.name);
        for (i, n) in c.attr_name.iter().enumerate() {
            s.push_str(&format!("|{n}:{}@{}", c.attr_ty[i].name(), c.attr_slot[i]));
        }
        s.push('\n');
    }
    fnv1a(s.as_bytes())
}
