"""What a learner written in Python adds per round: the same experiment with the built-in
`random` learner and with its Python mirror (same draws, same records), both on one thread.

    python python/bench/learner_overhead.py [--dyads 40] [--rounds 50] [--repeat 5]

For each model (`crl`: the dynamic arena, hundreds of physics steps a round; `td-learning`: the
ballistic one, a few steps a round) both players are the learner, so each round makes two
`choose` and two `learn` calls into Python. It prints the best of `--repeat` times of `crl.run`
(results read back included, the same for both) as CPU time of the process (all its threads:
steadier than wall-clock time on a shared machine) and wall-clock time, the rounds per CPU
second and the CPU time the Python learner adds per round and per learner-round (one choose and
one learn). Last, the CPU time of `crl.check_learner` on the mirror: 5 400 rounds of one choose,
one learn and three policy calls made from the thread that holds the GIL, the cost of the Python
calls themselves.
"""

import argparse
import tempfile
import time
from pathlib import Path

import crl

EXPERIMENT = """
[experiment]
name = "learner-overhead"
seed = 1

[[condition]]
name = "{model}"
model = "{model}"
payoff = {{ high = 4, low = 1 }}
rounds = {rounds}
dyads = {dyads}
learners = ["{learner}", "{learner}"]
"""

UNIFORM = [1 / 3, 1 / 3, 1 / 3]


class PyRandom:
    """The built-in `random` learner in Python."""

    def choose(self, state, rng):
        return rng.choice(UNIFORM)

    def learn(self, transition):
        pass

    def policy(self, state):
        return UNIFORM


def best_time(config: Path, repeat: int) -> tuple:
    """The least CPU time and the least wall-clock time of `repeat` runs, in seconds."""
    cpu = wall = float("inf")
    for _ in range(repeat):
        c, w = time.process_time(), time.perf_counter()
        crl.run(config, threads=1)
        cpu = min(cpu, time.process_time() - c)
        wall = min(wall, time.perf_counter() - w)
    return cpu, wall


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dyads", type=int, default=40)
    ap.add_argument("--rounds", type=int, default=50)
    ap.add_argument("--repeat", type=int, default=5)
    a = ap.parse_args()
    crl.register_learner("py-random", lambda params, player: PyRandom())
    rounds = a.dyads * a.rounds
    print(f"{a.dyads} dyads x {a.rounds} rounds = {rounds} rounds per run, best of {a.repeat}\n")
    print("| model | learner | CPU s | wall s | rounds per CPU s | added per round | per learner-round |")
    print("|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        for model in ["crl", "td-learning"]:
            times = {}
            for learner in ["random", "py-random"]:
                config = Path(tmp) / f"{model}-{learner}.toml"
                config.write_text(
                    EXPERIMENT.format(model=model, learner=learner, rounds=a.rounds, dyads=a.dyads)
                )
                times[learner] = best_time(config, a.repeat)
            added = (times["py-random"][0] - times["random"][0]) / rounds
            for learner, (cpu, wall) in times.items():
                extra = (
                    f"{added * 1e6:.1f} us | {added / 2 * 1e6:.1f} us"
                    if learner == "py-random"
                    else "| "
                )
                print(
                    f"| {model} | {learner} | {cpu:.3f} | {wall:.3f} | {rounds / cpu:,.0f} "
                    f"| {extra} |"
                )
    check = float("inf")
    for _ in range(a.repeat):
        c = time.process_time()
        crl.check_learner(lambda params, player: PyRandom())
        check = min(check, time.process_time() - c)
    print(
        f"\ncheck_learner: {check:.3f} CPU s for 5400 rounds, {check / 5400 * 1e6:.1f} us a round "
        "(choose, learn, 3 x policy; the GIL held)"
    )


if __name__ == "__main__":
    main()
