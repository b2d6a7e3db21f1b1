//! The typed TSC model: the one input of the monitor, the analysis and the renderer.
//!
//! [`load`] parses a `.tsc` file, resolves every name, checks types and linearity, and
//! derives the formula of every node, each clause remembering the element and span it
//! came from. [`eval`] is the reference evaluator: a simple, tree-walking reading of the
//! semantics in docs/semantics.md that the compiled monitors are tested against.

pub mod check;
pub mod eval;
pub mod formula;
pub mod frame;
pub mod layout;
pub mod text;
pub mod units;

use formula::{Formula, Region, Term};
pub use tscx_reporting::{Diagnostic, Severity, SourceFile, Span};
/// The syntax tree's element relations, which the model's element kinds carry.
pub use tscx_syntax::ast;
use tscx_syntax::ast::{OrderRel, SpeedRel};

macro_rules! id {
    ($($name:ident),*) => {$(
        /// An index into one of the model's tables (classes, attributes, roles, …).
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
        pub struct $name(pub usize);
    )*};
}
id!(
    ClassId,
    AttrId,
    RoleId,
    ParamId,
    NodeId,
    SituationId,
    ManoeuvreId,
    ExplanationId
);

/// The role every spec has: the automated vehicle.
pub const EGO: RoleId = RoleId(0);

/// The type of an attribute.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Type {
    /// A real number, SI units.
    Real,
    /// A whole number.
    Int,
    /// A boolean.
    Bool,
    /// A point or vector: x and y.
    Vec2,
}

impl Type {
    /// The type as written: `real`, `int`, `bool`, `vec2`.
    pub fn name(self) -> &'static str {
        match self {
            Type::Real => "real",
            Type::Int => "int",
            Type::Bool => "bool",
            Type::Vec2 => "vec2",
        }
    }
}

/// An attribute of a class.
#[derive(Clone, Debug)]
pub struct Attribute {
    /// Its name.
    pub name: String,
    /// Its type.
    pub ty: Type,
    /// The unit it is declared in, as written.
    pub unit: Option<String>,
    /// Where it is declared.
    pub span: Span,
}

/// A lane of a road class: the band between two line anchors.
#[derive(Clone, Debug)]
pub struct Lane {
    /// Its name (`right`).
    pub name: String,
    /// The line anchor on the lane's right (smaller y).
    pub lo: AttrId,
    /// The line anchor on the lane's left (larger y).
    pub hi: AttrId,
    /// Where it is declared.
    pub span: Span,
}

/// A counting function of a class, such as `inRange(side)`: how many objects of a class
/// are in a lane (chosen by the argument) within a range of this object.
#[derive(Clone, Debug)]
pub struct Function {
    /// Its name.
    pub name: String,
    /// Its parameters' names.
    pub params: Vec<String>,
    /// The class of the objects it counts.
    pub counted: ClassId,
    /// The road whose lanes it looks in.
    pub road: RoleId,
    /// The lane, or the parameter that chooses it.
    pub from: String,
    /// The last lane of the band, when it spans several.
    pub to: Option<String>,
    /// The range along x, from this object.
    pub within: Option<Term>,
    /// Where it is declared.
    pub span: Span,
}

/// A class of the object model.
#[derive(Clone, Debug)]
pub struct Class {
    /// Its name.
    pub name: String,
    /// Its attributes, by `AttrId`.
    pub attrs: Vec<Attribute>,
    /// Its lanes, for road classes.
    pub lanes: Vec<Lane>,
    /// Its counting functions.
    pub functions: Vec<Function>,
    /// Hold in every situation, for every object of the class.
    pub invariants: Vec<(Formula, Span)>,
    /// Where it is declared.
    pub span: Span,
}

impl Class {
    /// The attribute of this name.
    pub fn attr(&self, name: &str) -> Option<AttrId> {
        self.attrs.iter().position(|a| a.name == name).map(AttrId)
    }

    /// The lane of this name.
    pub fn lane(&self, name: &str) -> Option<&Lane> {
        self.lanes.iter().find(|l| l.name == name)
    }
}

/// A role of the spec: an object of a class that charts speak of.
#[derive(Clone, Debug)]
pub struct Role {
    /// Its name (`other`).
    pub name: String,
    /// Its class.
    pub class: ClassId,
    /// Where it is declared.
    pub span: Span,
}

/// A parameter of the spec.
#[derive(Clone, Debug)]
pub struct Param {
    /// Its name.
    pub name: String,
    /// In SI units.
    pub value: f64,
    /// Its value as the spec writes it, SI units.
    pub default: f64,
    /// Its unit, as written.
    pub unit: Option<String>,
    /// Where it is declared.
    pub span: Span,
}

/// How a class is drawn: everything a picture needs, from the spec alone.
#[derive(Clone, Debug, Default)]
pub struct Symbol {
    /// The shape (`car`, `truck`, `road`).
    pub shape: String,
    /// The colour, a name or `#rrggbb`.
    pub colour: String,
    /// Point anchors: name and the `vec2` attribute they are bound to.
    pub anchors: Vec<(String, AttrId)>,
    /// Line anchors: the real attribute and the line style (`solid`, `dashed`).
    pub lines: Vec<(AttrId, String)>,
    /// Visual features bound to boolean attributes: attribute, position, colour.
    pub blobs: Vec<(AttrId, String, String)>,
}

/// How every class and role is drawn.
#[derive(Clone, Debug, Default)]
pub struct SymbolDictionary {
    /// Indexed by class.
    pub classes: Vec<Symbol>,
    /// Indexed by role: a colour overriding the class colour (ego blue, other red).
    pub role_colours: Vec<Option<String>>,
}

/// What an element of a spatial view is, for pictures and messages.
#[derive(Clone, Debug, PartialEq)]
pub enum ElementKind {
    /// Somewhere-box: the object anywhere laterally between the lanes' line anchors.
    In {
        /// The object.
        object: RoleId,
        /// The road.
        road: RoleId,
        /// The first lane.
        from: String,
        /// The last lane.
        to: String,
    },
    /// `a behind b`, `a ahead of b`.
    Order {
        /// The first object.
        a: RoleId,
        /// The relation.
        rel: OrderRel,
        /// The second object.
        b: RoleId,
    },
    /// Distance line along x from `a` to `b`.
    Distance {
        /// From.
        a: RoleId,
        /// To.
        b: RoleId,
        /// How the distance compares with the bound.
        op: formula::CmpOp,
        /// The bound, as written.
        bound: Term,
    },
    /// Nowhere-box: no object of a class in the region.
    Nowhere(Region),
    /// `a faster than b` and its kin.
    Speed {
        /// The first object.
        a: RoleId,
        /// The relation.
        rel: SpeedRel,
        /// The second object.
        b: RoleId,
    },
    /// A constraint on attributes that a picture shows (indicator blobs) or lists.
    Attribute,
    /// Any other formula: listed under the canvas.
    Raw,
}

impl ElementKind {
    /// The element's kind in words, for messages and JSON.
    pub fn name(&self) -> &'static str {
        match self {
            ElementKind::In { .. } => "somewhere-box",
            ElementKind::Order { .. } => "ordering",
            ElementKind::Distance { .. } => "distance line",
            ElementKind::Nowhere(_) => "nowhere-box",
            ElementKind::Speed { .. } => "velocity relation",
            ElementKind::Attribute => "attribute constraint",
            ElementKind::Raw => "raw clause",
        }
    }
}

/// One element of a spatial view and the clause of the node formula it derives.
#[derive(Clone, Debug)]
pub struct Element {
    /// What it is.
    pub kind: ElementKind,
    /// The clause it derives.
    pub clause: Formula,
    /// Where it is written.
    pub span: Span,
}

/// An invariant node: a spatial view whose formula is the conjunction of its elements'
/// clauses, holding over a block of frames of at least `min_duration` seconds.
#[derive(Clone, Debug)]
pub struct Node {
    /// Its name, for named nodes.
    pub name: Option<String>,
    /// What it means, in words.
    pub description: Option<String>,
    /// Its elements.
    pub elements: Vec<Element>,
    /// How long it must hold in a sequence, seconds.
    pub min_duration: f64,
    /// Where it is written.
    pub span: Span,
}

impl Node {
    /// The node formula: the conjunction of its elements' clauses.
    pub fn formula(&self) -> Formula {
        Formula::and(self.elements.iter().map(|e| e.clause.clone()).collect())
    }

    /// The roles it speaks of, ego first.
    pub fn roles(&self) -> Vec<RoleId> {
        let mut out = Vec::new();
        for e in &self.elements {
            e.clause.roles(&mut out);
        }
        out.sort();
        out.dedup();
        out
    }
}

/// A chart: nodes in sequence, alternatives, parallels, negation.
#[derive(Clone, Debug, PartialEq)]
pub enum Chart {
    /// One node.
    Node(NodeId),
    /// The parts one after another (`;`).
    Seq(Vec<Chart>),
    /// One of the parts (`alt`).
    Alt(Vec<Chart>),
    /// Every part over the same frames (`par`).
    Par(Vec<Chart>),
    /// Not the part (`not`).
    Not(Box<Chart>),
}

impl Chart {
    /// The chart's nodes, in order of appearance, appended to `out`.
    pub fn nodes(&self, out: &mut Vec<NodeId>) {
        match self {
            Chart::Node(n) => out.push(*n),
            Chart::Seq(cs) | Chart::Alt(cs) | Chart::Par(cs) => {
                cs.iter().for_each(|c| c.nodes(out))
            }
            Chart::Not(c) => c.nodes(out),
        }
    }
}

/// An abstract traffic situation S_i: a one-node chart used as an explanation context.
#[derive(Clone, Debug)]
pub struct Situation {
    /// Its name (`S1`).
    pub name: String,
    /// What it means, in words.
    pub description: Option<String>,
    /// Its node.
    pub node: NodeId,
    /// Where it is declared.
    pub span: Span,
}

/// A manoeuvre: a chart of what the vehicle does.
#[derive(Clone, Debug)]
pub struct Manoeuvre {
    /// Its name.
    pub name: String,
    /// What it means, in words.
    pub description: Option<String>,
    /// Its chart.
    pub chart: Chart,
    /// Where it is declared.
    pub span: Span,
}

/// E = (S, F_E, F_V).
#[derive(Clone, Debug)]
pub struct Explanation {
    /// Its name.
    pub name: String,
    /// What it explains, in words.
    pub description: Option<String>,
    /// Its context S.
    pub context: SituationId,
    /// F_E: what the vehicle may be expected to do.
    pub expectable: Vec<ManoeuvreId>,
    /// F_V: what it should not do.
    pub unexpectable: Vec<ManoeuvreId>,
    /// Where it is declared.
    pub span: Span,
}

/// A checked spec: the typed object model, nodes, situations, manoeuvres and explanations.
#[derive(Clone, Debug)]
pub struct Model {
    /// The classes, by `ClassId`.
    pub classes: Vec<Class>,
    /// `roles[0]` is ego.
    pub roles: Vec<Role>,
    /// The parameters, by `ParamId`.
    pub params: Vec<Param>,
    /// How classes and roles are drawn.
    pub symbols: SymbolDictionary,
    /// Every node, by `NodeId`.
    pub nodes: Vec<Node>,
    /// The situations (contexts), by `SituationId`.
    pub situations: Vec<Situation>,
    /// The manoeuvres, by `ManoeuvreId`.
    pub manoeuvres: Vec<Manoeuvre>,
    /// The explanations.
    pub explanations: Vec<Explanation>,
    /// The operational design domain, if declared.
    pub domain: Option<NodeId>,
    /// The spec declares that no two contexts overlap.
    pub wellformed: bool,
    /// How roles and manoeuvres are said to a passenger, where the spec says so.
    pub phrases: Vec<Phrase>,
}

/// What a `phrase` is for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PhraseFor {
    /// A role: how the passenger names its object ("the van").
    Role(RoleId),
    /// A manoeuvre: what the car does, as an infinitive phrase ("overtake on the right").
    Manoeuvre(ManoeuvreId),
    /// A context: the situation in one sentence.
    Situation(SituationId),
}

/// `phrase NAME "English" de "Deutsch"`: words that replace the generated ones.
#[derive(Clone, Debug, PartialEq)]
pub struct Phrase {
    /// What it is for.
    pub target: PhraseFor,
    /// The English words.
    pub en: String,
    /// The German words; a role's begin with their article (der, die, das).
    pub de: Option<String>,
    /// Where it is declared.
    pub span: Span,
}

/// The result of loading a spec: the model when there was no error, and every diagnostic.
#[derive(Debug)]
pub struct Checked {
    /// The model, when the spec has no error.
    pub model: Option<Model>,
    /// Every error and warning.
    pub diagnostics: Vec<Diagnostic>,
}

/// Parse and check a spec.
pub fn load(file: &SourceFile) -> Checked {
    let (ast, mut diagnostics) = tscx_syntax::parse(file.text());
    let (model, more) = check::check(&ast);
    diagnostics.extend(more);
    diagnostics.sort_by_key(|d| (d.span.start, d.span.end));
    let ok = !diagnostics.iter().any(Diagnostic::is_error);
    Checked {
        model: if ok { Some(model) } else { None },
        diagnostics,
    }
}

/// A parameter override that does not fit the spec.
#[derive(Debug, Clone, PartialEq)]
pub enum ParamError {
    /// No parameter has this name.
    Unknown {
        /// The name given.
        name: String,
        /// The nearest name, or those there are.
        help: String,
    },
    /// The value is not a finite number.
    NotANumber {
        /// The parameter.
        name: String,
        /// The value given.
        value: String,
    },
}

impl std::fmt::Display for ParamError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ParamError::Unknown { name, help } => write!(f, "unknown parameter `{name}`: {help}"),
            ParamError::NotANumber { name, value } => {
                write!(f, "parameter `{name}`: `{value}` is not a number")
            }
        }
    }
}

impl std::error::Error for ParamError {}

impl Model {
    /// The role of this name.
    pub fn role(&self, name: &str) -> Option<RoleId> {
        self.roles.iter().position(|r| r.name == name).map(RoleId)
    }

    /// The class of this name.
    pub fn class(&self, name: &str) -> Option<ClassId> {
        self.classes
            .iter()
            .position(|c| c.name == name)
            .map(ClassId)
    }

    /// The situation of this name.
    pub fn situation(&self, name: &str) -> Option<SituationId> {
        self.situations
            .iter()
            .position(|s| s.name == name)
            .map(SituationId)
    }

    /// The manoeuvre of this name.
    pub fn manoeuvre(&self, name: &str) -> Option<ManoeuvreId> {
        self.manoeuvres
            .iter()
            .position(|m| m.name == name)
            .map(ManoeuvreId)
    }

    /// Every parameter's value, by `ParamId`.
    pub fn param_values(&self) -> Vec<f64> {
        self.params.iter().map(|p| p.value).collect()
    }

    /// Override a parameter: `--param safe_dist=30` (in the parameter's SI unit).
    pub fn set_param(&mut self, name: &str, value: &str) -> Result<(), ParamError> {
        let Some(p) = self.params.iter_mut().find(|p| p.name == name) else {
            let names: Vec<&str> = self.params.iter().map(|p| p.name.as_str()).collect();
            return Err(ParamError::Unknown {
                name: name.into(),
                help: tscx_reporting::suggestion("parameter", name, names.iter().copied()),
            });
        };
        match value.trim().parse::<f64>() {
            Ok(v) if v.is_finite() => {
                p.value = v;
                Ok(())
            }
            _ => Err(ParamError::NotANumber {
                name: name.into(),
                value: value.into(),
            }),
        }
    }

    /// The roles a chart binds: every role its nodes mention, ego first.
    pub fn chart_roles(&self, chart: &Chart) -> Vec<RoleId> {
        let mut nodes = Vec::new();
        chart.nodes(&mut nodes);
        let mut roles: Vec<RoleId> = nodes.iter().flat_map(|n| self.nodes[n.0].roles()).collect();
        roles.sort();
        roles.dedup();
        roles
    }

    /// The roles an explanation binds: those of its context and of all its manoeuvres,
    /// since manoeuvres inherit the binding of the context that triggered them.
    pub fn explanation_roles(&self, e: &Explanation) -> Vec<RoleId> {
        let mut roles = self.nodes[self.situations[e.context.0].node.0].roles();
        for m in e.expectable.iter().chain(&e.unexpectable) {
            roles.extend(self.chart_roles(&self.manoeuvres[m.0].chart));
        }
        roles.sort();
        roles.dedup();
        roles
    }

    /// The position of a class's objects: its symbol's first point anchor, else a `vec2`
    /// attribute `pos`. Lanes, orderings, distances and pictures all use it.
    pub fn position_anchor(&self, class: ClassId) -> Option<AttrId> {
        let c = &self.classes[class.0];
        self.symbols
            .classes
            .get(class.0)
            .and_then(|s| s.anchors.first())
            .map(|a| a.1)
            .or_else(|| c.attr("pos").filter(|a| c.attrs[a.0].ty == Type::Vec2))
    }

    /// How many nodes the model has.
    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }
}
