"""Training samples as tensors: every (case, step) of the expert's plans, batched for PyG.

:class:`ExpertStepStore` computes the observations, expert actions and communication graphs of
all steps of all cases once (batched NumPy), keeps them as compact tensors (uint8 fields of
view, CSR-style edge slices per step) and assembles a batch of steps into one PyG ``Batch``
with a few vectorized gathers: no per-sample Python objects on the hot path.
"""

from __future__ import annotations

import numpy as np
import torch
from torch_geometric.data import Batch
from tqdm import tqdm

from tokf.data.dataset import CaseSet, expert_steps


class ExpertStepStore(torch.utils.data.Dataset):
    """All expert steps of a set of cases with ``N`` agents each; grows with :meth:`add`.

    Item ``k`` is step ``k``: a graph of ``N`` agents (``x`` fields of view, ``y`` expert
    actions, ``edge_index``, ``towards``, ``displacement``). Index it with a list of steps (a
    batch sampler) to get a ready ``Batch``.
    """

    def __init__(
        self, obs_radius: int = 5, comm_radius: float = 7.0, cost_to_go: bool = False
    ) -> None:
        self.obs_radius, self.comm_radius, self.cost_to_go = obs_radius, comm_radius, cost_to_go
        self._observations: list[np.ndarray] = []
        self._actions: list[np.ndarray] = []
        self._edges: list[np.ndarray] = []
        self._towards: list[np.ndarray] = []
        self._displacements: list[np.ndarray] = []  # E x 2 int16: p_j - p_i
        self._edge_counts: list[np.ndarray] = []
        self._dirty = True
        self.num_cases = 0

    @classmethod
    def from_cases(
        cls,
        cases: CaseSet,
        obs_radius: int = 5,
        comm_radius: float = 7.0,
        progress: bool = False,
        cost_to_go: bool = False,
    ) -> ExpertStepStore:
        store = cls(obs_radius, comm_radius, cost_to_go)
        for case in tqdm(range(len(cases)), desc=f"steps of {cases.split}", disable=not progress):
            store.add(cases.obstacles(case), cases.joint_path(case), cases.goals[case])
        return store

    def add(self, obstacles: np.ndarray, joint_path: np.ndarray, goals: np.ndarray) -> int:
        """Add every step of one expert plan (``T+1 x N x 2``); returns the number of steps."""
        steps = expert_steps(
            obstacles, joint_path, goals, self.obs_radius, self.comm_radius, self.cost_to_go
        )
        num_agents = steps.actions.shape[1]
        if self._actions and self._actions[0].shape[1] != num_agents:
            raise ValueError(
                f"the store holds {self._actions[0].shape[1]}-agent steps, got {num_agents}"
            )
        graph = steps.graph
        step_of_edge = graph.edge_index[1] // num_agents
        self._observations.append(steps.observations)
        self._actions.append(steps.actions)
        self._edges.append((graph.edge_index % num_agents).astype(np.int16))
        self._towards.append(graph.towards)
        self._displacements.append(graph.displacement.astype(np.int16))
        self._edge_counts.append(np.bincount(step_of_edge, minlength=len(steps)))
        self._dirty = True
        self.num_cases += 1
        return len(steps)

    def _consolidate(self) -> None:
        if not self._dirty:
            return
        self.observations = torch.from_numpy(np.concatenate(self._observations))
        self.actions = torch.from_numpy(np.concatenate(self._actions))
        self.edges = torch.from_numpy(np.concatenate(self._edges, axis=1).astype(np.int64))
        self.towards = torch.from_numpy(np.concatenate(self._towards))
        self.displacements = torch.from_numpy(np.concatenate(self._displacements))
        counts = np.concatenate(self._edge_counts)
        self.edge_offsets = torch.from_numpy(np.concatenate([[0], np.cumsum(counts)]))
        # Keep one consolidated chunk so that later adds append to it cheaply.
        self._observations, self._actions = [self.observations.numpy()], [self.actions.numpy()]
        self._edges = [self.edges.numpy().astype(np.int16)]
        self._towards, self._edge_counts = [self.towards.numpy()], [counts]
        self._displacements = [self.displacements.numpy()]
        self._dirty = False

    @property
    def num_agents(self) -> int:
        return self._actions[0].shape[1]

    def __len__(self) -> int:
        return sum(len(a) for a in self._actions)

    def __getitem__(self, index: int | list[int] | torch.Tensor) -> Batch:
        self._consolidate()
        steps = torch.as_tensor(index, dtype=torch.int64).reshape(-1)
        num_agents = self.num_agents
        starts, ends = self.edge_offsets[steps], self.edge_offsets[steps + 1]
        counts = ends - starts
        # Gather every chosen step's edge slice in one go, then renumber its nodes.
        edge_ids = torch.repeat_interleave(starts - torch.cumsum(counts, 0) + counts, counts)
        edge_ids += torch.arange(int(counts.sum()))
        graph_of_edge = torch.repeat_interleave(torch.arange(len(steps)), counts)
        edge_index = self.edges[:, edge_ids] + graph_of_edge * num_agents
        observations = self.observations[steps]
        return Batch(
            x=observations.reshape(-1, *observations.shape[2:]),
            y=self.actions[steps].reshape(-1),
            edge_index=edge_index,
            towards=self.towards[edge_ids],
            displacement=self.displacements[edge_ids],
            batch=torch.arange(len(steps)).repeat_interleave(num_agents),
            ptr=torch.arange(len(steps) + 1) * num_agents,
        )


class MixedStepStore(torch.utils.data.Dataset):
    """Expert steps of cases with different numbers of agents: one :class:`ExpertStepStore`
    per team size, indexed as one dataset (the sizes' steps one after another, in increasing
    size). A batch must come from one size (:class:`TeamSizeBatchSampler` makes them so), as
    a step's graph has all of its case's agents."""

    def __init__(
        self, obs_radius: int = 5, comm_radius: float = 7.0, cost_to_go: bool = False
    ) -> None:
        self.obs_radius, self.comm_radius, self.cost_to_go = obs_radius, comm_radius, cost_to_go
        self.stores: dict[int, ExpertStepStore] = {}

    @classmethod
    def from_cases(
        cls,
        case_sets: list[CaseSet],
        obs_radius: int = 5,
        comm_radius: float = 7.0,
        cost_to_go: bool = False,
    ) -> MixedStepStore:
        mixed = cls(obs_radius, comm_radius, cost_to_go)
        for cases in case_sets:
            for case in range(len(cases)):
                mixed.add(cases.obstacles(case), cases.joint_path(case), cases.goals[case])
        return mixed

    def add(self, obstacles: np.ndarray, joint_path: np.ndarray, goals: np.ndarray) -> int:
        """Add one expert plan to the store of its team size (created on first use)."""
        num_agents = joint_path.shape[1]
        if num_agents not in self.stores:
            self.stores[num_agents] = ExpertStepStore(
                self.obs_radius, self.comm_radius, self.cost_to_go
            )
            self.stores = dict(sorted(self.stores.items()))
        return self.stores[num_agents].add(obstacles, joint_path, goals)

    @property
    def num_cases(self) -> int:
        return sum(store.num_cases for store in self.stores.values())

    def sizes(self) -> list[int]:
        """Steps per team size, in index order."""
        return [len(store) for store in self.stores.values()]

    def __len__(self) -> int:
        return sum(self.sizes())

    def __getitem__(self, index: int | list[int] | torch.Tensor) -> Batch:
        steps = torch.as_tensor(index, dtype=torch.int64).reshape(-1)
        bounds = np.cumsum([0, *self.sizes()])
        group = int(np.searchsorted(bounds, int(steps[0]), side="right")) - 1
        if not ((steps >= bounds[group]) & (steps < bounds[group + 1])).all():
            raise IndexError("a batch of a MixedStepStore must hold one team size's steps")
        return list(self.stores.values())[group][steps - int(bounds[group])]


class TeamSizeBatchSampler(torch.utils.data.Sampler):
    """Batches of ``batch_size`` steps of one team size each, over a :class:`MixedStepStore`:
    every size's steps shuffled and cut into batches, the batches of all sizes in a shuffled
    order (so that an epoch mixes sizes in proportion to their steps)."""

    def __init__(self, sizes: list[int], batch_size: int, generator: torch.Generator) -> None:
        self.sizes, self.batch_size, self.generator = list(sizes), batch_size, generator

    def __iter__(self):
        batches, offset = [], 0
        for size in self.sizes:
            order = torch.randperm(size, generator=self.generator) + offset
            batches += list(order.split(self.batch_size))
            offset += size
        for index in torch.randperm(len(batches), generator=self.generator).tolist():
            yield batches[index].tolist()

    def __len__(self) -> int:
        return sum(-(-size // self.batch_size) for size in self.sizes)
