"""The loader of expert steps, and the MovingAI export/import of a split."""

from __future__ import annotations

import numpy as np

from tokf.data.dataset import case_steps, load_split
from tokf.data.export import export_movingai, import_movingai
from tokf.world import Simulator, communication_graph, field_of_view
from tokf.world.grid import actions_between


def test_actions_between_known_moves():
    before = np.array([[5, 5], [5, 5], [5, 5], [5, 5], [5, 5]])
    after = np.array([[4, 5], [5, 4], [6, 5], [5, 6], [5, 5]])
    assert actions_between(before, after).tolist() == [0, 1, 2, 3, 4]


def test_expert_actions_replay_the_expert_plan(smoke_dataset):
    cases = load_split(smoke_dataset, "train")
    for case in range(len(cases)):
        steps = case_steps(cases, case)
        simulator = Simulator(cases.obstacles(case), cases.starts[case], cases.goals[case])
        for t in range(len(steps)):
            executed = simulator.step(steps.actions[t][None])
            assert np.array_equal(executed[0], steps.actions[t])  # nothing to shield
        assert np.array_equal(simulator.trajectory()[:, 0], cases.joint_path(case))
        assert simulator.on_goal().all() and simulator.shielded_moves.sum() == 0


def test_steps_match_the_world_at_every_step(smoke_dataset):
    cases = load_split(smoke_dataset, "valid")
    steps = case_steps(cases, 0, obs_radius=4, comm_radius=5.0)
    path = cases.joint_path(0)
    assert steps.observations.shape == (cases.makespan[0], cases.num_agents, 3, 9, 9)
    for t in (0, len(steps) // 2, len(steps) - 1):
        expected_fov = field_of_view(cases.obstacles(0), path[t][None], cases.goals[0][None], 4)
        assert np.array_equal(steps.observations[t], expected_fov[0])
        graph = steps.step_graph(t)
        expected = communication_graph(path[t], cases.goals[0], 5.0)
        assert np.array_equal(graph.edge_index, expected.edge_index)
        assert np.array_equal(graph.towards, expected.towards)
        assert np.array_equal(graph.displacement, expected.displacement)


def test_movingai_export_round_trip(smoke_dataset, tmp_path):
    out = export_movingai(smoke_dataset, tmp_path / "movingai", splits=["test"])
    instances = import_movingai(str(out / "test" / "*.scen"))
    cases = load_split(smoke_dataset, "test")
    assert len(instances) == len(cases)
    for case, instance in enumerate(instances):
        assert instance.name == cases.case_id(case)
        assert np.array_equal(instance.grid.obstacles, cases.obstacles(case))
        assert np.array_equal(instance.starts, cases.starts[case])
        assert np.array_equal(instance.goals, cases.goals[case])


def test_a_batch_of_stored_steps_is_each_step_as_the_world_sees_it(smoke_dataset):
    # The training store's batches carry every edge's towards flag and displacement p_j - p_i
    # (the intent round reads the latter), step by step as the world's graph has them.
    from tokf.data.steps import ExpertStepStore

    cases = load_split(smoke_dataset, "valid")
    store = ExpertStepStore.from_cases(cases, obs_radius=4, comm_radius=5.0)
    chosen = [len(store) - 1, 0, 3]
    batch = store[chosen]
    assert batch.num_edges > 0
    num_agents = cases.num_agents
    offsets = np.cumsum([0, *(len(case_steps(cases, c)) for c in range(len(cases)))])
    for position, step in enumerate(chosen):
        case = int(np.searchsorted(offsets, step, side="right")) - 1
        t = step - offsets[case]
        expected = communication_graph(cases.joint_path(case)[t], cases.goals[case], 5.0)
        lo, hi = position * num_agents, (position + 1) * num_agents
        mine = (batch.edge_index[1] >= lo) & (batch.edge_index[1] < hi)
        assert np.array_equal(batch.edge_index[:, mine].numpy() - lo, expected.edge_index)
        assert np.array_equal(batch.towards[mine].numpy(), expected.towards)
        assert np.array_equal(batch.displacement[mine].numpy(), expected.displacement)


def test_a_datasets_cases_say_what_is_proved_of_their_references(smoke_dataset, tmp_path):
    from support import data_config

    from tokf.data.generate import generate_dataset
    from tokf.data.spec import DatasetSpec
    from tokf.rollout.evaluate import eval_cases

    # CBS's plans (data=smoke): proved optimal
    optimal = eval_cases(load_split(smoke_dataset, "test"))
    assert all(c.reference_optimal and c.reference_bound == 1.0 for c in optimal)
    # ECBS's and LaCAM's: the least of the solver's bound and the ratio to the shortest paths'
    for solver, guarantee in (("ecbs", 1.1), ("lacam", float("inf"))):
        config = data_config("smoke", [f"data.solver.name={solver}"])
        generate_dataset(DatasetSpec.from_dict(config), tmp_path / solver, progress=False)
        cases = load_split(tmp_path / solver, "train")
        assert cases.suboptimality_bound is not None and not cases.optimal.any()
        assert cases.subset(slice(0, 2)).suboptimality_bound.shape == (2,)
        for case in eval_cases(cases):
            ratio = case.flowtime_opt / case.flowtime_lower_bound
            assert case.reference_bound == min(ratio, guarantee) >= 1.0
            assert case.reference_optimal == (case.reference_bound == 1.0)
            assert case.reference_guarantee == float(np.float32(guarantee))
