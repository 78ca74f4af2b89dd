"""Execution: how a policy's scores for the five actions become one valid joint move (SPEC §9).

Two composable choices, recorded with every evaluation:

- ``action_selection``: ``argmax`` (the paper's) or ``sample`` from
  ``softmax(scores / temperature)``, from a stream seeded by the evaluation's seed and the
  case's content, so a case acts the same alone or in any batch and a rerun repeats itself.
- ``shield``: ``naive`` (SPEC §1: the world's shield resolves conflicts, the paper's) or
  ``pibt`` (CS-PIBT: each agent's five actions are ranked, and :func:`tokf.world.pibt.pibt_moves`
  decides a valid joint move from the rankings). Under ``argmax`` the ranking is the scores
  sorted; under ``sample`` it is a sample without replacement from the softmax (Gumbel
  top-k). Moves into obstacles or off the map are ranked last.

:class:`ScoredPolicy` is the base of every policy that scores actions (learned ones, and the
PIBT baseline of :mod:`tokf.rollout.pibt`): it only has to say ``_scores(positions)``.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from tokf.rollout.base import BatchAxisPolicy, case_rngs
from tokf.world.grid import valid_targets
from tokf.world.pibt import initial_priorities, pibt_moves, update_priorities

ACTION_SELECTIONS = ("argmax", "sample")
SHIELDS = ("naive", "pibt")


@dataclass(frozen=True)
class Execution:
    """How scores become moves: ``action_selection`` + ``shield`` (+ ``temperature``, ``seed``)."""

    action_selection: str = "argmax"
    shield: str = "naive"
    temperature: float = 1.0
    seed: int = 0

    def __post_init__(self) -> None:
        if self.action_selection not in ACTION_SELECTIONS:
            raise ValueError(
                f"action_selection must be one of {ACTION_SELECTIONS}, "
                f"got {self.action_selection!r}"
            )
        if self.shield not in SHIELDS:
            raise ValueError(f"shield must be one of {SHIELDS}, got {self.shield!r}")
        if not self.temperature > 0:
            raise ValueError(f"temperature must be > 0, got {self.temperature}")

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, values: dict | None) -> Execution:
        """From a (possibly partial) mapping; unknown keys are an error that names them."""
        values = dict(values or {})
        unknown = set(values) - set(cls.__dataclass_fields__)
        if unknown:
            raise ValueError(f"unknown execution keys {sorted(unknown)}")
        return cls(**values)

    def replace(self, **changes) -> Execution:
        """A copy with the non-None ``changes`` applied."""
        return Execution(**{**asdict(self), **{k: v for k, v in changes.items() if v is not None}})


class ScoredPolicy(BatchAxisPolicy):
    """A policy that scores each agent's five actions; :class:`Execution` turns scores into moves.

    Subclasses implement ``_prepare(obstacles, goals)`` and ``_scores(positions) -> B x N x 5``
    (higher is better; any real numbers, logits for a learned policy).
    """

    execution: Execution = Execution()

    def _prepare(self, obstacles: np.ndarray, goals: np.ndarray) -> None:
        raise NotImplementedError

    def _scores(self, positions: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def _reset(self, obstacles: np.ndarray, goals: np.ndarray) -> None:
        self.obstacles, self.goals = obstacles, goals
        self._prepare(obstacles, goals)
        self._rngs = case_rngs(self.execution.seed, obstacles, goals)
        if self.execution.shield == "pibt":
            self._epsilon = initial_priorities(goals.shape[1], self._rngs)
            self._priorities = self._epsilon.copy()

    def keep(self, cases: np.ndarray) -> bool:
        cases = np.asarray(cases, dtype=np.int64)
        self.obstacles, self.goals = self.obstacles[cases], self.goals[cases]
        self._rngs = [self._rngs[case] for case in cases]
        if self.execution.shield == "pibt":
            self._epsilon, self._priorities = self._epsilon[cases], self._priorities[cases]
        self._keep(cases)
        return True

    def _keep(self, cases: np.ndarray) -> None:
        """Subset what ``_prepare`` computed per case (nothing by default)."""

    def _act(self, positions: np.ndarray) -> np.ndarray:
        scores = np.asarray(self._scores(positions), dtype=np.float64)
        execution = self.execution
        if execution.action_selection == "sample":
            # Gumbel-max: argmax of scores/T + Gumbel noise is a sample of softmax(scores/T), and
            # the full sort is a sample without replacement (Gumbel top-k).
            noise = np.stack([rng.gumbel(size=scores.shape[1:]) for rng in self._rngs])
            scores = scores / execution.temperature + noise
        if execution.shield == "naive":
            self.overridden = None
            return scores.argmax(-1)
        valid = valid_targets(self.obstacles, positions)
        keys = np.where(valid, scores, -np.inf)
        rankings = np.argsort(-keys, axis=-1, kind="stable")
        on_goal = (positions == self.goals).all(-1)
        self._priorities = update_priorities(self._priorities, self._epsilon, on_goal)
        actions = pibt_moves(self.obstacles, positions, rankings, self._priorities)
        self.overridden = actions != rankings[..., 0]
        return actions
