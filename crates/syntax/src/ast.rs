//! The syntax tree of a `.tsc` file: what the user wrote, with spans, before any name is
//! resolved. The checker in `tscx-model` turns it into the typed model.

use tscx_reporting::Span;

/// A name as written, with its place.
#[derive(Clone, Debug, PartialEq)]
pub struct Ident {
    /// The name.
    pub name: String,
    /// Where it is written.
    pub span: Span,
}

/// A unit as written: `m`, `m/s`, `km/h`.
#[derive(Clone, Debug, PartialEq)]
pub struct Unit {
    /// The unit, or the numerator (`m` of `m/s`).
    pub num: String,
    /// The denominator (`s` of `m/s`).
    pub den: Option<String>,
    /// Where it is written.
    pub span: Span,
}

impl std::fmt::Display for Unit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match &self.den {
            Some(d) => write!(f, "{}/{}", self.num, d),
            None => f.write_str(&self.num),
        }
    }
}

/// A number with an optional unit: `25 m`, `0.5 s`.
#[derive(Clone, Debug, PartialEq)]
pub struct Quantity {
    /// The number as written.
    pub value: f64,
    /// Its unit, if any.
    pub unit: Option<Unit>,
    /// Where it is written.
    pub span: Span,
}

/// A whole `.tsc` file.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct SpecFile {
    /// Its items, in order.
    pub items: Vec<Item>,
}

/// A top-level item.
#[derive(Clone, Debug, PartialEq)]
pub enum Item {
    /// `class Car { … }`
    Class(ClassDecl),
    /// `ego: Car`
    Ego {
        /// The ego vehicle's class.
        class: Ident,
        /// Where the item is written.
        span: Span,
    },
    /// `role other: Car`
    Role {
        /// The role's name.
        name: Ident,
        /// Its class.
        class: Ident,
        /// Where the item is written.
        span: Span,
    },
    /// `param safe_dist = 25 m`
    Param {
        /// The parameter's name.
        name: Ident,
        /// Its value.
        value: Quantity,
        /// Where the item is written.
        span: Span,
    },
    /// `symbols { … }`: the symbol dictionary.
    Symbols(Vec<SymbolEntry>),
    /// `situation S2 "…" { … }`: a one-node chart used as an explanation context.
    Situation(NamedNode),
    /// `node N "…" { … }`: a named node that charts may refer to.
    Node(NamedNode),
    /// `manoeuvre F "…" = chart`
    Manoeuvre(ManoeuvreDecl),
    /// `explanation E "…" { context S expectable … unexpectable … }`
    Explanation(ExplanationDecl),
    /// `domain { … }`: the operational design domain.
    Domain(NodeBody),
    /// `wellformed`: the spec declares that no two contexts overlap.
    WellFormed(Span),
    /// `phrase other "the van" de "der Transporter"`: how a role or a manoeuvre is said
    /// to a passenger, overriding the generated words.
    Phrase {
        /// The role or manoeuvre.
        name: Ident,
        /// The English words.
        en: Ident,
        /// The German words.
        de: Option<Ident>,
        /// Where the item is written.
        span: Span,
    },
}

/// A class declaration.
#[derive(Clone, Debug, PartialEq)]
pub struct ClassDecl {
    /// Its name.
    pub name: Ident,
    /// Its members, in order.
    pub members: Vec<ClassMember>,
    /// Where it is written.
    pub span: Span,
}

/// A member of a class.
#[derive(Clone, Debug, PartialEq)]
pub enum ClassMember {
    /// `yR, yM, yL: real [m]`
    Attr {
        /// The attributes declared together.
        names: Vec<Ident>,
        /// Their type.
        ty: Ident,
        /// Their unit.
        unit: Option<Unit>,
    },
    /// `invariant v >= 0`
    Invariant(Expr),
    /// `lane right = yR .. yM`
    /// The lane's name and its right and left line anchors.
    Lane {
        /// The lane's name.
        name: Ident,
        /// Its right line anchor.
        lo: Ident,
        /// Its left line anchor.
        hi: Ident,
    },
    /// `function inRange(side) = Car in lane side within lca_range`
    Function {
        /// The function's name.
        name: Ident,
        /// Its parameters.
        params: Vec<Ident>,
        /// The region it counts in.
        region: Box<Region>,
        /// Where it is written.
        span: Span,
    },
}

/// A region of the road: the lateral band between the line anchors of one or more lanes,
/// optionally limited along x to a range around an object.
#[derive(Clone, Debug, PartialEq)]
pub struct Region {
    /// The class of the objects in it.
    pub class: Ident,
    /// The road.
    pub road: Ident,
    /// The first lane.
    pub from: Ident,
    /// The last lane, when it spans several.
    pub to: Option<Ident>,
    /// The range along x, and the object it is measured from.
    pub within: Option<(Expr, Option<Ident>)>,
    /// Where it is written.
    pub span: Span,
}

/// An entry of the symbol dictionary.
#[derive(Clone, Debug, PartialEq)]
pub enum SymbolEntry {
    /// `Car { shape car; colour grey; anchor centre at pos; blob indicators_left at front-left yellow }`
    Class {
        /// The class.
        class: Ident,
        /// How it is drawn.
        features: Vec<SymbolFeature>,
    },
    /// `ego blue`
    /// The role and its colour.
    RoleColour {
        /// The role.
        role: Ident,
        /// Its colour.
        colour: Ident,
    },
}

/// One feature of a class's symbol.
#[derive(Clone, Debug, PartialEq)]
pub enum SymbolFeature {
    /// `shape car`
    Shape(Ident),
    /// `colour grey`
    Colour(Ident),
    /// A point anchor bound to a `vec2` attribute.
    Anchor {
        /// The anchor's name.
        name: Ident,
        /// The attribute.
        attr: Ident,
    },
    /// A line anchor bound to a real attribute, drawn solid or dashed.
    Line {
        /// The attribute.
        attr: Ident,
        /// `solid` or `dashed`.
        style: Ident,
    },
    /// A visual feature bound to a boolean attribute.
    Blob {
        /// The attribute.
        attr: Ident,
        /// Where on the symbol (`front-left`).
        at: Ident,
        /// Its colour.
        colour: Option<Ident>,
    },
}

/// A situation or a named node.
#[derive(Clone, Debug, PartialEq)]
pub struct NamedNode {
    /// Its name.
    pub name: Ident,
    /// What it means, in words.
    pub description: Option<String>,
    /// Its elements.
    pub body: NodeBody,
    /// Where it is written.
    pub span: Span,
}

/// The body of a node: its elements and minimum duration.
#[derive(Clone, Debug, PartialEq)]
pub struct NodeBody {
    /// `for at least 2 s`
    pub min_duration: Option<Quantity>,
    /// The elements, in order.
    pub elements: Vec<Element>,
    /// Where it is written.
    pub span: Span,
}

/// How one object's x relates to another's.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OrderRel {
    /// `behind`: smaller x.
    Behind,
    /// `ahead of`: larger x.
    Ahead,
    /// `not behind`.
    NotBehind,
    /// `not ahead of`.
    NotAhead,
}

impl OrderRel {
    /// The relation with its sides swapped: `a behind b` iff `b ahead of a`.
    pub fn flip(self) -> OrderRel {
        match self {
            OrderRel::Behind => OrderRel::Ahead,
            OrderRel::Ahead => OrderRel::Behind,
            OrderRel::NotBehind => OrderRel::NotAhead,
            OrderRel::NotAhead => OrderRel::NotBehind,
        }
    }
}

/// How one object's speed relates to another's.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SpeedRel {
    /// `faster than`.
    Faster,
    /// `slower than`.
    Slower,
    /// `not faster than`.
    NotFaster,
    /// `not slower than`.
    NotSlower,
}

impl SpeedRel {
    /// The relation with its sides swapped: `a faster than b` iff `b slower than a`.
    pub fn flip(self) -> SpeedRel {
        match self {
            SpeedRel::Faster => SpeedRel::Slower,
            SpeedRel::Slower => SpeedRel::Faster,
            SpeedRel::NotFaster => SpeedRel::NotSlower,
            SpeedRel::NotSlower => SpeedRel::NotFaster,
        }
    }
}

/// One element of a node.
#[derive(Clone, Debug, PartialEq)]
pub struct Element {
    /// What it is.
    pub kind: ElementKind,
    /// Where it is written.
    pub span: Span,
}

/// The elements of the visual syntax, and raw clauses.
#[derive(Clone, Debug, PartialEq)]
pub enum ElementKind {
    /// Somewhere-box: `ego in lane right` or `ego in lane right..left`.
    In {
        /// The object.
        object: Ident,
        /// The road.
        road: Ident,
        /// The first lane.
        from: Ident,
        /// The last lane, when it spans several.
        to: Option<Ident>,
    },
    /// `ego behind other`, `ego ahead of other`, `ego not behind other`.
    /// The two objects and how the first relates to the second.
    Order {
        /// The first object.
        a: Ident,
        /// The relation.
        rel: OrderRel,
        /// The second object.
        b: Ident,
    },
    /// Distance line: `distance ego -> other <= 25 m` (along x, from a to b).
    Distance {
        /// From.
        a: Ident,
        /// To.
        b: Ident,
        /// How the distance compares with the bound.
        op: CmpOp,
        /// The bound.
        bound: Expr,
    },
    /// Nowhere-box: `nowhere Car in lane left within lca_range of ego`.
    Nowhere(Region),
    /// `ego faster than other`.
    /// The two objects and how the first's speed relates to the second's.
    Speed {
        /// The first object.
        a: Ident,
        /// The relation.
        rel: SpeedRel,
        /// The second object.
        b: Ident,
    },
    /// Attribute constraint or raw clause: any boolean formula.
    Clause(Expr),
}

/// A manoeuvre declaration.
#[derive(Clone, Debug, PartialEq)]
pub struct ManoeuvreDecl {
    /// Its name.
    pub name: Ident,
    /// What it means, in words.
    pub description: Option<String>,
    /// Its chart.
    pub chart: Chart,
    /// Where it is written.
    pub span: Span,
}

/// A chart as written.
#[derive(Clone, Debug, PartialEq)]
pub enum Chart {
    /// A node written in place.
    Node(NodeBody),
    /// A named node or manoeuvre, by name.
    Ref(Ident),
    /// `a ; b`
    Seq(Vec<Chart>, Span),
    /// `alt { a | b }`
    Alt(Vec<Chart>, Span),
    /// `par { a & b }`
    Par(Vec<Chart>, Span),
    /// `not { a }`
    Not(Box<Chart>, Span),
}

impl Chart {
    /// Where the chart is written.
    pub fn span(&self) -> Span {
        match self {
            Chart::Node(b) => b.span,
            Chart::Ref(i) => i.span,
            Chart::Seq(_, s) | Chart::Alt(_, s) | Chart::Par(_, s) | Chart::Not(_, s) => *s,
        }
    }
}

/// An explanation declaration.
#[derive(Clone, Debug, PartialEq)]
pub struct ExplanationDecl {
    /// Its name.
    pub name: Ident,
    /// What it explains, in words.
    pub description: Option<String>,
    /// Its context (a situation).
    pub context: Option<Ident>,
    /// F_E: the expectable manoeuvres.
    pub expectable: Vec<Ident>,
    /// F_V: the unexpectable manoeuvres.
    pub unexpectable: Vec<Ident>,
    /// Where it is written.
    pub span: Span,
}

/// A comparison.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum CmpOp {
    /// `<`
    Lt,
    /// `<=`, `≤`
    Le,
    /// `=`, `==`
    Eq,
    /// `!=`, `≠`
    Ne,
    /// `>=`, `≥`
    Ge,
    /// `>`
    Gt,
}

impl CmpOp {
    /// The paper's notation.
    pub fn symbol(self) -> &'static str {
        match self {
            CmpOp::Lt => "<",
            CmpOp::Le => "≤",
            CmpOp::Eq => "=",
            CmpOp::Ne => "≠",
            CmpOp::Ge => "≥",
            CmpOp::Gt => ">",
        }
    }

    /// The relation with its sides swapped: `a < b` iff `b > a`.
    pub fn flip(self) -> CmpOp {
        match self {
            CmpOp::Lt => CmpOp::Gt,
            CmpOp::Le => CmpOp::Ge,
            CmpOp::Gt => CmpOp::Lt,
            CmpOp::Ge => CmpOp::Le,
            other => other,
        }
    }

    /// The negated relation: `¬(a < b)` iff `a ≥ b`.
    pub fn negate(self) -> CmpOp {
        match self {
            CmpOp::Lt => CmpOp::Ge,
            CmpOp::Le => CmpOp::Gt,
            CmpOp::Gt => CmpOp::Le,
            CmpOp::Ge => CmpOp::Lt,
            CmpOp::Eq => CmpOp::Ne,
            CmpOp::Ne => CmpOp::Eq,
        }
    }
}

/// A binary operator.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BinOp {
    /// `+`
    Add,
    /// `-`
    Sub,
    /// `*`
    Mul,
    /// `/`
    Div,
    /// `and`, `∧`
    And,
    /// `or`, `∨`
    Or,
    /// `implies`, `→`
    Implies,
}

/// An expression with its place.
#[derive(Clone, Debug, PartialEq)]
pub struct Expr {
    /// What it is.
    pub kind: ExprKind,
    /// Where it is written.
    pub span: Span,
}

/// An expression of a clause.
#[derive(Clone, Debug, PartialEq)]
pub enum ExprKind {
    /// A number, with its unit.
    Number(Quantity),
    /// `true` or `false`.
    Bool(bool),
    /// `∅`: the empty set, compared with a counting function.
    Empty,
    /// `ego.pos.x`, `safe_dist`, `yR`.
    Path(Vec<Ident>),
    /// `ego.inRange(left)`.
    Call {
        /// The object it is called on.
        target: Vec<Ident>,
        /// The function.
        func: Ident,
        /// Its arguments.
        args: Vec<Ident>,
    },
    /// `not e`, `¬e`
    Not(Box<Expr>),
    /// `-e`
    Neg(Box<Expr>),
    /// `a op b`
    Binary(BinOp, Box<Expr>, Box<Expr>),
    /// `a < b`, or a chain `yR < yM < yL` meaning `yR < yM ∧ yM < yL`.
    Compare(Box<Expr>, Vec<(CmpOp, Expr)>),
}
