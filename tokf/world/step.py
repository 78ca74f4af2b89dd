"""The joint-move rules of SPEC §1 and collision shielding, batched over cases and agents.

Everything here works on a batch of ``B`` cases with ``N`` agents each: ``obstacles`` is
``B x H x W`` (or one ``H x W`` map shared by all), ``positions`` ``B x N x 2``, ``actions``
``B x N``. No Python loop runs over agents or cases; the shielding loop runs once per round of
conflict resolution, which is a handful of rounds even with hundreds of agents.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tokf.world.grid import ACTIONS, IDLE


def _batched(obstacles: np.ndarray, batch: int) -> np.ndarray:
    obstacles = np.asarray(obstacles, dtype=bool)
    if obstacles.ndim == 2:
        obstacles = np.broadcast_to(obstacles, (batch, *obstacles.shape))
    return obstacles


def _cell_ids(positions: np.ndarray, height: int, width: int) -> np.ndarray:
    """Flat ids unique over the whole batch: case b's cells are ``b*H*W + r*W + c``."""
    batch = positions.shape[0]
    offset = (np.arange(batch, dtype=np.int64) * (height * width))[:, None]
    return offset + positions[..., 0] * width + positions[..., 1]


@dataclass
class StepResult:
    """The outcome of one shielded step of a batch."""

    positions: np.ndarray  # B x N x 2, after the step
    actions: np.ndarray  # B x N, the actions actually executed (overridden moves are IDLE)
    shielded: np.ndarray  # B x N bool, True where the requested move was overridden


def shield(
    obstacles: np.ndarray,
    positions: np.ndarray,
    actions: np.ndarray,
    rng: np.random.Generator,
) -> StepResult:
    """Apply the actions with SPEC §1 collision shielding.

    A move off the map or into an obstacle becomes idle; both agents of a swap idle; when
    several agents claim one cell, a random one (from ``rng``) keeps its move and the others idle,
    and if the cell's occupant stays, all claimants idle. Rounds repeat until the joint move is
    valid. Positions of a case must be pairwise distinct on entry.
    """
    positions = np.asarray(positions, dtype=np.int64)
    actions = np.asarray(actions, dtype=np.int64)
    batch, num_agents = actions.shape
    obstacles = _batched(obstacles, batch)
    height, width = obstacles.shape[1:]
    if num_agents == 0:
        return StepResult(positions.copy(), actions.copy(), np.zeros(actions.shape, bool))
    if actions.min() < 0 or actions.max() > IDLE:
        raise ValueError(f"actions must be in 0..{IDLE}, got {actions.min()}..{actions.max()}")

    target = positions + ACTIONS[actions]
    rows, cols = target[..., 0], target[..., 1]
    on_map = (rows >= 0) & (rows < height) & (cols >= 0) & (cols < width)
    case_index = np.broadcast_to(np.arange(batch)[:, None], (batch, num_agents))
    blocked = ~on_map
    blocked[on_map] = obstacles[case_index[on_map], rows[on_map], cols[on_map]]
    moving = ((actions != IDLE) & ~blocked).ravel()
    shielded = ((actions != IDLE) & blocked).ravel()

    here = _cell_ids(positions, height, width).ravel()
    # A mover's target never changes; an agent whose move is overridden stays at ``here``.
    there = np.where(moving, _cell_ids(target, height, width).ravel(), here)
    agents = np.arange(here.size)
    total_cells = batch * height * width
    # Who stands where now: -1 for empty cells. Current positions are distinct, so it's a map.
    occupant = np.full(total_cells, -1, dtype=np.int64)
    occupant[here] = agents
    # What a round asks of the cells, computed once: the occupant of each agent's target
    # (itself for an idle agent), whether that occupant would swap with it, and the number of
    # movers still claiming each cell (kept up to date as moves are overridden).
    ahead = occupant[there]
    has_ahead = (ahead >= 0) & moving
    ahead_or_self = np.where(has_ahead, ahead, agents)
    mutual = has_ahead & (there[ahead_or_self] == here)
    claims = np.bincount(there[moving], minlength=total_cells)

    while True:
        # Swaps: i moves into j's cell while j moves into i's.
        swap = mutual & moving & moving[ahead_or_self]
        # Vertex conflicts: the movers into i's target, plus its occupant if that one stays.
        occupant_stays = has_ahead & ~moving[ahead_or_self]
        contested = moving & (claims[there] + occupant_stays > 1)
        if not (swap.any() or contested.any()):
            break
        losers = swap.copy()
        if contested.any():
            # Movers into a cell whose occupant stays (idle, blocked or just shielded) all lose;
            # among the rest, the mover with the smallest random key wins its cell.
            losers |= contested & occupant_stays
            free_claim = contested & ~occupant_stays
            if free_claim.any():
                # A random permutation gives distinct keys, so exactly one claimant wins.
                key = rng.permutation(here.size)
                claimants = np.flatnonzero(free_claim)
                cells = there[claimants]
                # Sort the claimants by cell, then key: the first of each cell wins.
                order = np.lexsort((key[claimants], cells))
                cells = cells[order]
                first = np.ones(cells.size, dtype=bool)
                first[1:] = cells[1:] != cells[:-1]
                losers[claimants[order[~first]]] = True
        np.subtract.at(claims, there[losers & moving], 1)
        moving &= ~losers
        shielded |= losers

    executed = np.where(moving.reshape(batch, num_agents), actions, IDLE)
    new_positions = positions + ACTIONS[executed]
    return StepResult(new_positions, executed, shielded.reshape(batch, num_agents))


def joint_move_conflicts(obstacles: np.ndarray, before: np.ndarray, after: np.ndarray) -> list[str]:
    """Describe every rule a single joint move of one case breaks (empty list: valid).

    ``before`` and ``after`` are ``N x 2`` positions; a plain, loop-based check kept independent
    of :func:`shield` so that it can vouch for it.
    """
    obstacles = np.asarray(obstacles, dtype=bool)
    height, width = obstacles.shape
    problems = []
    before = [tuple(p) for p in np.asarray(before).tolist()]
    after = [tuple(p) for p in np.asarray(after).tolist()]
    for agent, (a, b) in enumerate(zip(before, after)):
        if abs(a[0] - b[0]) + abs(a[1] - b[1]) > 1:
            problems.append(f"agent {agent} jumps from {a} to {b}")
        if not (0 <= b[0] < height and 0 <= b[1] < width):
            problems.append(f"agent {agent} leaves the map at {b}")
        elif obstacles[b]:
            problems.append(f"agent {agent} enters the obstacle at {b}")
    seen: dict = {}
    for agent, b in enumerate(after):
        if b in seen:
            problems.append(f"agents {seen[b]} and {agent} both end in {b}")
        seen[b] = agent
    start_of = {a: agent for agent, a in enumerate(before)}
    for agent, (a, b) in enumerate(zip(before, after)):
        other = start_of.get(b)
        if other is not None and agent < other and after[other] == a and a != b:
            problems.append(f"agents {agent} and {other} swap {a} and {b}")
    return problems
