"""Ship finished training runs as named models: ``<zoo>/<name>.pt`` plus ``<name>.json``.

A run is found through the Hydra job folder that launched it (``.hydra/config.yaml`` and
``overrides.yaml``: the single-run ``<out_dir>/hydra`` or a multirun's numbered folder), so the
card next to each model records the exact config and command that made it. The model is then
evaluated on a test split and its metrics go on the card too.
"""

from __future__ import annotations

import glob
import json
import logging
import os
import platform
import shutil
from datetime import UTC, datetime
from pathlib import Path

import yaml
from omegaconf import OmegaConf

from tokf.report.results import load_cards, run_history
from tokf.rollout.evaluate import evaluate_policy
from tokf.world.grid import atomic_write_text

log = logging.getLogger(__name__)

# Keys of an evaluation summary worth a model card (the per-count breakdown stays in eval_dir).
CARD_METRICS = ("success_rate", "flowtime_increase", "flowtime_increase_all", "cases", "deadlocks")


def zoo_name(model: dict, world: dict | None = None) -> str:
    """The shipped name of a model config: ``cnn_only``, ``gso_k3``, ``tokf_sage_k2`` ...;
    ``_ctg`` added for a model that reads the cost-to-go channel."""
    name = "cnn_only" if model["graph"] == "none" else f"{model['graph']}_k{model['hops']}"
    return name + ("_ctg" if (world or {}).get("cost_to_go") else "")


def machine_description() -> str:
    """CPU model and core count (or the GPU), for a card's "measured on"."""
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    return f"{cpu}, {cores} cores, {platform.system()} {platform.release()}"


def single_run_command(config: dict, overrides: list[str]) -> str:
    """The one ``tokf-train`` command that repeats a run, sweep or not."""
    keys = {override.split("=", 1)[0].lstrip("+~") for override in overrides}
    command = [f"experiment={config['experiment_name']}"] if "experiment" not in keys else []
    recipe = str(config.get("recipe_suffix") or "").lstrip("-")  # conf/recipe/<name>.yaml
    if recipe and "recipe" not in keys:
        command.append(f"recipe={recipe}")
    # overrides.yaml escapes interpolation braces ($\{...\}); a command line does not.
    command += [
        o.replace("\\{", "{").replace("\\}", "}") for o in overrides if not o.startswith("hydra")
    ]
    if config.get("threads") and "threads" not in keys:
        command.append(f"threads={config['threads']}")
    return "tokf-train " + " ".join(command)


def epoch_history(out_dir: str | Path) -> list[dict]:
    """The run's per-epoch metrics as JSON records (NaN left out), for the model card."""
    history = run_history(out_dir)
    history["epoch"] = history["epoch"].astype(int)
    return [{k: v for k, v in r.items() if v == v} for r in history.to_dict("records")]


def find_runs(jobs: str) -> dict[str, dict]:
    """Finished runs under a glob of Hydra job folders, by run folder (the latest job wins)."""
    runs: dict[str, dict] = {}
    folders = sorted(glob.glob(jobs), key=lambda p: Path(p).stat().st_mtime)
    if not folders:
        raise FileNotFoundError(f"no Hydra job folder matches {jobs!r}")
    for folder in folders:
        hydra_dir = Path(folder) / ".hydra"
        if not (hydra_dir / "config.yaml").is_file():
            continue
        # Hydra saves the job config unresolved (${run_name} ...): resolve it as the job did.
        config = OmegaConf.to_container(OmegaConf.load(hydra_dir / "config.yaml"), resolve=True)
        overrides = yaml.safe_load((hydra_dir / "overrides.yaml").read_text()) or []
        hydra = yaml.safe_load((hydra_dir / "hydra.yaml").read_text())["hydra"]
        out_dir = Path(config["out_dir"])
        if not (out_dir / "policy.pt").is_file():
            log.warning("%s: run %s has no policy.pt (unfinished?); skipped", folder, out_dir)
            continue
        runs[str(out_dir)] = {
            "job_dir": str(folder),
            "config": config,
            "overrides": overrides,
            "config_name": hydra["job"]["config_name"],
        }
    return runs


def export_zoo(
    jobs: str,
    zoo_dir: str | Path,
    test_instances: str | None,
    eval_dir: str | Path,
    names: list[str] | None = None,
    progress: bool = True,
    experiment: str | None = None,
    name_suffix: str = "",
) -> list[Path]:
    """Copy each finished run's ``policy.pt`` to ``<zoo_dir>/<name>.pt`` with a JSON card.

    ``test_instances``: a dataset split to evaluate each model on (results in
    ``<eval_dir>/<name>``); ``None`` skips the evaluation. ``names`` (before the suffix) and
    ``experiment`` (the runs' ``experiment_name``) restrict the export; ``name_suffix`` is
    appended to every name (``_long`` for ``experiment=cpu_long`` runs shipped beside the
    ``cpu`` ones).
    """
    zoo_dir = Path(zoo_dir)
    runs = find_runs(jobs)  # before any write: a bad glob leaves nothing behind
    zoo_dir.mkdir(parents=True, exist_ok=True)
    written = []
    for out_dir, run in runs.items():
        config = run["config"]
        name = zoo_name(config["model"], config.get("world"))
        if names is not None and name not in names:
            continue
        if experiment is not None and config.get("experiment_name") != experiment:
            continue
        name += name_suffix
        training = json.loads((Path(out_dir) / "run.json").read_text())
        card = {
            "name": name,
            "config": config,
            "command": single_run_command(config, run["overrides"]),
            "launched_by": (
                f"tokf-train --config-dir sweeps --config-name {run['config_name']}"
                if run["config_name"] != "train"
                else "tokf-train"
            )
            + (" " + " ".join(run["overrides"]) if run["overrides"] else ""),
            "training": training,
            "history": epoch_history(out_dir),
            "machine": machine_description(),
            "exported": datetime.now(UTC).isoformat(timespec="seconds"),
        }
        if test_instances is not None:
            summary = evaluate_policy(
                str(Path(out_dir) / "policy.pt"),
                test_instances,
                Path(eval_dir) / name,
                progress=progress,
            )
            card["test"] = {"instances": test_instances}
            card["test"].update({key: summary.get(key) for key in CARD_METRICS})
            log.info(
                "%s: test success rate %.3f, flowtime increase %s",
                name,
                summary["success_rate"],
                summary["flowtime_increase"],
            )
        target = zoo_dir / f"{name}.pt"
        tmp = target.with_name(f".{target.name}.tmp")
        shutil.copyfile(Path(out_dir) / "policy.pt", tmp)
        tmp.replace(target)
        atomic_write_text(zoo_dir / f"{name}.json", json.dumps(card, indent=2) + "\n")
        written.append(target)
        log.info("%s -> %s", out_dir, target)
    if written:
        write_index(zoo_dir)
    if not written:
        raise FileNotFoundError(
            f"no finished run to export under {jobs!r} (names: {names}, experiment: {experiment})"
        )
    return written


def write_index(zoo_dir: str | Path) -> Path:
    """``<zoo_dir>/README.md``: every model card of the folder as one table."""
    zoo_dir = Path(zoo_dir)
    lines = [
        "# Shipped models",
        "",
        'Load one by name: `tokf.load_policy("tokf_sage_k3")`, or '
        "`tokf-evaluate policy=tokf_sage_k3 ...`. Each `<name>.json` is the model's card: the "
        "config and command that trained it, its per-epoch history and its test metrics. "
        "Written by `tokf-zoo`.",
        "",
        "| name | execution | test SR | test FI | test cases | epochs | best val SR | train time "
        "| command |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]

    def number(value, digits=3):
        return "–" if value is None else f"{value:.{digits}f}"

    cards = list(load_cards(zoo_dir).values())
    for card in cards:
        test, training = card.get("test", {}), card["training"]
        execution = card.get("config", {}).get("execution") or {}
        lines.append(
            f"| `{card['name']}` "
            f"| {execution.get('action_selection', 'argmax')}, {execution.get('shield', 'naive')} "
            f"| {number(test.get('success_rate'))} "
            f"| {number(test.get('flowtime_increase'))} | {test.get('cases', '–')} "
            f"| {training.get('epochs')} | {number(training.get('best_val_success_rate'), 2)} "
            f"| {training.get('train_time_s', 0) / 60:.0f} min | `{card['command']}` |"
        )
    if cards:
        card = cards[0]
        lines += ["", f"Trained and tested on: {card['machine']}."]
        if "test" in card:
            lines += [f"Test set: `{card['test']['instances']}`."]
    index = zoo_dir / "README.md"
    atomic_write_text(index, "\n".join(lines) + "\n")
    return index
