//! Property: every learner keeps valid probabilities and finite values for any payoff sequence in
//! the sweep range.

use crl_adaptive::*;
use proptest::prelude::*;
use rand::SeedableRng;

fn learners() -> Vec<Box<dyn Learner>> {
    vec![
        Box::new(ActorCritic::new(ActorCriticParams::default())),
        Box::new(QLearning::new(QLearningParams {
            alpha: 0.1,
            gamma: 0.4,
            exploration: Exploration::Softmax { tau: 0.05 },
        })),
        Box::new(QLearning::new(QLearningParams {
            alpha: 0.9,
            gamma: 0.99,
            exploration: Exploration::EpsilonGreedy { epsilon: 0.2 },
        })),
        Box::new(UniformRandom),
        Box::new(Fixed::new(Action::GoHigh)),
        Box::new(TurnTaker::default()),
        Box::new(NoLearner),
    ]
}

proptest! {
    #[test]
    fn probabilities_stay_valid(steps in prop::collection::vec((0u8..3, 0.0f64..=32.0, 0u8..3), 1..200), seed in any::<u64>()) {
        let mut rng = SimRng::seed_from_u64(seed);
        for mut l in learners() {
            let mut s = State::Tie;
            for &(next, payoff, _) in &steps {
                let a = l.choose(s, &mut rng);
                let next = State::ALL[next as usize];
                let payoff = if next == State::Tie { 0.0 } else { payoff };
                l.learn(&Transition { prev: s, action: a, payoff, next });
                for st in State::ALL {
                    let p = l.policy(st);
                    prop_assert!(p.iter().all(|x| x.is_finite() && (0.0..=1.0).contains(x)), "{} {:?}", l.name(), p);
                    prop_assert!((p.iter().sum::<f64>() - 1.0).abs() < 1e-9, "{} {:?}", l.name(), p);
                }
                prop_assert!(l.values().iter().all(|v| v.is_finite()));
                s = next;
            }
        }
    }
}
