"""The static map: walls and furniture known to the planner (SPEC §1, "static obstacles").

A :class:`StaticMap` holds line segments (walls, zero thickness), simple polygons (solid
furniture: inside is a collision) and circles (solid: pillars, bins). Its queries are pure
and vectorised over any leading dimensions of the query points:

- :meth:`StaticMap.distance` — the signed distance to the nearest geometry (negative inside
  a polygon or a circle; a bare segment has no inside, so it is never negative there);
- :meth:`StaticMap.nearest` and :meth:`StaticMap.normal` — the nearest point of the
  geometry and the unit direction in which the signed distance grows (for potential
  fields: the nearest wall point as a repulsive point);
- :meth:`StaticMap.swept_clearance` and :meth:`StaticMap.path_clearance` — the least signed
  distance over a straight motion or a polyline, exact, so a fast robot that crosses a thin
  wall between two samples is caught: a disc of radius ``r`` collides when the clearance
  is ``< r``;
- :meth:`StaticMap.segments_within` and :meth:`StaticMap.crop` — cheap culling for planners
  that only look locally;
- :meth:`StaticMap.rvo_obstacles`, :meth:`StaticMap.pysocialforce_obstacles` — the same
  map in the form the peer packages take.

Scenario files list the map as ``static`` entries (:meth:`StaticMap.from_entries`)::

    static:
      - {type: segment, points: [[-1, -4], [-1, 4]]}
      - {type: polygon, points: [[2, 2], [3, 2], [3, 3], [2, 3], [2, 2]]}   # closed
      - {type: circle, centre: [0, 3], radius: 0.25}
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from probavoid import _backend
from probavoid._checks import as_points
from probavoid.world.geometry import (
    closest_on_segment,
    cross,
    crossings,
    dot,
    point_segment_distance,
    segment_segment_distance,
    simple_polygon_problem,
)

__all__ = [
    "CIRCLE_SIDES",
    "COORD_LIMIT",
    "DOORWAY_DOOR_WIDTH",
    "StaticMap",
    "circle_polygon",
    "doorway_entries",
    "doorway_map",
]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]

#: Sides of the regular polygon that stands for a circle where a package only takes
#: polygons or lines (pyrvo, pysocialforce). Its *inscribed* circle is the circle, so the
#: stand-in covers it (conservative); with 16 sides its corners stick out by
#: ``r (1 / cos(π/16) - 1) ≈ 0.02 r``.
CIRCLE_SIDES = 16
#: Map coordinates and radii must lie within this many metres of the origin (as scenario
#: files' coordinates), so every squared distance stays finite.
COORD_LIMIT = 1e6
#: SICNav's door (SPEC §2.5), metres.
DOORWAY_DOOR_WIDTH = 1.0
#: A query point this close (metres) to the nearest point counts as on the geometry; its
#: normal is then the geometry's own (the edge's right-hand normal, the circle's radius).
_ON_GEOMETRY = 1e-9
#: A motion within this (metres) of a polygon's boundary may enter it (rounding can leave an
#: exact touch at ~1e-16): its depth inside is then solved (in closed form, exactly).
_TOUCH = 1e-6
_TYPES = ("segment", "polygon", "circle")
_KEYS = {
    "segment": ("type", "points"),
    "polygon": ("type", "points"),
    "circle": ("type", "centre", "radius"),
}


def _ro(a: ArrayLike, shape: tuple[int, ...] | None = None) -> FloatArray:
    arr = np.array(a, dtype=np.float64)
    if shape is not None:
        arr = arr.reshape(shape)
    arr.setflags(write=False)
    return arr


def circle_polygon(centre: ArrayLike, radius: float, sides: int = CIRCLE_SIDES) -> FloatArray:
    """The regular ``sides``-gon around a circle, vertices ``(sides, 2)`` counter-clockwise.

    The circle is the polygon's inscribed circle (every side touches it), so the polygon
    covers the circle; vertices at angles ``(2k + 1) π / sides``, so with ``sides``
    divisible by 4 the sides face ±x and ±y.
    """
    c = np.asarray(centre, dtype=np.float64)
    ang = (2.0 * np.arange(sides) + 1.0) * np.pi / sides
    rv = radius / math.cos(math.pi / sides)
    return np.stack([c[0] + rv * np.cos(ang), c[1] + rv * np.sin(ang)], axis=-1)


@dataclass(frozen=True, eq=False)
class StaticMap:
    """Walls and furniture: line segments, solid simple polygons and solid circles.

    Parameters
    ----------
    segments : (M, 2, 2)
        Bare line segments ``[[x0, y0], [x1, y1]]`` of zero thickness (walls), each of
        non-zero length. Neither side is "inside".
    polygons : sequence of (K_i, 2)
        Simple polygons, ``K_i >= 3`` vertices, the first vertex *not* repeated (scenario
        files list them closed; :meth:`from_entries` drops the repeat). Solid: a point
        inside is a collision. Stored counter-clockwise (a clockwise one is reversed,
        keeping its first vertex).
    circles : (C, 3)
        Solid discs: centre x, y and radius > 0.

    Attributes
    ----------
    edges : (E, 2, 2)
        Every segment the distance queries use: ``segments`` first, then each polygon's
        edges in order (vertex ``j`` to ``j + 1``, counter-clockwise), ``E = M + Σ K_i``.

    Notes
    -----
    The signed distance is the least of the primitives' signed distances (the usual union
    of signed-distance fields): exact outside every solid, negative inside one; inside two
    overlapping solids it is minus the depth in the deeper one. Arrays are read-only.
    """

    segments: FloatArray = field(default_factory=lambda: np.zeros((0, 2, 2)))
    polygons: tuple[FloatArray, ...] = ()
    circles: FloatArray = field(default_factory=lambda: np.zeros((0, 3)))
    edges: FloatArray = field(init=False, repr=False)
    _normals: FloatArray = field(init=False, repr=False)
    _starts: IntArray = field(init=False, repr=False)
    _owner: IntArray = field(init=False, repr=False)
    _reflex: tuple[FloatArray, ...] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        seg = np.array(self.segments, dtype=np.float64)
        if seg.size == 0:
            seg = np.zeros((0, 2, 2))
        if seg.ndim != 3 or seg.shape[1:] != (2, 2):
            raise ValueError(f"segments: expected shape (M, 2, 2), got {seg.shape}")
        for i, s in enumerate(seg):
            _check_coords(s, f"segments[{i}]")
            if s[0, 0] == s[1, 0] and s[0, 1] == s[1, 1]:
                raise ValueError(f"segments[{i}]: zero length (both points {s[0].tolist()})")
        polys = []
        for i, p in enumerate(self.polygons):
            v = np.array(p, dtype=np.float64)
            if v.ndim != 2 or v.shape[1] != 2 or v.shape[0] < 3:
                raise ValueError(f"polygons[{i}]: expected shape (K, 2) with K >= 3, got {v.shape}")
            _check_coords(v, f"polygons[{i}]")
            problem = simple_polygon_problem(v)
            if problem is not None:
                raise ValueError(f"polygons[{i}]: {problem}")
            if np.sum(cross(v, np.roll(v, -1, axis=0))) < 0:
                v = np.concatenate([v[:1], v[:0:-1]])
            polys.append(_ro(v))
        circ = np.array(self.circles, dtype=np.float64)
        if circ.size == 0:
            circ = np.zeros((0, 3))
        if circ.ndim != 2 or circ.shape[1] != 3:
            raise ValueError(f"circles: expected shape (C, 3), got {circ.shape}")
        for i, c in enumerate(circ):
            _check_coords(c, f"circles[{i}]")
            if not c[2] > 0:
                raise ValueError(f"circles[{i}]: radius must be > 0, got {c[2]!r}")

        blocks = [seg] + [np.stack([v, np.roll(v, -1, axis=0)], axis=1) for v in polys]
        edges = np.concatenate(blocks, axis=0)
        d = edges[:, 1] - edges[:, 0]
        normals = np.stack([d[:, 1], -d[:, 0]], axis=-1) / np.hypot(d[:, 0], d[:, 1])[:, None]
        sizes = [v.shape[0] for v in polys]
        starts = np.cumsum([0, *sizes[:-1]]).astype(np.intp) if sizes else np.zeros(0, np.intp)
        owner = np.repeat(np.arange(len(polys), dtype=np.intp), sizes)
        reflex = []
        for v in polys:
            turn = cross(v - np.roll(v, 1, axis=0), np.roll(v, -1, axis=0) - v)
            reflex.append(_ro(v[turn < 0]))
        for k, val in (
            ("segments", _ro(seg)),
            ("polygons", tuple(polys)),
            ("circles", _ro(circ)),
            ("edges", _ro(edges)),
            ("_normals", _ro(normals)),
            ("_starts", starts),
            ("_owner", owner),
            ("_reflex", tuple(reflex)),
        ):
            object.__setattr__(self, k, val)

    # --- construction ---------------------------------------------------------------------

    @classmethod
    def empty(cls) -> StaticMap:
        """A map with nothing in it: every distance is ``+inf``."""
        return cls()

    @classmethod
    def from_entries(
        cls, entries: Sequence[Mapping[str, Any]] | None, name: str = "static"
    ) -> StaticMap:
        """The map of a scenario file's ``static`` list.

        Parameters
        ----------
        entries : list of dict
            Each one of

            - ``{"type": "segment", "points": [[x0, y0], [x1, y1]]}`` — a wall of non-zero
              length;
            - ``{"type": "polygon", "points": [[x0, y0], ..., [x0, y0]]}`` — a solid simple
              polygon listed **closed**: the last point repeats the first, and there are at
              least 3 distinct vertices (4 points). Either orientation;
            - ``{"type": "circle", "centre": [x, y], "radius": r}`` — a solid disc, ``r > 0``.

            ``None`` or ``[]`` is the empty map.
        name : str
            The field path of the list in error messages.

        Raises
        ------
        ValueError
            One line naming the entry and its field, e.g. ``static[2].points: a polygon
            must be closed (last point equal to the first), got first [0.0, 0.0] and last
            [1.0, 0.0]``: a missing or unknown key, an unknown type, a value that is not
            numbers, NaN or inf, a coordinate beyond ``COORD_LIMIT``, a zero-length segment,
            a polygon not closed, with fewer than 3 distinct vertices, of zero area or
            self-intersecting, a radius that is not > 0.
        """
        if entries is None:
            return cls()
        if isinstance(entries, str | bytes | Mapping) or not isinstance(entries, Sequence):
            raise ValueError(f"{name}: expected a list of entries, got {type(entries).__name__}")
        segs: list[FloatArray] = []
        polys: list[FloatArray] = []
        circs: list[list[float]] = []
        for i, entry in enumerate(entries):
            where = f"{name}[{i}]"
            if not isinstance(entry, Mapping):
                raise ValueError(
                    f"{where}: expected a mapping with a 'type', got {type(entry).__name__}"
                )
            kind = entry.get("type")
            if kind is None:
                raise ValueError(f"{where}.type: missing (one of {', '.join(_TYPES)})")
            if kind not in _TYPES:
                raise ValueError(
                    f"{where}.type: unknown type {kind!r} (expected one of {', '.join(_TYPES)})"
                )
            allowed = _KEYS[kind]
            for key in entry:
                if key not in allowed:
                    hint = " (did you mean 'centre'?)" if key == "center" else ""
                    raise ValueError(
                        f"{where}.{key}: unknown key for a {kind}{hint} "
                        f"(expected {', '.join(allowed)})"
                    )
            for key in allowed:
                if key not in entry:
                    raise ValueError(f"{where}.{key}: missing")
            if kind == "segment":
                pts = _coord_list(entry["points"], f"{where}.points")
                if pts.shape[0] != 2:
                    raise ValueError(
                        f"{where}.points: a segment has exactly 2 points, got {pts.shape[0]}"
                    )
                if np.array_equal(pts[0], pts[1]):
                    raise ValueError(
                        f"{where}.points: zero-length segment (both points {pts[0].tolist()})"
                    )
                segs.append(pts)
            elif kind == "polygon":
                polys.append(_polygon_from_points(entry["points"], f"{where}.points"))
            else:
                centre = _coord_list([entry["centre"]], f"{where}.centre", single=True)[0]
                radius = _number(entry["radius"], f"{where}.radius")
                if not radius > 0:
                    raise ValueError(f"{where}.radius: must be > 0, got {radius!r}")
                if radius > COORD_LIMIT:
                    raise ValueError(
                        f"{where}.radius: must be at most {COORD_LIMIT:g} m, got {radius!r}"
                    )
                circs.append([float(centre[0]), float(centre[1]), radius])
        return cls(
            segments=np.array(segs).reshape(-1, 2, 2),
            polygons=tuple(polys),
            circles=np.array(circs).reshape(-1, 3),
        )

    def to_entries(self) -> list[dict[str, Any]]:
        """The map as scenario-file entries (polygons listed closed, counter-clockwise);
        ``StaticMap.from_entries(m.to_entries())`` rebuilds ``m``."""
        out: list[dict[str, Any]] = []
        for s in self.segments:
            out.append({"type": "segment", "points": s.tolist()})
        for v in self.polygons:
            out.append({"type": "polygon", "points": [*v.tolist(), v[0].tolist()]})
        for c in self.circles:
            out.append({"type": "circle", "centre": c[:2].tolist(), "radius": float(c[2])})
        return out

    # --- properties -----------------------------------------------------------------------

    @property
    def is_empty(self) -> bool:
        """Whether the map holds nothing."""
        return self.edges.shape[0] == 0 and self.circles.shape[0] == 0

    @property
    def bounds(self) -> tuple[float, float, float, float] | None:
        """``(x_min, y_min, x_max, y_max)`` of all geometry (circles included whole), or
        ``None`` for the empty map."""
        if self.is_empty:
            return None
        pts = [self.edges.reshape(-1, 2)]
        c, r = self.circles[:, :2], self.circles[:, 2:]
        pts += [c - r, c + r]
        allp = np.concatenate(pts, axis=0)
        lo, hi = allp.min(axis=0), allp.max(axis=0)
        return (float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1]))

    @property
    def _m(self) -> int:
        return int(self.segments.shape[0])

    # --- point queries --------------------------------------------------------------------

    def _features(self, q: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Per primitive (bare segments, polygons, circles — ``F`` in all) for flat query
        points ``q (n, 2)``: signed distances ``(n, F)``, nearest points ``(n, F, 2)`` and
        the normals to use on the geometry ``(n, F, 2)``."""
        n, m = q.shape[0], self._m
        a, b = self.edges[:, 0], self.edges[:, 1]
        qe = q[:, None, :]
        c, _ = closest_on_segment(qe, a, b)
        d = np.hypot(qe[..., 0] - c[..., 0], qe[..., 1] - c[..., 1])
        normals = np.broadcast_to(self._normals, (n, *self._normals.shape))
        sd = [d[:, :m]]
        near = [c[:, :m]]
        fb = [normals[:, :m]]
        if self.polygons:
            dp = d[:, m:]
            big = np.minimum.reduceat(dp, self._starts, axis=-1)
            inside = self._inside(q)
            sd.append(np.where(inside, -big, big))
            ep = dp.shape[1]
            key = np.where(dp == big[:, self._owner], np.arange(ep), ep)
            first = np.minimum.reduceat(key, self._starts, axis=-1) + m
            near.append(np.take_along_axis(c, first[..., None], axis=1))
            fb.append(self._normals[first])
        if self.circles.shape[0]:
            centre, radius = self.circles[:, :2], self.circles[:, 2]
            v = qe - centre
            r = np.hypot(v[..., 0], v[..., 1])
            safe = np.where(r > 0, r, 1.0)[..., None]
            u = np.where((r > 0)[..., None], v / safe, np.array([1.0, 0.0]))
            sd.append(r - radius)
            near.append(centre + radius[:, None] * u)
            fb.append(u)
        return (
            np.concatenate(sd, axis=1),
            np.concatenate(near, axis=1),
            np.concatenate(fb, axis=1),
        )

    def _inside(self, q: FloatArray) -> NDArray[np.bool_]:
        """Whether flat points ``q (n, 2)`` lie inside each polygon: ``(n, P)``."""
        m = self._m
        a, b = self.edges[m:, 0], self.edges[m:, 1]
        hits = crossings(q[:, None, :], a, b).astype(np.intp)
        return np.asarray(np.add.reduceat(hits, self._starts, axis=-1) % 2 == 1)

    def _signed_flat(self, q: FloatArray) -> FloatArray:
        """:meth:`distance` of flat points ``q (n, 2)`` on a non-empty map: ``(n,)``."""
        m = self._m
        qe = q[:, None, :]
        parts = []
        if self.edges.shape[0]:
            d = point_segment_distance(qe, self.edges[:, 0], self.edges[:, 1])
            if m:
                parts.append(d[:, :m].min(axis=1))
            if self.polygons:
                big = np.minimum.reduceat(d[:, m:], self._starts, axis=-1)
                parts.append(np.where(self._inside(q), -big, big).min(axis=1))
        if self.circles.shape[0]:
            v = qe - self.circles[:, :2]
            parts.append((np.sqrt(dot(v, v)) - self.circles[:, 2]).min(axis=1))
        out = parts[0]
        for p in parts[1:]:
            out = np.minimum(out, p)
        return np.asarray(out)

    def distance(self, points: ArrayLike) -> FloatArray:
        """Signed distance ``(...)`` from ``points (..., 2)`` to the nearest geometry.

        Euclidean distance outside; inside a polygon or a circle minus the distance to its
        boundary; 0 on the geometry; ``+inf`` for the empty map. A bare segment is never
        "inside", so near walls alone it is ``>= 0``.
        """
        q = as_points(points, "points")
        flat = q.reshape(-1, 2)
        if self.is_empty:
            return np.full(q.shape[:-1], np.inf)
        return np.asarray(self._signed_flat(flat).reshape(q.shape[:-1]))

    def _nearest(self, points: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        q = as_points(points, "points")
        if self.is_empty:
            raise ValueError("the static map is empty: there is no nearest point")
        flat = q.reshape(-1, 2)
        sd, near, fb = self._features(flat)
        i = np.argmin(sd, axis=1)
        rows = np.arange(flat.shape[0])
        return flat, sd[rows, i], near[rows, i], fb[rows, i]

    def nearest(self, points: ArrayLike) -> FloatArray:
        """The nearest point ``(..., 2)`` of the geometry to each of ``points (..., 2)``.

        Outside, the closest point of the nearest segment, polygon edge or circle; inside a
        solid, the closest point of its boundary. ``|points - nearest| == |distance|``.
        Raises ``ValueError`` on the empty map (check :attr:`is_empty`).
        """
        q = as_points(points, "points")
        _, _, near, _ = self._nearest(q)
        return np.asarray(near.reshape(q.shape))

    def normal(self, points: ArrayLike) -> FloatArray:
        """Unit vectors ``(..., 2)``: the direction in which the signed distance grows.

        Outside, from the nearest point towards the query (away from the wall); inside a
        solid, from the query towards its nearest boundary point (outwards, the way out).
        On the geometry (within 1e-9 m): a polygon edge's outward normal, a circle's radial
        direction, and for a bare segment ``p0 → p1`` its right-hand normal
        ``(dy, -dx) / length``. At a circle's centre: ``+x``. Raises ``ValueError`` on the
        empty map.
        """
        q = as_points(points, "points")
        flat, sd, near, fb = self._nearest(q)
        diff = flat - near
        length = np.hypot(diff[:, 0], diff[:, 1])
        sign = np.where(sd < 0, -1.0, 1.0)[:, None]
        safe = np.where(length > _ON_GEOMETRY, length, 1.0)[:, None]
        out = np.where((length > _ON_GEOMETRY)[:, None], sign * diff / safe, fb) + 0.0
        return np.asarray(out.reshape(q.shape))

    def wall_points(self, point: ArrayLike, radius: float) -> FloatArray:
        """``(K, 2)``: the nearest point of each edge and each circle within ``radius`` of
        ``point (2,)`` — the map as point obstacles for a planner that repels from the
        nearest point of each wall (the potential-field planners). Empty map: ``(0, 2)``."""
        q = as_points(point, "point").reshape(2)
        out = []
        if self.edges.shape[0]:
            a, b = self.edges[:, 0], self.edges[:, 1]
            near, _ = closest_on_segment(q[None, :], a, b)
            d = np.hypot(*(near - q).T)
            out.append(near[d <= radius])
        if self.circles.shape[0]:
            c, r = self.circles[:, :2], self.circles[:, 2]
            rel = q - c
            dist = np.hypot(*rel.T)
            unit = np.where(dist[:, None] > 0, rel / np.where(dist > 0, dist, 1.0)[:, None],
                            np.array([1.0, 0.0]))
            near = c + r[:, None] * unit
            out.append(near[np.abs(dist - r) <= radius])
        if not out:
            return np.zeros((0, 2))
        return np.asarray(np.concatenate(out, axis=0), dtype=np.float64)

    def segments_within(self, points: ArrayLike, radius: float) -> NDArray[np.bool_]:
        """Which :attr:`edges` come within ``radius`` of each point: ``(..., E)`` booleans
        for ``points (..., 2)`` (for planners that only look locally)."""
        q = as_points(points, "points")
        d = point_segment_distance(q[..., None, :], self.edges[:, 0], self.edges[:, 1])
        return np.asarray(d <= radius)

    def crop(self, point: ArrayLike, radius: float) -> StaticMap:
        """The part of the map within ``radius`` of ``point (2,)``: the segments, polygons
        (whole) and circles whose signed distance from the point is ``<= radius``."""
        q = as_points(point, "point").reshape(-1, 2)
        if q.shape[0] != 1:
            raise ValueError(f"point: expected shape (2,), got {np.shape(point)}")
        if self.is_empty:
            return self
        sd, _, _ = self._features(q)
        keep = sd[0] <= radius
        m, p = self._m, len(self.polygons)
        return StaticMap(
            segments=self.segments[keep[:m]],
            polygons=tuple(v for v, k in zip(self.polygons, keep[m : m + p], strict=True) if k),
            circles=self.circles[keep[m + p :]],
        )

    # --- motion queries -------------------------------------------------------------------

    def swept_clearance(self, p0: ArrayLike, p1: ArrayLike) -> FloatArray:
        """Least signed distance ``(...)`` from the geometry to the straight motion
        ``p0 → p1`` (both ``(..., 2)``, broadcast).

        Exact: equal to the minimum of :meth:`distance` over the whole motion. For
        segments and edges it is the segment–segment distance (0 when the motion crosses
        or touches one — a fast robot jumping over a thin wall between two samples gets
        0), for circles the distance from the centre to the motion minus the radius, and a
        motion that enters a polygon gets minus the deepest penetration along it (solved in
        closed form from the polygon's edges and reflex vertices). A disc of radius ``r``
        moving along the motion collides when the clearance is ``< r``. ``+inf`` for the
        empty map.

        With numba (:func:`probavoid._backend.backend`), the pass over every (motion, edge)
        pair is compiled (:mod:`probavoid.world._kernel`, ~15–40 ns per pair against
        ~200 ns in numpy); both give the same values.
        """
        a0 = as_points(p0, "p0")
        a1 = as_points(p1, "p1")
        a0, a1 = np.broadcast_arrays(a0, a1)
        shape = a0.shape[:-1]
        if self.is_empty:
            return np.full(shape, np.inf)
        q0, q1 = a0.reshape(-1, 2), a1.reshape(-1, 2)
        return np.asarray(self._swept_flat(q0, q1).reshape(shape))

    def _swept_flat(self, q0: FloatArray, q1: FloatArray) -> FloatArray:
        if _backend.backend() == "numba":
            base, dp, touched = self._first_pass_numba(q0, q1)
        else:
            base, dp, touched = self._first_pass_numpy(q0, q1)
        if not self.polygons:
            return base
        for i in np.flatnonzero(touched.any(axis=0)):
            rows = np.flatnonzero(touched[:, i])
            deep = self._interior_min(int(i), q0[rows], q1[rows])
            dp[rows, i] = np.minimum(dp[rows, i], deep)
        return np.asarray(np.minimum(base, dp.min(axis=1)))

    def _first_pass_numpy(
        self, q0: FloatArray, q1: FloatArray
    ) -> tuple[FloatArray, FloatArray, NDArray[np.bool_]]:
        """For flat motions ``(n, 2)``: the least clearance to the bare segments and circles
        ``(n,)``, the least segment distance to each polygon's edges ``(n, P)`` and whether
        the motion touches each polygon or starts or ends inside it ``(n, P)``."""
        m, n = self._m, q0.shape[0]
        s0, s1 = q0[:, None, :], q1[:, None, :]
        base = np.full(n, np.inf)
        dp = np.zeros((n, 0))
        touched = np.zeros((n, 0), dtype=bool)
        if self.edges.shape[0]:
            d = segment_segment_distance(s0, s1, self.edges[:, 0], self.edges[:, 1])
            if m:
                base = d[:, :m].min(axis=1)
            if self.polygons:
                dp = np.minimum.reduceat(d[:, m:], self._starts, axis=-1)
                touched = (dp <= _TOUCH) | self._inside(q0) | self._inside(q1)
        if self.circles.shape[0]:
            dc = point_segment_distance(self.circles[:, :2], s0, s1) - self.circles[:, 2]
            base = np.minimum(base, dc.min(axis=1))
        return base, dp, touched

    def _first_pass_numba(
        self, q0: FloatArray, q1: FloatArray
    ) -> tuple[FloatArray, FloatArray, NDArray[np.bool_]]:
        """:meth:`_first_pass_numpy` compiled (:mod:`probavoid.world._kernel`)."""
        from probavoid.world._kernel import swept_first_pass

        n, p = q0.shape[0], len(self.polygons)
        base = np.empty(n)
        dp = np.empty((n, p))
        touched = np.empty((n, p), dtype=bool)
        swept_first_pass(
            np.ascontiguousarray(q0),
            np.ascontiguousarray(q1),
            self.edges,
            self._m,
            self._owner,
            p,
            _TOUCH,
            self.circles,
            base,
            dp,
            touched,
        )
        return base, dp, touched

    def _polygon_sd(self, i: int, q: FloatArray) -> FloatArray:
        """Signed distance ``(n,)`` of flat points ``q (n, 2)`` to polygon ``i`` alone."""
        v = self.polygons[i]
        a, b = v, np.roll(v, -1, axis=0)
        d = point_segment_distance(q[:, None, :], a, b).min(axis=1)
        inside = crossings(q[:, None, :], a, b).sum(axis=1) % 2 == 1
        return np.asarray(np.where(inside, -d, d))

    def _interior_min(self, i: int, p0: FloatArray, p1: FloatArray) -> FloatArray:
        """Least signed distance to polygon ``i`` over the motions ``p0 → p1 (n, 2)``.

        Inside, minus the distance to the boundary is the least of convex functions of the
        motion's parameter (distances to edges' lines and to reflex vertices — from inside
        nothing else can be nearest), so its minimum over the motion lies at an end or
        where two of them are equal; those parameters have closed forms (linear for two
        lines or two vertices, quadratic for a vertex and a line). The signed distance is
        evaluated exactly at every candidate.
        """
        v = self.polygons[i]
        k = v.shape[0]
        nrm = self._normals[self._m + self._starts[i] : self._m + self._starts[i] + k]
        dv = p1 - p0
        alpha = dot(p0[:, None, :] - v, nrm)  # (n, K): signed distance to each edge's line
        beta = dot(dv[:, None, :], nrm)  # its rate along the motion
        ts = [np.zeros((p0.shape[0], 1)), np.ones((p0.shape[0], 1))]
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            num = alpha[:, None, :] - alpha[:, :, None]
            den = beta[:, :, None] - beta[:, None, :]
            ts.append((num / den).reshape(p0.shape[0], -1))
            r = self._reflex[i]
            if r.shape[0]:
                w = p0[:, None, :] - r  # (n, R, 2)
                dd = dot(dv, dv)[:, None, None]
                qa = dd - beta[:, None, :] ** 2
                qb = 2.0 * (
                    dot(w, dv[:, None, :])[:, :, None] - alpha[:, None, :] * beta[:, None, :]
                )
                qc = dot(w, w)[:, :, None] - alpha[:, None, :] ** 2
                sq = np.sqrt(np.maximum(qb * qb - 4.0 * qa * qc, 0.0))
                qq = -0.5 * (qb + np.where(qb < 0, -sq, sq))
                for t in (qq / qa, qc / qq, -qc / qb):
                    ts.append(t.reshape(p0.shape[0], -1))
                dr = r[None, :, :] - r[:, None, :]  # (R, R, 2): v2 - v1
                rhs = (dot(r, r)[None, :] - dot(r, r)[:, None])[None] - 2.0 * dot(
                    p0[:, None, None, :], dr
                )
                ts.append((rhs / (2.0 * dot(dv[:, None, None, :], dr))).reshape(p0.shape[0], -1))
        t = np.concatenate(ts, axis=1)
        t = np.clip(np.where(np.isfinite(t), t, 0.0), 0.0, 1.0)
        pts = p0[:, None, :] + t[..., None] * dv[:, None, :]
        sd = self._polygon_sd(i, pts.reshape(-1, 2)).reshape(t.shape)
        return np.asarray(sd.min(axis=1))

    def path_clearance(self, path: ArrayLike) -> FloatArray:
        """Least signed distance ``(...)`` over a polyline ``path (..., S+1, 2)`` — the
        robot's motion in a step sampled into ``S`` chords (``S = 0``: the point's
        :meth:`distance`). The minimum of :meth:`swept_clearance` over its chords."""
        x = as_points(path, "path")
        if x.ndim < 2 or x.shape[-2] < 1:
            raise ValueError(f"path: expected shape (..., S+1, 2) with S >= 0, got {x.shape}")
        if x.shape[-2] == 1:
            return self.distance(x[..., 0, :])
        return np.asarray(self.swept_clearance(x[..., :-1, :], x[..., 1:, :]).min(axis=-1))

    # --- the peer packages' forms ---------------------------------------------------------

    def rvo_obstacles(self, sides: int = CIRCLE_SIDES) -> list[list[tuple[float, float]]]:
        """Vertex lists for ``pyrvo``: ``sim.add_obstacle(vertices)`` for each, then
        ``sim.process_obstacles()``.

        RVO2's convention: a 2-vertex list is a line obstacle (seen from both sides); a
        polygon is listed counter-clockwise (solid). A circle becomes the regular
        ``sides``-gon around it (:func:`circle_polygon`: its inscribed circle is the circle,
        so agents keep at least as far from it as from the circle).
        """
        out: list[list[tuple[float, float]]] = []
        for s in self.segments:
            out.append([(float(s[0, 0]), float(s[0, 1])), (float(s[1, 0]), float(s[1, 1]))])
        polys = list(self.polygons) + [circle_polygon(c[:2], c[2], sides) for c in self.circles]
        for v in polys:
            out.append([(float(x), float(y)) for x, y in v])
        return out

    def pysocialforce_obstacles(self, sides: int = CIRCLE_SIDES) -> FloatArray:
        """Line obstacles for ``pysocialforce.Simulator(..., obstacles=...)``: ``(N, 4)``
        rows ``[x_start, x_end, y_start, y_end]`` (its order), one per edge, then the
        edges of each circle's ``sides``-gon (:func:`circle_polygon`).

        pysocialforce samples each line every ``1 / resolution`` m (10 points per metre by
        default, ``int(length * resolution)`` points): a line shorter than 0.1 m gets no
        point and is not seen; subdivide the map's short edges if that matters.
        """
        e = [self.edges]
        for c in self.circles:
            v = circle_polygon(c[:2], c[2], sides)
            e.append(np.stack([v, np.roll(v, -1, axis=0)], axis=1))
        edges = np.concatenate(e, axis=0)
        return np.stack([edges[:, 0, 0], edges[:, 1, 0], edges[:, 0, 1], edges[:, 1, 1]], axis=-1)


# --- validation helpers -----------------------------------------------------------------------


def _check_coords(arr: FloatArray, where: str) -> None:
    if not np.isfinite(arr).all():
        raise ValueError(f"{where}: contains NaN or infinite values")
    if np.any(np.abs(arr) > COORD_LIMIT):
        raise ValueError(f"{where}: coordinates must lie within {COORD_LIMIT:g} m of the origin")


def _number(value: object, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise ValueError(f"{where}: must be a number, got {value!r}")
    v = float(value)
    if not math.isfinite(v):
        raise ValueError(f"{where}: must be finite, got {value!r}")
    return v


def _coord_list(value: object, where: str, single: bool = False) -> FloatArray:
    """A list of ``[x, y]`` pairs as ``(K, 2)``, each coordinate a finite number within
    ``COORD_LIMIT``; with ``single``, ``value`` is ``[[x, y]]`` and errors name ``where``."""
    if isinstance(value, str | bytes | Mapping) or not isinstance(value, Sequence | np.ndarray):
        raise ValueError(f"{where}: expected a list of [x, y] points, got {value!r}")
    out = np.empty((len(value), 2))
    for j, pt in enumerate(value):
        at = where if single else f"{where}[{j}]"
        if isinstance(pt, str | bytes | Mapping) or not isinstance(pt, Sequence | np.ndarray):
            raise ValueError(f"{at}: expected a point [x, y], got {pt!r}")
        if len(pt) != 2:
            raise ValueError(f"{at}: expected a point [x, y], got {len(pt)} numbers")
        for c in range(2):
            out[j, c] = _number(pt[c], at)
        if np.any(np.abs(out[j]) > COORD_LIMIT):
            raise ValueError(f"{at}: coordinates must lie within {COORD_LIMIT:g} m of the origin")
    return out


def _polygon_from_points(value: object, where: str) -> FloatArray:
    """The vertices ``(K, 2)`` (first not repeated) of a closed polygon listed in a file."""
    pts = _coord_list(value, where)
    if pts.shape[0] < 2 or not np.array_equal(pts[0], pts[-1]):
        got = (
            f"first {pts[0].tolist()} and last {pts[-1].tolist()}" if pts.shape[0] else "no points"
        )
        raise ValueError(
            f"{where}: a polygon must be closed (last point equal to the first), got {got}"
        )
    v = pts[:-1]
    distinct = np.unique(v, axis=0).shape[0]
    if distinct < 3:
        raise ValueError(f"{where}: a polygon needs at least 3 distinct vertices, got {distinct}")
    problem = simple_polygon_problem(v)
    if problem is not None:
        raise ValueError(f"{where}: {problem}")
    return v


# --- maps of the suites -----------------------------------------------------------------------


def doorway_entries(door_width: float = DOORWAY_DOOR_WIDTH) -> list[dict[str, Any]]:
    """SICNav's hallway (SPEC §2.5) as scenario-file entries: walls ``x = ±1`` for
    ``y ∈ [−4, 4]`` and a wall across ``y = 0`` with a door of ``door_width`` metres
    centred on ``x = 0`` (segments ``(−1, 0)–(−w/2, 0)`` and ``(w/2, 0)–(1, 0)``)."""
    w = float(door_width)
    if not (0.0 < w < 2.0):
        raise ValueError(
            f"door_width: must be > 0 and < 2 (the hallway's width), got {door_width!r}"
        )
    h = w / 2.0
    return [
        {"type": "segment", "points": [[-1.0, -4.0], [-1.0, 4.0]]},
        {"type": "segment", "points": [[1.0, -4.0], [1.0, 4.0]]},
        {"type": "segment", "points": [[-1.0, 0.0], [-h, 0.0]]},
        {"type": "segment", "points": [[h, 0.0], [1.0, 0.0]]},
    ]


def doorway_map(door_width: float = DOORWAY_DOOR_WIDTH) -> StaticMap:
    """SICNav's hallway bottleneck (SPEC §2.5) as a :class:`StaticMap` of four segments:
    :func:`doorway_entries`."""
    return StaticMap.from_entries(doorway_entries(door_width))
