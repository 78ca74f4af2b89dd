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
    """All vertex, edge and target conflicts among ``agents`` (at most one per cell and time).

    An agent whose path has ended stays at its last cell; the scan stops at the longest path,
    after which nobody moves (goals are distinct, so parked agents never collide).
    """
    horizon = max(len(paths[a]) for a in agents)
    out: list[tuple] = []
    lasts = [len(paths[a]) - 1 for a in agents]
    plist = [paths[a] for a in agents]
    k = len(agents)
    for t in range(horizon):
        occupied: dict[int, int] = {}
        moves: dict[tuple[int, int], int] = {}
        for j in range(k):
            path = plist[j]
            last = lasts[j]
            cell = path[t] if t <= last else path[last]
            other = occupied.get(cell)
            if other is None:
                occupied[cell] = j
            else:
                a, b = agents[other], agents[j]
                if t >= lasts[other]:
                    out.append((TARGET_C, a, b, t, cell, cell))
                elif t >= last:
                    out.append((TARGET_C, b, a, t, cell, cell))
                else:
                    out.append((VERTEX_C, a, b, t, cell, cell))
            if 0 < t <= last:
                prev = path[t - 1]
                if prev != cell:
                    other = moves.get((cell, prev))
                    if other is not None:
                        out.append((EDGE_C, agents[other], agents[j], t, cell, prev))
                    moves[(prev, cell)] = j
    return out


def plan_is_valid(paths: list[tuple[int, ...]], agents: list[int]) -> bool:
    return not find_conflicts(paths, agents)
