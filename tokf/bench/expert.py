"""Expert benchmark: our CBS (or ECBS) against pymapf's CBS on seeded random 20x20 maps.

    python -m tokf.bench expert [--quick] [--sets 10:100,20:20,40:20] [--time-limit 30]
                                [--solver cbs] [--no-pymapf] [--jsonl FILE]

Each set is ``AGENTS:COUNT`` instances on ``GridMap.random(20, 20, 0.1)`` maps (seeded). For each
set it reports solved count and median / p95 / max runtime (unsolved instances count at the time
limit), then the same for pymapf's CBS, the median ratio of our time to pymapf's on instances
both solve, and whether the optimal sums of costs agree.

pymapf's costs use the same semantics (a path ends at the agent's last arrival at its goal, the
agent then stays there; ``sum_of_costs = sum(len(path) - 1)``); its paths are trimmed of trailing
goal waits before comparing anyway. pymapf's own ``max_expansions`` cap (10,000 by default) is
lifted so that only the time limit stops it, as for ours.
"""

from __future__ import annotations

import argparse
import json
import logging
import statistics
import time
from pathlib import Path

import numpy as np

from tokf.expert import SolverError, solve
from tokf.world.grid import GridMap
from tokf.world.instance import Instance, sample_instance

log = logging.getLogger(__name__)

DEFAULT_SETS = "10:100,20:20,40:20"
QUICK_SETS = "10:10,20:4,40:2"


def make_instances(
    num_agents: int, count: int, seed: int, size: int = 20, density: float = 0.1
) -> list[Instance]:
    """``count`` seeded random instances (a fresh map for each)."""
    rng = np.random.default_rng([seed, num_agents])
    out = []
    for k in range(count):
        grid = GridMap.random(size, size, density, rng)
        out.append(sample_instance(grid, num_agents, rng, name=f"r{size}-a{num_agents}-{k}"))
    return out


def run_ours(instance: Instance, solver: str, time_limit: float, weight: float) -> dict:
    started = time.perf_counter()
    try:
        sol = solve(instance, solver=solver, time_limit=time_limit, weight=weight)
    except SolverError as error:
        return {"solved": False, "time": time.perf_counter() - started, "error": str(error)}
    return {
        "solved": True,
        "time": sol.runtime_s,
        "soc": sol.sum_of_costs,
        "nodes": sol.high_level_nodes,
    }


def run_pymapf(instance: Instance, time_limit: float) -> dict:
    import pymapf

    grid = pymapf.GridMap(instance.grid.obstacles.astype(int).tolist())
    agents = [
        pymapf.Agent(f"a{i}", tuple(map(int, s)), tuple(map(int, g)))
        for i, (s, g) in enumerate(zip(instance.starts.tolist(), instance.goals.tolist()))
    ]
    problem = pymapf.MAPFProblem(grid, agents)
    solver = pymapf.get_solver("cbs", time_limit=time_limit, max_expansions=10**12)
    started = time.perf_counter()
    sol = solver.solve(problem)
    elapsed = time.perf_counter() - started
    if sol is None:
        return {"solved": False, "time": elapsed}
    soc = 0
    for name in (a.name for a in agents):
        path = list(sol.paths[name])
        while len(path) > 1 and path[-1] == path[-2]:
            path.pop()  # a trailing wait at the goal is not part of the cost
        soc += len(path) - 1
    return {"solved": True, "time": elapsed, "soc": soc, "nodes": sol.expansions}


def _summary(name: str, rows: list[dict], time_limit: float) -> str:
    times = sorted(r["time"] if r["solved"] else time_limit for r in rows)
    solved = sum(r["solved"] for r in rows)
    if not times:
        return f"{name:<10} no instances"
    p95 = float(np.percentile(times, 95))
    return (
        f"{name:<10} solved {solved:>3}/{len(rows):<3}  median {statistics.median(times):8.3f} s"
        f"  p95 {p95:8.3f} s  max {max(times):8.3f} s"
    )


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--sets", default=None, help=f"AGENTS:COUNT,... (default {DEFAULT_SETS})")
    parser.add_argument("--quick", action="store_true", help=f"small run: {QUICK_SETS}, 10 s")
    parser.add_argument("--time-limit", type=float, default=None, help="seconds (default 30)")
    parser.add_argument("--solver", default="cbs", choices=("cbs", "ecbs"))
    parser.add_argument("--weight", type=float, default=1.1, help="ECBS weight")
    parser.add_argument("--seed", type=int, default=2024)
    parser.add_argument("--no-pymapf", action="store_true", help="skip the pymapf comparison")
    parser.add_argument("--jsonl", type=Path, default=None, help="write per-instance rows here")
    parser.add_argument(
        "--pymapf-cache",
        type=Path,
        default=None,
        help="JSONL of pymapf results by instance (read if present, appended to)",
    )
    parser.add_argument("--no-ours", action="store_true", help="only run pymapf (fill the cache)")
    args = parser.parse_args(argv)
    cache: dict[str, dict] = {}
    if args.pymapf_cache and args.pymapf_cache.is_file():
        for line in args.pymapf_cache.read_text().splitlines():
            if line.strip():
                item = json.loads(line)
                if (
                    item.get("time_limit") == (args.time_limit or (10.0 if args.quick else 30.0))
                    and item.get("seed") == args.seed
                ):
                    cache[item["instance"]] = item["result"]
    if not logging.getLogger().handlers:
        logging.basicConfig(level=logging.INFO, format="%(message)s")
    sets_text = args.sets or (QUICK_SETS if args.quick else DEFAULT_SETS)
    time_limit = args.time_limit or (10.0 if args.quick else 30.0)
    sets = [tuple(int(x) for x in part.split(":")) for part in sets_text.split(",")]
    out = args.jsonl.open("w") if args.jsonl else None
    table = []
    for num_agents, count in sets:
        instances = make_instances(num_agents, count, args.seed)
        ours, theirs = [], []
        for inst in instances:
            row = (
                {"solved": False, "time": 0.0}
                if args.no_ours
                else run_ours(inst, args.solver, time_limit, args.weight)
            )
            ours.append(row)
            log.info("%s ours: %s", inst.name, row)
            if not args.no_pymapf:
                other = cache.get(inst.name)
                if other is None:
                    other = run_pymapf(inst, time_limit)
                    if args.pymapf_cache:
                        with args.pymapf_cache.open("a") as handle:
                            handle.write(
                                json.dumps(
                                    {
                                        "instance": inst.name,
                                        "seed": args.seed,
                                        "time_limit": time_limit,
                                        "result": other,
                                    }
                                )
                                + "\n"
                            )
                theirs.append(other)
                log.info("%s pymapf: %s", inst.name, other)
            if out:
                out.write(
                    json.dumps(
                        {
                            "instance": inst.name,
                            "ours": row,
                            "pymapf": theirs[-1] if theirs else None,
                        }
                    )
                    + "\n"
                )
                out.flush()
        lines = [
            f"== {num_agents} agents, {count} instances, {time_limit:g} s limit ==",
            _summary(f"{args.solver}", ours, time_limit),
        ]
        if theirs:
            lines.append(_summary("pymapf", theirs, time_limit))
            both = [(a, b) for a, b in zip(ours, theirs) if a["solved"] and b["solved"]]
            if both:
                ratio = statistics.median(a["time"] / max(b["time"], 1e-9) for a, b in both)
                lines.append(
                    f"{'':<10} both solve {len(both)}: median time ratio ours/pymapf {ratio:.3f}"
                )
                if args.solver == "cbs":
                    bad = [
                        (i, a["soc"], b["soc"])
                        for i, (a, b) in enumerate(both)
                        if a["soc"] != b["soc"]
                    ]
                    lines.append(f"{'':<10} sum-of-costs disagreements: {len(bad)} {bad[:10]}")
        table.extend(lines)
    if out:
        out.close()
    print("\n".join(table))


if __name__ == "__main__":
    main()
