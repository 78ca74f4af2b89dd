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

Swap (optional, :class:`SwapGuide`; Okumura's PIBT with swap, LaCAM2, IJCAI 2023): plain PIBT
cannot let two robots pass each other in a corridor one cell wide. The one ahead pushes the
other back until their priorities flip, then is pushed back in turn, for ever. With swap, an
agent ``i`` about to push ``j`` first asks whether the two must swap places (``j`` wants ``i``'s
side, and nowhere on the way from ``j``'s cell towards ``i``'s goal can ``j`` step aside) and
whether they can (walking back from ``i``'s cell away from ``j`` reaches a junction before a
dead end). If both, ``i`` tries its actions in reverse order, backing away, and pulls ``j`` into
the cell it leaves; at the junction one steps aside and the other passes. A robot on its goal
in a dead end does not count as a way out. The check reads the static map along the corridor,
each robot's distance to its goal and which cells hold robots: in a maze corridor that is
what the two robots see in their field of view.

Make way (optional, with swap; tokf's own): a robot pushed by another tries every other cell
before the cells that bring its pusher closer to the pusher's goal than the cell it stands
on, so it steps aside out of the pusher's way instead of being herded along it. Swap alone
ends in a loop of its own: the pulled robot reaches the junction, the pusher pushes it again,
and the pushed robot's best cell is the corridor the two had just backed out of (its goal
lies there), so the two back out, and in, for ever. Stepping aside at the junction lets the
pusher pass. Measured inside POGEMA (greedy PIBT, swap, 128 maps each): mazes CSR at 16 / 32
/ 64 agents 0.74 / 0.46 / 0.17 with swap, 1.00 / 0.98 / 0.88 with make way; on its own,
without swap, make way changes little (0.73 / 0.38 / 0.17). The rule reads the pusher's
distance to its goal around the pushed robot's cell: the pusher knows it and tells its
neighbour, as give way tells its goal.

Plain NumPy and Python: the recursion is inherently sequential within a case; cases of a batch
are independent.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass, field
from itertools import compress

import numpy as np

from tokf.world.fields import GoalFields
from tokf.world.grid import ACTIONS, IDLE, _neighbours, valid_targets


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
    give_way: bool = False,
    guides: list[SwapGuide] | None = None,
    make_way: bool = False,
) -> np.ndarray:
    """``B x N`` actions of one PIBT step.

    ``obstacles`` ``B x H x W``; ``positions`` ``B x N x 2`` (pairwise distinct per case);
    ``rankings`` ``B x N x 5``: each agent's actions, most preferred first (actions into
    obstacles or off the map are skipped wherever they stand); ``priorities`` ``B x N``.
    ``goals`` (``B x N x 2``) is needed by ``give_way`` (pushed agents give way, see
    :func:`pibt_case`). Swap is on when ``guides`` (one :class:`SwapGuide` per case, from
    :func:`swap_guides`, made once per episode and refreshed on new goals) is given;
    ``make_way`` (with swap: it reads the guides' distances): pushed agents step out of their
    pusher's way (module docstring).
    """
    if give_way and goals is None:
        raise ValueError("pibt_moves: give_way needs the agents' goals")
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
    goal_cells = (goals[..., 0] * width + goals[..., 1]).tolist() if give_way else None
    actions = np.full((batch, num_agents), IDLE, dtype=np.int64)
    # A push chain can be as long as the team: let the recursion go that deep.
    limit = sys.getrecursionlimit()
    sys.setrecursionlimit(max(limit, 2 * num_agents + 100))
    try:
        for case in range(batch):
            candidates = [
                list(compress(zip(ranks, cells), oks))  # the valid moves, in ranked order
                for ranks, cells, oks in zip(
                    rankings[case].tolist(), cell[case].tolist(), valid_ranked[case].tolist()
                )
            ]
            avoid = goal_cells[case] if give_way else None
            swap = None if guides is None else guides[case]
            actions[case] = pibt_case(
                candidates, here[case].tolist(), order[case].tolist(), avoid, swap, make_way
            )
    finally:
        sys.setrecursionlimit(limit)
    return actions


def swap_guides(fields: GoalFields) -> list[SwapGuide]:
    """One :class:`SwapGuide` per case of ``fields`` (the robots' distance fields the caller
    already holds: no second BFS)."""
    free = (~fields.obstacles).reshape(len(fields.obstacles), -1).tolist()
    return [SwapGuide(free[case], fields, case) for case in range(len(free))]


@dataclass(eq=False)
class SwapGuide:
    """What the swap rule of one case reads: the map's free cells (flat, row-major), each
    agent's goal cell and its distance to it, from the case's :class:`GoalFields`. Call
    :meth:`refresh` after the fields change (new goals, cases dropped)."""

    free: list[bool]
    fields: GoalFields
    case: int
    _neighbours: dict[int, list[int]] = field(default_factory=dict, repr=False)

    def __post_init__(self) -> None:
        height, width = self.fields.obstacles.shape[1:]
        self.width = width
        cells = np.arange(height * width)
        self._rows, self._cols = (part.tolist() for part in np.divmod(cells, width))
        self.refresh(self.case)

    def refresh(self, case: int) -> None:
        """Read the fields again, as case ``case`` of the store (its index after a ``keep``)."""
        self.case = case
        goals = self.fields.goals[case]
        self.goals = (goals[:, 0] * self.width + goals[:, 1]).tolist()
        self._version = -1  # the boxes' places are read again at the next lookup

    def to_goal(self, agent: int, cell: int) -> int:
        """The agent's distance to its goal from ``cell`` (a map cell; the store's sentinel
        where the goal cannot be reached)."""
        fields = self.fields
        if self._version != fields.version:  # a box moved or grew: where each one lies now
            self._places = fields.places(fields.slot[self.case])
            # ndarray.item on the pool: the rule's lookups are scalar, and this is the
            # fastest scalar read NumPy has.
            self._distance = fields.pool.item if len(fields.pool) else None
            self._version = fields.version
        row, col = self._rows[cell], self._cols[cell]
        top, bottom, left, right, offset = self._places[agent]
        if top <= row <= bottom and left <= col <= right:
            found = self._distance(offset + (row - top) * (right - left + 1) + col - left)
            if found != fields.unknown:
                return found
        slot = fields.slot[self.case, agent : agent + 1]  # not held yet: the store searches
        return int(fields.read(slot, np.array([row]), np.array([col]))[0])

    def neighbours(self, cell: int) -> list[int]:
        """The free cells next to ``cell`` (memoized: the map does not change)."""
        found = self._neighbours.get(cell)
        if found is None:
            height = len(self.free) // self.width
            found = [n for n in _neighbours(cell, height, self.width) if self.free[n]]
            self._neighbours[cell] = found
        return found

    def _ways_on(self, cell: int, came_from: int, occupant: dict[int, int]) -> list[int]:
        """Where one can go on from ``cell`` without going back to ``came_from``: its free
        neighbours but a dead end held by a robot on its goal (that robot need not move)."""
        ways = []
        for other in self.neighbours(cell):
            if other == came_from:
                continue
            holder = occupant.get(other)
            if (
                holder is not None
                and self.goals[holder] == other
                and len(self.neighbours(other)) == 1
            ):
                continue
            ways.append(other)
        return ways

    def required(
        self, pusher: int, puller: int, pusher_cell: int, puller_cell: int, occupant: dict[int, int]
    ) -> bool:
        """Must ``pusher`` and ``puller`` swap places? Walk from ``puller_cell`` along the
        pusher's way home: if a cell on it branches, the puller can step aside there and no
        swap is needed; where the corridor ends, judge by where each wants to go."""
        behind, ahead = pusher_cell, puller_cell
        for _ in range(len(self.free)):
            if not self.to_goal(pusher, ahead) < self.to_goal(pusher, behind):
                break
            ways = self._ways_on(ahead, behind, occupant)
            if len(ways) >= 2:
                return False
            if not ways:
                break
            behind, ahead = ahead, ways[0]
        puller_wants_behind = self.to_goal(puller, behind) < self.to_goal(puller, ahead)
        pusher_wants_ahead = self.to_goal(pusher, behind) == 0 or (
            self.to_goal(pusher, ahead) < self.to_goal(pusher, behind)
        )
        return puller_wants_behind and pusher_wants_ahead

    def possible(self, partner_cell: int, agent_cell: int, occupant: dict[int, int]) -> bool:
        """Can the robot on ``agent_cell`` back away from ``partner_cell``, pulling its partner,
        until a junction where the two can pass? (No at a dead end, or round a loop.)"""
        behind, ahead = partner_cell, agent_cell
        for _ in range(len(self.free)):
            ways = self._ways_on(ahead, behind, occupant)
            if len(ways) >= 2:
                return True
            if not ways:
                return False
            behind, ahead = ahead, ways[0]
            if ahead == partner_cell:
                return False
        return False


def pibt_case(
    candidates: list[list[tuple[int, int]]],
    here: list[int],
    order: list[int],
    avoid: list[int] | None = None,
    swap: SwapGuide | None = None,
    make_way: bool = False,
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

    ``swap`` (optional): PIBT with swap (module docstring, :class:`SwapGuide`). ``make_way``
    (with ``swap``, whose distances it reads): an agent pushed by ``i`` tries the cells that
    bring ``i`` closer to its goal than the pushed agent's own cell after every other (and
    ``avoid[i]`` after those): it steps out of ``i``'s way (module docstring).
    """
    if make_way and swap is None:
        raise ValueError("pibt_case: make_way reads the swap guide's distances")
    occupant = {cell: agent for agent, cell in enumerate(here)}
    claimed: dict[int, int] = {}  # cell -> the agent that will stand there next step
    chosen = [-1] * len(here)

    def in_way(pusher: int, cell: int, target: int) -> int:
        """How much ``target`` (a move of the robot ``pusher`` pushes off ``cell``) is in the
        pusher's way: 2 its goal (give way), 1 closer to its goal than ``cell`` (make way), 0
        neither. Stable sorts by it keep each robot's own ranking within each kind."""
        if avoid is not None and target == avoid[pusher]:
            return 2
        if make_way and swap.to_goal(pusher, target) < swap.to_goal(pusher, cell):
            return 1
        return 0

    def swap_partner(agent: int, wanted: int) -> int:
        """The undecided agent on ``wanted`` that ``agent`` must swap with, or -1."""
        other = occupant.get(wanted, -1)
        if other < 0 or other == agent or chosen[other] >= 0:
            return -1
        if not swap.required(agent, other, here[agent], wanted, occupant):
            return -1
        return other if swap.possible(wanted, here[agent], occupant) else -1

    def decide(agent: int, parent: int) -> bool:
        options = candidates[agent]
        if parent >= 0 and (avoid is not None or make_way):
            options = sorted(options, key=lambda option: in_way(parent, here[agent], option[1]))
        partner = swap_partner(agent, options[0][1]) if swap is not None and options else -1
        if partner >= 0:
            options = options[::-1]  # back away from the partner, pulling it along
        for index, (action, cell) in enumerate(options):
            if cell in claimed or (parent >= 0 and cell == here[parent]):
                continue
            claimed[cell] = agent
            chosen[agent] = action
            pushed = occupant.get(cell, agent)
            if pushed != agent and chosen[pushed] < 0 and not decide(pushed, agent):
                continue  # the occupant stays (the cell is now its): try the next action
            if index == 0 and partner >= 0 and chosen[partner] < 0 and cell != here[partner]:
                pull(partner, here[agent])
            return True
        claimed[here[agent]] = agent  # nothing left: stay (a parent that wanted it backs off)
        chosen[agent] = IDLE
        return False

    def pull(agent: int, cell: int) -> None:
        """Move ``agent`` into the ``cell`` just left, if it is free and one of its moves."""
        if cell in claimed:
            return
        for action, target in candidates[agent]:
            if target == cell:
                claimed[cell] = agent
                chosen[agent] = action
                return

    for agent in order:
        if chosen[agent] < 0:
            decide(agent, -1)
    return chosen
