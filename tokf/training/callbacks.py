"""Callbacks: validation by rollout (one-shot or lifelong), the online experts (one-shot and
lifelong DAgger), and the wall time of every epoch."""

from __future__ import annotations

import logging
import time
from typing import TYPE_CHECKING

import numpy as np
from lightning.pytorch import Callback, LightningModule, Trainer

from tokf.rollout.evaluate import EvalCase, result_rows, run_cases, summarize
from tokf.rollout.execution import Execution
from tokf.rollout.policy import LearnedPolicy
from tokf.rollout.rollout import DEADLOCK_WINDOW, CaseOutcome

if TYPE_CHECKING:
    from tokf.expert.rhcr import WindowedSolver

log = logging.getLogger(__name__)
SCORE_FLOWTIME_WEIGHT = 0.004  # val/score's tie-break: FI's whole range below one case in 100


def _policy_of(module: LightningModule) -> LearnedPolicy:
    return LearnedPolicy(
        module.policy,
        module.hparams.obs_radius,
        module.hparams.comm_radius,
        device=module.device,
        cost_to_go=module.cost_to_go,
        execution=Execution.from_dict(module.hparams.get("execution")),
    )


def _rollout(module: LightningModule, cases: list[EvalCase], seed: int) -> list[CaseOutcome]:
    was_training = module.policy.training
    try:
        return run_cases(
            _policy_of(module), cases, batch_size=len(cases), seed=seed, progress=False
        )
    finally:
        module.policy.train(was_training)


def validation_score(success_rate: float, flowtime_increase: float | None) -> float:
    """``val/score``: ``SR - 0.004 FI``, FI clipped to [-1, 1] (1 where nothing succeeded). A
    difference in FI never outweighs one case of 100 more solved, and among equal success rates
    the shorter paths win, below the reference too: at densities where the reference is LaCAM's
    plan, not an optimum, a policy's flowtime increase is negative (clipping it at 0 tied every
    such epoch, and the first one was kept)."""
    increase = 1.0 if flowtime_increase is None else min(max(flowtime_increase, -1.0), 1.0)
    return success_rate - SCORE_FLOWTIME_WEIGHT * increase


class RolloutValidation(Callback):
    """At every validation, roll the policy out on the first ``num_cases`` validation cases.

    Logs ``val/success_rate`` and ``val/flowtime_increase`` (the paper's Fig 7 curves), and
    ``val/score``, which chooses the best checkpoint: the success rate, ties broken by the
    flowtime increase (:func:`validation_score`).

    ``lifelong_steps`` (a number of steps): validate lifelong instead, the cases' first goals
    then seeded ones (POGEMA's generator, seed ``seed``): ``val/throughput`` (goals reached per
    step, per case, averaged) is ``val/score``.
    """

    def __init__(
        self, num_cases: int = 100, seed: int = 0, lifelong_steps: int | None = None
    ) -> None:
        self.num_cases, self.seed, self.lifelong_steps = num_cases, seed, lifelong_steps
        self.scores: dict[int, tuple[float, float]] = {}  # epoch -> (val/score, success rate)

    def on_validation_epoch_end(self, trainer: Trainer, pl_module: LightningModule) -> None:
        if trainer.sanity_checking:
            return
        cases = trainer.datamodule.valid_cases[: self.num_cases]
        if self.lifelong_steps:
            outcomes = _lifelong_rollouts(pl_module, cases, self.lifelong_steps, self.seed)
            rate = float(np.mean([outcome.throughput for _, outcome in outcomes]))
            pl_module.log("val/throughput", rate)
            pl_module.log("val/score", rate)
            self.scores[trainer.current_epoch] = (rate, float("nan"))
            return
        summary = summarize(result_rows(cases, _rollout(pl_module, cases, self.seed)))
        pl_module.log("val/success_rate", summary["success_rate"])
        increase = summary["flowtime_increase"]
        pl_module.log("val/flowtime_increase", float("nan") if increase is None else increase)
        pl_module.log("val/deadlocks", float(summary["deadlocks"]))
        score = validation_score(summary["success_rate"], increase)
        pl_module.log("val/score", score)
        self.scores[trainer.current_epoch] = (score, summary["success_rate"])

    def best_success_rate(self) -> float | None:
        """The success rate of the epoch with the best ``val/score``."""
        best = max(self.scores.values())[1] if self.scores else None
        return None if best is None or np.isnan(best) else best  # lifelong: no success rate

    def state_dict(self) -> dict:  # kept in checkpoints, so a resumed run knows every epoch
        return {"scores": {str(epoch): list(value) for epoch, value in self.scores.items()}}

    def load_state_dict(self, state_dict: dict) -> None:
        self.scores = {int(e): tuple(v) for e, v in state_dict.get("scores", {}).items()}


class OnlineExpert(Callback):
    """Li et al.'s online expert (DAgger-style): learn from the states the policy gets stuck in.

    Every ``every_n_epochs`` epochs, roll the policy out on ``num_cases`` training cases (a
    different window each time). For each failure, take the state where it went wrong (the
    start of its final standstill, or the step where the expert would have finished), have
    the expert solve from there, and add that plan's steps to the training set.

    ``states="visited"`` is DAgger proper: from every rollout, failed or not, the expert labels
    ``states_per_rollout`` states drawn uniformly from those the policy visited (CBS from that
    joint state, the whole plan from there added). The rollouts use the policy's deployed
    execution (the module's ``execution``). ``fallback`` (e.g. ``ecbs``) labels the states
    CBS gives up on within its budget (crowded ones, with many robots); ``windowed`` is RHCR's
    windowed PBS (:class:`tokf.expert.rhcr.WindowedSolver`, conflict-free for ``window``
    steps, towards the case's goals): a label that exists at any density, its ``window`` steps
    added where CBS and ECBS would give up.
    """

    def __init__(
        self,
        every_n_epochs: int = 1,
        num_cases: int = 100,
        time_limit: float = 2.0,
        node_limit: int = 2000,
        seed: int = 0,
        states: str = "stuck",
        states_per_rollout: int = 2,
        fallback: str | None = None,
        window: int = 10,
    ) -> None:
        if states not in ("stuck", "visited"):
            raise ValueError(f"online_expert.states must be stuck or visited, got {states!r}")
        if window < 1:
            raise ValueError(f"online_expert.window must be at least 1, got {window}")
        self.every_n_epochs, self.num_cases = every_n_epochs, num_cases
        self.time_limit, self.node_limit, self.seed = time_limit, node_limit, seed
        self.states, self.states_per_rollout = states, states_per_rollout
        self.solvers = ["cbs"] + ([fallback] if fallback and fallback != "windowed" else [])
        self.windowed, self.window = fallback == "windowed", window
        self.rng = np.random.default_rng(seed)
        self.added_cases = self.windowed_labels = 0

    def on_train_epoch_end(self, trainer: Trainer, pl_module: LightningModule) -> None:
        if (trainer.current_epoch + 1) % self.every_n_epochs:
            return
        from tokf.expert.rhcr import WindowedSolver

        datamodule = trainer.datamodule
        cases = _epoch_cases(datamodule.train_cases, trainer.current_epoch, self)
        started = time.perf_counter()
        outcomes = _rollout(pl_module, cases, self.seed + trainer.current_epoch)
        failures = added = 0
        self.windowed_labels = 0
        for case, outcome in zip(cases, outcomes):
            failures += not outcome.success
            positions = np.stack(outcome.paths, axis=1)
            if self.states == "visited":
                picks = self.rng.choice(len(positions), self.states_per_rollout)
                states = [positions[t] for t in picks]
            elif outcome.success:
                continue
            else:
                states = [_stuck_state(positions, case.makespan_opt or 0)]
            solver = WindowedSolver(case.obstacles) if self.windowed else None  # one per map
            for state in states:
                plan = self.label(case, state, solver)
                if plan is not None and (plan[1:] != plan[:1]).any():
                    datamodule.train_store.add(case.obstacles, plan, case.goals)
                    added += 1
        self.added_cases += added
        pl_module.log("online_expert/failures", float(failures))
        pl_module.log("online_expert/added_cases", float(self.added_cases))
        log.info(
            "online expert: %d/%d rollouts failed, %d cases added (%d windowed; %d in all), %.1f s",
            failures,
            len(cases),
            added,
            self.windowed_labels,
            self.added_cases,
            time.perf_counter() - started,
        )

    def label(
        self, case: EvalCase, state: np.ndarray, solver: WindowedSolver | None = None
    ) -> np.ndarray | None:
        """The expert's joint plan from ``state`` towards the case's goals (``T x N x 2``): CBS's
        (then the fallback's) whole plan, else with ``fallback=windowed`` RHCR's window (on
        ``solver``, the case map's, made here if not given); None where every solver gave up."""
        from tokf.expert import SolverError, solve_with_fallback
        from tokf.expert.rhcr import WindowedSolver
        from tokf.world import GridMap, Instance, pad_paths

        instance = Instance(GridMap(case.obstacles), state, case.goals)
        try:
            solution = solve_with_fallback(instance, self.solvers, self.time_limit, self.node_limit)
            return pad_paths(solution.paths)
        except SolverError:
            if not self.windowed:
                return None  # no label from this state: every solver gave up

        solver = solver or WindowedSolver(case.obstacles)
        plan = windowed_label(solver, state, case.goals, self.window, self.time_limit)
        self.windowed_labels += plan is not None
        return plan


def windowed_label(
    solver: WindowedSolver, positions: np.ndarray, goals: np.ndarray, window: int, time_limit: float
) -> np.ndarray | None:
    """RHCR's windowed PBS from ``positions`` towards ``goals``: the ``window + 1`` joint
    positions it would execute (``(window + 1) x N x 2``), or None where its search gave up."""
    from tokf.expert.rhcr import cell_at

    plan = solver.solve(solver.cells(positions), solver.cells(goals), window, time_limit)
    if not plan.solved:
        return None
    cells = [[cell_at(path, k) for path in plan.paths] for k in range(window + 1)]
    width = solver.width
    return np.stack(np.divmod(np.array(cells, dtype=np.int64), width), axis=-1)


class LifelongExpert(Callback):
    """DAgger for lifelong use: learn from the states the policy visits when it never stops.

    Every ``every_n_epochs`` epochs, run the policy lifelong for ``steps`` steps on
    ``num_cases`` training cases (a different window each time: their maps and starts, their
    goals first, then seeded ones, POGEMA's generator), under the deployed execution. From each
    rollout ``states_per_rollout`` visited states are drawn; RHCR's windowed expert (windowed
    PBS, :class:`tokf.expert.rhcr.WindowedSolver`) plans every robot from there towards its
    goal of that moment, conflict-free for ``window`` steps, and those steps (what RHCR would
    execute) join the training set. Windowed labels exist at any density: tens of
    milliseconds at 64 robots on 20x20, where CBS from the same state gives up.
    """

    def __init__(
        self,
        every_n_epochs: int = 1,
        num_cases: int = 100,
        steps: int = 64,
        states_per_rollout: int = 4,
        window: int = 10,
        time_limit: float = 2.0,
        seed: int = 0,
    ) -> None:
        if window < 1 or steps < 1:
            raise ValueError("lifelong_expert: window and steps must be at least 1")
        self.every_n_epochs, self.num_cases, self.steps = every_n_epochs, num_cases, steps
        self.states_per_rollout, self.window = states_per_rollout, window
        self.time_limit, self.seed = time_limit, seed
        self.rng = np.random.default_rng(seed)
        self.added_cases = 0

    def on_train_epoch_end(self, trainer: Trainer, pl_module: LightningModule) -> None:
        if (trainer.current_epoch + 1) % self.every_n_epochs:
            return
        from tokf.expert.rhcr import WindowedSolver
        from tokf.world.lifelong import goal_timeline

        datamodule = trainer.datamodule
        cases = _epoch_cases(datamodule.train_cases, trainer.current_epoch, self)
        started = time.perf_counter()
        rollouts = _lifelong_rollouts(
            pl_module, cases, self.steps, self.seed + trainer.current_epoch
        )
        added = unsolved = 0
        for case, outcome in rollouts:
            solver = WindowedSolver(case.obstacles)
            timeline = goal_timeline(outcome.goals, len(outcome.paths))
            for t in self.rng.choice(self.steps, self.states_per_rollout).tolist():
                positions, goals = outcome.paths[t], timeline[t]
                joint = windowed_label(solver, positions, goals, self.window, self.time_limit)
                if joint is None:
                    unsolved += 1
                    continue  # no label from this state: the window's search gave up
                if (joint[1:] != joint[:1]).any():
                    datamodule.train_store.add(case.obstacles, joint, goals)
                    added += 1
        self.added_cases += added
        throughput = float(np.mean([outcome.throughput for _, outcome in rollouts]))
        pl_module.log("lifelong_expert/throughput", throughput)
        pl_module.log("lifelong_expert/added_cases", float(self.added_cases))
        log.info(
            "lifelong expert: %d rollouts (throughput %.3f), %d windows added (%d in all), "
            "%d unsolved, %.1f s",
            len(rollouts),
            throughput,
            added,
            self.added_cases,
            unsolved,
            time.perf_counter() - started,
        )


def _epoch_cases(pool: list[EvalCase], epoch: int, expert) -> list[EvalCase]:
    """The online expert's ``num_cases`` training cases of this epoch: a window that moves on
    through the pool from one round to the next (``every_n_epochs`` epochs a round)."""
    first = (epoch // expert.every_n_epochs * expert.num_cases) % len(pool)
    return [pool[(first + i) % len(pool)] for i in range(min(expert.num_cases, len(pool)))]


def _lifelong_rollouts(
    module: LightningModule, cases: list[EvalCase], steps: int, seed: int
) -> list[tuple[EvalCase, object]]:
    """Lifelong rollouts of the module's policy on ``cases`` (grouped into batches of one map
    shape and team size): ``(case, LifelongOutcome)`` pairs, in the cases' order."""
    from tokf.rollout.lifelong import lifelong_rollout
    from tokf.world.lifelong import TaskStream

    groups: dict[tuple, list[int]] = {}
    for index, case in enumerate(cases):
        groups.setdefault((case.obstacles.shape, len(case.starts)), []).append(index)
    found: dict[int, object] = {}
    was_training = module.policy.training
    try:
        for members in groups.values():
            obstacles = np.stack([cases[i].obstacles for i in members])
            starts = np.stack([cases[i].starts for i in members])
            goals = np.stack([cases[i].goals for i in members])
            tasks = TaskStream.generated(obstacles, goals, seed=seed)
            outcomes = lifelong_rollout(_policy_of(module), obstacles, starts, tasks, steps, seed)
            found.update(zip(members, outcomes))
    finally:
        module.policy.train(was_training)
    return [(cases[i], found[i]) for i in range(len(cases))]


def _stuck_state(positions: np.ndarray, expert_makespan: int) -> np.ndarray:
    """Where a failed rollout (``T x N x 2``) went wrong: the start of a final standstill of
    at least DEADLOCK_WINDOW steps, else the step at which the expert had finished."""
    moved = np.abs(np.diff(positions, axis=0)).sum(axis=(1, 2)) > 0
    last_move = np.flatnonzero(moved)
    standstill_from = int(last_move[-1]) + 1 if len(last_move) else 0
    if len(positions) - 1 - standstill_from >= DEADLOCK_WINDOW:
        return positions[standstill_from]
    return positions[min(expert_makespan, len(positions) - 1)]


class EpochTimer(Callback):
    """Logs the wall time of each training epoch (the paper's Fig 8)."""

    def on_train_epoch_start(self, trainer: Trainer, pl_module: LightningModule) -> None:
        self._started = time.perf_counter()

    def on_train_epoch_end(self, trainer: Trainer, pl_module: LightningModule) -> None:
        pl_module.log("time/epoch_s", time.perf_counter() - self._started)
