"""The distance fields robots plan with: one per distinct goal, each only as large as its readers
need, and every distance read exact.

PIBT's ranking, the cost-to-go channel of the observation, swap's corridor walks and the greedy
ranking of looping robots all read a robot's BFS distance to its goal around where it stands.
:class:`GoalFields` answers those reads for a batch of cases, for every reader at once:

- one field per distinct goal cell of a case (robots with the same goal share it; a policy's
  readers share the whole store), in the narrowest integer type that holds every distance of the
  map (``uint16`` below 65,533 free cells);
- **a field is a box, not the map**: the breadth-first search runs inside a rectangle around the
  goal and the cells read so far, and a distance found there is kept only where it is
  *certified* exact: no path that leaves the box can be shorter. A path from ``v`` to the goal
  ``g`` through a cell outside the box is at least ``|v - g|_1 + 2 s`` long, ``s`` the fewest
  steps from the rectangle spanned by ``v`` and ``g`` out through an open side of the box (a
  side on the map's edge is closed), so a distance ``d`` found in the box with ``d <= |v - g|_1
  + 2 s`` is the distance on the map. A read of a cell outside the box or not certified grows
  the box (to the cells read, with a margin that doubles at each growth) and searches again;
  a box that spans the map certifies every cell. Cells of another free component than the goal's
  read as unreachable without any search;
- lifelong use: when goals change, only goals the store does not hold are searched; a field no
  robot needs any more is kept as long as ``spare`` retired fields allow (LRU), so that a goal
  that comes back (a warehouse's pick stations, its shelves) costs nothing.

Memory is the sum of the boxes, set by where the robots and their goals are, not by the map: a
robot heading for a goal 30 cells away on a 140 x 500 floor holds a box of some 50 x 50 cells,
not 70,000. The distances read are exactly :func:`tokf.world.grid.distance_fields`'s.

Plain NumPy.
"""

from __future__ import annotations

import time
from collections import OrderedDict

import numpy as np

from tokf.world.grid import UNREACHABLE, component_labels, distance_fields

MARGIN = 8  # cells around what was read that a new box adds (doubled at each growth)
CHUNK_CELLS = 1 << 22  # box cells searched together: bounds the BFS's int32 transient
_OPEN = 1 << 40  # the slack of a closed side: no path leaves the box there


class GoalFields:
    """BFS distance fields to the goals of ``B`` cases of ``N`` robots, one per distinct goal.

    ``obstacles`` ``B x H x W``; ``goals`` ``B x N x 2``. ``slot[b, i]`` is the field robot i of
    case b reads. Fields are searched lazily, each in a box that grows with what is read of it
    (the module's docstring): :meth:`at` and :meth:`windows` read any cells, on or off the map.
    """

    def __init__(self, obstacles: np.ndarray, goals: np.ndarray, spare: int | None = None) -> None:
        self.obstacles = np.asarray(obstacles, dtype=bool)
        goals = np.asarray(goals, dtype=np.int64)
        batch, num_agents = goals.shape[:2]
        self.component = np.stack([component_labels(grid) for grid in self.obstacles])
        free_cells = int((~self.obstacles).sum(axis=(1, 2)).max(initial=0))
        self.dtype = np.dtype(np.uint16 if free_cells < np.iinfo(np.uint16).max - 1 else np.int32)
        self.sentinel = int(np.iinfo(self.dtype).max)  # blocked, unreachable, off the map
        self.unknown = self.sentinel - 1  # in the box but not certified: search again
        self.spare = max(16, num_agents // 16) if spare is None else int(spare)
        self.pool = np.empty(0, dtype=self.dtype)  # every box's cells, row-major, one after another
        self._end = 0  # the pool's first cell never handed out
        self._garbage = 0  # cells of boxes searched again or forgotten
        self.slot = np.full((batch, num_agents), -1, dtype=np.int64)
        self.goals = np.full_like(goals, -1)
        self.searched = 0  # box searches so far (first searches and growths)
        self.search_seconds = 0.0  # spent in them (benchmarks: reads pay for the searches)
        self.version = 0  # bumped whenever a box moves: readers that cache offsets read it
        # Per slot: its case, goal, the goal's component, box (top, bottom, left, right;
        # inclusive, empty while bottom < top), margin, and where its cells lie in the pool.
        self._case = np.zeros(0, dtype=np.int64)
        self._goal = np.zeros((0, 2), dtype=np.int64)
        self._goal_component = np.zeros(0, dtype=np.int64)
        self._box = np.zeros((0, 4), dtype=np.int64)
        self._margin = np.zeros(0, dtype=np.int64)
        self._offset = np.zeros(0, dtype=np.int64)
        self._size = np.zeros(0, dtype=np.int64)
        self._live: dict[tuple[int, int], int] = {}  # (case, goal cell) -> slot
        self._users: list[int] = []  # robots reading each slot
        self._key: list[tuple[int, int]] = []  # each slot's (case, goal cell)
        self._retired: OrderedDict[tuple[int, int], int] = OrderedDict()  # oldest first
        self._unused: list[int] = []  # slots holding nothing
        self.retarget(goals, np.ones((batch, num_agents), dtype=bool))

    @property
    def nbytes(self) -> int:
        """Bytes the fields' pool holds (allocated, boxes and not yet reclaimed cells)."""
        return int(self.pool.nbytes)

    @property
    def cells_held(self) -> int:
        """Cells of the boxes in use or cached."""
        return int(self._size.sum())

    @property
    def fields_held(self) -> int:
        """Fields searched and held (in use or cached)."""
        return int((self._size > 0).sum())

    def retarget(self, goals: np.ndarray, changed: np.ndarray) -> None:
        """The robots ``changed`` (``B x N``) now head for ``goals`` (``B x N x 2``)."""
        goals = np.asarray(goals, dtype=np.int64)
        height, width = self.obstacles.shape[1:]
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
        picked = goals[cases, robots]
        on_map = ((picked >= 0) & (picked < (height, width))).all(-1)
        cells = np.where(on_map, picked[:, 0] * width + picked[:, 1], -1).tolist()
        for index, (case, robot, cell) in enumerate(zip(cases.tolist(), robots.tolist(), cells)):
            key = (case, cell)
            slot = self._live.get(key)
            if slot is None:
                slot = self._retired.pop(key, None)
                if slot is None:
                    slot = self._new_slot(case, picked[index])
                self._live[key] = slot
                self._key[slot] = key
            self._users[slot] += 1
            self.slot[case, robot] = slot
        while len(self._retired) > self.spare:  # beyond the cache: forget the oldest
            self._unused.append(self._forget(self._retired.popitem(last=False)[1]))
        self.version += 1

    def keep(self, cases: np.ndarray) -> None:
        """Go on with the given cases only (in that order): their slots, compacted."""
        cases = np.asarray(cases, dtype=np.int64)
        self.obstacles, self.goals = self.obstacles[cases], self.goals[cases]
        self.component = self.component[cases]
        slot = self.slot[cases]
        used, inverse = np.unique(slot, return_inverse=True)
        renumber_case = np.full(len(self.slot), -1, dtype=np.int64)
        renumber_case[cases] = np.arange(len(cases))
        self.pool, self._offset = self._packed(used)
        self._end, self._garbage = len(self.pool), 0
        self._case = renumber_case[self._case[used]]
        self._goal, self._goal_component = self._goal[used], self._goal_component[used]
        self._box, self._margin, self._size = self._box[used], self._margin[used], self._size[used]
        self.slot = inverse.reshape(slot.shape).astype(np.int64)
        self._key = [(int(self._case[new]), self._key[old][1]) for new, old in enumerate(used)]
        self._live = {key: slot for slot, key in enumerate(self._key)}
        self._users = np.bincount(self.slot.ravel(), minlength=len(used)).tolist()
        self._retired.clear()
        self._unused = []
        self.version += 1

    def at(self, rows: np.ndarray, cols: np.ndarray, far: int = UNREACHABLE) -> np.ndarray:
        """``B x N x K`` int64 distances of each robot's cells (``rows``/``cols`` ``B x N x K``,
        map coordinates, any cell on or off the map) to its goal; ``far`` where blocked,
        unreachable or off the map."""
        rows, cols = np.broadcast_arrays(rows, cols)
        flat = (self.slot.size, -1)  # one row of reads per robot
        values = self._read(self.slot.ravel(), rows.reshape(flat), cols.reshape(flat))
        return np.where(values == self.sentinel, far, values).reshape(rows.shape)

    def windows(self, positions: np.ndarray, radius: int) -> np.ndarray:
        """``B x N x fov x fov`` int32 (``fov = 2 radius + 1``): each robot's distances to its
        goal over the window centred on it; ``-1`` where blocked, unreachable or off the map."""
        fov = 2 * radius + 1
        height, width = self.obstacles.shape[1:]
        slot = self.slot.ravel()
        steps = np.arange(fov)
        row = positions[..., 0].ravel()[:, None] - radius + steps  # M x fov: the window's rows
        col = positions[..., 1].ravel()[:, None] - radius + steps
        row_on, col_on = (row >= 0) & (row < height), (col >= 0) & (col < width)
        top, bottom, left, right = (side[:, None] for side in self._box[slot].T)
        # Most windows' cells on the map lie in their box: a window is then fov runs of fov
        # cells of the pool (a box's rows are row-major), copied run by run; the cells off
        # the map are read from wherever the runs reach and overwritten below.
        inside = ((row >= top) & (row <= bottom) | ~row_on).all(1)
        inside &= ((col >= left) & (col <= right) | ~col_on).all(1)
        box_width = right - left + 1
        start = self._offset[slot, None] + (row - top) * box_width + col[:, :1] - left
        runs_end = len(self.pool) - fov
        inside &= (((start >= 0) & (start <= runs_end)) | ~row_on).all(1)
        start = np.where(inside[:, None] & row_on, start, 0)
        if runs_end >= 0:
            runs = np.lib.stride_tricks.sliding_window_view(self.pool, fov)
            values = runs[start].astype(np.int32)
        else:
            values = np.full((len(slot), fov, fov), self.unknown, dtype=np.int32)
        values[~(row_on[:, :, None] & col_on[:, None, :])] = self.sentinel
        missed = ~inside | (values == self.unknown).any((1, 2))
        if missed.any():  # the rest cell by cell, boxes grown where they must
            rows = np.repeat(row[missed], fov, axis=1)
            cols = np.tile(col[missed], fov)
            values[missed] = self._read(slot[missed], rows, cols).reshape(-1, fov, fov)
        values[values == self.sentinel] = UNREACHABLE
        return values.reshape(*self.slot.shape, fov, fov)

    def fields(self, far: int = UNREACHABLE, pad: int = 0) -> np.ndarray:
        """``B x N x (H + 2 pad) x (W + 2 pad)`` int32: every robot's own field, as
        :func:`tokf.world.grid.distance_fields` gives them (for tests and small cases: it
        reads, so searches, every cell)."""
        height, width = self.obstacles.shape[1:]
        shape = (height + 2 * pad, width + 2 * pad)
        rows, cols = np.indices(shape).reshape(2, 1, -1) - pad
        values = self._read(self.slot.ravel(), rows, cols)
        values = np.where(values == self.sentinel, far, values).astype(np.int32)
        return values.reshape(*self.slot.shape, *shape)

    def places(self, slots: np.ndarray) -> list[list[int]]:
        """Each slot's box (top, bottom, left, right; inclusive) and where its cells start in
        :attr:`pool` (row-major), as Python ints: for scalar readers, valid while
        :attr:`version` stays (cells outside the box or :attr:`unknown` are read through
        :meth:`read`)."""
        return np.column_stack([self._box[slots], self._offset[slots]]).tolist()

    def read(self, slot: np.ndarray, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        """Flat int64 distances of the cells ``rows``/``cols`` to the goals of fields ``slot``
        (all 1-D, one read each); :attr:`sentinel` where blocked, unreachable or off the map."""
        return self._read(slot, rows[:, None], cols[:, None])[:, 0]

    def _read(self, slot: np.ndarray, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        """``M x K`` reads: ``K`` cells (``rows``/``cols`` ``M x K``, or ``1 x K`` for every
        slot alike) of each of ``M`` fields ``slot``. Reads of cells outside a box or not
        certified grow the boxes (and search them) until every read is certified."""
        values = self._lookup(slot, rows, cols)
        missed = values == self.unknown
        if missed.any():
            rows, cols = np.broadcast_arrays(rows, cols, values)[:2]
            which = np.broadcast_to(slot[:, None], rows.shape)[missed]
            values[missed] = self._read_missed(which, rows[missed], cols[missed])
        return values

    def _lookup(self, slot: np.ndarray, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        """``_read``'s reads answered from the boxes alone: :attr:`unknown` where a box does
        not answer (outside it or not certified)."""
        top, bottom, left, right = self._box[slot].T[..., None]
        inside = (rows >= top) & (rows <= bottom) & (cols >= left) & (cols <= right)
        if len(self.pool):
            index = self._offset[slot, None] + (rows - top) * (right - left + 1) + cols - left
            values = self.pool[np.where(inside, index, 0)].astype(np.int64)
            values[~inside] = self.unknown
        else:
            values = np.full(inside.shape, self.unknown, dtype=np.int64)
        return values

    def _read_missed(self, slot: np.ndarray, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        """1-D reads the boxes do not answer: off the map or off the goal's component
        unreachable at once, the others answered after their boxes grow."""
        height, width = self.obstacles.shape[1:]
        on_map = (rows >= 0) & (rows < height) & (cols >= 0) & (cols < width)
        clipped_rows, clipped_cols = np.clip(rows, 0, height - 1), np.clip(cols, 0, width - 1)
        component = self.component[self._case[slot], clipped_rows, clipped_cols]
        values = np.full(slot.shape, self.sentinel, dtype=np.int64)
        todo = np.flatnonzero(on_map & (component == self._goal_component[slot]))
        while todo.size:
            self._grow(slot[todo], rows[todo], cols[todo])
            found = self._lookup(slot[todo], rows[todo, None], cols[todo, None])[:, 0]
            done = found != self.unknown
            values[todo[done]] = found[done]
            todo = todo[~done]
        return values

    def _grow(self, slot: np.ndarray, rows: np.ndarray, cols: np.ndarray) -> None:
        """Boxes that cover what was read of them (and their goal and old box), with their
        margin, searched again."""
        height, width = self.obstacles.shape[1:]
        slots, inverse = np.unique(slot, return_inverse=True)
        box = self._box[slots].copy()
        empty = box[:, 1] < box[:, 0]
        goal = self._goal[slots]
        box[empty] = goal[empty][:, [0, 0, 1, 1]]
        np.minimum.at(box[:, 0], inverse, rows)
        np.maximum.at(box[:, 1], inverse, rows)
        np.minimum.at(box[:, 2], inverse, cols)
        np.maximum.at(box[:, 3], inverse, cols)
        margin = np.where(empty, MARGIN, 2 * np.maximum(self._margin[slots], MARGIN // 2))
        box += margin[:, None] * np.array([-1, 1, -1, 1])
        box = np.clip(box, 0, [[height - 1, height - 1, width - 1, width - 1]])
        # A box of more than half the map costs about the map's search: take the map, which
        # needs no certificate (small maps always do).
        area = (box[:, 1] - box[:, 0] + 1) * (box[:, 3] - box[:, 2] + 1)
        box[2 * area > height * width] = (0, height - 1, 0, width - 1)
        self._margin[slots] = margin
        self._search(slots, box)

    def _search(self, slots: np.ndarray, boxes: np.ndarray) -> None:
        """Breadth-first in each box (chunks of similar boxes batched), certified, written."""
        clock = time.perf_counter()
        height, width = self.obstacles.shape[1:]
        self.searched += len(slots)
        self.version += 1
        sides = boxes[:, 1::2] - boxes[:, 0::2] + 1  # rows, columns
        order = np.argsort(sides.prod(1), kind="stable")
        start = 0
        while start < len(order):
            # Boxes sorted by area, batched while the chunk's cells (every box cropped to the
            # chunk's largest sides) stay within CHUNK_CELLS.
            stop, (rows_max, cols_max) = start + 1, sides[order[start]].tolist()
            while stop < len(order):
                rows, cols = sides[order[stop]].tolist()
                rows, cols = max(rows, rows_max), max(cols, cols_max)
                if (stop + 1 - start) * rows * cols > CHUNK_CELLS:
                    break
                stop, rows_max, cols_max = stop + 1, rows, cols
            chunk = order[start:stop]
            start = stop
            # The box's cells of the goal's component; the others (and the chunk's padding)
            # blocked: their reads are answered "unreachable" from the box.
            reached = np.zeros((len(chunk), rows_max, cols_max), dtype=bool)
            for index, item in enumerate(chunk.tolist()):
                top, bottom, left, right = boxes[item].tolist()
                slot = int(slots[item])
                crop = self.component[self._case[slot], top : bottom + 1, left : right + 1]
                reached[index, : bottom - top + 1, : right - left + 1] = (
                    crop == self._goal_component[slot]
                )
            box = boxes[chunk]
            goal = self._goal[slots[chunk]]
            local = (goal - box[:, [0, 2]])[:, None]
            found = distance_fields(~reached, local)[:, 0]
            certified = found >= 0
            whole = (box == (0, height - 1, 0, width - 1)).all(1)
            if not whole.all():  # a box spanning the map needs no certificate
                certified &= found <= self._bound(box, goal, rows_max, cols_max)
            codes = np.where(certified, found, np.where(reached, self.unknown, self.sentinel))
            codes = codes.astype(self.dtype)
            for index, item in enumerate(chunk.tolist()):
                rows_used, cols_used = sides[item].tolist()
                self._place(int(slots[item]), boxes[item], codes[index, :rows_used, :cols_used])
        self.search_seconds += time.perf_counter() - clock

    def _bound(self, box: np.ndarray, goal: np.ndarray, rows: int, cols: int) -> np.ndarray:
        """``K x rows x cols``: the shortest a path from each cell of ``K`` boxes to its goal
        can be if it leaves its box: ``|v - g|_1 + 2 s`` (the module's docstring)."""
        height, width = self.obstacles.shape[1:]
        row = box[:, 0, None, None] + np.arange(rows)[None, :, None]
        col = box[:, 2, None, None] + np.arange(cols)[None, None, :]
        goal_row, goal_col = goal[:, 0, None, None], goal[:, 1, None, None]
        top, bottom = box[:, 0, None, None], box[:, 1, None, None]
        left, right = box[:, 2, None, None], box[:, 3, None, None]
        # The fewest steps out of the box from the rectangle spanned by v and g, per side
        # (rows first: broadcast K x rows x 1, then K x 1 x cols), a closed side never.
        up = np.where(top > 0, np.minimum(row, goal_row) - top + 1, _OPEN)
        down = np.where(bottom < height - 1, bottom - np.maximum(row, goal_row) + 1, _OPEN)
        west = np.where(left > 0, np.minimum(col, goal_col) - left + 1, _OPEN)
        east = np.where(right < width - 1, right - np.maximum(col, goal_col) + 1, _OPEN)
        slack = np.minimum(np.minimum(up, down), np.minimum(west, east))
        return np.abs(row - goal_row) + np.abs(col - goal_col) + 2 * slack

    def _place(self, slot: int, box: np.ndarray, codes: np.ndarray) -> None:
        """Write a slot's searched box into the pool (its old cells become garbage)."""
        self._garbage += int(self._size[slot])
        self._size[slot] = 0
        size = codes.size
        if self._end + size > len(self.pool):
            if self._garbage > self._end // 2:
                self._compact()
            if self._end + size > len(self.pool):
                grown = np.empty(max(self._end + size, len(self.pool) * 3 // 2), dtype=self.dtype)
                grown[: self._end] = self.pool[: self._end]
                self.pool = grown
        self.pool[self._end : self._end + size] = codes.ravel()
        self._offset[slot], self._size[slot] = self._end, size
        self._box[slot] = box
        self._end += size

    def _packed(self, slots: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The pool holding only ``slots``' cells, in that order, and their new offsets."""
        sizes = self._size[slots]
        offsets = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.int64)
        pool = np.empty(int(sizes.sum()), dtype=self.dtype)
        for slot, offset, size in zip(slots.tolist(), offsets.tolist(), sizes.tolist()):
            old = int(self._offset[slot])
            pool[offset : offset + size] = self.pool[old : old + size]
        return pool, offsets

    def _compact(self) -> None:
        """Drop the garbage: every slot's cells moved to the front of the pool."""
        slots = np.flatnonzero(self._size > 0)
        pool, offsets = self._packed(slots)
        self.pool[: len(pool)] = pool
        self._offset[slots] = offsets
        self._end, self._garbage = len(pool), 0
        self.version += 1

    def _new_slot(self, case: int, goal: np.ndarray) -> int:
        """A slot for a goal the store does not hold (nothing searched yet: reads do it)."""
        if self._unused:
            slot = self._unused.pop()
        elif self._retired and len(self._retired) >= self.spare:
            slot = self._forget(self._retired.popitem(last=False)[1])
        else:
            slot = len(self._key)
            self._key.append((-1, -1))
            self._users.append(0)  # a list: one append per new slot, no copy of the others
            if slot >= len(self._case):  # grow by half again: amortized copies
                grown = max(slot + 1, len(self._case) * 3 // 2)
                self._case = _grown(self._case, grown)
                self._goal = _grown(self._goal, grown)
                self._goal_component = _grown(self._goal_component, grown)
                self._box = _grown(self._box, grown)
                self._margin = _grown(self._margin, grown)
                self._offset = _grown(self._offset, grown)
                self._size = _grown(self._size, grown)
        height, width = self.obstacles.shape[1:]
        row, col = (int(value) for value in goal)
        on_map = 0 <= row < height and 0 <= col < width
        self._case[slot], self._goal[slot] = case, goal
        component = int(self.component[case, row, col]) if on_map else -1
        # A goal off the map or on an obstacle: no cell reaches it (-2 matches no component).
        self._goal_component[slot] = component if component >= 0 else -2
        self._box[slot] = (0, -1, 0, -1)
        self._margin[slot] = 0
        return slot

    def _forget(self, slot: int) -> int:
        """Drop a slot's field (its cells garbage): the slot, free for another goal."""
        self._garbage += int(self._size[slot])
        self._size[slot] = 0
        self._box[slot] = (0, -1, 0, -1)
        return slot


def _grown(values: np.ndarray, length: int) -> np.ndarray:
    grown = np.zeros((length, *values.shape[1:]), dtype=values.dtype)
    grown[: len(values)] = values
    return grown
