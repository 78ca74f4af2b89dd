"""Policies a rollout can run, and :func:`load_policy`, the step-by-step API for embedding one.

Every policy has ``reset(obstacles, goals)`` and ``act(positions, goals=None) -> actions``. Both
take either one case (``H x W``, ``N x 2``) or a batch (``B x H x W``, ``B x N x 2``); ``act``
answers in the same shape. ``goals``, when given, are the robots' current goals (lifelong use:
a robot whose goal changed plans for the new one); every policy but the expert takes them.
Importing this module needs numpy, torch and torch_geometric only.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import torch

from tokf.io import atomic_path
from tokf.rollout.base import BatchAxisPolicy
from tokf.rollout.execution import Execution, ScoredPolicy
from tokf.world import IDLE, GridMap, Instance, communication_graph, field_of_view
from tokf.world.fields import GoalFields
from tokf.world.grid import actions_between

if TYPE_CHECKING:
    from tokf.rollout.orca import OrcaPolicy
    from tokf.rollout.pibt import PibtPolicy
    from tokf.rollout.rhcr import RhcrPolicy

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
        # What decides: the same network made for inference (BatchNorm folded into the convs,
        # channels-last: 4-5x faster on CPU, logits equal to ~1e-5); ``model`` stays as
        # trained, for export and inspection.
        for_inference = getattr(self.model, "for_inference", None)
        self.inference_model = for_inference() if for_inference else self.model
        self.execution = execution or Execution()
        self.cost_to_go = cost_to_go
        self.obs_radius = obs_radius
        self.comm_radius = comm_radius
        self.device = torch.device(device)
        self.name = name

    def _reads_fields(self) -> bool:
        # The cost-to-go channel reads each robot's distance field over its window.
        return self.cost_to_go

    def _cost_to_go_fields(self) -> GoalFields | None:
        return self.fields if self.cost_to_go else None

    @torch.inference_mode()
    def _scores(self, positions: np.ndarray) -> np.ndarray:
        batch, num_agents = positions.shape[:2]
        observations = field_of_view(
            self.obstacles, positions, self.goals, self.obs_radius, self._cost_to_go_fields()
        )
        graph = communication_graph(positions, self.goals, self.comm_radius)
        logits = self.inference_model.forward_tensors(
            torch.from_numpy(observations.reshape(batch * num_agents, *observations.shape[2:])).to(
                self.device
            ),
            torch.from_numpy(graph.edge_index).to(self.device),
            torch.from_numpy(graph.towards).to(self.device),
            torch.from_numpy(graph.displacement).to(self.device),
        )
        return logits.float().cpu().numpy().reshape(batch, num_agents, -1)


class ExpertPolicy(BatchAxisPolicy):
    """The expert as a policy: plans each case with CBS at its first step, then replays it.
    One-shot only: ``act`` refuses ``goals`` (lifelong use is RHCR's).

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

    def act(self, positions: np.ndarray, goals: np.ndarray | None = None) -> np.ndarray:
        if goals is not None:
            raise ValueError(
                "policy=expert replays one plan to fixed goals and takes no new ones: for "
                "lifelong MAPF, use policy=rhcr (the centralized lifelong planner)"
            )
        return super().act(positions)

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
    with atomic_path(path) as tmp:
        torch.save(payload, tmp)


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


def policy_path(name_or_path: str | Path, zoo_dir: str | Path | None = None) -> Path:
    """The file of a model's name (``<zoo_dir>/<name>.pt`` first, then the shipped
    ``tokf/zoo/<name>.pt``), or the path itself: the one place a name becomes a file."""
    name = str(name_or_path)
    path = Path(name)
    if not path.suffix:
        for folder in ([Path(zoo_dir)] if zoo_dir is not None else []) + [ZOO]:
            if (folder / f"{name}.pt").is_file():
                return folder / f"{name}.pt"
        if not path.exists():
            shipped = sorted(p.stem for p in ZOO.glob("*.pt") if not p.name.startswith("."))
            raise FileNotFoundError(
                f"no shipped policy named {name!r} (shipped: {shipped}) and no file {path}"
            )
    return path


# The best planner tokf ships; ``no_learning`` is PIBT under its execution (what the learned
# ranking must beat: the same execution fed plain distances).
BEST_MODEL = "tokf_sage_k3_ctg_mixed"
# Policies that plan their own moves: no execution to set.
PLANNERS = ("expert", "orca", "rhcr")
# The names load_policy knows without a file.
BUILTIN_POLICIES = (*PLANNERS, "pibt", "no_learning")


def load_policy(
    name_or_path: str | Path,
    execution: Execution | Mapping | str | None = None,
    device: str = "cpu",
    eval_sampling: str | None = None,
    zoo_dir: str | Path | None = None,
    planner: Mapping | None = None,
) -> LearnedPolicy | ExpertPolicy | OrcaPolicy | PibtPolicy | RhcrPolicy:
    """A ready policy: ``"expert"``, ``"orca"`` (discrete ORCA, :mod:`tokf.rollout.orca`),
    ``"rhcr"`` (centralized, lifelong: windowed PBS, :mod:`tokf.rollout.rhcr`),
    ``"pibt"`` (greedy PIBT: argmax of BFS distances under the PIBT shield,
    :mod:`tokf.rollout.pibt`), ``"no_learning"`` (the same distances under the best shipped
    model's execution), a shipped model's name (``tokf/zoo``; ``zoo_dir`` is looked in first)
    or a policy / checkpoint file.

    ``execution`` changes how scores become moves (:class:`Execution`: a whole one, a partial
    mapping or a preset's name, ``conf/execution/<name>.yaml``), over the execution the policy
    carries: a model's file carries the one it is best with. The result's
    ``reset(obstacles, goals)`` / ``act(positions, goals=None)`` take one case or a batch
    (``goals``: the robots' current goals, lifelong use; not the expert's).
    ``eval_sampling`` (``"full"`` or ``"sample"``) overrides how a SAGE-family policy picks
    neighbours at evaluation. ``planner`` changes the settings of ``"rhcr"``
    (:class:`~tokf.rollout.rhcr.RhcrConfig`'s fields, e.g. ``{"window": 15}``; the defaults
    are the POGEMA benchmark's); no other policy takes any.
    """
    changes = Execution.changes(execution)
    name = str(name_or_path)
    if name in PLANNERS and changes:
        raise ValueError(f"policy={name} has no execution to set (it plans its own moves)")
    planner = {key: value for key, value in (planner or {}).items() if value is not None}
    if planner and name != "rhcr":
        raise ValueError(f"planner settings {sorted(planner)} are policy=rhcr's, not {name}'s")
    if name == "expert":
        return ExpertPolicy()
    if name == "orca":
        from tokf.rollout.orca import OrcaPolicy  # NumPy only; imported when asked for

        return OrcaPolicy()
    if name == "rhcr":
        from tokf.rollout.rhcr import RhcrConfig, RhcrPolicy  # NumPy only; imported when asked for

        fields = set(RhcrConfig.__dataclass_fields__)
        unknown = sorted(set(planner) - fields)
        if unknown:
            raise ValueError(f"rhcr has no setting {unknown}: its settings are {sorted(fields)}")
        config = RhcrConfig(**planner)
        return RhcrPolicy(config, name=config.name())
    if name in ("pibt", "no_learning"):
        from tokf.rollout.pibt import PibtPolicy

        base = Execution(shield="pibt")
        if name == "no_learning":
            base = Execution.from_dict(read_policy_payload(policy_path(BEST_MODEL))["execution"])
        return PibtPolicy(execution=base.override(changes), name=name)
    from tokf.models.policy import build_policy  # only learned policies need the models

    path = policy_path(name, zoo_dir)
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
        execution=Execution.from_dict(payload.get("execution")).override(changes),
        cost_to_go=world.get("cost_to_go", False),
    )
