"""Helpers shared by the test modules (imported as ``support``; pytest puts tests/ on the path)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

REPO = Path(__file__).resolve().parents[1]
SHARED_MAPS = REPO.parent / "shared" / "maps"
BIN = Path(sys.executable).parent


def data_config(name: str, overrides: list[str] | None = None) -> dict:
    """The ``data`` node of ``conf/generate.yaml`` composed with ``data=<name>``."""
    with initialize_config_dir(config_dir=str(REPO / "conf"), version_base="1.3"):
        cfg = compose("generate", overrides=[f"data={name}", *(overrides or [])])
    return OmegaConf.to_container(cfg.data, resolve=True)


def run(command: str, *overrides: str, cwd: Path = REPO) -> subprocess.CompletedProcess:
    """Run an installed tokf command as a user would."""
    env = {**os.environ, "HYDRA_FULL_ERROR": "0"}
    return subprocess.run([str(BIN / command), *overrides], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=600)


def random_cases(batch=3, num_agents=8, size=10, seed=0):
    """``batch`` random maps (density 0.1) with an instance each: obstacles, starts, goals."""
    from tokf.world import GridMap, sample_instance

    rng = np.random.default_rng(seed)
    obstacles, starts, goals = [], [], []
    for _ in range(batch):
        grid = GridMap.random(size, size, 0.1, rng)
        instance = sample_instance(grid, num_agents, rng)
        obstacles.append(grid.obstacles)
        starts.append(instance.starts)
        goals.append(instance.goals)
    return np.stack(obstacles), np.stack(starts), np.stack(goals)


def assert_valid_plan(instance, solution) -> None:
    """``solution`` (an expert's :class:`tokf.expert.Solution`) is a valid plan of ``instance``:
    from the starts to the goals without a conflict, trailing waits trimmed, its costs and
    lower bound consistent."""
    from tokf.world import pad_paths
    from tokf.world.step import joint_move_conflicts

    plan = pad_paths(solution.paths)
    assert (plan[0] == instance.starts).all() and (plan[-1] == instance.goals).all()
    for before, after in zip(plan[:-1], plan[1:]):
        assert joint_move_conflicts(instance.grid.obstacles, before, after) == []
    for path in solution.paths:  # trailing waits trimmed, as every solver's
        assert len(path) == 1 or tuple(path[-2]) != tuple(path[-1])
    costs = [len(path) - 1 for path in solution.paths]
    assert solution.sum_of_costs == sum(costs) and solution.makespan == max(costs)
    assert solution.lower_bound == int(instance.lower_bounds().sum()) <= solution.sum_of_costs
