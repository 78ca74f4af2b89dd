"""Decentralized rollout of a policy over a batch of cases (SPEC §1 shielding, §5 horizon).

A policy is any object with ``reset(obstacles, goals)`` and ``act(positions) -> actions``:
learned (:class:`tokf.rollout.policy.LearnedPolicy`), the expert's replay, or a reactive one
such as ORCA. Both calls take batched arrays here (``B x H x W``, ``B x N x 2``); the single-case
API of :func:`tokf.load_policy` is the same object with the batch axis left out.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from tqdm import tqdm

from tokf.world import IDLE, Simulator, arrival_times
from tokf.world.paths import first_arrival_times

DEADLOCK_WINDOW = 5


class BatchPolicy(Protocol):
    def reset(self, obstacles: np.ndarray, goals: np.ndarray) -> None: ...

    def act(self, positions: np.ndarray) -> np.ndarray: ...


@dataclass
class CaseOutcome:
    """What happened in one case of a rollout."""

    success: bool  # every agent on its goal at one step (SPEC §5)
    steps: int  # the step the episode ended at (all on goal / all reached, or T_max)
    flowtime: int  # sum of arrival times; agents not on their goal at the end count T_max
    agents_on_goal: int
    shielded_moves: int
    deadlock: bool  # failed, and no agent moved in the last DEADLOCK_WINDOW steps
    paths: list[np.ndarray]  # each agent's cells from t = 0 to the end of the episode
    runtime_s: float
    success_latched: bool = False  # every agent stood on its goal at some step (Li et al.)
    flowtime_latched: int = 0  # sum of first arrival times; never arrived: T_max


def rollout(
    policy: BatchPolicy,
    obstacles: np.ndarray,
    starts: np.ndarray,
    goals: np.ndarray,
    max_steps: np.ndarray,
    seed: int = 0,
    progress: bool = False,
    latched: bool = False,
) -> list[CaseOutcome]:
    """Run ``B`` cases of ``N`` agents together until each succeeds or reaches its ``max_steps``.

    A case succeeds when all its agents stand on their goals at once (SPEC §5), or with
    ``latched`` (Li et al.'s protocol) once every agent has stood on its goal at some step.
    Both successes are measured in every case either way. Every step is one forward pass of
    the policy over all agents of all unfinished cases: finished cases idle (their agents stay
    put) until the whole batch is done, and a policy that can (``keep``) drops them, so they
    cost nothing. Moves a policy's own shield (PIBT) changed count as shielded, beside those
    the world's shield overrides.
    """
    starts = np.asarray(starts, dtype=np.int64)
    goals = np.asarray(goals, dtype=np.int64)
    batch = starts.shape[0]
    max_steps = np.broadcast_to(np.asarray(max_steps, dtype=np.int64), (batch,))
    simulator = Simulator(obstacles, starts, goals, seed=seed)
    policy.reset(simulator.obstacles, goals)
    end = np.full(batch, -1, dtype=np.int64)
    reached = np.zeros(goals.shape[:2], dtype=bool)
    policy_overridden = np.zeros(goals.shape[:2], dtype=np.int64)
    acting = np.arange(batch)  # the cases the policy holds, in its order
    started = time.perf_counter()
    horizon = int(max_steps.max())
    for t in tqdm(range(horizon + 1), disable=not progress, desc="rollout", leave=False):
        on_goal = simulator.on_goal()
        reached |= on_goal
        done = reached.all(axis=1) if latched else on_goal.all(axis=1)
        finishing = (end < 0) & (done | (t >= max_steps))
        end[finishing] = t
        if (end >= 0).all():
            break
        running = end < 0
        acting = compact_batch(policy, acting, running)
        actions = np.full(goals.shape[:2], IDLE, dtype=np.int64)
        actions[acting] = policy.act(simulator.positions[acting])
        overridden = getattr(policy, "overridden", None)
        if overridden is not None:
            policy_overridden[acting] += overridden & running[acting][:, None]
        actions[~running] = IDLE
        simulator.step(actions)
    runtime = (time.perf_counter() - started) / batch
    trajectory = simulator.trajectory()  # T x B x N x 2
    shielded = simulator.shielded_moves.sum(1) + policy_overridden.sum(1)
    return [
        case_outcome(
            trajectory[: end[case] + 1, case],
            goals[case],
            int(max_steps[case]),
            int(shielded[case]),
            runtime,
        )
        for case in range(batch)
    ]


def case_outcome(
    positions: np.ndarray, goals: np.ndarray, max_steps: int, shielded_moves: int, runtime_s: float
) -> CaseOutcome:
    """The outcome of one case from its trajectory (``T+1 x N x 2``, ending where the episode
    ended); agents off their goal at the end are charged ``max_steps``."""
    arrived = arrival_times(positions, goals)
    on_goal = arrived >= 0
    first = first_arrival_times(positions, goals)
    success = bool(on_goal.all())
    steps = len(positions) - 1
    moved = np.abs(np.diff(positions[-DEADLOCK_WINDOW - 1 :], axis=0)).sum()
    return CaseOutcome(
        success=success,
        steps=steps,
        flowtime=int(np.where(on_goal, arrived, max_steps).sum()),
        agents_on_goal=int(on_goal.sum()),
        shielded_moves=shielded_moves,
        deadlock=not success and steps >= DEADLOCK_WINDOW and moved == 0,
        paths=[positions[:, agent] for agent in range(positions.shape[1])],
        runtime_s=runtime_s,
        success_latched=bool((first >= 0).all()),
        flowtime_latched=int(np.where(first >= 0, first, max_steps).sum()),
    )


def compact_batch(policy: BatchPolicy, acting: np.ndarray, running: np.ndarray) -> np.ndarray:
    """The cases the policy acts on from now: ``acting`` less the finished ones, if the policy
    can drop them (``keep``); else ``acting`` as it is."""
    still = running[acting]
    if still.all() or not hasattr(policy, "keep"):
        return acting
    return acting[still] if policy.keep(np.flatnonzero(still)) else acting
