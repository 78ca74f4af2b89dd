"""The low level of CBS / ECBS: space-time A* (and focal search) for one agent, and MDDs.

Everything here works on flat cell ids (``row * width + col``) and plain Python lists, sets and
tuples: in CPython that is several times faster than numpy element access or per-state objects.
A search state is ``(cell, t)``; it is keyed as ``min(t, t_cap) * num_cells + cell``, because past
the last constraint (and the other agents' last moves) time no longer matters, which also bounds
the search and lets it prove that no path exists.

Constraints (hashable tuples, kept per agent in a persistent linked list, see :class:`Chain`):

* ``(VERTEX, cell, t)``: not at ``cell`` at time ``t``;
* ``(EDGE, u, v, t)``: not moving ``u -> v`` arriving at time ``t``;
* ``(LENGTH_GT, t)``: the agent's last arrival at its goal is later than ``t`` (target reasoning);
* ``(RANGE, cell, t)``: not at ``cell`` at any time ``>= t`` (the other branch of a target
  conflict: the goal of an agent that stays there from ``t`` on).
"""

from __future__ import annotations

import heapq
from dataclasses import dataclass

import numpy as np

from tokf.world.grid import ACTIONS
from tokf.world.instance import Instance

VERTEX, EDGE, LENGTH_GT, RANGE = 0, 1, 2, 3

# Packing (time, conflicts) into one int keeps the per-state bookkeeping to int comparisons.
_NC_BITS = 1 << 24
# Bit layout of the low level's packed heap entries (see space_time_astar).
_IDX_BITS, _T_BITS, _NC_BITS_N = 24, 20, 20
_IDX_MASK = (1 << _IDX_BITS) - 1
_T_MASK = (1 << _T_BITS) - 1
_NC_MASK = (1 << _NC_BITS_N) - 1
_NC_SHIFT = _IDX_BITS + _T_BITS
_F_SHIFT = _NC_SHIFT + _NC_BITS_N


@dataclass(frozen=True)
class Chain:
    """One constraint on one agent, linked to the ones before it (shared between CT nodes).

    ``serial`` is unique per chain link; it names the whole constraint set for caching.
    """

    serial: int
    constraint: tuple
    parent: Chain | None

    def constraints(self) -> list[tuple]:
        out, link = [], self
        while link is not None:
            out.append(link.constraint)
            link = link.parent
        return out


def chain_serial(chain: Chain | None) -> int:
    return 0 if chain is None else chain.serial


class SearchSpace:
    """The instance compiled for search: flat cells, neighbour lists, one heuristic per agent."""

    def __init__(self, instance: Instance) -> None:
        grid = instance.grid
        self.height, self.width = grid.shape
        self.num_cells = self.height * self.width
        blocked = grid.obstacles.ravel().tolist()
        neighbours: list[tuple[int, ...]] = []
        # The world's action order (up, left, down, right), then wait: a fixed order keeps the
        # search deterministic.
        moves = ACTIONS[:4].tolist()
        height, width = self.height, self.width
        for cell in range(self.num_cells):
            if blocked[cell]:
                neighbours.append(())
                continue
            r, c = divmod(cell, width)
            out = []
            for dr, dc in moves:
                rr, cc = r + dr, c + dc
                if 0 <= rr < height and 0 <= cc < width and not blocked[rr * width + cc]:
                    out.append(rr * width + cc)
            out.append(cell)
            neighbours.append(tuple(out))
        self.neighbours = neighbours
        self.starts = [int(r) * self.width + int(c) for r, c in instance.starts.tolist()]
        self.goals = [int(r) * self.width + int(c) for r, c in instance.goals.tolist()]
        self.heuristics = [
            grid.distance_from(tuple(goal)).ravel().tolist() for goal in instance.goals.tolist()
        ]
        self.num_agents = len(self.starts)

    def manhattan(self, a: int, b: int) -> int:
        ra, ca = divmod(a, self.width)
        rb, cb = divmod(b, self.width)
        return abs(ra - rb) + abs(ca - cb)

    def to_rowcol(self, path: tuple[int, ...]) -> np.ndarray:
        cells = np.asarray(path, dtype=np.int64)
        return np.stack([cells // self.width, cells % self.width], axis=1)


class ConstraintTable:
    """An agent's constraints, indexed for the low level."""

    __slots__ = ("vertex", "edge", "range", "min_end", "t_last")

    def __init__(self, chain: Chain | None, goal: int, num_cells: int) -> None:
        self.vertex: set[int] = set()
        self.edge: set[int] = set()
        self.range: dict[int, int] = {}
        self.min_end = 0  # the earliest time the agent may arrive at its goal for good
        t_last = 0
        link = chain
        n = num_cells
        while link is not None:
            con = link.constraint
            kind = con[0]
            if kind == VERTEX:
                _, cell, t = con
                self.vertex.add(t * n + cell)
                if cell == goal and t + 1 > self.min_end:
                    self.min_end = t + 1
            elif kind == EDGE:
                _, u, v, t = con
                self.edge.add((t * n + u) * n + v)
            elif kind == LENGTH_GT:
                if con[1] + 1 > self.min_end:
                    self.min_end = con[1] + 1
                t = con[1]
            else:
                _, cell, t = con
                old = self.range.get(cell)
                if old is None or t < old:
                    self.range[cell] = t
            if t > t_last:
                t_last = t
            link = link.parent
        self.t_last = max(t_last, self.min_end)

    def blocks(self, u: int, v: int, t: int, n: int) -> bool:
        """Whether moving ``u -> v`` arriving at time ``t`` breaks a constraint."""
        if self.vertex and t * n + v in self.vertex:
            return True
        if self.edge and (t * n + u) * n + v in self.edge:
            return True
        if self.range:
            start = self.range.get(v)
            if start is not None and t >= start:
                return True
        return False


class ConflictTable:
    """Where the agents of a CT node are: the conflict-avoidance table of the low level.

    It holds every agent's path; the low level replanning agent ``i`` subtracts ``i``'s own old
    path on the fly (cheaper than building a table without it for every call). Keys: vertex
    ``t * n + cell`` (travelling agents, ``t < arrival``) -> count; edge ``(t * n + u) * n + v``
    -> count; ``park[goal] = arrival`` for every agent (goals are distinct).
    """

    __slots__ = ("n", "vertex", "edge", "park", "horizon")

    def __init__(self, paths: list[tuple[int, ...]], agents: list[int], num_cells: int) -> None:
        self.n = num_cells
        self.vertex: dict[int, int] = {}
        self.edge: dict[int, int] = {}
        self.park: dict[int, int] = {}
        self.horizon = 0
        for a in agents:
            if paths[a]:
                self.add(a, paths[a])

    def add(self, agent: int, path: tuple[int, ...]) -> None:
        n = self.n
        vertex, edge = self.vertex, self.edge
        last = len(path) - 1
        if last > self.horizon:
            self.horizon = last
        for t in range(last):
            key = t * n + path[t]
            vertex[key] = vertex.get(key, 0) + 1
            nxt = path[t + 1]
            if nxt != path[t]:
                key = ((t + 1) * n + path[t]) * n + nxt
                edge[key] = edge.get(key, 0) + 1
        self.park[path[-1]] = last

    def remove(self, agent: int, path: tuple[int, ...]) -> None:
        n = self.n
        vertex, edge = self.vertex, self.edge
        last = len(path) - 1
        for t in range(last):
            key = t * n + path[t]
            left = vertex[key] - 1
            if left:
                vertex[key] = left
            else:
                del vertex[key]
            nxt = path[t + 1]
            if nxt != path[t]:
                key = ((t + 1) * n + path[t]) * n + nxt
                left = edge[key] - 1
                if left:
                    edge[key] = left
                else:
                    del edge[key]
        del self.park[path[-1]]

    def future(self, goal: int, t: int, own: tuple[int, ...]) -> int:
        """Conflicts of parking at ``goal`` from ``t`` on with the others' later visits."""
        n = self.n
        out = 0
        vertex = self.vertex
        own_last = len(own) - 1
        for tt in range(t + 1, self.horizon):
            c = vertex.get(tt * n + goal, 0)
            if c and tt < own_last and own[tt] == goal:
                c -= 1
            out += c
        return out


class LowLevelResult:
    """A found path with its cost lower bound (the focal bound's f_min) and the work done."""

    __slots__ = ("path", "lower_bound", "expansions")

    def __init__(self, path: tuple[int, ...] | None, lower_bound: int, expansions: int) -> None:
        self.path = path
        self.lower_bound = lower_bound
        self.expansions = expansions


def space_time_astar(
    space: SearchSpace,
    agent: int,
    table: ConstraintTable,
    cat: ConflictTable | None,
    own: tuple[int, ...] = (),
    weight: float = 1.0,
) -> LowLevelResult:
    """A shortest path for ``agent`` under ``table`` (focal search when ``weight > 1``).

    Ties among equal f go to fewer conflicts with the other paths in ``cat`` (``own`` is the
    agent's old path, if ``cat`` holds it), then larger g. With
    ``weight > 1`` it is a focal search: it expands, among the open states with
    ``f <= weight * f_min``, the one with the fewest conflicts, so the path costs at most
    ``weight`` times the optimum and ``lower_bound`` is the ``f_min`` it proved.
    """
    if weight > 1.0:
        return _focal_astar(space, agent, table, cat, own, weight)
    n = space.num_cells
    start = space.starts[agent]
    goal = space.goals[agent]
    h = space.heuristics[agent]
    nbrs = space.neighbours
    vertex, edge, rng = table.vertex, table.edge, table.range
    min_end = table.min_end
    t_cap = max(table.t_last, cat.horizon if cat is not None else 0) + 1
    if cat is not None:
        cat_v, cat_e, cat_p = cat.vertex, cat.edge, cat.park
    else:
        cat_v, cat_e, cat_p = {}, {}, {}
    own_last = len(own) - 1

    cells = [start]
    times = [0]
    parents = [-1]
    h0 = max(h[start], min_end)
    if start == goal and min_end == 0:
        return LowLevelResult((start,), 0, 0)
    # A heap entry is one int, ((f * 2^20 + conflicts) * 2^20 + (2^20 - 1 - t)) * 2^24 + index:
    # int comparisons are much cheaper than tuple comparisons, and the order is the same
    # (f, then fewer conflicts, then larger t, then creation order).
    heap = [((h0 << _F_SHIFT) | (_T_MASK << _IDX_BITS))]
    terminals: set[int] = set()
    best = {start: 0}
    expansions = 0
    heappush, heappop = heapq.heappush, heapq.heappop
    while heap:
        entry = heappop(heap)
        idx = entry & _IDX_MASK
        cell = cells[idx]
        t = times[idx]
        if idx in terminals:
            return LowLevelResult(_reconstruct(cells, parents, idx), entry >> _F_SHIFT, expansions)
        nc = (entry >> _NC_SHIFT) & _NC_MASK
        key = (t if t < t_cap else t_cap) * n + cell
        if best[key] != t * _NC_BITS + nc:
            continue  # superseded by a better copy of the same state
        expansions += 1
        nt = t + 1
        ntk = nt if nt < t_cap else t_cap
        base_v = nt * n
        base_e = (nt * n + cell) * n
        for v in nbrs[cell]:
            if vertex and base_v + v in vertex:
                continue
            if edge and base_e + v in edge:
                continue
            if rng:
                r0 = rng.get(v)
                if r0 is not None and nt >= r0:
                    continue
            hv = h[v]
            if min_end - nt > hv:
                hv = min_end - nt
            nnc = nc
            c = cat_v.get(base_v + v)
            if c is not None:
                if nt < own_last and own[nt] == v:
                    c -= 1
                nnc += c
            if v != goal:
                p0 = cat_p.get(v)
                if p0 is not None and nt >= p0:
                    nnc += 1
            if v != cell:
                e0 = cat_e.get((base_v + v) * n + cell)
                if e0 is not None:
                    if nt <= own_last and own[nt] == cell and own[t] == v:
                        e0 -= 1
                    nnc += e0
            if v == goal and cell != goal and nt >= min_end:
                # Arriving for good: a separate terminal entry, since whether the goal state is
                # final depends on how it was entered (a wait does not count as an arrival).
                tidx = len(cells)
                cells.append(v)
                times.append(nt)
                parents.append(idx)
                terminals.add(tidx)
                tnc = nnc + (cat.future(goal, nt, own) if cat is not None else 0)
                heappush(
                    heap,
                    (((nt << _NC_BITS_N) | tnc) << _T_BITS | (_T_MASK - nt)) << _IDX_BITS | tidx,
                )
            nkey = ntk * n + v
            val = nt * _NC_BITS + nnc
            old = best.get(nkey)
            if old is not None and old <= val:
                continue
            best[nkey] = val
            heappush(
                heap,
                ((((nt + hv) << _NC_BITS_N) | nnc) << _T_BITS | (_T_MASK - nt)) << _IDX_BITS
                | len(cells),
            )
            cells.append(v)
            times.append(nt)
            parents.append(idx)
    return LowLevelResult(None, 0, expansions)


def _reconstruct(cells: list[int], parents: list[int], idx: int) -> tuple[int, ...]:
    out = []
    while idx >= 0:
        out.append(cells[idx])
        idx = parents[idx]
    out.reverse()
    return tuple(out)


def _focal_astar(
    space: SearchSpace,
    agent: int,
    table: ConstraintTable,
    cat: ConflictTable | None,
    own: tuple[int, ...],
    weight: float,
) -> LowLevelResult:
    """Focal search (the low level of ECBS): fewest conflicts among ``f <= weight * f_min``."""
    n = space.num_cells
    start = space.starts[agent]
    goal = space.goals[agent]
    h = space.heuristics[agent]
    nbrs = space.neighbours
    min_end = table.min_end
    t_cap = max(table.t_last, cat.horizon if cat is not None else 0) + 1
    if start == goal and min_end == 0:
        return LowLevelResult((start,), 0, 0)
    cells = [start]
    times = [0]
    parents = [-1]
    fs = [max(h[start], min_end)]
    ncs = [0]
    terminal = [False]
    closed = [False]
    open_heap = [(fs[0], 0)]
    focal_heap = [(0, fs[0], 0, 0)]
    best = {start: 0}
    f_min = fs[0]
    bound = weight * f_min
    expansions = 0
    heappush, heappop = heapq.heappush, heapq.heappop
    while focal_heap or open_heap:
        if not focal_heap:
            # Every state within the bound is spent: the bound rises to the next f_min.
            while open_heap and closed[open_heap[0][1]]:
                heappop(open_heap)
            if not open_heap:
                break
            f_min = open_heap[0][0]
            bound = weight * f_min
            for f, i in open_heap:
                if f <= bound and not closed[i]:
                    heappush(focal_heap, (ncs[i], f, -times[i], i))
            continue
        nc, f, _, idx = heappop(focal_heap)
        if closed[idx]:
            continue
        closed[idx] = True
        cell = cells[idx]
        t = times[idx]
        if terminal[idx]:
            # f_min over the open list (this state included) bounds the optimum from below.
            return LowLevelResult(_reconstruct(cells, parents, idx), int(f_min), expansions)
        key = (t if t < t_cap else t_cap) * n + cell
        if best.get(key) != idx:
            continue
        expansions += 1
        nt = t + 1
        ntk = nt if nt < t_cap else t_cap
        for v in nbrs[cell]:
            if table.blocks(cell, v, nt, n):
                continue
            hv = h[v]
            if min_end - nt > hv:
                hv = min_end - nt
            nnc = nc + (_count(cat, agent, goal, own, cell, v, nt) if cat is not None else 0)
            if v == goal and cell != goal and nt >= min_end:
                tnc = nnc + (cat.future(goal, nt, own) if cat is not None else 0)
                _push_focal(
                    cells,
                    times,
                    parents,
                    fs,
                    ncs,
                    terminal,
                    closed,
                    v,
                    nt,
                    idx,
                    nt,
                    tnc,
                    True,
                    open_heap,
                    focal_heap,
                    bound,
                )
            nkey = ntk * n + v
            old = best.get(nkey)
            if old is not None:
                if times[old] < nt or (times[old] == nt and ncs[old] <= nnc):
                    continue
                closed[old] = True  # replaced by the better copy below
            best[nkey] = _push_focal(
                cells,
                times,
                parents,
                fs,
                ncs,
                terminal,
                closed,
                v,
                nt,
                idx,
                nt + hv,
                nnc,
                False,
                open_heap,
                focal_heap,
                bound,
            )
        # The closed state may have been the open list's minimum: raise f_min (and the bound).
        while open_heap and closed[open_heap[0][1]]:
            heappop(open_heap)
        if open_heap and open_heap[0][0] > f_min:
            f_min = open_heap[0][0]
            new_bound = weight * f_min
            for f2, i in open_heap:
                if bound < f2 <= new_bound and not closed[i]:
                    heappush(focal_heap, (ncs[i], f2, -times[i], i))
            bound = new_bound
    return LowLevelResult(None, 0, expansions)


def _count(
    cat: ConflictTable, agent: int, goal: int, own: tuple[int, ...], u: int, v: int, t: int
) -> int:
    """Conflicts of the move ``u -> v`` arriving at ``t`` with the paths in ``cat`` but ``own``."""
    n = cat.n
    out = cat.vertex.get(t * n + v, 0)
    if out and t < len(own) - 1 and own[t] == v:
        out -= 1
    if v != goal:
        park = cat.park.get(v)
        if park is not None and t >= park:
            out += 1
    if u != v:
        e = cat.edge.get((t * n + v) * n + u)
        if e is not None:
            if t < len(own) and own[t] == u and own[t - 1] == v:
                e -= 1
            out += e
    return out


def _push_focal(
    cells,
    times,
    parents,
    fs,
    ncs,
    terminal,
    closed,
    v,
    nt,
    parent,
    f,
    nc,
    is_term,
    open_heap,
    focal_heap,
    bound,
) -> int:
    idx = len(cells)
    cells.append(v)
    times.append(nt)
    parents.append(parent)
    fs.append(f)
    ncs.append(nc)
    terminal.append(is_term)
    closed.append(False)
    heapq.heappush(open_heap, (f, idx))
    if f <= bound:
        heapq.heappush(focal_heap, (nc, f, -nt, idx))
    return idx


def build_mdd(space: SearchSpace, agent: int, table: ConstraintTable, cost: int) -> list[set[int]]:
    """The multi-valued decision diagram: ``levels[t]`` = cells some optimal path visits at t.

    Only paths of exactly ``cost`` steps that satisfy the constraints and *arrive* at the goal at
    ``cost`` (a final wait on the goal would mean a cheaper arrival) are represented.
    """
    n = space.num_cells
    start = space.starts[agent]
    goal = space.goals[agent]
    h = space.heuristics[agent]
    nbrs = space.neighbours
    if cost < table.min_end:
        return [set() for _ in range(cost + 1)]
    levels: list[set[int]] = [{start}]
    for t in range(1, cost + 1):
        nxt: set[int] = set()
        left = cost - t
        for u in levels[-1]:
            for v in nbrs[u]:
                hv = h[v]
                if hv < 0 or hv > left or v in nxt:
                    continue
                if table.blocks(u, v, t, n):
                    continue
                nxt.add(v)
        levels.append(nxt)
    levels[cost] = {goal} if goal in levels[cost] else set()
    for t in range(cost - 1, -1, -1):
        later = levels[t + 1]
        keep = set()
        for u in levels[t]:
            for v in nbrs[u]:
                if (
                    v in later
                    and not (t == cost - 1 and u == goal and v == goal)
                    and not table.blocks(u, v, t + 1, n)
                ):
                    keep.add(u)
                    break
        levels[t] = keep
    return levels
