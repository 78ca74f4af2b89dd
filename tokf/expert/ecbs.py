"""Enhanced CBS (Barer et al. 2014): bounded-suboptimal, focal search at both levels.

The low level is a focal search on conflicts with the other agents' paths, returning a path of
cost at most ``w`` times the agent's constrained optimum and the lower bound ``f_min`` it proved.
The high level keeps OPEN ordered by the sum of those lower bounds ``LB`` and expands, among the
nodes whose cost is at most ``w * min LB``, the one with the fewest conflicts; the plan it
returns therefore costs at most ``w`` times the optimal sum of costs.
"""

from __future__ import annotations

import heapq
import time

from tokf.expert.astar import Chain, ConflictTable
from tokf.expert.cbs import CBS, Deadline, Shared
from tokf.expert.conflicts import find_conflicts, path_conflicts


class _Node:
    """An ECBS constraint-tree node: paths, per-agent cost lower bounds and conflicts."""

    __slots__ = ("chains", "paths", "lbs", "g", "lb", "conflicts", "serial")

    def __init__(self, chains, paths, lbs, agents, serial, conflicts=None):
        self.chains = chains
        self.paths = paths
        self.lbs = lbs
        self.g = sum(len(p) - 1 for p in paths)
        self.lb = sum(lbs)
        self.conflicts = find_conflicts(paths, agents) if conflicts is None else conflicts
        self.serial = serial


class ECBSResult:
    """What the ECBS search ends with: the paths (None if unsolved) and its lower bound."""

    __slots__ = ("paths", "cost", "lower_bound", "expanded", "solved")

    def __init__(self, paths, cost, lower_bound, expanded, solved):
        self.paths, self.cost, self.lower_bound = paths, cost, lower_bound
        self.expanded, self.solved = expanded, solved


class ECBS:
    """ECBS over all agents of ``shared.space`` with suboptimality weight ``weight``."""

    def __init__(self, shared: Shared, weight: float, node_limit: int | None) -> None:
        if weight < 1.0:
            raise ValueError(f"ECBS weight must be >= 1, got {weight}")
        self.shared = shared
        self.weight = weight
        self.node_limit = node_limit
        self.expanded = 0
        self.lower_bound = 0

    def run(self) -> ECBSResult:
        shared, w = self.shared, self.weight
        n_agents = shared.space.num_agents
        agents = list(range(n_agents))
        chains: list[Chain | None] = [None] * n_agents
        paths: list[tuple[int, ...]] = [()] * n_agents
        lbs = [0] * n_agents
        cat = ConflictTable(paths, [], shared.space.num_cells)
        for a in agents:
            result = shared.plan(a, None, cat, (), w)
            if result.path is None:
                return ECBSResult(None, None, 0, 0, False)
            paths[a] = result.path
            lbs[a] = result.lower_bound
            cat.add(a, result.path)
        root = _Node(chains, paths, lbs, agents, next(shared.serials))
        open_heap = [(root.lb, root.serial, root)]
        focal_heap = [(len(root.conflicts), root.g, root.serial, root)]
        in_focal = {root.serial}
        expanded: set[int] = set()
        lb_min = root.lb
        # Reused to pick branches; target reasoning is sound for bounded search too.
        brancher = CBS(shared, agents, chains, paths, None)
        while True:
            while open_heap and open_heap[0][1] in expanded:
                heapq.heappop(open_heap)
            if not open_heap:
                return ECBSResult(None, None, lb_min, self.expanded, False)
            if open_heap[0][0] > lb_min:
                lb_min = open_heap[0][0]
                for _lb, serial, node in open_heap:
                    if serial not in in_focal and serial not in expanded and node.g <= w * lb_min:
                        in_focal.add(serial)
                        heapq.heappush(focal_heap, (len(node.conflicts), node.g, serial, node))
            self.lower_bound = lb_min
            while focal_heap and focal_heap[0][2] in expanded:
                heapq.heappop(focal_heap)
            if not focal_heap:
                # Cannot happen while OPEN's minimum is within its own bound; kept as a guard.
                _, serial, node = open_heap[0]
                in_focal.add(serial)
                heapq.heappush(focal_heap, (len(node.conflicts), node.g, serial, node))
            _, _, serial, node = heapq.heappop(focal_heap)
            if not node.conflicts:
                node.conflicts = find_conflicts(node.paths, agents)
                if not node.conflicts:
                    return ECBSResult(node.paths, node.g, lb_min, self.expanded, True)
                heapq.heappush(focal_heap, (len(node.conflicts), node.g, serial, node))
                continue
            if self.node_limit is not None and self.expanded >= self.node_limit:
                return ECBSResult(None, None, lb_min, self.expanded, False)
            if time.perf_counter() > shared.deadline:
                raise Deadline
            expanded.add(serial)
            self.expanded += 1
            conflict = min(node.conflicts, key=lambda c: (c[3], c[1], c[2]))
            cat = ConflictTable(node.paths, agents, shared.space.num_cells)
            for agent, constraint in brancher._branches(conflict):
                chain = Chain(next(shared.serials), constraint, node.chains[agent])
                result = shared.plan(agent, chain, cat, node.paths[agent], w)
                if result.path is None:
                    continue
                conflicts = [c for c in node.conflicts if c[1] != agent and c[2] != agent]
                conflicts += path_conflicts(agent, result.path, cat, node.paths, agents)
                child_paths = list(node.paths)
                child_paths[agent] = result.path
                child_chains = list(node.chains)
                child_chains[agent] = chain
                child_lbs = list(node.lbs)
                # A child's bound never drops below its parent's for that agent.
                child_lbs[agent] = max(result.lower_bound, node.lbs[agent])
                child = _Node(
                    child_chains, child_paths, child_lbs, agents, next(shared.serials), conflicts
                )
                heapq.heappush(open_heap, (child.lb, child.serial, child))
                if child.g <= w * lb_min:
                    in_focal.add(child.serial)
                    heapq.heappush(focal_heap, (len(child.conflicts), child.g, child.serial, child))
