"""What an agent knows (SPEC §2): its field of view and the communication graph.

Both are computed for a whole batch at once: ``positions`` and ``goals`` are ``B x N x 2``,
``obstacles`` is ``B x H x W`` or a single shared ``H x W`` map.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tokf.world.fields import GoalFields
from tokf.world.step import _batched

DENSE_MAX_AGENTS = 1024  # per case; beyond it the graph comes from a spatial hash (faster there)

OBSTACLE_CHANNEL, GOAL_CHANNEL, AGENT_CHANNEL, COST_TO_GO_CHANNEL = 0, 1, 2, 3
# The cost-to-go channel holds clip(d(cell) - d(own cell), -C, C) + C as uint8 (C below); a
# blocked, unreachable or off-map cell reads 2C, "as far as it gets". A model decodes it to
# [-1, 1] as (value - C) / C.
COST_TO_GO_CLIP = 10


def field_of_view(
    obstacles: np.ndarray,
    positions: np.ndarray,
    goals: np.ndarray,
    obs_radius: int = 5,
    distances: np.ndarray | GoalFields | None = None,
) -> np.ndarray:
    """The ``B x N x 3 x fov x fov`` uint8 observation, ``fov = 2 * obs_radius + 1``.

    Channel 0: obstacles, cells outside the map read as obstacles. Channel 1: the agent's own
    goal, or, when the goal lies outside the window, the border cell in the goal's direction
    (the goal's offset scaled onto the window's border). Channel 2: the other agents.

    With ``distances`` (each agent's BFS distance field to its own goal, ``B x N x H x W`` or
    ``1 x N x H x W`` shared by the batch, ``-1`` where unreachable: :func:`distance_fields`;
    or already padded by ``obs_radius``, ``distance_fields(..., pad=obs_radius)``, told apart
    by their shape; or a rollout's :class:`tokf.world.fields.GoalFields`), a fourth channel:
    the cost-to-go over the window relative to the agent's cell (:data:`COST_TO_GO_CLIP`).
    Using it means each robot knows the static map.
    """
    positions = np.asarray(positions, dtype=np.int64)
    goals = np.asarray(goals, dtype=np.int64)
    batch, num_agents = positions.shape[:2]
    obstacles = _batched(obstacles, batch)
    height, width = obstacles.shape[1:]
    radius = int(obs_radius)
    fov = 2 * radius + 1

    # One padded uint8 stack per case: obstacles (the border reads as obstacle), an empty goal
    # channel and the agents; every agent's window is then one gather from a sliding view.
    padded = np.zeros((batch, 3, height + 2 * radius, width + 2 * radius), dtype=np.uint8)
    padded[:, OBSTACLE_CHANNEL] = 1
    padded[:, OBSTACLE_CHANNEL, radius : radius + height, radius : radius + width] = obstacles
    case_index = np.broadcast_to(np.arange(batch)[:, None], (batch, num_agents))
    padded[case_index, AGENT_CHANNEL, positions[..., 0] + radius, positions[..., 1] + radius] = 1
    windows = np.lib.stride_tricks.sliding_window_view(padded, (fov, fov), axis=(2, 3))
    # windows[b, ch, r, c] is the fov x fov window centred on map cell (r, c) of case b.
    observation = windows[
        case_index[..., None],
        np.arange(3),
        positions[..., 0, None],
        positions[..., 1, None],
    ]  # B x N x 3 x fov x fov, a copy
    observation[:, :, AGENT_CHANNEL, radius, radius] = 0  # the agent itself is not "other"

    offset = goals - positions
    reach = np.abs(offset).max(axis=-1, keepdims=True)
    # Outside the window: scale the offset so that its larger component lands on the border.
    scale = np.where(reach > radius, radius / np.maximum(reach, 1), 1.0)
    goal_cell = np.rint(offset * scale).astype(np.int64) + radius
    agent_index = np.broadcast_to(np.arange(num_agents)[None, :], (batch, num_agents))
    observation[case_index, agent_index, GOAL_CHANNEL, goal_cell[..., 0], goal_cell[..., 1]] = 1
    if distances is None:
        return observation
    if isinstance(distances, GoalFields):
        cost_to_go = cost_to_go_window(distances, positions, radius)
    else:
        padded = np.shape(distances)[-2:] == (height + 2 * radius, width + 2 * radius)
        cost_to_go = cost_to_go_window(distances, positions, radius, padded)
    return np.concatenate([observation, cost_to_go[:, :, None]], axis=2)


def cost_to_go_window(
    distances: np.ndarray | GoalFields,
    positions: np.ndarray,
    radius: int,
    padded: bool = False,
) -> np.ndarray:
    """``B x N x fov x fov`` uint8: each agent's distance-to-goal over its window, relative to
    its own cell, clipped to ``[-C, C]`` and shifted by ``C``; ``2C`` where blocked.

    ``distances`` as :func:`tokf.world.grid.distance_fields` gives them, ``H x W`` per field,
    or with ``padded``, already padded by ``radius`` (``distance_fields(..., pad=radius)``),
    which a rollout computes once instead of padding every field at every step; or the
    robots' :class:`tokf.world.fields.GoalFields`.
    """
    clip = COST_TO_GO_CLIP
    if isinstance(distances, GoalFields):
        window = distances.windows(positions, radius)
    else:
        window = _windows(np.asarray(distances), positions, radius, padded)
    own = window[..., radius, radius][..., None, None]
    relative = np.clip(window - own, -clip, clip) + clip
    return np.where(window < 0, 2 * clip, relative).astype(np.uint8)


def _windows(distances: np.ndarray, positions: np.ndarray, radius: int, padded: bool) -> np.ndarray:
    batch, num_agents = positions.shape[:2]
    fov = 2 * radius + 1
    if not padded:
        distances = np.pad(
            distances, ((0, 0), (0, 0), (radius, radius), (radius, radius)), constant_values=-1
        )
    windows = np.lib.stride_tricks.sliding_window_view(distances, (fov, fov), axis=(2, 3))
    case = np.arange(batch)[:, None] if distances.shape[0] > 1 else np.zeros((batch, 1), int)
    return windows[case, np.arange(num_agents)[None], positions[..., 0], positions[..., 1]]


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
    if num_agents <= DENSE_MAX_AGENTS:
        target_node, source_node = _dense_pairs(positions, comm_radius)
    else:
        target_node, source_node = _bucket_pairs(positions, comm_radius)
    flat_positions = positions.reshape(-1, 2)
    edge_displacement = flat_positions[source_node] - flat_positions[target_node]
    to_goal = (goals - positions).reshape(-1, 2)
    towards = (
        edge_displacement[:, 0] * to_goal[target_node, 0]
        + edge_displacement[:, 1] * to_goal[target_node, 1]
    ) >= 0
    edge_index = np.stack([source_node, target_node])
    return CommunicationGraph(edge_index, edge_displacement, towards, batch * num_agents)


def _dense_pairs(positions: np.ndarray, comm_radius: float) -> tuple[np.ndarray, np.ndarray]:
    """(target, source) nodes of every edge, sorted by target then source: dense ``B x N x N``
    squared distances, one coordinate at a time in the narrowest integer type that holds them;
    for teams up to a few thousand far faster than any spatial index in Python."""
    num_agents = positions.shape[1]
    extent = int(np.abs(positions).max(initial=0))
    small = np.int16 if extent < 90 else np.int32 if extent < 23_000 else np.int64
    rows = positions[..., 0].astype(small)
    cols = positions[..., 1].astype(small)
    d_rows = rows[:, None, :] - rows[:, :, None]  # [b, i, j] = r_j - r_i
    d_cols = cols[:, None, :] - cols[:, :, None]
    squared = d_rows * d_rows
    squared += d_cols * d_cols
    # Integer squared distances: d <= r^2 exactly when d <= floor(r^2); no float temporaries.
    limit = min(int(np.floor(comm_radius**2)), int(np.iinfo(small).max)) if comm_radius >= 0 else -1
    adjacent = squared <= limit
    adjacent[:, np.arange(num_agents), np.arange(num_agents)] = False
    # Flat index of [b, i, j] is (b * N + i) * N + j: sorted by case, target, source.
    flat = np.flatnonzero(adjacent)
    target_node = flat // num_agents
    source_node = target_node - target_node % num_agents + flat % num_agents
    return target_node, source_node


def _bucket_pairs(positions: np.ndarray, comm_radius: float) -> tuple[np.ndarray, np.ndarray]:
    """:func:`_dense_pairs`'s edges from a spatial hash: robots bucketed into squares of side
    ``ceil(comm_radius)``, each paired with the robots of its own and the eight adjacent
    buckets only; work and memory linear in robots (thousands to tens of thousands)."""
    batch, num_agents = positions.shape[:2]
    side = max(int(np.ceil(comm_radius)), 1)
    limit = int(np.floor(comm_radius**2)) if comm_radius >= 0 else -1
    flat = positions.reshape(-1, 2)
    bucket_rows = flat[:, 0] // side + 1  # >= 0 with a margin row of buckets on each side
    bucket_cols = flat[:, 1] // side + 1
    span_rows, span_cols = int(bucket_rows.max()) + 2, int(bucket_cols.max()) + 2
    case = np.arange(batch * num_agents) // num_agents
    key = (case * span_rows + bucket_rows) * span_cols + bucket_cols
    order = np.argsort(key, kind="stable")
    sorted_key = key[order]
    targets, sources = [], []
    for d_row in (-1, 0, 1):
        for d_col in (-1, 0, 1):
            wanted = key + d_row * span_cols + d_col
            first = np.searchsorted(sorted_key, wanted, side="left")
            count = np.searchsorted(sorted_key, wanted, side="right") - first
            target = np.repeat(np.arange(len(key)), count)
            # The k-th member of the bucket: first + k, k counted within each target's run.
            within = np.arange(count.sum()) - np.repeat(np.cumsum(count) - count, count)
            source = order[np.repeat(first, count) + within]
            offset = flat[source] - flat[target]
            near = (offset * offset).sum(-1) <= limit
            near &= source != target
            targets.append(target[near])
            sources.append(source[near])
    target, source = np.concatenate(targets), np.concatenate(sources)
    edges = np.lexsort((source, target))
    return target[edges], source[edges]
