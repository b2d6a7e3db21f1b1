//! The explanation library: worked TSC models a user can learn from and start their own
//! with. Each model is a spec, the simulator scenarios that exercise it, and for each
//! scenario the outcomes the monitor must give (which explanation, expectable or not, by
//! which manoeuvre), checked by this crate's tests. Specs are usable as `builtin:NAME`;
//! scenarios are the simulator's built-ins of the same names.
//!
//! Data only: the binary lists it (`tscx library`), reads specs from it, and the tests run
//! every scenario through the simulator and the monitor.

/// A worked explanation model.
#[derive(Debug, Clone, Copy)]
pub struct Model {
    /// Its name: `builtin:NAME` is its spec.
    pub name: &'static str,
    /// What it explains, in one line.
    pub description: &'static str,
    /// The spec's path in the repository.
    pub path: &'static str,
    /// The spec's text.
    pub spec: &'static str,
    /// Its scenarios, each with the outcomes it must give.
    pub cases: &'static [Case],
}

/// A scenario of a model and what the monitor must report for it.
#[derive(Debug, Clone, Copy)]
pub struct Case {
    /// The simulator's built-in scenario of this name.
    pub scenario: &'static str,
    /// The monitor's debounce for this scenario, seconds (noisy data needs one).
    pub debounce: f64,
    /// The monitor's hysteresis for this scenario.
    pub hysteresis: f64,
    /// The outcome events, in order: (explanation, `expectable` | `unexpectable` |
    /// `none`, manoeuvre or `""`).
    pub outcomes: &'static [(&'static str, &'static str, &'static str)],
}

const fn case(
    scenario: &'static str,
    outcomes: &'static [(&'static str, &'static str, &'static str)],
) -> Case {
    Case {
        scenario,
        debounce: 0.0,
        hysteresis: 0.0,
        outcomes,
    }
}

/// Every model of the library.
pub const MODELS: &[Model] = &[
    Model {
        name: "overtaking",
        description: "the paper's case study: approaching, closing the gap, changing lanes and overtaking a slower car on a two-lane road",
        path: "examples/overtaking.tsc",
        spec: include_str!("../../../examples/overtaking.tsc"),
        cases: &[
            case(
                "overtaking",
                &[
                    ("approaching", "expectable", "approach_overtake"),
                    ("closing_gap", "expectable", "close_overtake"),
                    ("lane_change", "expectable", "change_complete"),
                    ("overtaking", "expectable", "overtake_return"),
                ],
            ),
            case(
                "overtake-right",
                &[
                    ("approaching", "unexpectable", "approach_pass_right"),
                    ("closing_gap", "unexpectable", "close_pass_right"),
                ],
            ),
            case(
                "abort",
                &[
                    ("lane_change", "unexpectable", "change_abort"),
                    ("approaching", "expectable", "approach_stay_behind"),
                    ("closing_gap", "none", ""),
                    ("closing_gap", "none", ""),
                ],
            ),
            case(
                "blocked",
                &[
                    ("lane_change", "expectable", "change_complete"),
                    ("overtaking", "expectable", "overtake_return"),
                ],
            ),
            Case {
                scenario: "noisy",
                debounce: 0.3,
                hysteresis: 0.5,
                outcomes: &[
                    ("approaching", "expectable", "approach_overtake"),
                    ("closing_gap", "expectable", "close_overtake"),
                    ("lane_change", "expectable", "change_complete"),
                    ("overtaking", "expectable", "overtake_return"),
                ],
            },
        ],
    },
    Model {
        name: "cut-in",
        description: "a car changes into the AV's lane just ahead: open the gap and keep the lane, never swerve or close up",
        path: "examples/library/cut-in.tsc",
        spec: include_str!("../../../examples/library/cut-in.tsc"),
        cases: &[
            case("cut-in", &[("cut_in", "expectable", "open_gap")]),
            case("cut-in-swerve", &[("cut_in", "unexpectable", "swerve")]),
        ],
    },
    Model {
        name: "rural-overtaking",
        description: "a slower vehicle ahead on a road with one lane per direction: overtaking is expectable only with the oncoming lane free within sight",
        path: "examples/library/rural-overtaking.tsc",
        spec: include_str!("../../../examples/library/rural-overtaking.tsc"),
        cases: &[
            case(
                "rural-wait",
                &[
                    ("oncoming_traffic", "expectable", "keep_behind"),
                    ("free_to_pass", "expectable", "pass"),
                ],
            ),
            case(
                "rural-pull-out",
                &[("oncoming_traffic", "unexpectable", "pull_out")],
            ),
        ],
    },
    Model {
        name: "crossing",
        description: "a pedestrian on or about to step onto a crossing ahead: slow and yield, never drive onto it while they are on the road",
        path: "examples/library/crossing.tsc",
        spec: include_str!("../../../examples/library/crossing.tsc"),
        cases: &[
            case(
                "crossing-yield",
                &[("pedestrian_crossing", "expectable", "yield")],
            ),
            case(
                "crossing-drive",
                &[("pedestrian_crossing", "unexpectable", "drive_through")],
            ),
        ],
    },
    Model {
        name: "rescue-lane",
        description: "an emergency vehicle from behind on a three-lane motorway: move aside to form a rescue lane, never stay in the middle of the lane or drive into it",
        path: "examples/library/rescue-lane.tsc",
        spec: include_str!("../../../examples/library/rescue-lane.tsc"),
        cases: &[
            case(
                "rescue-lane",
                &[("rescue_lane_middle", "expectable", "aside_right")],
            ),
            case(
                "rescue-lane-left",
                &[("rescue_lane_left", "expectable", "aside_left")],
            ),
            case(
                "rescue-lane-stay",
                &[("rescue_lane_middle", "unexpectable", "stay_middle")],
            ),
            case(
                "rescue-lane-into",
                &[("rescue_lane_middle", "unexpectable", "into_rescue_lane")],
            ),
        ],
    },
    Model {
        name: "colreg",
        description: "two vessels meeting at sea (COLREG): head-on, crossing from starboard, being overtaken; alter to starboard or give way, never to port, never stand on when required to give way",
        path: "examples/library/colreg.tsc",
        spec: include_str!("../../../examples/library/colreg.tsc"),
        cases: &[
            case(
                "colreg-head-on",
                &[("head_on", "expectable", "starboard_turn")],
            ),
            case(
                "colreg-head-on-stand-on",
                &[("head_on", "unexpectable", "stand_on_head_on")],
            ),
            case("colreg-crossing", &[("crossing", "expectable", "give_way")]),
            case(
                "colreg-crossing-stand-on",
                &[("crossing", "unexpectable", "stand_on_crossing")],
            ),
            case(
                "colreg-overtaken",
                &[("being_overtaken", "expectable", "keep_course")],
            ),
            case(
                "colreg-overtaken-alter",
                &[("being_overtaken", "unexpectable", "alter_while_overtaken")],
            ),
        ],
    },
    Model {
        name: "merge",
        description: "a car from a lane that ends (an on-ramp) signals to merge ahead of the AV: let it in, never speed up to block it or stop in the lane",
        path: "examples/library/merge.tsc",
        spec: include_str!("../../../examples/library/merge.tsc"),
        cases: &[
            case("merge-let-in", &[("merging", "expectable", "let_in")]),
            case("merge-block", &[("merging", "unexpectable", "block")]),
        ],
    },
];

/// The model of this name.
pub fn model(name: &str) -> Option<&'static Model> {
    MODELS.iter().find(|m| m.name == name)
}
