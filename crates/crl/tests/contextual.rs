//! The contextual layer and the social learner in whole runs: a layer that never proposes plays
//! today's CRL round for round; with its defaults it drives rounds, in the ballistic game as in the
//! dynamic one, the same seed giving the same records; the social learner plays in both games.

use std::path::Path;

use crl::{Experiment, Registry, simulate_one};
use crl_adaptive::Action;

fn experiment(conditions: &[(&str, &str, Option<&str>)], contextual: &str) -> Experiment {
    let mut text = format!("[experiment]\nseed = 3\n{contextual}\n");
    for (name, model, learner) in conditions {
        text.push_str(&format!(
            "[[condition]]\nname = \"{name}\"\nmodel = \"{model}\"\npayoff = {{ high = 4, low = 1 }}\nrounds = 40\ndyads = 4\n"
        ));
        if let Some(l) = learner {
            text.push_str(&format!("learners = [\"{l}\", \"{l}\"]\n"));
        }
    }
    Experiment::from_str_at(&text, Path::new("t.toml"), &[]).unwrap()
}

/// The rounds of dyad `d` of condition `i`, played as condition `as_name` (the dyad's seed comes
/// from the condition's name, so two models are compared on the same seeds).
fn rounds(exp: &Experiment, i: usize, as_name: &str, d: u32) -> Vec<crl_sim::RoundRecord> {
    let mut cond = exp.conditions[i].clone();
    cond.name = as_name.to_owned();
    simulate_one(exp, &cond, &Registry::builtin(), d, &mut ())
        .unwrap()
        .rounds
}

#[test]
fn a_layer_that_never_proposes_plays_crl_round_for_round() {
    // No activity exceeds 1 (every trigger stays 1): nothing passes a selection threshold of 1.
    let exp = experiment(
        &[
            ("a", "crl", None),
            ("b", "crl-contextual", None),
            ("c", "td-learning", None),
            ("d", "td-learning-contextual", None),
        ],
        "[contextual]\nselection_threshold = 1.0\ntrigger_reset = 1.0\n",
    );
    for d in 0..4 {
        assert_eq!(
            rounds(&exp, 0, "x", d),
            rounds(&exp, 1, "x", d),
            "dynamic {d}"
        );
        assert_eq!(
            rounds(&exp, 2, "y", d),
            rounds(&exp, 3, "y", d),
            "ballistic {d}"
        );
    }
}

#[test]
fn with_its_defaults_the_layer_drives_rounds_in_both_games_and_reproduces() {
    let exp = experiment(
        &[
            ("a", "crl", None),
            ("b", "crl-contextual", None),
            ("c", "td-learning", None),
            ("d", "td-learning-contextual", None),
            ("e", "contextual-only", None),
        ],
        "",
    );
    let mut differ = [0; 2];
    for d in 0..4 {
        let dynamic = rounds(&exp, 1, "x", d);
        let ballistic = rounds(&exp, 3, "y", d);
        assert_eq!(
            dynamic,
            rounds(&exp, 1, "x", d),
            "the same seed, the same rounds"
        );
        differ[0] += usize::from(rounds(&exp, 0, "x", d) != dynamic);
        differ[1] += usize::from(rounds(&exp, 2, "y", d) != ballistic);
        assert_eq!(dynamic.len(), 40);
        // Over the reactive layer alone, the layer's proposals are the only go-high or go-low.
        let alone = rounds(&exp, 4, "z", d);
        assert_eq!(alone.len(), 40);
        assert!(
            alone[0].actions == [Action::None; 2],
            "the first round has nothing to recall"
        );
    }
    assert!(
        differ[0] > 0 && differ[1] > 0,
        "the layer changed no dyad: {differ:?}"
    );
    let proposed = (0..4)
        .flat_map(|d| rounds(&exp, 4, "z", d))
        .filter(|r| r.actions.iter().any(|a| a.is_adaptive()))
        .count();
    assert!(
        proposed > 0,
        "over the reactive layer alone the layer never proposed"
    );
}

#[test]
fn the_social_learner_plays_both_games() {
    let exp = experiment(
        &[
            ("a", "crl", Some("fictitious-play")),
            ("b", "td-learning", Some("fictitious-play")),
        ],
        "[adaptive.params.fictitious-play]\ntau = 0.1\n",
    );
    for (i, name) in [(0, "x"), (1, "y")] {
        let r = rounds(&exp, i, name, 0);
        assert_eq!(r.len(), 40);
        assert_eq!(r, rounds(&exp, i, name, 0));
        let rec = simulate_one(&exp, &exp.conditions[i], &Registry::builtin(), 0, &mut ()).unwrap();
        assert_eq!(rec.learners, ["fictitious-play", "fictitious-play"]);
    }
}
