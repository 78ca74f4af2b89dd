"""Execution: how a policy's scores for the five actions become one valid joint move (SPEC §9).

One object, :class:`Execution`, carries every setting from ``tokf-evaluate execution=<preset>``
(Hydra's ``conf/execution`` group) or ``tokf.load_policy(name, execution=...)`` to the rollout;
:meth:`Execution.override` is the one way to change it and :meth:`Execution.label` the one
way to word it. The settings:

- ``action_selection``: ``argmax`` (the paper's) or ``sample`` from
  ``softmax(scores / temperature)``, from a stream seeded by ``seed`` and the case's content, so
  a case acts the same alone or in any batch and a rerun repeats itself.
- ``shield``: ``naive`` (SPEC §1: the world's shield resolves conflicts) or ``pibt`` (CS-PIBT:
  each agent's five actions are ranked and :func:`tokf.world.pibt.pibt_moves` decides a valid
  joint move from the rankings; under ``sample`` the ranking is a sample without replacement,
  Gumbel top-k). Moves into obstacles or off the map are ranked last.
- ``stuck_steps`` (k > 0): a robot off its goal whose last k steps all went to one of its
  previous :data:`STUCK_MEMORY` cells (going in circles) re-ranks for that step by
  ``stuck_ranking``: ``sample`` (the softmax at ``temperature``; with ``argmax`` only) or
  ``distance`` (its BFS distance to its goal, greedy PIBT's ranking, ties at random).
  ``stuck_until_goal`` keeps that ranking until the robot reaches its goal. Each robot knows
  this of itself: the decision stays decentralized.
- ``hold_goal``: a robot on its goal ranks staying first (under PIBT a robot of higher priority
  can still push it; under the naive shield it never moves).
- ``give_way`` (``pibt``): a pushed robot tries every other cell before its pusher's goal
  (:func:`tokf.world.pibt.pibt_case`).
- ``swap`` (``pibt``): PIBT with swap (:class:`tokf.world.pibt.SwapGuide`, LaCAM2's): two robots
  that must pass each other in a one-cell corridor back up to the nearest junction. It reads
  each robot's BFS distance to its goal (the static map, as ``obs.cost_to_go`` does).
- ``make_way`` (with ``swap``): a pushed robot steps out of its pusher's way first (every other
  cell before those that bring the pusher closer to its goal).
- ``distance_weight`` (w >= 0): the policy's scores become its log-probabilities minus ``w``
  times each move's BFS distance to the robot's goal, before anything else reads them (CS-PIBT's
  heuristic bias, Veerapaneni et al., ICAPS 2024): each step of distance costs ``w`` of
  log-probability, so staying must be ``e^w`` times likelier than a step closer to rank above
  it, a step away ``e^(2w)`` times. 0: the scores alone; large: the distances rank and the
  policy breaks their ties. The robot's own distance field, as the
  cost-to-go channel reads it: the decision stays decentralized. A turning robot's distance is
  its steps home over (cell, orientation) states, turns included
  (:meth:`ScoredPolicy._turning_costs`).
- ``repair_after`` (n > 0, ``pibt``): a robot whose distance to its goal has not reached a new
  low for n steps and the robots within a few cells of it plan their next steps together by
  windowed PBS (the map's other robots ignored) and follow that plan under PIBT
  (:mod:`tokf.rollout.repair`): a neighbourhood's search where the greedy rules go in circles.
- ``progress_priority`` (w >= 0, ``pibt``): each robot's PIBT priority gains ``w`` times its
  probability (the soft-max of its scores) of a move closer to its goal, so robots whose policy
  would step home decide first and those that would wait or step aside are the ones pushed.
  It weighs against PIBT's own order, one per step off the goal plus a random tie-break in
  [0, 1) (in one-shot MAPF every robot not yet home has the same clock, so the tie-break alone
  orders them): from w = 1 a sure step home outweighs any tie-break, w = 4 outweighs four
  steps of the clock. What the robot's own scores say: the decision stays decentralized.
- ``traffic_weight`` (w >= 0): every distance a ranking reads (PIBT's, the distance bias's,
  a looping robot's greedy one) becomes the distance under traffic prices
  (:class:`tokf.world.guidance.TrafficGuidance`: entering a cell costs ``1 + w`` times its
  recent occupancy plus the recent flow the other way), so robots spread over the ways home of
  about equal length and run with the flow. The prices read every robot's cell and step: live
  flow counts, global (on a floor, messages); with ``traffic_local`` only what the robot's
  component of the communication graph knows (its robots' cells and steps, relayed hop by hop
  within the communication radius): decentralized; with ``traffic_window`` (a radius r) each
  robot prices only the (2r + 1) x (2r + 1) window around it from the counts inside it, the
  rest of its way at BFS distance: decentralized too, and what scales to 10,000 robots on
  LoRR's large floors; ``traffic_blocks`` (k) prices the way beyond the window's rim too, over
  the floor's k x k blocks (their counts global, as a floor would broadcast them). Swap, make
  way and the repair keep the BFS distances.
- ``highway_weight`` (p >= 0): guidance known offline with the map, alone or with the traffic
  prices: a move against its lane's direction costs ``p`` more
  (:func:`tokf.world.guidance.highway_against`: the map's aisles run one way each,
  alternating, "crisscross"), so opposite flows keep to alternate aisles instead of meeting
  head on. With ``traffic_window`` each robot reads them in its window.

:class:`ScoredPolicy` is the base of every policy that scores actions (learned ones, and the
PIBT baseline of :mod:`tokf.rollout.pibt`): it only has to say ``_scores(positions)``. In
lifelong use (``act(positions, goals)``) a robot given a new goal starts afresh: its distance
field and swap guide are made for the new goal, its loop memory and ``stuck_until_goal`` flag
are cleared, and under PIBT its priority drops as on any arrival when it stood on its old goal.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import yaml

from tokf.rollout.base import BatchAxisPolicy, case_rngs
from tokf.rollout.repair import LocalRepair
from tokf.world.fields import GoalFields
from tokf.world.grid import ACTIONS, FAR, IDLE, UNREACHABLE, valid_targets
from tokf.world.guidance import TrafficGuidance
from tokf.world.pibt import initial_priorities, pibt_moves, swap_guides, update_priorities
from tokf.world.turning import (
    HEADING_MOVES,
    MOVE_HEADINGS,
    turning_actions,
    turning_distances,
    turns_between,
)

ACTION_SELECTIONS = ("argmax", "sample")
STUCK_MEMORY = 4  # the cells a robot remembers to tell a loop (stuck_steps)
STUCK_RANKINGS = ("sample", "distance")
SHIELDS = ("naive", "pibt")


@dataclass(frozen=True)
class Execution:
    """How scores become moves: ``action_selection`` + ``shield`` (+ ``temperature``, ``seed``)."""

    action_selection: str = "argmax"
    shield: str = "naive"
    temperature: float = 1.0
    seed: int = 0
    stuck_steps: int = 0
    stuck_ranking: str = "sample"
    stuck_until_goal: bool = False
    hold_goal: bool = False
    give_way: bool = False
    swap: bool = False
    make_way: bool = False
    distance_weight: float = 0.0
    repair_after: int = 0
    progress_priority: float = 0.0
    traffic_weight: float = 0.0
    traffic_local: bool = False
    traffic_window: int = 0
    traffic_blocks: int = 0
    highway_weight: float = 0.0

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
        if self.stuck_steps < 0:
            raise ValueError(f"stuck_steps must be >= 0, got {self.stuck_steps}")
        if self.stuck_ranking not in STUCK_RANKINGS:
            raise ValueError(
                f"stuck_ranking must be one of {STUCK_RANKINGS}, got {self.stuck_ranking!r}"
            )
        if self.stuck_until_goal and not self.stuck_steps:
            raise ValueError("stuck_until_goal is an option of stuck_steps (k > 0): set it")
        sampling = self.action_selection == "sample"
        if self.stuck_steps and sampling and self.stuck_ranking == "sample":
            raise ValueError(
                "stuck_steps with action_selection='sample' needs stuck_ranking='distance' "
                "(a sampling robot samples anyway)"
            )
        if (self.give_way or self.swap) and self.shield != "pibt":
            raise ValueError(
                f"give_way and swap are options of shield='pibt', got shield={self.shield!r}"
            )
        if not self.distance_weight >= 0:
            raise ValueError(f"distance_weight must be >= 0, got {self.distance_weight}")
        if self.make_way and not self.swap:
            raise ValueError("make_way is an option of swap (it reads its distances): set swap")
        if self.repair_after < 0:
            raise ValueError(f"repair_after must be >= 0, got {self.repair_after}")
        if self.repair_after and self.shield != "pibt":
            raise ValueError(
                f"repair_after is an option of shield='pibt', got shield={self.shield!r}"
            )
        if not self.progress_priority >= 0:
            raise ValueError(f"progress_priority must be >= 0, got {self.progress_priority}")
        if not self.traffic_weight >= 0:
            raise ValueError(f"traffic_weight must be >= 0, got {self.traffic_weight}")
        if not self.highway_weight >= 0:
            raise ValueError(f"highway_weight must be >= 0, got {self.highway_weight}")
        if self.traffic_local and not self.traffic_weight:
            raise ValueError("traffic_local is an option of traffic_weight (w > 0): set it")
        if self.traffic_window < 0 or int(self.traffic_window) != self.traffic_window:
            raise ValueError(f"traffic_window must be a radius >= 0, got {self.traffic_window}")
        if self.traffic_window and not self.uses_guidance:
            raise ValueError(
                "traffic_window is an option of traffic_weight or highway_weight (> 0): set one"
            )
        if self.traffic_blocks < 0 or int(self.traffic_blocks) != self.traffic_blocks:
            raise ValueError(f"traffic_blocks must be a side >= 0, got {self.traffic_blocks}")
        if self.traffic_blocks and not self.traffic_window:
            raise ValueError("traffic_blocks prices beyond a window: set traffic_window too")
        if self.traffic_window and self.traffic_local:
            raise ValueError(
                "traffic_window and traffic_local are two ways of knowing the counts: pick one"
            )
        if self.progress_priority and self.shield != "pibt":
            raise ValueError(
                f"progress_priority is an option of shield='pibt', got shield={self.shield!r}"
            )

    @property
    def uses_guidance(self) -> bool:
        """Rankings read distances under guidance: traffic prices, highways or both."""
        return bool(self.traffic_weight or self.highway_weight)

    @property
    def greedy_when_stuck(self) -> bool:
        """Looping robots rank by BFS distance (``stuck_steps``, ``stuck_ranking='distance'``)."""
        return bool(self.stuck_steps) and self.stuck_ranking == "distance"

    def to_dict(self) -> dict:
        return asdict(self)

    def label(self) -> str:
        """What this execution sets, in words: ``argmax, naive`` or e.g. ``argmax, pibt,
        unstuck 3 greedy, until goal, give way, swap, make way`` (the seed left out: it picks
        among equals, it does not make another planner)."""
        selection = self.action_selection
        if selection == "sample" and self.temperature != 1.0:
            # sampled at another temperature is another planner: keep their rows apart
            selection = f"sample T{self.temperature:g}"
        parts = [selection, self.shield]
        if self.greedy_when_stuck:
            parts.append(f"unstuck {self.stuck_steps} greedy")
        elif self.stuck_steps:
            parts.append(f"unstuck {self.stuck_steps} T{self.temperature:g}")
        flags = {
            "stuck_until_goal": "until goal",
            "hold_goal": "hold goal",
            "give_way": "give way",
            "swap": "swap",
            "make_way": "make way",
        }
        parts += [words for key, words in flags.items() if getattr(self, key)]
        if self.distance_weight:
            parts.append(f"distance x{self.distance_weight:g}")
        if self.repair_after:
            parts.append(f"repair {self.repair_after}")
        if self.progress_priority:
            parts.append(f"progress priority x{self.progress_priority:g}")
        if self.uses_guidance:
            reach = " local" if self.traffic_local else ""
            if self.traffic_window:
                reach = f" window {self.traffic_window}"
            if self.traffic_blocks:
                reach += f" blocks {self.traffic_blocks}"
            prices = [f"traffic x{self.traffic_weight:g}"] if self.traffic_weight else []
            if self.highway_weight:
                prices.append(f"highways x{self.highway_weight:g}")
            parts.append(" ".join(prices) + reach)
        return ", ".join(parts)

    def columns(self) -> dict:
        """The label and every setting, as ``results.csv`` columns (the seed as
        ``execution_seed``: a results row has the evaluation's own ``seed``)."""
        settings = asdict(self)
        settings["execution_seed"] = settings.pop("seed")
        return {"execution": self.label(), **settings}

    @classmethod
    def from_dict(cls, values: Mapping | None) -> Execution:
        """From a (possibly partial) mapping; ``None`` values and missing keys take the
        defaults, unknown keys are an error that names them."""
        return cls().override(values)

    def override(self, changes: Execution | Mapping | str | None) -> Execution:
        """A copy with ``changes`` applied (:meth:`changes`): the one way an execution is
        changed, from a preset's name, a partial mapping or a whole :class:`Execution`."""
        return Execution(**{**asdict(self), **Execution.changes(changes)})

    @staticmethod
    def changes(spec: Execution | Mapping | str | None) -> dict:
        """What ``spec`` sets: ``None`` nothing; an :class:`Execution` every field; a preset's
        name (``conf/execution/<name>.yaml``) what the preset sets (every field, but for
        ``default``, which sets none); a mapping its non-``None`` entries (unknown keys are an
        error that names them)."""
        if spec is None:
            return {}
        if isinstance(spec, Execution):
            return asdict(spec)
        if isinstance(spec, str):
            return preset(spec)
        if not isinstance(spec, Mapping):
            raise TypeError(f"an execution is an Execution, a mapping or a preset's name: {spec!r}")
        unknown = set(spec) - set(Execution.__dataclass_fields__)
        if unknown:
            raise ValueError(f"unknown execution keys {sorted(unknown)}")
        return {key: value for key, value in spec.items() if value is not None}


# The presets are Hydra's execution group: what `tokf-evaluate execution=<name>` composes.
PRESETS = Path(__file__).resolve().parents[2] / "conf" / "execution"


def preset_names() -> list[str]:
    """The presets of ``conf/execution``: ``default`` sets nothing (the policy's own execution);
    ``paper`` sets every key, and every other preset builds on it, so it is a whole execution."""
    return sorted(path.stem for path in PRESETS.glob("*.yaml"))


def preset(name: str) -> dict:
    """What preset ``name`` sets, as Hydra composes it: the presets of its ``defaults`` list in
    order, then its own non-null keys."""
    path = PRESETS / f"{name}.yaml"
    if not path.is_file():
        raise ValueError(f"no execution preset {name!r} (presets: {preset_names()})")
    values = yaml.safe_load(path.read_text()) or {}
    settings: dict = {}
    for parent in values.pop("defaults", []):
        if parent != "_self_":
            settings.update(preset(parent))
    unknown = set(values) - set(Execution.__dataclass_fields__)
    if unknown:
        raise ValueError(f"execution preset {name!r} has unknown keys {sorted(unknown)}")
    settings.update({key: value for key, value in values.items() if value is not None})
    return settings


class ScoredPolicy(BatchAxisPolicy):
    """A policy that scores each agent's five actions; :class:`Execution` turns scores into moves.

    Subclasses implement ``_scores(positions) -> B x N x 5`` (higher is better; any real
    numbers, logits for a learned policy) and, where they compute something once per episode,
    ``_prepare(obstacles, goals)``. One that reads its robots' distances to their goals says so
    in ``_reads_fields``: ``self.fields`` (:class:`tokf.world.fields.GoalFields`) then holds them,
    for it and for the execution alike, and follows the robots' goals (lifelong use).
    """

    execution: Execution = Execution()
    fields: GoalFields | None = None
    plans_turning = True  # under a PIBT shield (:func:`tokf.world.turning.turning_actions`)

    def _prepare(self, obstacles: np.ndarray, goals: np.ndarray) -> None:
        """What the subclass computes once per episode (nothing by default)."""

    def _scores(self, positions: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def _reads_fields(self) -> bool:
        """Whether the subclass reads its robots' distance fields (``self.fields``, one
        :class:`tokf.world.fields.GoalFields` for the subclass and the execution)."""
        return False

    def _reset(self, obstacles: np.ndarray, goals: np.ndarray) -> None:
        self.obstacles, self.goals = obstacles, goals
        # One store of distance fields for every reader (the subclass's scores, swap's guides,
        # the greedy ranking of looping robots): made once an episode, renewed for new goals.
        execution = self.execution
        needed = (
            execution.swap
            or execution.greedy_when_stuck
            or execution.distance_weight > 0
            or execution.repair_after > 0
            or execution.progress_priority > 0
            or execution.uses_guidance
        )
        if self._reads_fields() or needed:
            self.fields = GoalFields(obstacles, goals)
        else:
            self.fields = None
        self._prepare(obstacles, goals)
        self._rngs = case_rngs(self.execution.seed, obstacles, goals)
        self._looping = np.zeros(goals.shape[:2], dtype=np.int64)  # steps going in circles
        self._was_stuck = np.zeros(goals.shape[:2], dtype=bool)  # for stuck_until_goal
        self._recent = None  # B x N x STUCK_MEMORY x 2: the robots' previous cells
        self._arrived = None  # B x N: given a new goal standing on the old one (lifelong)
        if self.execution.shield == "pibt":
            self._epsilon = initial_priorities(goals.shape[1], self._rngs)
            self._priorities = self._epsilon.copy()
        self._guides = swap_guides(self.fields) if self.execution.swap else None
        self._traffic = (
            TrafficGuidance(
                obstacles,
                execution.traffic_weight,
                execution.traffic_local,
                window=execution.traffic_window,
                fields=self.fields,
                blocks=execution.traffic_blocks,
                highways=execution.highway_weight,
            )
            if execution.uses_guidance
            else None
        )
        self._repair = (
            LocalRepair(obstacles, goals.shape[1], execution.repair_after)
            if execution.repair_after
            else None
        )

    def warm_up(self, positions: np.ndarray) -> None:
        """Search the distance fields the first steps read (each robot's cell, its neighbours
        and theirs) now, before the first step: a floor's preprocessing, off the clock of the
        steps. Changes no decision."""
        if self.fields is None:
            return
        positions = np.asarray(positions, dtype=np.int64)
        positions = positions[None] if positions.ndim == 2 else positions
        around = positions[..., None, None, :] + ACTIONS[:, None] + ACTIONS  # B x N x 5 x 5 x 2
        shape = (*positions.shape[:2], -1)
        self.fields.at(around[..., 0].reshape(shape), around[..., 1].reshape(shape))

    def _retarget(self, positions: np.ndarray, goals: np.ndarray, changed: np.ndarray) -> None:
        if self.execution.shield == "pibt":
            # PIBT's clock counts steps since the robot last stood on its goal: one given a new
            # goal where it stands on its old one has just arrived (its priority drops in _act).
            arrived = changed & (positions == self.goals).all(-1)
            self._arrived = arrived if self._arrived is None else self._arrived | arrived
        self.goals = goals
        if self.fields is not None:
            self.fields.retarget(goals, changed)
        self._looping[changed] = 0
        self._was_stuck[changed] = False
        if self._recent is not None:
            self._recent[changed] = -1  # no cell yet
        if self._guides is not None:
            for case in np.flatnonzero(changed.any(1)).tolist():
                self._guides[case].refresh(case)
        if self._repair is not None:
            self._repair.forget(changed)

    def _stuck(self, positions: np.ndarray) -> np.ndarray:
        """``B x N``: off its goal and going in circles for ``stuck_steps`` steps (every cell it
        stepped to one of its previous :data:`STUCK_MEMORY`), or, with ``stuck_until_goal``,
        at any step since, until it reaches its goal; updates each robot's memory."""
        if self._recent is None:
            shape = (*positions.shape[:2], STUCK_MEMORY, 2)
            self._recent = np.full(shape, -1, dtype=positions.dtype)  # no cell yet
        seen = (positions[..., None, :] == self._recent).all(-1).any(-1)
        self._looping = np.where(seen, self._looping + 1, 0)
        self._recent = np.concatenate([positions[..., None, :], self._recent[..., :-1, :]], -2)
        off_goal = (positions != self.goals).any(-1)
        stuck = off_goal & (self._looping >= self.execution.stuck_steps)
        if self.execution.stuck_until_goal:
            stuck |= off_goal & self._was_stuck
            self._was_stuck = stuck
        return stuck

    def _greedy_scores(self, positions: np.ndarray, ties: np.ndarray) -> np.ndarray:
        """``B x N x 5``: minus each move's BFS distance to the robot's goal (``ties`` in [0, 1)
        break equal ones), ``-inf`` for moves into obstacles or off the map."""
        distance = self._move_distances(positions)
        reachable = valid_targets(self.obstacles, positions) & (distance >= 0)
        distance = distance + self._traffic_premium(positions, np.where(reachable, distance, FAR))
        return np.where(reachable, -(distance + 0.5 * ties), -np.inf)

    def _move_distances(self, positions: np.ndarray, far: int = UNREACHABLE) -> np.ndarray:
        """``B x N x 5``: the BFS distance to the robot's goal of each move's cell (``far``
        for moves off the map, into obstacles or to cells that cannot reach the goal)."""
        return self._once(("moves", id(positions), far), lambda: self._read_moves(positions, far))

    def _once(self, key: tuple, compute):
        """``compute()``, once a step for ``key`` (the arrays are shared: read, never
        written)."""
        memo = getattr(self, "_memo", None)
        if memo is None:
            return compute()
        if key not in memo:
            memo[key] = compute()
        return memo[key]

    def _read_moves(self, positions: np.ndarray, far: int) -> np.ndarray:
        target = positions[..., None, :] + ACTIONS
        return self.fields.at(target[..., 0], target[..., 1], far=far)

    def _traffic_premium(self, positions: np.ndarray, distance: np.ndarray) -> np.ndarray:
        """``B x N x 5``: what the traffic prices add to each move's distance home (its
        distance under them minus ``distance``, its BFS distance); 0 without traffic guidance
        and for moves ranked last anyway (``distance`` FAR)."""
        if self._traffic is None:
            return np.zeros(distance.shape)

        def premium() -> np.ndarray:
            target = positions[..., None, :] + ACTIONS
            priced = self._traffic.at(self.goals, target[..., 0], target[..., 1])
            return np.where((distance >= FAR) | (priced >= FAR), 0.0, priced - distance)

        return self._once(("premium", id(positions), id(distance)), premium)

    def _turning_costs(self, positions: np.ndarray, distance: np.ndarray) -> np.ndarray:
        """``B x N x 5``: each move's steps to the goal for a turning robot, over (cell,
        orientation) states: the turns to face the move, the step, and the turning distance
        from the cell it enters facing that way (:func:`tokf.world.turning.turning_distances`);
        staying is one step plus the turning distance from where it stands as it faces. From
        the moves' BFS distances ``distance``; ``FAR`` stays ``FAR``."""
        key = ("turning", id(positions), id(distance))
        return self._once(key, lambda: self._read_turning_costs(positions, distance))

    def _read_turning_costs(self, positions: np.ndarray, distance: np.ndarray) -> np.ndarray:
        orientations = self.orientations
        targets = positions[..., None, :] + ACTIONS  # B x N x 5 x 2: the cells moved into
        around = targets[..., None, :] + ACTIONS[HEADING_MOVES]  # and their four neighbours
        around_distance = self.fields.at(around[..., 0], around[..., 1], far=FAR)
        headings = np.append(MOVE_HEADINGS, 0)  # the way each move faces (staying: unused)
        facing = np.where(np.arange(5) == IDLE, orientations[..., None], headings)
        onward = turning_distances(distance, around_distance, facing[..., None])[..., 0]
        turns = turns_between(orientations[..., None], facing)
        costs = turns + 1 + onward
        return np.where(distance >= FAR, FAR, costs)

    def _distance_biased(self, scores: np.ndarray, positions: np.ndarray) -> np.ndarray:
        """``B x N x 5``: the scores' log-softmax minus ``distance_weight`` times each move's
        BFS distance to the robot's goal (moves off the map or into obstacles far off); for
        turning robots its steps to the goal over (cell, orientation) states
        (:meth:`_turning_costs`)."""
        distance = self._move_distances(positions, far=FAR)
        premium = self._traffic_premium(positions, distance)
        if self.orientations is not None:  # a turning robot's steps home include its turns
            distance = self._turning_costs(positions, distance)
        distance = distance + premium
        shifted = scores - scores.max(-1, keepdims=True)
        log_probs = shifted - np.log(np.exp(shifted).sum(-1, keepdims=True))
        return log_probs - self.execution.distance_weight * distance

    def _progress(self, scores: np.ndarray, positions: np.ndarray) -> np.ndarray:
        """``B x N``: the soft-max of each robot's ``scores`` over its valid moves, summed over
        the moves whose cell is closer to its goal than its own."""
        distance = self._move_distances(positions, far=FAR)
        closer = distance < distance[..., IDLE, None]
        keys = np.where(valid_targets(self.obstacles, positions), scores, -np.inf)
        weights = np.exp(keys - keys.max(-1, keepdims=True))
        return (weights * closer).sum(-1) / weights.sum(-1)

    def keep(self, cases: np.ndarray) -> bool:
        cases = np.asarray(cases, dtype=np.int64)
        self.obstacles, self.goals = self.obstacles[cases], self.goals[cases]
        self._rngs = [self._rngs[case] for case in cases]
        self._looping, self._was_stuck = self._looping[cases], self._was_stuck[cases]
        self._recent = None if self._recent is None else self._recent[cases]
        self._arrived = None if self._arrived is None else self._arrived[cases]
        if self.execution.shield == "pibt":
            self._epsilon, self._priorities = self._epsilon[cases], self._priorities[cases]
        if self.fields is not None:
            self.fields.keep(cases)
        if self._guides is not None:
            self._guides = [self._guides[case] for case in cases.tolist()]
            for index, guide in enumerate(self._guides):
                guide.refresh(index)
        if self._repair is not None:
            self._repair.keep(cases)
        if self._traffic is not None:
            self._traffic.keep(cases)
        self._keep(cases)
        return True

    def _keep(self, cases: np.ndarray) -> None:
        """Subset what ``_prepare`` computed per case (nothing by default)."""

    def _act(self, positions: np.ndarray) -> np.ndarray:
        # a step's distances, read by the scores, the distance bias and the greedy ranking
        # alike, are read once; kept for this step only
        self._memo: dict | None = {}
        try:
            return self._decide(positions)
        finally:
            self._memo = None

    def _decide(self, positions: np.ndarray) -> np.ndarray:
        """One step's joint move (:meth:`_act`)."""
        if self._traffic is not None:
            self._traffic.observe(positions)
        scores = np.asarray(self._scores(positions), dtype=np.float64)
        execution = self.execution
        if execution.distance_weight:
            scores = self._distance_biased(scores, positions)
        # read before sampling or the loop rule change the scores: the policy's own preference
        progress = self._progress(scores, positions) if execution.progress_priority else None
        sampling = execution.action_selection == "sample"
        stuck = self._stuck(positions) if execution.stuck_steps else None
        greedy = execution.greedy_when_stuck
        if sampling or (stuck is not None and not greedy and stuck.any()):
            # Gumbel-max: argmax of scores/T + Gumbel noise is a sample of softmax(scores/T), and
            # the full sort is a sample without replacement (Gumbel top-k). Drawn for every
            # agent either way, so that a case's stream does not depend on who is stuck.
            noise = np.stack([rng.gumbel(size=scores.shape[1:]) for rng in self._rngs])
            sampled = scores / execution.temperature + noise
            scores = sampled if sampling else np.where(stuck[..., None], sampled, scores)
        if greedy:
            # Ties drawn for every agent each step, likewise.
            ties = np.stack([rng.random(scores.shape[1:]) for rng in self._rngs])
            scores = np.where(stuck[..., None], self._greedy_scores(positions, ties), scores)
        on_goal = (positions == self.goals).all(-1)
        if execution.hold_goal:
            scores = np.where(on_goal[..., None] & (np.arange(5) == IDLE), np.inf, scores)
        if execution.shield == "naive":
            if self.orientations is not None:
                raise ValueError(
                    "turning robots need shield=pibt: the competition's simulator makes every "
                    "robot wait on any conflict, so the planner must not leave one to a shield"
                )
            self.overridden = None
            return scores.argmax(-1)
        valid = valid_targets(self.obstacles, positions)
        keys = np.where(valid, scores, -np.inf)
        rankings = np.argsort(-keys, axis=-1, kind="stable")
        arrived = on_goal if self._arrived is None else on_goal | self._arrived
        self._arrived = None
        self._priorities = update_priorities(self._priorities, self._epsilon, arrived)
        priorities = self._priorities
        if progress is not None:
            priorities = priorities + execution.progress_priority * progress
        if self._repair is not None:
            here = positions[..., None, :]
            distances = self.fields.at(here[..., 0], here[..., 1], far=FAR)[..., 0]
            rankings, priorities = self._repair.steer(
                positions, distances, self.goals, rankings, priorities
            )
        actions = pibt_moves(
            self.obstacles,
            positions,
            rankings,
            priorities,
            self.goals,
            give_way=execution.give_way,
            guides=self._guides,
            make_way=execution.make_way,
        )
        self.overridden = actions != rankings[..., 0]
        if self._repair is not None:
            self._repair.followed(actions, rankings)
        if self.orientations is not None:  # turning robots: each move as a turning action
            return turning_actions(positions, self.orientations, actions, rankings[..., 0])
        return actions
