"""The POGEMA suites: a tokf policy, with its execution, on POGEMA's public episodes, inside
POGEMA 1.4.0.

POGEMA runs in a virtual environment of its own (:mod:`~tokf.suites.pogema.environment`;
``python -m tokf.suites.pogema setup [--venv DIR]``, or created on first use) as a subprocess,
:mod:`~tokf.suites.pogema.server`, which creates and steps the environments;
:mod:`~tokf.suites.pogema.process` is tokf's end of that protocol. tokf decides the moves and
checks POGEMA's (:mod:`~tokf.suites.pogema.runner`), recomputes POGEMA's metrics
(:mod:`~tokf.suites.pogema.metrics`) and tables them beside the published rows
(:mod:`~tokf.suites.pogema.tables`). ``simulator: tokf`` steps POGEMA's cached episodes
(:mod:`~tokf.suites.pogema.episodes`) in tokf's own world (:mod:`~tokf.suites.pogema.world`).
A suite is declared in ``conf/suite/pogema_*.yaml`` (:class:`PogemaSuite`); one with
``on_target: restart`` is POGEMA's lifelong track (``conf/suite/pogema_lmapf_*.yaml``), run and
checked by :mod:`~tokf.suites.pogema.lifelong` and judged on throughput.
"""

from tokf.suites.pogema.environment import (
    POGEMA_VERSION,
    PogemaError,
    default_venv,
    pogema_python,
    setup_pogema,
)
from tokf.suites.pogema.episodes import episode_key, pogema_episodes
from tokf.suites.pogema.lifelong import (
    LifelongResult,
    evaluate_lmapf,
    run_lifelong_suite,
    run_lifelong_team,
)
from tokf.suites.pogema.metrics import (
    LIFELONG_METRICS,
    METRICS,
    lifelong_metrics,
    lifelong_metrics_match,
    metrics_match,
    pogema_metrics,
)
from tokf.suites.pogema.process import FROM_POGEMA, TO_POGEMA, PogemaProcess
from tokf.suites.pogema.runner import EpisodeResult, evaluate_pogema, run_suite, run_team
from tokf.suites.pogema.suite import SIMULATORS, TASKS, PogemaSuite, marked_tasks
from tokf.suites.pogema.tables import (
    comparison_markdown,
    comparison_rows,
    published_rows,
    suite_metrics,
)
from tokf.suites.pogema.world import TokfWorld

__all__ = [
    "FROM_POGEMA",
    "LIFELONG_METRICS",
    "METRICS",
    "POGEMA_VERSION",
    "SIMULATORS",
    "TASKS",
    "TO_POGEMA",
    "EpisodeResult",
    "LifelongResult",
    "PogemaError",
    "PogemaProcess",
    "PogemaSuite",
    "TokfWorld",
    "comparison_markdown",
    "comparison_rows",
    "default_venv",
    "episode_key",
    "evaluate_lmapf",
    "evaluate_pogema",
    "lifelong_metrics",
    "lifelong_metrics_match",
    "marked_tasks",
    "metrics_match",
    "pogema_episodes",
    "pogema_metrics",
    "pogema_python",
    "published_rows",
    "run_lifelong_suite",
    "run_lifelong_team",
    "run_suite",
    "run_team",
    "setup_pogema",
    "suite_metrics",
]
