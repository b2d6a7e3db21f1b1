//! The command line, from one definition: every option once ([`OPTIONS`]: its names,
//! value and help) and every command once ([`COMMANDS`]: its synopsis, what it does, the
//! options it uses). The parser, `tscx help COMMAND`, the refusal of options a command
//! does not use, the shell completions and the man page are all made from these tables.

use std::ffi::OsString;

use crate::args::{Common, Error, Format, EXIT_OK};

/// One option.
pub struct Opt {
    pub long: &'static str,
    pub short: Option<char>,
    /// The value's placeholder, `None` for a flag.
    pub value: Option<&'static str>,
    /// A valid value, for the tests that parse every option.
    #[cfg_attr(not(test), allow(dead_code))]
    pub example: &'static str,
    pub help: &'static str,
}

/// One command.
pub struct Command {
    pub name: &'static str,
    /// The synopsis lines, without the leading `tscx `.
    pub synopsis: &'static str,
    pub about: &'static str,
    /// Long names of the options it uses (without `--`).
    pub options: &'static [&'static str],
}

const fn opt(
    long: &'static str,
    value: Option<&'static str>,
    example: &'static str,
    help: &'static str,
) -> Opt {
    Opt {
        long,
        short: None,
        value,
        example,
        help,
    }
}

const fn short(o: Opt, c: char) -> Opt {
    Opt {
        short: Some(c),
        ..o
    }
}

pub const OPTIONS: &[Opt] = &[
    opt("param", Some("NAME=VALUE"), "safe_dist=25", "override a parameter of the spec (repeatable)"),
    opt("format", Some("text|json"), "json", "output format: text for people, json (JSON Lines) for programs; tscx history also writes csv"),
    opt("strict", None, "", "overlapping contexts are errors, not warnings"),
    opt("emit-smt2", Some("DIR"), "smt2", "write every solver query as SMT-LIB 2 into DIR"),
    opt("extra-objects", Some("N"), "1", "objects beyond the roles in the coverage check (default 1)"),
    opt("overlap-objects", Some("N"), "1", "also look for contexts that hold at once for N more objects"),
    opt("no-analysis", None, "", "check names and types only; skip the SMT analysis"),
    short(opt("input", Some("FILE|-"), "drive.jsonl", "the frames: JSON Lines, CSV, a ROS 2 bag (.mcap or rosbag2 directory), - for standard input"), 'i'),
    opt("map", Some("MAPPING.toml"), "mapping.toml", "how CSV columns or ROS 2 topics become attributes, and an optional OpenDRIVE map"),
    opt("input-format", Some("jsonl|csv"), "jsonl", "the input's format when its name does not say"),
    opt("events", Some("FILE"), "events.jsonl", "write events to FILE instead of standard output"),
    opt("every-frame", None, "", "a verdict report for every frame, with exact robustness"),
    opt("horizon", Some("S"), "10", "seconds after leaving a context within which its manoeuvre must complete (default 10)"),
    opt("debounce", Some("S"), "0.2", "seconds a context must hold before it is entered"),
    opt("hysteresis", Some("M"), "0.3", "robustness margin a context must lose by before it is left"),
    opt("error", Some("[OBJECT.]ATTR=BOUND"), "pos=0.3", "a measurement error bound: SI units (0.3), relative (2%), both (0.2+2%), or exact/unreliable for a bool; ATTR.x or .y for one component of a vec2; later ones override earlier (repeatable)"),
    opt("look-ahead", Some("S"), "5", "predict, S seconds ahead, the contexts that will hold: predict and withdraw events (0: none)"),
    opt("motion", Some("cv|ca|road"), "ca", "with --look-ahead: extrapolate at constant velocity (cv, the default), constant acceleration (ca), or along the road with lateral motion only while indicating (road)"),
    opt("enter-on", Some("definite|possible"), "possible", "with --error: enter an explanation when its context certainly holds (default) or possibly holds"),
    opt("max-gap", Some("S|none"), "30", "a frame more than S seconds after the last is a bad frame, unless the next one confirms the pause (default 5; none: any gap is taken)"),
    opt("stats", None, "", "frames, events and time per frame at the end"),
    opt("rate", Some("HZ"), "20", "frames per second (simulator), or frames cut at this rate from ROS 2 data"),
    opt("ros2", None, "", "live ROS 2 topics (needs a build with --features ros2)"),
    opt("domain", Some("N"), "0", "ROS_DOMAIN_ID, 0 to 232"),
    opt("discovery", Some("localhost|network"), "localhost", "where DDS discovery reaches (default localhost)"),
    opt("idle", Some("S"), "3", "end after S seconds without a message, once one has come"),
    opt("wait", Some("S"), "10", "seconds to wait for subscribers before publishing"),
    opt("scenario", Some("NAME|FILE.toml"), "overtaking", "a built-in scenario (`tscx library` lists each with its model; the default is overtaking) or a scenario file"),
    opt("duration", Some("S"), "5", "seconds to simulate"),
    opt("seed", Some("N"), "7", "seed of the simulator's noise"),
    short(opt("out", Some("FILE|DIR"), "out", "where to write"), 'o'),
    opt("speed", Some("X"), "2", "times real time"),
    opt("spec", Some("FILE"), "builtin:overtaking", "the spec (or plan) to explain with (default: the library model of --scenario, else the case study)"),
    opt("port", Some("PORT"), "8080", "the dashboard's port (default 8080)"),
    opt("bind", Some("ADDR"), "127.0.0.1", "the dashboard's address (default 127.0.0.1)"),
    opt("headless", None, "", "no server: run as fast as possible and print the summary"),
    opt("report", Some("FILE.html"), "report.html", "also write the drive report"),
    opt("png", None, "", "PNG beside every SVG"),
    opt("margins", None, "", "report, for each pair of contexts and for each context against no context, the smallest measurement error that can confuse them, with a witness pair of frames"),
    opt("jobs", Some("N"), "2", "drives monitored at once (default: the machine's cores)"),
    opt("history", Some("FILE.sqlite"), "history.sqlite", "record the drive into an explanation history (created when missing); enter events then carry their recurrence and presentation"),
    opt("band", Some("[EXPLANATION:]KEY=WIDTH|off"), "distance.ego.other=10", "with --history: the band width of a key value (SI units) that makes two situations similar; off leaves the key out (defaults: distances 10 m, speeds 5 m/s; repeatable)"),
    opt("full-first", Some("N"), "2", "with --history: show an explanation in full the first N times in a similar situation, then short (default 1)"),
    opt("suppress-within", Some("S"), "60", "with --history: do not show an explanation again that repeats within S seconds (default 30)"),
    opt("explanation", Some("NAME"), "overtake", "only this explanation's events"),
    opt("kind", Some("expectable|unexpectable|none"), "unexpectable", "only outcomes of this kind"),
    opt("for", Some("passenger|engineer|assessor"), "passenger", "whose words: plain sentences for a passenger, role names and parameters for an engineer, each clause with its formula for an assessor"),
    opt("lang", Some("en|de"), "de", "the language of the words: English or German"),
    opt("speak", Some("[FILE.wav]"), "phase1.wav", "explain: write the spoken explanation to FILE.wav (espeak-ng); demo: speak each new explanation, and sound an alarm on an unexpectable outcome"),
    opt("emit", Some("plan"), "plan", "what to compile the spec into: plan, the run time's file (the default)"),
    opt("plot", Some("SIGNALS"), "distance,ego.v", "the report's figure: distance and ID.ATTR[.x|.y], comma-separated"),
];

const MONITOR_OPTIONS: &[&str] = &[
    "param",
    "format",
    "input",
    "map",
    "input-format",
    "events",
    "every-frame",
    "horizon",
    "debounce",
    "hysteresis",
    "max-gap",
    "error",
    "enter-on",
    "look-ahead",
    "motion",
    "stats",
    "rate",
    "ros2",
    "domain",
    "discovery",
    "idle",
    "history",
    "band",
    "full-first",
    "suppress-within",
];

/// The commands whose `--speak` names a WAV file to write; on the others it is a switch.
pub const SPEAK_TO_FILE: &[&str] = &["explain"];

pub const COMMANDS: &[Command] = &[
    Command {
        name: "check",
        synopsis: "check SPEC [--param NAME=VALUE]... [--format text|json] [--strict]\n           [--emit-smt2 DIR] [--extra-objects N] [--overlap-objects N] [--no-analysis]\n           [--margins [--error [OBJECT.]ATTR=BOUND]...]",
        about: "Check a spec: names, types, linearity, explanations; then analyse it with the SMT solver: overlapping contexts, vacuous nodes, sequences that need a jump, ambiguous manoeuvres, situations of the domain no context covers, manoeuvres that cannot start from their context, lanes of unordered width; each with a witness or the clauses that contradict each other. Exit 0 clean or warnings only, 1 errors, 2 usage or I/O error.",
        options: &["param", "format", "strict", "emit-smt2", "extra-objects", "overlap-objects", "no-analysis", "margins", "error"],
    },
    Command {
        name: "compile",
        synopsis: "compile SPEC --out FILE.tscp [--emit plan] [--param NAME=VALUE]...",
        about: "Compile a spec once for the run time: its checked model and what the solver decides about it (the nodes each context implies, what comes next after each explanation), in a versioned binary plan. monitor, frames, report, demo and batch take the plan wherever they take a spec, and run it without the solver. A plan is refused when it is damaged, of another tscx version, or its spec has changed since.",
        options: &["param", "out", "emit"],
    },
    Command {
        name: "formulas",
        synopsis: "formulas SPEC [--param NAME=VALUE]... [--format text|json]",
        about: "Print every context and every manoeuvre as a formula in the paper's notation; nodes a context implies are marked.",
        options: &["param", "format"],
    },
    Command {
        name: "monitor",
        synopsis: "monitor SPEC --input FILE|- [--map MAPPING.toml] [--input-format jsonl|csv]\n             [--format jsonl|text] [--events FILE] [--every-frame] [--horizon S]\n             [--debounce S] [--hysteresis M] [--max-gap S] [--stats] [--rate HZ]
             [--param NAME=VALUE]... [--error [OBJECT.]ATTR=BOUND]... [--enter-on definite|possible]\n             [--look-ahead S [--motion cv|ca|road]]\n             [--history FILE.sqlite [--band [EXPLANATION:]KEY=WIDTH]... [--full-first N] [--suppress-within S]]\n     monitor SPEC --ros2 --map MAPPING.toml [--domain N] [--discovery localhost|network] [--idle S]",
        about: "Recognise contexts in a stream of frames; print enter, leave, rebind, uncovered, uncovered_unknown, covered, outcome (expectable, unexpectable, none, with onset and lead time), unknown, invalid_frame and bad_frame events (docs/events.md). JSON Lines frames by default; a .csv input is read through --map, and so is a ROS 2 bag (.mcap or a rosbag2 directory; examples/carla.toml for the CARLA bridge). With --ros2 the frames come from live ROS 2 topics, and every event goes out on /tscx/events (std_msgs/String, the event's JSON).",
        options: MONITOR_OPTIONS,
    },
    Command {
        name: "frames",
        synopsis: "frames SPEC --input FILE|- [--map MAPPING.toml] [--input-format jsonl|csv] [--rate HZ]",
        about: "Print the frames as the monitor sees them, JSON Lines in the frame contract (docs/frames.md): the mapping applied, positions in road coordinates when the mapping names a map.",
        options: &["param", "input", "map", "input-format", "rate"],
    },
    Command {
        name: "simulate",
        synopsis: "simulate --scenario NAME|FILE.toml [--rate 20] [--duration S] [--seed N] --out FILE|-\n     simulate --scenario NAME --ros2 [--speed 1.0] [--wait S] [--domain N] [--discovery localhost|network]",
        about: "Run the embedded overtaking simulator; writes JSON Lines frames, CSV when FILE ends in .csv, a ROS 2 bag of the CARLA bridge's topics when it ends in .mcap. With --ros2 it publishes those topics live instead.",
        options: &["scenario", "rate", "duration", "seed", "out", "ros2", "speed", "wait", "domain", "discovery"],
    },
    Command {
        name: "demo",
        synopsis: "demo [--scenario NAME] [--spec FILE] [--port 8080] [--bind ADDR] [--speed 1.0]\n          [--headless] [--report FILE.html] [--debounce S] [--hysteresis M]\n          [--error [OBJECT.]ATTR=BOUND]... [--enter-on definite|possible] [--look-ahead S]\n          [--history FILE.sqlite [--band [EXPLANATION:]KEY=WIDTH]... [--full-first N] [--suppress-within S]]\n          [--for passenger|engineer] [--lang en|de] [--speak]\n     demo --input FILE [--map MAPPING.toml] [--spec FILE] [--history FILE.sqlite]\n     demo --ros2 --map MAPPING.toml [--spec FILE] [--domain N] [--discovery localhost|network] [--idle S]",
        about: "Simulate at real time × speed, monitor every frame, and serve a live page with the explanations as they appear (http://127.0.0.1:8080/). --headless runs as fast as possible without a server and prints the event summary. --input replays a recording (JSON Lines, CSV or a ROS 2 bag, through --map) on the page, with a scrubber, and with the map's real lanes when the mapping names one.",
        options: &["param", "scenario", "spec", "port", "bind", "speed", "headless", "horizon", "debounce", "hysteresis", "max-gap", "report", "seed", "duration", "rate", "ros2", "map", "domain", "discovery", "idle", "input", "input-format", "error", "enter-on", "look-ahead", "motion", "history", "band", "full-first", "suppress-within", "for", "lang", "speak"],
    },
    Command {
        name: "render",
        synopsis: "render SPEC --out DIR [--png] [--param NAME=VALUE]...",
        about: "Draw every node, chart and explanation as SVG (and PNG), with an index.html gallery.",
        options: &["param", "out", "png"],
    },
    Command {
        name: "explain",
        synopsis: "explain SPEC NAME [--for passenger|engineer|assessor] [--lang en|de] [--speak FILE.wav]\n            [--param NAME=VALUE]...",
        about: "An explanation, manoeuvre, situation or node in words generated from the model: plain sentences for a passenger (\"our car will indicate left and change to the left lane\"), role names and parameters with their values for an engineer (the default), each clause with its formula for an assessor; in English or German. --speak writes the spoken form as a WAV file through espeak-ng.",
        options: &["param", "for", "lang", "speak"],
    },
    Command {
        name: "report",
        synopsis: "report SPEC --input TRACE [--map MAPPING.toml] --out report.html [--plot SIGNALS]\n           [--history FILE.sqlite [--band [EXPLANATION:]KEY=WIDTH]... [--full-first N] [--suppress-within S]]\n           [--for passenger|engineer|assessor] [--lang en|de] [--speak]",
        about: "A self-contained HTML drive report: the paper's evaluation figure, events, outcomes with lead times, uncovered stretches, statistics and the pictures shown.",
        options: &["param", "input", "map", "input-format", "out", "plot", "horizon", "debounce", "hysteresis", "max-gap", "rate", "error", "enter-on", "look-ahead", "motion", "history", "band", "full-first", "suppress-within", "for", "lang", "speak"],
    },
    Command {
        name: "batch",
        synopsis: "batch SPEC INPUT... --out EVENTS.parquet [--map MAPPING.toml]... [--jobs N]\n          [--history FILE.sqlite] [--horizon S] [--debounce S] [--hysteresis M] [--max-gap S]\n          [--rate HZ] [--param NAME=VALUE]...",
        about: "Monitor many drives in parallel (docs/fleet.md): INPUT is a file, a directory (walked) or a glob pattern of JSON Lines, CSV, .mcap bags and rosbag2 directories, mixed. CSV files are read through a CSV mapping and bags through a ROS 2 mapping (give --map for each kind). Writes one Parquet row per event to EVENTS.parquet and one per drive to EVENTS.drives.parquet, in input order whatever --jobs is; shows progress; a drive that fails is reported with its reason and the others go on. Exit 0, or 3 when some drives failed.",
        options: &["param", "map", "out", "jobs", "history", "band", "full-first", "suppress-within", "horizon", "debounce", "hysteresis", "max-gap", "rate"],
    },
    Command {
        name: "history",
        synopsis: "history FILE.sqlite summary [--format text|json|csv]\n     history FILE.sqlite drives [--format text|json|csv]\n     history FILE.sqlite events [--explanation NAME] [--kind expectable|unexpectable|none] [--format text|json|csv]\n     history FILE.sqlite explanation NAME [--format text|json|csv]",
        about: "Ask an explanation history (recorded with --history; docs/history.md): summary gives, per explanation, its occurrences, outcomes, lead-time quantiles and one sentence that generalises over them; drives lists the drives; events lists what was shown, the outcomes and the uncovered stretches; explanation gives one explanation's occurrences by band and one by one.",
        options: &["format", "explanation", "kind"],
    },
    Command {
        name: "library",
        synopsis: "library [--format text|json]",
        about: "The worked explanation models built into tscx (docs/library.md): each one's spec (usable as builtin:NAME), its simulator scenarios, and the outcomes each scenario must give.",
        options: &["format"],
    },
    Command {
        name: "help",
        synopsis: "help [COMMAND]",
        about: "This text, or one command's usage and options.",
        options: &[],
    },
    Command {
        name: "completions",
        synopsis: "completions bash|zsh|fish",
        about: "A completion script for the shell, on standard output.",
        options: &[],
    },
    Command {
        name: "man",
        synopsis: "man",
        about: "The manual page, in roff, on standard output (tscx man > tscx.1).",
        options: &[],
    },
];

const HEAD: &str =
    "tscx — context-aware, ante-hoc explanations of driving behaviour from Traffic Sequence Charts";
const FOOT: &str = "SPEC is a .tsc file, or builtin:NAME for a model of the library (`tscx library`; builtin:overtaking is the paper's case study).";

pub fn command(name: &str) -> Option<&'static Command> {
    COMMANDS.iter().find(|c| c.name == name)
}

pub fn option(long: &str) -> Option<&'static Opt> {
    OPTIONS.iter().find(|o| o.long == long)
}

/// Text wrapped at `width` columns, each line indented.
fn wrap(text: &str, indent: usize, width: usize) -> String {
    let pad = " ".repeat(indent);
    let mut out = String::new();
    let mut line = String::new();
    for word in text.split_whitespace() {
        if !line.is_empty() && indent + line.chars().count() + 1 + word.chars().count() > width {
            out.push_str(&pad);
            out.push_str(&line);
            out.push('\n');
            line.clear();
        }
        if !line.is_empty() {
            line.push(' ');
        }
        line.push_str(word);
    }
    if !line.is_empty() {
        out.push_str(&pad);
        out.push_str(&line);
        out.push('\n');
    }
    out
}

/// A command's synopses, each one line: a line of `synopsis` that does not start with the
/// command's name continues the one before.
fn synopses(c: &Command) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for l in c.synopsis.lines().map(str::trim) {
        match out.last_mut() {
            Some(last) if !l.starts_with(c.name) => {
                last.push(' ');
                last.push_str(l);
            }
            _ => out.push(l.to_string()),
        }
    }
    out
}

fn synopsis(c: &Command) -> String {
    let indent = " ".repeat(c.name.len() + 8);
    c.synopsis
        .lines()
        .map(|l| {
            let l = l.trim();
            if l.starts_with(c.name) {
                format!("  tscx {l}\n")
            } else {
                format!("{indent}{l}\n")
            }
        })
        .collect()
}

/// `tscx --help`: every command's synopsis and what it does.
pub fn usage() -> String {
    let mut s = format!("{HEAD}\n\nUsage:\n");
    for c in COMMANDS {
        s.push_str(&synopsis(c));
        s.push_str(&wrap(c.about, 6, 90));
    }
    s.push('\n');
    s.push_str(FOOT);
    s.push_str("\n`tscx help COMMAND` shows a command's options.\n");
    s
}

/// `tscx help COMMAND`: its synopsis, what it does, and each of its options.
pub fn help(c: &Command) -> String {
    let mut s = format!("Usage:\n{}\n", synopsis(c));
    s.push_str(&wrap(c.about, 2, 90));
    if !c.options.is_empty() {
        s.push_str("\nOptions:\n");
        for name in c.options {
            let Some(o) = option(name) else { continue };
            let mut head = String::from("  ");
            if let Some(ch) = o.short {
                head.push_str(&format!("-{ch}, "));
            }
            head.push_str(&format!("--{}", o.long));
            if let Some(v) = o.value {
                head.push_str(&format!(" {v}"));
            }
            s.push_str(&head);
            s.push('\n');
            s.push_str(&wrap(o.help, 8, 90));
        }
    }
    if c.synopsis.contains("SPEC") {
        s.push('\n');
        s.push_str(FOOT);
        s.push('\n');
    }
    s
}

/// A completion script for bash, zsh or fish.
pub fn completions(shell: &str) -> Result<String, Error> {
    let names: Vec<&str> = COMMANDS.iter().map(|c| c.name).collect();
    let flags = |c: &Command| -> Vec<String> {
        let mut v: Vec<String> = c.options.iter().map(|o| format!("--{o}")).collect();
        v.push("--help".into());
        v
    };
    match shell {
        "bash" => {
            let mut s = String::from("# bash completion for tscx: source it, or put it in ~/.local/share/bash-completion/completions/tscx\n_tscx() {\n  local cur=\"${COMP_WORDS[COMP_CWORD]}\" cmd=\"${COMP_WORDS[1]}\"\n  if [ \"$COMP_CWORD\" -eq 1 ]; then\n");
            s.push_str(&format!("    COMPREPLY=($(compgen -W \"{}\" -- \"$cur\"))\n    return\n  fi\n  case \"$cmd\" in\n", names.join(" ")));
            for c in COMMANDS {
                let words = if c.name == "help" {
                    names.join(" ")
                } else if c.name == "completions" {
                    "bash zsh fish".into()
                } else {
                    flags(c).join(" ")
                };
                s.push_str(&format!("    {}) COMPREPLY=($(compgen -W \"{words}\" -- \"$cur\"))\n       [[ \"$cur\" != -* ]] && COMPREPLY+=($(compgen -f -- \"$cur\")) ;;\n", c.name));
            }
            s.push_str("  esac\n}\ncomplete -F _tscx tscx\n");
            Ok(s)
        }
        "zsh" => {
            let mut s = String::from("#compdef tscx\n# zsh completion for tscx: put it on $fpath as _tscx\n_tscx() {\n  local -a commands\n  commands=(\n");
            for c in COMMANDS {
                let about = c.about.split(". ").next().unwrap_or("").replace('\'', "");
                s.push_str(&format!("    '{}:{}'\n", c.name, about.replace(':', "\\:")));
            }
            s.push_str("  )\n  if (( CURRENT == 2 )); then\n    _describe command commands\n    return\n  fi\n  case $words[2] in\n");
            for c in COMMANDS {
                s.push_str(&format!("    {})\n      _arguments", c.name));
                for name in c.options {
                    let Some(o) = option(name) else { continue };
                    let help = o.help.replace(['\'', '[', ']', ':'], " ");
                    let value = if o.value.is_some() {
                        ":value:_files"
                    } else {
                        ""
                    };
                    s.push_str(&format!(" \\\n        '--{}[{help}]{value}'", o.long));
                }
                s.push_str(" \\\n        '*:file:_files' ;;\n");
            }
            s.push_str("  esac\n}\n_tscx \"$@\"\n");
            Ok(s)
        }
        "fish" => {
            let mut s = String::from("# fish completion for tscx: put it in ~/.config/fish/completions/tscx.fish\ncomplete -c tscx -f\n");
            for c in COMMANDS {
                let about = c
                    .about
                    .split(". ")
                    .next()
                    .unwrap_or("")
                    .replace('\'', "\\'");
                s.push_str(&format!(
                    "complete -c tscx -n __fish_use_subcommand -a {} -d '{about}'\n",
                    c.name
                ));
                for name in c.options {
                    let Some(o) = option(name) else { continue };
                    let help = o.help.replace('\'', "\\'");
                    let r = if o.value.is_some() { " -r -F" } else { "" };
                    let sh = o.short.map(|ch| format!(" -s {ch}")).unwrap_or_default();
                    s.push_str(&format!("complete -c tscx -n '__fish_seen_subcommand_from {}' -l {}{sh}{r} -d '{help}'\n", c.name, o.long));
                }
            }
            Ok(s)
        }
        other => Err(format!("completions for `{other}`: use bash, zsh or fish").into()),
    }
}

/// Text for roff: backslashes and leading dots and quotes escaped, dashes as minus signs.
fn roff(s: &str) -> String {
    let s = s.replace('\\', "\\e").replace('-', "\\-");
    s.lines()
        .map(|l| {
            if l.starts_with('.') || l.starts_with('\'') {
                format!("\\&{l}")
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// The manual page, tscx(1), in roff.
pub fn man() -> String {
    let mut s = format!(
        ".TH TSCX 1 \"\" \"tscx {}\" \"User Commands\"\n.SH NAME\ntscx \\- {}\n.SH SYNOPSIS\n",
        env!("CARGO_PKG_VERSION"),
        roff(HEAD.trim_start_matches("tscx — "))
    );
    for c in COMMANDS {
        for l in synopses(c) {
            s.push_str(&format!(".B tscx\n{}\n.br\n", roff(&l)));
        }
    }
    s.push_str(".SH COMMANDS\n");
    for c in COMMANDS {
        s.push_str(&format!(".SS {}\n", c.name));
        for l in synopses(c) {
            s.push_str(&format!(".B tscx {}\n.br\n", roff(&l)));
        }
        s.push_str(&format!(".PP\n{}\n", roff(c.about)));
        if !c.options.is_empty() {
            s.push_str(&format!(
                ".PP\nOptions: {}.\n",
                roff(
                    &c.options
                        .iter()
                        .map(|o| format!("--{o}"))
                        .collect::<Vec<_>>()
                        .join(", ")
                )
            ));
        }
    }
    s.push_str(".SH OPTIONS\n");
    for o in OPTIONS {
        let mut head = format!("\\fB\\-\\-{}\\fR", roff(o.long));
        if let Some(ch) = o.short {
            head = format!("\\fB\\-{ch}\\fR, {head}");
        }
        if let Some(v) = o.value {
            head.push_str(&format!(" \\fI{}\\fR", roff(v)));
        }
        s.push_str(&format!(".TP\n{head}\n{}\n", roff(o.help)));
    }
    s.push_str(&format!(
        ".SH EXIT STATUS\n0: success (a spec with warnings only); 1: errors in the spec; 2: a usage or I/O error.\n.SH NOTES\n{}\n",
        roff(FOOT)
    ));
    s
}

fn seconds(parser: &mut lexopt::Parser, flag: &str) -> Result<f64, Error> {
    let v = lexopt::ValueExt::string(parser.value()?)?;
    match v.trim().parse::<f64>() {
        Ok(x) if x.is_finite() && x >= 0.0 => Ok(x),
        _ => Err(format!("{flag} takes a non-negative number, not `{v}`").into()),
    }
}

fn whole<T: std::str::FromStr>(
    parser: &mut lexopt::Parser,
    flag: &str,
    what: &str,
) -> Result<T, Error> {
    let v = lexopt::ValueExt::string(parser.value()?)?;
    v.trim()
        .parse()
        .map_err(|_| format!("{flag} takes {what}, not `{v}`").into())
}

/// What the command line asks for.
pub enum Parsed {
    /// Print this text and end with exit 0.
    Print(String),
    /// Run the command with these options.
    Run(Box<Common>),
}

/// Parse a command line (without the program name).
pub fn parse(args: Vec<OsString>) -> Result<Parsed, Error> {
    use lexopt::prelude::*;
    let mut parser = lexopt::Parser::from_args(args);
    let cmd = match parser.next()? {
        Some(Value(v)) => v.string()?,
        Some(Long("help")) | Some(Short('h')) | None => return Ok(Parsed::Print(usage())),
        Some(Long("version")) => {
            return Ok(Parsed::Print(format!(
                "tscx {}\n",
                env!("CARGO_PKG_VERSION")
            )))
        }
        Some(other) => return Err(format!("{}\n\n{}", other.unexpected(), usage()).into()),
    };
    let Some(command) = command(&cmd) else {
        let names: Vec<&str> = COMMANDS.iter().map(|c| c.name).collect();
        let hint = tscx_reporting::suggestion("command", &cmd, names.iter().copied());
        return Err(format!("unknown command `{cmd}`: {hint}\n\n{}", usage()).into());
    };
    let mut c = Common {
        command: cmd.clone(),
        ..Common::default()
    };
    while let Some(arg) = parser.next()? {
        if let Long("help") | Short('h') = arg {
            return Ok(Parsed::Print(help(command)));
        }
        // An option is refused before its value is read: the message names the commands
        // that take it.
        let name = match &arg {
            Long(name) => Some(name.to_string()),
            Short(ch) => OPTIONS
                .iter()
                .find(|o| o.short == Some(*ch))
                .map(|o| o.long.to_string())
                .or_else(|| Some(ch.to_string())),
            Value(_) => None,
        };
        if let Some(name) = &name {
            refuse_foreign(command, name, &arg)?;
        }
        match arg {
            Long("error") => c.errors.push(parser.value()?.string()?),
            Long("look-ahead") => {
                let s = seconds(&mut parser, "--look-ahead")?;
                if !(0.0..=60.0).contains(&s) {
                    return Err(format!("--look-ahead {s} must be between 0 and 60 seconds").into());
                }
                c.look_ahead = Some(s);
            }
            Long("motion") => {
                let v = parser.value()?.string()?;
                c.motion = Some(match v.as_str() {
                    "cv" => tscx_monitor::predict::Motion::ConstantVelocity,
                    "ca" => tscx_monitor::predict::Motion::ConstantAcceleration,
                    "road" => tscx_monitor::predict::Motion::Indicated,
                    _ => return Err(format!("--motion takes cv (constant velocity), ca (constant acceleration) or road (lateral only while indicating), not `{v}`").into()),
                });
            }
            Long("enter-on") => {
                let v = parser.value()?.string()?;
                c.enter_on = Some(match v.as_str() {
                    "definite" => tscx_monitor::uncertain::EnterOn::Definite,
                    "possible" => tscx_monitor::uncertain::EnterOn::Possible,
                    _ => {
                        return Err(
                            format!("--enter-on takes definite or possible, not `{v}`").into()
                        )
                    }
                });
            }
            Long("param") => {
                let v = parser.value()?.string()?;
                let (k, val) = v
                    .split_once('=')
                    .ok_or_else(|| format!("--param takes NAME=VALUE, not `{v}`"))?;
                c.params
                    .push((k.trim().to_string(), val.trim().to_string()));
            }
            Long("format") => {
                let v = parser.value()?.string()?;
                c.format = match v.as_str() {
                    "text" => Format::Text,
                    "json" | "jsonl" => Format::Json,
                    "csv" if cmd == "history" => Format::Csv,
                    other => {
                        return Err(format!("unknown format `{other}`: use text or json").into())
                    }
                };
                c.format_given = true;
            }
            Long("input") | Short('i') => c.input = Some(parser.value()?.string()?),
            Long("map") => {
                let v = parser.value()?.string()?;
                match (&c.map, cmd.as_str()) {
                    (None, _) => c.map = Some(v),
                    (Some(_), "batch") => c.more_maps.push(v),
                    (Some(first), _) => {
                        return Err(format!(
                            "--map is given twice (`{first}`, `{v}`): one mapping reads one input"
                        )
                        .into())
                    }
                }
            }
            Long("jobs") => {
                let n: usize = whole(&mut parser, "--jobs", "a whole number of threads")?;
                if n == 0 {
                    return Err("--jobs takes at least 1".to_string().into());
                }
                c.jobs = Some(n);
            }
            Long("input-format") => c.input_format = Some(parser.value()?.string()?),
            Long("events") => c.events = Some(parser.value()?.string()?),
            Long("every-frame") => c.every_frame = true,
            Long("stats") => c.stats = true,
            Long("horizon") => c.horizon = Some(seconds(&mut parser, "--horizon")?),
            Long("debounce") => c.debounce = Some(seconds(&mut parser, "--debounce")?),
            Long("hysteresis") => c.hysteresis = Some(seconds(&mut parser, "--hysteresis")?),
            Long("max-gap") => {
                let v = parser.value()?.string()?;
                c.max_gap = Some(match v.trim() {
                    "none" => f64::INFINITY,
                    s => s
                        .parse::<f64>()
                        .ok()
                        .filter(|x| x.is_finite() && *x > 0.0)
                        .ok_or_else(|| {
                            format!(
                                "--max-gap takes a positive number of seconds or `none`, not `{v}`"
                            )
                        })?,
                });
            }
            Long("scenario") => c.scenario = Some(parser.value()?.string()?),
            Long("rate") => c.rate = Some(seconds(&mut parser, "--rate")?),
            Long("duration") => c.duration = Some(seconds(&mut parser, "--duration")?),
            Long("speed") => c.speed = Some(seconds(&mut parser, "--speed")?),
            Long("seed") => c.seed = Some(whole(&mut parser, "--seed", "a whole number")?),
            Long("port") => c.port = Some(whole(&mut parser, "--port", "a port number")?),
            Long("out") | Short('o') => c.out = Some(parser.value()?.string()?),
            Long("bind") => c.bind = Some(parser.value()?.string()?),
            Long("spec") => c.spec = Some(parser.value()?.string()?),
            Long("report") => c.report = Some(parser.value()?.string()?),
            Long("headless") => c.headless = true,
            Long("png") => c.png = true,
            Long("margins") => c.margins = true,
            Long("plot") => c.plot = Some(parser.value()?.string()?),
            Long("emit") => {
                let v = parser.value()?.string()?;
                if v != "plan" {
                    return Err(format!("--emit takes plan, not `{v}`").into());
                }
                c.emit = Some(v);
            }
            Long("history") => c.history = Some(parser.value()?.string()?),
            Long("band") => c.bands.push(parser.value()?.string()?),
            Long("full-first") => {
                c.full_first = Some(whole(&mut parser, "--full-first", "a whole number")?)
            }
            Long("suppress-within") => {
                c.suppress_within = Some(seconds(&mut parser, "--suppress-within")?)
            }
            Long("explanation") => c.explanation = Some(parser.value()?.string()?),
            Long("for") => {
                let v = parser.value()?.string()?;
                c.audience = Some(tscx_words::Audience::parse(&v).ok_or_else(|| {
                    format!("--for takes passenger, engineer or assessor, not `{v}`")
                })?);
            }
            Long("lang") => {
                let v = parser.value()?.string()?;
                c.lang = Some(
                    tscx_words::Lang::parse(&v)
                        .ok_or_else(|| format!("--lang takes en or de, not `{v}`"))?,
                );
            }
            Long("speak") if SPEAK_TO_FILE.contains(&cmd.as_str()) => {
                c.speak_to = Some(parser.value()?.string()?)
            }
            Long("speak") => c.speak = true,
            Long("kind") => {
                let v = parser.value()?.string()?;
                if !matches!(v.as_str(), "expectable" | "unexpectable" | "none") {
                    return Err(format!(
                        "--kind takes expectable, unexpectable or none, not `{v}`"
                    )
                    .into());
                }
                c.kind = Some(v);
            }
            Long("strict") => c.strict = true,
            Long("no-analysis") => c.no_analysis = true,
            Long("ros2") => c.ros2 = true,
            Long("idle") => c.idle = Some(seconds(&mut parser, "--idle")?),
            Long("wait") => c.wait = Some(seconds(&mut parser, "--wait")?),
            Long("discovery") => c.discovery = Some(parser.value()?.string()?),
            Long("domain") => {
                let v = parser.value()?.string()?;
                c.domain = Some(v.parse().ok().filter(|d: &u16| *d <= 232).ok_or_else(|| {
                    format!("--domain takes a ROS domain id between 0 and 232, not `{v}`")
                })?);
            }
            Long("emit-smt2") => c.emit_smt2 = Some(parser.value()?.string()?),
            Long("extra-objects") => {
                c.extra_objects = Some(whole(&mut parser, "--extra-objects", "a whole number")?)
            }
            Long("overlap-objects") => {
                c.overlap_objects = Some(whole(&mut parser, "--overlap-objects", "a whole number")?)
            }
            Value(v) if command.synopsis.contains("SPEC") && c.spec.is_none() => {
                c.spec = Some(v.string()?)
            }
            Value(v)
                if matches!(cmd.as_str(), "explain" | "help" | "completions")
                    && c.rest.is_empty() =>
            {
                c.rest.push(v.string()?)
            }
            Value(v) if cmd == "history" && c.rest.len() < 3 => c.rest.push(v.string()?),
            Value(v) if cmd == "batch" => c.rest.push(v.string()?),
            other => return Err(other.unexpected().into()),
        }
    }
    Ok(Parsed::Run(Box::new(c)))
}

/// An option the command does not use is an error that names the commands that do.
fn refuse_foreign(cmd: &Command, name: &str, arg: &lexopt::Arg) -> Result<(), Error> {
    if cmd.options.contains(&name) {
        return Ok(());
    }
    let shown = match arg {
        lexopt::Arg::Short(ch) => format!("-{ch}"),
        _ => format!("--{name}"),
    };
    let users: Vec<&str> = (COMMANDS.iter())
        .filter(|c| c.options.contains(&name))
        .map(|c| c.name)
        .collect();
    let hint = match users.as_slice() {
        [] => {
            let known: Vec<&str> = cmd.options.to_vec();
            format!(
                "; {}",
                tscx_reporting::suggestion("option", name, known.iter().copied())
            )
        }
        [one] => format!("; `tscx {one}` takes it"),
        many => format!(
            "; {} take it",
            many.iter()
                .map(|c| format!("`tscx {c}`"))
                .collect::<Vec<_>>()
                .join(", ")
        ),
    };
    Err(format!("`tscx {}` does not use {shown}{hint}", cmd.name).into())
}

pub fn run(args: Vec<OsString>) -> Result<u8, Error> {
    let c = match parse(args)? {
        Parsed::Print(text) => {
            print!("{text}");
            return Ok(EXIT_OK);
        }
        Parsed::Run(c) => c,
    };
    match c.command.as_str() {
        "check" => crate::analysis::check(&c, c.json()),
        "frames" => crate::monitor::frames(&c),
        "formulas" => crate::formulas::formulas(&c),
        "compile" => crate::compile::run(&c),
        "monitor" => crate::monitor::run(&c),
        "simulate" => crate::simulate::run(&c),
        "demo" => crate::demo::run(&c),
        "render" => crate::pictures::render(&c),
        "explain" => crate::pictures::explain(&c),
        "report" => crate::pictures::report(&c),
        "history" => crate::history::run(&c),
        "batch" => crate::batch::run(&c),
        "library" => crate::library::run(&c),
        "help" => {
            let text = match c.rest.first() {
                None => usage(),
                Some(name) => match command(name) {
                    Some(cmd) => help(cmd),
                    None => return Err(format!("unknown command `{name}`\n\n{}", usage()).into()),
                },
            };
            print!("{text}");
            Ok(EXIT_OK)
        }
        "completions" => {
            let shell = c.rest.first().map(String::as_str).unwrap_or("");
            print!("{}", completions(shell)?);
            Ok(EXIT_OK)
        }
        "man" => {
            print!("{}", man());
            Ok(EXIT_OK)
        }
        other => Err(format!("unknown command `{other}`").into()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(a: &[&str]) -> Vec<OsString> {
        a.iter().map(OsString::from).collect()
    }

    fn given(o: &Opt, command: &str) -> Vec<&'static str> {
        // `--speak` takes a file only where it writes one.
        if o.long == "speak" && !SPEAK_TO_FILE.contains(&command) {
            return vec!["--speak"];
        }
        match o.value {
            Some(_) => vec![
                Box::leak(format!("--{}", o.long).into_boxed_str()),
                o.example,
            ],
            None => vec![Box::leak(format!("--{}", o.long).into_boxed_str())],
        }
    }

    #[test]
    fn every_option_of_every_command_parses_and_every_other_is_refused() {
        for c in COMMANDS {
            for o in OPTIONS {
                let mut a = vec![c.name];
                a.extend(given(o, c.name));
                let r = parse(args(&a));
                if c.options.contains(&o.long) {
                    assert!(
                        matches!(r, Ok(Parsed::Run(_))),
                        "tscx {} --{}: {:?}",
                        c.name,
                        o.long,
                        r.err()
                    );
                } else {
                    let err = r.err().map(|e| e.to_string()).unwrap_or_default();
                    assert!(
                        err.contains(&format!("`tscx {}` does not use --{}", c.name, o.long)),
                        "tscx {} --{}: {err}",
                        c.name,
                        o.long
                    );
                }
            }
        }
    }

    #[test]
    fn every_option_a_command_names_exists_and_has_help() {
        for c in COMMANDS {
            for name in c.options {
                let o = option(name).unwrap_or_else(|| panic!("{}: no option --{name}", c.name));
                assert!(!o.help.is_empty());
            }
        }
    }

    /// Every `--option` in a command's synopsis, and in the docs on a line that runs
    /// `tscx COMMAND`, is one the command uses.
    #[test]
    fn the_synopses_and_the_docs_mention_only_options_their_command_uses() {
        let mut docs = Vec::new();
        let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");
        for dir in ["docs", "."] {
            let Ok(entries) = std::fs::read_dir(format!("{root}/{dir}")) else {
                continue;
            };
            for e in entries.flatten() {
                if e.path().extension().is_some_and(|x| x == "md") {
                    docs.push((
                        e.path().display().to_string(),
                        std::fs::read_to_string(e.path()).unwrap_or_default(),
                    ));
                }
            }
        }
        assert!(docs.len() >= 5, "the docs are found: {}", docs.len());
        let flags = |line: &str| -> Vec<String> {
            line.split(|ch: char| ch.is_whitespace() || "[]()`|,".contains(ch))
                .filter(|w| w.starts_with("--") && w.len() > 2)
                .map(|w| {
                    w.trim_start_matches('-')
                        .split('=')
                        .next()
                        .unwrap_or("")
                        .to_string()
                })
                .collect()
        };
        for c in COMMANDS {
            for f in flags(c.synopsis) {
                assert!(
                    c.options.contains(&f.as_str()),
                    "synopsis of {} names --{f}",
                    c.name
                );
            }
            let head = format!("tscx {} ", c.name);
            let mut seen = 0;
            for (path, text) in &docs {
                for line in text.lines() {
                    let Some(at) = line.find(&head) else { continue };
                    // Up to the next command on the line (a pipe, a second tscx).
                    let rest = &line[at + head.len()..];
                    let rest = rest.split(['|', ';']).next().unwrap_or("");
                    let rest = rest.split("tscx ").next().unwrap_or("");
                    let rest = rest.split("cargo ").next().unwrap_or("");
                    seen += 1;
                    for f in flags(rest) {
                        if f == "help" || f == "features" || f == "release" {
                            continue;
                        }
                        assert!(
                            c.options.contains(&f.as_str()),
                            "{path}: `{}` names --{f}, which `tscx {}` does not use",
                            line.trim(),
                            c.name
                        );
                    }
                }
            }
            let _ = seen;
        }
    }

    #[test]
    fn help_of_a_command_is_its_usage_alone() {
        let Ok(Parsed::Print(h)) = parse(args(&["monitor", "--help"])) else {
            panic!("no help")
        };
        assert!(h.contains("tscx monitor SPEC --input"), "{h}");
        assert!(h.contains("--hysteresis M"), "{h}");
        assert!(!h.contains("tscx render"), "{h}");
        assert!(!h.contains("--png"), "{h}");
        assert_eq!(help(command("monitor").unwrap()), h);
    }

    #[test]
    fn a_misspelt_command_or_option_gets_a_suggestion() {
        let err = parse(args(&["monitr"]))
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default();
        assert!(err.contains("did you mean `monitor`?"), "{err}");
        let err = parse(args(&["monitor", "--hysteresys", "1"]))
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default();
        assert!(err.contains("did you mean `hysteresis`?"), "{err}");
    }

    #[test]
    fn completions_offer_each_command_exactly_its_options() {
        use std::collections::BTreeSet;
        let bash = completions("bash").unwrap_or_default();
        let zsh = completions("zsh").unwrap_or_default();
        let fish = completions("fish").unwrap_or_default();
        for c in COMMANDS {
            let want: BTreeSet<String> = c.options.iter().map(|o| format!("--{o}")).collect();
            // bash: the words of the command's own case.
            let head = format!("    {}) COMPREPLY=($(compgen -W \"", c.name);
            let line = (bash.lines())
                .find(|l| l.starts_with(&head))
                .expect("a case per command");
            let words: BTreeSet<String> = line[head.len()..]
                .split('"')
                .next()
                .unwrap_or("")
                .split_whitespace()
                .map(str::to_string)
                .collect();
            let expected: BTreeSet<String> = match c.name {
                "help" => COMMANDS.iter().map(|c| c.name.to_string()).collect(),
                "completions" => ["bash", "zsh", "fish"].map(String::from).into(),
                _ => want.iter().cloned().chain(["--help".to_string()]).collect(),
            };
            assert_eq!(words, expected, "bash: {}", c.name);
            // zsh: the `_arguments` of the command's case, up to its `;;`.
            let start = zsh
                .find(&format!("\n    {})\n", c.name))
                .expect("a zsh case");
            let case = &zsh[start..];
            let case = &case[..case.find(";;").unwrap_or(case.len())];
            let got: BTreeSet<String> = (case.split("'--").skip(1))
                .filter_map(|w| w.split('[').next())
                .map(|o| format!("--{o}"))
                .collect();
            assert_eq!(got, want, "zsh: {}", c.name);
            // fish: the options offered once the command is given.
            let seen = format!("-n '__fish_seen_subcommand_from {}' -l ", c.name);
            let got: BTreeSet<String> = (fish.lines())
                .filter_map(|l| l.split_once(&seen))
                .filter_map(|(_, rest)| rest.split_whitespace().next())
                .map(|o| format!("--{o}"))
                .collect();
            assert_eq!(got, want, "fish: {}", c.name);
        }
        assert!(completions("tcsh").is_err());
    }

    #[test]
    fn the_man_page_is_roff_with_every_command_and_option() {
        let m = man();
        assert!(m.starts_with(".TH TSCX 1"));
        for c in COMMANDS {
            assert!(m.contains(&format!(".SS {}", c.name)), "{}", c.name);
        }
        for o in OPTIONS {
            assert!(
                m.contains(&format!("\\fB\\-\\-{}\\fR", o.long.replace('-', "\\-"))),
                "--{}",
                o.long
            );
        }
        // No line starts with a dot that roff would take for a request.
        for l in m.lines().filter(|l| l.starts_with('.')) {
            let req = l.split_whitespace().next().unwrap_or("");
            assert!(
                [".TH", ".SH", ".SS", ".B", ".br", ".PP", ".TP"].contains(&req),
                "{l}"
            );
        }
    }
}
