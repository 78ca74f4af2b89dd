"""What an agent knows (SPEC §2): its field of view and the communication graph.

Both are computed for a whole batch at once: ``positions`` and ``goals`` are ``B x N x 2``,
``obstacles`` is ``B x H x W`` or a single shared ``H x W`` map.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tokf.world.step import _batched

OBSTACLE_CHANNEL, GOAL_CHANNEL, AGENT_CHANNEL = 0, 1, 2


def field_of_view(
    obstacles: np.ndarray, positions: np.ndarray, goals: np.ndarray, obs_radius: int = 5
) -> np.ndarray:
    """The ``B x N x 3 x fov x fov`` uint8 observation, ``fov = 2 * obs_radius + 1``.

    Channel 0: obstacles, cells outside the map read as obstacles. Channel 1: the agent's own
    goal, or, when the goal lies outside the window, the border cell in the goal's direction
    (the goal's offset scaled onto the window's border). Channel 2: the other agents.
    """
    positions = np.asarray(positions, dtype=np.int64)
    goals = np.asarray(goals, dtype=np.int64)
    batch, num_agents = positions.shape[:2]
    obstacles = _batched(obstacles, batch)
    height, width = obstacles.shape[1:]
    radius = int(obs_radius)
    fov = 2 * radius + 1
    window = np.arange(fov)

    padded_obstacles = np.pad(
        obstacles, ((0, 0), (radius, radius), (radius, radius)), constant_values=True
    )
    occupancy = np.zeros((batch, height + 2 * radius, width + 2 * radius), dtype=bool)
    case_index = np.broadcast_to(np.arange(batch)[:, None], (batch, num_agents))
    occupancy[case_index, positions[..., 0] + radius, positions[..., 1] + radius] = True

    # Window of agent (b, n) in padded coordinates starts at its own position.
    rows = positions[..., 0, None, None] + window[:, None]  # B x N x fov x 1
    cols = positions[..., 1, None, None] + window[None, :]  # B x N x 1 x fov
    cases = np.arange(batch)[:, None, None, None]
    observation = np.zeros((batch, num_agents, 3, fov, fov), dtype=np.uint8)
    observation[:, :, OBSTACLE_CHANNEL] = padded_obstacles[cases, rows, cols]
    observation[:, :, AGENT_CHANNEL] = occupancy[cases, rows, cols]
    observation[:, :, AGENT_CHANNEL, radius, radius] = 0  # the agent itself is not "other"

    offset = goals - positions
    reach = np.abs(offset).max(axis=-1, keepdims=True)
    # Outside the window: scale the offset so that its larger component lands on the border.
    scale = np.where(reach > radius, radius / np.maximum(reach, 1), 1.0)
    goal_cell = np.rint(offset * scale).astype(np.int64) + radius
    agent_index = np.broadcast_to(np.arange(num_agents)[None, :], (batch, num_agents))
    observation[case_index, agent_index, GOAL_CHANNEL, goal_cell[..., 0], goal_cell[..., 1]] = 1
    return observation


@dataclass
class CommunicationGraph:
    """The communication graph of a batch, flattened into one graph of ``B * N`` nodes.

    Node ``b * N + i`` is agent i of case b. ``edge_index`` is ``2 x E`` in PyG's layout,
    row 0 the source (the neighbour j sending its message), row 1 the target (the agent i
    receiving it); edges are sorted by target, then source. ``displacement`` is ``p_j - p_i``;
    ``towards`` is True when j lies in i's towards half-plane, ``(p_j - p_i) . (g_i - p_i) >= 0``
    (always True for an agent on its goal).
    """

    edge_index: np.ndarray  # 2 x E int64
    displacement: np.ndarray  # E x 2 int64
    towards: np.ndarray  # E bool
    num_nodes: int


def communication_graph(
    positions: np.ndarray, goals: np.ndarray, comm_radius: float = 7.0
) -> CommunicationGraph:
    """Agents within Euclidean distance ``comm_radius`` of each other are neighbours."""
    positions = np.asarray(positions, dtype=np.int64)
    goals = np.asarray(goals, dtype=np.int64)
    if positions.ndim == 2:
        positions, goals = positions[None], goals[None]
    batch, num_agents = positions.shape[:2]
    # Dense B x N x N distances: for the sizes we simulate (N up to a few hundred per case)
    # this is a few MB and far faster than any spatial index in Python.
    displacement = positions[:, None, :, :] - positions[:, :, None, :]  # [b, i, j] = p_j - p_i
    squared = (displacement**2).sum(-1)
    adjacent = squared <= comm_radius**2
    adjacent[:, np.arange(num_agents), np.arange(num_agents)] = False
    case, target, source = np.nonzero(adjacent)
    edge_displacement = displacement[case, target, source]
    to_goal = (goals - positions)[case, target]
    towards = (edge_displacement * to_goal).sum(-1) >= 0
    edge_index = np.stack([case * num_agents + source, case * num_agents + target])
    return CommunicationGraph(edge_index, edge_displacement, towards, batch * num_agents)
