//! The words of every explanation, node and manoeuvre of the shipped specs, for every
//! audience in both languages: full sentences with a verb, no formula, no field path, no
//! parameter name without its value; for a passenger, no role name either.

use tscx_model::{Model, SourceFile};
use tscx_words::{Audience, Lang, Words};

fn models() -> Vec<(String, Model)> {
    let mut out: Vec<(String, Model)> = tscx_library::MODELS
        .iter()
        .map(|m| {
            let model = tscx_model::load(&SourceFile::new(m.path, m.spec))
                .model
                .expect("ships checked");
            (m.name.to_string(), model)
        })
        .collect();
    let three = include_str!("../../../examples/three-lane.tsc");
    out.push((
        "three-lane".into(),
        tscx_model::load(&SourceFile::new("three-lane.tsc", three))
            .model
            .expect("checks"),
    ));
    out
}

const VERBS_EN: &[&str] = &[
    " is ",
    " are ",
    " will ",
    " holds ",
    " indicates ",
    " does ",
    " equals ",
    " differs ",
    " happen",
    " approaches ",
    " follows ",
    " changes ",
    " drives ",
    " signals ",
    " comes ",
    " yields",
    " is,",
    " there is ",
];
/// What the spoken form starts with: what the car will do, as an instruction.
const ACTIONS: &[&str] = &[
    "vor",
    "an",
    "in",
    "dicht",
    "beschleunigen",
    "drehen",
    "nach",
    "kurs",
    "pull",
    "let",
    "swerve",
    "speed",
    "indicate",
    "change",
    "move",
    "pass",
    "fall",
    "stay",
    "keep",
    "slow",
    "become",
    "come",
    "be",
    "turn",
    "steer",
    "drive",
    "carry",
    "complete",
    "stop",
    "avoid",
    "not",
    "links",
    "rechts",
    "auf",
    "hinter",
    "mit",
    "so",
    "nicht",
    "den",
    "das",
    "die",
    "der",
    "bis",
    "mindestens",
    "mehr",
    "höchstens",
    "weniger",
    "langsamer",
    "schneller",
    "vermeiden",
    "weiterfahren",
];

const VERBS_DE: &[&str] = &[
    " kommt ",
    " kreuzt ",
    " holt ",
    " folgt ",
    " nähert ",
    " wechselt ",
    " überholt ",
    " will ",
    " ist ",
    " sind ",
    " wird ",
    " gilt",
    " fährt ",
    " fahren ",
    " blinkt ",
    " geschieht ",
];

fn has_verb(s: &str, lang: Lang) -> bool {
    let padded = format!(" {} ", s.replace(['.', ';', ':', ','], " "));
    let verbs = if lang == Lang::En { VERBS_EN } else { VERBS_DE };
    verbs
        .iter()
        .any(|v| padded.contains(v.trim_end_matches(',')) || padded.contains(v))
}

/// A formula or a path shows as operators, dotted fields, or ⊥ and its kin.
fn formula_free(s: &str) -> Result<(), String> {
    for sym in [
        "<", ">", "=", "≤", "≥", "≠", "+", "*", "·", "∧", "∨", "¬", "⊥", "⊤", "∅", "→", "|",
    ] {
        if s.contains(sym) {
            return Err(format!("`{sym}` in {s:?}"));
        }
    }
    let words: Vec<&str> = s
        .split(|c: char| c.is_whitespace() || c == ',' || c == '(' || c == ')')
        .collect();
    for w in words {
        let w = w.trim_end_matches(['.', ';', ':']);
        let b: Vec<char> = w.chars().collect();
        let dotted = (1..b.len().saturating_sub(1))
            .any(|i| b[i] == '.' && b[i - 1].is_alphabetic() && b[i + 1].is_alphabetic());
        if dotted {
            return Err(format!("a field path `{w}` in {s:?}"));
        }
    }
    Ok(())
}

fn words_of(model: &Model, lang: Lang, aud: Audience) -> Vec<String> {
    let w = Words::new(model, lang, aud);
    let mut out = Vec::new();
    for i in 0..model.explanations.len() {
        let e = w.explanation(i);
        out.extend(e.sentences.clone());
        out.push(e.situation.clone());
    }
    for s in 0..model.situations.len() {
        out.push(w.context(tscx_model::SituationId(s)));
    }
    for n in 0..model.nodes.len() {
        out.extend(
            w.node_clauses(tscx_model::NodeId(n))
                .iter()
                .map(|c| w.sentence(c)),
        );
    }
    for m in &model.manoeuvres {
        out.push(w.sentence(&w.chart_sentence(&m.chart)));
    }
    out
}

#[test]
fn every_sentence_has_a_verb_and_no_formula() {
    for (name, model) in models() {
        for lang in [Lang::En, Lang::De] {
            for aud in [Audience::Passenger, Audience::Engineer] {
                for s in words_of(&model, lang, aud) {
                    assert!(
                        s.ends_with('.'),
                        "{name} {lang:?} {aud:?}: not a full sentence: {s:?}"
                    );
                    assert!(
                        s.chars()
                            .next()
                            .is_some_and(|c| c.is_uppercase() || c.is_ascii_digit()),
                        "{name}: {s:?}"
                    );
                    assert!(
                        has_verb(&s, lang),
                        "{name} {lang:?} {aud:?}: no verb in {s:?}"
                    );
                    if let Err(e) = formula_free(&s) {
                        panic!("{name} {lang:?} {aud:?}: {e}");
                    }
                }
            }
        }
    }
}

#[test]
fn the_spoken_form_is_the_first_expectable_manoeuvre_without_formulas() {
    use tscx_model::PhraseFor;
    for (name, model) in models() {
        for lang in [Lang::En, Lang::De] {
            let w = Words::new(&model, lang, Audience::Passenger);
            for (i, e) in model.explanations.iter().enumerate() {
                let x = w.explanation(i);
                // Exactly what the car will do first, as one sentence: the page shows
                // the alternatives and what it will not do.
                let first = x.will.first().expect("an expectable manoeuvre");
                assert_eq!(x.spoken, format!("{first}."), "{name} {lang:?}");
                // The manoeuvre's own words: the spec's phrase where it has one, else
                // an action generated from its chart.
                let m = e.expectable[0];
                let phrase = (model.phrases.iter())
                    .find(|p| p.target == PhraseFor::Manoeuvre(m))
                    .and_then(|p| {
                        if lang == Lang::En {
                            Some(p.en.clone())
                        } else {
                            p.de.clone()
                        }
                    });
                match phrase {
                    Some(p) => {
                        assert_eq!(first.to_lowercase(), p.to_lowercase(), "{name} {lang:?}")
                    }
                    None => {
                        let verb = first.split_whitespace().next().unwrap_or("").to_lowercase();
                        let ends_in_infinitive =
                            (first.split_whitespace().last()).is_some_and(|v| {
                                v.ends_with("en")
                                    || v.ends_with("ln")
                                    || v.ends_with("rn")
                                    || v == "sein"
                            });
                        assert!(
                            ACTIONS.contains(&verb.as_str())
                                && (lang == Lang::En || ends_in_infinitive),
                            "{name} {lang:?}: {first:?} is no action"
                        );
                    }
                }
                if let Err(e) = formula_free(&x.spoken) {
                    panic!("{name} {lang:?}: {e}");
                }
            }
        }
    }
}

#[test]
fn parameters_carry_their_values_and_passengers_see_no_names() {
    for (name, model) in models() {
        for lang in [Lang::En, Lang::De] {
            for s in words_of(&model, lang, Audience::Engineer) {
                for p in &model.params {
                    // Every word that is the parameter's name is followed by its value.
                    let ident = |c: char| c.is_alphanumeric() || c == '_';
                    let mut from = 0;
                    while let Some(i) = s[from..].find(p.name.as_str()).map(|i| i + from) {
                        let end = i + p.name.len();
                        let whole = !s[..i].ends_with(ident) && !s[end..].starts_with(ident);
                        if whole {
                            assert!(
                                s[end..].starts_with(" ("),
                                "{name} {lang:?}: `{}` without its value in {s:?}",
                                p.name
                            );
                        }
                        from = end;
                    }
                }
            }
            for s in words_of(&model, lang, Audience::Passenger) {
                let tokens: Vec<String> = s
                    .split(|c: char| !c.is_alphanumeric() && c != '_')
                    .map(str::to_string)
                    .collect();
                // A spec's own description may use a name as a word ("free within sight",
                // "the oncoming lane").
                let prose = |n: &str| {
                    (model.situations.iter())
                        .filter_map(|x| x.description.as_deref())
                        .any(|d| {
                            d.split(|c: char| !c.is_alphanumeric() && c != '_')
                                .any(|w| w == n)
                        })
                };
                for p in &model.params {
                    if !prose(&p.name) {
                        assert!(
                            !tokens.contains(&p.name),
                            "{name} {lang:?}: parameter `{}` in {s:?}",
                            p.name
                        );
                    }
                }
                for r in &model.roles {
                    // `other` and `lane` are English words too; ids of the spec are what
                    // must not show: role names that are not words of the sentence's language.
                    if ["other", "lane", "end", "crossing"].contains(&r.name.as_str())
                        || prose(&r.name)
                    {
                        continue;
                    }
                    assert!(
                        !tokens.contains(&r.name),
                        "{name} {lang:?}: role `{}` in {s:?}",
                        r.name
                    );
                }
                for c in &model.classes {
                    for a in &c.attrs {
                        if a.name.len() > 1
                            && a.name
                                .chars()
                                .any(|ch| ch.is_uppercase() || ch.is_ascii_digit() || ch == '_')
                        {
                            assert!(
                                !tokens.contains(&a.name),
                                "{name} {lang:?}: anchor `{}` in {s:?}",
                                a.name
                            );
                        }
                    }
                }
            }
        }
    }
}

#[test]
fn the_case_study_reads_as_a_passenger_would_say_it() {
    let (_, model) = models().into_iter().next().expect("overtaking first");
    let approaching = model
        .explanations
        .iter()
        .position(|e| e.name == "approaching")
        .expect("phase 1");
    let en = Words::new(&model, Lang::En, Audience::Passenger).explanation(approaching);
    assert_eq!(en.will[0], "Indicate left and change to the left lane");
    assert_eq!(
        en.situation,
        "Our car approaches a slower car in its lane, more than 25 m ahead; the left lane is free."
    );
    assert_eq!(en.spoken, "Indicate left and change to the left lane.");
    assert!(
        en.sentences[1].starts_with("Our car will indicate left and change to the left lane, or "),
        "{:?}",
        en.sentences
    );
    let de = Words::new(&model, Lang::De, Audience::Passenger).explanation(approaching);
    assert_eq!(de.will[0], "Links blinken und auf die linke Spur wechseln");
    // The spec's German phrase for the context; without it, the clauses in words.
    assert!(
        de.situation
            .starts_with("Unser Auto nähert sich einem langsameren Auto"),
        "{}",
        de.situation
    );
    let generated = tscx_words::Words::new(&model, Lang::De, Audience::Engineer)
        .context(model.explanations[approaching].context);
    assert!(
        generated.contains("fährt auf der rechten Spur, other fährt auf der rechten Spur"),
        "{generated}"
    );
    assert_eq!(de.spoken, "Links blinken und auf die linke Spur wechseln.");
    assert!(
        de.sentences[1].starts_with("Unser Auto wird links blinken"),
        "{:?}",
        de.sentences
    );
    // The engineer's words keep role names and give parameters with their values.
    let eng = Words::new(&model, Lang::En, Audience::Engineer).explanation(approaching);
    assert!(
        eng.sentences[0].contains("lca_range (50 m)"),
        "{:?}",
        eng.sentences
    );
    // The assessor's cite each clause's formula.
    let ass = Words::new(&model, Lang::En, Audience::Assessor).explanation(approaching);
    assert!(
        ass.sentences
            .iter()
            .any(|s| s.contains("(formula: ") && s.contains("ego.pos.x")),
        "{:?}",
        ass.sentences
    );
}

#[test]
fn a_spec_s_phrases_replace_the_generated_words() {
    // Without the case study's own phrase for phase 3's manoeuvre, whose generated words
    // name the other car.
    let case_study: String = include_str!("../../../examples/overtaking.tsc")
        .lines()
        .filter(|l| !l.starts_with("phrase change_complete "))
        .map(|l| format!("{l}\n"))
        .collect();
    let text = format!("{case_study}\nphrase other \"the van\" de \"der Transporter\"\n");
    let model = tscx_model::load(&SourceFile::new("o.tsc", text))
        .model
        .expect("checks");
    let i = model
        .explanations
        .iter()
        .position(|e| e.name == "closing_gap")
        .expect("phase 2");
    let en = Words::new(&model, Lang::En, Audience::Passenger).explanation(i);
    // The manoeuvre's phrase (in examples/overtaking.tsc), and the role's.
    assert_eq!(en.will_not, vec!["Overtake on the right".to_string()]);
    assert!(
        en.sentences
            .iter()
            .any(|s| s == "It will not overtake on the right."),
        "{:?}",
        en.sentences
    );
    let lc = model
        .explanations
        .iter()
        .position(|e| e.name == "lane_change")
        .expect("phase 3");
    let en = Words::new(&model, Lang::En, Audience::Passenger).explanation(lc);
    assert_eq!(
        en.will,
        vec!["Move into the left lane and pass the van".to_string()]
    );
    let de = Words::new(&model, Lang::De, Audience::Passenger).explanation(i);
    let de_lc = Words::new(&model, Lang::De, Audience::Passenger).explanation(lc);
    assert_eq!(
        de_lc.will,
        vec!["Auf die linke Spur fahren und den Transporter überholen".to_string()]
    );
    // The role's German phrase in the dative and the nominative, where the clauses are said.
    let w = Words::new(&model, Lang::De, Audience::Passenger);
    let clauses = w
        .node_clauses(model.situations[model.explanations[i].context.0].node)
        .join("; ");
    assert!(clauses.contains("25 m hinter dem Transporter"), "{clauses}");
    assert!(
        clauses.contains("schneller als der Transporter"),
        "{clauses}"
    );
    assert_eq!(de.will_not, vec!["Rechts überholen".to_string()]);
    // An engineer keeps the spec's names.
    let eng = Words::new(&model, Lang::En, Audience::Engineer).explanation(i);
    assert!(
        eng.sentences[0].contains("ego is at most 25 m behind other"),
        "{:?}",
        eng.sentences
    );
}
