"""The PIBT baseline (``policy=pibt``): nothing learned, each agent prefers the moves that
shorten its own BFS distance to its goal, and PIBT (:mod:`tokf.world.pibt`) decides the joint
move. The CS-PIBT authors ask every learned planner to report it: a learned planner that does
not beat it has learned nothing.
"""

from __future__ import annotations

import numpy as np

from tokf.rollout.execution import Execution, ScoredPolicy
from tokf.world.grid import ACTIONS, FAR, IDLE
from tokf.world.turning import HEADING_MOVES, MOVE_HEADINGS, turning_distances, turns_between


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
        if self.orientations is not None:
            distance = self._turning_costs(positions, distance)
        ties = np.stack([rng.random((num_agents, len(ACTIONS))) for rng in self._rngs])
        return -(distance + 0.5 * ties)

    def _turning_costs(self, positions: np.ndarray, distance: np.ndarray) -> np.ndarray:
        """``B x N x 5``: each move's steps to the goal for a turning robot (class docstring),
        from the moves' BFS distances ``distance``; ``FAR`` stays ``FAR``."""
        orientations = self.orientations
        targets = positions[..., None, :] + ACTIONS  # B x N x 5 x 2: the cells moved into
        around = targets[..., None, :] + ACTIONS[HEADING_MOVES]  # and their four neighbours
        around_distance = self.fields.at(around[..., 0], around[..., 1], far=FAR)
        headings = np.append(MOVE_HEADINGS, 0)  # the way each move faces (staying: unused)
        facing = np.where(np.arange(5) == IDLE, orientations[..., None], headings)
        onward = turning_distances(distance, around_distance, facing[..., None])[..., 0]
        turns = turns_between(orientations[..., None], facing)
        costs = turns + 1 + onward
        return np.where(distance >= FAR, FAR, costs)
