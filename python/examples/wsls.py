"""Win-stay lose-shift, written in Python, against the paper's actor-critic in the embodied loop.

    python python/examples/wsls.py [--out DIR]

It keeps its last action after a high or a low payoff and switches to one of the other two after
a tie; with probability `epsilon` ([adaptive.params.win-stay-lose-shift], default 0) it chooses
uniformly instead. It is the learner of crates/cli/examples/custom_learner.rs, so it runs
experiments/win-stay-lose-shift.toml (50 dyads x 50 rounds per condition) as that binary does,
to the same bytes. With `--out DIR` the results directory is written there.
"""

import sys
from pathlib import Path

import crl


class WinStayLoseShift:
    def __init__(self, params, player):
        self.epsilon, self.last = params.get("epsilon", 0.0), None

    def choose(self, state, rng):
        self.last = rng.choice(self.policy(state))
        return self.last

    def learn(self, transition):
        pass

    def policy(self, state):
        if self.last is None:
            return [1 / 3] * 3
        i = list(crl.Action).index(self.last)
        stay = state != crl.State.TIE
        rule = [float(j == i) if stay else 0.5 * (j != i) for j in range(3)]
        return [(1 - self.epsilon) * p + self.epsilon / 3 for p in rule]


crl.check_learner(WinStayLoseShift)
crl.register_learner("win-stay-lose-shift", WinStayLoseShift, params=["epsilon"])
config = Path(__file__).resolve().parents[2] / "experiments" / "win-stay-lose-shift.toml"
out = sys.argv[sys.argv.index("--out") + 1] if "--out" in sys.argv else None
r = crl.run(config, out=out)
columns = ["efficiency", "fairness", "stability", "reliance_1", "reliance_2", "high_1", "high_2"]
by = r.dyads.groupby("condition", sort=False)
table = by[["learner_1", "learner_2"]].first().join(by[columns].mean().round(3))
print(f"{r.summary['experiment']}: {len(r.dyads)} dyads, mean per dyad\n")
print(table.to_string())
