"""PIBT: Priority Inheritance with Backtracking (Okumura et al. 2022) as a collision shield.

Given each agent's ranking of its five actions (its policy's preferences: CS-PIBT,
Veerapaneni et al. 2024; or its BFS distance to its goal: plain PIBT), one call decides a
joint move that obeys SPEC §1 by construction (no vertex conflict, no swap, nothing off the
map or into an obstacle; following is allowed).

The procedure, per case:

- Agents decide in decreasing priority. An undecided agent ``i`` tries its actions in ranked
  order and takes the first whose target cell is not yet claimed for the next step and is not
  the current cell of the agent that pushed it (its *parent*: that would be a swap).
- When the target cell holds an undecided agent ``k``, ``k`` inherits ``i``'s turn and decides
  at once, with ``i`` as its parent. If ``k`` cannot move away it stays, the cell is its, and
  ``i`` goes on to its next action (backtracking). An agent with no action left stays.
- Decisions pass only between agents in adjacent cells (a push goes to the occupant of the
  cell one wants), which is what makes PIBT a decentralized protocol.

Priorities (:func:`update_priorities`): an agent's priority is its number of consecutive steps
off its goal plus a tie-break ``epsilon`` in ``[0, 1)``, unique within a case; it resets to
``epsilon`` on arrival. ``epsilon`` is a seeded random permutation ``rank / N``, drawn once per
case (Okumura et al.'s rule).

Plain NumPy and Python: the recursion is inherently sequential within a case; cases of a batch
are independent.
"""

from __future__ import annotations

import sys

import numpy as np

from tokf.world.grid import ACTIONS, IDLE, valid_targets


def initial_priorities(num_agents: int, rngs: list[np.random.Generator]) -> np.ndarray:
    """``B x N`` tie-breaks ``epsilon``: a permutation of ``0, 1/N, ..., (N-1)/N`` per case."""
    return np.stack([rng.permutation(num_agents) / max(num_agents, 1) for rng in rngs])


def update_priorities(
    priorities: np.ndarray, epsilon: np.ndarray, on_goal: np.ndarray
) -> np.ndarray:
    """One step of the priority clock: +1 off the goal, back to ``epsilon`` on it."""
    return np.where(on_goal, epsilon, priorities + 1.0)


def pibt_moves(
    obstacles: np.ndarray,
    positions: np.ndarray,
    rankings: np.ndarray,
    priorities: np.ndarray,
    goals: np.ndarray | None = None,
) -> np.ndarray:
    """``B x N`` actions of one PIBT step.

    ``obstacles`` ``B x H x W``; ``positions`` ``B x N x 2`` (pairwise distinct per case);
    ``rankings`` ``B x N x 5``: each agent's actions, most preferred first (actions into
    obstacles or off the map are skipped wherever they stand); ``priorities`` ``B x N``.
    ``goals`` (``B x N x 2``, optional): pushed agents give way, see :func:`pibt_case`.
    """
    obstacles = np.asarray(obstacles, dtype=bool)
    positions = np.asarray(positions, dtype=np.int64)
    batch, num_agents = positions.shape[:2]
    width = obstacles.shape[2]
    valid = valid_targets(obstacles, positions)
    valid_ranked = np.take_along_axis(valid, rankings, -1)
    target = positions[..., None, :] + ACTIONS[rankings]  # B x N x 5 x 2, in ranked order
    cell = target[..., 0] * width + target[..., 1]
    here = positions[..., 0] * width + positions[..., 1]
    order = np.argsort(-priorities, axis=1, kind="stable")
    goal_cells = None if goals is None else goals[..., 0] * width + goals[..., 1]
    actions = np.full((batch, num_agents), IDLE, dtype=np.int64)
    # A push chain can be as long as the team: let the recursion go that deep.
    limit = sys.getrecursionlimit()
    sys.setrecursionlimit(max(limit, 2 * num_agents + 100))
    try:
        for case in range(batch):
            candidates = [
                [(int(a), int(c)) for a, c, ok in zip(ranks, cells, oks) if ok]
                for ranks, cells, oks in zip(
                    rankings[case].tolist(), cell[case].tolist(), valid_ranked[case].tolist()
                )
            ]
            avoid = None if goal_cells is None else goal_cells[case].tolist()
            actions[case] = pibt_case(
                candidates, here[case].tolist(), order[case].tolist(), avoid
            )
    finally:
        sys.setrecursionlimit(limit)
    return actions


def pibt_case(
    candidates: list[list[tuple[int, int]]],
    here: list[int],
    order: list[int],
    avoid: list[int] | None = None,
) -> list[int]:
    """One case's PIBT step: the action of every agent.

    ``candidates[i]``: agent i's (action, target cell) pairs in ranked order, valid moves only
    (its stay included); ``here[i]`` its current cell; ``order``: who decides first (every
    agent, decreasing priority). An agent with one candidate is held to it where it can be,
    which is how LaCAM imposes its constraints (:mod:`tokf.expert.lacam`). Call with the
    recursion limit above ``2 N`` (:func:`pibt_moves` sets it).

    ``avoid[i]`` (optional; each agent's goal cell): an agent pushed by ``i`` tries every other
    cell before ``avoid[i]`` ("give way"): it steps aside rather than onto the goal of the one
    pushing it, which breaks the livelock of two robots whose ways home cross each other's
    goals (each pushed onto the other's goal, in turn, for ever). The pusher tells its
    goal to the adjacent robot it pushes: still a message between neighbours only.
    """
    occupant = {cell: agent for agent, cell in enumerate(here)}
    claimed: dict[int, int] = {}  # cell -> the agent that will stand there next step
    chosen = [-1] * len(here)

    def decide(agent: int, parent: int) -> bool:
        options = candidates[agent]
        if avoid is not None and parent >= 0:
            blocked = avoid[parent]
            options = [o for o in options if o[1] != blocked] + [
                o for o in options if o[1] == blocked
            ]
        for action, cell in options:
            if cell in claimed or (parent >= 0 and cell == here[parent]):
                continue
            claimed[cell] = agent
            chosen[agent] = action
            pushed = occupant.get(cell, agent)
            if pushed != agent and chosen[pushed] < 0 and not decide(pushed, agent):
                continue  # the occupant stays (the cell is now its): try the next action
            return True
        claimed[here[agent]] = agent  # nothing left: stay (a parent that wanted it backs off)
        chosen[agent] = IDLE
        return False

    for agent in order:
        if chosen[agent] < 0:
            decide(agent, -1)
    return chosen
