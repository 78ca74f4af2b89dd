"""The one-shot online expert's labels (CBS where it finishes, RHCR's windowed PBS beyond) and
the validation score that picks the checkpoint."""

import numpy as np
import pytest

from tokf.rollout.evaluate import EvalCase
from tokf.training.callbacks import OnlineExpert, validation_score
from tokf.world.step import joint_move_conflicts


def _crossing_case() -> EvalCase:
    # Four robots crossing a 5x5 open room to the opposite sides: CBS's root has conflicts.
    obstacles = np.zeros((5, 5), dtype=bool)
    starts = np.array([[0, 2], [4, 2], [2, 0], [2, 4]])
    goals = np.array([[4, 2], [0, 2], [2, 4], [2, 0]])
    return EvalCase("c", "m", "", obstacles, starts, goals, None, None, 32)


def _conflict_free(obstacles: np.ndarray, plan: np.ndarray) -> bool:
    steps = range(1, len(plan))
    return not any(joint_move_conflicts(obstacles, plan[t - 1], plan[t]) for t in steps)


def test_windowed_labels_states_cbs_gives_up_on():
    case = _crossing_case()
    # CBS with one node cannot split the root's conflicts: without a fallback no label.
    plain = OnlineExpert(node_limit=1, time_limit=5.0)
    assert plain.label(case, case.starts) is None

    expert = OnlineExpert(node_limit=1, time_limit=5.0, fallback="windowed", window=6)
    plan = expert.label(case, case.starts)
    assert plan.shape == (7, 4, 2)
    assert (plan[0] == case.starts).all()
    assert _conflict_free(case.obstacles, plan)
    # the window is long enough for every robot to cross the room: the plan arrives
    assert (plan[-1] == case.goals).all()


def test_cbs_labels_where_it_finishes_and_a_bad_window_is_refused():
    case = _crossing_case()
    expert = OnlineExpert(node_limit=2000, time_limit=5.0, fallback="windowed", window=3)
    plan = expert.label(case, case.starts)
    assert len(plan) > 4  # CBS's whole plan, not a window of 3 steps
    assert (plan[-1] == case.goals).all() and _conflict_free(case.obstacles, plan)
    with pytest.raises(ValueError, match="window"):
        OnlineExpert(fallback="windowed", window=0)


def test_the_validation_score_prefers_shorter_paths_below_the_reference_too():
    # equal success: the shorter paths win, also below a non-optimal reference (LaCAM's)
    assert validation_score(1.0, -0.05) > validation_score(1.0, -0.01) > validation_score(1.0, 0.0)
    assert validation_score(1.0, 0.0) > validation_score(1.0, 0.2)
    # one case of 100 more solved outweighs any flowtime difference
    assert validation_score(0.99, -5.0) < validation_score(1.0, 5.0)
    assert validation_score(0.5, None) < validation_score(0.5, 0.9)  # nothing solved: worst FI
