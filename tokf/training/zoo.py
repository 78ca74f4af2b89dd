"""Ship finished training runs as named models: ``<zoo>/<name>.pt`` plus ``<name>.json``.

A run is found through the Hydra job folder that launched it (``.hydra/config.yaml`` and
``overrides.yaml``: the single-run ``<out_dir>/hydra`` or a multirun's numbered folder). The
shipped ``<name>.pt`` is the run's policy with what a rollout reads and nothing else (``build``,
weights, ``world``, ``execution``); the card ``<name>.json`` beside it says where it came from,
with nothing of the machine that made it (no absolute path but those its command named):

- ``name``; ``command``: the ``tokf-train`` command that repeats the run, as a user types it
  (:func:`single_run_command`);
- ``execution``: every setting of the execution the shipped file carries, the one
  ``tokf.load_policy(name)`` runs with (the training's own unless the export chose another);
- ``run_dir``: the run folder, as the command names it (relative to where it ran);
- ``config``: the job's config as Hydra saved it, interpolations kept, so each value appears
  once (``module.model: ${model}``, ``dirpath: ${out_dir}/checkpoints``);
- ``training``: the run's summary (``run.json``), its paths relative to ``run_dir``;
- ``history``: the per-epoch metrics of its CSV log;
- ``test`` (when the export evaluates): the split, the execution it ran under and the metrics.
"""

from __future__ import annotations

import glob
import json
import logging
import os
import platform
from collections.abc import Mapping
from pathlib import Path

import yaml
from omegaconf import OmegaConf

from tokf.io import atomic_write_text, markdown_table
from tokf.report.results import load_cards, run_history
from tokf.rollout.evaluate import evaluate_policy
from tokf.rollout.execution import Execution
from tokf.rollout.policy import read_policy_payload, save_policy_file

log = logging.getLogger(__name__)

# Keys of an evaluation summary worth a model card (the per-count breakdown stays in eval_dir).
CARD_METRICS = ("success_rate", "flowtime_increase", "flowtime_increase_all", "cases", "deadlocks")

# Overrides that say how one run went on its machine, not what it trains: the command a user
# types to repeat the run leaves them out. ``trainer.max_time`` and
# ``trainer.enable_progress_bar`` are that session's time budget and display (the card's
# history says how many epochs it ran), ``logger`` where its metrics went (every logger keeps
# the CSV log the card reads), ``resume`` whether it continued an earlier process, ``threads``
# the machine's cores, ``hydra`` the launcher's own settings. ``run_name`` is not one of them:
# it names the run folder, which keeps two trainings of one model apart.
RUN_ONLY = (
    "trainer.max_time",
    "trainer.enable_progress_bar",
    "logger",
    "resume",
    "threads",
    "hydra",
)


def zoo_name(model: dict, world: dict | None = None) -> str:
    """The shipped name of a model config: ``cnn_only``, ``gso_k3``, ``tokf_sage_k2`` ...;
    ``_ctg`` added for a model that reads the cost-to-go channel."""
    name = "cnn_only" if model["graph"] == "none" else f"{model['graph']}_k{model['hops']}"
    return name + ("_ctg" if (world or {}).get("cost_to_go") else "")


def machine_description() -> str:
    """The CPU model and core count (no host name, system or kernel), for "measured on"."""
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    return f"{cpu}, {cores} cores"


def override_key(override: str) -> str:
    """The key an override sets: ``model.hops`` of ``model.hops=3``, ``logger`` of
    ``+logger=csv``."""
    return override.split("=", 1)[0].lstrip("+~")


def run_only(override: str) -> bool:
    """Whether an override is one of :data:`RUN_ONLY` (or a key inside one)."""
    key = override_key(override)
    return any(key == k or key.startswith((f"{k}.", f"{k}/")) for k in RUN_ONLY)


def single_run_command(config: Mapping, overrides: list[str]) -> str:
    """The one ``tokf-train`` command that repeats a run, sweep or not, as a user types it:
    the experiment and recipe a sweep file chose, then the job's overrides less the
    :data:`RUN_ONLY` ones. ``config``: the job's resolved config."""
    keys = {override_key(override) for override in overrides}
    command = [f"experiment={config['experiment_name']}"] if "experiment" not in keys else []
    recipe = str(config.get("recipe_suffix") or "").lstrip("-")  # conf/recipe/<name>.yaml
    if recipe and "recipe" not in keys:
        command.append(f"recipe={recipe}")
    # overrides.yaml escapes interpolation braces ($\{...\}); a command line does not.
    command += [o.replace("\\{", "{").replace("\\}", "}") for o in overrides if not run_only(o)]
    return "tokf-train " + " ".join(command)


def run_relative(path: str | Path | None, run_dir: str | Path) -> str | None:
    """``path`` (a file of the run: relative to it already, as ``run.json`` records it now, or
    absolute, as older runs did) relative to the run folder ``run_dir``. A run folder moved
    from the machine that trained it is recognised by its name in ``path``."""
    if path is None:
        return None
    path, run_dir = Path(path), Path(run_dir)
    if not path.is_absolute():
        return path.as_posix()
    for folder in (run_dir, run_dir.resolve()):
        if path.is_relative_to(folder):
            return path.relative_to(folder).as_posix()
    if run_dir.name in path.parts[:-1]:
        inside = len(path.parts) - path.parts[::-1].index(run_dir.name)
        return Path(*path.parts[inside:]).as_posix()
    raise ValueError(f"{path} is not inside the run folder {run_dir}")


def epoch_history(out_dir: str | Path) -> list[dict]:
    """The run's per-epoch metrics as JSON records (NaN left out), for the model card."""
    history = run_history(out_dir)
    history["epoch"] = history["epoch"].astype(int)
    return [{k: v for k, v in r.items() if v == v} for r in history.to_dict("records")]


def find_runs(jobs: str) -> dict[str, dict]:
    """Finished runs under a glob of Hydra job folders, by run folder (the latest job wins):
    each its ``config`` (resolved, as the job ran), ``saved_config`` (as Hydra saved it,
    interpolations kept) and ``overrides``."""
    runs: dict[str, dict] = {}
    folders = sorted(glob.glob(jobs), key=lambda p: Path(p).stat().st_mtime)
    if not folders:
        raise FileNotFoundError(f"no Hydra job folder matches {jobs!r}")
    for folder in folders:
        hydra_dir = Path(folder) / ".hydra"
        if not (hydra_dir / "config.yaml").is_file():
            continue
        saved = OmegaConf.load(hydra_dir / "config.yaml")
        # Hydra saves the job config unresolved (${run_name} ...): resolve it as the job did.
        config = OmegaConf.to_container(saved, resolve=True)
        overrides = yaml.safe_load((hydra_dir / "overrides.yaml").read_text()) or []
        out_dir = Path(config["out_dir"])
        if not (out_dir / "policy.pt").is_file():
            log.warning("%s: run %s has no policy.pt (unfinished?); skipped", folder, out_dir)
            continue
        runs[str(out_dir)] = {
            "config": config,
            "saved_config": OmegaConf.to_container(saved, resolve=False),
            "overrides": overrides,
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
    execution: Execution | Mapping | str | None = None,
    checkpoint: str = "best",
) -> list[Path]:
    """Write each finished run's policy to ``<zoo_dir>/<name>.pt`` with its JSON card.

    ``test_instances``: a dataset split to evaluate each model on (results in
    ``<eval_dir>/<name>``); ``None`` skips the evaluation. ``names`` (before the suffix) and
    ``experiment`` (the runs' ``experiment_name``) restrict the export; ``name_suffix`` is
    appended to every name (``_long`` for ``experiment=cpu_long`` runs shipped beside the
    ``cpu`` ones). ``execution`` (a preset's name, settings or an :class:`Execution`; what it
    leaves unset, the run's own): the execution the shipped files carry, chosen on held-out
    data; the test runs under it. ``checkpoint``: the weights shipped, ``best`` (the run's
    ``policy.pt``: its ``best.ckpt`` by ``val/score``) or the name of a checkpoint in the run's
    ``checkpoints/`` (``last``: the final epoch), chosen on held-out data; the card's
    ``training.shipped_checkpoint`` says which.
    """
    zoo_dir = Path(zoo_dir)
    runs = {  # before any write: a bad glob leaves nothing behind
        out_dir: run
        for out_dir, run in find_runs(jobs).items()
        if (names is None or zoo_name(run["config"]["model"], run["config"].get("world")) in names)
        and (experiment is None or run["config"].get("experiment_name") == experiment)
    }
    for out_dir in runs:  # likewise a checkpoint a run lacks
        _shipped_file(out_dir, checkpoint)
    zoo_dir.mkdir(parents=True, exist_ok=True)
    written = []
    for out_dir, run in runs.items():
        config = run["config"]
        name = zoo_name(config["model"], config.get("world")) + name_suffix
        shipped_file = _shipped_file(out_dir, checkpoint)
        policy = read_policy_payload(shipped_file)
        carried = policy.get("execution")
        if Execution.changes(execution):  # else the run's own, as training wrote it
            carried = Execution.from_dict(carried).override(execution).to_dict()
        training = json.loads((Path(out_dir) / "run.json").read_text())
        training["best_checkpoint"] = run_relative(training.get("best_checkpoint"), out_dir)
        training["shipped_checkpoint"] = (
            training["best_checkpoint"]  # policy.pt holds the best checkpoint's weights
            if checkpoint == "best"
            else shipped_file.relative_to(out_dir).as_posix()
        )
        card = {
            "name": name,
            "command": single_run_command(config, run["overrides"]),
            "execution": Execution.from_dict(carried).to_dict(),
            "run_dir": out_dir,
            "config": run["saved_config"],
            "training": training,
            "history": epoch_history(out_dir),
        }
        if test_instances is not None:
            summary = evaluate_policy(  # the weights that ship, not the run's best
                str(shipped_file),
                test_instances,
                Path(eval_dir) / name,
                progress=progress,
                execution=Execution.from_dict(card["execution"]),
            )
            card["test"] = {"instances": test_instances, "execution": summary["execution"]}
            card["test"].update({key: summary.get(key) for key in CARD_METRICS})
            log.info(
                "%s: test success rate %.3f, flowtime increase %s",
                name,
                summary["success_rate"],
                summary["flowtime_increase"],
            )
        target = zoo_dir / f"{name}.pt"
        extra = {} if carried is None else {"execution": carried}
        save_policy_file(target, policy["build"], policy["state_dict"], policy["world"], extra)
        atomic_write_text(zoo_dir / f"{name}.json", json.dumps(card, indent=2) + "\n")
        written.append(target)
        log.info("%s -> %s", out_dir, target)
    if not written:
        raise FileNotFoundError(
            f"no finished run to export under {jobs!r} (names: {names}, experiment: {experiment})"
        )
    write_index(zoo_dir)
    return written


def _shipped_file(out_dir: str, checkpoint: str) -> Path:
    """The run's file whose weights ship: ``policy.pt`` (best) or ``checkpoints/<name>.ckpt``."""
    name = "policy.pt" if checkpoint == "best" else f"checkpoints/{checkpoint}.ckpt"
    path = Path(out_dir) / name
    if not path.is_file():
        raise FileNotFoundError(f"run {out_dir} has no checkpoint {checkpoint!r} ({path})")
    return path


# The index's columns and their alignment: words left, numbers right.
INDEX_COLUMNS = {
    "name": "left",
    "execution": "left",
    "test SR": "right",
    "test FI": "right",
    "test cases": "right",
    "test set": "left",
    "tested with": "left",
    "epochs": "right",
    "best val SR": "right",
    "train time": "right",
    "command": "left",
}


def write_index(zoo_dir: str | Path) -> Path:
    """``<zoo_dir>/README.md``: every model card of the folder as one table."""
    zoo_dir = Path(zoo_dir)

    def number(value, digits=3):
        return "–" if value is None else f"{value:.{digits}f}"

    def label(execution):
        return "–" if execution is None else Execution.from_dict(execution).label()

    rows = []
    cards = list(load_cards(zoo_dir).values())
    for card in cards:
        test, training = card.get("test", {}), card["training"]
        rows.append(
            [
                f"`{card['name']}`",
                label(card["execution"]),
                number(test.get("success_rate")),
                number(test.get("flowtime_increase")),
                test.get("cases", "–"),
                "–" if "instances" not in test else "/".join(Path(test["instances"]).parts[-2:]),
                label(test.get("execution")),
                training.get("epochs"),
                number(training.get("best_val_success_rate"), 2),
                f"{training.get('train_time_s', 0) / 60:.0f} min",
                f"`{card['command']}`",
            ]
        )
    lines = [
        "# Shipped models",
        "",
        'Load one by name: `tokf.load_policy("tokf_sage_k3")`, or '
        "`tokf-evaluate policy=tokf_sage_k3 ...`; it runs with the execution below. Each "
        "`<name>.json` is the model's card: the command and config that trained it, the "
        "execution its file carries, its per-epoch history and its test metrics (under the "
        "execution they ran with). Written by `tokf-zoo`.",
        "",
        markdown_table(list(INDEX_COLUMNS), rows, align=list(INDEX_COLUMNS.values())),
    ]
    tested = sorted({card["test"]["instances"] for card in cards if "test" in card})
    if tested:
        lines += ["", "Test set: " + ", ".join(f"`{split}`" for split in tested) + "."]
    index = zoo_dir / "README.md"
    atomic_write_text(index, "\n".join(lines) + "\n")
    return index
