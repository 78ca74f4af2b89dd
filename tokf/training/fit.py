"""One training run: fit, then export the best policy as a self-contained file."""

from __future__ import annotations

import inspect
import json
import logging
import os
import time
from pathlib import Path

import torch
from lightning.pytorch import Trainer

from tokf.io import atomic_write_text
from tokf.models.policy import build_policy
from tokf.rollout.policy import policy_path, read_policy_payload, save_policy_file
from tokf.training.datamodule import ImitationDataModule
from tokf.training.module import ImitationModule

log = logging.getLogger(__name__)


BF16_CPU_FLAGS = ("avx512_bf16", "amx_bf16")  # what makes bf16 autocast fast on a CPU


def cpu_precision(cpuinfo: str | Path = "/proc/cpuinfo") -> str:
    """``trainer.precision=auto`` on CPU: ``bf16-mixed`` where the CPU computes in bf16 natively
    (AVX-512 BF16 or AMX: ~1.3x faster than float32), else ``32-true``. Elsewhere bf16 is
    emulated, several times slower than float32 (measured: an AMD EPYC without AVX-512)."""
    try:
        flags = set(Path(cpuinfo).read_text().split())
    except OSError:  # not Linux: no way to tell, take the safe one
        return "32-true"
    return "bf16-mixed" if flags & set(BF16_CPU_FLAGS) else "32-true"


def resume_path(out_dir: str | Path, resume: bool | str) -> str | None:
    """The checkpoint to continue from: ``True`` means ``<out_dir>/checkpoints/last.ckpt``;
    ``"auto"`` the same when it exists, else a fresh start (what a rerun sweep wants)."""
    if resume is False or resume is None:
        return None
    last = Path(out_dir) / "checkpoints" / "last.ckpt"
    if resume == "auto":
        return str(last) if last.is_file() else None
    path = last if resume is True else Path(resume)
    if not path.is_file():
        raise FileNotFoundError(f"cannot resume: checkpoint not found: {path}")
    return str(path)


# Build arguments that shape the weights; the rest (neighbour sampling, initial thetas, the
# init seed) may differ between a warm start and the run it starts.
ARCHITECTURE_KEYS = (
    "graph",
    "hops",
    "fov",
    "cnn_channels",
    "knowledge_dim",
    "hidden_dim",
    "graph_out_dim",
    "weighted_layers",
    "head_hidden",
    "root_weight",
    "activate_last",
    "cost_to_go",
)


def warm_start(module: ImitationModule, init_from: str | Path) -> None:
    """Start ``module``'s weights from a policy (a shipped name, a policy file or a training
    checkpoint): fine-tuning, e.g. a model trained on 10 robots continued on crowds. The
    architecture and the observation must match; the optimizer and schedule start afresh.
    A policy with the intent round (``model.intent_round``) may start from one without it:
    the round is new, and starts as no correction (the source's decisions, move for move)."""
    path = policy_path(init_from)
    payload = read_policy_payload(path)
    world = payload.get("world", {})
    # A build argument left out is build_policy's default (configs spell every one, tests not).
    defaults = {
        name: parameter.default
        for name, parameter in inspect.signature(build_policy).parameters.items()
    }
    build = {**defaults, **dict(payload["build"])}
    ours = {**defaults, **dict(module.hparams.model)}
    differ = [
        f"{key}: {build.get(key)!r} in {path.name}, {ours.get(key)!r} here"
        for key in ARCHITECTURE_KEYS
        if _plain(build.get(key)) != _plain(ours.get(key))
    ]
    radius = world.get("obs_radius", 5)  # files that predate the key used the default
    if radius != module.hparams.obs_radius:
        differ.append(f"obs_radius: {radius} in {path.name}, {module.hparams.obs_radius} here")
    theirs_intent, ours_intent = bool(build["intent_round"]), bool(ours["intent_round"])
    if theirs_intent and not ours_intent:
        differ.append(f"intent_round: true in {path.name}, false here (its round would be lost)")
    elif theirs_intent and build["intent_dim"] != ours["intent_dim"]:
        theirs, here = build["intent_dim"], ours["intent_dim"]
        differ.append(f"intent_dim: {theirs} in {path.name}, {here} here")
    if differ:
        raise ValueError(f"init_from={init_from}: the model does not match ({'; '.join(differ)})")
    if ours_intent and not theirs_intent:
        missing, unexpected = module.policy.load_state_dict(payload["state_dict"], strict=False)
        assert not unexpected and all(key.startswith("intent.") for key in missing), missing
        log.info("weights start from %s; the intent round starts afresh", path)
        return
    module.policy.load_state_dict(payload["state_dict"])
    log.info("weights start from %s", path)


def _plain(value):
    """Lists and tuples compare alike (configs give lists, build dicts may hold tuples)."""
    return list(value) if isinstance(value, (list, tuple)) else value


def finished(out_dir: str | Path, max_epochs: int) -> bool:
    """The run in ``out_dir`` already trained ``max_epochs`` epochs and exported its policy."""
    summary = Path(out_dir) / "run.json"
    if not summary.is_file() or not (Path(out_dir) / "policy.pt").is_file():
        return False
    return json.loads(summary.read_text()).get("epochs", 0) >= max_epochs


def fit(
    trainer: Trainer,
    module: ImitationModule,
    datamodule: ImitationDataModule,
    out_dir: str | Path,
    ckpt_path: str | None = None,
) -> dict:
    """Train; write ``<out_dir>/policy.pt`` (best by validation success rate) and ``run.json``."""
    out_dir = Path(out_dir)
    started = time.perf_counter()
    trainer.fit(module, datamodule=datamodule, ckpt_path=ckpt_path)
    checkpoint = trainer.checkpoint_callback
    best = Path(checkpoint.best_model_path) if checkpoint and checkpoint.best_model_path else None
    payload = read_policy_payload(best) if best else module.policy_payload()
    metrics = {
        k: None if torch.isnan(v) else float(v)
        for k, v in trainer.callback_metrics.items()
        if isinstance(v, torch.Tensor) and v.numel() == 1
    }
    summary = {
        # relative to the run folder: the run's files name no machine's paths
        "best_checkpoint": os.path.relpath(best, out_dir) if best else None,
        "best_val_score": float(checkpoint.best_model_score)
        if checkpoint and checkpoint.best_model_score is not None
        else None,
        "best_val_success_rate": _best_success_rate(trainer),
        "epochs": trainer.current_epoch,
        "train_time_s": round(time.perf_counter() - started, 1),
        "final_metrics": metrics,
        "thetas": module.policy.thetas(),
    }
    if not trainer.is_global_zero:  # DDP: one process writes the run's files
        return summary
    save_policy_file(
        out_dir / "policy.pt",
        payload["build"],
        payload["state_dict"],
        payload["world"],
        {"training": summary, "execution": payload.get("execution")},
    )
    atomic_write_text(out_dir / "run.json", json.dumps(summary, indent=2) + "\n")
    log.info(
        "run %s: best val success rate %s at %s; policy -> %s",
        out_dir,
        summary["best_val_success_rate"],
        best,
        out_dir / "policy.pt",
    )
    return summary


def _best_success_rate(trainer: Trainer) -> float | None:
    """The validation success rate of the checkpoint chosen by ``val/score``."""
    from tokf.training.callbacks import RolloutValidation

    for callback in trainer.callbacks:
        if isinstance(callback, RolloutValidation):
            return callback.best_success_rate()
    return None
