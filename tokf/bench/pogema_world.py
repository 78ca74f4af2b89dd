"""POGEMA's side of the world benchmark, run inside POGEMA's own virtual environment.

    <pogema-venv>/bin/python tokf/bench/pogema_world.py '{"settings": [[10, 20], [64, 32]], ...}'

Imports only the standard library, numpy and pogema (it runs as a plain script, never as part
of the tokf package, whose numpy 2 POGEMA cannot share). Prints one JSON object on stdout:
``{"pogema": version, "numpy": version, "results": [{"agents", "size", "steps", "runs",
"agent_steps_per_s"}, ...]}`` with ``agent_steps_per_s`` the median over the runs.
"""

from __future__ import annotations

import json
import statistics
import sys
import time

import numpy as np
import pogema
from pogema import GridConfig, pogema_v0


def make_env(agents: int, size: int, density: float, obs_radius: int, seed: int):
    config = GridConfig(
        size=size,
        density=density,
        num_agents=agents,
        obs_radius=obs_radius,
        seed=seed,
        max_episode_steps=10**6,
        on_target="nothing",
        collision_system="soft",
        observation_type="MAPF",
    )
    return pogema_v0(grid_config=config)


def time_setting(
    agents: int,
    size: int,
    density: float,
    obs_radius: int,
    seed: int,
    repeats: int,
    budget_s: float,
) -> dict:
    env = make_env(agents, size, density, obs_radius, seed)
    env.reset(seed=seed)
    rng = np.random.default_rng(seed)

    def run(steps: int) -> float:
        started = time.perf_counter()
        for _ in range(steps):
            # Random actions as any POGEMA user draws them: one per agent from the action space.
            actions = rng.integers(0, env.action_space.n, size=agents).tolist()
            _, _, terminated, truncated, _ = env.step(actions)
            if all(terminated) or all(truncated):
                env.reset()
        return time.perf_counter() - started

    # Calibrate the number of steps so that one run lasts about budget_s.
    probe = 20
    elapsed = run(probe)
    steps = max(20, int(budget_s * probe / max(elapsed, 1e-9)))
    runs = [agents * steps / run(steps) for _ in range(repeats)]
    return {
        "agents": agents,
        "size": size,
        "steps": steps,
        "runs": runs,
        "agent_steps_per_s": statistics.median(runs),
    }


def main(argv: list[str]) -> None:
    spec = json.loads(argv[0]) if argv else {}
    results = [
        time_setting(
            int(agents),
            int(size),
            float(spec.get("density", 0.1)),
            int(spec.get("obs_radius", 5)),
            int(spec.get("seed", 0)),
            int(spec.get("repeats", 5)),
            float(spec.get("budget_s", 0.5)),
        )
        for agents, size in spec.get("settings", [[10, 20], [64, 32]])
    ]
    print(json.dumps({"pogema": pogema.__version__, "numpy": np.__version__, "results": results}))


if __name__ == "__main__":
    main(sys.argv[1:])
