"""``sampled``: a sampled, chance-constrained MPC over the obstacles' observed moves.

A different planner class from ``predictive`` (no potential field): each step it scores a
fixed set of short open-loop plans against sampled futures of every obstacle and takes
the cheapest plan's first step.

- **plans** (:func:`robot_plans`): each of ``headings`` directions at full and half speed,
  held for each of ``holds`` steps, then straight at the goal at full speed (stopping on
  it); standing still as long; and straight at the goal. Each is
  :meth:`SampledPlanner.steps` long: ``horizon`` steps, or ``horizon_s`` seconds if more.
- **futures** (:meth:`SampledPlanner.futures`): ``futures`` paths of every obstacle over
  the horizon, a move drawn afresh each step from what its last ``window`` observed moves
  say (a random walk with the obstacle's own distribution of moves): the speed and the
  heading (relative to the mean direction seen) are drawn independently and uniformly
  between the least and the greatest seen, each range widened by ``range / (k - 1)`` at
  both ends for ``k`` moves seen — so an obstacle that has only ever moved forwards is
  never sampled moving back. With one move seen, each future move is that move plus a
  Gaussian jitter of half its length. An obstacle seen once may go anywhere within
  ``unknown_speed × dt`` each step.
- **risk** (:func:`plan_risk`, the mean of :func:`plan_hits`): the share of futures a
  plan hits — comes within both radii plus ``margin``, swept over each step — each hit
  weighted ``gamma ** (t - 1)`` for the step ``t`` of its first contact (sooner is worse).
- **cost**: the plan's mean distance to the goal over the horizon, per robot step
  ``v dt``, plus ``lam`` × risk. Risk lies in ``[0, 1]``, so the cost is bounded and
  never NaN, however many obstacles there are.
- **deadline**: the robot's watchdog ends an episode as ``stuck`` after ``deadline_s``
  without bettering its best distance to the goal by ``progress_m`` (the suites' rule,
  10 s and 0.1 m). Once that deadline falls within the horizon, a plan that would not
  make the progress in time costs ``DEADLINE_COST`` more: a certain failure loses to any
  risk. ``deadline_s=0`` switches it off.
- **first step**: it must pass a worst-case check against each obstacle's one-step reach
  disc (:class:`probavoid.planners.obstacles.ReachModel`), along
  the whole step (:func:`first_step_clearance`). When no plan's first step passes, the one
  of most clearance is taken.

- **a robot model** (:meth:`SampledPlanner.command`, :func:`model_plans`): the plans are
  the model's commands — each of its lattice of admissible first commands (3 speeds ×
  ``headings // 2 + 1`` turn rates or directions, its current command, braking, going
  straight) held for each of ``holds`` steps, then the tracking law straight at the goal,
  and the tracking law from the start — rolled out by the model under its limits
  (:func:`probavoid.planners.lookahead.command_rollouts`) and scored as above; the first
  step is checked along its exact path (an arc). The command taken is the plan's first.
- **walls** (:attr:`EpisodeInfo.static`): a plan that comes within the robot's radius plus
  ``margin`` of a wall (swept over each step) hits it in every future at its first contact
  (:func:`wall_hits`: the risk is the discounted share of futures in which it hits an
  obstacle or a wall first); a plan whose first step does loses to any whose first step
  does not (a robot already nearer may move as long as it comes no nearer).

The futures are drawn from a generator seeded at every :meth:`SampledPlanner.reset`, so an
episode replays exactly. The futures' moves, the hit test and the first-step check are
compiled (numba, :mod:`probavoid.planners._hits`, loaded on the first plan); the hit test
skips, exactly, the obstacles whose futures' box keeps out of a plan step's reach, and the
futures a plan has already hit. For a unicycle without walls the whole step after the
draws is one compiled call (:mod:`probavoid.planners._mpc_jit`), with the numpy path's
numbers.
"""

from __future__ import annotations

import functools
import math
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from probavoid._checks import positive, positive_int, positive_list
from probavoid.planners.base import EpisodeInfo, Planner, concat_histories, register_planner
from probavoid.planners.lookahead import (
    command_inputs,
    command_rollouts,
    first_commands,
    first_step_path,
    first_step_wall_clearance,
    step_wall_clearance,
    unicycle_limits,
    walls_of,
)
from probavoid.planners.obstacles import ReachModel
from probavoid.robot.models import Unicycle

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

    from probavoid.planners.base import Histories
    from probavoid.robot import RobotModel
    from probavoid.world import StaticMap

__all__ = [
    "SampledPlanner",
    "plan_hits",
    "plan_risk",
    "robot_plans",
    "first_step_clearance",
    "model_plans",
    "path_disc_clearance",
    "wall_hits",
]

FloatArray = NDArray[np.float64]
DEADLINE_COST = 1e3  # more than any plan's distance plus risk in these scenes
_TAUS = np.linspace(0.0, 1.0, 21)  # the fractions of a straight first step checked
_TAUS.flags.writeable = False


def plan_hits(plans: FloatArray, futures: FloatArray, reach: float, gamma: float) -> FloatArray:
    """``(P, M)``: for each robot plan ``(P, H+1, 2)`` and obstacle future
    ``(M, H+1, N, 2)``, ``gamma ** (t - 1)`` for the first step ``t`` at which the plan comes
    within ``reach`` of any obstacle (robot and obstacle moving straight over the step), 0
    if it never comes that close."""
    from probavoid.planners import _hits

    return np.asarray(_hits.plan_hits(plans, futures, reach, gamma), dtype=np.float64)


def plan_risk(plans: FloatArray, futures: FloatArray, reach: float, gamma: float) -> FloatArray:
    """``(P,)``: each plan's mean over the futures of :func:`plan_hits` (summed in the
    futures' order)."""
    from probavoid.planners import _hits

    return np.asarray(_hits.plan_risk(plans, futures, reach, gamma), dtype=np.float64)


def robot_plans(
    x: FloatArray,
    goal: FloatArray,
    step: float,
    horizon: int,
    headings: int,
    holds: tuple[int, ...],
) -> FloatArray:
    """``(P, horizon + 1, 2)`` robot positions: each heading at ``step`` and ``step / 2``
    held for each of ``holds`` steps, standing still as long, then at ``step`` straight for
    the goal (stopping on it); last, straight for the goal from the start."""
    move, k, t, held_steps = _plan_moves(step, horizon, headings, holds)
    held = x + held_steps[..., None] * move[:, None, :]
    turn = x + k[:, None] * move
    g = goal - turn
    dist = np.hypot(g[:, 0], g[:, 1])
    unit = g / np.maximum(dist, 1e-12)[:, None]
    go = np.minimum(np.maximum(t - k[:, None], 0.0) * step, dist[:, None])
    pos = held + go[..., None] * unit[:, None, :]
    return np.concatenate([np.broadcast_to(x, (k.size, 1, 2)), pos], axis=1)


@functools.lru_cache(maxsize=16)
def _plan_moves(
    step: float, horizon: int, headings: int, holds: tuple[int, ...]
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """What :func:`robot_plans` shares between calls: each plan's move per step ``(P, 2)``,
    the steps it is held ``(P,)``, the steps ``1..horizon`` ``(1, H)`` and the steps of the
    move taken by step ``t`` ``(P, H)`` (read-only)."""
    ang = np.linspace(0.0, 2 * np.pi, headings, endpoint=False)
    a = np.concatenate([np.repeat(np.tile(ang, 2), len(holds)), np.zeros(len(holds) + 1)])
    s = np.concatenate(
        [np.repeat([step, step / 2], headings * len(holds)), np.zeros(len(holds) + 1)]
    )
    k = np.concatenate([np.tile(holds, 2 * headings), holds, [0]]).astype(np.float64)
    t = np.arange(1, horizon + 1, dtype=np.float64)[None, :]
    move = s[:, None] * np.stack([np.cos(a), np.sin(a)], -1)
    out = (move, k, t, np.minimum(t, k[:, None]))
    for arr in out:
        arr.flags.writeable = False
    return out


def first_step_clearance(
    x: FloatArray, first: FloatArray, pos: FloatArray, disc_c: FloatArray, disc_r: FloatArray
) -> FloatArray:
    """``(P,)`` the least centre distance, over the step and over every obstacle move into
    its disc (offset ``disc_c (N, 2)``, radius ``disc_r (N,)``), between the robot going
    ``x -> first (P, 2)`` and the obstacles going from ``pos (N, 2)``: at the fraction
    ``tau`` of the step the obstacle is within ``tau * disc_r`` of ``pos + tau * disc_c``."""
    from probavoid.planners import _hits

    return np.asarray(_hits.first_step_clearance(
        np.ascontiguousarray(x, dtype=np.float64), np.ascontiguousarray(first, dtype=np.float64),
        pos, disc_c, disc_r, _TAUS))  # fmt: skip

def path_disc_clearance(
    path: FloatArray, pos: FloatArray, disc_c: FloatArray, disc_r: FloatArray
) -> FloatArray:
    """``(P,)`` :func:`first_step_clearance` for a first step along any path: ``path
    (P, S + 1, 2)`` the robot's positions at the fractions ``tau = 0, 1/S, ..., 1`` of the
    step (an arc, for a unicycle)."""
    from probavoid.planners import _hits

    return np.asarray(_hits.path_disc_clearance(np.ascontiguousarray(path), pos, disc_c, disc_r))

def model_plans(
    model: RobotModel,
    state: FloatArray,
    goal: FloatArray,
    steps: int,
    turns: int,
    holds: tuple[int, ...],
    dt: float,
) -> tuple[FloatArray, FloatArray]:
    """The plans in a robot model's commands: first commands ``(P, 2)`` and positions
    ``(P, steps + 1, 2)``. Each of the model's first commands (its lattice of 3 speeds ×
    ``turns`` turn rates or directions, the current command, braking, going straight:
    :func:`~probavoid.planners.lookahead.first_commands`) held for each of ``holds`` steps,
    then the tracking law straight at the goal; last, the tracking law from the start."""
    lattice = first_commands(model, state, dt, 3, turns)
    first = np.concatenate([np.repeat(lattice, len(holds), axis=0),
                            model.track(state, goal, dt)[None]], axis=0)  # fmt: skip
    hold = np.concatenate([np.tile(np.asarray(holds, dtype=np.float64), lattice.shape[0]), [1.0]])
    states = command_rollouts(model, state, goal, first, hold, steps, dt)
    return first, np.ascontiguousarray(states[..., :2])


def wall_hits(walls: StaticMap, plans: FloatArray, reach: float, gamma: float) -> FloatArray:
    """``(P,)``: ``gamma ** (t - 1)`` for the first step ``t`` at which a plan ``(P, H+1, 2)``
    comes within ``reach`` of a wall (swept over the step), 0 if it never does — a certain
    hit, whatever the future."""
    hit = step_wall_clearance(walls, plans[:, 0], plans[:, 1:]) < reach  # (P, H)
    first = np.argmax(hit, axis=1)
    return np.asarray(np.where(hit.any(axis=1), gamma ** first.astype(np.float64), 0.0))


def _less_noise(seen: FloatArray, sigma: float) -> FloatArray:
    """The moves seen ``(n, k, 2)`` with the scatter measurement noise of ``sigma`` metres
    adds taken out: each move drawn towards the obstacle's mean move so that their mean
    squared deviation loses ``4 sigma^2`` (two positions' errors per move, on two axes),
    never below 0. ``sigma = 0``: the moves as seen."""
    if sigma == 0:
        return seen
    mean = seen.mean(axis=1, keepdims=True)
    dev = seen - mean
    scatter = np.square(dev).sum(-1).mean(-1)
    keep = np.sqrt(np.maximum(0.0, 1.0 - 4.0 * sigma**2 / np.maximum(scatter, 1e-300)))
    return np.asarray(mean + dev * keep[:, None, None])


def _polar_laws(seen: FloatArray) -> FloatArray:
    """``(n, 5)`` for the moves seen ``(n, k >= 2, 2)``: the reference heading (the mean
    direction seen) and the ranges the future speeds and headings (relative to it) are
    drawn from, uniformly: between the least and the greatest seen, each widened by
    ``range / (k - 1)`` at both ends (the unbiased estimate of a uniform law's support),
    speeds at least 0, headings within a half turn. (The planner computes these two formulas
    compiled, :func:`probavoid.planners._obstacles_jit.future_laws`, tested against them.)"""
    k = seen.shape[1]
    speed = np.hypot(seen[..., 0], seen[..., 1])
    total = seen.sum(axis=1)
    ref = np.array([math.atan2(ty, tx) if math.hypot(tx, ty) > 1e-12 else 0.0
                    for tx, ty in total.tolist()])  # fmt: skip
    rel = (np.arctan2(seen[..., 1], seen[..., 0]) - ref[:, None] + np.pi) % (2 * np.pi) - np.pi
    lo_s, hi_s = speed.min(axis=1), speed.max(axis=1)
    lo_h, hi_h = rel.min(axis=1), rel.max(axis=1)
    ws, wh = (hi_s - lo_s) / (k - 1), (hi_h - lo_h) / (k - 1)
    speeds = (np.maximum(lo_s - ws, 0.0), hi_s + ws)
    headings = (np.maximum(lo_h - wh, -np.pi), np.minimum(hi_h + wh, np.pi))
    return np.stack([ref, *speeds, *headings], axis=1)


@register_planner("sampled")
class SampledPlanner(Planner):
    """The sampled, chance-constrained MPC of the module docstring.

    Parameters
    ----------
    futures : sampled futures per obstacle (32; 64 and 128 plan alike on the development
        seeds, docs/predictive.md).
    horizon, horizon_s : plan length: ``horizon`` steps (8), or ``horizon_s`` seconds (4)
        if that is more (:meth:`steps`).
    lam : weight of the risk against the mean distance to the goal in steps (320).
    gamma : per-step discount of a hit (0.85).
    margin : metres added to both radii for a hit (0.05).
    headings : plan directions (32).
    holds : steps a direction is held before heading for the goal ((1, 2, 3, 5, 8)).
    window : observed moves the futures are drawn from (20).
    unknown_speed : m/s an obstacle seen once may move at, in any direction (1.5).
    seed : seed of the futures' generator, reset every episode.
    deadline_s, progress_m : the no-progress watchdog the plans must satisfy (10 s, 0.1 m,
        the suites' ``stuck`` rule); ``deadline_s=0`` switches the deadline off.
    """

    parameters: ClassVar[tuple[str, ...]] = (
        "futures", "horizon", "horizon_s", "lam", "gamma", "margin", "headings", "holds", "window",
        "unknown_speed", "seed", "deadline_s", "progress_m",
    )  # fmt: skip

    def __init__(
        self,
        futures: int = 32,
        horizon: int = 8,
        horizon_s: float = 4.0,
        lam: float = 320.0,
        gamma: float = 0.85,
        margin: float = 0.05,
        headings: int = 32,
        holds: tuple[int, ...] | list[int] | str = (1, 2, 3, 5, 8),
        window: int = 20,
        unknown_speed: float = 1.5,
        seed: int = 12345,
        deadline_s: float = 10.0,
        progress_m: float = 0.1,
    ) -> None:
        super().__init__()
        self.n_futures = positive_int(futures, "futures")
        self.horizon = positive_int(horizon, "horizon")
        self.horizon_s = positive(horizon_s, "horizon_s", allow_zero=True)
        self.lam = positive(lam, "lam", allow_zero=True)
        self.gamma = positive(gamma, "gamma")
        if self.gamma > 1:
            raise ValueError(f"gamma: must be in (0, 1], got {gamma!r}")
        self.margin = positive(margin, "margin", allow_zero=True)
        self.headings = positive_int(headings, "headings")
        self.holds = tuple(positive_int(h, "holds") for h in positive_list(holds, "holds"))
        self.window = positive_int(window, "window")
        self.unknown_speed = positive(unknown_speed, "unknown_speed", allow_zero=True)
        self.seed = positive_int(seed, "seed", allow_zero=True)
        self.deadline_s = positive(deadline_s, "deadline_s", allow_zero=True)
        self.progress_m = positive(progress_m, "progress_m", allow_zero=True)
        self._step, self._best, self._best_step = 0, math.inf, 0
        self._reach = ReachModel()  # the first-step reach discs
        self.rng = np.random.default_rng(self.seed)
        self._walls: StaticMap | None = None
        #: Where the last :meth:`model_command`'s first step takes the robot ``(2,)``, when
        #: the compiled path planned it (its plan's rollout); else ``None``.
        self.first_position: FloatArray | None = None

    def reset(self, info: EpisodeInfo | None = None) -> None:
        super().reset(info)
        self.rng = np.random.default_rng(self.seed)
        self._step, self._best, self._best_step = 0, math.inf, 0
        self._walls = walls_of(self.info.static)

    def steps(self, dt: float) -> int:
        """Plan length in steps: ``max(horizon, ceil(horizon_s / dt))`` (8 in the paper
        suite, 16 in the crowd suite's 0.25 s, 10 at ETH/UCY's 0.4 s)."""
        return max(self.horizon, math.ceil(self.horizon_s / dt - 1e-9))

    def deadline_steps(self, dt: float) -> int:
        """Steps without progress the watchdog allows: ``ceil(deadline_s / dt)``, at least
        5 (the simulator's ``stuck`` rule, :attr:`probavoid.sim.Scenario.stuck_steps`)."""
        return max(5, math.ceil(self.deadline_s / dt - 1e-9))

    def note_progress(self, x: FloatArray, goal: FloatArray) -> None:
        """One step of the watchdog's clock: the best distance to the goal so far and the
        step it was reached at. :meth:`misses_deadline` calls it; a planner that takes
        some steps itself (``predictive``'s hand-off) calls it on those, so the clock
        runs on."""
        d = float(np.hypot(*(goal - x)))
        if self._step == 0:
            self._best, self._best_step = d, 0
        elif d < self._best - self.progress_m:
            self._best, self._best_step = d, self._step
        self._step += 1

    def steps_left(self, x: FloatArray, goal: FloatArray, dt: float) -> int:
        """Steps the watchdog would still allow after this one, were ``x`` noted now (as
        :meth:`note_progress` would; this does not note it)."""
        d = float(np.hypot(*(goal - x)))
        if self._step == 0 or d < self._best - self.progress_m:
            return self.deadline_steps(dt)
        return self._best_step + self.deadline_steps(dt) - self._step

    def deadline_near(self, x: FloatArray, goal: FloatArray, dt: float) -> bool:
        """Whether the watchdog's deadline falls within the plans' horizon now, so that
        :meth:`misses_deadline` would weigh in (``deadline_s=0``: never)."""
        return self.deadline_s > 0 and self.steps_left(x, goal, dt) <= self.steps(dt)

    def misses_deadline(
        self, x: FloatArray, goal: FloatArray, plans: FloatArray, dt: float
    ) -> NDArray[np.bool_]:
        """``(P,)``: whether a plan fails to better the best distance to the goal so far by
        ``progress_m`` within the steps the watchdog still allows. It updates the best
        distance with ``x`` (call it once per step). All false while that deadline lies
        beyond the plans' horizon."""
        ahead = self._deadline_steps(x, goal, plans.shape[1] - 1, dt)
        if ahead is None:
            return np.zeros(plans.shape[0], dtype=bool)
        dist = np.hypot(*(goal - plans[:, ahead[0] : ahead[1]]).transpose(2, 0, 1))
        return np.asarray(~(dist < self._best - self.progress_m).any(axis=1))

    def _deadline_steps(
        self, x: FloatArray, goal: FloatArray, horizon: int, dt: float
    ) -> tuple[int, int] | None:
        """:meth:`note_progress`, then the plan positions ``lo : hi`` (of ``0..horizon``)
        that must better the best distance for a plan to meet the deadline, or ``None``
        while it lies beyond the horizon."""
        self.note_progress(x, goal)
        left = self._best_step + self.deadline_steps(dt) - (self._step - 1)  # plan steps
        if left > horizon:
            return None
        lo, hi, _ = slice(1, left + 1).indices(horizon + 1)
        return lo, hi

    def futures(self, histories: list[FloatArray], dt: float) -> FloatArray:
        """``(M, H + 1, N, 2)`` sampled positions of every obstacle, its present first.

        Vectorised over obstacles; the draws are those of one obstacle after another (a
        uniform pair per future step, or a Gaussian for an obstacle with one move seen),
        so the futures depend on the seed and the obstacles' order only."""
        from probavoid._vecmath import SVML
        from probavoid.planners import _hits
        from probavoid.planners._obstacles_jit import future_laws

        h = self.steps(dt)
        # kind: moves seen, 0, 1, or 2 and more; law: for 2 and more the reference
        # heading, low/high speed, low/high heading, for 1 the move and its scale.
        pos, kind, law = future_laws(*concat_histories(histories), int(self.window),
                                     float(self.info.position_noise), SVML)
        u, jitter, slot = self._draws(kind, h)
        return np.asarray(_hits.futures(pos, kind, law, u, jitter, slot, self.unknown_speed * dt))

    def _draws(
        self, kind: NDArray[np.integer], h: int
    ) -> tuple[FloatArray, FloatArray, NDArray[np.intp]]:
        """The futures' draws for obstacles of ``kind`` (moves seen: 0, 1, 2 and more) over
        ``h`` steps: uniforms ``u (N, 2, M, h)``, Gaussian moves ``jitter (K, M, h, 2)`` for
        the ``K`` obstacles of kind 1, and each obstacle's ``slot`` among those."""
        m, n = self.n_futures, kind.shape[0]
        slot = np.cumsum(kind == 1) - 1
        jitter = np.empty((int(slot[-1]) + 1 if n else 0, m, h, 2))
        if n and slot[-1] < 0:  # no obstacle of kind 1: one run, one draw
            return self.rng.random((n, 2, m, h)), jitter, slot
        u = np.zeros((n, 2, m, h))
        start = 0
        while start < n:  # one draw per run of obstacles that draw uniforms
            if kind[start] == 1:
                jitter[slot[start]] = self._one_move_jitter((m, h))
                start += 1
                continue
            stop = start
            while stop < n and kind[stop] != 1:
                stop += 1
            u[start:stop] = self.rng.random((stop - start, 2, m, h))
            start = stop
        return u, jitter, slot

    def _one_move_jitter(self, shape: tuple[int, int]) -> FloatArray:
        """A standard normal move per future step, ``shape + (2,)``."""
        return self.rng.standard_normal((*shape, 2))

    def reach_discs(
        self, histories: list[FloatArray], dt: float
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Positions ``(N, 2)`` and the one-step reach discs (offsets ``(N, 2)``, radii
        ``(N,)``) of the first-step check."""
        pos, _, disc_c, disc_r = self._reach(histories, dt)
        return pos, disc_c, disc_r

    def plan_cost(
        self,
        x: FloatArray,
        goal: FloatArray,
        plans: FloatArray,
        histories: list[FloatArray],
        dt: float,
    ) -> FloatArray:
        """``(P,)`` each plan's mean distance to the goal per ``v dt`` plus ``lam`` × risk;
        with walls, a plan's first contact with a wall is a hit in every future."""
        step = self.info.speed * dt
        to_goal = np.hypot(*(goal - plans[:, 1:]).transpose(2, 0, 1)).mean(axis=1) / step
        reach = self.info.robot_radius + self.info.obstacle_radius + self.margin
        cost = to_goal
        walls = None
        if self._walls is not None:
            walls = wall_hits(self._walls, plans, self.info.robot_radius + self.margin, self.gamma)
        if histories:
            fut = np.ascontiguousarray(self.futures(histories, dt))
            if walls is None:
                risk = plan_risk(np.ascontiguousarray(plans), fut, reach, self.gamma)
            else:  # the first contact, with an obstacle or a wall, in each future
                hits = plan_hits(np.ascontiguousarray(plans), fut, reach, self.gamma)
                risk = np.maximum(hits, walls[:, None]).mean(axis=1)
            cost = cost + self.lam * risk
        elif walls is not None:
            cost = cost + self.lam * walls
        if self.deadline_s > 0:  # a plan the watchdog would end as stuck loses to any risk
            cost = cost + DEADLINE_COST * self.misses_deadline(x, goal, plans, dt)
        return np.asarray(cost, dtype=np.float64)

    def _plan(
        self, x: FloatArray, goal: FloatArray, histories: list[FloatArray], dt: float
    ) -> FloatArray:
        if self._walls is None:  # compiled, the same numbers
            return self._compiled_plan(x, goal, histories, dt)
        return self._numpy_plan(x, goal, histories, dt)

    def _numpy_plan(
        self, x: FloatArray, goal: FloatArray, histories: list[FloatArray], dt: float
    ) -> FloatArray:
        """:meth:`_plan` in numpy: with walls, and the compiled path's reference."""
        step = self.info.speed * dt
        plans = robot_plans(x, goal, step, self.steps(dt), self.headings, self.holds)
        first = np.stack(np.broadcast_arrays(x, plans[:, 1]), axis=1)  # (P, 2, 2)
        return np.array(plans[self._choose(x, goal, plans, first, histories, dt), 1])

    def command(
        self, state: ArrayLike, goal: ArrayLike, histories: Histories, dt: float | None = None
    ) -> FloatArray:
        """The command ``(2,)`` for the episode's robot model: the plans are the model's
        commands (:func:`model_plans`: its first commands, each held, then the tracking law
        to the goal), rolled out under its limits and scored as in :meth:`plan`; without a
        model, :meth:`plan`'s next position. ``state``: ``(5,)`` ``[x, y, theta, v, omega]``."""
        model = self.info.robot_model
        if model is None:
            return super().command(state, goal, histories, dt)
        s, g, hist, step_dt = command_inputs(state, goal, histories, dt, self.info.dt)
        return self.model_command(model, s, g, hist, step_dt)

    def model_command(
        self, model: RobotModel, s: FloatArray, g: FloatArray, hist: list[FloatArray],
        step_dt: float,
    ) -> FloatArray:  # fmt: skip
        """:meth:`command` on inputs already checked (as :func:`command_inputs` returns
        them): ``predictive`` hands its steps over so."""
        self.first_position = None
        turns = self.headings // 2 + 1
        if type(model) is Unicycle and self._walls is None:  # compiled, the same numbers
            return self._unicycle_command(model, s, g, hist, step_dt, turns)
        first, plans = model_plans(model, s, g, self.steps(step_dt), turns, self.holds, step_dt)
        # model_plans' layout: each lattice command once per hold, then the tracking law.
        # A first step the plans share is swept and checked once.
        n_hold = len(self.holds)
        lattice = (first.shape[0] - 1) // n_hold
        rows = np.append(np.repeat(np.arange(lattice), n_hold), lattice)
        path = first_step_path(model, s, first[np.append(np.arange(lattice) * n_hold, -1)],
                               step_dt, 20)  # (lattice + 1, S + 1, 2)  # fmt: skip
        return np.array(first[self._choose(s[:2], g, plans, path, hist, step_dt, rows)])

    def _kernel_inputs(
        self, x: FloatArray, goal: FloatArray, hist: list[FloatArray], dt: float, steps: int
    ) -> tuple[Any, ...]:
        """The arguments the compiled costs (:func:`probavoid.planners._mpc_jit.plan_costs`)
        take after the plans and the goal, up to the SVML flag: the futures drawn from the
        generator as :meth:`futures` draws them, the watchdog's clock advanced as
        :meth:`misses_deadline` advances it."""
        points, starts, lengths = concat_histories(hist)
        # future_laws' kinds: moves seen within the window, at most 2
        u, jitter, slot = self._draws(np.minimum(np.minimum(lengths, self.window + 1) - 1, 2),
                                      steps)  # fmt: skip
        ahead = self._deadline_steps(x, goal, steps, dt) if self.deadline_s > 0 else None
        lo, hi = ahead if ahead is not None else (0, 0)
        info = self.info
        return (info.speed * dt, ahead is not None, lo, hi, self._best - self.progress_m,
                DEADLINE_COST, points, starts, lengths, int(self.window),
                float(info.position_noise), u, jitter, slot, self.unknown_speed * dt,
                info.robot_radius + info.obstacle_radius + self.margin, self.gamma,
                self.lam)  # fmt: skip

    def _compiled_plan(
        self, x: FloatArray, goal: FloatArray, hist: list[FloatArray], dt: float
    ) -> FloatArray:
        """:meth:`_plan` without walls, in one compiled call
        (:func:`probavoid.planners._mpc_jit.holonomic_choice`)."""
        from probavoid._vecmath import SVML
        from probavoid.planners._mpc_jit import holonomic_choice

        steps = self.steps(dt)
        move, k, t, held_steps = _plan_moves(self.info.speed * dt, steps, self.headings,
                                             self.holds)  # fmt: skip
        costs = self._kernel_inputs(x, goal, hist, dt, steps)
        disc_window, *disc_args = self._reach.kernel_args(dt)
        info = self.info
        choice: Any = holonomic_choice  # (mypy cannot count the unpacked arguments)
        best_plan, plans = choice(
            np.ascontiguousarray(x, dtype=np.float64), goal, move, k, t, held_steps,
            *costs, disc_window, np.array(disc_args),
            info.robot_radius + info.obstacle_radius + 1e-3, _TAUS, SVML)  # fmt: skip
        return np.array(plans[best_plan, 1])

    def _unicycle_command(
        self, model: Unicycle, s: FloatArray, g: FloatArray, hist: list[FloatArray],
        dt: float, turns: int,
    ) -> FloatArray:  # fmt: skip
        """:meth:`model_command` for a unicycle without walls, in one compiled call
        (:func:`probavoid.planners._mpc_jit.unicycle_choice`); the futures' draws are
        taken here, from the generator, as :meth:`futures` takes them."""
        from probavoid._vecmath import SVML
        from probavoid.planners._mpc_jit import unicycle_choice
        from probavoid.robot.models import _MAX_CHORDS

        steps = self.steps(dt)
        costs = self._kernel_inputs(s[:2], g, hist, dt, steps)
        lattice = np.ascontiguousarray(model._lattice(s, dt, 3, turns), dtype=np.float64)
        disc_window, *disc_args = self._reach.kernel_args(dt)
        info = self.info
        choice: Any = unicycle_choice  # (mypy cannot count the unpacked arguments)
        best, first, plans = choice(
            s, g, lattice, np.asarray(self.holds, dtype=np.float64), dt, unicycle_limits(model),
            steps, *costs, disc_window, np.array(disc_args),
            info.robot_radius + info.obstacle_radius + 1e-3, 20, 1e-3, float(_MAX_CHORDS),
            SVML)  # fmt: skip
        if best < 0:
            raise ValueError(f"tolerance: 0.001 m needs more than {_MAX_CHORDS} chords "
                             "for this step")
        self.first_position = plans[best, 1]
        return np.array(first[best])

    def _choose(
        self,
        x: FloatArray,
        goal: FloatArray,
        plans: FloatArray,
        first: FloatArray,
        histories: list[FloatArray],
        dt: float,
        rows: NDArray[np.intp] | None = None,
    ) -> int:
        """The plan to take among ``plans (P, H + 1, 2)``, whose first steps run along
        ``first (P, S + 1, 2)`` (or along ``first[rows]``, plans sharing first steps): the
        cheapest whose first step keeps off the walls and passes the worst-case check
        against every obstacle's reach disc; failing the check, the first step of most
        clearance from the discs; a first step that touches a wall loses to any that does
        not."""
        cost = self.plan_cost(x, goal, plans, histories, dt)
        allowed = None
        if self._walls is not None:
            need = self.info.robot_radius + self.margin
            wall = first_step_wall_clearance(self._walls, first, need)
            if rows is not None:
                wall = wall[rows]
            if not np.any(wall >= 0):
                return int(np.argmax(wall))
            allowed = wall >= 0
            cost = np.where(allowed, cost, np.inf)
        if not histories:
            return int(np.argmin(cost))
        reach = self.info.robot_radius + self.info.obstacle_radius
        pos, disc_c, disc_r = self.reach_discs(histories, dt)
        if first.shape[1] == 2:  # straight first steps: the closed form
            clear = first_step_clearance(x, first[:, 1], pos, disc_c, disc_r)
        else:
            clear = path_disc_clearance(first, pos, disc_c, disc_r)
        if rows is not None:
            clear = clear[rows]
        ok = clear >= reach + 1e-3
        if allowed is not None:
            ok &= allowed
        if ok.any():
            return int(np.argmin(np.where(ok, cost, np.inf)))
        return int(np.argmin(-clear if allowed is None else np.where(allowed, -clear, np.inf)))
