//! Recursive-descent parser for `.tsc` files.
//!
//! It reports every syntax error of a file in one run: after an error inside a node it
//! resumes at the next element (the next line), after an error elsewhere at the next item.
//! Nesting is bounded ([`MAX_DEPTH`]) so that hostile input cannot overflow the stack.

use crate::ast::*;
use crate::lexer::{lex, Tok, Token};
use tscx_reporting::{Diagnostic, Span};

/// Deepest nesting of parentheses, `not`, and charts the parser accepts.
pub const MAX_DEPTH: usize = 64;

/// Words that begin a top-level item; after an error the parser resumes at the next one.
const ITEM_KEYWORDS: &[&str] = &[
    "class",
    "ego",
    "role",
    "param",
    "symbols",
    "situation",
    "node",
    "manoeuvre",
    "maneuver",
    "explanation",
    "domain",
    "wellformed",
    "phrase",
];

/// Words that cannot name anything: they steer the grammar.
pub const RESERVED: &[&str] = &[
    "class",
    "role",
    "param",
    "symbols",
    "situation",
    "node",
    "manoeuvre",
    "maneuver",
    "explanation",
    "domain",
    "wellformed",
    "phrase",
    "invariant",
    "function",
    "context",
    "expectable",
    "unexpectable",
    "description",
    "in",
    "behind",
    "ahead",
    "of",
    "faster",
    "slower",
    "than",
    "distance",
    "nowhere",
    "within",
    "and",
    "or",
    "not",
    "implies",
    "true",
    "false",
    "alt",
    "par",
    "for",
];

const UNIT_WORDS: &[&str] = &["m", "km", "cm", "mm", "s", "ms", "min", "h", "rad", "deg"];

type PResult<T> = Result<T, ()>;

/// Parse a whole file. The syntax tree holds every item that parsed; the diagnostics hold
/// every syntax error.
pub fn parse(src: &str) -> (SpecFile, Vec<Diagnostic>) {
    let mut p = Parser {
        toks: lex(src),
        pos: 0,
        diags: Vec::new(),
        depth: 0,
    };
    let file = p.file();
    (file, p.diags)
}

struct Parser {
    toks: Vec<Token>,
    pos: usize,
    diags: Vec<Diagnostic>,
    depth: usize,
}

impl Parser {
    fn tok(&self) -> &Tok {
        &self.toks[self.pos].tok
    }

    fn peek(&self, n: usize) -> &Tok {
        let i = (self.pos + n).min(self.toks.len() - 1);
        &self.toks[i].tok
    }

    fn span(&self) -> Span {
        self.toks[self.pos].span
    }

    fn prev_span(&self) -> Span {
        self.toks[self.pos.saturating_sub(1)].span
    }

    fn line_start(&self) -> bool {
        self.toks[self.pos].line_start
    }

    fn bump(&mut self) -> Span {
        let s = self.span();
        if self.pos < self.toks.len() - 1 {
            self.pos += 1;
        }
        s
    }

    fn at_eof(&self) -> bool {
        matches!(self.tok(), Tok::Eof)
    }

    fn is_word(&self, w: &str) -> bool {
        matches!(self.tok(), Tok::Ident(s) if s == w)
    }

    fn peek_word(&self, n: usize, w: &str) -> bool {
        matches!(self.peek(n), Tok::Ident(s) if s == w)
    }

    fn eat(&mut self, t: &Tok) -> bool {
        if self.tok() == t {
            self.bump();
            true
        } else {
            false
        }
    }

    fn eat_word(&mut self, w: &str) -> bool {
        if self.is_word(w) {
            self.bump();
            true
        } else {
            false
        }
    }

    fn error_here(&mut self, expected: &str) {
        let found = self.tok().describe();
        let span = self.span();
        let help = match self.tok() {
            Tok::UnterminatedStr => "close the string with `\"` on the same line".to_string(),
            Tok::Unknown(c) => format!("`{c}` has no meaning in a spec; remove it"),
            _ => format!("write {expected} here"),
        };
        self.diags.push(
            Diagnostic::error(
                "syntax",
                span,
                format!("expected {expected}, found {found}"),
            )
            .with_label(format!("expected {expected}"))
            .with_help(help),
        );
    }

    fn expect(&mut self, t: Tok, what: &str) -> PResult<Span> {
        if self.tok() == &t {
            Ok(self.bump())
        } else {
            self.error_here(what);
            Err(())
        }
    }

    fn expect_word(&mut self, w: &str) -> PResult<Span> {
        if self.is_word(w) {
            Ok(self.bump())
        } else {
            self.error_here(&format!("`{w}`"));
            Err(())
        }
    }

    fn ident(&mut self, what: &str) -> PResult<Ident> {
        match self.tok().clone() {
            Tok::Ident(name) if !RESERVED.contains(&name.as_str()) => {
                let span = self.bump();
                Ok(Ident { name, span })
            }
            Tok::Ident(name) => {
                let span = self.span();
                self.diags.push(
                    Diagnostic::error(
                        "syntax",
                        span,
                        format!("expected {what}, found the keyword `{name}`"),
                    )
                    .with_help(format!("`{name}` is reserved; choose another name")),
                );
                Err(())
            }
            _ => {
                self.error_here(what);
                Err(())
            }
        }
    }

    /// A name that continues an element on the same line: a name on the next line
    /// belongs to the next element, so here it is missing.
    fn ident_on_line(&mut self, what: &str) -> PResult<Ident> {
        if self.line_start() {
            let end = self.prev_span().end as usize;
            self.diags.push(
                Diagnostic::error(
                    "syntax",
                    Span::new(end, end),
                    format!("expected {what} at the end of the line"),
                )
                .with_label(format!("expected {what}"))
                .with_help(format!("complete the element with {what}")),
            );
            return Err(());
        }
        self.ident(what)
    }

    fn enter(&mut self) -> PResult<()> {
        self.depth += 1;
        if self.depth > MAX_DEPTH {
            let span = self.span();
            self.diags.push(
                Diagnostic::error(
                    "too-deep",
                    span,
                    format!("nesting deeper than {MAX_DEPTH} levels"),
                )
                .with_help("split the formula into several clauses or named nodes"),
            );
            self.depth -= 1;
            return Err(());
        }
        Ok(())
    }

    fn leave(&mut self) {
        self.depth -= 1;
    }

    fn at_item_start(&self) -> bool {
        self.line_start()
            && match self.tok() {
                // `ego` also opens elements (`ego in lane right`); only `ego:` is an item.
                Tok::Ident(s) if s == "ego" => matches!(self.peek(1), Tok::Colon),
                Tok::Ident(s) => ITEM_KEYWORDS.contains(&s.as_str()),
                _ => false,
            }
    }

    /// Skip to the next top-level item, always consuming at least one token.
    fn recover_item(&mut self) {
        self.bump();
        while !self.at_eof() && !self.at_item_start() {
            self.bump();
        }
    }

    fn file(&mut self) -> SpecFile {
        let mut items = Vec::new();
        while !self.at_eof() {
            let start = self.pos;
            match self.item() {
                Ok(item) => items.push(item),
                Err(()) => {
                    // Resume at the next item unless the failed one already stopped there.
                    if self.pos == start || !self.at_item_start() {
                        self.recover_item();
                    }
                }
            }
        }
        SpecFile { items }
    }

    fn item(&mut self) -> PResult<Item> {
        let start = self.span();
        let word = match self.tok() {
            Tok::Ident(w) => w.clone(),
            _ => {
                self.error_here(
                    "an item (`class`, `ego`, `role`, `param`, `symbols`, `situation`, `node`, `manoeuvre`, `explanation`, `domain`)",
                );
                return Err(());
            }
        };
        match word.as_str() {
            "class" => self.class().map(Item::Class),
            "ego" if matches!(self.peek(1), Tok::Colon) => {
                self.bump();
                self.bump();
                let class = self.ident("a class name")?;
                Ok(Item::Ego {
                    span: start.to(class.span),
                    class,
                })
            }
            "role" => {
                self.bump();
                let name = self.ident("a role name")?;
                self.expect(Tok::Colon, "`:` and the role's class")?;
                let class = self.ident("a class name")?;
                Ok(Item::Role {
                    span: start.to(class.span),
                    name,
                    class,
                })
            }
            "param" => {
                self.bump();
                let name = self.ident("a parameter name")?;
                self.expect(Tok::Assign, "`=` and the parameter's default value")?;
                let value = self.signed_quantity()?;
                Ok(Item::Param {
                    span: start.to(value.span),
                    name,
                    value,
                })
            }
            "symbols" => self.symbols().map(Item::Symbols),
            "situation" => self.named_node().map(Item::Situation),
            "node" => self.named_node().map(Item::Node),
            "manoeuvre" | "maneuver" => self.manoeuvre().map(Item::Manoeuvre),
            "explanation" => self.explanation().map(Item::Explanation),
            "domain" => {
                self.bump();
                self.node_body().map(Item::Domain)
            }
            "wellformed" => Ok(Item::WellFormed(self.bump())),
            "phrase" => {
                self.bump();
                let name = self.ident("the role or manoeuvre the phrase is for")?;
                let en = self.string("the English words, in quotes")?;
                let mut de = None;
                let mut end = en.span;
                if matches!(self.tok(), Tok::Ident(w) if w == "de") {
                    self.bump();
                    let d = self.string("the German words, in quotes")?;
                    end = d.span;
                    de = Some(d);
                }
                Ok(Item::Phrase {
                    span: start.to(end),
                    name,
                    en,
                    de,
                })
            }
            _ => {
                self.error_here(
                    "an item (`class`, `ego`, `role`, `param`, `symbols`, `situation`, `node`, `manoeuvre`, `explanation`, `domain`, `phrase`)",
                );
                Err(())
            }
        }
    }

    fn signed_quantity(&mut self) -> PResult<Quantity> {
        let start = self.span();
        let neg = self.eat(&Tok::Minus);
        match self.tok().clone() {
            Tok::Number(n) => {
                self.bump();
                let unit = self.literal_unit();
                let end = unit.as_ref().map_or(self.prev_span(), |u| u.span);
                Ok(Quantity {
                    value: if neg { -n } else { n },
                    unit,
                    span: start.to(end),
                })
            }
            _ => {
                self.error_here("a number");
                Err(())
            }
        }
    }

    /// A unit right after a number on the same line: `25 m`, `50 km/h`. A word there
    /// that steers the grammar (`and`, `for`, an item's keyword) is none; any other word
    /// is taken as a unit, so that `50 furlong` is reported as an unknown unit with the
    /// known ones, not as a stray name (nothing else may follow a number directly).
    fn literal_unit(&mut self) -> Option<Unit> {
        match self.tok() {
            Tok::Ident(u)
                if !self.line_start()
                    && (UNIT_WORDS.contains(&u.as_str())
                        || !(RESERVED.contains(&u.as_str())
                            || ITEM_KEYWORDS.contains(&u.as_str()))) => {}
            _ => return None,
        }
        self.unit_body()
    }

    fn unit_body(&mut self) -> Option<Unit> {
        let Tok::Ident(num) = self.tok().clone() else {
            return None;
        };
        let mut span = self.bump();
        let mut den = None;
        if matches!(self.tok(), Tok::Slash) {
            if let Tok::Ident(d) = self.peek(1).clone() {
                self.bump();
                span = span.to(self.bump());
                den = Some(d);
            }
        }
        Some(Unit { num, den, span })
    }

    fn class(&mut self) -> PResult<ClassDecl> {
        let start = self.bump();
        let name = self.ident("a class name")?;
        self.expect(Tok::LBrace, "`{` to open the class")?;
        let mut members = Vec::new();
        loop {
            while self.eat(&Tok::Semi) {}
            if matches!(self.tok(), Tok::RBrace) {
                break;
            }
            if self.at_eof() || self.at_item_start() {
                self.error_here("`}` to close the class");
                return Err(());
            }
            let before = self.pos;
            match self.class_member() {
                Ok(m) => members.push(m),
                Err(()) => self.recover_line(before),
            }
        }
        let end = self.bump();
        Ok(ClassDecl {
            name,
            members,
            span: start.to(end),
        })
    }

    /// Skip the rest of a line inside braces, always making progress.
    fn recover_line(&mut self, before: usize) {
        if self.pos == before {
            self.bump();
        }
        while !self.at_eof() && !self.line_start() && !matches!(self.tok(), Tok::RBrace | Tok::Semi)
        {
            self.bump();
        }
    }

    fn class_member(&mut self) -> PResult<ClassMember> {
        if self.eat_word("invariant") {
            return self.expr().map(ClassMember::Invariant);
        }
        if self.is_word("function") {
            let start = self.bump();
            let name = self.ident("a function name")?;
            self.expect(Tok::LParen, "`(` and the function's parameters")?;
            let mut params = Vec::new();
            if !matches!(self.tok(), Tok::RParen) {
                params.push(self.ident("a parameter name")?);
                while self.eat(&Tok::Comma) {
                    params.push(self.ident("a parameter name")?);
                }
            }
            self.expect(Tok::RParen, "`)`")?;
            self.expect(Tok::Assign, "`=` and the region the function counts")?;
            let region = self.region()?;
            return Ok(ClassMember::Function {
                span: start.to(region.span),
                name,
                params,
                region: Box::new(region),
            });
        }
        if self.is_word("lane")
            && matches!(self.peek(1), Tok::Ident(_))
            && matches!(self.peek(2), Tok::Assign)
        {
            self.bump();
            let name = self.ident("a lane name")?;
            self.bump();
            let lo = self.ident("the line anchor on the lane's right")?;
            self.expect(Tok::DotDot, "`..` between the lane's two line anchors")?;
            let hi = self.ident("the line anchor on the lane's left")?;
            return Ok(ClassMember::Lane { name, lo, hi });
        }
        let mut names = vec![self.ident("an attribute name")?];
        while self.eat(&Tok::Comma) {
            names.push(self.ident("an attribute name")?);
        }
        self.expect(Tok::Colon, "`:` and the attribute's type")?;
        let ty = self.ident("a type (`real`, `int`, `bool`, `vec2`)")?;
        let mut unit = None;
        if self.eat(&Tok::LBracket) {
            unit = self.unit_body();
            if unit.is_none() {
                self.error_here("a unit such as `m` or `m/s`");
                return Err(());
            }
            self.expect(Tok::RBracket, "`]`")?;
        }
        Ok(ClassMember::Attr { names, ty, unit })
    }

    /// `Car in lane left[..right] [within R [of ego]]`
    fn region(&mut self) -> PResult<Region> {
        let class = self.ident_on_line("a class name")?;
        self.expect_word("in")?;
        let road = self.ident_on_line("a road role")?;
        let from = self.ident_on_line("a lane name")?;
        let mut to = None;
        if self.eat(&Tok::DotDot) {
            to = Some(self.ident_on_line("a lane name")?);
        }
        let mut end = to.as_ref().map_or(from.span, |t| t.span);
        let mut within = None;
        if self.eat_word("within") {
            let range = self.additive()?;
            end = range.span;
            let mut of = None;
            if self.eat_word("of") {
                let o = self.ident("a role name")?;
                end = o.span;
                of = Some(o);
            }
            within = Some((range, of));
        }
        Ok(Region {
            span: class.span.to(end),
            class,
            road,
            from,
            to,
            within,
        })
    }

    fn symbols(&mut self) -> PResult<Vec<SymbolEntry>> {
        self.bump();
        self.expect(Tok::LBrace, "`{` to open the symbol dictionary")?;
        let mut entries = Vec::new();
        loop {
            while self.eat(&Tok::Semi) || self.eat(&Tok::Comma) {}
            if matches!(self.tok(), Tok::RBrace) {
                break;
            }
            if self.at_eof() || self.at_item_start() {
                self.error_here("`}` to close the symbol dictionary");
                return Err(());
            }
            let before = self.pos;
            match self.symbol_entry() {
                Ok(e) => entries.push(e),
                Err(()) => self.recover_line(before),
            }
        }
        self.bump();
        Ok(entries)
    }

    /// A quoted string, as an identifier carrying its text and span.
    fn string(&mut self, what: &str) -> PResult<Ident> {
        match self.tok().clone() {
            Tok::Str(s) => {
                let span = self.bump();
                Ok(Ident { name: s, span })
            }
            _ => {
                self.error_here(what);
                Err(())
            }
        }
    }

    fn colour(&mut self) -> PResult<Ident> {
        match self.tok().clone() {
            Tok::Str(s) => {
                let span = self.bump();
                Ok(Ident { name: s, span })
            }
            _ => self.ident("a colour"),
        }
    }

    fn symbol_entry(&mut self) -> PResult<SymbolEntry> {
        let name = self.ident("a class or role name")?;
        if !self.eat(&Tok::LBrace) {
            let colour = self.colour()?;
            return Ok(SymbolEntry::RoleColour { role: name, colour });
        }
        let mut features = Vec::new();
        loop {
            while self.eat(&Tok::Semi) || self.eat(&Tok::Comma) {}
            if self.eat(&Tok::RBrace) {
                break;
            }
            if self.at_eof() || self.at_item_start() {
                self.error_here("`}` to close the symbol");
                return Err(());
            }
            let before = self.pos;
            match self.symbol_feature() {
                Ok(f) => features.push(f),
                Err(()) => self.recover_line(before),
            }
        }
        Ok(SymbolEntry::Class {
            class: name,
            features,
        })
    }

    fn symbol_feature(&mut self) -> PResult<SymbolFeature> {
        let word = match self.tok() {
            Tok::Ident(w) => w.clone(),
            _ => {
                self.error_here("a symbol feature (`shape`, `colour`, `anchor`, `line`, `blob`)");
                return Err(());
            }
        };
        match word.as_str() {
            "shape" => {
                self.bump();
                Ok(SymbolFeature::Shape(
                    self.ident("a shape (`car`, `road`, `box`)")?,
                ))
            }
            "colour" | "color" => {
                self.bump();
                Ok(SymbolFeature::Colour(self.colour()?))
            }
            "anchor" => {
                self.bump();
                let name = self.ident("an anchor name")?;
                self.expect_word("at")?;
                let attr = self.ident("a vec2 attribute")?;
                Ok(SymbolFeature::Anchor { name, attr })
            }
            "line" => {
                self.bump();
                let attr = self.ident("a real attribute")?;
                let style = self.ident("a line style (`solid`, `dashed`)")?;
                Ok(SymbolFeature::Line { attr, style })
            }
            "blob" => {
                self.bump();
                let attr = self.ident("a bool attribute")?;
                self.expect_word("at")?;
                let mut at = self.ident("a position such as `front-left`")?;
                while matches!(self.tok(), Tok::Minus) && matches!(self.peek(1), Tok::Ident(_)) {
                    self.bump();
                    let part = self.ident("a position word")?;
                    at.name = format!("{}-{}", at.name, part.name);
                    at.span = at.span.to(part.span);
                }
                let colour = match self.tok() {
                    Tok::Ident(w)
                        if !["shape", "colour", "color", "anchor", "line", "blob"]
                            .contains(&w.as_str()) =>
                    {
                        Some(self.colour()?)
                    }
                    Tok::Str(_) => Some(self.colour()?),
                    _ => None,
                };
                Ok(SymbolFeature::Blob { attr, at, colour })
            }
            _ => {
                self.error_here("a symbol feature (`shape`, `colour`, `anchor`, `line`, `blob`)");
                Err(())
            }
        }
    }

    fn description(&mut self) -> Option<String> {
        match self.tok().clone() {
            Tok::Str(s) => {
                self.bump();
                Some(s)
            }
            _ => None,
        }
    }

    fn named_node(&mut self) -> PResult<NamedNode> {
        let start = self.bump();
        let name = self.ident("a name")?;
        let description = self.description();
        let body = self.node_body()?;
        Ok(NamedNode {
            span: start.to(body.span),
            name,
            description,
            body,
        })
    }

    /// `[for at least 1 s] { elements }`
    fn node_body(&mut self) -> PResult<NodeBody> {
        let start = self.span();
        let mut min_duration = None;
        if self.eat_word("for") {
            self.expect_word("at")?;
            self.expect_word("least")?;
            min_duration = Some(self.signed_quantity()?);
        }
        self.expect(Tok::LBrace, "`{` to open the node")?;
        let mut elements = Vec::new();
        loop {
            while self.eat(&Tok::Semi) || self.eat(&Tok::Comma) {}
            if matches!(self.tok(), Tok::RBrace) {
                break;
            }
            if self.at_eof() || self.at_item_start() {
                self.error_here("`}` to close the node");
                return Err(());
            }
            let before = self.pos;
            match self.element() {
                Ok(e) => elements.push(e),
                Err(()) => self.recover_line(before),
            }
        }
        let end = self.bump();
        Ok(NodeBody {
            min_duration,
            elements,
            span: start.to(end),
        })
    }

    fn element(&mut self) -> PResult<Element> {
        let start = self.span();
        let kind = if self.eat_word("nowhere") {
            ElementKind::Nowhere(self.region()?)
        } else if self.is_word("distance") && matches!(self.peek(1), Tok::Ident(_)) {
            self.bump();
            let a = self.ident_on_line("a role name")?;
            self.expect(Tok::Arrow, "`->` between the two objects")?;
            let b = self.ident_on_line("a role name")?;
            let op = match self.cmp_op() {
                Some(op) => op,
                None => {
                    self.error_here("a comparison (`<`, `<=`, `>`, `>=`) and the distance bound");
                    return Err(());
                }
            };
            let bound = self.additive()?;
            ElementKind::Distance { a, b, op, bound }
        } else if matches!(self.tok(), Tok::Ident(_)) && self.relation_follows() {
            let a = self.ident("a role name")?;
            if self.eat_word("in") {
                let road = self.ident_on_line("a road role")?;
                let from = self.ident_on_line("a lane name")?;
                let to = if self.eat(&Tok::DotDot) {
                    Some(self.ident_on_line("a lane name")?)
                } else {
                    None
                };
                ElementKind::In {
                    object: a,
                    road,
                    from,
                    to,
                }
            } else {
                let negated = self.eat_word("not");
                if self.is_word("behind") || self.is_word("ahead") {
                    let behind = self.is_word("behind");
                    self.bump();
                    if !behind {
                        self.expect_word("of")?;
                    }
                    let b = self.ident_on_line("a role name")?;
                    let rel = match (behind, negated) {
                        (true, false) => OrderRel::Behind,
                        (false, false) => OrderRel::Ahead,
                        (true, true) => OrderRel::NotBehind,
                        (false, true) => OrderRel::NotAhead,
                    };
                    ElementKind::Order { a, rel, b }
                } else {
                    let faster = self.is_word("faster");
                    self.bump();
                    self.expect_word("than")?;
                    let b = self.ident_on_line("a role name")?;
                    let rel = match (faster, negated) {
                        (true, false) => SpeedRel::Faster,
                        (false, false) => SpeedRel::Slower,
                        (true, true) => SpeedRel::NotFaster,
                        (false, true) => SpeedRel::NotSlower,
                    };
                    ElementKind::Speed { a, rel, b }
                }
            }
        } else {
            ElementKind::Clause(self.expr()?)
        };
        Ok(Element {
            kind,
            span: start.to(self.prev_span()),
        })
    }

    /// After a name: `in`, `behind`, `ahead`, `faster`, `slower`, or `not` and one of those.
    fn relation_follows(&self) -> bool {
        let rel = |n| {
            ["in", "behind", "ahead", "faster", "slower"]
                .iter()
                .any(|w| self.peek_word(n, w))
        };
        rel(1) || (self.peek_word(1, "not") && !self.peek_word(2, "in") && rel(2))
    }

    fn manoeuvre(&mut self) -> PResult<ManoeuvreDecl> {
        let start = self.bump();
        let name = self.ident("a manoeuvre name")?;
        let description = self.description();
        self.expect(Tok::Assign, "`=` and the manoeuvre's chart")?;
        let chart = self.chart()?;
        Ok(ManoeuvreDecl {
            span: start.to(chart.span()),
            name,
            description,
            chart,
        })
    }

    fn chart(&mut self) -> PResult<Chart> {
        self.enter()?;
        let r = self.chart_seq();
        self.leave();
        r
    }

    fn chart_seq(&mut self) -> PResult<Chart> {
        let first = self.chart_unary()?;
        if !matches!(self.tok(), Tok::Semi) {
            return Ok(first);
        }
        let mut parts = vec![first];
        while self.eat(&Tok::Semi) {
            parts.push(self.chart_unary()?);
        }
        let span = parts[0].span().to(parts[parts.len() - 1].span());
        Ok(Chart::Seq(parts, span))
    }

    fn chart_unary(&mut self) -> PResult<Chart> {
        if self.is_word("not") {
            let start = self.bump();
            self.enter()?;
            let inner = self.chart_unary();
            self.leave();
            let inner = inner?;
            let span = start.to(inner.span());
            return Ok(Chart::Not(Box::new(inner), span));
        }
        self.chart_primary()
    }

    fn chart_primary(&mut self) -> PResult<Chart> {
        if self.is_word("node") {
            self.bump();
            return self.node_body().map(Chart::Node);
        }
        for (word, sep, sep_name) in [("alt", Tok::Bar, "`|`"), ("par", Tok::Amp, "`&`")] {
            if self.is_word(word) {
                let start = self.bump();
                self.expect(Tok::LBrace, &format!("`{{` after `{word}`"))?;
                let mut parts = vec![self.chart()?];
                while self.eat(&sep) {
                    parts.push(self.chart()?);
                }
                let end = self.expect(Tok::RBrace, &format!("{sep_name} or `}}`"))?;
                let span = start.to(end);
                return Ok(if word == "alt" {
                    Chart::Alt(parts, span)
                } else {
                    Chart::Par(parts, span)
                });
            }
        }
        if self.eat(&Tok::LParen) {
            let inner = self.chart()?;
            self.expect(Tok::RParen, "`)`")?;
            return Ok(inner);
        }
        self.ident("a chart: `node { … }`, a name, `alt { … }`, `par { … }` or `not`")
            .map(Chart::Ref)
    }

    fn explanation(&mut self) -> PResult<ExplanationDecl> {
        let start = self.bump();
        let name = self.ident("an explanation name")?;
        let mut description = self.description();
        self.expect(Tok::LBrace, "`{` to open the explanation")?;
        let mut context = None;
        let mut expectable = Vec::new();
        let mut unexpectable = Vec::new();
        loop {
            while self.eat(&Tok::Semi) {}
            if matches!(self.tok(), Tok::RBrace) {
                break;
            }
            if self.at_eof() || self.at_item_start() {
                self.error_here("`}` to close the explanation");
                return Err(());
            }
            let before = self.pos;
            let r = if self.eat_word("context") {
                self.ident("a situation name").map(|c| context = Some(c))
            } else if self.eat_word("expectable") {
                self.name_list().map(|l| expectable.extend(l))
            } else if self.eat_word("unexpectable") {
                self.name_list().map(|l| unexpectable.extend(l))
            } else if self.eat_word("description") {
                match self.description() {
                    Some(d) => {
                        description = Some(d);
                        Ok(())
                    }
                    None => {
                        self.error_here("a string");
                        Err(())
                    }
                }
            } else {
                self.error_here("`context`, `expectable`, `unexpectable` or `description`");
                Err(())
            };
            if r.is_err() {
                self.recover_line(before);
            }
        }
        let end = self.bump();
        Ok(ExplanationDecl {
            name,
            description,
            context,
            expectable,
            unexpectable,
            span: start.to(end),
        })
    }

    fn name_list(&mut self) -> PResult<Vec<Ident>> {
        let mut v = vec![self.ident("a manoeuvre name")?];
        while self.eat(&Tok::Comma) {
            v.push(self.ident("a manoeuvre name")?);
        }
        Ok(v)
    }

    // ---- formulas ----

    fn expr(&mut self) -> PResult<Expr> {
        self.enter()?;
        let r = self.implies();
        self.leave();
        r
    }

    fn implies(&mut self) -> PResult<Expr> {
        let lhs = self.or()?;
        if self.eat_word("implies") {
            let rhs = self.expr()?;
            let span = lhs.span.to(rhs.span);
            return Ok(Expr {
                kind: ExprKind::Binary(BinOp::Implies, Box::new(lhs), Box::new(rhs)),
                span,
            });
        }
        Ok(lhs)
    }

    fn or(&mut self) -> PResult<Expr> {
        let mut lhs = self.and()?;
        while self.eat(&Tok::Or) || self.eat_word("or") {
            let rhs = self.and()?;
            let span = lhs.span.to(rhs.span);
            lhs = Expr {
                kind: ExprKind::Binary(BinOp::Or, Box::new(lhs), Box::new(rhs)),
                span,
            };
        }
        Ok(lhs)
    }

    fn and(&mut self) -> PResult<Expr> {
        let mut lhs = self.not()?;
        while self.eat(&Tok::And) || self.eat_word("and") {
            let rhs = self.not()?;
            let span = lhs.span.to(rhs.span);
            lhs = Expr {
                kind: ExprKind::Binary(BinOp::And, Box::new(lhs), Box::new(rhs)),
                span,
            };
        }
        Ok(lhs)
    }

    fn not(&mut self) -> PResult<Expr> {
        if matches!(self.tok(), Tok::Not) || self.is_word("not") {
            let start = self.bump();
            self.enter()?;
            let inner = self.not();
            self.leave();
            let inner = inner?;
            let span = start.to(inner.span);
            return Ok(Expr {
                kind: ExprKind::Not(Box::new(inner)),
                span,
            });
        }
        self.comparison()
    }

    fn cmp_op(&mut self) -> Option<CmpOp> {
        let op = match self.tok() {
            Tok::Lt => CmpOp::Lt,
            Tok::Le => CmpOp::Le,
            Tok::Gt => CmpOp::Gt,
            Tok::Ge => CmpOp::Ge,
            Tok::Eq | Tok::Assign => CmpOp::Eq,
            Tok::Ne => CmpOp::Ne,
            _ => return None,
        };
        self.bump();
        Some(op)
    }

    fn comparison(&mut self) -> PResult<Expr> {
        let first = self.additive()?;
        let mut rest = Vec::new();
        while let Some(op) = self.cmp_op() {
            rest.push((op, self.additive()?));
        }
        if rest.is_empty() {
            return Ok(first);
        }
        let span = first.span.to(rest[rest.len() - 1].1.span);
        Ok(Expr {
            kind: ExprKind::Compare(Box::new(first), rest),
            span,
        })
    }

    fn additive(&mut self) -> PResult<Expr> {
        let mut lhs = self.multiplicative()?;
        loop {
            // A `-` that opens a line starts the next element, not a subtraction.
            let op = match self.tok() {
                Tok::Plus => BinOp::Add,
                Tok::Minus if !self.line_start() => BinOp::Sub,
                _ => break,
            };
            self.bump();
            let rhs = self.multiplicative()?;
            let span = lhs.span.to(rhs.span);
            lhs = Expr {
                kind: ExprKind::Binary(op, Box::new(lhs), Box::new(rhs)),
                span,
            };
        }
        Ok(lhs)
    }

    fn multiplicative(&mut self) -> PResult<Expr> {
        let mut lhs = self.unary()?;
        loop {
            let op = match self.tok() {
                Tok::Star => BinOp::Mul,
                Tok::Slash => BinOp::Div,
                _ => break,
            };
            self.bump();
            let rhs = self.unary()?;
            let span = lhs.span.to(rhs.span);
            lhs = Expr {
                kind: ExprKind::Binary(op, Box::new(lhs), Box::new(rhs)),
                span,
            };
        }
        Ok(lhs)
    }

    fn unary(&mut self) -> PResult<Expr> {
        if matches!(self.tok(), Tok::Minus) {
            let start = self.bump();
            self.enter()?;
            let inner = self.unary();
            self.leave();
            let inner = inner?;
            let span = start.to(inner.span);
            return Ok(Expr {
                kind: ExprKind::Neg(Box::new(inner)),
                span,
            });
        }
        self.primary()
    }

    fn primary(&mut self) -> PResult<Expr> {
        let start = self.span();
        match self.tok().clone() {
            Tok::Number(value) => {
                self.bump();
                let unit = self.literal_unit();
                let span = start.to(self.prev_span());
                Ok(Expr {
                    kind: ExprKind::Number(Quantity { value, unit, span }),
                    span,
                })
            }
            Tok::Empty => {
                self.bump();
                Ok(Expr {
                    kind: ExprKind::Empty,
                    span: start,
                })
            }
            Tok::LParen => {
                self.bump();
                let inner = self.expr()?;
                let end = self.expect(Tok::RParen, "`)`")?;
                Ok(Expr {
                    kind: inner.kind,
                    span: start.to(end),
                })
            }
            Tok::Ident(w) if w == "true" || w == "false" => {
                self.bump();
                Ok(Expr {
                    kind: ExprKind::Bool(w == "true"),
                    span: start,
                })
            }
            Tok::Ident(_) => {
                let mut path = vec![self.ident("a name")?];
                while matches!(self.tok(), Tok::Dot) {
                    self.bump();
                    path.push(self.ident("an attribute name after `.`")?);
                }
                if matches!(self.tok(), Tok::LParen) {
                    self.bump();
                    let mut args = Vec::new();
                    if !matches!(self.tok(), Tok::RParen) {
                        args.push(self.ident("an argument")?);
                        while self.eat(&Tok::Comma) {
                            args.push(self.ident("an argument")?);
                        }
                    }
                    let end = self.expect(Tok::RParen, "`)`")?;
                    let func = path.pop().ok_or(())?;
                    return Ok(Expr {
                        kind: ExprKind::Call {
                            target: path,
                            func,
                            args,
                        },
                        span: start.to(end),
                    });
                }
                let span = start.to(self.prev_span());
                Ok(Expr {
                    kind: ExprKind::Path(path),
                    span,
                })
            }
            _ => {
                self.error_here("a formula (an attribute, a number, `true`, `not`, `(`)");
                Err(())
            }
        }
    }
}
