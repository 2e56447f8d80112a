"""Epsilon-greedy Q-learning in numpy, written in Python, against the paper's actor-critic.

    python python/examples/q_learning.py [--dyads N]

A tabular learner over the three states (its own outcome in the last round) and three actions:
with probability `epsilon` a uniform action, else the best one (ties broken by the first), and
after each round `Q[prev, action] += alpha * (payoff - Q[prev, action])` (a bandit-style update
in each state, no bootstrapping). Its randomness is `rng.numpy`, the numpy Generator the loop
seeds from the dyad's stream, so the run is deterministic. It is checked with
`crl.check_learner`, registered as `eps-q` with its two parameters, and plays player 2 in the
four conditions of experiments/paper.toml (Freire et al.'s 2 x 2 design) against the actor-critic.
"""

import sys
from pathlib import Path

import numpy as np

import crl

STATES, ACTIONS = list(crl.State), list(crl.Action)


class EpsilonGreedyQ:
    def __init__(self, params, player):
        self.epsilon = params.get("epsilon", 0.1)
        self.alpha = params.get("alpha", 0.2)
        self.q = np.zeros((3, 3))
        self.gen = None  # rng.numpy: the same Generator for the whole dyad

    def choose(self, state, rng):
        if self.gen is None:
            self.gen = rng.numpy
        if self.gen.random() < self.epsilon:
            return ACTIONS[self.gen.integers(3)]
        return ACTIONS[int(np.argmax(self.q[STATES.index(state)]))]

    def learn(self, t):
        s, a = STATES.index(t.prev), ACTIONS.index(t.action)
        self.q[s, a] += self.alpha * (t.payoff - self.q[s, a])

    def policy(self, state):
        p = np.full(3, self.epsilon / 3)
        p[int(np.argmax(self.q[STATES.index(state)]))] += 1 - self.epsilon
        return p

    def values(self):
        return self.q.max(axis=1)


crl.check_learner(EpsilonGreedyQ, params={"epsilon": 0.1, "alpha": 0.2})
crl.register_learner("eps-q", EpsilonGreedyQ, params=["epsilon", "alpha"])
dyads = int(sys.argv[sys.argv.index("--dyads") + 1]) if "--dyads" in sys.argv else 10
paper = Path(__file__).resolve().parents[2] / "experiments" / "paper.toml"
r = crl.run(paper, dyads=dyads, set=['adaptive.learners=["actor-critic", "eps-q"]',
                                     "adaptive.params.eps-q.epsilon=0.1"])
model = r.dyads.groupby("condition", sort=False)
table = model[["efficiency", "fairness", "reliance_1", "reliance_2", "high_1", "high_2"]].mean()
print(f"actor-critic (player 1) vs eps-q (player 2): {dyads} dyads per condition, mean per dyad\n")
print(table.round(3).to_string())
