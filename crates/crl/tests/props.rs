//! Properties of the composed model and of the input parsers: bodies never interpenetrate and
//! stay finite; the config loader and the human-data importer never panic on arbitrary bytes.

use std::path::Path;

use crl::compose::{build_agents, world};
use crl::config::Experiment;
use crl::registry::Registry;
use crl_adaptive::Action;
use crl_body::Pose;
use crl_game::{Layout, Location};
use crl_sim::agent::StepObserver;
use crl_sim::lanes::play_round;
use crl_sim::seed::SimRng;
use proptest::prelude::*;
use rand::SeedableRng;

struct Guard {
    min_distance: f64,
    violations: usize,
}

impl StepObserver for Guard {
    fn step(&mut self, _: u32, p: &[Pose; 2]) {
        let finite = p.iter().all(|q| {
            q.position.is_finite()
                && q.heading.is_finite()
                && (q.heading.length() - 1.0).abs() < 1e-9
        });
        if !finite || p[0].position.distance(p[1].position) < self.min_distance - 1e-9 {
            self.violations += 1;
        }
    }
}

/// The bodies of every step: apart, inside the walls (if any), finite.
struct WallGuard {
    min_distance: f64,
    walls: Option<crl_body::Walls>,
    steps: usize,
    violations: usize,
}

impl StepObserver for WallGuard {
    fn step(&mut self, _: u32, p: &[Pose; 2]) {
        self.steps += 1;
        let r = self.min_distance / 2.0;
        let inside = |q: &Pose| {
            self.walls.is_none_or(|w| {
                let eps = glam::DVec2::splat(1e-9);
                let grown = crl_body::Walls {
                    min: w.min - eps,
                    max: w.max + eps,
                };
                grown.contains(q.position, r)
            })
        };
        let ok = p.iter().all(|q| {
            q.position.is_finite()
                && q.heading.is_finite()
                && (q.heading.length() - 1.0).abs() < 1e-9
                && inside(q)
        });
        if !ok || p[0].position.distance(p[1].position) < self.min_distance - 1e-9 {
            self.violations += 1;
        }
    }
}

const BASE: &str =
    "[[condition]]\nname='c'\nmodel='crl'\npayoff={high=4,low=1}\nrounds=1\ndyads=1\n";

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]
    #[test]
    fn bodies_never_interpenetrate_and_stay_finite(
        x1 in -5.0f64..5.0, y1 in -1.0f64..6.0, h1 in 0.0f64..360.0,
        x2 in -5.0f64..5.0, y2 in -1.0f64..6.0, h2 in 0.0f64..360.0,
        high in 1.0f64..32.0, seed in any::<u64>(), a in 0usize..3, b in 0usize..3, top in any::<bool>(),
        preset in prop::sample::select(vec!["ref-2017", "paper-linear"]),
    ) {
        let mut exp = Experiment::from_str_at(BASE, Path::new("p.toml"), &[format!("reactive.preset={preset}")]).unwrap();
        exp.arena.start_1 = [x1, y1];
        exp.arena.heading_1_deg = h1;
        // Start apart (the rules assume bodies that do not start inside each other).
        let d = ((x2 - x1).powi(2) + (y2 - y1).powi(2)).sqrt();
        exp.arena.start_2 = if d < 1.0 { [x1 + 1.0, y1] } else { [x2, y2] };
        exp.arena.heading_2_deg = h2;
        exp.conditions[0].payoff.high = high;
        let c = exp.conditions[0].clone();
        let world = world(&exp, &c);
        let agents = build_agents(&exp, &c, &Registry::builtin()).unwrap();
        let layout = Layout::new(&world.arena, if top { Location::Top } else { Location::Bottom });
        let mut g = SimRng::seed_from_u64(seed);
        let mut n = SimRng::seed_from_u64(seed ^ 1);
        let mut guard = Guard { min_distance: world.contact_distance, violations: 0 };
        let (res, _) = play_round(&world, &agents, &layout, [Action::ALL[a], Action::ALL[b]], &mut g, &mut n, &mut guard);
        prop_assert_eq!(guard.violations, 0);
        prop_assert!(res.payoffs.iter().all(|p| p.is_finite()));
    }

    #[test]
    fn bodies_never_interpenetrate_nor_leave_the_walls_under_every_option(
        fx1 in 0.0f64..1.0, fy1 in 0.0f64..1.0, h1 in 0.0f64..360.0,
        fx2 in 0.0f64..1.0, fy2 in 0.0f64..1.0, h2 in 0.0f64..360.0,
        high in 1.0f64..32.0, seed in any::<u64>(), a in 0usize..3, b in 0usize..3, top in any::<bool>(),
        physics in prop::sample::select(vec![
            ("settled", "push-apart", true),
            ("damped", "push-apart", false),
            ("damped", "push-apart", true),
            ("damped", "impulse", false),
            ("damped", "impulse", true),
        ]),
        restitution in 0.0f64..=1.0,
        // A box from two bodies wide (tight: many wall and corner contacts) to the ref-2017 size.
        half_w in 1.0f64..5.6, half_h in 1.0f64..4.1,
    ) {
        let (drive, contact, walls) = physics;
        let o = vec![
            format!("body.drive={drive}"),
            format!("body.contact={contact}"),
            format!("body.impulse.restitution={restitution}"),
        ];
        let (cx, cy) = (0.0, 2.75);
        let mut exp = Experiment::from_str_at(BASE, Path::new("p.toml"), &o).unwrap();
        if walls {
            exp.arena.walls = crl::config::WallsSpec::Rect {
                x: [cx - half_w, cx + half_w],
                y: [cy - half_h, cy + half_h],
            };
        }
        // Starts anywhere inside the walls (or the same box on the open plane), apart.
        let r = exp.arena.body_radius;
        let at = |f: f64, c: f64, half: f64| c - half + r + f * (2.0 * (half - r));
        let (mut x1, y1) = (at(fx1, cx, half_w), at(fy1, cy, half_h));
        let (mut x2, mut y2) = (at(fx2, cx, half_w), at(fy2, cy, half_h));
        if ((x2 - x1).powi(2) + (y2 - y1).powi(2)).sqrt() < 2.0 * r {
            // Side by side along x from the left wall (the box is at least four radii wide).
            x1 = at(0.0, cx, half_w);
            (x2, y2) = (x1 + 2.0 * r, y1);
        }
        // The spots inside the box too (the walls must hold them).
        exp.arena.top = [cx, cy + 0.6 * half_h];
        exp.arena.bottom = [cx, cy - 0.6 * half_h];
        exp.arena.start_1 = [x1, y1];
        exp.arena.heading_1_deg = h1;
        exp.arena.start_2 = [x2, y2];
        exp.arena.heading_2_deg = h2;
        exp.conditions[0].payoff.high = high;
        exp.validate(Path::new("p.toml")).unwrap();
        let c = exp.conditions[0].clone();
        let world = world(&exp, &c);
        let agents = build_agents(&exp, &c, &Registry::builtin()).unwrap();
        let layout = Layout::new(&world.arena, if top { Location::Top } else { Location::Bottom });
        let mut g = SimRng::seed_from_u64(seed);
        let mut n = SimRng::seed_from_u64(seed ^ 1);
        let mut guard = WallGuard { min_distance: world.contact_distance, walls: world.physics.walls, steps: 0, violations: 0 };
        let (res, steps) = play_round(&world, &agents, &layout, [Action::ALL[a], Action::ALL[b]], &mut g, &mut n, &mut guard);
        prop_assert_eq!(guard.steps, steps as usize);
        prop_assert_eq!(guard.violations, 0);
        prop_assert!(res.payoffs.iter().all(|p| p.is_finite()));
    }

    #[test]
    fn config_loader_never_panics(bytes in prop::collection::vec(any::<u8>(), 0..400), key in "[a-z_.]{0,20}", value in "[ -~]{0,12}") {
        let text = String::from_utf8_lossy(&bytes);
        let _ = Experiment::from_str_at(&text, Path::new("fuzz.toml"), &[]);
        let _ = Experiment::from_str_at(BASE, Path::new("fuzz.toml"), &[format!("{key}={value}")]);
        let _ = Experiment::from_str_at(&format!("{BASE}\n{text}"), Path::new("fuzz.toml"), &[]);
    }

    #[test]
    fn human_importer_never_panics(bytes in prop::collection::vec(any::<u8>(), 0..400), rows in prop::collection::vec("[0-9]{1,2},[0-9]{1,3},(top|bottom|x),(host|other|y),[0-9.]{1,4},[0-9.]{1,4},[0-9]{1,3},[0-9-]{1,3},0,", 0..20)) {
        let text = String::from_utf8_lossy(&bytes);
        let _ = crl::humans::parse_dyad(Path::new("g.csv"), &text, 4.0);
        let _ = crl::humans::parse_dyad(Path::new("g.csv"), &rows.join("\n"), 4.0);
        let _ = crl::humans::parse_table(Path::new("t.csv"), &text);
        let _ = crl::humans::parse_table(Path::new("t.csv"), &format!("{}\n{text}", crl::humans::TABLE_HEADER));
    }
}

/// Keys of every section, with a value generator each draws from: numbers across the whole
/// range, the edge values, strings, booleans and arrays of any length.
const KEYS: &[(&str, &str)] = &[
    ("experiment", "seed"),
    ("experiment", "name"),
    ("arena", "top"),
    ("arena", "bottom"),
    ("arena", "start_1"),
    ("arena", "heading_2_deg"),
    ("arena", "body_radius"),
    ("arena", "reach_radius"),
    ("arena", "tie_radius"),
    ("body", "k_v"),
    ("body", "k_w"),
    ("body", "dt"),
    ("sensors", "range"),
    ("sensors", "agent_noise"),
    ("sensors", "low_angle_deg"),
    ("reactive", "preset"),
    ("reactive", "forward"),
    ("reactive", "combine"),
    ("reactive.seek_high", "k"),
    ("reactive.avoid", "c"),
    ("adaptive", "learners"),
    ("adaptive.actor-critic", "delta"),
    ("adaptive.actor-critic", "gamma"),
    ("adaptive.params.q-softmax", "tau"),
    ("adaptive.params.nope", "x"),
    ("rounds", "timeout_s"),
    ("rounds", "max_replays"),
    ("rounds", "timeout_policy"),
    ("humans", "table"),
    ("condition", "rounds"),
    ("condition", "dyads"),
    ("condition", "human"),
    ("condition", "payoff"),
    ("condition", "unknown"),
];

fn value() -> impl Strategy<Value = String> {
    prop_oneof![
        any::<f64>().prop_map(|x| format!("{x:?}")),
        (-3.0f64..3.0).prop_map(|x| format!("{x:?}")),
        prop::sample::select(vec![
            "0",
            "-1",
            "1e308",
            "-1e308",
            "inf",
            "nan",
            "4294967295",
            "4294967296",
            "18446744073709551615",
            "18446744073709551616",
            "9223372036854775807",
            "1e9",
            "0.0",
            "1.0",
            "10",
            "true",
            "\"\"",
            "\"ref-2017\"",
            "\"paper-linear\"",
            "\"sum\"",
            "\"replay\"",
            "\"human-high-dynamic\"",
            "\"q-softmax\"",
            "[]",
            "[0.0, 5.2]",
            "[0.0, 5.2, 1.0]",
            "[1.0]",
            "[\"actor-critic\", \"random\"]",
            "[\"actor-critic\", \"random\", \"random\"]",
            "{ high = 4, low = 1 }",
            "{ high = 1e300, low = 1 }",
            "{ high = 1, low = 4 }",
            "\"\u{fffd}\"",
        ])
        .prop_map(str::to_string),
        any::<i64>().prop_map(|x| x.to_string()),
        "[ -~]{0,8}".prop_map(|s| format!("{s:?}")),
    ]
}

/// A message that locates its error: the file with a line, a key of the file, or the `--set`
/// argument.
fn located(msg: &str) -> bool {
    msg.starts_with("--set ")
        || msg.starts_with("fuzz.toml: TOML parse error at line")
        || msg.starts_with("fuzz.toml: line ")
        || (msg.starts_with("fuzz.toml") && msg.contains(": `"))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(16384))]
    /// Configs built from real keys with any values (in the file and through `--set`): never a
    /// panic; always either a valid experiment, whose resolved file loads again to the same
    /// experiment, or an error that says where.
    #[test]
    fn configs_are_valid_experiments_or_located_errors(
        entries in prop::collection::vec((prop::sample::select(KEYS.to_vec()), value()), 0..6),
        sets in prop::collection::vec((prop::sample::select(KEYS.to_vec()), value(), 0usize..3), 0..3),
    ) {
        let mut text = String::new();
        for ((section, key), v) in &entries {
            if *section != "condition" {
                text += &format!("[{section}]\n{key} = {v}\n");
            }
        }
        text += BASE;
        for ((section, key), v) in &entries {
            if *section == "condition" {
                text += &format!("{key} = {v}\n");
            }
        }
        let overrides: Vec<String> = sets
            .iter()
            .map(|((section, key), v, i)| match *section {
                "condition" => format!("condition.{i}.{key}={v}"),
                s => format!("{s}.{key}={v}"),
            })
            .collect();
        match Experiment::from_str_at(&text, Path::new("fuzz.toml"), &overrides) {
            Ok(exp) => {
                prop_assert!(exp.validate(Path::new("fuzz.toml")).is_ok());
                // The learners, as `crl check` and `crl run` check them: every params table, and
                // one pair of agents per condition.
                let reg = Registry::builtin();
                let learners = reg
                    .check_params(&exp.adaptive.params, exp.adaptive.actor_critic, exp.conditions[0].payoff)
                    .map_err(|e| e.to_string())
                    .and_then(|()| {
                        exp.conditions
                            .iter()
                            .try_for_each(|c| build_agents(&exp, c, &reg).map(|_| ()).map_err(|e| e.to_string()))
                    });
                match learners {
                    Err(m) => prop_assert!(m.contains("adaptive.params.") || m.contains("learner"), "{m}"),
                    Ok(()) => {
                        // A valid experiment: its resolved file loads again to the same file.
                        let again = Experiment::from_str_at(&exp.to_toml(), Path::new("r.toml"), &[]);
                        prop_assert_eq!(
                            again.as_ref().map(Experiment::to_toml).ok(),
                            Some(exp.to_toml()),
                            "{:?}",
                            again.as_ref().err().map(|e| e.to_string())
                        );
                    }
                }
            }
            Err(e) => {
                let msg = e.to_string();
                prop_assert!(located(&msg), "unlocated: {msg}\n{text}{overrides:?}");
                prop_assert!(msg.len() < 4000, "long message: {} bytes", msg.len());
            }
        }
    }
}
