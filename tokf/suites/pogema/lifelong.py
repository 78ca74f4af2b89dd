"""A tokf policy, with its execution, on POGEMA's lifelong (LMAPF) track, judged on throughput.

Inside POGEMA (``simulator: pogema``), every step of one team size's episodes: POGEMA's
positions and current targets go to the policy (``policy.act(positions, targets)``), the
execution's shield makes the joint move valid, the moves go to POGEMA, and POGEMA's positions
and new targets come back. Trust checks at every step of every episode, else the run stops
with the episode named:

- POGEMA moved every agent exactly as sent (a valid joint move passes its ``soft`` collision
  system unchanged);
- POGEMA changed the targets of the agents standing on theirs, and only theirs, to the next
  target of the sequence it announced at reset (so the sequences cached for
  ``simulator: tokf`` are the ones POGEMA plays).

At every episode's end the throughput recomputed from positions and targets
(:func:`~tokf.suites.pogema.metrics.lifelong_metrics`) is set beside POGEMA's
``avg_throughput``; both land in ``results.csv`` (``metrics_match``).

``simulator: tokf`` replays the same episodes (starts and target sequences as POGEMA made
them, cached by :func:`~tokf.suites.pogema.episodes.pogema_episodes`) in tokf's own world,
:func:`tokf.rollout.lifelong.lifelong_rollout`, without POGEMA's per-step round trip.
"""

from __future__ import annotations

import csv
import io
import json
import logging
import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from tqdm import tqdm

from tokf.suites.pogema.environment import POGEMA_VERSION, PogemaError, pogema_python
from tokf.suites.pogema.episodes import episode_arrays, episode_key, pogema_episodes
from tokf.suites.pogema.metrics import LIFELONG_METRICS, lifelong_metrics, lifelong_metrics_match
from tokf.suites.pogema.process import TO_POGEMA, PogemaProcess
from tokf.suites.pogema.suite import PogemaSuite
from tokf.suites.pogema.tables import comparison_rows, write_tables
from tokf.world import check_paths, shield
from tokf.world.grid import parse_rows
from tokf.world.lifelong import TaskStream

log = logging.getLogger(__name__)


@dataclass
class LifelongResult:
    """One lifelong episode: its instance, what happened, and POGEMA's own metrics."""

    episode: dict
    obstacles: np.ndarray  # H x W, the episode's own map
    paths: np.ndarray  # T+1 x N x 2: every robot's cell at every time, t = 0 first
    goals: list[np.ndarray]  # per robot, M x 3 rows (t, row, col): its target from time t on
    shielded_moves: int
    runtime_s: float
    ours: dict  # throughput and goals_reached (per robot), recomputed from paths and targets
    reported: dict  # POGEMA's metrics at the episode's end ({} under simulator tokf)

    @property
    def case_id(self) -> str:
        return case_id(self.episode)

    @property
    def targets(self) -> np.ndarray:
        """``T+1 x N x 2``: every robot's target at every time."""
        return targets_over_time(self.goals, len(self.paths))


def case_id(episode: dict) -> str:
    """An episode's name in ``results.csv`` and ``rollouts.jsonl``: map, team size, seed."""
    return f"{episode['map_name']}-n{episode['num_agents']}-s{episode['seed']}"


def targets_over_time(goals: list[np.ndarray], times: int) -> np.ndarray:
    """``times x N x 2`` from every robot's targets with the time each was given (``M x 3``
    rows ``(t, row, col)``, the first at ``t = 0``)."""
    targets = np.zeros((times, len(goals), 2), dtype=np.int64)
    for robot, given in enumerate(goals):
        for t, row, col in np.asarray(given, dtype=np.int64).reshape(-1, 3):
            targets[t:, robot] = (row, col)
    return targets


def _target_problem(
    sequences: list[list[list[int]]],
    reached: np.ndarray,
    arrived: np.ndarray,
    before: np.ndarray,
    after: np.ndarray,
) -> tuple[int, int, str] | None:
    """Where POGEMA's new targets ``after`` are not the announced ``sequences``' next ones for
    the agents that ``arrived`` (while the sequence has one: a seeded sequence is announced only
    as far as ``max_episode_steps`` can reach), or not ``before`` for the others: (episode,
    agent, what); None if nowhere. ``reached``: each agent's targets so far, the first included."""
    for case, robot in np.argwhere(~arrived & (after != before).any(-1)):
        return case, robot, "changed the target of an agent off its target"
    for case, robot in np.argwhere(arrived):
        sequence, index = sequences[case][robot], int(reached[case, robot])
        if index < len(sequence) and after[case, robot].tolist() != sequence[index]:
            return (
                case,
                robot,
                (
                    f"gave target {after[case, robot].tolist()} where its announced sequence has "
                    f"{sequence[index]}"
                ),
            )
    return None


def run_lifelong_team(
    policy, process: PogemaProcess, episodes: list[dict], seed: int = 0
) -> list[LifelongResult]:
    """Lifelong episodes of one team size inside POGEMA, stepped together: one
    ``policy.act(positions, targets)`` per step for all, every step checked (module
    docstring)."""
    from tokf.rollout.lifelong import hand_tasks

    answer = process.request({"op": "reset", "episodes": episodes})
    states = answer["episodes"]
    maps, obstacles, positions, targets = episode_arrays(states, episodes)
    sequences = [state["sequences"] for state in states]
    batch, num_agents = targets.shape[:2]
    limit = int(episodes[0]["grid_config"].get("max_episode_steps", 64))
    policy.reset(obstacles, targets)
    # The announced sequences as a task stream, advanced as POGEMA advances them (checked
    # below), for a planner that knows the tasks in advance (the benchmark's RHCR).
    tasks = TaskStream.from_sequences(sequences)
    hand_tasks(policy, tasks)
    rng = np.random.default_rng(seed)
    history = [positions]
    given = [[[(0, *goal)] for goal in case.tolist()] for case in targets]
    shielded = np.zeros((batch, num_agents), dtype=np.int64)
    reached = np.ones((batch, num_agents), dtype=np.int64)  # the first target is sequence[0]
    reported: list[dict] = [{}] * batch
    started = time.perf_counter()
    for t in range(limit):
        wanted = policy.act(positions, targets)
        step = shield(obstacles, positions, wanted, rng)
        shielded += step.shielded
        overridden = getattr(policy, "overridden", None)
        if overridden is not None:
            shielded += overridden
        answer = process.request({"op": "step", "actions": TO_POGEMA[step.actions].tolist()})
        moved = np.array(answer["positions"], dtype=np.int64)
        mismatch = (moved != step.positions).any(-1).any(-1)
        if mismatch.any():
            first = int(np.flatnonzero(mismatch)[0])
            raise PogemaError(
                f"{episodes[first]['map_name']} with {num_agents} agents, step {t}: POGEMA did "
                "not move the agents as sent (action order or collision rules differ)"
            )
        arrived = (moved == targets).all(-1)
        new_targets = np.array(answer["targets"], dtype=np.int64)
        problem = _target_problem(sequences, reached, arrived, targets, new_targets)
        if problem is not None:
            case, robot, what = problem
            raise PogemaError(
                f"{episodes[case]['map_name']} with {num_agents} agents, step {t}, agent "
                f"{robot}: POGEMA {what} (it does not play the sequences it announced)"
            )
        reached += arrived
        tasks.update(moved)
        for case, robot in np.argwhere(arrived).tolist():
            given[case][robot].append((t + 1, *new_targets[case, robot].tolist()))
        positions, targets = moved, new_targets
        history.append(positions)
        if all(answer["done"]):
            reported = [metrics or {} for metrics in answer["metrics"]]
            break
    runtime = (time.perf_counter() - started) / batch
    trajectory = np.stack(history)
    results = []
    for index, episode in enumerate(episodes):
        goals = [np.array(robot, dtype=np.int64) for robot in given[index]]
        paths = trajectory[:, index]
        results.append(
            LifelongResult(
                episode=episode,
                obstacles=maps[index],
                paths=paths,
                goals=goals,
                shielded_moves=int(shielded[index].sum()),
                runtime_s=runtime,
                ours=lifelong_metrics(paths, targets_over_time(goals, len(paths))[:-1], limit),
                reported=reported[index],
            )
        )
    return results


def replay_lifelong_team(
    policy, states: list[dict], episodes: list[dict], seed: int = 0
) -> list[LifelongResult]:
    """The same episodes in tokf's world: POGEMA's starts and target sequences (``states``,
    as :func:`~tokf.suites.pogema.episodes.pogema_episodes` keeps them) through
    :func:`tokf.rollout.lifelong.lifelong_rollout`."""
    from tokf.rollout.lifelong import lifelong_rollout

    maps, obstacles, starts, _ = episode_arrays(states, episodes)
    limit = int(episodes[0]["grid_config"].get("max_episode_steps", 64))
    tasks = TaskStream.from_sequences([state["sequences"] for state in states])
    outcomes = lifelong_rollout(policy, obstacles, starts, tasks, limit, seed=seed)
    return [
        LifelongResult(
            episode=episode,
            obstacles=maps[index],
            paths=outcome.paths,
            goals=outcome.goals,
            shielded_moves=outcome.shielded_moves,
            runtime_s=outcome.runtime_s,
            ours=lifelong_metrics(
                outcome.paths, targets_over_time(outcome.goals, len(outcome.paths))[:-1], limit
            ),
            reported={},
        )
        for index, (episode, outcome) in enumerate(zip(episodes, outcomes))
    ]


def iter_lifelong_suite(
    policy,
    suite: PogemaSuite,
    episodes: list[dict] | None = None,
    venv: str | Path | None = None,
    seed: int = 0,
) -> Iterator[list[LifelongResult]]:
    """The lifelong ``suite``'s ``episodes`` (default: all) inside POGEMA (or, ``simulator:
    tokf``, in tokf's world), a batch (:meth:`PogemaSuite.batches`) at a time: each batch's
    results as it ends. ``venv``: POGEMA's environment (default
    :func:`~tokf.suites.pogema.environment.default_venv`), created on first use."""
    if not suite.lifelong:
        raise ValueError(f"suite {suite.name}: not lifelong (grid_config.on_target restart)")
    episodes = suite.episodes() if episodes is None else episodes
    batches = suite.batches(episodes)
    if suite.simulator == "tokf":
        states = pogema_episodes(suite, episodes, venv)
        for batch in batches:
            batch_states = [states[episode_key(episode)] for episode in batch]
            yield replay_lifelong_team(
                policy, batch_states, batch, seed=seed + batch[0]["num_agents"]
            )
    else:
        with PogemaProcess(pogema_python(venv)) as process:
            for batch in batches:
                yield run_lifelong_team(policy, process, batch, seed=seed + batch[0]["num_agents"])


def run_lifelong_suite(
    policy,
    suite: PogemaSuite,
    venv: str | Path | None = None,
    seed: int = 0,
    progress: bool = True,
    desc: str = "pogema lmapf",
) -> list[LifelongResult]:
    """Every episode of the lifelong ``suite`` (:func:`iter_lifelong_suite`), with a progress
    bar."""
    episodes = suite.episodes()
    results: list[LifelongResult] = []
    bar = tqdm(total=len(episodes), desc=desc, unit="episode", disable=not progress)
    for batch in iter_lifelong_suite(policy, suite, episodes, venv, seed):
        results.extend(batch)
        bar.update(len(batch))
    bar.close()
    return results


RESULT_COLUMNS = (
    "case_id",
    "map",
    "height",
    "width",
    "num_agents",
    "seed",
    "max_steps",
    "throughput",
    "pogema_avg_throughput",
    "metrics_match",
    "goals_reached",
    "shielded_moves",
    "runtime_s",
)


def result_row(result: LifelongResult, max_steps: int) -> dict:
    """One episode's ``results.csv`` row (before the constant columns)."""
    return {
        "case_id": result.case_id,
        "map": result.episode["map_name"],
        "height": result.obstacles.shape[0],
        "width": result.obstacles.shape[1],
        "num_agents": result.episode["num_agents"],
        "seed": result.episode["seed"],
        "max_steps": max_steps,
        "throughput": result.ours["throughput"],
        "pogema_avg_throughput": result.reported.get("avg_throughput"),
        # Empty under simulator tokf: POGEMA reported nothing to compare with.
        "metrics_match": lifelong_metrics_match(result.ours, result.reported)
        if result.reported
        else None,
        "goals_reached": int(result.ours["goals_reached"].sum()),
        "shielded_moves": result.shielded_moves,
        "runtime_s": round(result.runtime_s, 6),
    }


def check_rollouts(results: list[LifelongResult]) -> None:
    """Every rollout keeps the rules; shielding guarantees it, so anything else is a bug to stop
    on."""
    for result in results:
        paths = [result.paths[:, robot] for robot in range(result.paths.shape[1])]
        problems = check_paths(result.obstacles, result.paths[0], None, paths)
        if problems:
            raise RuntimeError(f"{result.case_id}: rollout breaks the rules: {problems[:3]}")


def write_lifelong_outputs(
    out_dir: str | Path,
    results: list[LifelongResult],
    max_steps: int,
    summary: dict,
    constants: dict,
) -> dict:
    """Write ``results.csv`` (a row per episode), ``rollouts.jsonl`` (paths, every target
    given with its time, targets reached per robot, POGEMA's metrics) and ``summary.json``
    (:func:`tokf.rollout.lifelong.lifelong_summary`, ``summary`` added), each atomically."""
    from tokf.rollout.evaluate import write_evaluation_files
    from tokf.rollout.lifelong import lifelong_summary

    rows = [{**result_row(r, max_steps), **constants} for r in results]
    table = io.StringIO()
    writer = csv.DictWriter(table, fieldnames=list(rows[0]), lineterminator="\n", restval="")
    writer.writeheader()
    writer.writerows(rows)
    lines = [
        json.dumps(
            {
                "case_id": r.case_id,
                "map_rows": ["".join("@" if b else "." for b in row) for row in r.obstacles],
                "starts": r.paths[0].tolist(),
                "goals": [goals.tolist() for goals in r.goals],  # [t, row, col] rows
                "goals_reached": r.ours["goals_reached"].tolist(),
                "paths": r.paths.transpose(1, 0, 2).tolist(),
                "pogema_metrics": r.reported,
            }
        )
        for r in results
    ]
    summary = {"mode": "lifelong", "max_steps": max_steps, **lifelong_summary(rows), **summary}
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    write_evaluation_files(out_dir, table.getvalue(), lines, summary)
    return summary


def resume_sources(resume: bool | str | Sequence | None, out_dir: str | Path) -> list[Path]:
    """``tokf-evaluate``'s ``resume`` as the directories to read back: false, none; true,
    ``out_dir`` (which must hold an evaluation); ``auto``, ``out_dir`` where it holds one; a list,
    those directories (the shards of one run, ``out_dir`` among them or not)."""
    if resume is None or resume is False:
        return []
    if resume is True or resume == "auto":
        if resume == "auto" and not (Path(out_dir) / "summary.json").is_file():
            return []
        return [Path(out_dir)]
    if isinstance(resume, Sequence) and not isinstance(resume, str):  # a Hydra list too
        return [Path(directory) for directory in resume]
    raise ValueError(f"resume must be true, false, auto or a list of directories, got {resume!r}")


def pogema_obstacles(map_string: str) -> np.ndarray:
    """A POGEMA map string's obstacles as POGEMA's ``GridConfig`` reads it: ``#`` blocked, every
    other character free (``.``; ``@`` start cells, ``$`` target cells, ``!``, letters)."""
    return np.array([[char == "#" for char in row] for row in map_string.split()], dtype=bool)


# What an evaluation's episodes must share with this run to be resumed by it.
RESUMED = ("policy", "suite", "simulator", "tasks", "execution", "max_steps")


def finished_episodes(
    directory: str | Path, episodes: list[dict], identity: dict
) -> list[LifelongResult]:
    """The ``episodes`` that an earlier evaluation of the same run wrote to ``directory``, read
    back: ``identity`` (:data:`RESUMED`'s keys) must equal its ``summary.json``'s, and each
    episode's map its ``rollouts.jsonl`` map; its other episodes are left out."""
    directory = Path(directory)
    try:
        summary = json.loads((directory / "summary.json").read_text())
        rows = {row["case_id"]: row for row in csv.DictReader((directory / "results.csv").open())}
        lines = (directory / "rollouts.jsonl").read_text().splitlines()
        rollouts = {record["case_id"]: record for record in map(json.loads, filter(None, lines))}
    except FileNotFoundError as error:
        raise FileNotFoundError(f"resume: {directory} has no evaluation ({error})") from error
    except (json.JSONDecodeError, KeyError, csv.Error) as error:
        raise ValueError(f"resume: {directory}'s files are not an evaluation's: {error}") from error
    for key in RESUMED:
        # Through JSON, as the summary holds it (tuples become lists).
        ours = json.loads(json.dumps(identity[key]))
        if summary.get(key) != ours:
            raise ValueError(
                f"resume: {directory} has {key} {summary.get(key)!r}, this run {ours!r}; only "
                "episodes of the same policy, suite, simulator, tasks, execution and steps resume"
            )
    max_steps = int(identity["max_steps"])
    results = []
    for episode in episodes:
        name = case_id(episode)
        if name not in rows or name not in rollouts:
            continue
        record, row = rollouts[name], rows[name]
        obstacles = parse_rows(record["map_rows"], source=f"{directory}: {name}")
        if not np.array_equal(obstacles, pogema_obstacles(episode["grid_config"]["map"])):
            raise ValueError(f"resume: {directory}: {name}'s map is not the suite's map")
        paths = np.array(record["paths"], dtype=np.int64).transpose(1, 0, 2)
        goals = [np.array(given, dtype=np.int64).reshape(-1, 3) for given in record["goals"]]
        ours = lifelong_metrics(paths, targets_over_time(goals, len(paths))[:-1], max_steps)
        if ours["goals_reached"].tolist() != record["goals_reached"]:
            raise ValueError(f"resume: {directory}: {name}'s paths do not reach its goals_reached")
        reported = record.get("pogema_metrics")
        if reported is None:  # written before rollouts.jsonl kept POGEMA's metrics
            value = row.get("pogema_avg_throughput")
            reported = {"avg_throughput": float(value)} if value else {}
        results.append(
            LifelongResult(
                episode=episode,
                obstacles=obstacles,
                paths=paths,
                goals=goals,
                shielded_moves=int(row["shielded_moves"]),
                runtime_s=float(row["runtime_s"]),
                ours=ours,
                reported=reported,
            )
        )
    return results


def evaluate_lmapf(
    policy: str,
    loaded,
    spec: PogemaSuite,
    out_dir: str | Path,
    seed: int = 0,
    progress: bool = True,
    venv: str | Path | None = None,
    resume: list[str | Path] = (),
) -> dict:
    """``tokf-evaluate suite=pogema_lmapf_*``: run, check, and write ``results.csv``,
    ``rollouts.jsonl``, ``summary.json``, ``suite.csv`` and ``suite.md`` (mean throughput per
    team size beside the published rows), all of them again after every batch (a stopped run
    keeps its finished batches; ``summary.json``'s ``complete`` says whether every episode ran).

    ``resume``: result directories of the same run (``out_dir`` itself, shards of the suite)
    whose episodes are read back (:func:`finished_episodes`) instead of run again."""
    from tokf.rollout.evaluate import method_label

    if loaded is None:
        raise ValueError(
            f"suite {spec.name} is lifelong: policy {policy} plans one-shot instances only; "
            "give a policy that takes new goals (a shipped model, pibt, no_learning, orca)"
        )
    method = method_label(policy, loaded)
    execution = getattr(loaded, "execution", None)
    identity = {
        "policy": str(policy),
        "suite": spec.name,
        "simulator": spec.simulator,
        "tasks": spec.tasks,
        "execution": execution and execution.to_dict(),
        "max_steps": spec.max_episode_steps,
    }
    episodes = spec.episodes()
    order = {case_id(episode): index for index, episode in enumerate(episodes)}
    results: list[LifelongResult] = []
    for directory in resume:
        kept = finished_episodes(directory, episodes, identity)
        twice = {r.case_id for r in results} & {r.case_id for r in kept}
        if twice:
            raise ValueError(f"resume: {directory} repeats episodes read before: {sorted(twice)}")
        results.extend(kept)
    if resume:
        read = ", ".join(map(str, resume))
        log.info("resume: %d of %d episodes read back from %s", len(results), len(episodes), read)
    done = {r.case_id for r in results}
    missing = [episode for episode in episodes if case_id(episode) not in done]
    bar = tqdm(
        total=len(episodes),
        initial=len(results),
        desc=f"{Path(policy).stem} on {spec.name}",
        unit="episode",
        disable=not progress,
    )
    summary: dict = {}
    batches = iter_lifelong_suite(loaded, spec, missing, venv, seed) if missing else iter([[]])
    for batch in batches:
        check_rollouts(batch)
        results = sorted(results + batch, key=lambda r: order[r.case_id])
        bar.update(len(batch))
        summary = _write_lmapf(out_dir, spec, method, identity, loaded, results, len(episodes))
    bar.close()
    if summary["metrics_mismatched"]:
        log.warning(
            "%d episodes where POGEMA's avg_throughput differs from ours, e.g. %s",
            summary["metrics_mismatched"],
            summary["metrics_mismatched_cases"][:3],
        )
    return summary


def _write_lmapf(
    out_dir: str | Path,
    spec: PogemaSuite,
    method: str,
    identity: dict,
    loaded,
    results: list[LifelongResult],
    total: int,
) -> dict:
    """The evaluation's files for the ``results`` so far, of ``total`` episodes."""
    from tokf.rollout.evaluate import execution_columns

    mismatched = [
        r.case_id
        for r in results
        if spec.simulator == "pogema" and not lifelong_metrics_match(r.ours, r.reported)
    ]
    summary = write_lifelong_outputs(
        out_dir,
        results,
        spec.max_episode_steps,
        {
            **identity,
            "episodes": total,
            "complete": len(results) == total,
            "shard": spec.shard,
            "metrics_mismatched": len(mismatched),
            "metrics_mismatched_cases": mismatched[:10],
            "protocol": "pogema_lmapf",
        },
        {"protocol": "pogema_lmapf", "tasks": spec.tasks, **execution_columns(loaded)},
    )
    where = (
        f"inside POGEMA {POGEMA_VERSION}"
        if spec.simulator == "pogema"
        else f"in tokf's world on POGEMA {POGEMA_VERSION}'s episodes"
    )
    rows = comparison_rows(method, spec, results)
    published = any(row["method"] in spec.published for row in rows)
    beside = "beside the published rows" if published else "(published rows: other settings)"
    partial = "" if len(results) == total else f" (so far {len(results)} of {total} episodes)"
    title = f"{spec.name}: {method} {where}, throughput {beside}{partial}"
    write_tables(out_dir, rows, title, metrics=tuple(LIFELONG_METRICS))
    return summary
