"""Lifelong at warehouse scale: seconds per step, where they go, memory and throughput, from
1,000 to 10,000 robots.

    python -m tokf.bench lifelong_scale [--steps 16] [--threads 2]
        [--policies pibt tokf_sage_k3_ctg_mixed:pibt] [--settings warehouse:1000 random256:1000]

Settings: ``warehouse:N`` is N robots on a 140 x 500 warehouse floor
(:func:`tokf.world.grid.warehouse_obstacles`: shelves 1 x 10 with aisles one cell wide,
39,917 free cells, about the Robot Runners' ``warehouse_large``), ``random256:N`` N robots on a
256 x 256 random map (10 % obstacles); starts distinct free cells of the largest component,
goals from the seeded generator (POGEMA's rule, :class:`tokf.world.lifelong.TaskStream`). A
policy is ``name`` or ``name:execution``. Each row runs in a fresh process so that peak memory
is the row's own: the one-off setup (``reset``), then ``--steps`` steps, each split into new
goals (the store's bookkeeping), observation, communication graph, forward pass, execution
(action ranking + PIBT), the world's step, with every joint move checked against SPEC §1 by the
world's independent checker. The distance fields are searched where they are first read (each a
box around its goal and the cells read: :mod:`tokf.world.fields`), so their searches are inside
those parts; ``searches`` is their share, and the first step, which searches every robot's
field, is reported apart. The decision stays decentralized: each robot's own window and its
neighbours' messages.

Reports medians per step; throughput is goals reached per step over the run (a short run from
random starts: read it as a rate, not as the episode's score); peak memory is the process's
high-water mark above what it held before the case (imports and model), and the fields' share
(``box/map``: the cells a field holds on average, over the map's).
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import time

import numpy as np
import torch

from tokf.bench.scale import timed_act

SETTINGS = (
    "warehouse:1000",
    "warehouse:2500",
    "warehouse:5000",
    "warehouse:10000",
    "random256:1000",
)
POLICIES = ("pibt", "tokf_sage_k3_ctg_mixed:pibt")
PARTS = ("new_goals", "observation", "graph", "forward", "execution", "world")


def floor(kind: str) -> np.ndarray:
    """The map of a setting: ``warehouse`` or ``random256``."""
    from tokf.world.grid import random_obstacles, warehouse_obstacles

    if kind == "warehouse":
        return warehouse_obstacles(140, 500)
    if kind == "random256":
        return random_obstacles(256, 256, 0.1, np.random.default_rng(256))
    raise ValueError(f"unknown map {kind!r}: warehouse or random256")


def measure(policy_spec: str, setting: str, steps: int) -> dict:
    """One row in this process (call in a fresh one: :func:`main` does)."""
    from tokf.rollout.evaluate import resident_memory_mb
    from tokf.rollout.policy import LearnedPolicy, load_policy
    from tokf.world.grid import largest_component
    from tokf.world.lifelong import TaskStream
    from tokf.world.step import joint_move_conflicts, shield

    kind, robots = setting.split(":")
    num_agents = int(robots)
    obstacles = floor(kind)
    rng = np.random.default_rng(num_agents)
    cells = np.argwhere(largest_component(obstacles))
    if num_agents > len(cells):
        raise ValueError(f"{num_agents} robots on {len(cells)} free cells")
    picked = rng.choice(len(cells), 2 * num_agents, replace=False)
    starts, first_goals = cells[picked[:num_agents]][None], cells[picked[num_agents:]][None]
    tasks = TaskStream.generated(obstacles[None], first_goals, seed=0)
    name, _, execution = policy_spec.partition(":")
    policy = load_policy(name, execution or None)
    before = resident_memory_mb(reset_peak=True)
    clock = time.perf_counter()
    policy.reset(obstacles[None], tasks.goals)
    setup = time.perf_counter() - clock
    positions = starts
    learned = isinstance(policy, LearnedPolicy)
    times: dict[str, list[float]] = {part: [] for part in (*PARTS, "step", "searches")}
    reached, invalid = 0, 0
    for step in range(steps):
        fields = getattr(policy, "fields", None)
        searching = 0.0 if fields is None else fields.search_seconds
        clock = time.perf_counter()
        changed = (tasks.goals != policy.goals).any(-1)
        if changed.any():
            policy._retarget(positions, tasks.goals.copy(), changed)
        times["new_goals"].append(time.perf_counter() - clock)
        actions, _ = timed_act(policy, positions, times)
        clock = time.perf_counter()
        moved = shield(obstacles[None], positions, actions, rng).positions
        tasks_reached = tasks.update(moved)
        times["world"].append(time.perf_counter() - clock)
        searches = 0.0 if fields is None else fields.search_seconds - searching
        if learned:
            # Its decision is timed piece by piece first, where the fields are searched, and
            # computed again in act, which the execution part is act less: that second
            # decision searched nothing.
            times["execution"][-1] += searches
        times["step"].append(sum(times[part][-1] for part in PARTS if len(times[part]) > step))
        if fields is not None:  # inside the parts that read the fields first
            times["searches"].append(searches)
        invalid += len(joint_move_conflicts(obstacles, positions[0], moved[0]))
        reached += int(tasks_reached.sum())
        positions = moved
    medians = {part: statistics.median(values) for part, values in times.items() if values}
    fields = getattr(policy, "fields", None)
    return {
        "policy": policy_spec,
        "setting": setting,
        "robots": num_agents,
        "setup_s": setup,
        "step_ms": {part: 1000 * seconds for part, seconds in medians.items()},
        "throughput": reached / steps,
        "invalid_moves": invalid,
        "peak_mb": resident_memory_mb(peak=True) - before,
        "fields_mb": 0.0 if fields is None else fields.nbytes / 2**20,
        "field_cells": 0 if fields is None else fields.cells_held,
        "fields_held": 0 if fields is None else fields.fields_held,
        "first_step_s": times["step"][0],
        "map_cells": int(obstacles.size),
        "fields_searched": 0 if fields is None else fields.searched,
    }


def main(argv: list[str]) -> None:
    parser = argparse.ArgumentParser(
        prog="python -m tokf.bench lifelong_scale", description=__doc__
    )
    parser.add_argument("--steps", type=int, default=16)
    parser.add_argument("--threads", type=int, default=2, help="torch intra-op threads")
    parser.add_argument("--policies", nargs="+", default=list(POLICIES))
    parser.add_argument("--settings", nargs="+", default=list(SETTINGS))
    parser.add_argument("--child", nargs=2, help=argparse.SUPPRESS)  # policy setting
    args = parser.parse_args(argv)
    torch.set_num_threads(args.threads)
    if args.child:
        print(json.dumps(measure(*args.child, args.steps)))
        return
    print(f"median step of {args.steps} lifelong steps, {args.threads} torch threads; ms per part")
    header = f"{'policy':<30}{'setting':>17}{'setup s':>9}"
    header += "".join(f"{part:>12}" for part in (*PARTS, "step", "searches"))
    header += f"{'1st step s':>11}{'goals/step':>11}{'invalid':>8}{'peak MB':>9}{'fields MB':>10}"
    print(header + f"{'box/map':>8}")
    for spec in args.policies:
        for setting in args.settings:
            command = [sys.executable, "-m", "tokf.bench", "lifelong_scale", "--child", spec]
            command += [setting, "--steps", str(args.steps), "--threads", str(args.threads)]
            done = subprocess.run(command, capture_output=True, text=True)
            if done.returncode:
                print(f"{spec:<30}{setting:>17}  failed: {done.stderr.strip().splitlines()[-1]}")
                continue
            row = json.loads(done.stdout.strip().splitlines()[-1])
            parts = "".join(
                f"{row['step_ms'].get(part, float('nan')):>12.1f}"
                for part in (*PARTS, "step", "searches")
            )
            held = row["field_cells"] / max(row["fields_held"], 1) / row["map_cells"]
            print(
                f"{spec:<30}{setting:>17}{row['setup_s']:>9.2f}{parts}{row['first_step_s']:>11.2f}"
                f"{row['throughput']:>11.1f}{row['invalid_moves']:>8}{row['peak_mb']:>9.0f}"
                f"{row['fields_mb']:>10.0f}{held:>8.3f}",
                flush=True,
            )
