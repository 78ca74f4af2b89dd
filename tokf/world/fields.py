"""The distance fields robots plan with, one per distinct goal, shared by the robots heading there.

PIBT's ranking, the cost-to-go channel of the observation, swap's corridor walks and the greedy
ranking of looping robots all read a robot's BFS distance to its goal around where it stands.
:class:`GoalFields` holds those fields for a batch of cases once, for every reader:

- one field per distinct goal cell of a case (robots with the same goal share it; a policy's
  readers share the whole store), in the narrowest integer type that holds every distance of the
  map (``uint16`` up to 65,534 free cells: half of what ``int32`` fields cost);
- lifelong use: when goals change, only goals the store does not hold are searched (one batched
  BFS per call, in chunks so the transient memory stays bounded); a field no robot needs any
  more is kept as long as ``spare`` retired fields allow (LRU), so that a goal that comes back
  (a warehouse's pick stations, its shelves) costs nothing.

Memory is ``(distinct goals in use + spare) x padded cells x itemsize``, set by the goals, not
by the robots: a warehouse whose tasks are K locations holds at most K fields at any team size.

Plain NumPy; the fields are exactly :func:`tokf.world.grid.distance_fields`'s.
"""

from __future__ import annotations

from collections import OrderedDict

import numpy as np

from tokf.world.grid import UNREACHABLE, distance_fields

BFS_CHUNK = 256  # goals searched together: bounds the int32 transient at 256 fields


class GoalFields:
    """BFS distance fields to the goals of ``B`` cases of ``N`` robots, one per distinct goal.

    ``obstacles`` ``B x H x W``; ``goals`` ``B x N x 2``; ``pad``: the border (blocked) around
    each field, so that reads around any cell (a window, the five moves) need no bounds checks.
    ``slot[b, i]`` is the row of ``table`` (``S x (H + 2 pad) x (W + 2 pad)``) robot i of case b
    reads; blocked, unreachable and border cells hold ``sentinel`` (the dtype's largest value).
    """

    def __init__(
        self, obstacles: np.ndarray, goals: np.ndarray, pad: int = 1, spare: int | None = None
    ) -> None:
        self.obstacles = np.asarray(obstacles, dtype=bool)
        goals = np.asarray(goals, dtype=np.int64)
        batch, num_agents = goals.shape[:2]
        height, width = self.obstacles.shape[1:]
        self.pad = int(pad)
        free_cells = int((~self.obstacles).sum(axis=(1, 2)).max(initial=0))
        self.dtype = np.dtype(np.uint16 if free_cells < np.iinfo(np.uint16).max else np.int32)
        self.sentinel = int(np.iinfo(self.dtype).max)
        self.spare = max(16, num_agents // 16) if spare is None else int(spare)
        shape = (height + 2 * self.pad, width + 2 * self.pad)
        self.table = np.empty((0, *shape), dtype=self.dtype)
        self.slot = np.full((batch, num_agents), -1, dtype=np.int64)
        self.goals = np.full_like(goals, -1)
        self.searched = 0  # BFS fields computed so far (the rest were shared or reused)
        self._live: dict[tuple[int, int], int] = {}  # (case, goal cell) -> slot
        self._users: list[int] = []  # robots reading each slot
        self._key: list[tuple[int, int]] = []  # each slot's (case, goal cell)
        self._retired: OrderedDict[tuple[int, int], int] = OrderedDict()  # oldest first
        self._unused: list[int] = []  # slots holding nothing
        self.retarget(goals, np.ones((batch, num_agents), dtype=bool))

    @property
    def nbytes(self) -> int:
        return int(self.table.nbytes)

    def retarget(self, goals: np.ndarray, changed: np.ndarray) -> None:
        """The robots ``changed`` (``B x N``) now head for ``goals`` (``B x N x 2``)."""
        goals = np.asarray(goals, dtype=np.int64)
        width = self.obstacles.shape[2]
        cases, robots = np.nonzero(changed)
        for case, robot in zip(cases.tolist(), robots.tolist()):  # release first: slots recycle
            old = int(self.slot[case, robot])
            if old >= 0:
                self._users[old] -= 1
                if self._users[old] == 0:
                    key = self._key[old]
                    del self._live[key]
                    self._retired[key] = old
        self.goals[cases, robots] = goals[cases, robots]
        cells = (goals[cases, robots, 0] * width + goals[cases, robots, 1]).tolist()
        to_search: list[tuple[int, int]] = []  # (slot, robot index into cases/robots)
        for index, (case, robot, cell) in enumerate(zip(cases.tolist(), robots.tolist(), cells)):
            key = (case, cell)
            slot = self._live.get(key)
            if slot is None:
                slot = self._retired.pop(key, None)
                if slot is None:
                    slot = self._free_slot()
                    to_search.append((slot, index))
                self._live[key] = slot
                self._key[slot] = key
            self._users[slot] += 1
            self.slot[case, robot] = slot
        while len(self._retired) > self.spare:  # beyond the cache: forget the oldest
            self._unused.append(self._retired.popitem(last=False)[1])
        self._search(to_search, cases, robots, goals)

    def keep(self, cases: np.ndarray) -> None:
        """Go on with the given cases only (in that order): their slots, compacted."""
        cases = np.asarray(cases, dtype=np.int64)
        self.obstacles, self.goals = self.obstacles[cases], self.goals[cases]
        slot = self.slot[cases]
        used, inverse = np.unique(slot, return_inverse=True)
        self.table = self.table[used]
        self.slot = inverse.reshape(slot.shape).astype(np.int64)
        renumber = {old: new for new, old in enumerate(cases.tolist())}
        keys = [self._key[old] for old in used.tolist()]
        self._key = [(renumber[case], cell) for case, cell in keys]
        self._live = {key: slot for slot, key in enumerate(self._key)}
        self._users = np.bincount(self.slot.ravel(), minlength=len(used)).tolist()
        self._retired.clear()
        self._unused = []

    def at(self, rows: np.ndarray, cols: np.ndarray, far: int = UNREACHABLE) -> np.ndarray:
        """``B x N x K`` int64 distances of each robot's cells (``rows``/``cols`` ``B x N x K``,
        map coordinates, at most ``pad`` off the map) to its goal; ``far`` where blocked,
        unreachable or off the map."""
        slot = self.slot[..., None]
        values = self.table[slot, rows + self.pad, cols + self.pad].astype(np.int64)
        return np.where(values == self.sentinel, far, values)

    def windows(self, positions: np.ndarray, radius: int) -> np.ndarray:
        """``B x N x fov x fov`` int32 (``fov = 2 radius + 1``, ``radius <= pad``): each robot's
        distances to its goal over the window centred on it; ``-1`` where blocked, unreachable
        or off the map."""
        if radius > self.pad:
            raise ValueError(f"a window of radius {radius} needs fields padded by {radius}")
        fov = 2 * radius + 1
        views = np.lib.stride_tricks.sliding_window_view(self.table, (fov, fov), axis=(1, 2))
        offset = self.pad - radius
        window = views[self.slot, positions[..., 0] + offset, positions[..., 1] + offset]
        return np.where(window == self.sentinel, UNREACHABLE, window.astype(np.int32))

    def fields(self, far: int = UNREACHABLE) -> np.ndarray:
        """``B x N x (H + 2 pad) x (W + 2 pad)`` int32: every robot's own field, as
        :func:`tokf.world.grid.distance_fields` gives them (for tests and small cases)."""
        values = self.table[self.slot].astype(np.int32)
        return np.where(values == self.sentinel, far, values)

    def _free_slot(self) -> int:
        if self._unused:
            return self._unused.pop()
        if self._retired and len(self._retired) >= self.spare:
            return self._retired.popitem(last=False)[1]
        slot = len(self._key)
        self._key.append((-1, -1))
        self._users.append(0)  # a list: one append per new slot, no copy of the others
        if slot >= len(self.table):  # grow by half again: amortized copies
            grown = max(slot + 1, len(self.table) * 3 // 2)
            table = np.empty((grown, *self.table.shape[1:]), dtype=self.dtype)
            table[: len(self.table)] = self.table
            self.table = table
        return slot

    def _search(
        self,
        to_search: list[tuple[int, int]],
        cases: np.ndarray,
        robots: np.ndarray,
        goals: np.ndarray,
    ) -> None:
        """One batched BFS per chunk of new goals, written into their slots."""
        self.searched += len(to_search)
        for start in range(0, len(to_search), BFS_CHUNK):
            chunk = to_search[start : start + BFS_CHUNK]
            slots = np.array([slot for slot, _ in chunk], dtype=np.int64)
            index = np.array([index for _, index in chunk], dtype=np.int64)
            case, robot = cases[index], robots[index]
            found = distance_fields(
                self.obstacles[case], goals[case, robot][:, None], pad=self.pad
            )[:, 0]
            self.table[slots] = np.where(found < 0, self.sentinel, found).astype(self.dtype)
