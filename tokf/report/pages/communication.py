"""The communication page (``communication.md``): the communication studies, each GNN family
against CNN-only over training seeds (:mod:`tokf.report.communication`)."""

from __future__ import annotations

import logging
from pathlib import Path

import pandas as pd

from tokf.report import communication
from tokf.report.communication import (
    DENSE_STUDY,
    MAZES_STUDY,
    CommunicationStudy,
)
from tokf.report.pages import Inputs, Page, Section
from tokf.report.tables import frame_markdown, table_files

log = logging.getLogger(__name__)


def communication_section_of(
    study: CommunicationStudy,
    measured: pd.DataFrame,
    sources: list[str],
    committed: Path | None,
) -> Section | None:
    """A communication study's section from per-run rows measured here
    (:func:`communication.per_run`) and the committed table (``committed``): a row measured
    here replaces its committed row."""
    sources = list(sources)
    rows = None
    if committed is not None and Path(committed).is_file():
        rows = pd.read_csv(committed)
        sources.append(f"the committed table `{committed}`")
    per_run = communication.joined(measured, rows)
    if per_run.empty:
        return None
    per_run = per_run.sort_values(["robots", "family", "seed"], ignore_index=True)
    summary = communication.over_seeds(per_run)
    table = communication.table(summary)
    executions = sorted(summary["execution"].unique())
    under = f" under `{executions[0]}`" if len(executions) == 1 else ""
    variants = "".join(" " + line for line in communication.variant_sentences(per_run["family"]))
    return Section(
        f"## {study.heading}\n\n"
        f"`tokf-train --config-dir sweeps --config-name {study.name}`, then "
        f"`{study.name}_eval`: TOKF-GraphSAGE, GraphSAGE, GNN-GSO and GATv2 (attention; K = 3) "
        f"against CNN-only, {study.setting}{under}.{variants} "
        "Per cell: success rate / flowtime over the lower bound / flowtime against the same "
        "execution without learning (per case, on the cases both solved), mean ± standard "
        "deviation over seeds (number of seeds). A difference counts only beyond twice its "
        f"standard error over seeds. From {' and '.join(sources)}.\n\n"
        + frame_markdown(table, "s")
        + "\n\n"
        + "\n".join(communication.verdict_lines(summary))
        + "\n",
        files={
            **table_files(per_run.set_index("family"), f"{study.name}_per_run"),
            **table_files(table, study.name, "s"),
        },
    )


def study_section(inputs: Inputs, study: CommunicationStudy, counterparts: str) -> Section | None:
    """``study``'s section: each GNN family against CNN-only over training seeds (a family's
    variant, ``communication.VARIANTS``, against the family without it), and each against the
    same execution without learning, its rows in ``<eval_dir>/<counterparts>``
    (:mod:`tokf.report.communication`); the runs evaluated here join the committed rows
    (``inputs.committed_runs``)."""
    committed = inputs.committed_runs(study)
    runs = inputs.evaluations(study.name)
    if runs.empty:
        return communication_section_of(study, pd.DataFrame(), [], committed)
    measured = communication.per_run(runs, inputs.evaluations(counterparts))
    sources = [f"evaluations under `{inputs.eval_dir / study.name}`"]
    return communication_section_of(study, measured, sources, committed)


def communication_section(inputs: Inputs) -> Section | None:
    """Communication at density, in open crowds (``sweeps/comm_dense.yaml``), beside
    sweeps/dense.yaml's no-learning rows."""
    return study_section(inputs, DENSE_STUDY, inputs.dense_data)


def communication_mazes_section(inputs: Inputs) -> Section | None:
    """Communication in crowded mazes (``sweeps/comm_mazes.yaml``), its no-learning row beside
    the runs."""
    return study_section(inputs, MAZES_STUDY, MAZES_STUDY.name)


PAGE = Page(
    "communication.md",
    "Communication",
    "the communication studies: each GNN family against CNN-only over training seeds, at "
    "density and in crowded mazes",
    ((communication_section, None), (communication_mazes_section, None)),
)
