"""Reading a generated dataset: cases of a split, and the expert's (agent, step) samples.

Torch-free: the training layer wraps these arrays in tensors.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from tokf.data.generate import MANIFEST, SOLVER_CODES
from tokf.data.shards import read_npz
from tokf.world.grid import GridMap, actions_between, distance_fields
from tokf.world.instance import Instance
from tokf.world.observe import CommunicationGraph, communication_graph, field_of_view

_SOLVER_NAMES = {code: name for name, code in SOLVER_CODES.items()}


def read_manifest(dataset_dir: str | Path) -> dict:
    path = Path(dataset_dir) / MANIFEST
    if not path.exists():
        raise FileNotFoundError(
            f"no dataset at {dataset_dir}: {path} is missing (generate it with tokf-generate)"
        )
    return json.loads(path.read_text())


@dataclass
class CaseSet:
    """All cases of one split: ``C`` cases of ``N`` agents on ``M`` maps of ``H x W``."""

    split: str
    maps: np.ndarray  # M x H x W bool
    map_index: np.ndarray  # M: each map's index within the split
    case_map: np.ndarray  # C: row of ``maps`` each case is on
    case_in_map: np.ndarray  # C
    starts: np.ndarray  # C x N x 2
    goals: np.ndarray  # C x N x 2
    paths: np.ndarray  # C x T x N x 2, padded with waits on the goal
    makespan: np.ndarray  # C
    sum_of_costs: np.ndarray  # C
    solver: np.ndarray  # C codes, see ``solver_name``
    optimal: np.ndarray  # C bool
    # C: the ratio to the optimum each plan is proved within (1 where optimal, ECBS's weight,
    # inf where its solver proves none); None: not read
    suboptimality_bound: np.ndarray | None = None

    def __len__(self) -> int:
        return len(self.case_map)

    @property
    def num_agents(self) -> int:
        return self.starts.shape[1]

    def case_id(self, case: int) -> str:
        return (
            f"{self.split}-{self.map_index[self.case_map[case]]:05d}-{self.case_in_map[case]:03d}"
        )

    def map_id(self, case: int) -> str:
        return f"{self.split}-{self.map_index[self.case_map[case]]:05d}"

    def solver_name(self, case: int) -> str:
        return _SOLVER_NAMES[int(self.solver[case])]

    def obstacles(self, case: int) -> np.ndarray:
        return self.maps[self.case_map[case]]

    def instance(self, case: int) -> Instance:
        return Instance(
            GridMap(self.obstacles(case), name=self.map_id(case)),
            self.starts[case],
            self.goals[case],
            name=self.case_id(case),
        )

    def subset(self, indices: np.ndarray | slice) -> CaseSet:
        """The cases at ``indices`` (the maps are shared, not copied)."""
        per_case = (
            "case_map",
            "case_in_map",
            "starts",
            "goals",
            "paths",
            "makespan",
            "sum_of_costs",
            "solver",
            "optimal",
        )
        bound = self.suboptimality_bound
        return replace(
            self,
            **{name: getattr(self, name)[indices] for name in per_case},
            suboptimality_bound=None if bound is None else bound[indices],
        )

    def joint_path(self, case: int) -> np.ndarray:
        """``(makespan + 1) x N x 2`` expert positions of one case."""
        return self.paths[case, : self.makespan[case] + 1].astype(np.int64)


def load_split(dataset_dir: str | Path, split: str) -> CaseSet:
    """Concatenate every shard of ``split`` listed in the dataset's manifest."""
    dataset_dir = Path(dataset_dir)
    manifest = read_manifest(dataset_dir)
    if split not in manifest["splits"]:
        raise KeyError(f"{dataset_dir}: no split '{split}'; it has {sorted(manifest['splits'])}")
    shards = [read_npz(dataset_dir / s["file"]) for s in manifest["shards"] if s["split"] == split]
    if not shards:
        raise FileNotFoundError(f"{dataset_dir}: split '{split}' has no finished shard yet")
    horizon = max(s["paths"].shape[1] for s in shards)
    offsets = np.cumsum([0] + [len(s["maps"]) for s in shards[:-1]])
    padded = []
    for s in shards:
        paths = s["paths"]
        extra = horizon - paths.shape[1]
        padded.append(
            np.concatenate([paths, np.repeat(paths[:, -1:], extra, axis=1)], axis=1)
            if extra
            else paths
        )
    return CaseSet(
        split=split,
        maps=np.concatenate([s["maps"] for s in shards]),
        map_index=np.concatenate([s["map_index"] for s in shards]),
        case_map=np.concatenate([s["case_map"] + o for s, o in zip(shards, offsets)]),
        case_in_map=np.concatenate([s["case_in_map"] for s in shards]),
        starts=np.concatenate([s["starts"] for s in shards]).astype(np.int64),
        goals=np.concatenate([s["goals"] for s in shards]).astype(np.int64),
        paths=np.concatenate(padded),
        makespan=np.concatenate([s["makespan"] for s in shards]),
        sum_of_costs=np.concatenate([s["sum_of_costs"] for s in shards]),
        solver=np.concatenate([s["solver"] for s in shards]),
        optimal=np.concatenate([s["optimal"] for s in shards]),
        suboptimality_bound=np.concatenate(
            [
                s["suboptimality_bound"].astype(np.float64)
                if "suboptimality_bound" in s
                else np.where(s["optimal"], 1.0, np.inf)
                for s in shards
            ]
        ),
    )


@dataclass
class ExpertSteps:
    """Every step of one case's expert plan, as the agents saw it.

    ``observations[t]`` (``N x 3 x fov x fov``), ``actions[t]`` (``N``: the expert's move from
    step t to t+1) and ``graph`` over the ``T * N`` nodes (node ``t * N + i``: agent i at step t).
    """

    observations: np.ndarray  # T x N x 3 x fov x fov uint8
    actions: np.ndarray  # T x N int64
    graph: CommunicationGraph
    positions: np.ndarray  # T x N x 2, where the agents stand when they act
    goals: np.ndarray  # N x 2

    def __len__(self) -> int:
        return len(self.actions)

    def step_graph(self, step: int) -> CommunicationGraph:
        """The graph of one step, with nodes numbered 0..N-1."""
        num_agents = self.actions.shape[1]
        lo, hi = np.searchsorted(
            self.graph.edge_index[1], [step * num_agents, (step + 1) * num_agents]
        )
        return CommunicationGraph(
            self.graph.edge_index[:, lo:hi] - step * num_agents,
            self.graph.displacement[lo:hi],
            self.graph.towards[lo:hi],
            num_agents,
        )


def expert_steps(
    obstacles: np.ndarray,
    joint_path: np.ndarray,
    goals: np.ndarray,
    obs_radius: int = 5,
    comm_radius: float = 7.0,
    cost_to_go: bool = False,
) -> ExpertSteps:
    """Observations, expert actions and graphs of every step of a plan, in one batched call.

    The steps of a case are the batch: the T states before each move share one map.
    ``cost_to_go`` adds the cost-to-go channel (:func:`tokf.world.observe.field_of_view`).
    """
    joint_path = np.asarray(joint_path, dtype=np.int64)
    positions = joint_path[:-1]
    steps = len(positions)
    goals_per_step = np.broadcast_to(goals, positions.shape)
    distances = (
        distance_fields(np.asarray(obstacles)[None], np.asarray(goals)[None])
        if cost_to_go
        else None
    )
    return ExpertSteps(
        observations=field_of_view(obstacles, positions, goals_per_step, obs_radius, distances),
        actions=actions_between(joint_path[:-1], joint_path[1:]).reshape(steps, -1),
        graph=communication_graph(positions, goals_per_step, comm_radius),
        positions=positions,
        goals=np.asarray(goals),
    )


def case_steps(
    cases: CaseSet, case: int, obs_radius: int = 5, comm_radius: float = 7.0
) -> ExpertSteps:
    """:func:`expert_steps` of case ``case`` of a split."""
    return expert_steps(
        cases.obstacles(case), cases.joint_path(case), cases.goals[case], obs_radius, comm_radius
    )
