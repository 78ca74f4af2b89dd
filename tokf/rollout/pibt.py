"""The PIBT baseline (``policy=pibt``): nothing learned, each agent prefers the moves that
shorten its own BFS distance to its goal, and PIBT (:mod:`tokf.world.pibt`) decides the joint
move. The CS-PIBT authors ask every learned planner to report it: a learned planner that does
not beat it has learned nothing.
"""

from __future__ import annotations

import numpy as np

from tokf.rollout.execution import Execution, ScoredPolicy
from tokf.world.grid import ACTIONS, FAR, IDLE


class PibtPolicy(ScoredPolicy):
    """Greedy PIBT: score of an action = minus the BFS distance of its target cell to the
    agent's goal; ties (several cells equally close) are broken at random at every step, from
    the case's seeded stream, as Okumura et al.'s PIBT does."""

    def __init__(self, execution: Execution | None = None, name: str = "pibt") -> None:
        self.execution = execution or Execution(shield="pibt")
        self.name = name

    def _reads_fields(self) -> bool:
        return True  # the five moves of every robot

    def _scores(self, positions: np.ndarray) -> np.ndarray:
        num_agents = positions.shape[1]
        distance = self._move_distances(positions, far=FAR)
        premium = self._traffic_premium(positions, distance)  # 0 without traffic guidance
        ties = np.stack([rng.random((num_agents, len(ACTIONS))) for rng in self._rngs])
        if self.orientations is None:
            return -(distance + premium + 0.5 * ties)
        # Turning: the steps home first; among equal ones the move whose cell is closer (a
        # step home before a wait: a turn can be taken later at no cost), then at random.
        closer = np.clip(distance - distance[..., IDLE, None], -1, 1) + 1  # 0, 1 or 2
        steps = self._turning_costs(positions, distance) + premium
        return -(steps + 0.25 * closer + 0.2 * ties)
