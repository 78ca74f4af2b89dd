"""Turning robots: the League of Robot Runners' ``MAPF_T`` action model.

``world.action_model=turning``. A robot has a cell and an orientation (:data:`EAST` 0,
:data:`SOUTH` 1, :data:`WEST` 2, :data:`NORTH` 3, the competition's numbering; every robot
starts facing east) and one of four actions a step: :data:`FORWARD` (``F``, one cell the way it
faces), :data:`CLOCKWISE` (``R``, orientation + 1), :data:`COUNTER` (``C``, orientation - 1) and
:data:`WAIT` (``W``). A turn takes a step. A joint action is valid when no robot moves off the
map or into an obstacle, no two robots end in one cell (vertex conflict) and no two swap cells
(edge conflict); following a robot that moves away is allowed. The competition's simulator
replaces an invalid joint action by every robot waiting: tokf's planners never produce one,
and the LoRR suite (:mod:`tokf.suites.lorr`) reports any it sees.

:func:`turning_actions` is how tokf's planners move turning robots: PIBT decides a joint move of
the world's four-connected moves (its guarantees intact: no vertex conflict, no swap), and each
robot then executes its move as a turning action: forward where it faces the cell it moves
into, else the shorter turn towards it (it stays); a robot whose move was into a cell whose
robot stays stays too, and a robot that stays turns towards the move it wanted most. So a
pushed robot that cannot step aside at once turns to, and steps aside the step after.
:func:`turning_distances` is the distance over (cell, orientation) states that greedy PIBT
ranks turning robots' moves by.

Plain NumPy. ``positions`` are ``... x 2`` ``(row, col)``, ``orientations`` and ``actions``
the matching ``...`` integer arrays.
"""

from __future__ import annotations

import numpy as np

from tokf.world.grid import ACTIONS, IDLE
from tokf.world.step import joint_move_conflicts

EAST, SOUTH, WEST, NORTH = 0, 1, 2, 3
ORIENTATION_NAMES = ("E", "S", "W", "N")
HEADINGS = np.array([[0, 1], [1, 0], [0, -1], [-1, 0]], dtype=np.int64)  # a step forward
FORWARD, CLOCKWISE, COUNTER, WAIT = 0, 1, 2, 3
TURNING_ACTION_NAMES = ("F", "R", "C", "W")
ACTION_MODELS = ("four_connected", "turning")
# The orientation each of the world's four-connected moves (up, left, down, right) faces, and
# the move that steps east, south, west and north (``ACTIONS[HEADING_MOVES] == HEADINGS``).
MOVE_HEADINGS = np.array([NORTH, WEST, SOUTH, EAST], dtype=np.int64)
HEADING_MOVES = np.array([3, 2, 1, 0], dtype=np.int64)


def check_action_model(action_model: str) -> str:
    """``action_model`` itself, or a ValueError naming the ones there are."""
    if action_model not in ACTION_MODELS:
        raise ValueError(f"world.action_model must be one of {ACTION_MODELS}, got {action_model!r}")
    return action_model


def turning_step(
    positions: np.ndarray, orientations: np.ndarray, actions: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The states after ``actions``, without any check: ``(positions, orientations)``."""
    positions = np.asarray(positions, dtype=np.int64)
    orientations = np.asarray(orientations, dtype=np.int64)
    actions = np.asarray(actions, dtype=np.int64)
    if actions.size and (actions.min() < 0 or actions.max() > WAIT):
        raise ValueError(
            f"turning actions must be in 0..{WAIT}, got {actions.min()}..{actions.max()}"
        )
    forward = (actions == FORWARD)[..., None]
    moved = positions + np.where(forward, HEADINGS[orientations], 0)
    turned = (orientations + (actions == CLOCKWISE) - (actions == COUNTER)) % 4
    return moved, turned


def invalid_robots(
    obstacles: np.ndarray, positions: np.ndarray, orientations: np.ndarray, actions: np.ndarray
) -> np.ndarray:
    """``N`` bool for one case: the robots whose action breaks a rule (off the map, into an
    obstacle, a vertex or an edge conflict); vectorized, for thousands of robots a step."""
    obstacles = np.asarray(obstacles, dtype=bool)
    height, width = obstacles.shape
    after, _ = turning_step(positions, orientations, actions)
    rows, cols = after[:, 0], after[:, 1]
    off = (rows < 0) | (rows >= height) | (cols < 0) | (cols >= width)
    bad = off.copy()
    bad[~off] = obstacles[rows[~off], cols[~off]]
    before_cell = positions[:, 0] * width + positions[:, 1]
    after_cell = np.where(off, -1 - np.arange(len(rows)), rows * width + cols)  # off: unique
    _, inverse, counts = np.unique(after_cell, return_inverse=True, return_counts=True)
    bad |= counts[inverse] > 1
    # A swap: i moves into j's cell while j moves into i's.
    occupant = dict(zip(before_cell.tolist(), range(len(before_cell))))
    movers = np.flatnonzero(after_cell != before_cell)
    for i in movers.tolist():
        j = occupant.get(int(after_cell[i]))
        if j is not None and after_cell[j] == before_cell[i]:
            bad[i] = bad[j] = True
    return bad


def turning_conflicts(
    obstacles: np.ndarray, positions: np.ndarray, orientations: np.ndarray, actions: np.ndarray
) -> list[str]:
    """Every rule one case's joint action breaks, in words (empty: valid). A plain loop over the
    robots and the world's own referee of joint moves
    (:func:`tokf.world.step.joint_move_conflicts`), kept independent of :func:`invalid_robots`
    so that it can vouch for it."""
    before = [tuple(cell) for cell in np.asarray(positions).tolist()]
    after, problems = [], []
    steps = HEADINGS.tolist()
    for robot, (cell, facing, action) in enumerate(
        zip(before, np.asarray(orientations).tolist(), np.asarray(actions).tolist())
    ):
        if action not in (FORWARD, CLOCKWISE, COUNTER, WAIT):
            problems.append(f"robot {robot} has no action {action!r}")
        elif action == FORWARD:
            cell = (cell[0] + steps[facing][0], cell[1] + steps[facing][1])
        after.append(cell)
    return problems + joint_move_conflicts(obstacles, np.array(before), np.array(after))


def turning_moves(orientations: np.ndarray, moves: np.ndarray) -> np.ndarray:
    """The turning action that heads for each four-connected ``moves`` (the world's ``ACTIONS``
    indices): forward when the robot faces that way, else the shorter turn towards it (clockwise
    for a half turn); :data:`WAIT` for staying."""
    orientations = np.asarray(orientations, dtype=np.int64)
    moves = np.asarray(moves, dtype=np.int64)
    staying = moves == IDLE
    turn = (MOVE_HEADINGS[np.where(staying, 0, moves)] - orientations) % 4
    actions = np.select([turn == 0, turn == 3], [FORWARD, COUNTER], CLOCKWISE)
    return np.where(staying, WAIT, actions)


def turning_actions(
    positions: np.ndarray, orientations: np.ndarray, moves: np.ndarray, wanted: np.ndarray
) -> np.ndarray:
    """``B x N`` turning actions executing a valid joint move ``moves`` (``B x N``, the world's
    move indices, e.g. PIBT's) of robots at ``positions`` facing ``orientations``; ``wanted``
    (``B x N``) is each robot's most wanted move, which a robot that stays turns towards
    (module docstring). The result is valid wherever ``moves`` is."""
    positions = np.asarray(positions, dtype=np.int64)
    orientations = np.asarray(orientations, dtype=np.int64)
    moves = np.asarray(moves, dtype=np.int64)
    batch, num_agents = moves.shape
    forward = (moves != IDLE) & (MOVE_HEADINGS[np.where(moves == IDLE, 0, moves)] == orientations)
    # Flat cell ids unique over the batch; who stands where.
    span = int(positions.max(initial=0)) + 2
    offset = (np.arange(batch, dtype=np.int64) * span * span)[:, None]
    here = (offset + positions[..., 0] * span + positions[..., 1]).ravel()
    target = positions + ACTIONS[moves]
    there = (offset + target[..., 0] * span + target[..., 1]).ravel()
    forward = forward.ravel()
    occupant = dict(zip(here.tolist(), range(here.size)))
    ahead = np.array([occupant.get(cell, -1) for cell in there.tolist()], dtype=np.int64)
    held = forward & (ahead >= 0) & (ahead != np.arange(here.size))
    while True:  # a robot moving into a cell whose robot stays stays too, down the chain
        blocked = held & ~forward[np.where(held, ahead, 0)]
        if not blocked.any():
            break
        forward &= ~blocked
        held &= ~blocked
    forward = forward.reshape(batch, num_agents)
    staying = np.where(moves == IDLE, wanted, moves)  # a robot that stays turns to what it wanted
    turn = turning_moves(orientations, staying)
    return np.where(forward, FORWARD, np.where(turn == FORWARD, WAIT, turn))


def turns_between(orientations: np.ndarray, headings: np.ndarray) -> np.ndarray:
    """The fewest turns (0, 1 or 2) from each orientation to each heading."""
    difference = (np.asarray(headings) - np.asarray(orientations)) % 4
    return np.minimum(difference, 4 - difference)


def turning_distances(cell_distance: np.ndarray, around: np.ndarray, orientations: np.ndarray):
    """The distance to the goal from (cell, orientation) states that PIBT ranks turning
    actions by: the cell's BFS distance plus the turns needed to face the first step of a
    shortest way home (a neighbour one step closer; none at the goal). It is a lower bound of
    the state's turning distance, exact where the rest of the way runs straight.

    ``cell_distance`` ``...``: the cells' BFS distances; ``around`` ``... x 4``: those of their
    neighbours east, south, west, north (large where blocked or off the map); ``orientations``
    ``... x K``: the orientations asked about at each cell. Returns ``... x K``."""
    cell_distance = np.asarray(cell_distance)
    around = np.asarray(around)
    downhill = around == (cell_distance[..., None] - 1)  # ... x 4
    turns = turns_between(np.asarray(orientations)[..., None], np.arange(4))  # ... x K x 4
    needed = np.where(downhill[..., None, :], turns, 3).min(-1)  # 3: no downhill neighbour
    needed = np.where((cell_distance == 0)[..., None] | ~downhill.any(-1)[..., None], 0, needed)
    return cell_distance[..., None] + needed
