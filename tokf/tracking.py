"""Evaluations in Weights & Biases: ``tokf-evaluate tracking=wandb`` logs a finished evaluation,
and ``tokf-report wandb_dir=...`` reads the runs back.

A run holds the evaluation's summary (its scalars, flattened), the per-team-size table and the
whole ``results.csv`` as ``wandb.Table`` s, and the viewer page (``tokf-view``) as an artifact;
runs of one sweep share a group (the sweep's config name by default), so a multirun's
evaluations sit side by side in one dashboard. Offline by default, as training: runs land in
``<dir>/wandb``; ``wandb sync`` uploads them later.

Reading back uses what an offline run writes itself: its tables, as JSON under
``files/media/table/`` (``evaluation_*`` names the run: where it wrote and its summary;
``results_*`` its rows), restored as ``<eval_data>/<split>/<method>/results.csv`` and
``summary.json``, the last three parts of the ``out_dir`` the evaluation wrote, the sweeps'
layout the report reads.
"""

from __future__ import annotations

import json
import logging
import math
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from tokf.io import atomic_write_text

log = logging.getLogger(__name__)

RESULTS_TABLE = "results"
BY_NUM_AGENTS_TABLE = "by_num_agents"
EVALUATION_TABLE = "evaluation"  # one row: the run's out_dir and summary, for reading back


@dataclass(frozen=True)
class TrackingConfig:
    """Where and how an evaluation is logged (``conf/tracking/wandb.yaml``)."""

    project: str = "tokf"
    dir: str = "outputs/wandb"
    offline: bool = True
    group: str | None = None  # the sweep's name: its evaluations side by side
    name: str | None = None  # None: the out_dir's last three parts
    view: bool = True  # the tokf-view page of the run as an artifact

    @classmethod
    def from_dict(cls, settings: dict) -> TrackingConfig:
        unknown = set(settings) - set(cls.__dataclass_fields__)
        if unknown:
            raise ValueError(f"tracking: unknown settings {sorted(unknown)}")
        return cls(**settings)


def flat_summary(summary: dict, prefix: str = "") -> dict[str, float | int | str | bool]:
    """``summary.json`` as ``a/b/c`` keys of scalars (W&B's summary), lists left out."""
    flat = {}
    for key, value in summary.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            flat.update(flat_summary(value, name + "/"))
        elif isinstance(value, (int, float, str, bool)) or value is None:
            flat[name] = value
    return flat


def by_num_agents_rows(summary: dict, results: pd.DataFrame) -> pd.DataFrame:
    """The per-team-size table: a row per number of agents with its summary's scalars."""
    per_n = summary.get("by_num_agents")
    if per_n:
        rows = [{"num_agents": int(n), **flat_summary(values)} for n, values in per_n.items()]
    else:
        count = int(results["num_agents"].iloc[0]) if "num_agents" in results else None
        rows = [{"num_agents": count, **flat_summary(summary)}]
    return pd.DataFrame(rows)


def _cell(value):
    """A table cell W&B stores as JSON: NaN as None, numpy scalars as Python's."""
    if hasattr(value, "item"):
        value = value.item()
    if isinstance(value, float) and math.isnan(value):
        return None
    return value


def _table(frame: pd.DataFrame):
    import wandb

    return wandb.Table(
        columns=[str(c) for c in frame.columns],
        data=[[_cell(v) for v in row] for row in frame.itertuples(index=False)],
    )


def run_name(out_dir: str | Path) -> str:
    """``<eval_data>/<split>/<method>``: the last three parts of an evaluation's folder."""
    return "/".join(Path(out_dir).parts[-3:])


def log_evaluation(config: TrackingConfig, out_dir: str | Path, run_config: dict) -> str:
    """Log the evaluation written in ``out_dir`` (``summary.json``, ``results.csv``, and
    ``rollouts.jsonl`` for the viewer page) as one W&B run; ``run_config`` (policy, instances,
    execution, ...) is the run's config. Returns the run's folder."""
    import wandb

    out_dir = Path(out_dir)
    summary_path, results_path = out_dir / "summary.json", out_dir / "results.csv"
    for path in (summary_path, results_path):
        if not path.is_file():
            raise FileNotFoundError(f"tracking: {path} is missing: nothing to log")
    summary = json.loads(summary_path.read_text())
    results = pd.read_csv(results_path)
    Path(config.dir).mkdir(parents=True, exist_ok=True)
    name = config.name or run_name(out_dir)
    run = wandb.init(
        project=config.project,
        dir=config.dir,
        mode="offline" if config.offline else "online",
        group=config.group,
        name=name,
        job_type="evaluate",
        config={**run_config, "out_dir": str(out_dir)},
        reinit="finish_previous",
    )
    try:
        identity = pd.DataFrame([{"out_dir": str(out_dir), "summary": json.dumps(summary)}])
        run.log(
            {
                EVALUATION_TABLE: _table(identity),
                BY_NUM_AGENTS_TABLE: _table(by_num_agents_rows(summary, results)),
                RESULTS_TABLE: _table(results),
            }
        )
        run.summary.update(flat_summary(summary))
        if config.view and (out_dir / "rollouts.jsonl").is_file():
            from tokf.report.view import view_run

            page = view_run(out_dir, out_dir / "view.html")
            artifact = wandb.Artifact(f"view-{name.replace('/', '-')}", type="viewer")
            artifact.add_file(str(page))
            run.log_artifact(artifact)
        folder = run.dir
    finally:
        run.finish()
    log.info("W&B: %s -> %s", name, Path(folder).parent)
    return str(Path(folder).parent)


def _tables(run_dir: Path, name: str) -> list[Path]:
    return sorted((run_dir / "files" / "media" / "table").glob(f"{name}_*.table.json"))


def _frame(path: Path) -> pd.DataFrame:
    table = json.loads(path.read_text())
    return pd.DataFrame(table["data"], columns=table["columns"])


def restore_runs(wandb_dir: str | Path, dest: str | Path) -> list[Path]:
    """Every finished evaluation run under ``wandb_dir`` (its ``wandb/*run-*`` folders) as
    ``<dest>/<eval_data>/<split>/<method>/`` with ``results.csv`` and ``summary.json``; a later
    run of the same folder replaces an earlier one. Returns the folders written."""
    written: dict[Path, Path] = {}
    runs = sorted(Path(wandb_dir).glob("wandb/*run-*"), key=lambda p: p.name)
    for run_dir in runs:
        identity, results = _tables(run_dir, EVALUATION_TABLE), _tables(run_dir, RESULTS_TABLE)
        if not identity or not results:
            continue  # not an evaluation (a training run), or not finished
        row = _frame(identity[-1]).iloc[0]
        folder = Path(dest) / run_name(row["out_dir"])
        folder.mkdir(parents=True, exist_ok=True)
        atomic_write_text(folder / "results.csv", _frame(results[-1]).to_csv(index=False))
        atomic_write_text(folder / "summary.json", row["summary"])
        written[folder] = run_dir
    log.info("W&B: %d evaluations read back from %s", len(written), wandb_dir)
    return list(written)
