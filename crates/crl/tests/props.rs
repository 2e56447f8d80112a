//! Properties of the composed model and of the input parsers: bodies never interpenetrate and
//! stay finite; the config loader and the human-data importer never panic on arbitrary bytes.

use std::path::Path;

use crl::config::Experiment;
use crl::registry::Registry;
use crl::seed::SimRng;
use crl::sim::{StepObserver, World, build_agents, play_round};
use crl_adaptive::Action;
use crl_body::Pose;
use crl_game::{Layout, Location};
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
        let world = World::new(&exp, &c);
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
