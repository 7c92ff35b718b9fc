"""Loader for pedestrian trajectories in the ETH/UCY text format.

The format (Social GAN's split files): one row per pedestrian and frame, four
whitespace-separated numbers ``frame pedestrian_id x y``, positions in metres on the world
plane. Consecutive annotations of one pedestrian are ``frame_step`` frame numbers apart
(10 in the standard files, i.e. 0.4 s: a frame number is 0.04 s, and the time between
annotations is taken from the step unless given).

A pedestrian's annotations may have gaps. A gap (a difference larger than ``frame_step``
between consecutive frames of one pedestrian) ends the track and starts a new one; nothing
is ever interpolated. Every malformed input raises :class:`DataError` with the file name,
the line number and the problem: the loader never guesses.
"""

from __future__ import annotations

import math
import os
import re
import warnings
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "DATA_ENV",
    "DEFAULT_DT",
    "DEFAULT_FRAME_STEP",
    "SECONDS_PER_FRAME",
    "DataError",
    "Recording",
    "Track",
    "default_data_dir",
    "default_data_files",
    "load_ethucy",
    "resolve_data_file",
]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

#: Environment variable naming the directory that holds the ETH/UCY files.
DATA_ENV = "PROBAVOID_DATA"
#: Seconds between two consecutive annotations (one ``frame_step``) in ETH/UCY.
DEFAULT_DT = 0.4
#: Frame-number step of the standard files; used only when a file has no pedestrian with
#: two annotations (so the step cannot be inferred) and no ``frame_step`` is given.
DEFAULT_FRAME_STEP = 10
#: The standard files' clock: 10 frame numbers are 0.4 s (25 frames per second). A file's
#: ``dt`` is its frame step times this unless given: every 20th frame is 0.8 s.
SECONDS_PER_FRAME = DEFAULT_DT / DEFAULT_FRAME_STEP
#: Frame numbers must lie within +-2**53 (exact in floating point and far from int64's
#: limits, so frame arithmetic cannot overflow).
MAX_FRAME = 2**53
#: The dense replay form (:meth:`Recording.positions_by_frame`) refuses grids larger than
#: this many (frame, track) cells rather than exhausting memory.
MAX_DENSE_CELLS = 200_000_000


class DataError(ValueError):
    """A data file is missing or malformed. The message is one line naming file and problem."""


@dataclass(frozen=True, eq=False)
class Track:
    """One uninterrupted track: a pedestrian's annotations on consecutive grid frames.

    Attributes
    ----------
    ped_id : the pedestrian id of the file (an ``int`` when the file's value is integral).
    frames : (T,) frame numbers, increasing by exactly the recording's ``frame_step``.
    positions : (T, 2) positions ``(x, y)`` in metres.
    line_numbers : (T,) 1-based line numbers of the rows in the file (for messages).
    """

    ped_id: float | int
    frames: IntArray
    positions: FloatArray
    line_numbers: IntArray | None = None

    def __len__(self) -> int:
        return int(self.frames.shape[0])

    @property
    def start_frame(self) -> int:
        return int(self.frames[0])

    @property
    def end_frame(self) -> int:
        return int(self.frames[-1])

    def duration(self, dt: float = DEFAULT_DT) -> float:
        """Seconds from first to last annotation, ``(T - 1) * dt``."""
        return (len(self) - 1) * dt

    def path_length(self) -> float:
        """Metres walked along the annotated positions."""
        if len(self) < 2:
            return 0.0
        return float(np.linalg.norm(np.diff(self.positions, axis=0), axis=1).sum())


@dataclass(frozen=True, eq=False)
class Recording:
    """A loaded ETH/UCY file.

    Attributes
    ----------
    name : the file's stem (``"biwi_eth"``).
    frame_step : frame-number difference between consecutive annotations (normally 10).
    dt : seconds per ``frame_step`` (0.4 for ETH/UCY).
    tracks : uninterrupted tracks, ordered by (start frame, pedestrian id); a pedestrian
        with gaps contributes one track per uninterrupted piece.
    path : the file it was read from, if any.
    """

    name: str
    frame_step: int
    dt: float
    tracks: list[Track] = field(default_factory=list)
    path: Path | None = None

    @property
    def num_pedestrians(self) -> int:
        return len({t.ped_id for t in self.tracks})

    @property
    def num_rows(self) -> int:
        return sum(len(t) for t in self.tracks)

    @property
    def first_frame(self) -> int:
        return min(t.start_frame for t in self.tracks)

    @property
    def last_frame(self) -> int:
        return max(t.end_frame for t in self.tracks)

    def frames_array(self) -> IntArray:
        """(F,) the frame grid ``first_frame, first_frame + frame_step, ..., last_frame``.

        Frames without any annotation are included: the grid is uniform in time (``dt``).
        """
        return np.arange(self.first_frame, self.last_frame + 1, self.frame_step, dtype=np.int64)

    def positions_by_frame(self) -> tuple[IntArray, FloatArray, NDArray[np.bool_]]:
        """Dense form for replay: one column per track, one row per grid frame.

        Returns
        -------
        frames : (F,) the frame grid of :meth:`frames_array`; time of row ``f`` is
            ``(frames[f] - frames[0]) / frame_step * dt``.
        positions : (F, P, 2) with ``P = len(tracks)``; NaN where the track is absent.
        present : (F, P) bool, True where column ``p`` (``tracks[p]``) is annotated.
        """
        n_f = (self.last_frame - self.first_frame) // self.frame_step + 1
        n_p = len(self.tracks)
        if n_f * n_p > MAX_DENSE_CELLS:
            raise DataError(
                f"{self.name}: frames {self.first_frame}..{self.last_frame} (step "
                f"{self.frame_step}) x {n_p} tracks is too large a grid for a dense replay"
            )
        frames = self.frames_array()
        positions = np.full((n_f, n_p, 2), np.nan)
        present = np.zeros((n_f, n_p), dtype=bool)
        for p, track in enumerate(self.tracks):
            rows = (track.frames - frames[0]) // self.frame_step
            positions[rows, p] = track.positions
            present[rows, p] = True
        return frames, positions, present


def _repo_root() -> Path:
    # src/probavoid/data/ethucy.py -> parents: data, probavoid, src, <repo root>
    return Path(__file__).resolve().parents[3]


def default_data_dir() -> Path:
    """Where the ETH/UCY files are looked for by default.

    ``$PROBAVOID_DATA`` if set (and non-empty), else ``../shared/data/ethucy`` beside the
    repository (``<repo root>/../shared/data/ethucy``). The directory need not exist.
    """
    env = os.environ.get(DATA_ENV, "").strip()
    if env:
        return Path(env).expanduser()
    return _repo_root().parent / "shared" / "data" / "ethucy"


def default_data_files() -> list[Path]:
    """The ``*.txt`` files of :func:`default_data_dir`, sorted; empty if there are none.

    If ``$PROBAVOID_DATA`` names a single file, that file alone.
    """
    where = default_data_dir()
    if where.is_file():
        return [where]
    if not where.is_dir():
        return []
    return sorted(p for p in where.glob("*.txt") if p.is_file())


def _where_to_put() -> str:
    return (
        f"put the ETH/UCY files (frame pedestrian_id x y) in {default_data_dir()} "
        f"or set {DATA_ENV} to their directory"
    )


def resolve_data_file(path: str | os.PathLike[str]) -> Path:
    """The file ``path`` names: as given if it exists, else (for a bare file name) the file of
    that name in :func:`default_data_dir`.

    Raises
    ------
    DataError
        When neither exists (the message says where to put the data) or it is a directory.
    """
    p = Path(path).expanduser()
    if not p.exists() and not p.is_absolute() and len(p.parts) == 1:
        candidate = default_data_dir() / p
        if candidate.exists():
            p = candidate
    if not p.exists():
        raise DataError(f"{path}: data file not found; {_where_to_put()}")
    if p.is_dir():
        raise DataError(f"{path}: is a directory, expected an ETH/UCY text file")
    return p


#: A plain decimal number (what the files hold); Python's float() would also read
#: ``1_000``, non-ASCII digits and surrounding junk of other kinds.
_NUMBER = re.compile(r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")
_NON_FINITE = re.compile(r"[+-]?(?:nan|inf|infinity)", re.IGNORECASE)


def _parse_number(token: str, what: str, where: str) -> float:
    if _NON_FINITE.fullmatch(token):
        raise DataError(f"{where}: {what} is not finite: {token!r}")
    if not _NUMBER.fullmatch(token):
        raise DataError(f"{where}: {what} is not a number: {token!r}")
    value = float(token)
    if not math.isfinite(value):
        raise DataError(f"{where}: {what} is not finite: {token!r}")
    return value


def _parse_rows(text: str, label: str) -> tuple[list[int], list[float], FloatArray, list[int]]:
    """Frames, ids, positions (N, 2) and 1-based line numbers of the non-blank rows."""
    frames: list[int] = []
    ids: list[float] = []
    xy: list[tuple[float, float]] = []
    lines: list[int] = []
    for lineno, raw in enumerate(text.splitlines(), start=1):
        stripped = raw.strip()
        if not stripped or stripped.startswith("#"):
            continue
        tokens = stripped.split()
        where = f"{label} line {lineno}"
        if len(tokens) != 4:
            raise DataError(
                f"{where}: expected 4 columns (frame pedestrian_id x y), got {len(tokens)}"
            )
        frame = _parse_number(tokens[0], "frame", where)
        if frame != int(frame):
            raise DataError(f"{where}: frame is not an integer: {tokens[0]!r}")
        if abs(frame) > MAX_FRAME:
            raise DataError(f"{where}: frame {tokens[0]!r} is out of range (|frame| <= 2**53)")
        ped = _parse_number(tokens[1], "pedestrian_id", where)
        x = _parse_number(tokens[2], "x", where)
        y = _parse_number(tokens[3], "y", where)
        frames.append(int(frame))
        ids.append(ped)
        xy.append((x, y))
        lines.append(lineno)
    positions = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    return frames, ids, positions, lines


def _infer_frame_step(frames: IntArray, ped_index: IntArray, order: IntArray) -> int | None:
    """Most common positive difference between consecutive frames of one pedestrian."""
    f = frames[order]
    same = ped_index[order][1:] == ped_index[order][:-1]
    diffs = np.diff(f)[same]
    diffs = diffs[diffs > 0]
    if diffs.size == 0:
        return None
    counts = Counter(diffs.tolist())
    best = max(counts.values())
    # Ties: the smallest step (a coarser step would put the finer frames off the grid).
    return int(min(d for d, c in counts.items() if c == best))


def load_ethucy(
    path: str | os.PathLike[str],
    *,
    frame_step: int | None = None,
    dt: float | None = None,
) -> Recording:
    """Read an ETH/UCY-format file into a :class:`Recording`.

    Parameters
    ----------
    path : the file. A bare file name that does not exist in the working directory is
        looked up in :func:`default_data_dir` (``$PROBAVOID_DATA`` or
        ``../shared/data/ethucy`` beside the repository).
    frame_step : frame-number step between consecutive annotations. Default: the most
        common positive difference between consecutive frames of one pedestrian (10 for
        the standard files).
    dt : seconds per ``frame_step``. Default: ``frame_step`` times
        :data:`SECONDS_PER_FRAME` (0.04 s, the standard files' clock), so 0.4 s for the
        standard files and 0.8 s for a copy that keeps every other annotation. A file whose
        frame numbers count something else (1 per annotation, say) needs ``dt``; one whose
        step is not 10 gets a :class:`UserWarning` naming the ``dt`` assumed.

    Blank lines and lines starting with ``#`` are skipped. Rows may come in any order.

    Raises
    ------
    DataError
        The file is missing (the message says where to put it), empty, or malformed: a row
        without exactly 4 columns (a missing column), a field that is not a plain decimal
        number (text, ``1_0``, hex) or not finite, a frame that is not an integer, beyond
        ``2**53`` or not on the grid ``first frame + j * frame_step``, or two rows with the
        same (frame, pedestrian_id). Messages name file, line and problem. Gaps in a track
        are not errors: they split it (see the module docstring).
    """
    if dt is not None and not (math.isfinite(dt) and dt > 0):
        raise DataError(f"dt: must be finite and > 0, got {dt!r}")
    if frame_step is not None and (int(frame_step) != frame_step or frame_step < 1):
        raise DataError(f"frame_step: must be a positive integer, got {frame_step!r}")
    p = resolve_data_file(path)
    label = p.name
    try:
        text = p.read_text(encoding="utf-8-sig")  # a byte-order mark is not data
    except UnicodeDecodeError as exc:
        raise DataError(f"{label}: not a text file ({exc.reason})") from None
    except OSError as exc:
        raise DataError(f"{label}: cannot be read ({exc.strerror})") from None

    frames_l, ids_l, positions, lines_l = _parse_rows(text, label)
    if not frames_l:
        raise DataError(f"{label}: empty file, no rows of 'frame pedestrian_id x y'")
    frames = np.asarray(frames_l, dtype=np.int64)
    ids = np.asarray(ids_l, dtype=np.float64)
    lines = np.asarray(lines_l, dtype=np.int64)

    uniq_ids, ped_index = np.unique(ids, return_inverse=True)
    ped_index = ped_index.astype(np.int64)
    order = np.lexsort((frames, ped_index))  # by pedestrian, then frame (stable)

    # Duplicate (frame, pedestrian) rows.
    o_f, o_p = frames[order], ped_index[order]
    dup = np.flatnonzero((o_f[1:] == o_f[:-1]) & (o_p[1:] == o_p[:-1]))
    if dup.size:
        first, second = sorted((int(lines[order[dup[0]]]), int(lines[order[dup[0] + 1]])))
        raise DataError(
            f"{label} line {second}: duplicate row for frame {int(o_f[dup[0]])}, pedestrian "
            f"{_fmt_id(float(uniq_ids[o_p[dup[0]]]))} (first at line {first})"
        )

    if frame_step is None:
        step = _infer_frame_step(frames, ped_index, order)
        if step is None:
            step = DEFAULT_FRAME_STEP
    else:
        step = int(frame_step)

    if dt is None:
        dt = step * SECONDS_PER_FRAME
        if step != DEFAULT_FRAME_STEP:
            warnings.warn(
                f"{label}: frame step {step}, not {DEFAULT_FRAME_STEP}: assuming {dt:g} s between "
                f"annotations ({SECONDS_PER_FRAME:g} s per frame number, as in the standard "
                "files); if the file's clock differs, give dt (--dt)",
                UserWarning,
                stacklevel=2,
            )

    # Every frame on the grid first_frame + j * step.
    f0 = int(frames.min())
    off = np.flatnonzero((frames - f0) % step != 0)
    if off.size:
        bad = int(off[np.argmin(lines[off])])
        raise DataError(
            f"{label} line {int(lines[bad])}: frame {int(frames[bad])} is not on the frame grid "
            f"{f0} + j*{step} (frame_step {step})"
        )

    # Split each pedestrian's rows into uninterrupted tracks.
    o_lines = lines[order]
    o_xy = positions[order]
    breaks = np.flatnonzero((o_p[1:] != o_p[:-1]) | (np.diff(o_f) != step)) + 1
    bounds = np.concatenate([[0], breaks, [o_f.shape[0]]])
    tracks: list[Track] = []
    for a, b in zip(bounds[:-1], bounds[1:], strict=True):
        tracks.append(
            Track(
                ped_id=_id_value(float(uniq_ids[o_p[a]])),
                frames=o_f[a:b].copy(),
                positions=o_xy[a:b].copy(),
                line_numbers=o_lines[a:b].copy(),
            )
        )
    tracks.sort(key=lambda t: (t.start_frame, float(t.ped_id)))
    return Recording(name=p.stem, frame_step=step, dt=float(dt), tracks=tracks, path=p)


def _id_value(value: float) -> float | int:
    return int(value) if value.is_integer() else value


def _fmt_id(value: float) -> str:
    return str(_id_value(value))
