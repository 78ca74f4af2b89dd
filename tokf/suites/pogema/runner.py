"""A tokf policy, with its execution, on a POGEMA suite's episodes.

tokf decides the moves: every step, the positions of all agents of all episodes of one team
size come back, the policy acts on the whole batch in one forward pass, its execution's shield
makes the joint move valid, and the moves go to POGEMA (or, ``simulator: tokf``, to
:class:`~tokf.suites.pogema.world.TokfWorld`).

Trust checks, at every step of every episode: POGEMA must move every agent exactly as sent
(a valid joint move passes its ``soft`` collision system unchanged), else the run stops with
the episode named. At every episode's end, CSR, ISR and SoC are recomputed from the agents'
positions (:func:`~tokf.suites.pogema.metrics.pogema_metrics`) beside the ones POGEMA reports;
both land in ``results.csv`` (``metrics_match`` says whether they agree).
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from tqdm import tqdm

from tokf.rollout.rollout import CaseOutcome, case_outcome, compact_batch
from tokf.suites.pogema.environment import POGEMA_VERSION, PogemaError, pogema_python
from tokf.suites.pogema.episodes import episode_arrays, pogema_episodes
from tokf.suites.pogema.lifelong import evaluate_lmapf
from tokf.suites.pogema.metrics import METRICS, metrics_match, pogema_metrics
from tokf.suites.pogema.process import TO_POGEMA, PogemaProcess
from tokf.suites.pogema.suite import PogemaSuite
from tokf.suites.pogema.tables import comparison_rows, write_tables
from tokf.suites.pogema.world import TokfWorld
from tokf.world import IDLE, shield

log = logging.getLogger(__name__)


@dataclass
class EpisodeResult:
    """One episode: its instance, what happened, and POGEMA's own metrics."""

    episode: dict
    obstacles: np.ndarray
    starts: np.ndarray
    goals: np.ndarray
    outcome: CaseOutcome
    ours: dict
    reported: dict


def run_team(
    policy,
    process: PogemaProcess | TokfWorld,
    episodes: list[dict],
    seed: int = 0,
) -> list[EpisodeResult]:
    """Episodes of one team size, stepped together: one ``policy.act`` per step for all."""
    answer = process.request({"op": "reset", "episodes": episodes})
    maps, obstacles, positions, goals = episode_arrays(answer["episodes"], episodes)
    batch, num_agents = goals.shape[:2]
    limit = int(episodes[0]["grid_config"].get("max_episode_steps", 64))
    policy.reset(obstacles, goals)
    rng = np.random.default_rng(seed)
    history = [positions]
    shielded = np.zeros((batch, num_agents), dtype=np.int64)
    done = np.zeros(batch, dtype=bool)
    end = np.full(batch, limit, dtype=np.int64)
    reported: list[dict | None] = [None] * batch
    started = time.perf_counter()
    acting = np.arange(batch)  # the episodes the policy holds (finished ones are dropped)
    for t in range(limit):
        acting = compact_batch(policy, acting, ~done)
        wanted = np.full((batch, num_agents), IDLE, dtype=np.int64)
        wanted[acting] = policy.act(positions[acting])
        overridden = getattr(policy, "overridden", None)
        wanted[done] = IDLE
        step = shield(obstacles, positions, wanted, rng)
        shielded += step.shielded & ~done[:, None]
        if overridden is not None:
            shielded[acting] += overridden & ~done[acting][:, None]
        answer = process.request({"op": "step", "actions": TO_POGEMA[step.actions].tolist()})
        moved = np.array(answer["positions"], dtype=np.int64)
        mismatch = ~done & (moved != step.positions).any(-1).any(-1)
        if mismatch.any():
            first = int(np.flatnonzero(mismatch)[0])
            raise PogemaError(
                f"{episodes[first]['map_name']} with {num_agents} agents, step {t}: POGEMA did "
                "not move the agents as sent (action order or collision rules differ)"
            )
        positions = np.where(done[:, None, None], positions, moved)
        history.append(positions)
        for index in np.flatnonzero(~done & np.array(answer["done"])):
            end[index] = t + 1
            reported[index] = answer["metrics"][index]
        done |= np.array(answer["done"], dtype=bool)
        if done.all():
            break
    runtime = (time.perf_counter() - started) / batch
    trajectory = np.stack(history)
    results = []
    for index, episode in enumerate(episodes):
        path = trajectory[: end[index] + 1, index]
        goal = goals[index]
        outcome = case_outcome(path, goal, limit, int(shielded[index].sum()), runtime)
        results.append(
            EpisodeResult(
                episode=episode,
                obstacles=maps[index],
                starts=trajectory[0, index],
                goals=goal,
                outcome=outcome,
                ours=pogema_metrics(path, goal),
                reported=reported[index] or {},
            )
        )
    return results


def run_suite(
    policy,
    suite: PogemaSuite,
    venv: str | Path | None = None,
    seed: int = 0,
    progress: bool = True,
    desc: str = "pogema",
) -> list[EpisodeResult]:
    """Every episode of ``suite`` inside POGEMA (or, ``simulator: tokf``, in tokf's world), one
    batch (:meth:`PogemaSuite.batches`: a team size) at a time. ``venv``: POGEMA's environment
    (default :func:`~tokf.suites.pogema.environment.default_venv`), created on first use."""
    if suite.lifelong:
        raise ValueError(
            f"suite {suite.name} is lifelong (on_target restart): run it with "
            "tokf.suites.pogema.lifelong.run_lifelong_suite"
        )
    episodes = suite.episodes()
    if suite.simulator == "tokf":
        world = TokfWorld(pogema_episodes(suite, episodes, venv))
    else:
        world = PogemaProcess(pogema_python(venv))
    results: list[EpisodeResult] = []
    bar = tqdm(total=len(episodes), desc=desc, unit="episode", disable=not progress)
    with world as process:
        for batch in suite.batches(episodes):
            results.extend(run_team(policy, process, batch, seed=seed + batch[0]["num_agents"]))
            bar.update(len(batch))
    bar.close()
    return results


def suite_columns(result: EpisodeResult) -> dict:
    """The POGEMA columns of ``results.csv`` for one episode."""
    return {
        "seed": result.episode["seed"],
        **{key: result.ours[key] for key in METRICS},
        **{f"pogema_{key}": result.reported.get(key) for key in METRICS},
        # Empty under simulator tokf: POGEMA reported nothing to compare with.
        "metrics_match": metrics_match(result.ours, result.reported) if result.reported else None,
    }


def evaluate_pogema(
    policy: str,
    loaded,
    suite: dict,
    out_dir: str | Path,
    seed: int = 0,
    progress: bool = True,
    venv: str | Path | None = None,
    resume: list[str | Path] = (),
    **_: object,
) -> dict:
    """``tokf-evaluate suite=pogema_*``: run, check, and write ``results.csv``,
    ``rollouts.jsonl``, ``summary.json``, ``suite.csv`` and ``suite.md``. ``venv``: POGEMA's
    environment (default :func:`~tokf.suites.pogema.environment.default_venv`). A lifelong
    suite (``on_target: restart``) is :func:`~tokf.suites.pogema.lifelong.evaluate_lmapf`'s."""
    from tokf.rollout.evaluate import EvalCase, execution_columns, method_label, write_outputs
    from tokf.rollout.policy import ExpertPolicy

    spec = PogemaSuite.from_config(suite)
    if spec.lifelong:
        return evaluate_lmapf(policy, loaded, spec, out_dir, seed, progress, venv, resume)
    if resume:
        raise ValueError(
            f"suite {spec.name}: resume reads back lifelong episodes only (the long runs); "
            "a one-shot suite runs whole"
        )
    runner = ExpertPolicy() if loaded is None else loaded
    method = method_label(policy, runner)
    execution = getattr(runner, "execution", None)
    results = run_suite(
        runner, spec, venv, seed, progress, desc=f"{Path(policy).stem} on {spec.name}"
    )
    limit = spec.max_episode_steps
    cases = [
        EvalCase(
            case_id=f"{r.episode['map_name']}-n{r.episode['num_agents']}-s{r.episode['seed']}",
            map_name=r.episode["map_name"],
            map_file="",
            obstacles=r.obstacles,
            starts=r.starts,
            goals=r.goals,
            makespan_opt=None,
            flowtime_opt=None,
            max_steps=limit,
        )
        for r in results
    ]
    rows = comparison_rows(method, spec, results)
    mismatched = [
        c.case_id
        for c, r in zip(cases, results)
        if spec.simulator == "pogema" and not metrics_match(r.ours, r.reported)
    ]
    if mismatched:
        log.warning(
            "%d episodes where POGEMA's metrics differ from ours, e.g. %s",
            len(mismatched),
            mismatched[:3],
        )
    summary = write_outputs(
        out_dir,
        cases,
        [r.outcome for r in results],
        {
            "policy": str(policy),
            "suite": spec.name,
            "simulator": spec.simulator,
            "execution": execution and execution.to_dict(),
            "pogema": {
                str(r["num_agents"]): {k: r[k] for k in METRICS}
                for r in rows
                if r["method"] == method
            },
            "metrics_mismatched": len(mismatched),
        },
        constants=execution_columns(runner),
        extra_columns=[suite_columns(r) for r in results],
        protocol="pogema",
    )
    where = (
        f"inside POGEMA {POGEMA_VERSION}"
        if spec.simulator == "pogema"
        else f"in tokf's world on POGEMA {POGEMA_VERSION}'s episodes"
    )
    write_tables(out_dir, rows, f"{spec.name}: {method} {where}, beside the published rows")
    return summary
