"""Problems of one's own in the League of Robot Runners' format, on the round's floors or any map:
starts and task pools drawn at random (seeded), for choosing settings on task streams other than
the benchmark's (``docs/selection.md``), or for a floor of one's own.

    python -m tokf.suites.lorr_generate \\
        --map ../shared/lorr/2023-main-round/random.domain/maps/random-32-32-20.map \\
        --robots 400 --tasks 80000 --seeds 1 2 3 --out outputs/lorr/generated

writes ``<map>-<robots>-s<seed>.json`` (with its ``.agents`` and ``.tasks``) per seed; run them
with ``tokf-evaluate suite=lorr2023 'suite.problems=[...]'``.
"""

from __future__ import annotations

import argparse
import logging
from pathlib import Path

import numpy as np

from tokf.world.grid import read_map
from tokf.world.lorr import random_problem, write_problem

log = logging.getLogger(__name__)


def generate(map_file: str, robots: int, tasks: int, seeds: list[int], out: str) -> list[Path]:
    """One problem per seed (module docstring); returns the JSONs' paths."""
    obstacles = read_map(map_file)
    paths = []
    for seed in seeds:
        starts, pool = random_problem(obstacles, robots, tasks, np.random.default_rng(seed))
        name = f"{Path(map_file).stem}-{robots}-s{seed}"
        paths.append(write_problem(out, name, map_file, obstacles.shape[1], starts, pool))
        log.info("wrote %s", paths[-1])
    return paths


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--map", required=True, help="a MovingAI-format .map file")
    parser.add_argument("--robots", type=int, required=True)
    parser.add_argument("--tasks", type=int, required=True, help="task pool size")
    parser.add_argument("--seeds", type=int, nargs="+", default=[1])
    parser.add_argument("--out", required=True, help="the folder to write the problems to")
    args = parser.parse_args()
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    generate(args.map, args.robots, args.tasks, args.seeds, args.out)


if __name__ == "__main__":
    main()
