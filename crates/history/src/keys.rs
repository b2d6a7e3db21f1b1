//! The key values of a situation: the distances and speeds a context mentions, read from
//! its clauses, and the bands that make two situations similar.
//!
//! A context's distance lines give one key each, the distance from the first object to
//! the second (`distance.ego.other`); its velocity relations and attribute constraints
//! give the numeric attributes they compare (`ego.v`, `other.v`). Two occurrences of an
//! explanation are similar when every banded key falls in the same band: `⌊value /
//! width⌋` agrees. Distances are banded every 10 m and speeds every 5 m/s unless a
//! [`Bands`] entry says otherwise; other keys are recorded but not banded.

use tscx_model::formula::{Comp, Formula, Term, Var};
use tscx_model::layout::{Layout, SlotFrame};
use tscx_model::{ElementKind, Model, RoleId, Type};

/// Default band width of a distance, metres.
pub const DISTANCE_BAND: f64 = 10.0;
/// Default band width of a speed, m/s.
pub const SPEED_BAND: f64 = 5.0;

/// What a key measures, for its default band and its unit.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Measure {
    /// A distance or a position, metres.
    Distance,
    /// A speed, m/s.
    Speed,
    /// Anything else, in the spec's unit.
    Other,
}

/// One key value of an explanation's context: `Σ c·x` over fields of its roles.
#[derive(Clone, Debug)]
pub struct Key {
    /// Its name: `distance.ego.other`, `ego.v`.
    pub name: String,
    /// What it measures.
    pub measure: Measure,
    /// `(coefficient, role, slot within the role's object)`.
    terms: Vec<(f64, RoleId, usize)>,
}

/// The keys of every explanation, by explanation index.
#[derive(Clone, Debug, Default)]
pub struct Keys {
    /// By explanation.
    pub of: Vec<Vec<Key>>,
    /// Role names, by `RoleId`.
    roles: Vec<String>,
}

fn field_name(model: &Model, v: &Var) -> Option<(String, Measure)> {
    let Var::Role(r, f) = v else { return None };
    let class = &model.classes[model.roles[r.0].class.0];
    let attr = &class.attrs[f.attr.0];
    let comp = match f.comp {
        Comp::Whole => "",
        Comp::X => ".x",
        Comp::Y => ".y",
    };
    let measure = match attr.unit.as_deref() {
        Some(u) if u.contains("/s") || u == "km/h" || u == "kn" => Measure::Speed,
        Some("m") | Some("km") | Some("nmi") => Measure::Distance,
        _ => Measure::Other,
    };
    Some((
        format!("{}.{}{comp}", model.roles[r.0].name, attr.name),
        measure,
    ))
}

fn cmp_sides(f: &Formula) -> Option<(&Term, &Term)> {
    match f {
        Formula::Cmp(l, _, r) => Some((l, r)),
        Formula::Not(inner) => cmp_sides(inner),
        _ => None,
    }
}

impl Keys {
    /// The keys of each explanation's context.
    pub fn new(model: &Model, layout: &Layout) -> Keys {
        let params: Vec<f64> = model.params.iter().map(|p| p.value).collect();
        let slot = |r: RoleId, f: &tscx_model::formula::Field| -> usize {
            layout.classes[model.roles[r.0].class.0].slot(f)
        };
        let of = (model.explanations.iter())
            .map(|e| {
                let node = &model.nodes[model.situations[e.context.0].node.0];
                let mut keys: Vec<Key> = Vec::new();
                let mut push = |k: Key| {
                    if !keys.iter().any(|o| o.name == k.name) {
                        keys.push(k);
                    }
                };
                for el in &node.elements {
                    match &el.kind {
                        ElementKind::Distance { a, b, .. } => {
                            let Some((l, r)) = cmp_sides(&el.clause) else {
                                continue;
                            };
                            let lin = Term::Sub(Box::new(l.clone()), Box::new(r.clone()))
                                .linearize(&params);
                            let mut terms: Vec<(f64, RoleId, usize)> = (lin.terms.iter())
                                .filter_map(|(c, v)| match v {
                                    Var::Role(r, f) => Some((*c, *r, slot(*r, f))),
                                    _ => None,
                                })
                                .collect();
                            // The distance from a to b: b's coefficient positive.
                            if terms.iter().any(|(c, r, _)| r == b && *c < 0.0) {
                                for t in &mut terms {
                                    t.0 = -t.0;
                                }
                            }
                            push(Key {
                                name: format!(
                                    "distance.{}.{}",
                                    model.roles[a.0].name, model.roles[b.0].name
                                ),
                                measure: Measure::Distance,
                                terms,
                            });
                        }
                        ElementKind::Speed { .. } | ElementKind::Attribute => {
                            let mut vars = Vec::new();
                            if let Some((l, r)) = cmp_sides(&el.clause) {
                                l.vars(&mut vars);
                                r.vars(&mut vars);
                            }
                            for v in vars {
                                let Var::Role(r, f) = v else { continue };
                                let class = &model.classes[model.roles[r.0].class.0];
                                if class.attrs[f.attr.0].ty == Type::Bool {
                                    continue;
                                }
                                if let Some((name, measure)) = field_name(model, &v) {
                                    push(Key {
                                        name,
                                        measure,
                                        terms: vec![(1.0, r, slot(r, &f))],
                                    });
                                }
                            }
                        }
                        _ => {}
                    }
                }
                keys
            })
            .collect();
        Keys {
            of,
            roles: model.roles.iter().map(|r| r.name.clone()).collect(),
        }
    }

    /// The key values of explanation `e` in `frame` under `binding` (role → object id,
    /// ego excluded): NaN where an object or signal is missing.
    pub fn values(
        &self,
        e: usize,
        frame: &SlotFrame,
        binding: &[(String, String)],
    ) -> Vec<(String, f64)> {
        let object = |r: RoleId| -> Option<usize> {
            if r.0 == 0 {
                return frame.ego;
            }
            let name = self.roles.get(r.0)?;
            let id = &binding.iter().find(|(role, _)| role == name)?.1;
            frame.find(id)
        };
        let Some(keys) = self.of.get(e) else {
            return Vec::new();
        };
        keys.iter()
            .map(|k| {
                let v = k.terms.iter().try_fold(0.0, |acc, &(c, r, s)| {
                    object(r).map(|o| acc + c * frame.slot(o, s))
                });
                (k.name.clone(), v.unwrap_or(f64::NAN))
            })
            .collect()
    }
}

/// Band widths, per key and optionally per explanation: later entries override earlier
/// ones; a width of `None` leaves the key out of the similarity.
#[derive(Clone, Debug, Default)]
pub struct Bands {
    entries: Vec<(Option<String>, String, Option<f64>)>,
}

/// A `--band` entry that cannot be read.
#[derive(Clone, Debug, PartialEq)]
pub struct BandError {
    /// The entry as written.
    pub entry: String,
    /// Why.
    pub message: String,
}

impl Bands {
    /// Add `[EXPLANATION:]KEY=WIDTH` (SI units) or `[EXPLANATION:]KEY=off`.
    pub fn push(&mut self, entry: &str) -> Result<(), BandError> {
        let err = |m: &str| BandError {
            entry: entry.to_string(),
            message: m.to_string(),
        };
        let (lhs, width) = entry
            .split_once('=')
            .ok_or_else(|| err("write [EXPLANATION:]KEY=WIDTH, e.g. distance.ego.other=10"))?;
        let (expl, key) = match lhs.split_once(':') {
            Some((e, k)) => (Some(e.trim().to_string()), k.trim().to_string()),
            None => (None, lhs.trim().to_string()),
        };
        if key.is_empty() || expl.as_deref() == Some("") {
            return Err(err(
                "the key (and the explanation before `:`) must not be empty",
            ));
        }
        let width = match width.trim() {
            "off" => None,
            w => Some(
                w.parse::<f64>()
                    .ok()
                    .filter(|w| w.is_finite() && *w > 0.0)
                    .ok_or_else(|| {
                        err("the width must be a positive number (SI units) or `off`")
                    })?,
            ),
        };
        self.entries.push((expl, key, width));
        Ok(())
    }

    /// Check every entry's explanation and key against the model's.
    pub fn check(&self, model: &Model, keys: &Keys) -> Result<(), BandError> {
        for (expl, key, _) in &self.entries {
            let entry = || {
                format!(
                    "{}{key}",
                    expl.as_ref().map_or(String::new(), |e| format!("{e}:"))
                )
            };
            let scope: Vec<usize> = match expl {
                Some(name) => match model.explanations.iter().position(|e| &e.name == name) {
                    Some(i) => vec![i],
                    None => {
                        let names = model.explanations.iter().map(|e| e.name.as_str());
                        return Err(BandError {
                            entry: entry(),
                            message: format!(
                                "unknown explanation `{name}`: {}",
                                tscx_reporting::suggestion("explanation", name, names)
                            ),
                        });
                    }
                },
                None => (0..model.explanations.len()).collect(),
            };
            if !scope
                .iter()
                .any(|&i| keys.of[i].iter().any(|k| &k.name == key))
            {
                let names: Vec<&str> = (scope.iter())
                    .flat_map(|&i| keys.of[i].iter().map(|k| k.name.as_str()))
                    .collect();
                return Err(BandError {
                    entry: entry(),
                    message: format!(
                        "no key value `{key}` in the context: {}",
                        tscx_reporting::suggestion("key value", key, names.iter().copied())
                    ),
                });
            }
        }
        Ok(())
    }

    /// The band width of a key of an explanation.
    pub fn width(&self, explanation: &str, key: &Key) -> Option<f64> {
        let mut w = match key.measure {
            Measure::Distance => Some(DISTANCE_BAND),
            Measure::Speed => Some(SPEED_BAND),
            Measure::Other => None,
        };
        for (e, k, width) in &self.entries {
            if k == &key.name && e.as_deref().is_none_or(|e| e == explanation) {
                w = *width;
            }
        }
        w
    }

    /// The band signature of key values: `name=band` of each banded key, `;`-separated,
    /// `?` for an unknown value.
    pub fn signature(&self, explanation: &str, keys: &[Key], values: &[(String, f64)]) -> String {
        let mut out = String::new();
        for (k, (_, v)) in keys.iter().zip(values) {
            let Some(w) = self.width(explanation, k) else {
                continue;
            };
            if !out.is_empty() {
                out.push(';');
            }
            out.push_str(&k.name);
            out.push('=');
            if v.is_finite() {
                out.push_str(&((v / w).floor() as i64).to_string());
            } else {
                out.push('?');
            }
        }
        out
    }
}
