"""Generate a dataset: random maps, instances and expert solutions, sharded and resumable.

Layout of ``out_dir``::

    manifest.json               config, seed, counts, every shard with its sha256, solver stats
    <split>/shard-00007.npz     the cases of a run of maps (deterministic bytes)
    <split>/shard-00007.stats.json   wall-clock runtimes of that shard (not deterministic)

Every shard depends only on (config, seed, shard index), so any number of workers, or a
cluster job per shard (``shard=K``), produce byte-identical files.
"""

from __future__ import annotations

import json
import logging
import os
import time
import zlib
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

import numpy as np
from tqdm import tqdm

from tokf.data.shards import sha256_of, write_npz
from tokf.data.spec import DatasetSpec, DatasetSpecError, ShardSpec, SplitSpec
from tokf.expert import SolverError, solve_with_fallback
from tokf.expert.lns import refine
from tokf.io import atomic_write_text
from tokf.world.grid import GridMap, shortest_path_lengths
from tokf.world.instance import sample_instance
from tokf.world.paths import pad_paths

log = logging.getLogger(__name__)

SOLVER_CODES = {"cbs": 0, "ecbs": 1, "lacam": 2, "rhcr": 3}
MANIFEST = "manifest.json"


class DatasetMismatchError(RuntimeError):
    """The output folder holds a dataset made from another config or seed."""


def map_rng(seed: int, split: SplitSpec, map_index: int) -> np.random.Generator:
    """The random stream of one map: independent of sharding and of the worker that runs it."""
    return np.random.default_rng([seed, zlib.crc32(split.name.encode()), map_index])


def _solve_case(grid: GridMap, split: SplitSpec, spec: DatasetSpec, rng: np.random.Generator):
    """Draw instances until the expert solves one; return (instance, solution, redraws)."""
    settings = spec.solver
    solvers = [settings.name] + ([settings.fallback] if settings.fallback else [])
    for redraw in range(spec.max_redraws + 1):
        instance = sample_instance(grid, split.num_agents, rng)
        try:
            solution = solve_with_fallback(
                instance,
                solvers,
                time_limit=settings.time_limit,
                node_limit=settings.node_limit,
                weight=settings.weight,
                swap=settings.swap,
                window=settings.window,
                horizon=settings.horizon,
            )
        except SolverError as error:
            log.debug("case redraw %d: %s", redraw, error)
            continue
        if settings.refine_rounds and not solution.optimal:
            # Seeded by the case itself, not the map's stream: the same cases as unrefined
            seed = zlib.crc32(instance.starts.tobytes() + instance.goals.tobytes())
            solution = refine(
                instance, solution, settings.refine_rounds, settings.time_limit, seed=seed
            )
        return instance, solution, redraw
    # A budget too small for the split's instances: a config problem, reported as one.
    raise DatasetSpecError(
        f"split '{split.name}': the expert failed on {spec.max_redraws + 1} draws in a row; "
        "raise solver.node_limit or use solver.fallback=ecbs"
    )


def generate_shard(spec: DatasetSpec, shard: ShardSpec) -> tuple[dict[str, np.ndarray], dict]:
    """Generate one shard's arrays and its (non-deterministic) runtime statistics."""
    split = shard.split
    maps, cases = [], []
    draw = GridMap.maze if split.map_kind == "maze" else GridMap.random
    for map_index in range(shard.first_map, shard.first_map + shard.num_maps):
        rng = map_rng(spec.seed, split, map_index)
        grid = draw(split.height, split.width, split.obstacle_density, rng)
        while grid.largest_component().sum() < 2 * split.num_agents:
            grid = draw(split.height, split.width, split.obstacle_density, rng)
        maps.append(grid.obstacles)
        for case_in_map in range(split.cases_per_map):
            instance, solution, redraws = _solve_case(grid, split, spec, rng)
            cases.append((len(maps) - 1, map_index, case_in_map, instance, solution, redraws))

    horizon = max(solution.makespan for *_, solution, _ in cases) + 1
    arrays = {
        "maps": np.stack(maps),
        "map_index": np.arange(shard.first_map, shard.first_map + shard.num_maps, dtype=np.int32),
        "case_map": np.array([c[0] for c in cases], dtype=np.int32),
        "case_in_map": np.array([c[2] for c in cases], dtype=np.int32),
        "starts": np.stack([c[3].starts for c in cases]).astype(np.int16),
        "goals": np.stack([c[3].goals for c in cases]).astype(np.int16),
        # T x N x 2 joint plans padded to the shard's longest; agents wait on their goals.
        "paths": np.stack([pad_paths(c[4].paths, horizon) for c in cases]).astype(np.int16),
        "costs": np.array([[len(p) - 1 for p in c[4].paths] for c in cases], dtype=np.int32),
        "sum_of_costs": np.array([c[4].sum_of_costs for c in cases], dtype=np.int32),
        "makespan": np.array([c[4].makespan for c in cases], dtype=np.int32),
        "solver": np.array([SOLVER_CODES[c[4].solver] for c in cases], dtype=np.uint8),
        "optimal": np.array([c[4].optimal for c in cases], dtype=bool),
        "suboptimality_bound": np.array(
            [c[4].suboptimality_bound for c in cases], dtype=np.float32
        ),
        "high_level_nodes": np.array([c[4].high_level_nodes for c in cases], dtype=np.int64),
        "redraws": np.array([c[5] for c in cases], dtype=np.int32),
    }
    stats = {"runtime_s": [round(float(c[4].runtime_s), 6) for c in cases]}
    return arrays, stats


def _run_shard(spec: DatasetSpec, shard: ShardSpec, out_dir: str) -> dict:
    """Worker entry point: generate, then write the shard and its statistics atomically."""
    arrays, stats = generate_shard(spec, shard)
    path = Path(out_dir) / shard.file
    path.parent.mkdir(parents=True, exist_ok=True)
    stats["redraws"] = int(arrays["redraws"].sum())
    stats["fallback"] = int((arrays["solver"] != SOLVER_CODES[spec.solver.name]).sum())
    # Statistics first: the shard's presence is what marks it done.
    atomic_write_text(path.with_suffix(".stats.json"), json.dumps(stats))
    write_npz(path, arrays)
    return {"index": shard.index, "cases": shard.num_cases}


def _check_existing(out_dir: Path, spec: DatasetSpec) -> None:
    manifest_path = out_dir / MANIFEST
    if not manifest_path.exists():
        return
    try:
        existing = json.loads(manifest_path.read_text())
    except json.JSONDecodeError as error:
        raise DatasetMismatchError(f"{manifest_path} is not valid JSON ({error})") from None
    if existing.get("fingerprint") != spec.fingerprint():
        raise DatasetMismatchError(
            f"{out_dir} holds dataset '{existing.get('name')}' (seed {existing.get('seed')}) made "
            f"from another config; nothing was changed. Choose another out_dir, or delete it "
            f"to regenerate."
        )


def cost_over_lower_bound(shard_file: Path) -> np.ndarray:
    """Per case of a shard: the expert plan's sum of costs over the sum of the robots' BFS
    distances (1: every robot on a shortest path; what the labels' quality is judged by)."""
    with np.load(shard_file) as arrays:
        maps, case_map = arrays["maps"], arrays["case_map"]
        starts, goals = arrays["starts"].astype(np.int64), arrays["goals"].astype(np.int64)
        costs = arrays["sum_of_costs"].astype(np.float64)
    bounds = np.array(
        [
            shortest_path_lengths(maps[m], s, g).sum()
            for m, s, g in zip(case_map.tolist(), starts, goals)
        ],
        dtype=np.float64,
    )
    return costs / np.maximum(bounds, 1)


def write_manifest(out_dir: Path, spec: DatasetSpec) -> dict:
    """Describe what is on disk now: every shard present, its hash, and solver statistics."""
    shards, runtimes, redraws, fallback, missing = [], [], 0, 0, []
    quality: dict[str, list[np.ndarray]] = {s.name: [] for s in spec.splits}
    splits: dict[str, dict] = {
        s.name: {
            "maps": 0,
            "cases": 0,
            "num_agents": s.num_agents,
            "height": s.height,
            "width": s.width,
            "obstacle_density": s.obstacle_density,
        }
        for s in spec.splits
    }
    for shard in spec.shards():
        path = out_dir / shard.file
        if not path.exists():
            missing.append(shard.index)
            continue
        stats_path = path.with_suffix(".stats.json")
        stats = json.loads(stats_path.read_text()) if stats_path.exists() else {}
        runtimes += stats.get("runtime_s", [])
        redraws += stats.get("redraws", 0)
        fallback += stats.get("fallback", 0)
        splits[shard.split.name]["maps"] += shard.num_maps
        splits[shard.split.name]["cases"] += shard.num_cases
        quality[shard.split.name].append(cost_over_lower_bound(path))
        shards.append(
            {
                "index": shard.index,
                "split": shard.split.name,
                "file": shard.file,
                "first_map": shard.first_map,
                "maps": shard.num_maps,
                "cases": shard.num_cases,
                "sha256": sha256_of(path),
            }
        )
    for name, ratios in quality.items():
        if ratios:  # label quality: how far the expert's plans are from the lower bound
            ratio = np.concatenate(ratios)
            splits[name]["sum_of_costs_over_lower_bound"] = {
                "mean": round(float(ratio.mean()), 4),
                **{f"p{q}": round(float(np.percentile(ratio, q)), 4) for q in (50, 90, 100)},
            }
    times = np.array(runtimes) if runtimes else np.zeros(1)
    manifest = {
        "name": spec.name,
        "seed": spec.seed,
        "fingerprint": spec.fingerprint(),
        "config": spec.to_dict(),
        "complete": not missing,
        "missing_shards": missing,
        "splits": splits,
        "shards": shards,
        "solver_stats": {
            "cases": len(runtimes),
            "replaced_after_budget": redraws,
            "solved_by_fallback": fallback,
            "runtime_s": {
                f"p{q}": round(float(np.percentile(times, q)), 6) for q in (50, 90, 95, 99, 100)
            },
        },
    }
    atomic_write_text(out_dir / MANIFEST, json.dumps(manifest, indent=2) + "\n")
    return manifest


def generate_dataset(
    spec: DatasetSpec,
    out_dir: str | Path,
    num_workers: int | None = None,
    shards: list[int] | None = None,
    progress: bool = True,
) -> dict:
    """Generate every missing shard (or only those listed in ``shards``); write the manifest.

    Finished shards are skipped, so a killed run resumes where it stopped.
    """
    all_shards = spec.shards()
    if shards is not None:
        for index in shards:
            if not 0 <= index < len(all_shards):
                raise ValueError(
                    f"shard {index} out of range: dataset '{spec.name}' has "
                    f"{len(all_shards)} shards (0..{len(all_shards) - 1})"
                )
        all_shards = [all_shards[index] for index in sorted(set(shards))]
    out_dir = Path(out_dir)
    for path in (out_dir, *out_dir.parents):
        if path.exists() and not path.is_dir():
            raise DatasetMismatchError(
                f"out_dir {out_dir}: {path} is a file, not a folder; nothing was changed"
            )
    _check_existing(out_dir, spec)
    out_dir.mkdir(parents=True, exist_ok=True)
    if not (out_dir / MANIFEST).exists():
        write_manifest(out_dir, spec)  # records the config before any shard lands
    todo = [s for s in all_shards if not (out_dir / s.file).exists()]
    done_cases = sum(s.num_cases for s in all_shards) - sum(s.num_cases for s in todo)
    workers = max(1, min(num_workers or os.cpu_count() or 1, len(todo) or 1))
    log.info(
        "dataset %s: %d shards to generate, %d already done, %d workers",
        spec.name,
        len(todo),
        len(all_shards) - len(todo),
        workers,
    )
    started = time.perf_counter()
    bar = tqdm(
        total=sum(s.num_cases for s in all_shards),
        initial=done_cases,
        unit="case",
        desc=f"generate {spec.name}",
        disable=not progress,
        dynamic_ncols=True,
    )
    try:
        if workers == 1:
            for item in todo:
                bar.update(_run_shard(spec, item, str(out_dir))["cases"])
        else:
            with ProcessPoolExecutor(max_workers=workers) as pool:
                futures = [pool.submit(_run_shard, spec, item, str(out_dir)) for item in todo]
                for future in as_completed(futures):
                    bar.update(future.result()["cases"])
    finally:
        bar.close()
        manifest = write_manifest(out_dir, spec)
    log.info(
        "dataset %s: %s in %.1f s (complete: %s)",
        spec.name,
        out_dir,
        time.perf_counter() - started,
        manifest["complete"],
    )
    return manifest
