"""What every policy shares: one case or a batch in ``reset``/``act``, new goals in ``act``
(lifelong use), and per-case seeds.

Imported by the learned policies, the expert's replay, discrete-ORCA and PIBT alike; it needs
numpy only.
"""

from __future__ import annotations

import hashlib

import numpy as np

from tokf.world.step import _batched


class BatchAxisPolicy:
    """Accept one case or a batch in ``reset``/``act``; subclasses work on batches only.

    ``act(positions, goals)``: ``goals``, when given, are the robots' current goals (lifelong
    use); the robots whose goal differs from the one the policy last planned for (``goals``,
    which every subclass keeps from ``_reset`` on) are passed to ``_retarget`` before ``_act``,
    so a subclass plans for them anew there. ``goals=None`` leaves everything as it was.

    ``overridden`` (``B x N`` bool, or None) tells, after ``act``, which agents did not get
    their first choice because the policy's own collision handling (a PIBT shield) changed it;
    the rollout adds those to the moves the world's shield overrides.
    """

    _single = False
    overridden: np.ndarray | None = None
    goals: np.ndarray
    # Turning robots (world.action_model=turning): a policy that plans for them says so and
    # reads ``orientations`` (``B x N``, or None for four-connected robots) in ``_act``.
    plans_turning = False
    orientations: np.ndarray | None = None

    def reset(self, obstacles: np.ndarray, goals: np.ndarray) -> None:
        goals = np.array(goals, dtype=np.int64)  # a copy: the caller may update its own
        self._single = goals.ndim == 2
        goals = goals[None] if self._single else goals
        self._reset(_batched(obstacles, goals.shape[0]), goals)

    def act(
        self,
        positions: np.ndarray,
        goals: np.ndarray | None = None,
        orientations: np.ndarray | None = None,
    ) -> np.ndarray:
        """The robots' actions: the world's five moves, or with ``orientations`` (turning
        robots, :mod:`tokf.world.turning`) the turning actions F, R, C, W."""
        positions = np.asarray(positions, dtype=np.int64)
        positions = positions[None] if self._single else positions
        if orientations is not None:
            if not self.plans_turning:
                raise ValueError(
                    f"{getattr(self, 'name', type(self).__name__)} does not plan for turning "
                    "robots (world.action_model=turning): use a planner with a PIBT execution"
                )
            orientations = np.asarray(orientations, dtype=np.int64)
            orientations = orientations[None] if self._single else orientations
        self.orientations = orientations
        if goals is not None:
            goals = np.array(goals, dtype=np.int64)  # a copy: the caller's array may change
            goals = goals[None] if self._single else goals
            if goals.shape != self.goals.shape:
                raise ValueError(f"goals of shape {goals.shape} for robots {self.goals.shape}")
            changed = (goals != self.goals).any(-1)
            if changed.any():
                self._retarget(positions, goals, changed)
        actions = self._act(positions)
        return actions[0] if self._single else actions

    def keep(self, cases: np.ndarray) -> bool:
        """Go on with the given cases of the batch only (in that order), dropping finished ones
        so they cost nothing; False where a policy cannot (the caller then keeps the batch)."""
        return False

    def _reset(self, obstacles: np.ndarray, goals: np.ndarray) -> None:
        raise NotImplementedError

    def _act(self, positions: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def _retarget(self, positions: np.ndarray, goals: np.ndarray, changed: np.ndarray) -> None:
        """New goals (``B x N x 2``) for the robots ``changed`` (``B x N``) at ``positions``:
        set ``self.goals`` and plan for them from now on."""
        raise ValueError(f"{type(self).__name__} does not take new goals (lifelong use)")


def case_key(obstacles: np.ndarray, goals: np.ndarray) -> list[int]:
    """Four 32-bit words identifying a case by its content: seeds a case's own random stream,
    so that a case acts the same alone or in any batch."""
    digest = hashlib.blake2b(np.ascontiguousarray(obstacles).tobytes(), digest_size=16)
    digest.update(np.ascontiguousarray(goals, dtype=np.int64).tobytes())
    return list(np.frombuffer(digest.digest(), dtype=np.uint32).tolist())


def case_rngs(seed: int, obstacles: np.ndarray, goals: np.ndarray) -> list[np.random.Generator]:
    """One generator per case of a batch, seeded by ``seed`` and the case's content."""
    return [
        np.random.default_rng([seed, *case_key(obstacles[case], goals[case])])
        for case in range(goals.shape[0])
    ]
