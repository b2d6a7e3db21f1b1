//! The syntax tree of a `.tsc` file: what the user wrote, with spans, before any name is
//! resolved. The checker in `tscx-model` turns it into the typed model.

use tscx_reporting::Span;

#[derive(Clone, Debug, PartialEq)]
pub struct Ident {
    pub name: String,
    pub span: Span,
}

/// A unit as written: `m`, `m/s`, `km/h`.
#[derive(Clone, Debug, PartialEq)]
pub struct Unit {
    pub num: String,
    pub den: Option<String>,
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
    pub value: f64,
    pub unit: Option<Unit>,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq, Default)]
pub struct SpecFile {
    pub items: Vec<Item>,
}

#[derive(Clone, Debug, PartialEq)]
pub enum Item {
    Class(ClassDecl),
    /// `ego: Car`
    Ego {
        class: Ident,
        span: Span,
    },
    /// `role other: Car`
    Role {
        name: Ident,
        class: Ident,
        span: Span,
    },
    /// `param safe_dist = 25 m`
    Param {
        name: Ident,
        value: Quantity,
        span: Span,
    },
    Symbols(Vec<SymbolEntry>),
    /// `situation S2 "…" { … }`: a one-node chart used as an explanation context.
    Situation(NamedNode),
    /// `node N "…" { … }`: a named node that charts may refer to.
    Node(NamedNode),
    /// `manoeuvre F "…" = chart`
    Manoeuvre(ManoeuvreDecl),
    Explanation(ExplanationDecl),
    /// `domain { … }`: the operational design domain.
    Domain(NodeBody),
    /// `wellformed`: the spec declares that no two contexts overlap.
    WellFormed(Span),
}

#[derive(Clone, Debug, PartialEq)]
pub struct ClassDecl {
    pub name: Ident,
    pub members: Vec<ClassMember>,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub enum ClassMember {
    /// `yR, yM, yL: real [m]`
    Attr {
        names: Vec<Ident>,
        ty: Ident,
        unit: Option<Unit>,
    },
    /// `invariant v >= 0`
    Invariant(Expr),
    /// `lane right = yR .. yM`
    Lane { name: Ident, lo: Ident, hi: Ident },
    /// `function inRange(side) = Car in lane side within lca_range`
    Function {
        name: Ident,
        params: Vec<Ident>,
        region: Box<Region>,
        span: Span,
    },
}

/// A region of the road: the lateral band between the line anchors of one or more lanes,
/// optionally limited along x to a range around an object.
#[derive(Clone, Debug, PartialEq)]
pub struct Region {
    pub class: Ident,
    pub road: Ident,
    pub from: Ident,
    pub to: Option<Ident>,
    pub within: Option<(Expr, Option<Ident>)>,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub enum SymbolEntry {
    /// `Car { shape car; colour grey; anchor centre at pos; blob indicators_left at front-left yellow }`
    Class {
        class: Ident,
        features: Vec<SymbolFeature>,
    },
    /// `ego blue`
    RoleColour { role: Ident, colour: Ident },
}

#[derive(Clone, Debug, PartialEq)]
pub enum SymbolFeature {
    Shape(Ident),
    Colour(Ident),
    /// A point anchor bound to a `vec2` attribute.
    Anchor {
        name: Ident,
        attr: Ident,
    },
    /// A line anchor bound to a real attribute, drawn solid or dashed.
    Line {
        attr: Ident,
        style: Ident,
    },
    /// A visual feature bound to a boolean attribute.
    Blob {
        attr: Ident,
        at: Ident,
        colour: Option<Ident>,
    },
}

#[derive(Clone, Debug, PartialEq)]
pub struct NamedNode {
    pub name: Ident,
    pub description: Option<String>,
    pub body: NodeBody,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub struct NodeBody {
    pub min_duration: Option<Quantity>,
    pub elements: Vec<Element>,
    pub span: Span,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OrderRel {
    Behind,
    Ahead,
    NotBehind,
    NotAhead,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SpeedRel {
    Faster,
    Slower,
    NotFaster,
    NotSlower,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Element {
    pub kind: ElementKind,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub enum ElementKind {
    /// Somewhere-box: `ego in lane right` or `ego in lane right..left`.
    In {
        object: Ident,
        road: Ident,
        from: Ident,
        to: Option<Ident>,
    },
    /// `ego behind other`, `ego ahead of other`, `ego not behind other`.
    Order { a: Ident, rel: OrderRel, b: Ident },
    /// Distance line: `distance ego -> other <= 25 m` (along x, from a to b).
    Distance {
        a: Ident,
        b: Ident,
        op: CmpOp,
        bound: Expr,
    },
    /// Nowhere-box: `nowhere Car in lane left within lca_range of ego`.
    Nowhere(Region),
    /// `ego faster than other`.
    Speed { a: Ident, rel: SpeedRel, b: Ident },
    /// Attribute constraint or raw clause: any boolean formula.
    Clause(Expr),
}

#[derive(Clone, Debug, PartialEq)]
pub struct ManoeuvreDecl {
    pub name: Ident,
    pub description: Option<String>,
    pub chart: Chart,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub enum Chart {
    Node(NodeBody),
    Ref(Ident),
    Seq(Vec<Chart>, Span),
    Alt(Vec<Chart>, Span),
    Par(Vec<Chart>, Span),
    Not(Box<Chart>, Span),
}

impl Chart {
    pub fn span(&self) -> Span {
        match self {
            Chart::Node(b) => b.span,
            Chart::Ref(i) => i.span,
            Chart::Seq(_, s) | Chart::Alt(_, s) | Chart::Par(_, s) | Chart::Not(_, s) => *s,
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct ExplanationDecl {
    pub name: Ident,
    pub description: Option<String>,
    pub context: Option<Ident>,
    pub expectable: Vec<Ident>,
    pub unexpectable: Vec<Ident>,
    pub span: Span,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum CmpOp {
    Lt,
    Le,
    Eq,
    Ne,
    Ge,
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

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BinOp {
    Add,
    Sub,
    Mul,
    Div,
    And,
    Or,
    Implies,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Expr {
    pub kind: ExprKind,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub enum ExprKind {
    Number(Quantity),
    Bool(bool),
    /// `∅`: the empty set, compared with a counting function.
    Empty,
    /// `ego.pos.x`, `safe_dist`, `yR`.
    Path(Vec<Ident>),
    /// `ego.inRange(left)`.
    Call {
        target: Vec<Ident>,
        func: Ident,
        args: Vec<Ident>,
    },
    Not(Box<Expr>),
    Neg(Box<Expr>),
    Binary(BinOp, Box<Expr>, Box<Expr>),
    /// `a < b`, or a chain `yR < yM < yL` meaning `yR < yM ∧ yM < yL`.
    Compare(Box<Expr>, Vec<(CmpOp, Expr)>),
}
