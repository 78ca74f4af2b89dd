"""Execution: action selection and shields, the PIBT baseline, Li's protocol in the rollout."""

from __future__ import annotations

import numpy as np
import pytest
from omegaconf import OmegaConf
from support import REPO, random_cases

from tokf.rollout.evaluate import horizon
from tokf.rollout.execution import Execution, ScoredPolicy, preset, preset_names
from tokf.rollout.policy import load_policy
from tokf.rollout.rollout import rollout
from tokf.world import IDLE, GridMap, check_paths

EXECUTIONS = [
    {"action_selection": "argmax", "shield": "naive"},
    {"action_selection": "sample", "shield": "naive"},
    {"action_selection": "argmax", "shield": "pibt"},
    {"action_selection": "sample", "shield": "pibt"},
    {"action_selection": "argmax", "shield": "pibt", "stuck_steps": 3, "temperature": 3.0},
    {"action_selection": "sample", "shield": "pibt", "hold_goal": True},
    {"action_selection": "sample", "shield": "pibt", "give_way": True},
    {"action_selection": "argmax", "shield": "pibt", "give_way": True, "stuck_steps": 3},
    {"action_selection": "argmax", "shield": "pibt", "swap": True},
    {"action_selection": "sample", "shield": "pibt", "swap": True, "give_way": True},
    {"action_selection": "argmax", "shield": "pibt", "swap": True, "make_way": True},
    {
        "action_selection": "sample",
        "shield": "naive",
        "stuck_steps": 2,
        "stuck_ranking": "distance",
    },
    {
        "action_selection": "sample",
        "shield": "pibt",
        "swap": True,
        "make_way": True,
        "give_way": True,
        "stuck_steps": 2,
        "stuck_ranking": "distance",
    },
    {
        "action_selection": "argmax",
        "shield": "pibt",
        "swap": True,
        "make_way": True,
        "give_way": True,
        "stuck_steps": 2,
        "stuck_ranking": "distance",
        "stuck_until_goal": True,
    },
    {
        "action_selection": "argmax",
        "shield": "pibt",
        "swap": True,
        "make_way": True,
        "give_way": True,
        "repair_after": 2,
    },
    {"action_selection": "sample", "shield": "pibt", "give_way": True, "progress_priority": 2.0},
]


class FixedScores(ScoredPolicy):
    """Every agent scores the actions the same way, whatever it sees."""

    def __init__(self, scores, execution: Execution) -> None:
        self.scores, self.execution = np.asarray(scores, dtype=float), execution

    def _prepare(self, obstacles, goals) -> None:
        pass

    def _scores(self, positions):
        return np.broadcast_to(self.scores, (*positions.shape[:2], 5))


@pytest.fixture(scope="module")
def hydra_execution():
    """``name -> the execution node tokf-evaluate composes for execution=<name>``."""
    from hydra import compose, initialize_config_dir

    with initialize_config_dir(str(REPO / "conf"), version_base="1.3"):

        def composed(name: str) -> dict:
            cfg = compose("evaluate", [f"execution={name}", "policy=pibt", "out_dir=x"])
            return OmegaConf.to_container(cfg.execution)

        yield composed


def test_every_preset_composes_in_hydra_as_the_python_api_reads_it(hydra_execution) -> None:
    names = preset_names()
    assert "default" in names and len(names) > 10
    for name in names:
        composed = hydra_execution(name)
        # Every key is there (null: the policy file's), so one-key overrides compose.
        assert set(composed) == set(Execution.__dataclass_fields__) - {"seed"}, name
        settings = {k: v for k, v in composed.items() if v is not None}
        assert settings == preset(name), name
        Execution.from_dict(settings)  # a valid execution
    assert preset("default") == {}


def test_presets_set_only_what_they_change() -> None:
    lines = []
    for name in preset_names():
        text = (REPO / "conf" / "execution" / f"{name}.yaml").read_text().splitlines()
        lines.append(sum(1 for line in text if line and not line.startswith(("#", "defaults"))))
    assert np.mean(lines) <= 4, lines


def test_an_execution_is_changed_one_way_from_every_kind_of_spec() -> None:
    base = Execution(action_selection="sample", shield="pibt", temperature=2.0)
    assert base.override(None) == base
    naive = Execution(action_selection="sample", temperature=2.0)
    assert base.override({"shield": "naive", "swap": None}) == naive
    assert base.override("pibt") == Execution(shield="pibt")  # a preset: a whole execution
    whole = Execution(hold_goal=True)
    assert base.override(whole) == whole
    with pytest.raises(ValueError, match=r"unknown execution keys \['shiled'\]"):
        base.override({"shiled": "pibt"})
    with pytest.raises(ValueError, match="no execution preset 'pibt_fast'"):
        base.override("pibt_fast")
    with pytest.raises(TypeError, match="an execution is"):
        base.override(3)


def test_bad_execution_settings_name_the_problem() -> None:
    with pytest.raises(ValueError, match="shield"):
        Execution(shield="magic")
    with pytest.raises(ValueError, match="action_selection"):
        Execution(action_selection="best")
    with pytest.raises(ValueError, match="temperature"):
        Execution(temperature=0)
    with pytest.raises(ValueError, match="unknown execution keys"):
        Execution.from_dict({"shiled": "pibt"})
    with pytest.raises(ValueError, match="stuck_steps"):
        Execution(stuck_steps=-1)
    for option in ("give_way", "swap"):
        with pytest.raises(ValueError, match="shield='pibt'"):
            Execution(shield="naive", **{option: True})
    with pytest.raises(ValueError, match="make_way is an option of swap"):
        Execution(shield="pibt", make_way=True)
    with pytest.raises(ValueError, match="distance_weight"):
        Execution(distance_weight=-1)
    with pytest.raises(ValueError, match="repair_after must be >= 0"):
        Execution(shield="pibt", repair_after=-1)
    with pytest.raises(ValueError, match="repair_after is an option of shield='pibt'"):
        Execution(shield="naive", repair_after=8)


class Oscillate(ScoredPolicy):
    """One agent that wants down on even rows and up on odd ones: argmax loops for ever."""

    def __init__(self, execution: Execution) -> None:
        self.execution = execution

    def _prepare(self, obstacles, goals) -> None:
        pass

    def _scores(self, positions):
        down = positions[..., 0] % 2 == 0
        scores = np.zeros((*positions.shape[:2], 5))
        scores[..., 2] = np.where(down, 2.0, 0.0)  # down
        scores[..., 0] = np.where(down, 0.0, 2.0)  # up
        return scores


def test_a_looping_robot_samples_its_way_out_and_only_then() -> None:
    obstacles = np.zeros((1, 9, 9), dtype=bool)
    starts, goals = np.array([[[4, 4]]]), np.array([[[0, 0]]])
    looped = {}
    for stuck_steps in (0, 3):
        policy = Oscillate(Execution(shield="pibt", stuck_steps=stuck_steps, temperature=3.0))
        (outcome,) = rollout(policy, obstacles, starts, goals, np.array([60]))
        cells = {tuple(cell) for cell in outcome.paths[0].tolist()}
        looped[stuck_steps] = cells
    assert looped[0] == {(4, 4), (5, 4)}  # argmax alone: down, up, down, up ...
    assert len(looped[3]) > 2  # sampled once it had gone round for 3 steps
    # Its first moves are still the argmax's: the loop has to be seen first.
    policy = Oscillate(Execution(shield="pibt", stuck_steps=3, temperature=3.0))
    (outcome,) = rollout(policy, obstacles, starts, goals, np.array([3]))
    assert outcome.paths[0].tolist() == [[4, 4], [5, 4], [4, 4], [5, 4]]


def test_a_looping_robot_can_rank_by_its_distance_instead() -> None:
    obstacles = np.zeros((1, 9, 9), dtype=bool)
    starts, goals = np.array([[[4, 4]]]), np.array([[[0, 0]]])
    execution = Execution(shield="pibt", stuck_steps=3, stuck_ranking="distance")
    (outcome,) = rollout(Oscillate(execution), obstacles, starts, goals, np.array([60]))
    # It loops until it has gone round for 3 steps, then each greedy step takes it closer
    # (the loop it falls back into is one row or column nearer): it gets home.
    assert outcome.paths[0][:4].tolist() == [[4, 4], [5, 4], [4, 4], [5, 4]]
    assert outcome.success
    with pytest.raises(ValueError, match="stuck_ranking must be one of"):
        Execution(stuck_steps=3, stuck_ranking="random")
    with pytest.raises(ValueError, match="needs stuck_ranking='distance'"):
        Execution(action_selection="sample", stuck_steps=3)
    Execution(action_selection="sample", stuck_steps=3, stuck_ranking="distance")


def test_until_goal_a_robot_found_looping_keeps_the_greedy_ranking_till_home() -> None:
    obstacles = np.zeros((1, 9, 9), dtype=bool)
    starts, goals = np.array([[[4, 4]]]), np.array([[[0, 0]]])
    arrival = {}
    for until_goal in (False, True):
        execution = Execution(
            shield="pibt", stuck_steps=3, stuck_ranking="distance", stuck_until_goal=until_goal
        )
        (outcome,) = rollout(Oscillate(execution), obstacles, starts, goals, np.array([60]))
        assert outcome.success
        path = outcome.paths[0]
        assert path[:4].tolist() == [[4, 4], [5, 4], [4, 4], [5, 4]]  # the loop is seen first
        arrival[until_goal] = len(path) - 1
    # Found looping at (5, 4) after 3 steps, then only greedy steps: 5 + 4 more to (0, 0).
    assert arrival[True] == 3 + 9
    assert arrival[False] > arrival[True]  # stepping back to its own ranking, it loops again
    with pytest.raises(ValueError, match="stuck_until_goal is an option of stuck_steps"):
        Execution(shield="pibt", stuck_until_goal=True)


def test_the_distance_weight_trades_the_policys_preference_against_the_distance() -> None:
    """A robot at (4, 4), goal (0, 4): up leads one step closer, right one step further. The
    policy prefers right by a log-probability margin of 2: ranked first while 2 w < 2, overruled
    beyond; with a large w every robot heads home, whatever the scores."""
    obstacles = np.zeros((1, 9, 9), dtype=bool)
    starts, goals = np.array([[[4, 4]]]), np.array([[[0, 4]]])
    scores = [0.0, 0.0, 0.0, 2.0, 0.0]  # up, left, down, right, idle
    for weight, first in ((0.0, 3), (0.5, 3), (1.5, 0), (50.0, 0)):
        policy = FixedScores(scores, Execution(shield="pibt", distance_weight=weight))
        policy.reset(obstacles, goals)
        assert policy.act(starts).tolist() == [[first]], weight
    obstacles, starts, goals = random_cases(3, num_agents=8, size=10)
    policy = FixedScores([0.0, 0.0, 0.0, 0.0, 5.0], Execution(shield="pibt", distance_weight=50))
    outcomes = rollout(policy, obstacles, starts, goals, np.full(3, 60))
    assert all(outcome.success for outcome in outcomes)  # idle preferred, yet they go home
    assert "distance x50" in Execution(shield="pibt", distance_weight=50).label()
    # PIBT's scores are the distances: the bias changes none of its moves.
    plain = rollout(load_policy("pibt"), obstacles, starts, goals, np.full(3, 60))
    biased = rollout(load_policy("pibt", "pibt_distance"), obstacles, starts, goals, np.full(3, 60))
    assert all(np.array_equal(a.paths, b.paths) for a, b in zip(plain, biased))


def test_hold_goal_keeps_a_robot_home_unless_pushed() -> None:
    obstacles = np.zeros((1, 3, 3), dtype=bool)
    goals = np.array([[[1, 1]]])
    wander = FixedScores([0, 0, 3, 1, 0], Execution(shield="pibt"))  # wants down, always
    held = FixedScores([0, 0, 3, 1, 0], Execution(shield="pibt", hold_goal=True))
    for policy, moves in ((wander, True), (held, False)):
        policy.reset(obstacles, goals)
        action = policy.act(np.array([[[1, 1]]]))
        assert (action[0, 0] != IDLE) == moves


def test_a_pushed_robot_gives_way_rather_than_stepping_onto_its_pushers_goal() -> None:
    from tokf.world.pibt import pibt_case

    # A (cell 0, first to decide) wants cell 1, where B stands; B prefers cell 2, A's goal,
    # then cell 3, then staying.
    candidates = [[(4, 1), (IDLE, 0)], [(1, 2), (2, 3), (IDLE, 1)]]
    assert pibt_case(candidates, [0, 1], [0, 1]) == [4, 1]  # B onto A's goal
    assert pibt_case(candidates, [0, 1], [0, 1], avoid=[2, 7]) == [4, 2]  # B aside
    # Only pushed robots give way: B deciding on its own still takes its first choice, and
    # a pushed robot with nowhere else to go still uses the pusher's goal.
    assert pibt_case(candidates, [0, 1], [1, 0], avoid=[2, 7])[1] == 1
    cornered = [[(4, 1), (IDLE, 0)], [(1, 2), (IDLE, 1)]]
    assert pibt_case(cornered, [0, 1], [0, 1], avoid=[2, 7]) == [4, 1]


# A corridor one cell wide with its only junction at column 3 (a pocket below it). A starts
# at column 2 with its goal at the closed end (column 0); B at column 1 with its goal at the
# open end (column 4): they must pass, and only at the junction behind A.
CORRIDOR = ".....\n###.#"


@pytest.mark.parametrize("a_first", [True, False])
def test_swap_lets_two_robots_pass_in_a_corridor(a_first: bool) -> None:
    obstacles = GridMap.from_rows(CORRIDOR).obstacles[None]
    starts, goals = np.array([[0, 2], [0, 1]]), np.array([[0, 0], [0, 4]])
    order = [0, 1] if a_first else [1, 0]  # who gets the higher tie-break
    starts, goals = starts[order][None], goals[order][None]
    outcomes = {
        swap: rollout(load_policy("pibt", {"swap": swap}), obstacles, starts, goals, [40])[0]
        for swap in (False, True)
    }
    assert outcomes[True].success
    assert check_paths(obstacles[0], starts[0], goals[0], outcomes[True].paths) == []
    if a_first:
        # Plain PIBT: A pushes B into the dead end and both wait there for ever (A keeps the
        # higher priority: neither ever reaches its goal). With swap A backs up to the
        # junction, pulling B, and lets it by.
        assert not outcomes[False].success
        assert outcomes[False].agents_on_goal == 0


# A junction at column 1 (pockets above and below it), a dead-end corridor east of it. A
# comes from the west with its goal at the corridor's end; B stands on its goal, the cell
# just inside the corridor: B must leave by the junction's pocket for A to pass.
JUNCTION = "#.###\n.....\n#.###"


def test_make_way_ends_swaps_loop_at_a_junction() -> None:
    obstacles = GridMap.from_rows(JUNCTION).obstacles[None]
    starts, goals = np.array([[[1, 0], [1, 2]]]), np.array([[[1, 4], [1, 2]]])
    plain, swapped, made_way = (
        rollout(load_policy("pibt", options), obstacles, starts, goals, [40])[0]
        for options in ({}, {"swap": True}, {"swap": True, "make_way": True})
    )
    # Plain PIBT pushes B down the corridor ahead of A: B never gets home. Swap backs A out,
    # pulling B to the junction; A pushes B again and B's best cell is its goal, back in
    # the corridor: the two go out and in for ever.
    assert not plain.success and not swapped.success
    assert swapped.paths[0][-10:, 1].max() <= 1  # A never gets past the junction
    assert {tuple(cell) for cell in swapped.paths[1][-10:].tolist()} == {(1, 1), (1, 2)}
    # Make way: pushed at the junction, B steps into a pocket, A passes, B goes home.
    assert made_way.success
    assert made_way.steps <= 8
    assert check_paths(obstacles[0], starts[0], goals[0], made_way.paths) == []


def test_make_way_is_an_option_of_swap_in_the_pibt_step() -> None:
    from tokf.world.pibt import pibt_case

    with pytest.raises(ValueError, match="make_way"):
        pibt_case([[(IDLE, 0)]], [0], [0], make_way=True)


def test_sampling_follows_the_softmax_and_is_seeded_per_case() -> None:
    maps, starts, goals = random_cases(batch=3, num_agents=4, size=20)
    logits = np.log([0.6, 0.3, 0.1, 1e-9, 1e-9])
    policy = FixedScores(logits, Execution(action_selection="sample", seed=5))
    policy.reset(maps, goals)
    draws = np.concatenate([policy.act(starts).ravel() for _ in range(400)])
    frequency = np.bincount(draws, minlength=5) / draws.size
    assert np.allclose(frequency[:3], [0.6, 0.3, 0.1], atol=0.04)
    # A case acts the same alone or in a batch, and a rerun repeats itself.
    policy.reset(maps, goals)
    batched = [policy.act(starts) for _ in range(5)]
    policy.reset(maps[1], goals[1])
    alone = [policy.act(starts[1]) for _ in range(5)]
    assert all(np.array_equal(b[1], a) for b, a in zip(batched, alone))
    other = FixedScores(logits, Execution(action_selection="sample", seed=6))
    other.reset(maps, goals)
    assert not all(np.array_equal(b, other.act(starts)) for b in batched)


def test_argmax_with_naive_shield_is_the_plain_argmax() -> None:
    maps, starts, goals = random_cases(batch=2, num_agents=5, size=20)
    policy = FixedScores([0, 0, 3, 1, 0], Execution())
    policy.reset(maps, goals)
    assert (policy.act(starts) == 2).all() and policy.overridden is None


def test_pibt_shield_never_lets_the_world_shield_act() -> None:
    maps, starts, goals = random_cases(batch=4, num_agents=40, size=20)
    policy = FixedScores([0, 0, 3, 1, 0], Execution(shield="pibt"))  # everyone wants down
    outcomes = rollout(policy, maps, starts, goals, max_steps=np.full(4, 30))
    for case, outcome in enumerate(outcomes):
        assert check_paths(maps[case], starts[case], None, outcome.paths) == []
        assert outcome.shielded_moves > 0  # PIBT overrode wishes, and those are counted


def test_pibt_baseline_solves_small_instances_within_three_times_the_lower_bound() -> None:
    maps, starts, goals = random_cases(batch=16, num_agents=10, size=20, seed=3)
    policy = load_policy("pibt")
    lower = np.array(
        [
            max(GridMap(maps[c]).distance_from(tuple(g))[tuple(s)] for s, g in zip(st, go))
            for c, (st, go) in enumerate(zip(starts, goals))
        ]
    )
    outcomes = rollout(policy, maps, starts, goals, max_steps=3 * lower)
    assert all(o.success for o in outcomes)
    for case, outcome in enumerate(outcomes):
        assert check_paths(maps[case], starts[case], goals[case], outcome.paths) == []


@pytest.mark.parametrize("execution", EXECUTIONS, ids=lambda e: "+".join(map(str, e.values())))
def test_every_execution_of_a_shipped_model_gives_valid_rollouts(execution: dict) -> None:
    maps, starts, goals = random_cases(batch=4, num_agents=20, size=20, seed=1)
    policy = load_policy("tokf_sage_k3", execution)
    assert policy.execution.action_selection == execution["action_selection"]
    outcomes = rollout(policy, maps, starts, goals, max_steps=np.full(4, 40))
    for case, outcome in enumerate(outcomes):
        assert check_paths(maps[case], starts[case], None, outcome.paths) == []


def test_policy_files_default_to_the_papers_execution_and_orca_has_none() -> None:
    assert load_policy("cnn_only").execution == Execution()
    assert load_policy("pibt").execution.shield == "pibt"
    with pytest.raises(ValueError, match="no execution"):
        load_policy("orca", {"shield": "pibt"})


class Script:
    """Replays fixed joint actions, then idles."""

    def __init__(self, actions) -> None:
        self.actions, self.t = actions, 0

    def reset(self, obstacles, goals) -> None:
        self.t = 0

    def act(self, positions):
        step = self.actions[self.t] if self.t < len(self.actions) else [IDLE] * positions.shape[1]
        self.t += 1
        return np.array([step])


def test_latched_success_counts_agents_that_reached_their_goal_at_different_steps() -> None:
    # A reaches its goal at t=1 and leaves it at t=2, when B reaches its own: never all at once.
    obstacles = np.zeros((3, 3), dtype=bool)
    starts, goals = np.array([[[0, 0], [2, 0]]]), np.array([[[0, 1], [2, 1]]])
    script = [[3, IDLE], [3, 3]]
    strict = rollout(Script(script), obstacles, starts, goals, max_steps=np.array([6]))[0]
    assert not strict.success and strict.success_latched and strict.steps == 6
    latched = rollout(Script(script), obstacles, starts, goals, np.array([6]), latched=True)[0]
    assert latched.success_latched and latched.steps == 2
    assert latched.flowtime_latched == 1 + 2


def test_horizons_of_both_protocols() -> None:
    assert horizon(12, 10, "tokf") == 36
    assert horizon(12, 10, "li") == 2 * 13
    assert horizon(12, 20, "li") == 3 * 13
    with pytest.raises(ValueError, match="protocol"):
        horizon(12, 10, "lee")


@pytest.mark.parametrize("name", ["pibt", "tokf_sage_k3"])
def test_dropping_finished_cases_changes_no_outcome(name, monkeypatch) -> None:
    maps, starts, goals = random_cases(batch=6, num_agents=8, size=12, seed=4)
    horizons = np.array([5, 40, 40, 12, 40, 40])  # some cases stop early: they get dropped
    policy = load_policy(name, "sample_pibt")
    calls, keep = [], type(policy).keep
    monkeypatch.setattr(type(policy), "keep", lambda self, c: calls.append(len(c)) or keep(self, c))
    dropped = rollout(policy, maps, starts, goals, horizons)
    assert calls and calls[0] < 6  # the policy was shrunk
    monkeypatch.setattr(type(policy), "keep", lambda self, cases: False)
    kept = rollout(policy, maps, starts, goals, horizons)
    for a, b in zip(dropped, kept):
        assert a.steps == b.steps and a.shielded_moves == b.shielded_moves
        assert all(np.array_equal(p, q) for p, q in zip(a.paths, b.paths))


def test_method_labels_tell_sampling_temperatures_apart() -> None:
    from tokf.rollout.evaluate import method_label

    def label(**execution) -> str:
        return method_label("tokf_sage_k3", load_policy("tokf_sage_k3", execution))

    assert label(action_selection="sample") == "tokf_sage_k3 (sample, naive)"
    assert label(action_selection="sample", temperature=1.5) == "tokf_sage_k3 (sample T1.5, naive)"
    assert label(temperature=1.5) == "tokf_sage_k3 (argmax, naive)"


def test_progress_priority_lets_the_robot_sure_of_its_step_home_decide_first() -> None:
    """Two robots want the free centre of a 3x3 room, each its only step home: robot 0 is sure
    of it (its scores), robot 1 barely prefers it to staying. PIBT's clocks are equal, so its
    random tie-break decides who gets the cell; with the progress priority robot 0 does, on
    every seed."""
    obstacles = np.zeros((1, 3, 3), dtype=bool)
    starts, goals = np.array([[[1, 0], [0, 1]]]), np.array([[[1, 2], [2, 1]]])
    scores = [[0.0, 0.0, 0.0, 10.0, 0.0], [0.0, 0.0, 0.1, 0.0, 0.0]]  # right; down, barely

    def centre_goes_to_robot_0(seed: int, weight: float) -> bool:
        execution = Execution(shield="pibt", seed=seed, progress_priority=weight)
        policy = FixedScores(scores, execution)  # one row of scores per robot
        policy.reset(obstacles, goals)
        actions = policy.act(starts)[0].tolist()
        assert actions != [3, 2]  # never both into the centre
        return actions[0] == 3

    assert not all(centre_goes_to_robot_0(seed, 0.0) for seed in range(16))
    assert all(centre_goes_to_robot_0(seed, 2.0) for seed in range(16))
    assert "progress priority x2" in Execution(shield="pibt", progress_priority=2).label()
    with pytest.raises(ValueError, match="progress_priority must be >= 0"):
        Execution(shield="pibt", progress_priority=-1)
    with pytest.raises(ValueError, match="progress_priority is an option of shield='pibt'"):
        Execution(progress_priority=1)
