"""Random actions through one episode of the PettingZoo environment, printing the rewards.

Run from the repository root: python python/examples/pettingzoo_random.py [CONDITION]
Each step is one counted round in the embodied arena (Freire et al.; Hawkins & Goldstone 2016's
high-dynamic condition by default): the actions are drawn at random, the reactive layer and the
inhibitor play them out, and the payoffs come back as rewards.
"""

import sys
from pathlib import Path

from crl.env import ACTIONS, BattleOfTheExes

PAPER = Path(__file__).resolve().parents[2] / "experiments" / "paper.toml"
condition = sys.argv[1] if len(sys.argv) > 1 else "high-dynamic"

env = BattleOfTheExes(PAPER, condition=condition, rounds=10)
observations, infos = env.reset(seed=1)
for i, agent in enumerate(env.agents):
    env.action_space(agent).seed(i)  # seeded, so the example prints the same every time
totals = dict.fromkeys(env.possible_agents, 0.0)
print(f"{'round':>5}  {'player_1':>8}  {'player_2':>8}  {'reward_1':>8}  {'reward_2':>8}  steps")
while env.agents:
    actions = {agent: env.action_space(agent).sample() for agent in env.agents}
    observations, rewards, terminations, truncations, infos = env.step(actions)
    for agent, r in rewards.items():
        totals[agent] += r
    info = infos["player_1"]
    print(
        f"{info['round']:>5}  {ACTIONS[actions['player_1']]:>8}  {ACTIONS[actions['player_2']]:>8}"
        f"  {rewards['player_1']:>8.1f}  {rewards['player_2']:>8.1f}  {info['steps']}"
    )
print(f"total  {'':>8}  {'':>8}  {totals['player_1']:>8.1f}  {totals['player_2']:>8.1f}")
