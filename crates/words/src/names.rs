//! What objects are called: by a passenger, "our car", "the van", "der Transporter";
//! by an engineer, the spec's role names. German nouns carry their gender, so that
//! articles and adjectives agree in every case.

use tscx_model::{Model, RoleId};

use crate::Lang;

/// German grammatical gender.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Gender {
    /// der
    M,
    /// die
    F,
    /// das
    N,
}

/// German grammatical case.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Case {
    /// Subject.
    Nom,
    /// Direct object.
    Acc,
    /// After "hinter", "vor", "mit".
    Dat,
    /// "die Geschwindigkeit des anderen Autos".
    Gen,
}

/// A noun in both languages: English without article, German with its gender.
#[derive(Clone, Debug, PartialEq)]
pub struct Noun {
    /// `car`.
    pub en: String,
    /// `Auto`.
    pub de: String,
    /// Its gender.
    pub gender: Gender,
}

impl Noun {
    /// None of it: "no car", "kein Auto", "keine" for a feminine noun.
    pub fn none(&self, lang: Lang) -> String {
        match (lang, self.gender) {
            (Lang::En, _) => format!("no {}", self.en),
            (Lang::De, Gender::F) => format!("keine {}", self.de),
            (Lang::De, _) => format!("kein {}", self.de),
        }
    }
}

/// Nouns people use for the classes and labels of traffic participants.
const NOUNS: &[(&[&str], &str, &str, Gender)] = &[
    (&["car", "auto", "passengercar"], "car", "Auto", Gender::N),
    (&["vehicle"], "vehicle", "Fahrzeug", Gender::N),
    (&["van", "transporter"], "van", "Transporter", Gender::M),
    (&["truck", "lorry", "lkw"], "truck", "Lkw", Gender::M),
    (&["bus"], "bus", "Bus", Gender::M),
    (
        &["pedestrian", "walker", "person"],
        "pedestrian",
        "Fußgänger",
        Gender::M,
    ),
    (
        &["cyclist", "bicycle", "bike"],
        "cyclist",
        "Radfahrer",
        Gender::M,
    ),
    (
        &["motorcycle", "motorbike"],
        "motorcycle",
        "Motorrad",
        Gender::N,
    ),
    (
        &["emergencyvehicle", "ambulance", "ev", "firetruck", "police"],
        "emergency vehicle",
        "Einsatzfahrzeug",
        Gender::N,
    ),
    (&["vessel", "ship", "boat"], "ship", "Schiff", Gender::N),
    (
        &["crossing", "zebra"],
        "crossing",
        "Fußgängerüberweg",
        Gender::M,
    ),
    (
        &["laneend", "end"],
        "end of the lane",
        "Spurende",
        Gender::N,
    ),
    (
        &["road", "doublelane", "triplelane", "lane"],
        "road",
        "Straße",
        Gender::F,
    ),
];

/// Adjectives a role name may be: English, German stem.
const ADJECTIVES: &[(&str, &str)] = &[
    ("oncoming", "entgegenkommend"),
    ("leading", "vorausfahrend"),
    ("lead", "vorausfahrend"),
    ("following", "folgend"),
    ("merging", "einfädelnd"),
    ("front", "vordere"),
    ("rear", "hintere"),
];

const ORDINALS: &[(&str, &str)] = &[
    ("other", "ander"),
    ("second", "zweit"),
    ("third", "dritt"),
    ("fourth", "viert"),
    ("fifth", "fünft"),
];

/// The noun for a class name or a label: a known word, or the name's words.
pub fn noun(name: &str) -> Noun {
    let key: String = name
        .chars()
        .filter(|c| c.is_alphanumeric())
        .collect::<String>()
        .to_lowercase();
    let key = key.trim_end_matches(|c: char| c.is_ascii_digit());
    for (keys, en, de, g) in NOUNS {
        if keys.contains(&key) {
            return Noun {
                en: en.to_string(),
                de: de.to_string(),
                gender: *g,
            };
        }
    }
    // CamelCase → "camel case"; the German keeps the spec's word, as a neuter noun.
    let mut en = String::new();
    for (i, c) in name.chars().enumerate() {
        if c.is_uppercase() && i > 0 {
            en.push(' ');
        }
        if c == '_' {
            en.push(' ');
        } else {
            en.extend(c.to_lowercase());
        }
    }
    Noun {
        en: en.trim().to_string(),
        de: name.replace('_', " "),
        gender: Gender::N,
    }
}

/// The German article of a singular noun: "unser" (`own`) or the definite one.
fn article(own: bool, g: Gender, case: Case) -> &'static str {
    match (own, g, case) {
        (true, Gender::F, Case::Gen) => "unserer",
        (true, _, Case::Gen) => "unseres",
        (false, Gender::F, Case::Gen) => "der",
        (false, _, Case::Gen) => "des",
        (true, Gender::M, Case::Nom) => "unser",
        (true, Gender::M, Case::Acc) => "unseren",
        (true, Gender::F, Case::Dat) => "unserer",
        (true, Gender::F, _) => "unsere",
        (true, Gender::N, Case::Nom | Case::Acc) => "unser",
        (true, _, Case::Dat) => "unserem",
        (false, Gender::M, Case::Nom) => "der",
        (false, Gender::M, Case::Acc) => "den",
        (false, Gender::F, Case::Dat) => "der",
        (false, Gender::F, _) => "die",
        (false, Gender::N, Case::Nom | Case::Acc) => "das",
        (false, _, Case::Dat) => "dem",
    }
}

/// A German noun in the genitive singular where the case asks for it.
fn genitive(n: &Noun, case: Case) -> String {
    if case != Case::Gen || n.gender == Gender::F {
        return n.de.clone();
    }
    if n.de.ends_with('s') || n.de.ends_with('x') || n.de.ends_with('z') {
        format!("{}es", n.de)
    } else if n.de.chars().last().is_some_and(|c| c.is_uppercase()) {
        // Abbreviations: "des Lkw".
        n.de.clone()
    } else {
        format!("{}s", n.de)
    }
}

/// How one object is called.
#[derive(Clone, Debug, PartialEq)]
pub enum Name {
    /// As the spec calls it (`ego`, `other`): for engineers.
    Role(String),
    /// As a passenger calls it: a noun with "our" or "the" and perhaps an adjective.
    Person {
        /// The noun.
        noun: Noun,
        /// "our car" rather than "the car".
        own: bool,
        /// "other", "oncoming": English, German stem.
        adjective: Option<(String, String)>,
    },
    /// As the spec's `phrase` says: the English words, and the German ones (their
    /// gender from the article, the words after it); without German words, German
    /// speaks of it as `fallback` does.
    Said {
        /// "the van".
        en: String,
        /// (Gender::M, "Transporter") for "der Transporter".
        de: Option<(Gender, String)>,
        /// The generated name, for a language the phrase does not give.
        fallback: Box<Name>,
    },
}

impl Name {
    /// The word on the object's symbol in a picture: no article, "we" for our own car.
    pub fn short(&self, lang: Lang) -> String {
        match self {
            Name::Role(r) => r.clone(),
            Name::Person { own: true, .. } => match lang {
                Lang::En => "we".into(),
                Lang::De => "wir".into(),
            },
            Name::Person { noun, .. } => match lang {
                Lang::En => noun.en.clone(),
                Lang::De => noun.de.clone(),
            },
            Name::Said { en, .. } if lang == Lang::En => {
                en.strip_prefix("the ").unwrap_or(en).to_string()
            }
            Name::Said {
                de: Some((_, rest)),
                ..
            } => rest.clone(),
            Name::Said { fallback, .. } => fallback.short(lang),
        }
    }

    /// The name in a language and case, with its article.
    pub fn form(&self, lang: Lang, case: Case) -> String {
        match self {
            Name::Role(r) => r.clone(),
            Name::Said { en, .. } if lang == Lang::En => en.clone(),
            Name::Said {
                de: Some((g, rest)),
                ..
            } => {
                let det = article(false, *g, case);
                let noun = Noun {
                    en: String::new(),
                    de: rest.clone(),
                    gender: *g,
                };
                format!("{det} {}", genitive(&noun, case))
            }
            Name::Said { fallback, .. } => fallback.form(lang, case),
            Name::Person {
                noun,
                own,
                adjective,
            } => match lang {
                Lang::En => {
                    let det = if *own { "our" } else { "the" };
                    match adjective {
                        Some((a, _)) => format!("{det} {a} {}", noun.en),
                        None => format!("{det} {}", noun.en),
                    }
                }
                Lang::De => {
                    let g = noun.gender;
                    let det = article(*own, g, case);
                    match adjective {
                        Some((_, stem)) => {
                            let ending = match (own, g, case) {
                                (_, _, Case::Dat | Case::Gen) => "en",
                                (_, Gender::M, Case::Acc) => "en",
                                (true, Gender::M, Case::Nom) => "er",
                                (true, Gender::N, _) => "es",
                                _ => "e",
                            };
                            let stem = stem.trim_end_matches('e');
                            format!("{det} {stem}{ending} {}", genitive(noun, case))
                        }
                        None => format!("{det} {}", genitive(noun, case)),
                    }
                }
            },
        }
    }
}

/// The name of every role of a model.
#[derive(Clone, Debug, PartialEq)]
pub struct Names {
    roles: Vec<Name>,
}

impl Names {
    /// The spec's role names.
    pub fn roles(model: &Model) -> Names {
        Names {
            roles: model
                .roles
                .iter()
                .map(|r| Name::Role(r.name.clone()))
                .collect(),
        }
    }

    /// Names a passenger uses: ego is "our …"; the others are named by their class, a
    /// second of the same noun by an adjective its role name gives, or an ordinal.
    pub fn passenger(model: &Model) -> Names {
        let nouns: Vec<Noun> = (model.roles.iter())
            .map(|r| noun(&model.classes[r.class.0].name))
            .collect();
        let mut roles = Vec::new();
        for (i, r) in model.roles.iter().enumerate() {
            if i == 0 {
                roles.push(Name::Person {
                    noun: nouns[0].clone(),
                    own: true,
                    adjective: None,
                });
                continue;
            }
            // How many earlier roles share this noun (ego counts).
            let before = nouns[..i].iter().filter(|n| **n == nouns[i]).count();
            let adjective = if before == 0 {
                None
            } else if let Some((en, de)) = ADJECTIVES.iter().find(|(en, _)| *en == r.name) {
                Some((en.to_string(), de.to_string()))
            } else {
                let k = before.min(ORDINALS.len()) - 1;
                // ego and one other: "the other car"; then "the second car", …
                let k = if nouns[0] == nouns[i] { k } else { k + 1 };
                ORDINALS
                    .get(k)
                    .map(|(en, de)| (en.to_string(), de.to_string()))
            };
            roles.push(Name::Person {
                noun: nouns[i].clone(),
                own: false,
                adjective,
            });
        }
        Names { roles }
    }

    /// The spec's phrases for roles in place of the generated names.
    pub fn with_phrases(mut self, model: &Model) -> Names {
        for p in &model.phrases {
            if let tscx_model::PhraseFor::Role(r) = p.target {
                let de = p.de.as_deref().and_then(|d| {
                    let (article, rest) = d.split_once(' ')?;
                    let g = match article {
                        "der" => Gender::M,
                        "die" => Gender::F,
                        _ => Gender::N,
                    };
                    Some((g, rest.trim().to_string()))
                });
                let fallback = Box::new(self.roles[r.0].clone());
                self.roles[r.0] = Name::Said {
                    en: p.en.clone(),
                    de,
                    fallback,
                };
            }
        }
        self
    }

    /// Names for an audience.
    pub fn for_audience(model: &Model, audience: crate::Audience) -> Names {
        match audience {
            crate::Audience::Passenger => Names::passenger(model).with_phrases(model),
            _ => Names::roles(model),
        }
    }

    /// Call a role by a label (from a mapping, or an object's id, such as `van`): its
    /// noun when the label is one, otherwise the label as a noun.
    pub fn label(&mut self, role: RoleId, label: &str) {
        if role.0 == 0 {
            return;
        }
        if let Some(n) = self.roles.get_mut(role.0) {
            *n = Name::Person {
                noun: noun(label),
                own: false,
                adjective: None,
            };
        }
    }

    /// Call a role by an object's id when the id is a word people use for it (`van`,
    /// `truck`, `ambulance`); other ids (`vehicle_42`) leave the class's noun. Whether
    /// it did.
    pub fn label_if_known(&mut self, role: RoleId, id: &str) -> bool {
        let key: String = id
            .chars()
            .filter(|c| c.is_alphanumeric())
            .collect::<String>()
            .to_lowercase();
        let key = key.trim_end_matches(|c: char| c.is_ascii_digit());
        let known = NOUNS.iter().any(|(keys, ..)| keys.contains(&key));
        // What the spec says wins over what an id suggests.
        let said = matches!(self.roles.get(role.0), Some(Name::Said { .. }));
        if known && role.0 != 0 && !said {
            self.label(role, id);
        }
        known
    }

    /// A role's name.
    pub fn get(&self, role: RoleId) -> &Name {
        &self.roles[role.0]
    }

    /// Whether these are the spec's role names.
    pub fn are_roles(&self) -> bool {
        matches!(self.roles.first(), Some(Name::Role(_)))
    }
}
