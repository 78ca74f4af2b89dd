"""Print a dataset's splits and draw a few of its cases: ``python -m tokf.data.show DIR``."""

from __future__ import annotations

import argparse

import numpy as np

from tokf.data.dataset import load_split, read_manifest


def describe(dataset_dir: str) -> str:
    """One line per split: cases, agents, map size, makespan and sum of costs, solvers."""
    manifest = read_manifest(dataset_dir)
    lines = [
        f"dataset {manifest['name']} (seed {manifest['seed']}, complete: "
        f"{manifest['complete']}) at {dataset_dir}"
    ]
    for split in manifest["splits"]:
        cases = load_split(dataset_dir, split)
        lower = np.array([cases.instance(c).lower_bounds().sum() for c in range(len(cases))])
        lines.append(
            f"  {split:<12} {len(cases):6d} cases  {cases.num_agents:3d} agents  "
            f"{cases.maps.shape[1]}x{cases.maps.shape[2]}  makespan median "
            f"{np.median(cases.makespan):.0f}  sum of costs / lower bound "
            f"{np.mean(cases.sum_of_costs / np.maximum(lower, 1)):.3f}  "
            f"optimal {cases.optimal.mean():.0%}"
        )
    stats = manifest["solver_stats"]
    lines.append(
        f"  solver: {stats['replaced_after_budget']} draws replaced after the budget, "
        f"{stats['solved_by_fallback']} solved by the fallback, runtime "
        + ", ".join(f"{k} {v * 1000:.1f} ms" for k, v in stats["runtime_s"].items())
    )
    return "\n".join(lines)


def draw_case(dataset_dir: str, split: str, case: int) -> str:
    """ASCII picture: ``@`` obstacle, ``A``.. starts, ``a``.. goals (first 26 agents)."""
    cases = load_split(dataset_dir, split)
    rows = [list(row) for row in np.where(cases.obstacles(case), "@", ".")]
    for agent, ((sr, sc), (gr, gc)) in enumerate(zip(cases.starts[case], cases.goals[case])):
        if agent < 26:
            rows[gr][gc] = chr(ord("a") + agent)
            rows[sr][sc] = chr(ord("A") + agent)
    header = (
        f"{cases.case_id(case)}: {cases.num_agents} agents, solver "
        f"{cases.solver_name(case)}, sum of costs {cases.sum_of_costs[case]}, "
        f"makespan {cases.makespan[case]}"
    )
    return "\n".join([header, *("".join(r) for r in rows)])


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("dataset_dir")
    parser.add_argument("--split", default="test")
    parser.add_argument("--cases", type=int, default=2, help="how many cases to draw")
    args = parser.parse_args(argv)
    print(describe(args.dataset_dir))
    for case in range(args.cases):
        print()
        print(draw_case(args.dataset_dir, args.split, case))


if __name__ == "__main__":
    main()
