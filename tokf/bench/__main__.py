"""Benchmarks: ``python -m tokf.bench SUITE [options]``, SUITE one of :data:`SUITES`.

They print medians and ratios measured side by side in one run; none of them is a test.
"""

from __future__ import annotations

import importlib
import logging
import sys

SUITES = (
    "world",
    "expert",
    "lacam",
    "data",
    "train",
    "rollout",
    "scale",
    "onboard",
    "lifelong",
    "lifelong_scale",
    "lorr",
    "view",
)


def main() -> None:
    if len(sys.argv) < 2 or sys.argv[1] not in SUITES:
        sys.exit(f"usage: python -m tokf.bench {{{'|'.join(SUITES)}}} [options]")
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    importlib.import_module(f"tokf.bench.{sys.argv[1]}").main(sys.argv[2:])


if __name__ == "__main__":
    main()
