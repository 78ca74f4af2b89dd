"""LaCAM benchmark: its cost against CBS's optimum, and its runtime up to 1,000 robots.

    python -m tokf.bench lacam [--count 20] [--time-limit 10]

Part 1: random 20x20 maps (10% obstacles) at 10..40 robots, ``--count`` instances each; on the
instances both solve, LaCAM's sum of costs over CBS's optimal one (median and max) and the two
median runtimes. Part 2: LaCAM alone at the many-robot settings of ``data=scale``, each in a
fresh process so that its peak memory is its own: runtime (most of it the BFS fields),
configurations searched, sum of costs over the lower bound, and the process's peak resident
memory above what it held before the solve (imports and the instance).
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys

import numpy as np

from tokf.expert import SolverError, solve
from tokf.world import GridMap, sample_instance

SMALL = (10, 20, 30, 40)
LARGE = ((100, 50), (500, 50), (1000, 100), (1000, 200))  # robots, map side


def measure_large(robots: int, side: int) -> dict:
    """One many-robot setting in this process (call in a fresh one: :func:`main` does)."""
    from tokf.rollout.evaluate import resident_memory_mb

    rng = np.random.default_rng(side * 10_000 + robots)
    grid = GridMap.random(side, side, 0.1, rng)
    instance = sample_instance(grid, robots, rng)
    before = resident_memory_mb(reset_peak=True)
    try:
        lacam = solve(instance, "lacam", time_limit=120)
    except SolverError as error:
        return {"error": str(error)}
    return {
        "seconds": lacam.runtime_s,
        "configurations": lacam.high_level_nodes,
        "soc_over_lower_bound": lacam.sum_of_costs / lacam.lower_bound,
        "peak_mb": resident_memory_mb(peak=True) - before,
    }


def main(argv: list[str]) -> None:
    parser = argparse.ArgumentParser(prog="python -m tokf.bench lacam", description=__doc__)
    parser.add_argument("--count", type=int, default=20)
    parser.add_argument("--time-limit", type=float, default=10.0)
    parser.add_argument("--child", nargs=2, type=int, help=argparse.SUPPRESS)  # robots side
    args = parser.parse_args(argv)
    if args.child:
        print(json.dumps(measure_large(*args.child)))
        return
    print("LaCAM vs CBS on random 20x20 maps (instances both solve)")
    print(f"{'robots':>7}{'both':>6}{'SoC ratio median':>18}{'max':>8}{'CBS s':>9}{'LaCAM s':>9}")
    for robots in SMALL:
        rng = np.random.default_rng(robots)
        ratios, cbs_times, lacam_times = [], [], []
        for _ in range(args.count):
            grid = GridMap.random(20, 20, 0.1, rng)
            instance = sample_instance(grid, robots, rng)
            try:
                optimal = solve(instance, "cbs", time_limit=args.time_limit)
                lacam = solve(instance, "lacam", time_limit=args.time_limit)
            except SolverError:
                continue
            ratios.append(lacam.sum_of_costs / max(optimal.sum_of_costs, 1))
            cbs_times.append(optimal.runtime_s)
            lacam_times.append(lacam.runtime_s)
        if not ratios:
            print(f"{robots:>7}{0:>6}")
            continue
        print(
            f"{robots:>7}{len(ratios):>6}{statistics.median(ratios):>18.3f}{max(ratios):>8.3f}"
            f"{statistics.median(cbs_times):>9.4f}{statistics.median(lacam_times):>9.4f}"
        )
    print("\nLaCAM at many robots (10% obstacles, one instance each)")
    print(
        f"{'robots':>7}{'map':>9}{'seconds':>9}{'configs':>9}{'SoC / lower bound':>19}"
        f"{'peak MB':>9}"
    )
    for robots, side in LARGE:
        command = [sys.executable, "-m", "tokf.bench", "lacam", "--child", str(robots), str(side)]
        done = subprocess.run(command, capture_output=True, text=True)
        setting = f"{robots:>7}{f'{side}x{side}':>9}"
        if done.returncode:
            reason = (done.stderr.strip().splitlines() or ["?"])[-1]
            print(f"{setting}  failed: {reason}")
            continue
        row = json.loads(done.stdout.strip().splitlines()[-1])
        if "error" in row:
            print(f"{setting}  unsolved: {row['error']}")
            continue
        print(
            f"{setting}{row['seconds']:>9.2f}{row['configurations']:>9}"
            f"{row['soc_over_lower_bound']:>19.3f}{row['peak_mb']:>9.0f}"
        )
