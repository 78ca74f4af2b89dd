"""Data benchmark: generation rate of ``data=paper`` and the expert-step loader's throughput.

    python -m tokf.bench data [--shards 4] [--workers 2] [--keep DIR]

Generates the first ``--shards`` shards of ``conf/data/paper.yaml`` with all workers,
reports cases per minute and the projected time of the whole dataset, then times
:func:`tokf.data.dataset.case_steps` (observations + expert actions + graphs of every step).
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import tempfile
import time
from pathlib import Path

from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

from tokf.data.dataset import case_steps, load_split
from tokf.data.generate import generate_dataset
from tokf.data.spec import DatasetSpec

CONF = Path(__file__).resolve().parents[2] / "conf"


def paper_spec() -> DatasetSpec:
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        cfg = compose("generate", overrides=["data=paper"])
    return DatasetSpec.from_dict(OmegaConf.to_container(cfg.data, resolve=True))


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--shards", type=int, default=4, help="paper shards to generate")
    parser.add_argument("--workers", type=int, default=os.cpu_count())
    parser.add_argument("--keep", type=Path, default=None, help="keep the data in this folder")
    args = parser.parse_args(argv)

    spec = paper_spec()
    out = args.keep or Path(tempfile.mkdtemp(prefix="tokf-bench-data-"))
    started = time.perf_counter()
    manifest = generate_dataset(spec, out, args.workers, list(range(args.shards)))
    elapsed = time.perf_counter() - started
    cases = sum(s["cases"] for s in manifest["shards"])
    total = sum(s.num_cases for s in spec.shards())
    rate = cases / elapsed * 60
    stats = manifest["solver_stats"]
    print(
        f"data=paper generation, {args.workers} workers: {cases} cases in {elapsed:.1f} s = "
        f"{rate:.0f} cases/min; whole dataset ({total} cases) projected "
        f"{total / rate:.1f} min (target <= 15 min)"
    )
    print(
        f"  expert runtime per case: p50 {stats['runtime_s']['p50'] * 1000:.1f} ms, "
        f"p99 {stats['runtime_s']['p99'] * 1000:.1f} ms, max "
        f"{stats['runtime_s']['p100'] * 1000:.1f} ms; draws replaced after the node budget: "
        f"{stats['replaced_after_budget']}"
    )

    train = load_split(out, "train")
    timings = []
    for _ in range(3):
        started = time.perf_counter()
        samples = sum(case_steps(train, case).actions.size for case in range(len(train)))
        timings.append(time.perf_counter() - started)
    median = statistics.median(timings)
    print(
        f"expert-step loader (fov 11x11, comm radius 7), {len(train)} cases: "
        f"{samples / median:,.0f} agent-samples/s on one core "
        f"({median / len(train) * 1000:.2f} ms per case, median of 3)"
    )
    if args.keep is None:
        shutil.rmtree(out, ignore_errors=True)


if __name__ == "__main__":
    main()
