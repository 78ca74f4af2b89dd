"""Policies a rollout can run, and :func:`load_policy`, the step-by-step API for embedding one.

Every policy has ``reset(obstacles, goals)`` and ``act(positions) -> actions``. Both take either
one case (``H x W``, ``N x 2``) or a batch (``B x H x W``, ``B x N x 2``); ``act`` answers in the
same shape. Importing this module needs numpy, torch and torch_geometric only.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import torch

from tokf.rollout.base import BatchAxisPolicy
from tokf.rollout.execution import Execution, ScoredPolicy
from tokf.world import IDLE, GridMap, Instance, communication_graph, field_of_view
from tokf.world.grid import actions_between, distance_fields

if TYPE_CHECKING:
    from tokf.rollout.orca import OrcaPolicy
    from tokf.rollout.pibt import PibtPolicy

POLICY_FORMAT = "tokf-policy/1"
ZOO = Path(__file__).resolve().parent.parent / "zoo"


class LearnedPolicy(ScoredPolicy):
    """A trained :class:`tokf.models.Policy`; its logits become moves by ``execution``
    (:class:`tokf.rollout.execution.Execution`: argmax or sampled, naive or PIBT shield).

    Each agent's logits depend only on its own field of view and the messages of agents
    within ``comm_radius``: the graph is rebuilt from the positions at every step.
    """

    def __init__(
        self,
        model: torch.nn.Module,
        obs_radius: int = 5,
        comm_radius: float = 7.0,
        device: str | torch.device = "cpu",
        name: str = "",
        execution: Execution | None = None,
        cost_to_go: bool = False,
    ) -> None:
        self.model = model.to(device).eval()
        self.execution = execution or Execution()
        self.cost_to_go = cost_to_go
        self.obs_radius = obs_radius
        self.comm_radius = comm_radius
        self.device = torch.device(device)
        self.name = name

    def _prepare(self, obstacles: np.ndarray, goals: np.ndarray) -> None:
        # The observation is built from the map, goals and positions at every step; the
        # cost-to-go channel reads each agent's distance field, computed (and padded for the
        # window) once here.
        self._distances = (
            distance_fields(obstacles, goals, pad=self.obs_radius) if self.cost_to_go else None
        )

    def _keep(self, cases: np.ndarray) -> None:
        if self._distances is not None:
            self._distances = self._distances[cases]

    def _distance_fields(self, obstacles: np.ndarray, goals: np.ndarray) -> np.ndarray:
        if self._distances is None:  # a policy without the cost-to-go channel
            return super()._distance_fields(obstacles, goals)
        return self._distances

    @torch.inference_mode()
    def _scores(self, positions: np.ndarray) -> np.ndarray:
        batch, num_agents = positions.shape[:2]
        observations = field_of_view(
            self.obstacles, positions, self.goals, self.obs_radius, self._distances
        )
        graph = communication_graph(positions, self.goals, self.comm_radius)
        logits = self.model.forward_tensors(
            torch.from_numpy(observations.reshape(batch * num_agents, *observations.shape[2:])).to(
                self.device
            ),
            torch.from_numpy(graph.edge_index).to(self.device),
            torch.from_numpy(graph.towards).to(self.device),
        )
        return logits.float().cpu().numpy().reshape(batch, num_agents, -1)


class ExpertPolicy(BatchAxisPolicy):
    """The expert as a policy: plans each case with CBS at its first step, then replays it.

    ``known_plans`` maps :func:`plan_key` to a ``T x N x 2`` joint plan already solved (a
    dataset's), so that evaluation replays exactly the plans the metrics compare against.
    """

    def __init__(
        self,
        solver: str = "cbs",
        time_limit: float = 30.0,
        known_plans: dict[bytes, np.ndarray] | None = None,
    ) -> None:
        self.solver, self.time_limit = solver, time_limit
        self.known_plans = known_plans or {}

    def _reset(self, obstacles: np.ndarray, goals: np.ndarray) -> None:
        self.obstacles, self.goals = obstacles, goals
        self.plans: list[np.ndarray | None] | None = None
        self.t = 0

    def _plan(self, case: int, starts: np.ndarray) -> np.ndarray | None:
        from tokf.expert import SolverError, solve
        from tokf.world import pad_paths

        key = plan_key(self.obstacles[case], starts, self.goals[case])
        if key not in self.known_plans:
            try:
                instance = Instance(GridMap(self.obstacles[case]), starts, self.goals[case])
                solution = solve(instance, self.solver, time_limit=self.time_limit)
                self.known_plans[key] = pad_paths(solution.paths)
            except SolverError:
                return None  # unsolved: the agents stay put and the case fails
        return self.known_plans[key]

    def _act(self, positions: np.ndarray) -> np.ndarray:
        if self.plans is None:
            self.plans = [self._plan(b, positions[b]) for b in range(len(positions))]
        actions = np.full(positions.shape[:2], IDLE, dtype=np.int64)
        for case, plan in enumerate(self.plans):
            if plan is not None and self.t + 1 < len(plan):
                actions[case] = actions_between(plan[self.t], plan[self.t + 1])
        self.t += 1
        return actions


def plan_key(obstacles: np.ndarray, starts: np.ndarray, goals: np.ndarray) -> bytes:
    """Identify an instance by its content (map, starts, goals)."""
    return b"|".join(
        np.ascontiguousarray(a, dtype=np.int64).tobytes() for a in (obstacles, starts, goals)
    )


def save_policy_file(
    path: str | Path, build: dict, state_dict: dict, world: dict, extra: dict | None = None
) -> None:
    """Write a self-contained policy file: how to build the model, its weights, its world."""
    payload = {
        "format": POLICY_FORMAT,
        "build": build,
        "state_dict": state_dict,
        "world": world,
        **(extra or {}),
    }
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp")
    torch.save(payload, tmp)
    tmp.replace(path)


def read_policy_payload(path: str | Path) -> dict:
    """The policy part of a policy file or of a tokf training checkpoint (``.ckpt``)."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"checkpoint not found: {path}")
    try:
        # weights_only: plain containers and tensors only, so nothing executes and no
        # Lightning class needs importing.
        payload = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as error:  # noqa: BLE001 - any unpickling failure means "not ours"
        raise ValueError(f"{path} is not a tokf policy or checkpoint: {error}") from None
    payload = payload.get("tokf_policy", payload) if isinstance(payload, dict) else None
    if not isinstance(payload, dict) or payload.get("format") != POLICY_FORMAT:
        raise ValueError(f"{path} is not a tokf policy or checkpoint (no '{POLICY_FORMAT}' entry)")
    return payload


def policy_path(name_or_path: str | Path) -> Path:
    """The file of a shipped model's name (``tokf/zoo/<name>.pt``), or the path itself."""
    name = str(name_or_path)
    path = Path(name)
    if not path.suffix and (ZOO / f"{name}.pt").is_file():
        return ZOO / f"{name}.pt"
    if not path.exists() and not path.suffix:
        shipped = sorted(p.stem for p in ZOO.glob("*.pt"))
        raise FileNotFoundError(
            f"no shipped policy named {name!r} (shipped: {shipped}) and no file {path}"
        )
    return path


def load_policy(
    name_or_path: str | Path,
    device: str = "cpu",
    eval_sampling: str | None = None,
    action_selection: str | None = None,
    shield: str | None = None,
    temperature: float | None = None,
    seed: int | None = None,
    stuck_steps: int | None = None,
    stuck_ranking: str | None = None,
    stuck_until_goal: bool | None = None,
    hold_goal: bool | None = None,
    give_way: bool | None = None,
    swap: bool | None = None,
    make_way: bool | None = None,
) -> LearnedPolicy | ExpertPolicy | OrcaPolicy | PibtPolicy:
    """A ready policy: ``"expert"``, ``"orca"`` (discrete ORCA with its defaults, see
    :mod:`tokf.rollout.orca`), ``"pibt"`` (the greedy PIBT baseline, :mod:`tokf.rollout.pibt`),
    a shipped model's name (``tokf/zoo``), or a file path.

    The result's ``reset(obstacles, goals)`` / ``act(positions)`` take one case or a batch.
    ``action_selection`` (``argmax``/``sample``), ``shield`` (``naive``/``pibt``),
    ``temperature``, ``stuck_steps``, ``stuck_ranking``, ``stuck_until_goal``, ``hold_goal``,
    ``give_way``, ``swap``, ``make_way`` and ``seed`` override the execution a policy file
    carries (argmax + naive where it carries none; see :mod:`tokf.rollout.execution`); they
    apply to learned policies and to ``"pibt"``. ``eval_sampling`` (``"full"`` or ``"sample"``)
    overrides how a SAGE-family policy picks neighbours at evaluation.
    """
    overrides = {
        "action_selection": action_selection,
        "shield": shield,
        "temperature": temperature,
        "stuck_steps": stuck_steps,
        "stuck_ranking": stuck_ranking,
        "stuck_until_goal": stuck_until_goal,
        "hold_goal": hold_goal,
        "give_way": give_way,
        "swap": swap,
        "make_way": make_way,
        "seed": seed,
    }
    name = str(name_or_path)
    if name in ("expert", "orca") and any(v is not None for v in overrides.values()):
        raise ValueError(f"policy={name} has no execution to override (it plans its own moves)")
    if name == "expert":
        return ExpertPolicy()
    if name == "orca":
        from tokf.rollout.orca import OrcaPolicy  # NumPy only; imported when asked for

        return OrcaPolicy()
    if name == "pibt":
        from tokf.rollout.pibt import PibtPolicy

        return PibtPolicy(execution=Execution(shield="pibt").replace(**overrides))
    from tokf.models.policy import build_policy  # only learned policies need the models

    path = policy_path(name)
    payload = read_policy_payload(path)
    build = dict(payload["build"])
    if eval_sampling is not None:
        build["eval_sampling"] = eval_sampling
    model = build_policy(**build)
    model.load_state_dict(payload["state_dict"])
    world = payload.get("world", {})
    return LearnedPolicy(
        model,
        obs_radius=world.get("obs_radius", 5),
        comm_radius=world.get("comm_radius", 7.0),
        device=device,
        name=path.stem,
        execution=Execution.from_dict(payload.get("execution")).replace(**overrides),
        cost_to_go=world.get("cost_to_go", False),
    )
