"""Scale benchmark: the decentralized rollout at 100 to 1,000 robots, and where its time goes.

    python -m tokf.bench scale [--steps 20] [--threads 1] [--policies tokf_sage_k3_ctg pibt]

Per setting (robots on a random map with 10% obstacles) and policy, in a fresh process each
so that peak memory is the setting's own: the one-off setup of a case (``reset``: the BFS
fields of cost-to-go and PIBT), then ``--steps`` steps from random starts; the median step
split into observation (field of view), communication graph, forward pass, execution
(action selection + shield) and the world's step; agent-steps/s over the median step, and
the process's peak resident memory above what it held before the case (imports and model).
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

SETTINGS = ((100, 50), (250, 50), (500, 50), (1000, 100), (1000, 200))  # robots, map side
PARTS = ("observation", "graph", "forward", "execution", "world")


def measure(policy_name: str, num_agents: int, side: int, steps: int) -> dict:
    """One setting in this process (call in a fresh one: :func:`main` does)."""
    from tokf.rollout.evaluate import resident_memory_mb
    from tokf.rollout.policy import load_policy
    from tokf.world import GridMap, Simulator, sample_instance

    rng = np.random.default_rng(side * 10_000 + num_agents)
    grid = GridMap.random(side, side, 0.1, rng)
    instance = sample_instance(grid, num_agents, rng)
    policy = load_policy(policy_name)
    obstacles, goals = grid.obstacles[None], instance.goals[None]
    simulator = Simulator(obstacles, instance.starts[None], goals, seed=0)
    before = resident_memory_mb(reset_peak=True)
    started = time.perf_counter()
    policy.reset(obstacles, goals)
    setup = time.perf_counter() - started
    times: dict[str, list[float]] = {part: [] for part in (*PARTS, "step")}
    for _ in range(steps):
        positions = simulator.positions
        actions, act = timed_act(policy, positions, times)
        clock = time.perf_counter()
        simulator.step(actions)
        world = time.perf_counter() - clock
        times["world"].append(world)
        times["step"].append(act + world)
    medians = {part: statistics.median(values) for part, values in times.items() if values}
    return {
        "policy": policy_name,
        "robots": num_agents,
        "map": f"{side}x{side}",
        "setup_s": setup,
        "step_ms": {part: 1000 * seconds for part, seconds in medians.items()},
        "agent_steps_per_s": num_agents / medians["step"],
        "peak_mb": resident_memory_mb(peak=True) - before,
    }


def time_decision(policy, positions: np.ndarray, times: dict[str, list[float]]) -> float:
    """A learned policy's decision at ``positions`` piece by piece (observation, communication
    graph, forward pass), each piece's seconds appended to ``times``; returns their sum."""
    from tokf.world import communication_graph, field_of_view

    clock = time.perf_counter()
    observation = field_of_view(
        policy.obstacles, positions, policy.goals, policy.obs_radius, policy._cost_to_go_fields()
    )
    times["observation"].append(time.perf_counter() - clock)
    clock = time.perf_counter()
    graph = communication_graph(positions, policy.goals, policy.comm_radius)
    times["graph"].append(time.perf_counter() - clock)
    clock = time.perf_counter()
    with torch.inference_mode():
        policy.inference_model.forward_tensors(
            torch.from_numpy(observation.reshape(-1, *observation.shape[2:])),
            torch.from_numpy(graph.edge_index),
            torch.from_numpy(graph.towards),
        )
    times["forward"].append(time.perf_counter() - clock)
    return sum(times[part][-1] for part in ("observation", "graph", "forward"))


def timed_act(policy, positions: np.ndarray, times: dict[str, list[float]]) -> tuple:
    """``policy.act(positions)`` timed: a learned policy's decision piece by piece first
    (:func:`time_decision`; ``act`` computes it again), the rest of ``act`` appended to
    ``times["execution"]``; returns the actions and ``act``'s seconds."""
    from tokf.rollout.policy import LearnedPolicy

    learned = isinstance(policy, LearnedPolicy)
    decided = time_decision(policy, positions, times) if learned else 0.0
    clock = time.perf_counter()
    actions = policy.act(positions)
    act = time.perf_counter() - clock
    times["execution"].append(max(act - decided, 0.0))
    return actions, act


def main(argv: list[str]) -> None:
    parser = argparse.ArgumentParser(prog="python -m tokf.bench scale", description=__doc__)
    parser.add_argument("--steps", type=int, default=20)
    parser.add_argument("--threads", type=int, default=1, help="torch intra-op threads")
    parser.add_argument("--policies", nargs="+", default=["tokf_sage_k3_ctg", "pibt"])
    parser.add_argument("--child", nargs=3, help=argparse.SUPPRESS)  # policy robots side
    args = parser.parse_args(argv)
    torch.set_num_threads(args.threads)
    if args.child:
        name, robots, side = args.child
        print(json.dumps(measure(name, int(robots), int(side), args.steps)))
        return
    print(f"median step over {args.steps} steps, torch threads {args.threads}; ms per part")
    header = f"{'policy':<18}{'robots':>7}{'map':>9}{'setup s':>9}"
    header += "".join(f"{part:>12}" for part in PARTS)
    print(header + f"{'agent-steps/s':>15}{'vs 100':>8}{'peak MB':>9}{'MB/robot':>9}")
    for name in args.policies:
        base = None
        for robots, side in SETTINGS:
            command = [sys.executable, "-m", "tokf.bench", "scale", "--child", name]
            command += [str(robots), str(side), "--steps", str(args.steps)]
            command += ["--threads", str(args.threads)]
            output = subprocess.run(command, capture_output=True, text=True, check=True).stdout
            row = json.loads(output.strip().splitlines()[-1])
            base = base or row["agent_steps_per_s"]
            parts = "".join(f"{row['step_ms'].get(part, float('nan')):>12.1f}" for part in PARTS)
            print(
                f"{name:<18}{robots:>7}{row['map']:>9}{row['setup_s']:>9.2f}{parts}"
                f"{row['agent_steps_per_s']:>15,.0f}{row['agent_steps_per_s'] / base:>7.2f}x"
                f"{row['peak_mb']:>9.0f}{row['peak_mb'] / robots:>9.3f}"
            )
