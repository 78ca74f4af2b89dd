"""The learning page (``learning.md``): each learned planner beside the same execution without
learning and beside its network alone (:mod:`tokf.report.learning`)."""

from __future__ import annotations

import logging

from tokf.report import learning
from tokf.report.communication import (
    COMMUNICATION_STUDIES,
)
from tokf.report.pages import Inputs, Page, Section

log = logging.getLogger(__name__)


def learning_section(inputs: Inputs) -> Section | None:
    """Each learned planner against the same execution without learning (PIBT's distances as
    the ranking) and against its network alone, per set of cases and number of robots, on
    every evaluation under ``eval_dir`` (:mod:`tokf.report.learning`)."""
    # The communication studies' seeded runs have their own sections (seed means, not runs).
    studies = {study.name for study in COMMUNICATION_STUDIES}
    evaluations = [
        e
        for e in learning.load_evaluations(inputs.eval_dir)
        if e.folder.relative_to(inputs.eval_dir).parts[0] not in studies
    ]
    table, notes = learning.comparison(evaluations)
    if table.empty:
        return None
    return Section(
        "## Learning vs no learning\n\n"
        "Each learned planner beside the same execution fed PIBT's BFS distances instead of "
        "the network's scores (*no learning*: `policy=pibt execution=<the planner's>`; "
        "`no_learning` is that under the best model's execution) and beside its *network "
        "alone* (the same model under argmax and the naive shield, `execution=paper`). "
        "Counterparts are matched by what ran: the same cases, number of robots and "
        "execution. Learned − no learning is paired over the cases both ran (per case, "
        "success minus success; ± its standard error sd/√n); the verdict counts a "
        "difference only beyond twice its standard error. The cost (flowtime, POGEMA's sum "
        "of costs) is compared per case on the cases both solved, as learned / no learning "
        "− 1 (± its standard error; the number of those cases in brackets). Counterparts not "
        'run are under "Not on this page" with their commands. How settings are chosen '
        "without the test episodes: `docs/selection.md`.\n\n" + learning.markdown(table) + "\n",
        files={"learning_vs_no_learning.csv": table.to_csv(index=False)},
        notes=notes,
    )


PAGE = Page(
    "learning.md",
    "Learning vs no learning",
    "each learned planner beside the same execution without learning and beside its network "
    "alone, per set of cases and team size, paired per case",
    ((learning_section, "learning vs no learning: no learned planner under {inputs.eval_dir}"),),
)
