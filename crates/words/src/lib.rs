//! Explanations in words, generated from the model's elements: for a passenger, plain
//! full sentences that name objects as people do ("our car", "the other car") with
//! values in their units ("20 m", "80 km/h"); for an engineer, the spec's role names and
//! every parameter with its value; for an assessor, the engineer's sentences each citing
//! the formula it states. English and German.
//!
//! Nothing is written per explanation: a context is its clauses put into words (or the
//! spec's own description of it, in English); a manoeuvre is what it changes against its
//! context ("indicate left and change to the left lane"), found by comparing its nodes
//! with the context's.

mod act;
mod clause;
pub mod names;

use tscx_model::{Model, NodeId, SituationId};

pub use names::{Name, Names};

/// The language of the words.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Lang {
    /// English.
    En,
    /// German.
    De,
}

impl Lang {
    /// `en` or `de`.
    pub fn parse(s: &str) -> Option<Lang> {
        match s {
            "en" => Some(Lang::En),
            "de" => Some(Lang::De),
            _ => None,
        }
    }

    /// Its code, `en` or `de` (espeak-ng's voice names too).
    pub fn code(self) -> &'static str {
        match self {
            Lang::En => "en",
            Lang::De => "de",
        }
    }
}

/// Who reads the words.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Audience {
    /// Someone in the car who has never seen TSC.
    Passenger,
    /// Someone who wrote or reads the spec.
    Engineer,
    /// Someone who checks the explanation against its formulas.
    Assessor,
}

impl Audience {
    /// `passenger`, `engineer` or `assessor`.
    pub fn parse(s: &str) -> Option<Audience> {
        match s {
            "passenger" => Some(Audience::Passenger),
            "engineer" => Some(Audience::Engineer),
            "assessor" => Some(Audience::Assessor),
            _ => None,
        }
    }
}

/// Puts a model's explanations into words.
pub struct Words<'m> {
    model: &'m Model,
    lang: Lang,
    audience: Audience,
    names: Names,
}

/// One explanation in words.
#[derive(Clone, Debug, PartialEq)]
pub struct Explained {
    /// The explanation's name.
    pub name: String,
    /// The situation, as one sentence.
    pub situation: String,
    /// What the car will do next, one phrase per expectable manoeuvre, capitalised
    /// without a full stop ("Indicate left and change to the left lane").
    pub will: Vec<String>,
    /// What it will not do, one phrase per unexpectable manoeuvre.
    pub will_not: Vec<String>,
    /// The whole explanation as sentences.
    pub sentences: Vec<String>,
    /// What is spoken, short enough to be heard before the manoeuvre begins: what the
    /// car will do first ("Indicate left and change to the left lane."); the page shows
    /// the rest.
    pub spoken: String,
}

impl<'m> Words<'m> {
    /// Words for an audience in a language, with the audience's names.
    pub fn new(model: &'m Model, lang: Lang, audience: Audience) -> Words<'m> {
        Words {
            model,
            lang,
            audience,
            names: Names::for_audience(model, audience),
        }
    }

    /// The same with names of its own (objects' labels at run time).
    pub fn with_names(mut self, names: Names) -> Words<'m> {
        self.names = names;
        self
    }

    /// The names in use.
    pub fn names(&self) -> &Names {
        &self.names
    }

    /// A clause as a sentence: capital first letter, full stop.
    pub fn sentence(&self, clause: &str) -> String {
        let mut s = capitalise(clause.trim());
        if !s.ends_with(['.', '!', '?']) {
            s.push('.');
        }
        s
    }

    /// The spec's English description with `ego` replaced by the passenger's name for
    /// it. Other role names are often plain words in prose ("the other vessel", "the
    /// oncoming lane"), so they stay.
    fn described(&self, text: &str) -> String {
        let mut out = String::new();
        let mut word = String::new();
        let flush = |word: &mut String, out: &mut String| {
            if *word == self.model.roles[0].name {
                out.push_str(
                    &self
                        .names
                        .get(tscx_model::RoleId(0))
                        .form(self.lang, names::Case::Nom),
                );
            } else {
                out.push_str(word);
            }
            word.clear();
        };
        for c in text.chars() {
            if c.is_alphanumeric() || c == '_' {
                word.push(c);
            } else {
                flush(&mut word, &mut out);
                out.push(c);
            }
        }
        flush(&mut word, &mut out);
        out
    }

    /// A node's clauses as one clause: objects in the same lane together ("our car and
    /// the other car are in the right lane") for a passenger.
    fn node_sentence(&self, node: NodeId) -> String {
        let n = &self.model.nodes[node.0];
        if self.audience != Audience::Passenger {
            let parts = self.node_clauses(node);
            return clause::join_list(&parts, self.and());
        }
        let mut parts: Vec<String> = Vec::new();
        let mut done = vec![false; n.elements.len()];
        for (i, e) in n.elements.iter().enumerate() {
            if done[i] {
                continue;
            }
            if let tscx_model::ElementKind::In { from, to, .. } = &e.kind {
                let same: Vec<usize> = (i..n.elements.len())
                    .filter(|&j| {
                        !done[j]
                            && matches!(&n.elements[j].kind, tscx_model::ElementKind::In { from: f, to: t, .. } if f == from && t == to)
                    })
                    .collect();
                if same.len() > 1 {
                    let who: Vec<String> = (same.iter())
                        .map(|&j| match &n.elements[j].kind {
                            tscx_model::ElementKind::In { object, .. } => {
                                self.names.get(*object).form(self.lang, names::Case::Nom)
                            }
                            _ => String::new(),
                        })
                        .collect();
                    for j in &same {
                        done[*j] = true;
                    }
                    let lanes = self.lanes(from, to, names::Case::Dat);
                    parts.push(match self.lang {
                        Lang::En => format!("{} are in {lanes}", clause::join_list(&who, "and")),
                        Lang::De => {
                            format!("{} fahren auf {lanes}", clause::join_list(&who, "und"))
                        }
                    });
                    continue;
                }
            }
            done[i] = true;
            parts.push(self.element(e));
        }
        if n.min_duration > 0.0 {
            let d = self.value(n.min_duration, clause::Unit::Seconds);
            parts.push(match self.lang {
                Lang::En => format!("this holds for at least {d}"),
                Lang::De => format!("das gilt mindestens {d} lang"),
            });
        }
        clause::join_list(&parts, self.and())
    }

    fn and(&self) -> &'static str {
        match self.lang {
            Lang::En => "and",
            Lang::De => "und",
        }
    }

    fn or(&self) -> &'static str {
        match self.lang {
            Lang::En => "or",
            Lang::De => "oder",
        }
    }

    /// A context as one sentence: its English description for a passenger where the spec
    /// has one, its clauses otherwise.
    pub fn context(&self, s: SituationId) -> String {
        let sit = &self.model.situations[s.0];
        if self.audience == Audience::Passenger {
            let said = (self.model.phrases.iter())
                .find(|p| p.target == tscx_model::PhraseFor::Situation(s));
            match (said, self.lang) {
                (Some(p), Lang::En) => return self.sentence(&self.described(&p.en)),
                (Some(p), Lang::De) if p.de.is_some() => {
                    return self.sentence(p.de.as_deref().unwrap_or_default())
                }
                _ => {}
            }
        }
        match (&sit.description, self.lang, self.audience) {
            (Some(d), Lang::En, Audience::Passenger) => {
                let d = self.described(d);
                // A description without a verb of its own is a noun phrase: "a pedestrian
                // on a crossing ahead" reads "There is a pedestrian on a crossing ahead".
                if has_finite_verb(&d) {
                    self.sentence(&d)
                } else {
                    self.sentence(&format!("there is {}", lower_first(&d)))
                }
            }
            _ => self.sentence(&self.node_sentence(sit.node)),
        }
    }

    /// An explanation (by its index) in words.
    pub fn explanation(&self, index: usize) -> Explained {
        let e = &self.model.explanations[index];
        let ctx = self.model.situations[e.context.0].node;
        let act = |m: &tscx_model::ManoeuvreId| self.manoeuvre_act(ctx, *m);
        let will: Vec<String> = e.expectable.iter().map(act).collect();
        let will_not: Vec<String> = e.unexpectable.iter().map(act).collect();
        let situation = self.context(e.context);
        let me = self
            .names
            .get(tscx_model::RoleId(0))
            .form(self.lang, names::Case::Nom);
        let (will_s, wont_s) = self.will_sentences(&me, &will, &will_not);
        let mut sentences = Vec::new();
        match self.audience {
            Audience::Passenger => {
                sentences.push(situation.clone());
                sentences.extend(will_s.clone());
                sentences.extend(wont_s.clone());
            }
            Audience::Engineer | Audience::Assessor => {
                let sit = &self.model.situations[e.context.0];
                sentences.push(match self.lang {
                    Lang::En => format!("The context is {}: {}", sit.name, lower_first(&situation)),
                    Lang::De => {
                        format!("Der Kontext ist {}: {}", sit.name, lower_first(&situation))
                    }
                });
                if self.audience == Audience::Assessor {
                    for el in &self.model.nodes[sit.node.0].elements {
                        sentences.push(self.cited(&self.element(el), &el.clause));
                    }
                }
                for (kind, ms) in [(true, &e.expectable), (false, &e.unexpectable)] {
                    for m in ms.iter() {
                        let man = &self.model.manoeuvres[m.0];
                        let how = self.chart_sentence(&man.chart);
                        let verdict = match (self.lang, kind) {
                            (Lang::En, true) => "is expectable",
                            (Lang::En, false) => "is unexpectable",
                            (Lang::De, true) => "ist erwartbar",
                            (Lang::De, false) => "ist nicht erwartbar",
                        };
                        let lead = match self.lang {
                            Lang::En => "the manoeuvre",
                            Lang::De => "das Manöver",
                        };
                        sentences.push(self.sentence(&format!(
                            "{lead} {} {verdict}: {}; {how}",
                            man.name,
                            act(m)
                        )));
                        if self.audience == Audience::Assessor {
                            for n in chart_nodes(&man.chart) {
                                for el in &self.model.nodes[n.0].elements {
                                    sentences.push(self.cited(&self.element(el), &el.clause));
                                }
                            }
                        }
                    }
                }
            }
        }
        let spoken = match will.first() {
            Some(w) => self.sentence(w),
            None => wont_s.join(" "),
        };
        Explained {
            name: e.name.clone(),
            situation,
            will: will.iter().map(|w| capitalise(w)).collect(),
            will_not: will_not.iter().map(|w| capitalise(w)).collect(),
            sentences,
            spoken,
        }
    }

    /// What the page announces at once when the car did what the explanation said it
    /// would not: "Unexpected: our car did not … It chose to … instead."
    pub fn announcement(&self, index: usize, manoeuvre: &str) -> String {
        let e = &self.model.explanations[index];
        let ctx = self.model.situations[e.context.0].node;
        let act = |m: &tscx_model::ManoeuvreId| self.manoeuvre_act(ctx, *m);
        let will: Vec<String> = e.expectable.iter().map(act).collect();
        let done = (self.model.manoeuvres.iter())
            .position(|m| m.name == manoeuvre)
            .map(|i| self.manoeuvre_act(ctx, tscx_model::ManoeuvreId(i)));
        let me = self
            .names
            .get(tscx_model::RoleId(0))
            .form(self.lang, names::Case::Nom);
        let alts = join_alternatives(&will, self.or());
        match (self.lang, done) {
            (Lang::En, Some(d)) => {
                format!("Unexpected: {me} did not {alts}. It chose to {d} instead.")
            }
            (Lang::En, None) => format!("Unexpected: {me} did not {alts}."),
            (Lang::De, Some(d)) => format!(
                "Unerwartet: {} hat nicht wie angekündigt gehandelt. Stattdessen wird es {d}.",
                capitalise(&me)
            ),
            (Lang::De, None) => format!(
                "Unerwartet: {} hat nicht wie angekündigt gehandelt.",
                capitalise(&me)
            ),
        }
    }

    /// What a manoeuvre has the car do, as an infinitive phrase: the spec's `phrase` for
    /// it in this language (for a passenger), or the words generated from its nodes.
    pub fn manoeuvre_act(&self, ctx: NodeId, m: tscx_model::ManoeuvreId) -> String {
        if self.audience == Audience::Passenger {
            let said = self
                .model
                .phrases
                .iter()
                .find(|p| p.target == tscx_model::PhraseFor::Manoeuvre(m));
            match (said, self.lang) {
                (Some(p), Lang::En) => return p.en.clone(),
                (Some(p), Lang::De) if p.de.is_some() => return p.de.clone().unwrap_or_default(),
                _ => {}
            }
        }
        self.act(ctx, &self.model.manoeuvres[m.0].chart)
    }

    /// "Our car will … or …." and "It will not …."
    fn will_sentences(
        &self,
        me: &str,
        will: &[String],
        wont: &[String],
    ) -> (Vec<String>, Vec<String>) {
        let mut a = Vec::new();
        if !will.is_empty() {
            let alts = join_alternatives(will, self.or());
            a.push(self.sentence(&match self.lang {
                Lang::En => format!("{me} will {alts}"),
                Lang::De => format!("{me} wird {alts}"),
            }));
        }
        let mut b = Vec::new();
        if !wont.is_empty() {
            let nots: Vec<String> = wont
                .iter()
                .map(|w| match self.lang {
                    Lang::En => format!("not {w}"),
                    Lang::De => format!("nicht {w}"),
                })
                .collect();
            let pronoun = |g: names::Gender| match g {
                names::Gender::M => "er".to_string(),
                names::Gender::F => "sie".to_string(),
                names::Gender::N => "es".to_string(),
            };
            let it = match (self.lang, self.names.get(tscx_model::RoleId(0))) {
                (Lang::En, _) => "it".to_string(),
                (Lang::De, Name::Person { noun, .. }) => pronoun(noun.gender),
                (
                    Lang::De,
                    Name::Said {
                        de: Some((g, _)), ..
                    },
                ) => pronoun(*g),
                (Lang::De, Name::Said { fallback, .. }) => match &**fallback {
                    Name::Person { noun, .. } => pronoun(noun.gender),
                    _ => "es".to_string(),
                },
                (Lang::De, Name::Role(r)) => r.clone(),
            };
            b.push(self.sentence(&match self.lang {
                Lang::En => format!("{it} will {}", clause::join_list(&nots, "and")),
                Lang::De => format!("{it} wird {}", clause::join_list(&nots, "und")),
            }));
        }
        (a, b)
    }

    /// A clause with the formula it states, for an assessor.
    fn cited(&self, clause: &str, f: &tscx_model::formula::Formula) -> String {
        let formula = self.model.formula_to_string(f);
        match self.lang {
            Lang::En => {
                format!(
                    "{} (formula: {formula})",
                    self.sentence(clause).trim_end_matches('.')
                ) + "."
            }
            Lang::De => {
                format!(
                    "{} (Formel: {formula})",
                    self.sentence(clause).trim_end_matches('.')
                ) + "."
            }
        }
    }

    /// A chart as a clause: "first …, then …".
    pub fn chart_sentence(&self, chart: &tscx_model::Chart) -> String {
        use tscx_model::Chart;
        match chart {
            Chart::Node(n) => match self.lang {
                Lang::En => format!("it holds that {}", self.node_sentence(*n)),
                Lang::De => format!("es gilt: {}", self.node_sentence(*n)),
            },
            Chart::Seq(parts) => {
                let p: Vec<String> = (parts.iter().enumerate())
                    .map(|(i, c)| {
                        let inner = self.chart_sentence(c);
                        match (self.lang, i) {
                            (Lang::En, 0) => format!("first {inner}"),
                            (Lang::En, _) => format!("then {inner}"),
                            (Lang::De, 0) => format!("zuerst {inner}"),
                            (Lang::De, _) => format!("dann {inner}"),
                        }
                    })
                    .collect();
                p.join("; ")
            }
            Chart::Alt(parts) => {
                let p: Vec<String> = parts.iter().map(|c| self.chart_sentence(c)).collect();
                match self.lang {
                    Lang::En => format!("either {}", p.join(", or ")),
                    Lang::De => format!("entweder {}", p.join(", oder ")),
                }
            }
            Chart::Par(parts) => {
                let p: Vec<String> = parts.iter().map(|c| self.chart_sentence(c)).collect();
                match self.lang {
                    Lang::En => p.join(", while at the same time "),
                    Lang::De => p.join(", und zugleich "),
                }
            }
            Chart::Not(c) => match self.lang {
                Lang::En => format!("it does not happen that {}", self.chart_sentence(c)),
                Lang::De => format!("es geschieht nicht: {}", self.chart_sentence(c)),
            },
        }
    }
}

/// Every node of a chart, in order.
fn chart_nodes(c: &tscx_model::Chart) -> Vec<NodeId> {
    let mut out = Vec::new();
    c.nodes(&mut out);
    out.sort_by_key(|n| n.0);
    out.dedup();
    out
}

/// "a, b or c", with the alternatives' own "and"s kept apart by commas.
fn join_alternatives(parts: &[String], or: &str) -> String {
    match parts.len() {
        0 => String::new(),
        1 => parts[0].clone(),
        _ => parts.join(&format!(", {or} ")),
    }
}

/// Whether English prose has a finite verb: a form of "be" or "have", or a word in the
/// third person of a verb the descriptions of traffic use.
fn has_finite_verb(s: &str) -> bool {
    const VERBS: &[&str] = &[
        "is",
        "are",
        "has",
        "have",
        "was",
        "approaches",
        "follows",
        "changes",
        "drives",
        "comes",
        "signals",
        "keeps",
        "moves",
        "stays",
        "passes",
        "overtakes",
        "yields",
        "stops",
        "slows",
        "brakes",
        "turns",
        "crosses",
        "merges",
        "waits",
        "enters",
        "leaves",
        "reaches",
        "closes",
        "indicates",
        "steps",
        "walks",
        "sails",
        "alters",
        "holds",
        "goes",
        "gives",
    ];
    s.split(|c: char| !c.is_alphanumeric())
        .any(|w| VERBS.contains(&w.to_lowercase().as_str()))
}

pub(crate) fn capitalise(s: &str) -> String {
    let mut c = s.chars();
    match c.next() {
        Some(f) => f.to_uppercase().chain(c).collect(),
        None => String::new(),
    }
}

fn lower_first(s: &str) -> String {
    let mut c = s.chars();
    match c.next() {
        Some(f) if c.clone().next().is_some_and(|n| n.is_lowercase()) => {
            f.to_lowercase().chain(c).collect()
        }
        Some(f) => std::iter::once(f).chain(c).collect(),
        None => String::new(),
    }
}
