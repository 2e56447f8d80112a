"""Environments: one dyad of a condition played round by round, its adaptive choices made by an
RL library.

`BattleOfTheExes` is a PettingZoo `ParallelEnv` for both players; `SingleAgent` a Gymnasium `Env`
for one player against a built-in (or registered) learner that plays inside Rust. Each step is
one counted round in the embodied arena: the spot is drawn, each action (go-high, go-low, none)
is turned into inhibition by the inhibitor bridge and the reactive layer steers the body, the
rules judge, and the payoffs are the rewards. Replays and timeouts are as the experiment
configures them. Everything but the choice is the model (Freire et al.; the 2017 simulator).

PettingZoo and Gymnasium are imported when a class is first used, so that `import crl` does not
need them (`pip install './python[env]'` brings them).
"""

from __future__ import annotations

__all__ = ["ACTIONS", "STATES", "AGENTS", "BattleOfTheExes", "SingleAgent"]

from crl._vocab import ACTIONS, AGENTS, STATES


#: The packages the environments import (`pip install './python[env]'`).
_NEEDS = ("gymnasium", "pettingzoo")


def __getattr__(name):
    if name in ("BattleOfTheExes", "SingleAgent"):
        try:
            from crl import _environments
        except ModuleNotFoundError as e:
            if e.name not in _NEEDS:
                raise
            raise ModuleNotFoundError(
                f"crl.env.{name} needs PettingZoo and Gymnasium, and {e.name!r} is not "
                "installed: pip install pettingzoo gymnasium (or, from the clone, "
                "pip install './python[env]')",
                name=e.name,
            ) from e

        return getattr(_environments, name)
    raise AttributeError(f"module 'crl.env' has no attribute {name!r}")


def __dir__():
    return sorted(list(globals()) + ["BattleOfTheExes", "SingleAgent"])
