"""Learners written in Python, playing inside the embodied loop.

A learner is the adaptive layer of one agent (Freire et al.'s actor-critic is the paper's): at the
start of every round it chooses an action from its own state (its outcome in the previous round),
the reactive layer and the inhibitor play the round in the arena in Rust, and the learner learns
from its own payoff. Any object with the three methods of `Learner` can be one:

    class Stubborn:
        def choose(self, state, rng):
            return crl.Action.GO_HIGH
        def learn(self, transition):
            pass
        def policy(self, state):
            return [1.0, 0.0, 0.0]

    crl.register_learner("stubborn", lambda params, player: Stubborn())

after which `learners = ["actor-critic", "stubborn"]` in an experiment file (or a dict) run by
`crl.run` plays it against the actor-critic. The factory is called once per agent per dyad, as
`factory(params, player)`: `params` is the experiment's table `[adaptive.params.NAME]` as a dict
(empty when absent; only the keys declared with `register_learner(..., params=[...])` are allowed
in it), `player` is 0 for player 1 and 1 for player 2. A class whose `__init__(self, params,
player)` takes them is a factory.

States and actions are `State` and `Action`, `str` enums whose values are the codes of the output
files (docs/data.md, "Codes used in several files"): `high`, `low`, `tie` and `go-high`, `go-low`,
`none`. `choose` may return an `Action` or its code.

Randomness comes only from the `rng` handed to `choose` (an `Rng`): it draws from the same
seeded stream the loop hands a built-in learner, so runs with Python learners are deterministic
and `rng.choice(policy)` makes the same draw as the built-in learners' `sample`.

Runs whose conditions name a Python learner are single-threaded: every call into Python takes
the GIL, so the run's threads are set to 1 for them (with a warning if more were asked for); the
results never depend on the thread count. An exception raised by a learner stops the run and is
raised by `crl.run` as itself, with its traceback.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass
from typing import Any, Callable, Iterable, List, Mapping, Optional, Protocol, Sequence, Union

from crl import _crl
from crl._crl import LearnerError, Rng
from crl._vocab import ACTIONS, STATES

__all__ = [
    "Action",
    "Context",
    "ContextLearner",
    "Learner",
    "LearnerCheckError",
    "PartnerMove",
    "Rng",
    "State",
    "Transition",
    "check_learner",
    "register_learner",
    "registered_learners",
    "unregister_learner",
]


class State(str, enum.Enum):
    """A player's own outcome in the previous round; the first round starts in `TIE`.

    In this order (the order of every policy's states and of `values()`).
    """

    HIGH = STATES[0]
    """It got the high payoff (`high`)."""
    LOW = STATES[1]
    """It got the low payoff (`low`)."""
    TIE = STATES[2]
    """Neither got the high payoff (`tie`: a tie, or a timeout)."""

    def __str__(self) -> str:
        return self.value


class Action(str, enum.Enum):
    """What the adaptive layer tells the reactive layer at the start of a round.

    In this order (the order of a policy's probabilities).
    """

    GO_HIGH = ACTIONS[0]
    """Go to the high spot (`go-high`: inhibit low seeking)."""
    GO_LOW = ACTIONS[1]
    """Go to the low spot (`go-low`: inhibit high seeking)."""
    NONE = ACTIONS[2]
    """Inhibit nothing (`none`): leave the round to the reactive layer."""

    def __str__(self) -> str:
        return self.value


@dataclass(frozen=True)
class Transition:
    """One counted round as a learner sees it: `learn(transition)`."""

    prev: State
    """The state the action was chosen in."""
    action: Action
    """The action taken."""
    payoff: float
    """The learner's own payoff (points)."""
    next: State
    """The new state: the learner's own outcome of this round."""


@dataclass(frozen=True)
class PartnerMove:
    """The partner's side of a counted round."""

    action: Action
    """The partner's action."""
    payoff: float
    """The partner's own payoff (points)."""


@dataclass(frozen=True)
class Context:
    """What a learner may see of a round beyond its own state, action and payoff.

    Handed to `choose_in` and `learn_in` (see `ContextLearner`).
    """

    round: int
    """The round's index, from 1: the one being chosen for, or the one just counted."""
    partner: Optional[PartnerMove]
    """The partner's move: in the last counted round for `choose_in` (None before the first),
    in the round just counted for `learn_in`."""


class Learner(Protocol):
    """The protocol of a learner written in Python (one instance is one agent of one dyad).

    `policy(state)` returns `[P(go-high), P(go-low), P(none)]` in that state: three finite
    numbers in [0, 1] summing to 1, written to policies.csv at the end of a dyad. `choose` draws
    only from the `rng` it is handed. Optional: `values()`, the learner's value of each state
    in `State` order (0, 0, 0 when absent), written to policies.csv as `value`.
    `check_learner` checks all of this.
    """

    def choose(self, state: State, rng: Rng) -> Union[Action, str]:
        """The action for this round, in `state`."""
        ...

    def learn(self, transition: Transition) -> None:
        """Learn from a counted round."""
        ...

    def policy(self, state: State) -> Sequence[float]:
        """`[P(go-high), P(go-low), P(none)]` in `state`."""
        ...


class ContextLearner(Protocol):
    """A learner that sees the round's context: it defines `choose_in` and `learn_in`.

    When a learner has `choose_in`, the loop calls it instead of `choose`; when it has
    `learn_in`, instead of `learn` (either may be defined alone). It still needs `policy`.
    """

    def choose_in(self, state: State, context: Context, rng: Rng) -> Union[Action, str]:
        ...

    def learn_in(self, transition: Transition, context: Context) -> None:
        ...

    def policy(self, state: State) -> Sequence[float]:
        ...


Factory = Callable[[Mapping[str, Any], int], Any]
"""`factory(params, player) -> learner`."""


class LearnerCheckError(LearnerError):
    """A learner failed the conformance check: `failures` lists every failure found.

    At most one failure per payoff of the check (high payoffs 1, 2, 4, 8, 16, 32; low 1).
    """

    def __init__(self, failures: List[str]):
        self.failures = list(failures)
        super().__init__(
            "the learner fails the conformance check:\n" + "\n".join(f"- {f}" for f in self.failures)
        )


def register_learner(name: str, factory: Factory, *, params: Iterable[str] = ()) -> None:
    """Register a Python learner under `name`, usable in any experiment run from Python.

    `factory(params, player)` builds one learner (see the module's docstring); `params` names the
    keys the learner takes in `[adaptive.params.NAME]` (any other key is refused by `crl.run`).
    Registering a name again replaces the learner; a built-in learner's name is refused
    (ValueError), as is a name that is not letters, digits, `-`, `_` and `.`. One string is
    one parameter's name (`params="epsilon"`, not its letters).
    """
    _crl.register_learner(name, factory, [params] if isinstance(params, str) else list(params))


def unregister_learner(name: str) -> bool:
    """Remove the Python learner `name`; whether it was registered."""
    return _crl.unregister_learner(name)


def registered_learners() -> List[str]:
    """The names of the Python learners registered, sorted."""
    return _crl.registered_learners()


def check_learner(factory: Factory, *, params: Optional[Mapping[str, Any]] = None) -> None:
    """Run the conformance check on the learners `factory` builds; None, or LearnerCheckError.

    The same check as the Rust learners' (`crl::conformance::check_learner`): 300 rounds against
    a made-up opponent at each high payoff 1, 2, 4, 8, 16, 32 (low 1), with the factory called as
    `factory(params or {}, 0)`. It checks that every policy is a distribution before and after
    learning, that values stay finite, that the same seed gives the same choices and policies
    (no hidden or shared state, no other source of randomness) and that no method raises or
    returns the wrong type.
    """
    failures = _crl.check_learner(factory, dict(params or {}))
    if failures:
        raise LearnerCheckError(failures)
