"""One planning step of the potential-field planners, fused over (episodes, obstacles).

eq (1)–(14) (the prediction region of every obstacle), ``X_d`` (the closest point of each
region), eq (15)–(21) (the field and the step) for many robots at once, on one of two
backends with the same results:

- ``"numba"`` — the compiled kernel of :mod:`probavoid._jit` (default when numba is
  installed; imported and, the first time after install, compiled on first use);
- ``"numpy"`` — the library's own vectorised functions
  (:func:`~probavoid.prediction.masked_movement_statistics`,
  :func:`~probavoid.region.nearest_point_on_ellipse`,
  :meth:`~probavoid.field.PotentialField.step` and friends), unchecked.

Choose with :func:`set_backend` / :func:`use_backend`, or the environment variable
``PROBAVOID_KERNEL=numba|numpy|auto`` (``auto``: numba if importable). The compiled batch
engine runs on one thread unless :func:`set_threads` or ``PROBAVOID_THREADS`` says more.

A :class:`FieldKernel` describes what a stateless planner computes (``straight``, ``apf``,
``paper``; see :meth:`probavoid.planners.Planner.kernel`). Histories reach the kernel
padded: ``positions (E, T, N, 2)`` with a count per obstacle of the valid positions at the
end of its window (0: absent).

A :class:`~probavoid.sim.scenario.RandomWalk` (obstacles drawing speed and heading every
step) is drawn by the compiled kernel itself (:class:`Walk`, :func:`walk_tracks`): numpy's
``default_rng(seed)`` numbers, bit for bit, without a numpy generator per seed — when the
compiled ``cos`` / ``sin`` are numpy's (:func:`compiled_walk`; else numpy draws them).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import cache, cached_property
from typing import TYPE_CHECKING, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from probavoid._backend import (
    BACKENDS,
    ENV_VAR,
    THREADS_VAR,
    Backend,
    backend,
    jit,
    set_backend,
    set_threads,
    threads,
    use_backend,
)
from probavoid.field import Repulsion, _repulsions, _step
from probavoid.prediction import _masked_movement_statistics

if TYPE_CHECKING:
    from probavoid.sim.scenario import RandomWalk

__all__ = [
    "BACKENDS",
    "ENV_VAR",
    "THREADS_VAR",
    "Backend",
    "FieldKernel",
    "Walk",
    "backend",
    "compiled_walk",
    "jit",
    "plan_histories",
    "plan_tracks",
    "plan_windows",
    "set_backend",
    "set_threads",
    "threads",
    "use_backend",
    "walk_tracks",
]

FloatArray = NDArray[np.float64]
Mode = Literal["straight", "apf", "paper"]

_MODES: dict[str, int] = {"straight": 0, "apf": 1, "paper": 2}


@dataclass(frozen=True)
class FieldKernel:
    """What a stateless planner computes each step (the parameters of its planner).

    Attributes
    ----------
    mode : ``"straight"`` (to the goal, blind), ``"apf"`` (Khatib on the obstacles' current
        positions) or ``"paper"`` (the paper's prediction regions).
    c1, c2, p0, d_min, repulsion : the field's, :class:`~probavoid.field.PotentialField`.
    window, k, horizon : the region's, :func:`~probavoid.region.predict_region`.
    v : speed in m/s; ``None`` uses each episode's robot speed.
    """

    mode: Mode
    c1: float = 0.010
    c2: float = 3.5e-3
    p0: float = 1.0
    d_min: float = 1e-3
    repulsion: Repulsion = "paper"
    window: int = 5
    k: float = 2.0
    horizon: int = 1
    v: float | None = None

    @property
    def code(self) -> int:
        return _MODES[self.mode]

    @property
    def positions(self) -> int:
        """How many of the most recent positions of a history the planner reads."""
        return {"straight": 0, "apf": 2, "paper": self.window + 1}[self.mode]

    @cached_property
    def params(self) -> FloatArray:
        """The parameter vector of the compiled kernel (layout: ``probavoid._jit``)."""
        return np.array(
            [self.c1, self.c2, self.p0, self.d_min, float(self.repulsion == "gradient"),
             self.k, float(self.window), float(self.horizon)],
            dtype=np.float64,
        )

    def reach(self, speed: ArrayLike, dt: float) -> FloatArray:
        """Step length per episode: ``v dt`` (``v``: this kernel's, else ``speed``)."""
        v = np.asarray(speed, dtype=np.float64) if self.v is None else np.float64(self.v)
        return np.asarray(np.broadcast_to(v * dt, np.shape(speed)), dtype=np.float64)


# --- the numpy path --------------------------------------------------------------------------


def _towards(x: FloatArray, goal: FloatArray, reach: FloatArray) -> FloatArray:
    """The straight planner, vectorised (``planners.potential._step_towards``)."""
    delta = goal - x
    dist = np.hypot(delta[..., 0], delta[..., 1])[..., None]
    r = reach[..., None]
    with np.errstate(divide="ignore", invalid="ignore"):
        moved = x + r * delta / dist
    return np.where(dist <= r, goal, moved)


def _numpy_plan(
    spec: FieldKernel, x: FloatArray, goal: FloatArray, hist: FloatArray,
    count: NDArray[np.integer], reach: FloatArray,
) -> FloatArray:
    """``hist (E, N, H, 2)`` with ``count (E, N)`` valid positions at the end of each row."""
    if spec.mode == "straight" or hist.shape[1] == 0:
        if spec.mode == "straight":
            return _towards(x, goal, reach)
        return np.asarray(_step(x, goal, -spec.c1 * (x - goal), reach), dtype=np.float64)
    H = hist.shape[2]
    valid = np.arange(H) >= H - count[..., None]  # (E, N, H)
    last = hist[..., -1, :]
    if H >= 2:
        moved = (valid[..., -1] & valid[..., -2])[..., None]
        vel = np.where(moved, last - hist[..., -2, :], 0.0)
    else:
        vel = np.zeros_like(last)
    if spec.mode == "apf":
        mean, cov, k = last, np.zeros(last.shape + (2,)), 0.0
    else:
        _, cov = _masked_movement_statistics(hist, valid, spec.window)
        mean, cov, k = last + spec.horizon * vel, spec.horizon * cov, spec.k
    rep = _repulsions(
        x, goal, mean, cov, k, vel, count > 0, spec.c2, spec.p0, spec.repulsion, spec.d_min
    )
    force = -spec.c1 * (x - goal) + rep.sum(axis=-2)  # eq (17), (19)
    return np.asarray(_step(x, goal, force, reach), dtype=np.float64)


# --- entry points ----------------------------------------------------------------------------


def plan_tracks(
    spec: FieldKernel,
    x: FloatArray,
    goal: FloatArray,
    positions: FloatArray,
    runs: NDArray[np.integer],
    t: int,
    reach: FloatArray,
    idx: NDArray[np.intp],
    max_history: int,
) -> FloatArray:
    """The simulator's step: robots ``x[idx]`` against obstacles ``positions (E, S+1, N, 2)``
    at sample ``t``, ``runs[e, t, j]`` being how many consecutive samples up to ``t``
    obstacle ``j`` has been present (its history, at most ``max_history``). Returns
    ``(len(idx), 2)`` next positions. Arrays are trusted (the engine built them)."""
    H = min(spec.positions, max_history, t + 1)
    if backend() == "numba":
        out = np.empty((idx.shape[0], 2))
        jit().plan_tracks(
            spec.code, spec.params, x, goal, positions, runs, t, t, H, reach, idx, out
        )
        return out
    window = positions[idx, t + 1 - H : t + 1].transpose(0, 2, 1, 3)  # (M, N, H, 2)
    count = np.minimum(runs[idx, t], H)
    return _numpy_plan(spec, x[idx], goal[idx], window, count, reach[idx])


def plan_windows(
    spec: FieldKernel,
    x: FloatArray,
    goal: FloatArray,
    hist: FloatArray,
    count: NDArray[np.integer],
    reach: FloatArray,
) -> FloatArray:
    """``E`` robots ``x, goal (E, 2)``; obstacle histories ``hist (E, N, H, 2)`` (most recent
    last) of which the last ``count (E, N)`` positions are valid. Returns ``(E, 2)``."""
    E, N, H = hist.shape[:3]
    if backend() == "numba":
        out = np.empty((E, 2))
        pos = np.ascontiguousarray(hist.transpose(0, 2, 1, 3))  # (E, H, N, 2)
        runs = np.ascontiguousarray(count, dtype=np.int64)[:, None, :]
        H_used = min(spec.positions, H)
        jit().plan_tracks(
            spec.code, spec.params, np.ascontiguousarray(x), np.ascontiguousarray(goal),
            pos, runs, H - 1, 0, H_used, np.ascontiguousarray(reach),
            np.arange(E, dtype=np.intp), out,
        )
        return out
    H_used = min(spec.positions, H)
    window = hist[:, :, H - H_used :] if H_used else hist[:, :, :0]
    return _numpy_plan(spec, x, goal, window, np.minimum(count, H_used), reach)


_BAD = {1: "x", 2: "goal", 3: "histories"}


def plan_histories(
    spec: FieldKernel,
    x: FloatArray,
    goal: FloatArray,
    hist: FloatArray,
    lengths: NDArray[np.int64],
    reach: float,
) -> FloatArray | str:
    """One robot, ``hist (N, T, 2)`` C-contiguous, row ``j`` valid in its last
    ``lengths[j]`` entries. Returns the next position, or the name of the argument that
    holds a NaN or infinite value (nothing planned): the caller raises the error."""
    if backend() == "numba":
        out = np.empty(2)
        status = jit().plan_histories(
            spec.code, spec.params, x, goal, hist.transpose(1, 0, 2)[None], lengths,
            spec.positions, reach, out,
        )
        return _BAD[status] if status else out
    if not np.isfinite(x).all():
        return "x"
    if not np.isfinite(goal).all():
        return "goal"
    T = hist.shape[1]
    valid = np.arange(T) >= T - lengths[:, None]
    if not np.isfinite(hist[valid]).all():
        return "histories"
    H_used = min(spec.positions, T)
    window = hist[None, :, T - H_used :] if H_used else hist[None, :, :0]
    count = np.minimum(lengths, H_used)[None]
    return _numpy_plan(spec, x[None], goal[None], window, count, np.array([reach]))[0]


# --- the obstacles' random walk, drawn by the compiled kernel -------------------------------


@cache
def _trig_is_numpys() -> bool:
    """Whether the compiled ``cos`` / ``sin`` give numpy's numbers (both call the C library
    on most machines; a numpy built with SVML would not): probed once on angles of every
    quadrant and the motions' headings."""
    x = np.concatenate([
        np.linspace(-8 * np.pi, 8 * np.pi, 4099),
        np.deg2rad(np.arange(-360.0, 360.0, 0.173)),
        np.deg2rad(np.random.default_rng(0).uniform(-300.0, 300.0, 4096)),
    ])
    c, s = np.empty_like(x), np.empty_like(x)
    jit().trig(x, c, s)
    return bool(np.array_equal(c, np.cos(x)) and np.array_equal(s, np.sin(x)))


def compiled_walk() -> bool:
    """Whether the compiled kernel draws random walks (the numba backend, and its ``cos`` /
    ``sin`` equal numpy's: the same numbers either way)."""
    return backend() == "numba" and _trig_is_numpys()


def seed_words(seeds: Sequence[int]) -> NDArray[np.uint64]:
    """``(E, 4)`` ``numpy.random.SeedSequence(seed).generate_state(4, np.uint64)`` of each
    seed (non-negative integers): compiled below ``2**64``, numpy's own above."""
    E = len(seeds)
    out = np.empty((E, 4), dtype=np.uint64)
    try:
        arr = np.asarray(seeds, dtype=np.uint64)
    except OverflowError:
        arr = None
    if arr is None or arr.shape != (E,):
        big = [i for i, s in enumerate(seeds) if int(s) >= 2**64]
        arr = np.array([0 if int(s) >= 2**64 else int(s) for s in seeds], dtype=np.uint64)
    else:
        big = []
    jit().seed_words(arr, out)
    for i in big:
        out[i] = np.random.SeedSequence(int(seeds[i])).generate_state(4, np.uint64)
    return out


class Walk:
    """The motion of ``E`` episodes of one :class:`~probavoid.sim.scenario.RandomWalk`,
    drawn on demand by the compiled kernel.

    ``positions (E, steps + 1, N, 2)`` holds the samples drawn so far: ``made (E,)`` of
    them per episode (the first, the starts, at once). :meth:`fill` draws on; the engine's
    kernel draws one sample ahead of the robot. Each episode keeps its generators' state
    (``rng (E, 6)``: speed cursor, offset cursor, increment) and the running sums of its
    moves (``cum (E, N, 2)``), so drawing on later gives the numbers of drawing at once.
    """

    def __init__(self, walk: RandomWalk, seeds: Sequence[int]) -> None:
        E, N = len(seeds), walk.n_obstacles
        self.walk = walk
        self.params = walk.params()
        self.start = np.ascontiguousarray(walk.start, dtype=np.float64).reshape(N, 2)
        self.heading = np.ascontiguousarray(walk.heading_deg, dtype=np.float64).reshape(N)
        # Untouched pages cost nothing: the samples after an episode's end are only
        # written if its tracks are asked for.
        self.positions = np.zeros((E, walk.steps + 1, N, 2))
        self.rng = np.empty((E, 6), dtype=np.uint64)
        self.cum = np.empty((E, N, 2))
        self.made = np.zeros(E, dtype=np.int64)
        jit().walk_start(
            np.arange(E, dtype=np.intp), self.params, seed_words(seeds), self.start, self.rng,
            self.cum, self.positions, self.made,
        )

    @property
    def n_episodes(self) -> int:
        return int(self.positions.shape[0])

    @property
    def n_samples(self) -> int:
        return int(self.positions.shape[1])

    def fill(self, idx: NDArray[np.intp], upto: int | None = None) -> None:
        """Episodes ``idx`` drawn on to ``upto`` samples (default: all)."""
        upto = self.n_samples if upto is None else min(int(upto), self.n_samples)
        idx = np.ascontiguousarray(idx, dtype=np.intp)
        if idx.size and int(self.made[idx].min()) < upto:
            jit().walk_fill(
                idx, upto, self.params, self.start, self.heading, self.rng, self.cum,
                self.positions, self.made,
            )


def walk_tracks(walk: RandomWalk, seeds: Sequence[int]) -> FloatArray:
    """``(E, steps + 1, N, 2)``: the whole motion of every seed, drawn by the compiled
    kernel (see :func:`compiled_walk`); equal to numpy's."""
    w = Walk(walk, seeds)
    w.fill(np.arange(len(seeds), dtype=np.intp))
    return w.positions
