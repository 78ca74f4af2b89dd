"""Joint plans and rollouts as lists of per-agent paths (SPEC §6), and their validity check;
turning robots' plans of actions too (:func:`check_turning_actions`)."""

from __future__ import annotations

import numpy as np

from tokf.world.step import joint_move_conflicts


def pad_paths(paths: list[np.ndarray], length: int | None = None) -> np.ndarray:
    """Stack per-agent paths into ``T x N x 2``; a path that ends early stays at its last cell."""
    horizon = max(len(p) for p in paths) if length is None else length
    out = np.empty((horizon, len(paths), 2), dtype=np.int64)
    for agent, path in enumerate(paths):
        path = np.asarray(path, dtype=np.int64).reshape(-1, 2)
        steps = min(len(path), horizon)
        out[:steps, agent] = path[:steps]
        out[steps:, agent] = path[steps - 1]
    return out


def trim_paths(positions: np.ndarray, goals: np.ndarray) -> list[np.ndarray]:
    """From ``T x N x 2`` positions, each agent's path up to when it last arrives at its goal.

    An agent not on its goal at the end keeps its whole path.
    """
    positions = np.asarray(positions)
    costs = arrival_times(positions, goals)
    return [
        positions[: max(int(c), 0) + 1, agent].copy() if c >= 0 else positions[:, agent].copy()
        for agent, c in enumerate(costs)
    ]


def arrival_times(positions: np.ndarray, goals: np.ndarray) -> np.ndarray:
    """Per agent, the step from which it stays on its goal to the end; -1 if not on it at the end.

    ``positions`` is ``T x N x 2``; the sum of these over agents is the flowtime (SPEC §5).
    """
    positions = np.asarray(positions)
    on_goal = (positions == np.asarray(goals)[None]).all(-1)  # T x N
    horizon = len(positions)
    # Index of the last step off the goal, plus one; 0 when on it throughout.
    off = ~on_goal
    last_off = np.where(off.any(0), horizon - 1 - np.argmax(off[::-1], axis=0), -1)
    return np.where(on_goal[-1], last_off + 1, -1)


def first_arrival_times(positions: np.ndarray, goals: np.ndarray) -> np.ndarray:
    """Per agent, the first step at which it stands on its goal; -1 if it never does.

    Li et al.'s protocol latches an agent's "reached" flag there; their flowtime sums these.
    """
    on_goal = (np.asarray(positions) == np.asarray(goals)[None]).all(-1)  # T x N
    return np.where(on_goal.any(0), np.argmax(on_goal, axis=0), -1)


def check_paths(
    obstacles: np.ndarray, starts: np.ndarray, goals: np.ndarray | None, paths: list[np.ndarray]
) -> list[str]:
    """Every violation of SPEC §1 in a joint plan (empty list: valid).

    Checks that each path starts at its start, that every joint step is a valid move (no
    obstacle, no leaving the map, no vertex or swap conflict, agents that finished early stay),
    and, when ``goals`` is given, that every path ends on its goal.
    """
    problems = []
    if len(paths) != len(starts):
        return [f"{len(paths)} paths for {len(starts)} agents"]
    for agent, (path, start) in enumerate(zip(paths, np.asarray(starts).tolist())):
        if len(path) == 0:
            problems.append(f"agent {agent} has an empty path")
        elif list(np.asarray(path)[0]) != list(start):
            problems.append(f"agent {agent}'s path starts at {list(path[0])}, not {start}")
        elif goals is not None and list(np.asarray(path)[-1]) != list(np.asarray(goals)[agent]):
            problems.append(f"agent {agent}'s path ends at {list(path[-1])}, not its goal")
    if problems:
        return problems
    joint = pad_paths(paths)
    for t in range(len(joint) - 1):
        problems += [
            f"step {t}->{t + 1}: {p}"
            for p in joint_move_conflicts(obstacles, joint[t], joint[t + 1])
        ]
    if len(joint) == 1:
        problems += [f"step 0: {p}" for p in joint_move_conflicts(obstacles, joint[0], joint[0])]
    return problems


def check_turning_actions(
    obstacles: np.ndarray, starts: np.ndarray, actions: np.ndarray
) -> list[str]:
    """Every violation of the turning robots' rules (:mod:`tokf.world.turning`) in a joint
    plan of turning actions (``T x N``: F, R, C, W codes) from ``starts`` (``N x 2``), every
    robot facing east at the start (empty list: valid). Each step is judged by the loop-based
    referee, :func:`tokf.world.turning.turning_conflicts`."""
    from tokf.world.turning import turning_conflicts, turning_step

    positions = np.asarray(starts, dtype=np.int64)
    orientations = np.zeros(len(positions), dtype=np.int64)
    problems = []
    for t, step in enumerate(np.asarray(actions, dtype=np.int64)):
        broken = turning_conflicts(obstacles, positions, orientations, step)
        problems += [f"step {t}->{t + 1}: {problem}" for problem in broken]
        positions, orientations = turning_step(positions, orientations, step)
    return problems
