"""Obstacle tracks from a people tracker's frames, resampled to the planner's interval.

:class:`Tracker` is the same whether a robot's perception feeds it (through
:class:`probavoid.control.ControlLoopPlanner`) or the simulator's perception model
(:mod:`probavoid.sim.perception`). It imports nothing of probavoid's but its checks and
its compiled resampling (:mod:`probavoid._resample`, numba, loaded on first use), so both
can use it.
"""

from __future__ import annotations

import math
from collections.abc import Hashable, Iterable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from probavoid._checks import positive

__all__ = ["MAX_HISTORY", "NEW_TRACK_SPEED", "PERSON_ACCELERATION", "Tracker", "TrackerStats"]

FloatArray = NDArray[np.float64]

#: Positions of each obstacle handed to the planner per step (most recent last): the
#: simulator's histories and the tracker's.
MAX_HISTORY = 20

#: Two times closer than this fraction of ``dt`` are the same sample time (resampling a
#: track observed exactly every ``dt`` returns its observations, bit for bit).
_TIME_SNAP = 1e-9


#: m/s², the standard deviation of a walking person's accelerations: the process noise of
#: the tracker's filter (``Tracker(noise=...)``).
PERSON_ACCELERATION = 1.0
#: m/s, the standard deviation of a new track's unknown velocity (people walk at 1–1.5 m/s).
NEW_TRACK_SPEED = 1.5


class _ConstantVelocity:
    """A constant-velocity Kalman filter of one track: state ``(x, y, vx, vy)``, position
    measurements of standard deviation ``noise``, white accelerations of
    :data:`PERSON_ACCELERATION` between them."""

    def __init__(self, t: float, q: FloatArray, noise: float) -> None:
        self.t = t
        self.r = noise * noise
        self.x = np.array([q[0], q[1], 0.0, 0.0])
        self.p = np.diag([self.r, self.r, NEW_TRACK_SPEED**2, NEW_TRACK_SPEED**2])

    def update(self, t: float, q: FloatArray) -> None:
        dt = t - self.t
        self.t = t
        f = np.eye(4)
        f[0, 2] = f[1, 3] = dt
        a2 = PERSON_ACCELERATION**2
        qq = np.zeros((4, 4))
        qq[0, 0] = qq[1, 1] = a2 * dt**3 / 3
        qq[0, 2] = qq[2, 0] = qq[1, 3] = qq[3, 1] = a2 * dt**2 / 2
        qq[2, 2] = qq[3, 3] = a2 * dt
        x = f @ self.x
        p = f @ self.p @ f.T + qq
        s = p[:2, :2] + self.r * np.eye(2)
        k = p[:, :2] @ np.linalg.inv(s)
        self.x = x + k @ (q - x[:2])
        self.p = p - k @ p[:2, :]

    def position(self) -> FloatArray:
        return np.array(self.x[:2])


class _Store:
    """Every track's observations in one pair of arrays, a row per track: times ``(rows,
    capacity)`` and positions ``(rows, capacity, 2)``, so that the resampling reads them
    all in place, in one compiled call. Rows are handed out and taken back; either array
    doubles when it runs out."""

    __slots__ = ("t", "q", "_free")

    def __init__(self, rows: int = 16, capacity: int = 32) -> None:
        self.t = np.empty((rows, capacity))
        self.q = np.empty((rows, capacity, 2))
        self._free = list(range(rows - 1, -1, -1))

    def take(self) -> int:
        """A free row."""
        if not self._free:
            rows, cap = self.t.shape
            self.t = np.concatenate([self.t, np.empty((rows, cap))])
            self.q = np.concatenate([self.q, np.empty((rows, cap, 2))])
            self._free = list(range(2 * rows - 1, rows - 1, -1))
        return self._free.pop()

    def give_back(self, row: int) -> None:
        self._free.append(row)

    def widen(self) -> None:
        """Twice the columns, every row kept."""
        rows, cap = self.t.shape
        t, q = np.empty((rows, 2 * cap)), np.empty((rows, 2 * cap, 2))
        t[:, :cap], q[:, :cap] = self.t, self.q
        self.t, self.q = t, q


class _Track:
    """One track's observations, oldest first: times ``(n,)`` and positions ``(n, 2)``,
    the columns ``lo:hi`` of its row of a :class:`_Store` (appending and dropping the
    oldest are O(1); :meth:`times` and :meth:`positions` are views). :meth:`release` gives
    the row back."""

    __slots__ = ("_store", "row", "lo", "hi", "last_time", "last_x", "last_y")

    def __init__(self, store: _Store) -> None:
        self._store = store
        self.row = store.take()
        self.lo = self.hi = 0
        #: The newest observation, as Python floats (read at every frame).
        self.last_time = self.last_x = self.last_y = math.nan

    def __len__(self) -> int:
        return self.hi - self.lo

    def append(self, t: float, q: FloatArray) -> None:
        st, row = self._store, self.row
        if self.hi == st.t.shape[1]:
            n = self.hi - self.lo
            if 2 * n <= st.t.shape[1]:  # the dropped half makes room: move down
                st.t[row, :n] = st.t[row, self.lo : self.hi]
                st.q[row, :n] = st.q[row, self.lo : self.hi]
                self.lo, self.hi = 0, n
            else:
                st.widen()
        st.t[row, self.hi] = t
        st.q[row, self.hi] = q
        self.hi += 1
        self.last_time, (self.last_x, self.last_y) = float(t), st.q[row, self.hi - 1].tolist()

    def clear(self) -> None:
        self.lo = self.hi = 0

    def release(self) -> None:
        self._store.give_back(self.row)

    def drop_before(self, t: float, horizon: float) -> None:
        """Drop the oldest observations while the next one is ``horizon`` or more before
        ``t`` (keep what the longest history can reach, plus one observation before it)."""
        times = self._store.t[self.row]
        while self.lo + 1 < self.hi and t - times[self.lo + 1] >= horizon:
            self.lo += 1

    def times(self) -> FloatArray:
        return self._store.t[self.row, self.lo : self.hi]

    def positions(self) -> FloatArray:
        return self._store.q[self.row, self.lo : self.hi]


@dataclass
class TrackerStats:
    """What :meth:`Tracker.update` received and what it did about it (counts).

    Frames: ``frames`` taken; ``out_of_order`` (older than the latest, dropped),
    ``repeated_time`` (the latest frame's time again, dropped; ``duplicate_frames`` of
    them the same frame again), ``bad_time`` (a time that is not a finite number,
    dropped). Observations: ``observations`` taken; ``non_finite`` (a NaN or infinite
    coordinate, dropped), ``duplicate_ids`` (an id twice in one frame: the first kept),
    ``jumps`` (an id that moved farther than ``max_speed × gap + jump_m`` since its last
    observation: a new track under that id), ``reused_ids`` (an id back after
    ``forget_after``: a new track), ``coasted`` (track-frames a visible track was kept
    through without being seen)."""

    frames: int = 0
    out_of_order: int = 0
    repeated_time: int = 0
    duplicate_frames: int = 0
    bad_time: int = 0
    observations: int = 0
    non_finite: int = 0
    duplicate_ids: int = 0
    jumps: int = 0
    reused_ids: int = 0
    coasted: int = 0

    def as_dict(self) -> dict[str, int]:
        return dict(self.__dict__)


class Tracker:
    """Obstacle tracks from timestamped observations, resampled to the planner's interval.

    Each :meth:`update` is one complete perception frame: the time ``t`` (seconds, any
    origin) and the position of every obstacle seen then, by id. An obstacle is *visible*
    while it was seen within the last ``keep_s`` seconds: a person missed by a frame or
    two is kept, carried forward at their last velocity, rather than forgotten at once. A
    track survives absences of up to ``forget_after`` seconds (the history is interpolated
    across the gap); after a longer absence the id starts a new track.

    What a real tracker sends is taken, or repaired, never refused: a frame out of time
    order, a repeated time, a non-finite time is dropped; a NaN or infinite coordinate is
    dropped; an id twice in a frame keeps its first position; an id that jumps farther than
    a person can walk starts a new track. Each is counted in :attr:`stats`. What no stream
    could mean is a ``ValueError``: a position that is not two numbers, a frame that is
    not ``{id: (x, y)}`` or ``(id, (x, y))`` pairs, bad parameters.

    :meth:`histories` resamples every visible track at the planner's interval ``dt``:
    sample times ``t_ref, t_ref - dt, t_ref - 2 dt, ...`` back to the track's first
    observation (at most ``max_history`` samples), each position interpolated linearly
    between the two observations around it. ``t_ref`` is the latest frame's time, or a
    later time ``t`` given to :meth:`histories` (the control cycle's): then the tracks are
    extrapolated at their last observed velocity — at most ``max_extrapolation`` seconds
    (default ``dt``) past the latest frame, plus the time a kept track has gone unseen —
    so the planner predicts from "now", not from the last frame. Observations arriving
    exactly every ``dt`` come back unchanged.

    Assumptions: positions are in the planner's frame (metres); within a frame all
    positions are simultaneous; motion between two observations is linear.

    Parameters
    ----------
    dt : the planner's observation interval, seconds (e.g. 0.25 for the crowd suite).
    max_history : samples per history (the simulator hands planners 20).
    forget_after : seconds an id may be missing before its track is dropped.
    max_extrapolation : seconds a track may be carried past the latest frame.
    keep_s : seconds a track stays visible without being seen (at most ``forget_after``).
    max_speed, jump_m : an id that moves farther than ``max_speed × gap + jump_m`` (m/s,
        m) between two observations ``gap`` seconds apart is a new track (``jump_m``
        keeps a tracker's noise from splitting a track).
    noise : m, the standard deviation of the positions' error, if known (a tracker's
        stated accuracy). With ``noise > 0`` each track is filtered, a constant-velocity
        Kalman filter whose process noise is a person's accelerations
        (:data:`PERSON_ACCELERATION`), and the histories are the filtered positions;
        ``0`` (default): the positions as they came.
    """

    def __init__(
        self,
        dt: float,
        max_history: int = MAX_HISTORY,
        forget_after: float = 1.0,
        max_extrapolation: float | None = None,
        keep_s: float = 0.5,
        max_speed: float = 4.0,
        jump_m: float = 0.5,
        noise: float = 0.0,
    ) -> None:
        self.dt = positive(dt, "dt")
        if int(max_history) != max_history or max_history < 1:
            raise ValueError(f"max_history: must be a positive integer, got {max_history!r}")
        self.max_history = int(max_history)
        self.forget_after = positive(forget_after, "forget_after", allow_zero=True)
        self.max_extrapolation = positive(
            self.dt if max_extrapolation is None else max_extrapolation,
            "max_extrapolation",
            allow_zero=True,
        )
        self.keep_s = positive(keep_s, "keep_s", allow_zero=True)
        if self.keep_s > self.forget_after:
            raise ValueError(f"keep_s: must be at most forget_after ({self.forget_after}), "
                             f"got {keep_s!r}")
        self.max_speed = positive(max_speed, "max_speed")
        self.jump_m = positive(jump_m, "jump_m", allow_zero=True)
        self.noise = positive(noise, "noise", allow_zero=True)
        self._filters: dict[Hashable, _ConstantVelocity] = {}
        #: Counts of what :meth:`update` took, dropped and repaired (:class:`TrackerStats`).
        self.stats = TrackerStats()
        self._tracks: dict[Hashable, _Track] = {}
        self._store = _Store()
        self._visible: list[Hashable] = []
        self._t: float | None = None
        self._last_frame: dict[Hashable, FloatArray] = {}
        self._cache: tuple[float, list[Hashable], list[FloatArray]] | None = None

    @property
    def time(self) -> float | None:
        """Time of the latest frame (``None`` before the first)."""
        return self._t

    @property
    def ids(self) -> list[Hashable]:
        """Ids in the latest frame, in the order they were first tracked."""
        return list(self._visible)

    def reset(self) -> None:
        """Forget every track."""
        self._tracks.clear()
        self._store = _Store()
        self._filters.clear()
        self._visible = []
        self._t = None
        self._last_frame = {}
        self._cache = None
        self.stats = TrackerStats()

    def ages(self) -> list[float]:
        """Seconds since each visible track (in the order of :attr:`ids`) was last seen,
        at the latest frame: 0 for those in it."""
        if self._t is None:
            return []
        return [self._t - self._tracks[oid].last_time for oid in self._visible]

    def update(
        self, t: float, observations: Mapping[Hashable, ArrayLike] | Iterable[tuple[Hashable, Any]]
    ) -> None:
        """Add the frame seen at time ``t``: ``{id: (x, y)}`` (or ``(id, (x, y))`` pairs).
        A frame or an observation a stream may send but no track can take is dropped and
        counted in :attr:`stats` (the class docstring)."""
        frame = self._read_frame(observations)
        try:
            t = float(t)
        except (TypeError, ValueError):
            raise ValueError(f"t: expected a number, got {t!r}") from None
        if not math.isfinite(t):
            self.stats.bad_time += 1
            return
        if self._t is not None and t <= self._t + _TIME_SNAP * self.dt:
            if t < self._t - _TIME_SNAP * self.dt:
                self.stats.out_of_order += 1
            else:
                self.stats.repeated_time += 1
                if frame.keys() == self._last_frame.keys() and all(
                    np.array_equal(frame[k], self._last_frame[k]) for k in frame
                ):
                    self.stats.duplicate_frames += 1
            return
        self.stats.frames += 1
        self.stats.observations += len(frame)
        horizon = (self.max_history + 1) * self.dt + self.forget_after
        for oid in list(self._tracks):
            if t - self._tracks[oid].last_time > self.forget_after + _TIME_SNAP * self.dt:
                self._tracks.pop(oid).release()  # gone: a later sighting is a new track
                self._filters.pop(oid, None)
                if oid in frame:
                    self.stats.reused_ids += 1
        for oid, q in frame.items():
            track = self._tracks.get(oid)
            if track is None:
                track = self._tracks[oid] = _Track(self._store)
            elif len(track):
                gap = t - track.last_time
                qx, qy = q.tolist()
                dist = float(np.hypot(qx - track.last_x, qy - track.last_y))
                if dist > self.max_speed * gap + self.jump_m:
                    self.stats.jumps += 1  # not the same person: a new track
                    track.clear()
                    self._filters.pop(oid, None)
            if self.noise > 0:
                kf = self._filters.get(oid)
                if kf is None:
                    kf = self._filters[oid] = _ConstantVelocity(t, q, self.noise)
                else:
                    kf.update(t, q)
                q = kf.position()
            track.append(t, q)
            track.drop_before(t, horizon)
        keep = self.keep_s + _TIME_SNAP * self.dt
        self._visible = [oid for oid, tr in self._tracks.items() if t - tr.last_time <= keep]
        self.stats.coasted += sum(oid not in frame for oid in self._visible)
        self._t = t
        self._last_frame = frame
        self._cache = None

    def _read_frame(
        self, observations: Mapping[Hashable, ArrayLike] | Iterable[tuple[Hashable, Any]]
    ) -> dict[Hashable, FloatArray]:
        """The frame's finite positions by id (the first of a repeated id); a position
        that is not two numbers is a ``ValueError``."""
        try:
            items = list(observations.items() if isinstance(observations, Mapping)
                         else observations)  # fmt: skip
        except TypeError:
            raise ValueError("observations: expected {id: (x, y)} or (id, (x, y)) pairs, "
                             f"got {type(observations).__name__}") from None
        frame: dict[Hashable, FloatArray] = {}
        for item in items:
            try:
                oid, p = item
            except (TypeError, ValueError):
                raise ValueError(
                    f"observations: expected (id, (x, y)) pairs, got {item!r}"
                ) from None
            try:
                q = np.asarray(p, dtype=np.float64)
            except (TypeError, ValueError):
                raise ValueError(f"observations[{oid!r}]: expected (x, y), got {p!r}") from None
            if q.shape != (2,):
                raise ValueError(f"observations[{oid!r}]: expected (x, y), got shape {q.shape}")
            qx, qy = q.tolist()
            if not (math.isfinite(qx) and math.isfinite(qy)):
                self.stats.non_finite += 1
                continue
            if oid in frame:
                self.stats.duplicate_ids += 1
                continue
            frame[oid] = q.copy()
        return frame

    def histories(self, t: float | None = None) -> list[FloatArray]:
        """The visible obstacles' histories ``(T_i, 2)``, oldest first, ``dt`` apart,
        ending at ``t`` (default: the latest frame); in the order of :attr:`ids`."""
        return self.snapshot(t)[1]

    def snapshot(self, t: float | None = None) -> tuple[list[Hashable], list[FloatArray]]:
        """``(ids, histories)`` — see :meth:`histories`."""
        if self._t is None:
            return [], []
        t_ref = self._t if t is None else float(t)
        if t_ref < self._t - _TIME_SNAP * self.dt:
            raise ValueError(f"t: {t_ref} is before the latest frame at {self._t}")
        t_ref = max(t_ref, self._t)
        if self._cache is not None and self._cache[0] == t_ref:
            return list(self._cache[1]), list(self._cache[2])
        ids = list(self._visible)
        hists = self._resample_all(ids, t_ref)
        self._cache = (t_ref, ids, hists)
        return list(ids), list(hists)

    def _resample_all(self, ids: list[Hashable], t_ref: float) -> list[FloatArray]:
        """Every track of ``ids`` resampled at ``t_ref, t_ref - dt, ...`` (the class
        docstring), in one compiled pass (:mod:`probavoid._resample`)."""
        if not ids:
            return []
        from probavoid._resample import resample_rows

        at = np.array([(tr.row, tr.lo, tr.hi) for tr in map(self._tracks.__getitem__, ids)],
                      dtype=np.intp)  # fmt: skip
        latest = self._t if self._t is not None else t_ref
        st = self._store
        out, offsets, counts = resample_rows(
            st.t, st.q, at[:, 0], at[:, 1], at[:, 2], self.max_history, float(t_ref), self.dt,
            self.max_extrapolation, float(latest), _TIME_SNAP)  # fmt: skip
        return [out[o : o + c] for o, c in zip(offsets.tolist(), counts.tolist(), strict=True)]
