"""What a dataset is made of: its splits, their map and agent settings, and how it is solved."""

from __future__ import annotations

import hashlib
import json
from dataclasses import asdict, dataclass, field, fields

from tokf.world.grid import MAZE_MAX_DENSITY

SPLIT_OVERRIDES = ("height", "width", "obstacle_density", "num_agents", "cases_per_map")
OPTIONAL_OVERRIDES = ("map_kind",)  # settable for all splits or per split; has a default
MAP_KINDS = ("random", "maze")


class DatasetSpecError(ValueError):
    """A dataset configuration that is incomplete or inconsistent."""


@dataclass(frozen=True)
class SolverSettings:
    """How the expert solves each case.

    ``node_limit`` (high-level nodes) is the budget that decides whether a case is replaced: it
    is deterministic, so the same seed gives the same dataset on any machine. ``time_limit`` is
    a wall-clock safety net only; set it well above what ``node_limit`` takes.
    """

    name: str = "cbs"
    time_limit: float = 30.0
    node_limit: int | None = 20_000
    fallback: str | None = None
    weight: float = 1.1
    swap: bool = False  # LaCAM generates configurations with PIBT with swap (LaCAM2's)
    window: int = 10  # RHCR: steps each replan makes conflict-free
    horizon: int = 5  # RHCR: steps executed between replans
    # Rounds of large neighbourhood search shortening every plan that is not optimal
    # (tokf.expert.lns: LaCAM's plans in crowds, as LaCAM* and MAPF-GPT's labels); 0: none
    refine_rounds: int = 0


@dataclass(frozen=True)
class SplitSpec:
    """One split: ``num_maps`` maps, each with ``cases_per_map`` instances.

    ``map_kind`` is ``random`` (each cell blocked with probability ``obstacle_density``) or
    ``maze`` (:func:`tokf.world.grid.maze_obstacles`: corridors one cell wide, walls on
    ``obstacle_density`` of the cells), POGEMA's two map families.
    """

    name: str
    num_maps: int
    height: int
    width: int
    obstacle_density: float
    num_agents: int
    cases_per_map: int
    map_kind: str = "random"

    @property
    def num_cases(self) -> int:
        return self.num_maps * self.cases_per_map


@dataclass(frozen=True)
class ShardSpec:
    """A run of consecutive maps of one split, generated and written as one file."""

    index: int
    split: SplitSpec
    first_map: int
    num_maps: int

    @property
    def file(self) -> str:
        return f"{self.split.name}/shard-{self.index:05d}.npz"

    @property
    def num_cases(self) -> int:
        return self.num_maps * self.split.cases_per_map


@dataclass(frozen=True)
class DatasetSpec:
    """A whole dataset: named splits, sharding, the expert's settings and the seed."""

    name: str
    splits: tuple[SplitSpec, ...]
    maps_per_shard: int = 10
    max_redraws: int = 50
    seed: int = 0
    solver: SolverSettings = field(default_factory=SolverSettings)

    @classmethod
    def from_dict(cls, config: dict, seed: int = 0) -> DatasetSpec:
        """Build from a plain dict (the ``data`` node of the Hydra config)."""
        config = dict(config)
        known = {
            "name", "splits", "maps_per_shard", "max_redraws", "solver",
            *SPLIT_OVERRIDES, *OPTIONAL_OVERRIDES,
        }
        unknown = sorted(set(config) - known)
        if unknown:
            raise DatasetSpecError(f"data config: unknown keys {unknown}; known: {sorted(known)}")
        for key in ("name", "splits", *SPLIT_OVERRIDES):
            if key not in config:
                raise DatasetSpecError(f"data config: missing key '{key}'")
        defaults = {key: config[key] for key in SPLIT_OVERRIDES}
        defaults["map_kind"] = config.get("map_kind", "random")
        splits = []
        for split_name, split in dict(config["splits"]).items():
            split = dict(split or {})
            bad = sorted(set(split) - {"num_maps", *SPLIT_OVERRIDES, *OPTIONAL_OVERRIDES})
            if bad:
                raise DatasetSpecError(f"data config: split '{split_name}' has unknown keys {bad}")
            if "num_maps" not in split:
                raise DatasetSpecError(f"data config: split '{split_name}' has no num_maps")
            values = {**defaults, **split}
            splits.append(
                SplitSpec(
                    name=str(split_name),
                    num_maps=int(values["num_maps"]),
                    height=int(values["height"]),
                    width=int(values["width"]),
                    obstacle_density=float(values["obstacle_density"]),
                    num_agents=int(values["num_agents"]),
                    cases_per_map=int(values["cases_per_map"]),
                    map_kind=str(values["map_kind"]),
                )
            )
        if not splits:
            raise DatasetSpecError("data config: no splits")
        solver_config = dict(config.get("solver") or {})
        bad = sorted(set(solver_config) - {f.name for f in fields(SolverSettings)})
        if bad:
            raise DatasetSpecError(f"data config: solver has unknown keys {bad}")
        spec = cls(
            name=str(config["name"]),
            splits=tuple(splits),
            maps_per_shard=int(config.get("maps_per_shard", 10)),
            max_redraws=int(config.get("max_redraws", 50)),
            seed=int(seed),
            solver=SolverSettings(**solver_config),
        )
        spec.check()
        return spec

    def check(self) -> None:
        if self.maps_per_shard <= 0:
            raise DatasetSpecError(f"maps_per_shard must be positive, got {self.maps_per_shard}")
        for split in self.splits:
            if split.num_maps <= 0 or split.cases_per_map <= 0 or split.num_agents <= 0:
                raise DatasetSpecError(
                    f"split '{split.name}': num_maps, cases_per_map and num_agents must be positive"
                )
            if split.height <= 0 or split.width <= 0:
                raise DatasetSpecError(f"split '{split.name}': map size must be positive")
            if not 0 <= split.obstacle_density < 1:
                raise DatasetSpecError(f"split '{split.name}': obstacle_density must be in [0, 1)")
            if split.map_kind not in MAP_KINDS:
                raise DatasetSpecError(
                    f"split '{split.name}': map_kind must be one of {MAP_KINDS}, "
                    f"got {split.map_kind!r}"
                )
            if split.map_kind == "maze" and not split.obstacle_density < MAZE_MAX_DENSITY:
                raise DatasetSpecError(
                    f"split '{split.name}': a maze's obstacle_density (its walls) must be "
                    f"below {MAZE_MAX_DENSITY}"
                )
            if split.num_agents > split.height * split.width // 2:
                raise DatasetSpecError(
                    f"split '{split.name}': {split.num_agents} agents do not fit a "
                    f"{split.height}x{split.width} map"
                )
        if self.solver.name not in ("cbs", "ecbs", "lacam", "rhcr"):
            raise DatasetSpecError(
                f"solver.name must be cbs, ecbs, lacam or rhcr, got {self.solver.name!r}"
            )
        if self.solver.fallback not in (None, "ecbs", "lacam", "rhcr"):
            raise DatasetSpecError(
                "solver.fallback must be null, ecbs, lacam or rhcr, "
                f"got {self.solver.fallback!r}"
            )
        if not 1 <= self.solver.horizon <= self.solver.window:
            raise DatasetSpecError(
                "solver: RHCR needs 1 <= horizon <= window, got horizon="
                f"{self.solver.horizon}, window={self.solver.window}"
            )

        if self.solver.refine_rounds < 0:
            raise DatasetSpecError(
                f"solver.refine_rounds must be >= 0, got {self.solver.refine_rounds}"
            )

    def shards(self) -> list[ShardSpec]:
        """Every shard of the dataset, numbered globally across splits in config order."""
        shards = []
        for split in self.splits:
            for first in range(0, split.num_maps, self.maps_per_shard):
                count = min(self.maps_per_shard, split.num_maps - first)
                shards.append(ShardSpec(len(shards), split, first, count))
        return shards

    def to_dict(self) -> dict:
        config = asdict(self)
        for split in config["splits"]:  # random maps as before map_kind: same fingerprint
            if split["map_kind"] == "random":
                del split["map_kind"]
        if not config["solver"]["swap"]:  # likewise datasets made before LaCAM's swap
            del config["solver"]["swap"]
        if "rhcr" not in (config["solver"]["name"], config["solver"]["fallback"]):
            del config["solver"]["window"], config["solver"]["horizon"]  # and before RHCR
        if not config["solver"]["refine_rounds"]:  # and before the refinement
            del config["solver"]["refine_rounds"]
        return config

    def fingerprint(self) -> str:
        """sha256 of everything that decides the dataset's content."""
        canonical = json.dumps(self.to_dict(), sort_keys=True, default=str)
        return hashlib.sha256(canonical.encode()).hexdigest()
