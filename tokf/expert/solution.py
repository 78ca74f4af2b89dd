"""What a solver returns (:class:`Solution`) and how it fails (:class:`SolverError`)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


class SolverError(RuntimeError):
    """The expert could not produce a plan (unknown solver, unsolvable instance, ...)."""


class SolverTimeout(SolverError):
    """The wall-clock ``time_limit`` or the deterministic ``node_limit`` was reached.

    ``lower_bound``: the lower bound of the optimal sum of costs the search had proved when it
    stopped (0 where it proved none), which a later solver's plan can be measured against.
    """

    def __init__(self, message: str = "", lower_bound: int = 0) -> None:
        super().__init__(message)
        self.lower_bound = int(lower_bound)


@dataclass
class Solution:
    """A conflict-free joint plan under the rules of SPEC §1.

    ``paths[i]`` is a ``(T_i + 1) x 2`` int64 array of ``(row, col)`` from agent ``i``'s start at
    ``t = 0`` to its goal; trailing waits at the goal are trimmed and the agent stays at its goal
    after its path ends. ``sum_of_costs`` is the sum of ``T_i`` (the time each agent last arrives
    at its goal), ``makespan`` their maximum. ``lower_bound`` is the solver's proven lower bound of
    the optimal sum of costs when it stopped (equal to ``sum_of_costs`` for CBS).
    """

    paths: list[np.ndarray]
    sum_of_costs: int
    makespan: int
    solver: str
    optimal: bool
    suboptimality_bound: float
    lower_bound: int
    runtime_s: float
    high_level_nodes: int
    low_level_expansions: int
    stats: dict = field(default_factory=dict)

    def to_json_dict(self) -> dict:
        """The fields SPEC §7 names for ``tokf-solve``'s output, as plain Python types."""
        return {
            "paths": [path.tolist() for path in self.paths],
            "sum_of_costs": int(self.sum_of_costs),
            "makespan": int(self.makespan),
            "solver": self.solver,
            "optimal": bool(self.optimal),
            "runtime_s": float(self.runtime_s),
            "suboptimality_bound": float(self.suboptimality_bound),
        }
