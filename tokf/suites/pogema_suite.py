"""The POGEMA suites: a tokf policy, with its execution, on POGEMA's public episodes, inside
POGEMA 1.4.0.

POGEMA pins numpy < 2 and pydantic 1, so it runs in a virtual environment of its own
(default ``outputs/venv-pogema``, created on first use, or by ``python -m tokf.suites.pogema
setup``) as a subprocess, :mod:`tokf.suites.pogema_env`, which creates and steps the
environments. This side decides the moves: every step, the positions of all agents of all
episodes of one team size come back, the policy acts on the whole batch in one forward pass,
its execution's shield makes the joint move valid, and the moves go to POGEMA in POGEMA's
action order (0 wait, 1 up, 2 down, 3 left, 4 right; tokf's is 0 up, 1 left, 2 down, 3 right,
4 idle).

Trust checks, at every step of every episode: POGEMA must move every agent exactly as sent
(a valid joint move passes its ``soft`` collision system unchanged), else the run stops with
the episode named. At every episode's end, CSR, ISR and SoC are recomputed from the agents'
positions (:func:`pogema_metrics`) beside the ones POGEMA reports; both land in
``results.csv`` (``metrics_match`` says whether they agree).

POGEMA's conventions, and how ours map to them:
- An episode ends when every agent stands on its target at one step (``on_target='nothing'``:
  agents stay and may leave again) or after ``max_episode_steps``. CSR = all agents on target
  at the end (our strict success); ISR = the fraction on target at the end.
- SoC: each agent costs the step from which it stays on its target, counted from 1 (an agent
  that starts on its target and stays costs 1, where SPEC's flowtime counts 0); an agent off
  its target at the end costs the episode's length, unless it left the target at the very
  last step (then it keeps the cost of its last arrival: POGEMA's bookkeeping, which
  :func:`pogema_metrics` reproduces). Our ``flowtime`` column keeps SPEC's definition
  (``max_episode_steps`` for an agent off its goal at the end).
- Agents are read from POGEMA's positions, never from its agents channel (POGEMA PR #51).

``simulator: tokf`` runs the same episodes in tokf's own world instead (:class:`TokfWorld`):
POGEMA only makes them (a reset per episode: obstacles, starts, targets, cached in
``episodes_file``), tokf's joint-move rules step them. A valid joint move is one both worlds
move alike, so a policy's episodes, CSR and SoC come out as inside POGEMA (tested episode by
episode) without POGEMA's per-step round trip: for choosing settings on a suite's episodes
(e.g. ``suite.seeds=[1]``, held out from the seed-0 test episodes). Published comparisons
stay ``simulator: pogema``.
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
import logging
import shutil
import subprocess
import sys
import time
from collections import defaultdict
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml
from tqdm import tqdm

from tokf.rollout.rollout import CaseOutcome, case_outcome, compact_batch
from tokf.suites import suite_from_config
from tokf.world import IDLE, shield
from tokf.world.grid import atomic_write_text, parse_rows

log = logging.getLogger(__name__)

REPO = Path(__file__).resolve().parents[2]
DEFAULT_VENV = REPO / "outputs" / "venv-pogema"
POGEMA_VERSION = "1.4.0"
SERVER = Path(__file__).with_name("pogema_env.py")
# tokf's action a is POGEMA's TO_POGEMA[a]: up 1, left 3, down 2, right 4, idle 0.
TO_POGEMA = np.array([1, 3, 2, 4, 0], dtype=np.int64)
FROM_POGEMA = np.argsort(TO_POGEMA)  # POGEMA's action a is tokf's FROM_POGEMA[a]
POGEMA_MOVES = np.array([[0, 0], [-1, 0], [1, 0], [0, -1], [0, 1]])  # GridConfig.MOVES
METRICS = ("CSR", "ISR", "SoC")
SIMULATORS = ("pogema", "tokf")


class PogemaError(RuntimeError):
    """POGEMA is missing, failed, or disagrees with the moves it was sent."""


def setup_pogema(venv: str | Path = DEFAULT_VENV, version: str = POGEMA_VERSION) -> Path:
    """Create ``venv`` (``python3 -m venv``) with ``pogema==version``; its interpreter."""
    venv = Path(venv)
    python = venv / "bin" / "python"
    if not python.exists():
        base = shutil.which("python3") or sys.executable  # a base interpreter, not tokf's venv
        log.info("creating POGEMA's environment %s with %s -m venv", venv, base)
        subprocess.run([base, "-m", "venv", str(venv)], check=True)
    log.info("installing pogema==%s into %s", version, venv)
    subprocess.run(
        [str(python), "-m", "pip", "install", "--quiet", f"pogema=={version}"], check=True
    )
    return python


def pogema_python(venv: str | Path = DEFAULT_VENV, create: bool = True) -> Path:
    """The interpreter of POGEMA's environment, created on first use when ``create``."""
    python = Path(venv) / "bin" / "python"
    probe = [str(python), "-c", f"import pogema; assert pogema.__version__ == '{POGEMA_VERSION}'"]
    if python.exists() and subprocess.run(probe, capture_output=True).returncode == 0:
        return python
    if not create:
        raise PogemaError(
            f"no pogema=={POGEMA_VERSION} at {python}: create it with "
            f"`python -m tokf.suites.pogema_suite setup --venv {venv}`"
        )
    return setup_pogema(venv)


class PogemaProcess:
    """:mod:`tokf.suites.pogema_env` running in POGEMA's interpreter; one request at a time."""

    def __init__(self, python: str | Path) -> None:
        self.process = subprocess.Popen(
            [str(python), "-I", str(SERVER)],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
            bufsize=1,
        )

    def request(self, message: dict) -> dict:
        self.process.stdin.write(json.dumps(message) + "\n")
        self.process.stdin.flush()
        line = self.process.stdout.readline()
        if not line:
            raise PogemaError(f"POGEMA's process ended (exit status {self.process.poll()})")
        answer = json.loads(line)
        if "error" in answer:
            raise PogemaError(f"POGEMA: {answer['error']}")
        return answer

    def close(self) -> None:
        if self.process.poll() is None:
            self.process.stdin.write(json.dumps({"op": "close"}) + "\n")
            self.process.stdin.close()
            self.process.wait(timeout=30)

    def __enter__(self) -> PogemaProcess:
        return self

    def __exit__(self, *_) -> None:
        self.close()


@dataclass
class PogemaSuite:
    """A POGEMA suite as declared in ``conf/suite/``: its maps, its episodes, its settings."""

    name: str
    maps_file: str
    results_file: str | None = None
    num_agents: list[int] = field(default_factory=lambda: [8, 16, 24, 32, 48, 64])
    seeds: list[int] = field(default_factory=lambda: [0])
    grid_config: dict = field(default_factory=dict)
    published: list[str] = field(default_factory=list)
    max_maps: int | None = None  # the first maps only (quick runs, tests); null: all
    simulator: str = "pogema"  # or "tokf": POGEMA's episodes in tokf's world (TokfWorld)
    episodes_file: str | None = None  # simulator tokf's cache; null: outputs/suites/<name>...

    def __post_init__(self) -> None:
        if self.simulator not in SIMULATORS:
            raise ValueError(
                f"suite {self.name}: simulator must be one of {SIMULATORS}, got {self.simulator!r}"
            )
        # tokf's world has POGEMA's rules for these settings only (POGEMA's defaults differ).
        rules = {"on_target": "nothing", "collision_system": "soft"}
        changed = {k: self.grid_config.get(k) for k, v in rules.items()}
        if self.simulator == "tokf" and changed != rules:
            raise ValueError(
                f"suite {self.name}: simulator tokf steps POGEMA's episodes under {rules} "
                f"only; this suite's grid_config has {changed}"
            )

    @classmethod
    def from_config(cls, config: dict) -> PogemaSuite:
        return suite_from_config(cls, config)

    def episodes_path(self) -> Path:
        default = REPO / "outputs" / "suites" / f"{self.name}.episodes.jsonl"
        return Path(self.episodes_file) if self.episodes_file else default

    def maps(self) -> dict[str, str]:
        path = Path(self.maps_file)
        if not path.is_file():
            raise FileNotFoundError(f"suite {self.name}: maps file not found: {path}")
        maps = yaml.safe_load(path.read_text())
        if not isinstance(maps, dict) or not maps:
            raise ValueError(f"suite {self.name}: {path} is not a mapping of map names to rows")
        names = sorted(maps)[: self.max_maps] if self.max_maps else sorted(maps)
        return {name: maps[name] for name in names}

    def episodes(self) -> list[dict]:
        """Every (map, team size, seed) of the suite, with its ``GridConfig`` settings."""
        return [
            {
                "map_name": name,
                "num_agents": int(agents),
                "seed": int(seed),
                "grid_config": {
                    **self.grid_config,
                    "map": rows,
                    "num_agents": int(agents),
                    "seed": int(seed),
                },
            }
            for agents in self.num_agents
            for name, rows in self.maps().items()
            for seed in self.seeds
        ]


def pogema_metrics(trajectory: np.ndarray, goals: np.ndarray) -> dict:
    """CSR, ISR, SoC, makespan and episode length of one episode, as POGEMA defines them,
    from the agents' positions (``T+1 x N x 2``, ``T`` the episode's length).

    SoC follows POGEMA's ``SumOfCostsAndMakespanMetric`` step by step: an agent's cost is the
    step (from 1) that began its last stay on its target; leaving the target clears it, except
    at the last step, where an agent without a cost gets the episode's length and one that
    just left keeps its last arrival.
    """
    length = len(trajectory) - 1
    on_goal = (trajectory == goals[None]).all(-1)  # T+1 x N
    solved_at = np.full(on_goal.shape[1], -1, dtype=np.int64)
    for step in range(length):
        on, finished = on_goal[step + 1], step == length - 1
        solved_at = np.where((solved_at < 0) & (on | finished), step, solved_at)
        if not finished:
            solved_at = np.where(on, solved_at, -1)
    cost = solved_at + 1
    return {
        "CSR": float(on_goal[-1].all()),
        "ISR": float(on_goal[-1].mean()),
        "SoC": int(cost.sum()),
        "makespan": int(cost.max(initial=0)),
        "ep_length": length,
    }


def episode_key(episode: dict) -> str:
    """An episode's name in an episodes file: map, team size, seed and a digest of its whole
    ``GridConfig`` (map rows and settings), so that a changed map or setting is a new episode."""
    config = json.dumps(episode["grid_config"], sort_keys=True)
    digest = hashlib.sha256(config.encode()).hexdigest()[:16]
    return f"{episode['map_name']}-n{episode['num_agents']}-s{episode['seed']}-{digest}"


def _read_episodes_file(path: Path) -> dict[str, dict]:
    states: dict[str, dict] = {}
    if not path.is_file():
        return states
    for number, line in enumerate(path.read_text().splitlines(), start=1):
        try:
            record = json.loads(line)
            states[record["key"]] = {k: record[k] for k in ("obstacles", "positions", "targets")}
        except (json.JSONDecodeError, KeyError, TypeError) as error:
            raise ValueError(
                f"{path}:{number}: not an episode record ({type(error).__name__}: {error}); "
                "delete the file to have POGEMA make the episodes again"
            ) from error
    return states


def pogema_episodes(
    suite: PogemaSuite, episodes: list[dict], venv: str | Path = DEFAULT_VENV
) -> dict[str, dict]:
    """POGEMA's reset state (obstacles, positions, targets) of every episode, by
    :func:`episode_key`: read from ``suite.episodes_path()``; the ones missing there are made by
    POGEMA (a reset each, no step) and added to the file, which is rewritten whole and
    atomically, so an interrupted run never loses the episodes it had."""
    path = suite.episodes_path()
    states = _read_episodes_file(path)
    missing = [episode for episode in episodes if episode_key(episode) not in states]
    if missing:
        log.info(
            "%d of %d episodes not in %s: POGEMA makes them", len(missing), len(episodes), path
        )
        with PogemaProcess(pogema_python(venv)) as process:
            answer = process.request({"op": "reset", "episodes": missing})
        for episode, state in zip(missing, answer["episodes"]):
            states[episode_key(episode)] = state
        lines = [json.dumps({"key": key, **state}) for key, state in sorted(states.items())]
        path.parent.mkdir(parents=True, exist_ok=True)
        atomic_write_text(path, "\n".join(lines) + "\n")
    return {episode_key(episode): states[episode_key(episode)] for episode in episodes}


def _padded_obstacles(maps: list[np.ndarray]) -> np.ndarray:
    # Pad every map to one shape with obstacles: cells off a map read as obstacles anyway, so
    # observations, distances and graphs are unchanged, and a whole team size is one batch.
    height = max(m.shape[0] for m in maps)
    width = max(m.shape[1] for m in maps)
    obstacles = np.ones((len(maps), height, width), dtype=bool)
    for index, grid in enumerate(maps):
        obstacles[index, : grid.shape[0], : grid.shape[1]] = grid
    return obstacles


class TokfWorld:
    """POGEMA's episodes stepped by tokf's joint-move rules (SPEC §1, :func:`tokf.world.shield`),
    answering :class:`PogemaProcess`'s requests: an episode ends when every agent stands on
    its target at one step or after ``max_episode_steps``, as inside POGEMA with
    ``on_target='nothing'``; actions come in POGEMA's order. It reports no metrics of its own
    (``pogema_metrics`` computes them from the positions, as for POGEMA)."""

    def __init__(self, states: dict[str, dict]) -> None:
        self.states = states

    def request(self, message: dict) -> dict:
        if message["op"] == "reset":
            episodes = message["episodes"]
            states = [self.states[episode_key(episode)] for episode in episodes]
            maps = [
                parse_rows(s["obstacles"], source=e["map_name"]) for s, e in zip(states, episodes)
            ]
            self.obstacles = _padded_obstacles(maps)
            self.positions = np.array([s["positions"] for s in states], dtype=np.int64)
            self.targets = np.array([s["targets"] for s in states], dtype=np.int64)
            self.limit = int(episodes[0]["grid_config"].get("max_episode_steps", 64))
            self.steps = 0
            self.done = np.zeros(len(states), dtype=bool)
            self.rng = np.random.default_rng(0)  # ties of an invalid joint move only
            return {"episodes": states}
        if message["op"] == "step":
            actions = FROM_POGEMA[np.asarray(message["actions"], dtype=np.int64)]
            moved = shield(self.obstacles, self.positions, actions, self.rng).positions
            self.positions = np.where(self.done[:, None, None], self.positions, moved)
            self.steps += 1
            on_target = (self.positions == self.targets).all(-1).all(-1)
            self.done |= on_target | (self.steps >= self.limit)
            return {
                "positions": self.positions.tolist(),
                "done": self.done.tolist(),
                "metrics": [None] * len(self.done),
            }
        raise PogemaError(f"tokf's world: unknown op {message['op']!r}")

    def close(self) -> None:
        pass

    def __enter__(self) -> TokfWorld:
        return self

    def __exit__(self, *_) -> None:
        self.close()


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
    states = answer["episodes"]
    maps = [parse_rows(s["obstacles"], source=e["map_name"]) for s, e in zip(states, episodes)]
    obstacles = _padded_obstacles(maps)
    positions = np.array([s["positions"] for s in states], dtype=np.int64)
    goals = np.array([s["targets"] for s in states], dtype=np.int64)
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
    venv: str | Path = DEFAULT_VENV,
    seed: int = 0,
    progress: bool = True,
    desc: str = "pogema",
) -> list[EpisodeResult]:
    """Every episode of ``suite`` inside POGEMA (or, ``simulator: tokf``, in tokf's world), one
    team size (one batch) at a time."""
    episodes = suite.episodes()
    by_team: dict[int, list[dict]] = defaultdict(list)
    for episode in episodes:
        by_team[episode["num_agents"]].append(episode)
    if suite.simulator == "tokf":
        world = TokfWorld(pogema_episodes(suite, episodes, venv))
    else:
        world = PogemaProcess(pogema_python(venv))
    results: list[EpisodeResult] = []
    bar = tqdm(total=len(episodes), desc=desc, unit="episode", disable=not progress)
    with world as process:
        for agents, team in by_team.items():
            team_results = run_team(policy, process, team, seed=seed + agents)
            results.extend(team_results)
            bar.update(len(team))
    bar.close()
    return results


def metrics_match(ours: dict, reported: dict) -> bool:
    """Our recomputation equals POGEMA's report on CSR, ISR and SoC."""
    return all(
        key in reported and abs(float(ours[key]) - float(reported[key])) < 1e-9 for key in METRICS
    )


def suite_columns(result: EpisodeResult) -> dict:
    """The POGEMA columns of ``results.csv`` for one episode."""
    return {
        "seed": result.episode["seed"],
        **{key: result.ours[key] for key in METRICS},
        **{f"pogema_{key}": result.reported.get(key) for key in METRICS},
        # Empty under simulator tokf: POGEMA reported nothing to compare with.
        "metrics_match": metrics_match(result.ours, result.reported) if result.reported else None,
    }


def published_rows(suite: PogemaSuite, results: list[EpisodeResult]) -> list[dict]:
    """Per algorithm of ``suite.published`` and team size: mean CSR/ISR/SoC over the same
    episodes (map, team size, seed) that were run."""
    if not suite.results_file or not suite.published:
        return []
    path = Path(suite.results_file)
    if not path.is_file():
        raise FileNotFoundError(f"suite {suite.name}: results file not found: {path}")
    run = {(r.episode["map_name"], r.episode["num_agents"], r.episode["seed"]) for r in results}
    values: dict[tuple[str, int], list[dict]] = defaultdict(list)
    with path.open() as handle:
        for row in csv.DictReader(handle):
            key = (row["map_name"], int(row["num_agents"]), int(row.get("seed") or 0))
            if row["algorithm"] in suite.published and key in run:
                values[(row["algorithm"], key[1])].append(row)
    rows = []
    for algorithm in suite.published:
        for agents in sorted({r.episode["num_agents"] for r in results}):
            members = values.get((algorithm, agents), [])
            if members:
                rows.append(
                    {
                        "method": algorithm,
                        "num_agents": agents,
                        "episodes": len(members),
                        **{k: float(np.mean([float(m[k]) for m in members])) for k in METRICS},
                    }
                )
    return rows


def comparison_rows(method: str, suite: PogemaSuite, results: list[EpisodeResult]) -> list[dict]:
    """Our rows (mean CSR/ISR/SoC per team size) followed by the published ones."""
    ours = []
    for agents in sorted({r.episode["num_agents"] for r in results}):
        members = [r for r in results if r.episode["num_agents"] == agents]
        ours.append(
            {
                "method": method,
                "num_agents": agents,
                "episodes": len(members),
                **{k: float(np.mean([r.ours[k] for r in members])) for k in METRICS},
            }
        )
    return ours + published_rows(suite, results)


def comparison_markdown(rows: list[dict], title: str) -> str:
    """One table per metric: a row per method, a column per team size."""
    teams = sorted({r["num_agents"] for r in rows})
    methods = list(dict.fromkeys(r["method"] for r in rows))
    table = {(r["method"], r["num_agents"]): r for r in rows}
    lines = [f"# {title}", ""]
    for metric in METRICS:
        lines += [f"## {metric}", "", "| method | " + " | ".join(map(str, teams)) + " |"]
        lines.append("| --- |" + " --- |" * len(teams))
        for method in methods:
            cells = [
                (
                    f"{table[(method, n)][metric]:.3f}"
                    if metric != "SoC"
                    else f"{table[(method, n)][metric]:.0f}"
                )
                if (method, n) in table
                else ""
                for n in teams
            ]
            lines.append(f"| {method} | " + " | ".join(cells) + " |")
        lines.append("")
    return "\n".join(lines)


def evaluate_pogema(
    policy: str,
    loaded,
    suite: dict,
    out_dir: str | Path,
    seed: int = 0,
    progress: bool = True,
    venv: str | Path = DEFAULT_VENV,
    **_: object,
) -> dict:
    """``tokf-evaluate suite=pogema_*``: run, check, and write ``results.csv``,
    ``rollouts.jsonl``, ``summary.json``, ``suite.csv`` and ``suite.md``."""
    from tokf.rollout.evaluate import EvalCase, execution_columns, method_label, write_outputs
    from tokf.rollout.policy import ExpertPolicy

    spec = PogemaSuite.from_config(suite)
    runner = ExpertPolicy() if loaded is None else loaded
    method = method_label(policy, runner)
    execution = getattr(runner, "execution", None)
    results = run_suite(
        runner, spec, venv, seed, progress, desc=f"{Path(policy).stem} on {spec.name}"
    )
    limit = int(spec.grid_config.get("max_episode_steps", 64))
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
    out_dir = Path(out_dir)
    table = io.StringIO()
    writer = csv.DictWriter(table, fieldnames=["method", "num_agents", "episodes", *METRICS])
    writer.writeheader()
    writer.writerows(rows)
    atomic_write_text(out_dir / "suite.csv", table.getvalue())
    where = (
        f"inside POGEMA {POGEMA_VERSION}"
        if spec.simulator == "pogema"
        else f"in tokf's world on POGEMA {POGEMA_VERSION}'s episodes"
    )
    title = f"{spec.name}: {method} {where}, beside the published rows"
    atomic_write_text(out_dir / "suite.md", comparison_markdown(rows, title))
    return summary


def main(argv: list[str] | None = None) -> None:
    """``python -m tokf.suites.pogema_suite setup [--venv DIR]``: create POGEMA's environment."""
    import argparse

    parser = argparse.ArgumentParser(
        prog="python -m tokf.suites.pogema_suite", description=main.__doc__
    )
    parser.add_argument("command", choices=["setup"])
    parser.add_argument("--venv", type=Path, default=DEFAULT_VENV)
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    python = pogema_python(args.venv)
    log.info("POGEMA %s ready: %s", POGEMA_VERSION, python)


if __name__ == "__main__":
    main()
