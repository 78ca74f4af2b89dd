"""The League of Robot Runners' floors: seconds per step and memory, by instance and planner.

    python -m tokf.bench lorr [--steps 50] [--threads 1] [--instances I-03 I-10 I-06]
        [--policies pibt:pibt_distance tokf_sage_k3_ctg_mixed:pibt_distance]
        [--action-models turning four_connected] [--root ../shared/lorr/2023-main-round]

Each row runs one instance's first ``--steps`` steps (:func:`tokf.suites.lorr.run_problem`, the
suite's own loop, no time limit so that every decision is timed as it is) in a fresh process,
so that peak memory is the row's own: the one-off setup (``reset`` and the distance fields of
the first steps, the competition's preprocessing), then the step's median, p99 and max, how many
steps a 1-second limit would have had wait, errands per step (a short run from the instance's
starts: a rate, not the instance's score) and the process's peak resident memory (imports and
model included). One core by default, as the competition's limit is read here. A policy is
``name`` or ``name:execution``.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time

import numpy as np

INSTANCES = ("I-03", "I-10", "I-06")
POLICIES = ("pibt:pibt_distance", "tokf_sage_k3_ctg_mixed:pibt_distance")
ACTION_MODELS = ("turning", "four_connected")


def measure(policy_spec: str, instance: str, action_model: str, steps: int, root: str) -> dict:
    """One row in this process (call in a fresh one: :func:`main` does)."""
    from tokf.rollout.evaluate import resident_memory_mb
    from tokf.rollout.policy import load_policy
    from tokf.suites.lorr import LorrSuite, run_problem
    from tokf.world.lorr import read_problem

    spec = LorrSuite(name="bench", root=root, instances=[instance])
    problem = read_problem(spec.problem_files()[0])
    name, _, execution = policy_spec.partition(":")
    policy = load_policy(name, execution or None)
    clock = time.perf_counter()
    run = run_problem(policy, problem, steps, action_model, step_time_limit=None)
    seconds = run.step_seconds
    return {
        "policy": policy_spec,
        "instance": instance,
        "action_model": action_model,
        "robots": problem.team_size,
        "setup_s": run.setup_seconds,
        "median_s": float(np.median(seconds)),
        "p99_s": float(np.percentile(seconds, 99)),
        "max_s": float(seconds.max()),
        "over_1s": int((seconds > 1.0).sum()),
        "errands_per_step": run.errands / steps,
        "invalid_steps": run.invalid_steps,
        "peak_mb": resident_memory_mb(peak=True),
        "wall_s": time.perf_counter() - clock,
    }


def main(argv: list[str]) -> None:
    parser = argparse.ArgumentParser(prog="python -m tokf.bench lorr", description=__doc__)
    parser.add_argument("--steps", type=int, default=50)
    parser.add_argument("--threads", type=int, default=1, help="torch intra-op threads")
    parser.add_argument("--instances", nargs="+", default=list(INSTANCES))
    parser.add_argument("--policies", nargs="+", default=list(POLICIES))
    parser.add_argument("--action-models", nargs="+", default=list(ACTION_MODELS))
    parser.add_argument("--root", default="../shared/lorr/2023-main-round")
    parser.add_argument("--child", nargs=3, help=argparse.SUPPRESS)  # policy instance model
    args = parser.parse_args(argv)
    import torch

    torch.set_num_threads(args.threads)
    if args.child:
        print(json.dumps(measure(*args.child, args.steps, args.root)))
        return
    print(f"first {args.steps} steps of each instance, {args.threads} torch thread(s)")
    print(
        f"{'policy':<40}{'instance':>9}{'model':>15}{'robots':>8}{'setup s':>9}{'median s':>9}"
        f"{'p99 s':>8}{'max s':>8}{'>1 s':>6}{'errands/step':>13}{'invalid':>8}{'peak MB':>9}"
    )
    for spec in args.policies:
        for instance in args.instances:
            for model in args.action_models:
                command = [sys.executable, "-m", "tokf.bench", "lorr", "--child", spec, instance]
                command += [model, "--steps", str(args.steps), "--threads", str(args.threads)]
                command += ["--root", args.root]
                done = subprocess.run(command, capture_output=True, text=True)
                if done.returncode:
                    reason = (done.stderr.strip().splitlines() or ["?"])[-1]
                    print(f"{spec:<40}{instance:>9}{model:>15}  failed: {reason}")
                    continue
                row = json.loads(done.stdout.strip().splitlines()[-1])
                print(
                    f"{spec:<40}{instance:>9}{model:>15}{row['robots']:>8}{row['setup_s']:>9.1f}"
                    f"{row['median_s']:>9.3f}{row['p99_s']:>8.3f}{row['max_s']:>8.3f}"
                    f"{row['over_1s']:>6}{row['errands_per_step']:>13.2f}{row['invalid_steps']:>8}"
                    f"{row['peak_mb']:>9.0f}",
                    flush=True,
                )
