"""What a robot's people tracker reports, rather than the truth (SPEC §2.6).

Between the world and every planner, on every suite, a :class:`Perception` turns the
obstacles' true positions into the frames a real tracker sends, and a
:class:`probavoid.tracker.Tracker` — the one a robot would run — turns the frames into
the planner's histories. The metrics still use the truth.

Each step, one frame, measured ``latency`` seconds ago (rounded to whole steps; nothing is
seen for the first of them):

- **range**: only people within ``range`` metres, edge to edge, of where the robot was
  when the frame was measured (and within the scenario's own sensor range);
- **occlusion** (``occlusion=1``): a person whose centre hides behind a nearer person's
  disc, seen from the robot's centre, is not seen;
- **dropout**: each person is missed with probability ``dropout``, frame by frame;
- **noise**: each position is off by a Gaussian of ``noise`` metres on each axis;
- **switch**: with probability ``switch`` per frame, the two nearest people seen within
  1 m of each other swap ids, for good (a tracker's id switch when two people cross);
- **false**: ``false`` false detections per frame on average (Poisson), each a point
  drawn uniformly within the sensor's reach (``range``, at most 5 m) of the robot, seen
  once.

The tracker keeps a person it stopped seeing for ``keep`` seconds (its ``keep_s``),
carried forward at their last velocity, and extrapolates every track from the frame's
time to the present (``latency`` plus one step at most).

Faults are seeded by the episode's seed and the frame, not by what the robot did: the
same seed gives the same noise, misses, switches and false detections for every planner
(the range and occlusion depend on where the robot is, as they would).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from probavoid.tracker import Tracker

__all__ = ["Perception", "PerceptionState", "parse_perception"]

FloatArray = NDArray[np.float64]

#: The stream of the perception's generator (beside the obstacles' own: an episode's seed
#: drives both, independently).
_STREAM = 0x5E45
#: People at most this far apart (m, centre to centre) may swap ids.
SWITCH_DISTANCE = 1.0
#: False detections appear at most this far from the robot (m) when the range is larger.
FALSE_REACH = 5.0


@dataclass(frozen=True)
class Perception:
    """The faults of a people tracker (the module docstring). Every field off by default.

    Attributes
    ----------
    noise : m, standard deviation of the position error on each axis.
    dropout : probability a person is missed in a frame.
    latency : s, the age of a frame when the planner gets it.
    range : m, edge to edge; ``inf``: no limit.
    occlusion : people hidden behind a nearer person are not seen.
    switch : probability per frame of an id switch between two people within 1 m.
    false : mean false detections per frame.
    keep : s, how long the tracker keeps a person it stopped seeing.
    """

    noise: float = 0.0
    dropout: float = 0.0
    latency: float = 0.0
    range: float = math.inf
    occlusion: bool = False
    switch: float = 0.0
    false: float = 0.0
    keep: float = 0.5

    def __post_init__(self) -> None:
        for name in ("noise", "latency", "false", "keep"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"perception: {name} must be a finite number >= 0, got {value!r}")
        for name in ("dropout", "switch"):
            value = getattr(self, name)
            if not 0 <= value <= 1:
                raise ValueError(f"perception: {name} must be in [0, 1], got {value!r}")
        if not self.range > 0:
            raise ValueError(f"perception: range must be > 0, got {self.range!r}")
        if self.keep > 1.0:
            raise ValueError(f"perception: keep must be at most 1 s (the tracker's "
                             f"forget_after), got {self.keep!r}")  # fmt: skip

    def spec(self) -> str:
        """The ``name=value`` text :func:`parse_perception` reads back (fields off left out)."""
        default = Perception()
        parts = []
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if value != getattr(default, f.name):
                parts.append(f"{f.name}={int(value) if isinstance(value, bool) else value:g}")
        return ",".join(parts)

    def latency_steps(self, dt: float) -> int:
        """The latency in whole steps of ``dt``."""
        return int(round(self.latency / dt))


def parse_perception(text: str | Perception | None) -> Perception | None:
    """``"noise=0.1,dropout=0.2,latency=0.2"`` as a :class:`Perception` (``None`` or
    ``""``: perfect perception, ``None``). An unknown name or a bad value is a
    ``ValueError`` naming it."""
    if text is None or isinstance(text, Perception):
        return text
    text = text.strip()
    if not text:
        return None
    names = {f.name: f for f in dataclasses.fields(Perception)}
    values: dict[str, Any] = {}
    for part in text.split(","):
        name, sep, raw = part.partition("=")
        name = name.strip()
        if not sep:
            raise ValueError(f"perception: expected name=value, got {part.strip()!r}")
        if name not in names:
            raise ValueError(f"perception: unknown {name!r} (known: {', '.join(names)})")
        try:
            number = float(raw)
        except ValueError:
            raise ValueError(f"perception: {name} must be a number, got {raw.strip()!r}") from None
        if name == "occlusion":
            if number not in (0.0, 1.0):
                raise ValueError(f"perception: occlusion must be 0 or 1, got {raw.strip()!r}")
            values[name] = bool(number)
        else:
            values[name] = number
    return Perception(**values)


class PerceptionState:
    """One episode's perception: the id switches so far and its tracker.

    :meth:`observe` gives the planner's histories at a step; call it once per step, in
    step order (the frames are fed to the tracker as they come due).
    """

    def __init__(self, perception: Perception, seed: int, dt: float, max_history: int) -> None:
        self.perception = perception
        self.seed = int(seed)
        self.dt = float(dt)
        self.lag = perception.latency_steps(dt)
        self.tracker = Tracker(dt=self.dt, max_history=max_history, keep_s=perception.keep,
                               max_extrapolation=(self.lag + 1) * self.dt,
                               noise=perception.noise)  # fmt: skip
        self._label: NDArray[np.int64] | None = None  # obstacle -> id it is reported under
        self._fed = -1  # the last frame fed to the tracker
        self._cache: tuple[int, list[FloatArray], NDArray[np.intp]] | None = None

    def observe(
        self,
        step: int,
        positions: FloatArray,
        present: NDArray[np.bool_],
        radius: FloatArray,
        robot: FloatArray,
        robot_radius: float,
        sensor_range: float,
    ) -> tuple[list[FloatArray], NDArray[np.intp]]:
        """The histories at ``step`` and, for each, the obstacle it reports (its id; -1 for a
        false detection). ``positions (S, N, 2)``, ``present (S, N)``: the truth so far;
        ``robot (S, 2)`` where the robot was; ``radius (N,)`` the obstacles'."""
        if self._cache is not None and self._cache[0] == step:
            return list(self._cache[1]), self._cache[2].copy()
        for m in range(self._fed + 1, step - self.lag + 1):
            frame = self.frame(m, positions[m], present[m], radius, robot[m], robot_radius,
                                sensor_range)  # fmt: skip
            self.tracker.update(m * self.dt, frame)
            self._fed = m
        ids, hists = self.tracker.snapshot(step * self.dt if self._fed >= 0 else None)
        index = np.array([i if isinstance(i, int) else -1 for i in ids], dtype=np.intp)
        self._cache = (step, hists, index)
        return list(hists), index.copy()

    def frame(
        self,
        m: int,
        pos: FloatArray,
        present: NDArray[np.bool_],
        radius: FloatArray,
        robot: FloatArray,
        robot_radius: float,
        sensor_range: float,
    ) -> dict[Any, FloatArray]:
        """The frame measured at step ``m``: ``{id: (x, y)}``."""
        p = self.perception
        n = pos.shape[0]
        rng = np.random.default_rng([self.seed, _STREAM, m])
        # The draws, in a fixed order and number whatever the robot did.
        noise = rng.standard_normal((n, 2))
        missed = rng.random(n) < p.dropout
        switch = rng.random() < p.switch
        n_false = int(rng.poisson(p.false)) if p.false > 0 else 0
        ghost_r = np.sqrt(rng.random(n_false))
        ghost_a = rng.uniform(0.0, 2 * np.pi, n_false)
        rel = pos - robot
        dist = np.hypot(rel[:, 0], rel[:, 1])
        reach = min(p.range, sensor_range)
        seen = np.asarray(present & (dist - radius - robot_radius <= reach) & ~missed, dtype=bool)
        if p.occlusion:
            seen = seen & ~_occluded(rel, dist, present, radius)
        if self._label is None:
            self._label = np.arange(n, dtype=np.int64)
        label = self._label
        if switch:
            self._switch_nearest(pos, seen)
        frame: dict[Any, FloatArray] = {}
        for j in np.flatnonzero(seen):
            frame[int(label[j])] = pos[j] + p.noise * noise[j]
        if n_false:
            r = min(reach, FALSE_REACH) * ghost_r
            ghosts = robot + np.stack([r * np.cos(ghost_a), r * np.sin(ghost_a)], axis=1)
            for k in range(n_false):
                frame[f"false-{m}-{k}"] = ghosts[k]
        return frame

    def _switch_nearest(self, pos: FloatArray, seen: NDArray[np.bool_]) -> None:
        """Swap the ids of the two nearest people seen, if within :data:`SWITCH_DISTANCE`."""
        idx = np.flatnonzero(seen)
        if idx.size < 2:
            return
        q = pos[idx]
        d = np.hypot(*(q[:, None] - q[None]).transpose(2, 0, 1))
        d[np.diag_indices(idx.size)] = np.inf
        a, b = np.unravel_index(int(np.argmin(d)), d.shape)
        if d[a, b] <= SWITCH_DISTANCE:
            assert self._label is not None
            ia, ib = idx[a], idx[b]
            self._label[ia], self._label[ib] = self._label[ib], self._label[ia]


def _occluded(
    rel: FloatArray, dist: FloatArray, present: NDArray[np.bool_], radius: FloatArray
) -> NDArray[np.bool_]:
    """``(N,)``: whose centre is hidden, seen from the robot (at the origin of ``rel``),
    behind a nearer present person's disc."""
    n = rel.shape[0]
    out = np.zeros(n, dtype=bool)
    if n < 2:
        return out
    unit = rel / np.maximum(dist, 1e-12)[:, None]
    along = unit @ rel.T  # (j, i): how far along the line of sight to j person i is
    across = np.abs(unit[:, 0:1] * rel[None, :, 1] - unit[:, 1:2] * rel[None, :, 0])
    blocks = (present[None, :] & (along > 0) & (along < dist[:, None])
              & (across < radius[None, :]) & (dist[None, :] < dist[:, None]))  # fmt: skip
    blocks[np.diag_indices(n)] = False
    return np.asarray(blocks.any(axis=1))
