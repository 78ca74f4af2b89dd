"""A POGEMA suite's declaration (``conf/suite/pogema_*.yaml``): its maps, its episodes, its
settings."""

from __future__ import annotations

import json
from collections import defaultdict
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

from tokf.suites import suite_from_config

SIMULATORS = ("pogema", "tokf")
# Lifelong episodes' tasks: POGEMA's seeded targets, the benchmark's published scenarios (each
# robot's start and target sequence, passed to POGEMA as agents_xy / targets_xy), or starts and
# targets drawn from the map's marks ('$' starts, '@' targets: see PogemaSuite).
TASKS = ("seeded", "scenario", "marks")
START_MARK, TARGET_MARK = "$", "@"


@dataclass
class PogemaSuite:
    """A POGEMA suite as declared in ``conf/suite/``: its maps, its episodes, its settings.

    ``simulator``: ``pogema`` steps the episodes inside POGEMA; ``tokf`` steps POGEMA's
    episodes by tokf's rules (:class:`tokf.suites.pogema.world.TokfWorld`; lifelong:
    :func:`tokf.rollout.lifelong.lifelong_rollout`), which are POGEMA's only under
    ``collision_system: soft`` and ``on_target`` ``nothing`` or ``restart`` (checked here).

    ``on_target: restart`` makes the suite lifelong (POGEMA's LMAPF track, judged on
    throughput). ``tasks`` says where its robots' starts and targets come from: ``seeded``,
    POGEMA's generator from ``seed``; ``scenario``, ``scenarios_file`` (the benchmark's
    ``*-lmapf-scenarios.json``: the first ``num_agents`` robots of the episode's map and seed);
    ``marks``, starts on the map's ``$`` cells and targets on its ``@`` cells only, drawn from
    ``seed`` (:func:`marked_tasks`). POGEMA 1.4.0 reads the marks the other way round and lets
    both share the ``.`` cells; the warehouse's published rows were measured on episodes of the
    ``marks`` kind (its 192 ``$`` cells are the track's largest team; ``docs/findings.md``).
    """

    name: str
    maps_file: str
    results_file: str | None = None
    num_agents: list[int] = field(default_factory=lambda: [8, 16, 24, 32, 48, 64])
    seeds: list[int] = field(default_factory=lambda: [0])
    grid_config: dict = field(default_factory=dict)
    published: list[str] = field(default_factory=list)
    max_maps: int | None = None  # the first maps only (quick runs, tests); null: all
    shard: str | None = None  # "i/n": every n-th episode from the i-th (parallel runs); null: all
    batch: int | None = None  # episodes stepped together; null: a team size's all
    simulator: str = "pogema"  # or "tokf": POGEMA's episodes in tokf's world (TokfWorld)
    episodes_file: str | None = None  # simulator tokf's cache; null: see episodes_path
    tasks: str = "seeded"  # lifelong only: seeded (POGEMA's generator), scenario or marks
    scenarios_file: str | None = None  # tasks scenario: the benchmark's *-lmapf-scenarios.json

    def __post_init__(self) -> None:
        if self.simulator not in SIMULATORS:
            raise ValueError(
                f"suite {self.name}: simulator must be one of {SIMULATORS}, got {self.simulator!r}"
            )
        # tokf's world has POGEMA's rules for these settings only (POGEMA's defaults differ).
        settings = {k: self.grid_config.get(k) for k in ("on_target", "collision_system")}
        if self.simulator == "tokf" and settings not in (
            {"on_target": "nothing", "collision_system": "soft"},
            {"on_target": "restart", "collision_system": "soft"},
        ):
            raise ValueError(
                f"suite {self.name}: simulator tokf steps POGEMA's episodes under "
                "collision_system soft and on_target nothing or restart only; this suite's "
                f"grid_config has {settings}"
            )
        if self.tasks not in TASKS:
            raise ValueError(f"suite {self.name}: tasks must be one of {TASKS}, got {self.tasks!r}")
        if self.tasks != "seeded" and not self.lifelong:
            raise ValueError(
                f"suite {self.name}: tasks {self.tasks} gives lifelong target sequences; it needs "
                f"grid_config.on_target restart, not {settings['on_target']!r}"
            )
        if self.tasks == "scenario" and not self.scenarios_file:
            raise ValueError(f"suite {self.name}: tasks scenario needs a scenarios_file")
        self.shard_index()  # a malformed shard is an error now, not after POGEMA started
        if self.batch is not None and int(self.batch) < 1:
            raise ValueError(f"suite {self.name}: batch must be a positive count, got {self.batch}")

    def shard_index(self) -> tuple[int, int]:
        """``shard`` as (i, n); (0, 1) without one."""
        if self.shard is None:
            return 0, 1
        try:
            index, count = (int(part) for part in str(self.shard).split("/"))
        except ValueError:
            index, count = -1, 0
        if not 0 <= index < count:
            raise ValueError(
                f"suite {self.name}: shard must be 'i/n' with 0 <= i < n, got {self.shard!r}"
            )
        return index, count

    @property
    def lifelong(self) -> bool:
        """POGEMA's LMAPF track: a robot on its target gets its next one at once."""
        return self.grid_config.get("on_target") == "restart"

    @property
    def max_episode_steps(self) -> int:
        return int(self.grid_config.get("max_episode_steps", 64))  # POGEMA's default

    @classmethod
    def from_config(cls, config: dict) -> PogemaSuite:
        return suite_from_config(cls, config)

    def episodes_path(self) -> Path:
        """The episodes cache: ``episodes_file``, else ``outputs/suites/<name>.episodes.jsonl``
        under the current working directory."""
        if self.episodes_file:
            return Path(self.episodes_file)
        return Path.cwd() / "outputs" / "suites" / f"{self.name}.episodes.jsonl"

    def maps(self) -> dict[str, str]:
        path = Path(self.maps_file)
        if not path.is_file():
            raise FileNotFoundError(f"suite {self.name}: maps file not found: {path}")
        maps = yaml.safe_load(path.read_text())
        if not isinstance(maps, dict) or not maps:
            raise ValueError(f"suite {self.name}: {path} is not a mapping of map names to rows")
        names = sorted(maps)[: self.max_maps] if self.max_maps else sorted(maps)
        return {name: maps[name] for name in names}

    def published_settings(self) -> dict | None:
        """The settings the published lifelong rows were measured with (``scenarios_file``'s
        ``environment``, restricted to the keys ``grid_config`` sets), or None where the suite
        does not say (MAPF suites, no scenarios file)."""
        if not (self.lifelong and self.scenarios_file and Path(self.scenarios_file).is_file()):
            return None
        environment = json.loads(Path(self.scenarios_file).read_text()).get("environment", {})
        return {k: environment[k] for k in self.grid_config if k in environment}

    def scenarios(self) -> dict[tuple[str, int], dict]:
        """``scenarios_file``'s scenarios by (map name, seed)."""
        path = Path(self.scenarios_file)
        if not path.is_file():
            raise FileNotFoundError(f"suite {self.name}: scenarios file not found: {path}")
        try:
            scenarios = json.loads(path.read_text())["scenarios"]
            return {(s["map_name"], int(s["seed"])): s for s in scenarios}
        except (json.JSONDecodeError, KeyError, TypeError) as error:
            raise ValueError(
                f"suite {self.name}: {path} is not a scenarios file ({type(error).__name__}: "
                f"{error}); expected {{'scenarios': [{{'map_name', 'seed', 'agents_xy', "
                "'targets_xy'}, ...]}"
            ) from error

    def episodes(self) -> list[dict]:
        """Every (map, team size, seed) of the suite, with its ``GridConfig`` settings; under
        ``tasks: scenario`` with the scenario's first ``num_agents`` starts and target
        sequences as ``agents_xy`` and ``targets_xy``. With a ``shard`` ``i/n``, every n-th of
        them from the i-th: each shard has every team size (a parallel run's parts take about
        equal time), and the shards of one suite are its episodes, each once."""
        scenarios = self.scenarios() if self.tasks == "scenario" else {}
        marked: dict[tuple[str, int], tuple[list, list]] = {}  # a seed's draw, for every team
        episodes = []
        for agents in self.num_agents:
            for name, rows in self.maps().items():
                for seed in self.seeds:
                    config = {**self.grid_config, "map": rows, "num_agents": int(agents)}
                    if self.tasks == "scenario":
                        config.update(self._scenario_tasks(scenarios, name, int(seed), agents))
                    elif self.tasks == "marks":
                        if (name, seed) not in marked:
                            steps = self.max_episode_steps
                            marked[name, seed] = marked_tasks(rows, int(seed), steps)
                        config.update(self._marked_tasks(marked[name, seed], name, agents))
                    episodes.append(
                        {
                            "map_name": name,
                            "num_agents": int(agents),
                            "seed": int(seed),
                            "grid_config": {**config, "seed": int(seed)},
                        }
                    )
        index, count = self.shard_index()
        return episodes[index::count]

    def batches(self, episodes: list[dict]) -> list[list[dict]]:
        """``episodes`` in the batches stepped together (one ``policy.act`` a step for all): a
        team size each, cut into ``batch`` episodes where the suite sets it (smaller batches
        hold less memory and, lifelong, write their results sooner)."""
        by_team: dict[int, list[dict]] = defaultdict(list)
        for episode in episodes:
            by_team[episode["num_agents"]].append(episode)
        if not self.batch:
            return list(by_team.values())
        return [
            team[start : start + self.batch]
            for team in by_team.values()
            for start in range(0, len(team), self.batch)
        ]

    def _scenario_tasks(
        self, scenarios: dict[tuple[str, int], dict], name: str, seed: int, agents: int
    ) -> dict:
        scenario = scenarios.get((name, seed))
        if scenario is None:
            raise ValueError(
                f"suite {self.name}: {self.scenarios_file} has no scenario for map {name} "
                f"seed {seed}"
            )
        if len(scenario["agents_xy"]) < agents:
            raise ValueError(
                f"suite {self.name}: the scenario of map {name} seed {seed} has "
                f"{len(scenario['agents_xy'])} robots, fewer than {agents}"
            )
        return {
            "agents_xy": scenario["agents_xy"][:agents],
            "targets_xy": scenario["targets_xy"][:agents],
        }

    def _marked_tasks(self, draw: tuple[list, list], name: str, agents: int) -> dict:
        starts, targets = draw
        if len(starts) < agents:
            raise ValueError(
                f"suite {self.name}: map {name} has {len(starts)} start cells "
                f"({START_MARK!r}), fewer than {agents} robots"
            )
        return {"agents_xy": starts[:agents], "targets_xy": targets[:agents]}


def marked_tasks(rows: str, seed: int, steps: int) -> tuple[list, list]:
    """Every robot the map has room for: a start on a ``$`` cell (a random order of them all)
    and a target sequence on ``@`` cells (each uniform, never the cell the robot stands on),
    long enough that its legs' Manhattan lengths add up to ``steps`` (POGEMA cycles a sequence
    that runs out), two targets at least; drawn from ``seed``. The first N robots are the same
    for every N."""
    grid = rows.split()  # as POGEMA reads a map's rows
    cells = {
        mark: [[r, c] for r, line in enumerate(grid) for c, char in enumerate(line) if char == mark]
        for mark in (START_MARK, TARGET_MARK)
    }
    if not cells[START_MARK] or len(cells[TARGET_MARK]) < 2:
        raise ValueError(
            f"tasks marks needs {START_MARK!r} start cells and at least two {TARGET_MARK!r} "
            f"target cells; the map has {len(cells[START_MARK])} and {len(cells[TARGET_MARK])}"
        )
    rng = np.random.default_rng(seed)
    order = rng.permutation(len(cells[START_MARK]))
    starts = [cells[START_MARK][i] for i in order]
    sequences = []
    for start in starts:
        sequence, here, length = [], start, 0
        while length < steps or len(sequence) < 2:  # POGEMA asks for two at least
            target = cells[TARGET_MARK][rng.integers(len(cells[TARGET_MARK]))]
            if target != here:
                length += abs(target[0] - here[0]) + abs(target[1] - here[1])
                sequence.append(target)
                here = target
        sequences.append(sequence)
    return starts, sequences
