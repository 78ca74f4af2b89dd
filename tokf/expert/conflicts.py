"""Conflicts between agents' paths (SPEC §1), with the goal-staying semantics.

A conflict is a tuple ``(kind, a1, a2, t, x, y)``:

* ``VERTEX_C``: ``a1`` and ``a2`` both at cell ``x`` at time ``t`` (both still travelling);
* ``EDGE_C``: ``a1`` moves ``x -> y`` while ``a2`` moves ``y -> x``, arriving at time ``t``;
* ``TARGET_C``: ``a1`` has arrived for good at its goal ``x`` (at or before ``t``) and ``a2`` is
  at ``x`` at time ``t``.
"""

from __future__ import annotations

VERTEX_C, EDGE_C, TARGET_C = 0, 1, 2


def find_conflicts(paths: list[tuple[int, ...]], agents: list[int]) -> list[tuple]:
    """All vertex, edge and target conflicts among ``agents`` (every pair, every time).

    An agent whose path has ended stays at its last cell; the scan stops at the longest path,
    after which nobody moves (goals are distinct, so parked agents never collide).
    """
    horizon = max(len(paths[a]) for a in agents)
    out: list[tuple] = []
    lasts = [len(paths[a]) - 1 for a in agents]
    plist = [paths[a] for a in agents]
    k = len(agents)
    for t in range(horizon):
        occupied: dict[int, list[int]] = {}
        moves: dict[tuple[int, int], list[int]] = {}
        for j in range(k):
            path = plist[j]
            last = lasts[j]
            cell = path[t] if t <= last else path[last]
            here = occupied.get(cell)
            if here is None:
                occupied[cell] = [j]
            else:
                for other in here:
                    a, b = agents[other], agents[j]
                    if t >= lasts[other]:
                        out.append((TARGET_C, a, b, t, cell, cell))
                    elif t >= last:
                        out.append((TARGET_C, b, a, t, cell, cell))
                    else:
                        out.append((VERTEX_C, a, b, t, cell, cell))
                here.append(j)
            if 0 < t <= last:
                prev = path[t - 1]
                if prev != cell:
                    for other in moves.get((cell, prev), ()):
                        out.append((EDGE_C, agents[other], agents[j], t, cell, prev))
                    moves.setdefault((prev, cell), []).append(j)
    return out


def plan_is_valid(paths: list[tuple[int, ...]], agents: list[int]) -> bool:
    return not find_conflicts(paths, agents)


def path_conflicts(
    agent: int, path: tuple[int, ...], table, paths: list[tuple[int, ...]], agents: list[int]
) -> list[tuple]:
    """The conflicts of ``agent`` taking ``path`` with the other agents' ``paths``.

    ``table`` is the :class:`~tokf.expert.astar.ConflictTable` of ``paths`` (which may still hold
    ``agent``'s old path, ``paths[agent]``); it says where to look, the paths say who is there.
    """
    n = table.n
    vertex, edge, park = table.vertex, table.edge, table.park
    old = paths[agent]
    old_last = len(old) - 1
    last = len(path) - 1
    goal = path[-1]
    out: list[tuple] = []

    def travellers(t: int, cell: int) -> list[int]:
        return [j for j in agents if j != agent and t < len(paths[j]) - 1 and paths[j][t] == cell]

    prev = path[0]
    for t in range(1, last + 1):
        cell = path[t]
        count = vertex.get(t * n + cell, 0)
        if count and t < old_last and old[t] == cell:
            count -= 1
        if count:
            for j in travellers(t, cell):
                if t >= last:
                    out.append((TARGET_C, agent, j, t, cell, cell))
                else:
                    out.append((VERTEX_C, j, agent, t, cell, cell))
        if cell != goal:
            arrival = park.get(cell)
            if arrival is not None and t >= arrival:
                owner = next(j for j in agents if paths[j][-1] == cell)
                out.append((TARGET_C, owner, agent, t, cell, cell))
        if cell != prev:
            count = edge.get((t * n + cell) * n + prev, 0)
            if count and t <= old_last and old[t] == prev and old[t - 1] == cell:
                count -= 1
            if count:
                for j in agents:
                    pj = paths[j]
                    if j != agent and t < len(pj) and pj[t] == prev and pj[t - 1] == cell:
                        out.append((EDGE_C, j, agent, t, cell, prev))
        prev = cell
    # Others passing through this agent's goal after it has settled there.
    for t in range(last + 1, table.horizon):
        count = vertex.get(t * n + goal, 0)
        if count and t < old_last and old[t] == goal:
            count -= 1
        if count:
            for j in travellers(t, goal):
                out.append((TARGET_C, agent, j, t, goal, goal))
    return out
