//! Design-time analysis of a TSC specification with the z3 SMT solver.
//!
//! Five checks, each finding backed by a witness the monitor can replay or by the
//! clauses that contradict each other:
//!
//! - **overlap**: two contexts hold in one situation (the paper's well-formedness);
//! - **vacuous**: no situation satisfies a node (the minimal contradicting clauses);
//! - **jump**: consecutive nodes of a sequence cannot meet on the real-valued
//!   attributes, so no continuous motion performs it (docs/semantics.md, continuity);
//! - **ambiguous**: one evolution matches an expectable and an unexpectable manoeuvre
//!   of the same explanation;
//! - **uncovered**: a situation inside the declared `domain` in which no context holds;
//! - **cannot-start**: no continuous evolution from a situation of an explanation's
//!   context performs one of its manoeuvres, so it can never be observed after the
//!   context;
//! - **lane-order**: a road class whose invariants do not order a lane's line anchors,
//!   so that a lane may have zero or negative width.
//!
//! [`implied`] decides, per explanation, which manoeuvre nodes its context implies: a
//! manoeuvre's onset (and so its lead time) is measured from its first node that the
//! context does not imply.
//!
//! Queries are quantifier-free linear real arithmetic over an explicit universe of
//! objects ([`encode::Universe`]): ego, one object per role the query mentions, and for
//! the coverage check `extra_objects` more of every class a nowhere-box counts. Class
//! invariants hold for every object of every query. Numbers are exact rationals, so
//! `<` and `≤` differ at the boundary itself.

pub mod checks;
pub mod encode;
pub mod margins;
pub mod solve;

use tscx_model::frame::Frame;
use tscx_model::{Diagnostic, Severity, SourceFile, Span};

pub use checks::{analyse, analyse_each, implied, next_contexts, Next};
pub use solve::Query;

/// What a finding is about; also the order findings are reported in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Kind {
    /// Two contexts hold in one situation.
    Overlap,
    /// A node (or a context) that no situation satisfies.
    Vacuous,
    /// A sequence whose next node cannot follow its last without a jump.
    Jump,
    /// One trace that performs two manoeuvres of an explanation.
    Ambiguous,
    /// A situation of the domain that no context covers.
    Uncovered,
    /// A manoeuvre that no continuous evolution from its context can begin.
    CannotStart,
    /// Lane lines whose order the spec does not fix.
    LaneOrder,
}

impl Kind {
    /// Every kind, in report order.
    pub const ALL: [Kind; 7] = [
        Kind::Overlap,
        Kind::Vacuous,
        Kind::Jump,
        Kind::Ambiguous,
        Kind::Uncovered,
        Kind::CannotStart,
        Kind::LaneOrder,
    ];

    /// The kind's name in reports and JSON: `overlap`, `cannot-start`, …
    pub fn name(self) -> &'static str {
        match self {
            Kind::Overlap => "overlap",
            Kind::Vacuous => "vacuous",
            Kind::Jump => "jump",
            Kind::Ambiguous => "ambiguous",
            Kind::Uncovered => "uncovered",
            Kind::CannotStart => "cannot-start",
            Kind::LaneOrder => "lane-order",
        }
    }
}

/// What the analysis runs, and how far its bounded checks look.
#[derive(Clone, Debug)]
pub struct Options {
    /// Overlaps are errors (they are anyway when the spec says `wellformed`).
    pub strict: bool,
    /// Extra objects of each counted class in the coverage check, beyond the roles.
    pub extra_objects: usize,
    /// Extra objects of each role's class in the overlap check, roads excepted: with 1,
    /// two contexts that hold for different cars at once (one 40 m ahead, one 10 m
    /// ahead) are found too.
    pub overlap_objects: usize,
    /// Longest ambiguity witness, in frames per node of the longer manoeuvre.
    pub frames_per_node: usize,
    /// The shortest time between two frames of a trace witness (20 Hz: 0.05 s).
    pub frame_period: f64,
    /// Keep every query as SMT-LIB 2 (`Analysis::queries`).
    pub emit_smt2: bool,
    /// The checks to run; all of them by default.
    pub checks: Vec<Kind>,
}

impl Default for Options {
    fn default() -> Options {
        Options {
            strict: false,
            extra_objects: 1,
            overlap_objects: 0,
            frames_per_node: 2,
            frame_period: 0.05,
            emit_smt2: false,
            checks: Kind::ALL.to_vec(),
        }
    }
}

/// A clause a finding rests on: where it is, and what it says.
#[derive(Clone, Debug, PartialEq)]
pub struct Clause {
    /// Where the clause is written.
    pub span: Span,
    /// The context, manoeuvre or class the clause belongs to.
    pub subject: String,
    /// The clause in the paper's notation.
    pub text: String,
}

/// One defect of the spec found by the solver, with its witness or its clauses.
#[derive(Clone, Debug)]
pub struct Finding {
    /// What the finding is about.
    pub kind: Kind,
    /// Warning, or error (overlaps with `--strict` or `wellformed`, vacuous contexts).
    pub severity: Severity,
    /// The explanations, contexts or manoeuvres involved.
    pub subjects: Vec<String>,
    /// What is wrong, in one sentence.
    pub message: String,
    /// The main place: the first subject's declaration.
    pub span: Span,
    /// The clauses involved (an unsat core for vacuity and jumps).
    pub clauses: Vec<Clause>,
    /// One frame (overlap, vacuous never, uncovered) or a trace (ambiguous).
    pub witness: Vec<Frame>,
    /// Whether the reference evaluator agrees with the witness (it always should; a
    /// `false` here means the witness lost exactness on its way to `f64`).
    pub confirmed: Option<bool>,
}

impl Finding {
    /// One JSON object: the `tscx check --format json` line of the finding.
    pub fn to_json(&self, file: &SourceFile) -> serde_json::Value {
        let clauses: Vec<serde_json::Value> = self
            .clauses
            .iter()
            .map(|c| {
                let a = file.line_col(c.span.start);
                let b = file.line_col(c.span.end);
                serde_json::json!({
                    "line": a.line, "col": a.col, "end_line": b.line, "end_col": b.col,
                    "subject": c.subject, "text": c.text,
                })
            })
            .collect();
        let witness = match self.witness.len() {
            0 => serde_json::Value::Null,
            1 if self.kind != Kind::Ambiguous => self.witness[0].to_json(),
            _ => serde_json::Value::Array(self.witness.iter().map(Frame::to_json).collect()),
        };
        serde_json::json!({
            "kind": self.kind.name(),
            "severity": self.severity.to_string(),
            "subjects": self.subjects,
            "message": self.message,
            "file": file.name(),
            "clauses": clauses,
            "witness": witness,
            "confirmed": self.confirmed,
        })
    }

    /// The finding as a diagnostic, for the same rendering as the checker's.
    pub fn diagnostic(&self) -> Diagnostic {
        let mut d = Diagnostic {
            severity: self.severity,
            code: self.kind.name(),
            message: self.message.clone(),
            span: self.span,
            label: Some(self.subjects.join(", ")),
            secondary: Vec::new(),
            help: None,
        };
        for c in &self.clauses {
            if c.span != self.span {
                d = d.with_secondary(c.span, format!("{}: {}", c.subject, c.text));
            }
        }
        if !self.witness.is_empty() {
            let frames: Vec<String> = self
                .witness
                .iter()
                .map(|f| f.to_json().to_string())
                .collect();
            let what = if frames.len() == 1 {
                "witness frame"
            } else {
                "witness trace"
            };
            d = d.with_help(format!(
                "{what} (JSON Lines; replay it with `tscx monitor SPEC --input FILE`):\n{}",
                frames.join("\n")
            ));
        }
        d
    }
}

/// The result of one analysis run.
#[derive(Debug, Default)]
pub struct Analysis {
    /// Every finding of `analyse`, sorted; empty after `analyse_each`, which hands them on.
    pub findings: Vec<Finding>,
    /// Every query, when `Options::emit_smt2` is set.
    pub queries: Vec<Query>,
    /// How many solver queries were run.
    pub query_count: usize,
    /// Queries the solver could not decide, and why: a finding may be missing there.
    pub undecided: Vec<(String, String)>,
    /// Parts of the spec the analysis could not encode, and why.
    pub skipped: Vec<String>,
}

impl Analysis {
    /// Whether a finding is an error (exit code 1).
    pub fn has_errors(&self) -> bool {
        self.findings.iter().any(|f| f.severity == Severity::Error)
    }
}

/// The solver of a plan's facts ([`tscx_plan::Solver`]): the nodes each context implies
/// ([`implied`]) and what comes next after each explanation ([`next_contexts`]), decided
/// with z3 under the default options, for `tscx compile` and for a spec run without a
/// plan.
#[derive(Clone, Copy, Debug, Default)]
pub struct PlanSolver;

impl tscx_plan::Solver for PlanSolver {
    fn facts(&self, model: &tscx_model::Model) -> tscx_plan::Facts {
        let options = Options::default();
        let mut next = vec![Vec::new(); model.explanations.len()];
        for n in next_contexts(model, &options) {
            let to: &mut Vec<usize> = &mut next[n.explanation];
            for j in n.next {
                if !to.contains(&j) {
                    to.push(j);
                }
            }
        }
        tscx_plan::Facts {
            implied: implied(model, &options),
            next,
        }
    }
}
