"""Export a dataset split as MovingAI ``.map`` + ``.scen`` files, and read such a folder back."""

from __future__ import annotations

import glob
from pathlib import Path

from tokf.data.dataset import load_split, read_manifest
from tokf.world.grid import write_map
from tokf.world.instance import Instance, read_scen, write_scen


def export_movingai(
    dataset_dir: str | Path, out_dir: str | Path | None = None, splits: list[str] | None = None
) -> Path:
    """Write ``<out>/<split>/<map_id>.map`` and one ``<case_id>.scen`` per case.

    The default ``out`` is ``<dataset_dir>/movingai``. Returns the output folder.
    """
    dataset_dir = Path(dataset_dir)
    out = Path(out_dir) if out_dir else dataset_dir / "movingai"
    for split in splits or list(read_manifest(dataset_dir)["splits"]):
        cases = load_split(dataset_dir, split)
        folder = out / split
        folder.mkdir(parents=True, exist_ok=True)
        written = set()
        for case in range(len(cases)):
            map_name = f"{cases.map_id(case)}.map"
            if map_name not in written:
                write_map(cases.obstacles(case), folder / map_name)
                written.add(map_name)
            write_scen(cases.instance(case), folder / f"{cases.case_id(case)}.scen", map_name)
    return out


def import_movingai(pattern: str, num_agents: int | None = None) -> list[Instance]:
    """Read every ``.scen`` matching a glob (each with its ``.map`` beside it), sorted by path."""
    paths = sorted(glob.glob(pattern, recursive=True))
    if not paths:
        raise FileNotFoundError(f"no .scen file matches {pattern!r}")
    return [read_scen(path, num_agents) for path in paths]
