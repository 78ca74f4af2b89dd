"""Conflict-Based Search, optimal in sum of costs, with the CBSH / CBSH2-RTC improvements.

* conflict classification with MDDs (cardinal > semi-cardinal > non-cardinal), cardinal first;
* bypassing: a child with the parent's cost and fewer conflicts replaces the parent's path;
* an admissible high-level heuristic from the weighted dependency graph (WDG, Li et al. 2019):
  pairs whose MDDs admit a conflict-free combination (the joint-MDD test of DG) weigh 0, the
  others the extra cost of an optimal two-agent CBS under the node's constraints (cached by the
  pair's constraint sets); the heuristic is an edge-weighted minimum vertex cover of that graph
  (exact on components of up to 10 agents, a matching bound beyond);
* target reasoning (Li et al. 2021): a conflict with an agent parked at its goal splits on that
  agent's path length (``l > t``) versus keeping the other agent off the goal from ``t`` on;
* rectangle reasoning (Li et al. 2019) for agents that reach the conflict Manhattan-optimally
  from their starts, with barrier constraints (see :func:`rectangle_barriers`). The generalised
  (MDD-singleton) rectangles and corridor reasoning of CBSH2-RTC are not implemented.

Conflicts are chosen cardinal first, then target conflicts, then rectangle ones, then the
latest. The high level is best first on ``f = g + h`` (ties: fewer conflicts, then creation
order), with ``h`` computed lazily when a node is first popped; everything is deterministic.
"""

from __future__ import annotations

import heapq
import itertools
import logging
import time

from tokf.expert.astar import (
    EDGE,
    LENGTH_GT,
    RANGE,
    VERTEX,
    Chain,
    ConflictTable,
    ConstraintTable,
    SearchSpace,
    build_mdd,
    chain_serial,
    space_time_astar,
)
from tokf.expert.conflicts import EDGE_C, TARGET_C, VERTEX_C, find_conflicts, path_conflicts

log = logging.getLogger(__name__)

CARDINAL, SEMI_CARDINAL, NON_CARDINAL = 0, 1, 2


class Deadline(Exception):
    """The wall-clock time limit passed (converted to SolverTimeout by the caller)."""


class Shared:
    """State shared by a CBS run and its two-agent sub-searches: caches and counters."""

    def __init__(self, space: SearchSpace, deadline: float) -> None:
        self.space = space
        self.deadline = deadline
        self.serials = itertools.count(1)
        self.tables: dict[tuple[int, int], ConstraintTable] = {}
        self.mdds: dict[tuple[int, int, int], list[set[int]]] = {}
        self.pair_weights: dict[tuple[int, int, int, int], int] = {}
        self.low_level_calls = 0
        self.low_level_expansions = 0

    def table(self, agent: int, chain: Chain | None) -> ConstraintTable:
        key = (agent, chain_serial(chain))
        table = self.tables.get(key)
        if table is None:
            table = ConstraintTable(chain, self.space.goals[agent], self.space.num_cells)
            self.tables[key] = table
        return table

    def mdd(self, agent: int, chain: Chain | None, cost: int) -> list[set[int]]:
        key = (agent, chain_serial(chain), cost)
        mdd = self.mdds.get(key)
        if mdd is None:
            mdd = build_mdd(self.space, agent, self.table(agent, chain), cost)
            self.mdds[key] = mdd
        return mdd

    def plan(
        self,
        agent: int,
        chain: Chain | None,
        cat: ConflictTable,
        own: tuple[int, ...],
        weight: float = 1.0,
    ):
        """Low-level search for ``agent``, breaking ties against the other paths in ``cat``."""
        if time.perf_counter() > self.deadline:
            raise Deadline
        result = space_time_astar(self.space, agent, self.table(agent, chain), cat, own, weight)
        self.low_level_calls += 1
        self.low_level_expansions += result.expansions
        return result


class Node:
    """A constraint-tree node: per-agent constraint chains, the paths they induce, conflicts."""

    __slots__ = ("chains", "paths", "g", "h", "conflicts", "classes", "h_done", "serial", "depth")

    def __init__(self, chains, paths, agents, serial, depth, conflicts=None, h=0):
        self.chains: list[Chain | None] = chains
        self.paths: list[tuple[int, ...]] = paths
        self.g = sum(len(paths[a]) - 1 for a in agents)
        self.h = h
        self.conflicts = find_conflicts(paths, agents) if conflicts is None else conflicts
        self.classes: list[int] | None = None
        self.h_done = False
        self.serial = serial
        self.depth = depth


class CBSResult:
    """What one CBS search ends with: the paths (None if unsolved) and its proven bound."""

    __slots__ = ("paths", "cost", "lower_bound", "expanded", "generated", "solved")

    def __init__(self, paths, cost, lower_bound, expanded, generated, solved):
        self.paths, self.cost, self.lower_bound = paths, cost, lower_bound
        self.expanded, self.generated, self.solved = expanded, generated, solved


class CBS:
    """One CBS search over ``agents`` (all of them, or a pair for a WDG edge weight).

    ``node_limit`` bounds the high-level nodes expanded; when it is reached the search returns
    unsolved with the best lower bound it proved (the main solver turns that into a time-out).
    """

    def __init__(
        self,
        shared: Shared,
        agents: list[int],
        chains: list[Chain | None],
        paths: list[tuple[int, ...]] | None,
        node_limit: int | None,
        heuristic: bool = True,
        bypass: bool = True,
        target_reasoning: bool = True,
        rectangle_reasoning: bool = True,
        pair_node_limit: int = 64,
    ) -> None:
        self.shared = shared
        self.agents = agents
        self.root_chains = chains
        self.root_paths = paths
        self.node_limit = node_limit
        self.heuristic = heuristic
        self.bypass = bypass
        self.target_reasoning = target_reasoning
        self.rectangle_reasoning = rectangle_reasoning
        self.pair_node_limit = pair_node_limit
        self.expanded = 0
        self.generated = 0
        self.lower_bound = 0  # the best lower bound proved so far (kept for a time-out's report)

    # -- the search ------------------------------------------------------------------------------

    def run(self) -> CBSResult:
        shared, agents = self.shared, self.agents
        paths = (
            list(self.root_paths) if self.root_paths is not None else [()] * len(self.root_chains)
        )
        if self.root_paths is None:
            cat = ConflictTable(paths, [], shared.space.num_cells)
            for a in agents:
                result = shared.plan(a, self.root_chains[a], cat, ())
                if result.path is None:
                    return CBSResult(None, None, 0, 0, 0, False)
                paths[a] = result.path
                cat.add(a, result.path)
        root = Node(list(self.root_chains), paths, agents, next(shared.serials), 0)
        self.generated = 1
        open_heap = [(root.g, len(root.conflicts), root.serial, root)]
        lower_bound = root.g
        while open_heap:
            f, _, _, node = open_heap[0]
            lower_bound = self.lower_bound = max(lower_bound, f)
            if not node.conflicts:
                # The incremental conflict bookkeeping is re-checked once, from scratch.
                node.conflicts = find_conflicts(node.paths, agents)
                if not node.conflicts:
                    return CBSResult(
                        node.paths, node.g, node.g, self.expanded, self.generated, True
                    )
                log.warning("cbs: incremental conflict detection missed %s", node.conflicts[0])
                node.classes = None
                continue
            if self.node_limit is not None and self.expanded >= self.node_limit:
                break
            if time.perf_counter() > shared.deadline:
                raise Deadline
            heapq.heappop(open_heap)
            if not node.h_done:
                if self.heuristic:
                    node.h = max(node.h, self._wdg(node))
                node.h_done = True
                if node.g + node.h > f:
                    heapq.heappush(
                        open_heap, (node.g + node.h, len(node.conflicts), node.serial, node)
                    )
                    continue
            self.expanded += 1
            for child in self._expand(node):
                heapq.heappush(
                    open_heap, (child.g + child.h, len(child.conflicts), child.serial, child)
                )
        return CBSResult(None, None, lower_bound, self.expanded, self.generated, False)

    def _expand(self, node: Node) -> list[Node]:
        """Split on the most promising conflict; bypass (and re-split) while that pays."""
        shared, agents = self.shared, self.agents
        cat = ConflictTable(node.paths, agents, shared.space.num_cells)
        while True:
            if not node.conflicts:
                # A bypass removed the last conflict: the node itself is a solution.
                return [node]
            if node.classes is None:
                self._classify(node)
            best = min(range(len(node.conflicts)), key=lambda i: self._priority(node, i))
            conflict = node.conflicts[best]
            children = []
            adopted = False
            for agent, constraints in self._split(node, conflict):
                chain = node.chains[agent]
                for constraint in constraints:
                    chain = Chain(next(shared.serials), constraint, chain)
                old = node.paths[agent]
                result = shared.plan(agent, chain, cat, old)
                if result.path is None:
                    continue
                conflicts = [c for c in node.conflicts if c[1] != agent and c[2] != agent]
                conflicts += path_conflicts(agent, result.path, cat, node.paths, agents)
                paths = list(node.paths)
                paths[agent] = result.path
                chains = list(node.chains)
                chains[agent] = chain
                child = Node(chains, paths, agents, next(shared.serials), node.depth + 1, conflicts)
                self.generated += 1
                # Path-max: a child is at least as costly as its parent's f.
                child.h = max(0, node.g + node.h - child.g)
                if self.bypass and child.g == node.g and len(child.conflicts) < len(node.conflicts):
                    # Bypass: the new path satisfies the parent's constraints too, at no extra
                    # cost, with fewer conflicts; adopt it and look at the node again.
                    cat.remove(agent, old)
                    cat.add(agent, result.path)
                    node.paths = paths
                    node.conflicts = child.conflicts
                    node.classes = None
                    adopted = True
                    break
                children.append(child)
            if not adopted:
                return children

    def _priority(self, node: Node, i: int) -> tuple:
        """Cardinal first; then target conflicts, rectangle conflicts; then the latest.

        Target conflicts first (when target reasoning is on) and later conflicts before earlier
        ones were measured on the benchmark's 40-agent maps: both cut the nodes expanded several
        times over the (cardinality, earliest) order of CBSH.
        """
        kind, a1, a2, t, x, _ = node.conflicts[i]
        target = 0 if kind == TARGET_C and self.target_reasoning else 1
        rect = 1
        if self.rectangle_reasoning and kind == VERTEX_C:
            space = self.shared.space
            if (
                space.manhattan(space.starts[a1], x) == t
                and space.manhattan(space.starts[a2], x) == t
            ):
                rect = 0
        return (node.classes[i], target, rect, -t, i)

    def _split(self, node: Node, conflict: tuple) -> list[tuple[int, list[tuple]]]:
        """The children's new constraints: rectangle barriers where they apply, else a branch."""
        if self.rectangle_reasoning and conflict[0] == VERTEX_C:
            barriers = rectangle_barriers(self.shared.space, node.paths, conflict)
            if barriers is not None:
                return barriers
        return [(agent, [constraint]) for agent, constraint in self._branches(conflict)]

    def _branches(self, conflict: tuple) -> list[tuple[int, tuple]]:
        kind, a1, a2, t, x, y = conflict
        if kind == VERTEX_C:
            return [(a1, (VERTEX, x, t)), (a2, (VERTEX, x, t))]
        if kind == EDGE_C:
            return [(a1, (EDGE, x, y, t)), (a2, (EDGE, y, x, t))]
        if self.target_reasoning:
            # a1 sits on its goal x from its arrival on. Either it arrives for good after t,
            # or it is there at every time >= t and a2 must keep off x from t on.
            return [(a1, (LENGTH_GT, t)), (a2, (RANGE, x, t))]
        return [(a1, (VERTEX, x, t)), (a2, (VERTEX, x, t))]

    # -- conflict classification -----------------------------------------------------------------

    def _classify(self, node: Node) -> None:
        shared = self.shared
        classes = []
        for kind, a1, a2, t, x, y in node.conflicts:
            c1 = len(node.paths[a1]) - 1
            c2 = len(node.paths[a2]) - 1
            if kind == TARGET_C:
                if self.target_reasoning:
                    # l1 > t always costs a1 more (it arrived at or before t).
                    first = True
                    mdd2 = shared.mdd(a2, node.chains[a2], c2)
                    second = t <= c2 and all_paths_visit(shared.space.neighbours, mdd2, x, t)
                else:
                    first = False
                    second = False
            elif kind == VERTEX_C:
                mdd1 = shared.mdd(a1, node.chains[a1], c1)
                mdd2 = shared.mdd(a2, node.chains[a2], c2)
                first = mdd1[t] == {x}
                second = mdd2[t] == {x}
            else:
                mdd1 = shared.mdd(a1, node.chains[a1], c1)
                mdd2 = shared.mdd(a2, node.chains[a2], c2)
                first = mdd1[t - 1] == {x} and mdd1[t] == {y}
                second = mdd2[t - 1] == {y} and mdd2[t] == {x}
            classes.append(
                CARDINAL if first and second else SEMI_CARDINAL if first or second else NON_CARDINAL
            )
        node.classes = classes

    # -- the WDG heuristic -----------------------------------------------------------------------

    def _wdg(self, node: Node) -> int:
        shared = self.shared
        pairs = sorted({(min(c[1], c[2]), max(c[1], c[2])) for c in node.conflicts})
        weights: dict[tuple[int, int], int] = {}
        for i, j in pairs:
            key = (i, j, chain_serial(node.chains[i]), chain_serial(node.chains[j]))
            w = shared.pair_weights.get(key)
            if w is None:
                w = self._pair_weight(node, i, j)
                shared.pair_weights[key] = w
            if w > 0:
                weights[(i, j)] = w
        return min_weight_vertex_cover(weights)

    def _pair_weight(self, node: Node, i: int, j: int) -> int:
        """Extra cost of the optimal two-agent plan for ``i`` and ``j`` under node's constraints.

        Pairs whose MDDs hold a conflict-free combination are independent (weight 0) and skip the
        two-agent search.
        """
        shared = self.shared
        ci, cj = len(node.paths[i]) - 1, len(node.paths[j]) - 1
        mdd_i = shared.mdd(i, node.chains[i], ci)
        mdd_j = shared.mdd(j, node.chains[j], cj)
        if not mdds_dependent(shared.space.neighbours, mdd_i, mdd_j):
            return 0
        sub = CBS(
            self.shared,
            [i, j],
            node.chains,
            node.paths,
            self.pair_node_limit,
            heuristic=False,
            bypass=self.bypass,
            target_reasoning=self.target_reasoning,
            rectangle_reasoning=self.rectangle_reasoning,
        )
        result = sub.run()
        base = len(node.paths[i]) + len(node.paths[j]) - 2
        if result.solved:
            return result.cost - base
        return max(0, result.lower_bound - base)


def all_paths_visit(
    neighbours: list[tuple[int, ...]], mdd: list[set[int]], cell: int, t: int
) -> bool:
    """Whether every path of ``mdd`` visits ``cell`` at some time ``>= t``.

    Then keeping the agent off ``cell`` from ``t`` on costs it more: the target conflict's
    second branch is cardinal too.
    """
    if not mdd[-1]:
        return False
    frontier = mdd[t] - {cell}
    for level in mdd[t + 1 :]:
        if not frontier:
            return True
        frontier = {v for u in frontier for v in neighbours[u] if v in level and v != cell}
    return not frontier


def mdds_dependent(
    neighbours: list[tuple[int, ...]], mdd1: list[set[int]], mdd2: list[set[int]]
) -> bool:
    """Whether no pair of paths in the two MDDs is conflict-free (joint MDD search, DG of CBSH).

    The shorter agent stays at its goal after its last level. Edge constraints are not
    re-checked between levels, which can only make the answer "independent" more often, i.e.
    keeps the heuristic admissible.
    """
    if not mdd1[-1] or not mdd2[-1]:
        return False  # an empty MDD says nothing; stay admissible
    last1, last2 = len(mdd1) - 1, len(mdd2) - 1
    horizon = max(last1, last2)
    frontier = {(u1, u2) for u1 in mdd1[0] for u2 in mdd2[0] if u1 != u2}
    for t in range(horizon):
        if not frontier:
            return True
        nxt1 = mdd1[t + 1] if t < last1 else None
        nxt2 = mdd2[t + 1] if t < last2 else None
        new: set[tuple[int, int]] = set()
        for u1, u2 in frontier:
            opts1 = [v for v in neighbours[u1] if v in nxt1] if nxt1 is not None else (u1,)
            opts2 = [v for v in neighbours[u2] if v in nxt2] if nxt2 is not None else (u2,)
            for v1 in opts1:
                for v2 in opts2:
                    if v1 != v2 and not (v1 == u2 and v2 == u1):
                        new.add((v1, v2))
        frontier = new
    return not frontier


def _position(path: tuple[int, ...], t: int) -> int:
    return path[t] if t < len(path) else path[-1]


def rectangle_barriers(
    space: SearchSpace, paths: list[tuple[int, ...]], conflict: tuple
) -> list[tuple[int, list[tuple]]] | None:
    """Rectangle reasoning (Li et al. 2019) for a vertex conflict, from the agents' starts.

    Both agents reach the conflict cell ``v`` Manhattan-optimally from their starts, entering the
    rectangle spanned by ``R_s`` (the starts' inner corner) and ``R_g`` from different sides.
    Flip the axes so that both move towards larger rows and columns; say agent 1 starts on the
    rectangle's first row (entering from the left) and agent 2 on its first column (from the top).
    Barrier 1 is the last column, barrier 2 the last row, each cell ``x`` at time
    ``|start - x|_1``. An agent that stands on its barrier at that time got there monotonically
    from its start, i.e. crossed the rectangle left-to-right (resp. top-to-bottom); two such
    crossings share a cell, at the same time since ``|s1 - R_s| = |s2 - R_s|``, so they conflict.
    Hence every solution obeys at least one barrier and the split is sound; it makes progress
    because both current paths break their barrier (checked). Returns None when no rectangle.
    """
    _, a1, a2, t, v, _ = conflict
    width = space.width
    s1, s2 = space.starts[a1], space.starts[a2]
    if space.manhattan(s1, v) != t or space.manhattan(s2, v) != t:
        return None
    (r1, c1), (r2, c2), (rv, cv) = divmod(s1, width), divmod(s2, width), divmod(v, width)
    signs = []
    for d1, d2 in ((rv - r1, rv - r2), (cv - c1, cv - c2)):
        if d1 * d2 < 0 or (d1 == 0 and d2 == 0):
            return None
        signs.append(1 if d1 > 0 or d2 > 0 else -1)
    sr, sc = signs
    # Work in flipped coordinates where both agents move towards larger rows and columns.
    p1, p2, pv = (sr * r1, sc * c1), (sr * r2, sc * c2), (sr * rv, sc * cv)
    rs = (max(p1[0], p2[0]), max(p1[1], p2[1]))
    if p1[0] == rs[0] and p2[1] == rs[1]:
        left, top = a1, a2
    elif p2[0] == rs[0] and p1[1] == rs[1]:
        left, top = a2, a1
    else:
        return None
    sl, st = space.starts[left], space.starts[top]
    g1, g2 = divmod(space.goals[a1], width), divmod(space.goals[a2], width)
    goal_corner = (min(sr * g1[0], sr * g2[0]), min(sc * g1[1], sc * g2[1]))
    candidates = [pv]
    if goal_corner[0] >= pv[0] and goal_corner[1] >= pv[1] and goal_corner != pv:
        candidates.insert(0, goal_corner)
    height = space.height
    for rg in candidates:
        # Barrier of the agent entering from the left: the last column; from the top: last row.
        b_left = [(r, rg[1]) for r in range(rs[0], rg[0] + 1)]
        b_top = [(rg[0], c) for c in range(rs[1], rg[1] + 1)]
        out = []
        for agent, start, border in ((left, sl, b_left), (top, st, b_top)):
            cons = []
            broken = False
            for fr, fc in border:
                r, c = sr * fr, sc * fc
                if not (0 <= r < height and 0 <= c < width):
                    continue
                cell = r * width + c
                when = space.manhattan(start, cell)
                cons.append((VERTEX, cell, when))
                if _position(paths[agent], when) == cell:
                    broken = True
            if not broken:
                break
            out.append((agent, cons))
        else:
            return out
    return None


def min_weight_vertex_cover(weights: dict[tuple[int, int], int], exact_size: int = 10) -> int:
    """Minimum of ``sum x_v`` with ``x_u + x_v >= w_uv`` (per connected component).

    Exact branch and bound on components of up to ``exact_size`` vertices; on bigger ones the
    weight of a greedy matching (disjoint edges need disjoint covers), which is still admissible.
    """
    if not weights:
        return 0
    adjacency: dict[int, dict[int, int]] = {}
    for (u, v), w in sorted(weights.items()):
        adjacency.setdefault(u, {})[v] = w
        adjacency.setdefault(v, {})[u] = w
    seen: set[int] = set()
    total = 0
    for root in sorted(adjacency):
        if root in seen:
            continue
        component = []
        stack = [root]
        seen.add(root)
        while stack:
            u = stack.pop()
            component.append(u)
            for v in sorted(adjacency[u]):
                if v not in seen:
                    seen.add(v)
                    stack.append(v)
        if len(component) == 1:
            continue
        members = set(component)
        edges = {(u, v): w for (u, v), w in weights.items() if u in members}
        if len(component) <= exact_size:
            total += _exact_cover(sorted(component), adjacency)
        else:
            total += _greedy_matching(edges)
    return total


def _greedy_matching(edges: dict[tuple[int, int], int]) -> int:
    used: set[int] = set()
    total = 0
    for (u, v), w in sorted(edges.items(), key=lambda item: (-item[1], item[0])):
        if u not in used and v not in used:
            used.add(u)
            used.add(v)
            total += w
    return total


def _exact_cover(component: list[int], adjacency: dict[int, dict[int, int]]) -> int:
    order = sorted(component, key=lambda u: (-len(adjacency[u]), u))
    position = {u: k for k, u in enumerate(order)}
    value = dict.fromkeys(order, 0)
    # A first cover (every edge charged to its earlier endpoint) gives the initial upper bound.
    best = [sum(max(adjacency[u].values()) for u in order)]

    def later_bound(k: int) -> int:
        # Disjoint edges among the unassigned vertices each need their own cover.
        used: set[int] = set()
        out = 0
        for u in order[k:]:
            if u in used:
                continue
            top, partner = 0, None
            for v, w in adjacency[u].items():
                if position[v] >= k and v not in used and v != u and w > top:
                    top, partner = w, v
            if partner is not None:
                used.add(u)
                used.add(partner)
                out += top
        return out

    def search(k: int, cost: int) -> None:
        if cost + later_bound(k) >= best[0]:
            return
        if k == len(order):
            best[0] = cost
            return
        u = order[k]
        low = 0
        high = 0
        for v, w in adjacency[u].items():
            if position[v] < k:
                need = w - value[v]
                if need > low:
                    low = need
            if w > high:
                high = w
        for x in range(low, max(low, high) + 1):
            value[u] = x
            search(k + 1, cost + x)
        value[u] = 0

    search(0, 0)
    return best[0]
