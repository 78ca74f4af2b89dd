"""Benchmark suites the field reads: POGEMA's public episodes, MovingAI's scenarios and the
League of Robot Runners' floors.

A suite is data plus a protocol, declared in ``conf/suite/<name>.yaml`` (``kind: pogema``,
``kind: movingai`` or ``kind: lorr``): adding one is a config, not code. :func:`evaluate_suite`
runs one policy (with its execution) over a suite and writes the usual evaluation files plus
``suite.csv`` and ``suite.md``, the suite's own table beside the published or baseline rows. A
POGEMA suite with ``on_target: restart`` is lifelong (``conf/suite/pogema_lmapf_*.yaml``): judged
on throughput, its summary has ``throughput`` and ``cases`` and no success rate.
"""

from __future__ import annotations

from pathlib import Path

SUITE_KINDS = ("pogema", "movingai", "lorr")


def suite_from_config(cls, config: dict):
    """A suite dataclass from its ``conf/suite`` mapping; unknown keys are an error naming them."""
    config = dict(config)
    config.pop("kind", None)
    unknown = set(config) - set(cls.__dataclass_fields__)
    if unknown:
        raise ValueError(f"suite {config.get('name')}: unknown keys {sorted(unknown)}")
    return cls(**config)


def evaluate_suite(policy: str, loaded, suite: dict, out_dir: str | Path, **options) -> dict:
    """Dispatch on ``suite["kind"]``: :func:`tokf.suites.pogema.evaluate_pogema`,
    :func:`tokf.suites.movingai.evaluate_movingai` or :func:`tokf.suites.lorr.evaluate_lorr`."""
    kind = suite.get("kind")
    if kind == "pogema":
        from tokf.suites.pogema import evaluate_pogema

        return evaluate_pogema(policy, loaded, suite, out_dir, **options)
    if kind == "movingai":
        from tokf.suites.movingai import evaluate_movingai

        if options.get("resume"):
            raise ValueError(f"suite {suite.get('name')}: resume reads back lifelong suites only")

        return evaluate_movingai(policy, loaded, suite, out_dir, **options)
    if kind == "lorr":
        from tokf.suites.lorr import evaluate_lorr

        return evaluate_lorr(policy, loaded, suite, out_dir, **options)
    raise ValueError(
        f"suite {suite.get('name')!r}: kind must be one of {SUITE_KINDS}, got {kind!r}"
    )
