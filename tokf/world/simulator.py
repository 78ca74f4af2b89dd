"""A batch of cases stepping together: the world as a rollout or a benchmark sees it."""

from __future__ import annotations

import numpy as np

from tokf.world.observe import CommunicationGraph, communication_graph, field_of_view
from tokf.world.step import _batched, shield


class Simulator:
    """``B`` cases of ``N`` agents each, stepped in one call with SPEC §1 shielding.

    Keeps the trajectory (``history``: positions at every step) and the count of overridden
    moves per agent, which is what the metrics of SPEC §5 are computed from.
    """

    def __init__(
        self,
        obstacles: np.ndarray,
        starts: np.ndarray,
        goals: np.ndarray,
        seed: int = 0,
        obs_radius: int = 5,
        comm_radius: float = 7.0,
    ) -> None:
        starts = np.asarray(starts, dtype=np.int64)
        if starts.ndim == 2:
            starts = starts[None]
        self.goals = np.asarray(goals, dtype=np.int64).reshape(starts.shape)
        self.obstacles = _batched(obstacles, starts.shape[0])
        self.positions = starts.copy()
        self.obs_radius = obs_radius
        self.comm_radius = comm_radius
        self.rng = np.random.default_rng(seed)
        self.history = [self.positions]
        self.shielded_moves = np.zeros(starts.shape[:2], dtype=np.int64)

    @property
    def batch_size(self) -> int:
        return self.positions.shape[0]

    @property
    def num_agents(self) -> int:
        return self.positions.shape[1]

    @property
    def time(self) -> int:
        return len(self.history) - 1

    def on_goal(self) -> np.ndarray:
        """``B x N`` bool: which agents stand on their goals now."""
        return (self.positions == self.goals).all(-1)

    def observe(self) -> np.ndarray:
        """``B x N x 3 x fov x fov`` fields of view."""
        return field_of_view(self.obstacles, self.positions, self.goals, self.obs_radius)

    def graph(self) -> CommunicationGraph:
        return communication_graph(self.positions, self.goals, self.comm_radius)

    def step(self, actions: np.ndarray) -> np.ndarray:
        """Apply ``B x N`` actions with shielding; returns the executed actions."""
        result = shield(self.obstacles, self.positions, actions, self.rng)
        self.positions = result.positions
        self.shielded_moves += result.shielded
        self.history.append(self.positions)
        return result.actions

    def trajectory(self) -> np.ndarray:
        """``T+1 x B x N x 2``: every position so far."""
        return np.stack(self.history)
