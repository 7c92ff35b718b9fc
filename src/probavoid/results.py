"""Finished episodes on disk, as they finish: benchmark runs that survive interruption.

A :class:`ResultStore` is an append-only JSON-lines file, one finished episode per line::

    {"key": "<episode key>", "row": {<the per-episode row of probavoid.bench>}}

Each line is written with a single ``write`` and flushed to disk (``fsync``) before the
next episode starts; its trailing newline is the commit marker. A run killed at any moment
(even ``SIGKILL`` in the middle of a write) leaves complete lines plus at most one partial
last line, which reading ignores and reopening cuts off. Resuming skips every episode whose
key is in the file and runs the rest, and the final table is assembled from the file in the
suite's order — so it equals the table of an uninterrupted run, with no episode lost or
counted twice.

The key of an episode is ``(suite, group, seed, planner, params)``: an episode run with
other planner parameters is another episode. One run at a time may write a file (an
exclusive ``flock``; a killed run's lock goes with it).
"""

from __future__ import annotations

import fcntl
import json
import os
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from types import TracebackType
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    import pandas as pd

    from probavoid.bench import EpisodeSpec
    from probavoid.parallel import SuiteRequest

__all__ = [
    "ResultStore",
    "ResultsError",
    "episode_key",
    "read_results",
    "resumable_bench",
    "resumable_sweep",
]


class ResultsError(ValueError):
    """A results file cannot be used; the message is one line naming the file and why."""


def episode_key(
    suite: str, group: str, seed: int, planner: str, params: Mapping[str, Any] | None = None
) -> str:
    """The identity of one episode, as a canonical JSON string."""
    return json.dumps(
        {
            "suite": suite,
            "group": group,
            "seed": int(seed),
            "planner": planner,
            "params": dict(params or {}),
        },
        sort_keys=True,
        separators=(",", ":"),
        default=_plain,
    )


def _plain(value: Any) -> Any:
    """NumPy scalars and arrays as plain Python values (JSON's ``default`` hook)."""
    item = getattr(value, "item", None)
    if callable(item):
        try:
            return value.tolist() if hasattr(value, "ndim") and value.ndim else item()
        except (TypeError, ValueError):
            pass
    raise TypeError(f"not JSON-serialisable: {type(value).__name__}")


def _parse(data: bytes, label: str) -> tuple[dict[str, dict[str, Any]], int]:
    """The committed records of a file's bytes and the length of its committed part."""
    end = data.rfind(b"\n") + 1  # everything after the last newline is uncommitted
    records: dict[str, dict[str, Any]] = {}
    for lineno, line in enumerate(data[:end].split(b"\n")[:-1], start=1):
        if not line.strip():
            continue
        try:
            rec = json.loads(line)
        except (UnicodeDecodeError, json.JSONDecodeError):
            raise ResultsError(f"{label} line {lineno}: not a JSON record") from None
        if not isinstance(rec, dict) or not isinstance(rec.get("key"), str) or not isinstance(
            rec.get("row"), dict
        ):
            raise ResultsError(f"{label} line {lineno}: expected {{'key': ..., 'row': ...}}")
        records.setdefault(rec["key"], rec["row"])  # a key seen again is the same episode
    return records, end


def read_results(path: str | os.PathLike[str]) -> dict[str, dict[str, Any]]:
    """The finished episodes of a results file, ``{key: row}``; a partial last line (a run
    killed while writing it) is ignored. A missing file has none."""
    p = Path(path)
    try:
        data = p.read_bytes()
    except FileNotFoundError:
        return {}
    except OSError as exc:
        raise ResultsError(f"{p}: cannot be read ({exc.strerror})") from None
    return _parse(data, str(p))[0]


class ResultStore:
    """An append-only results file, open for one run.

    Parameters
    ----------
    path : the file; created (with its directory) if missing.
    resume : continue the run whose episodes the file holds. Without it a file that
        already holds finished episodes is an error (nothing is overwritten).

    Raises
    ------
    ResultsError
        The file holds episodes and ``resume`` is False, another run is writing it, or a
        committed line is not a record.
    """

    def __init__(self, path: str | os.PathLike[str], *, resume: bool = False) -> None:
        self.path = Path(path)
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            created = not self.path.exists()
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT | os.O_APPEND, 0o644)
        except OSError as exc:
            raise ResultsError(f"{self.path}: cannot be opened ({exc.strerror})") from None
        try:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                raise ResultsError(f"{self.path}: another run is writing this file") from None
            data = _read_all(fd)
            records, committed = _parse(data, str(self.path))
            if records and not resume:
                raise ResultsError(
                    f"{self.path}: already holds {len(records)} finished episode(s); pass "
                    "--resume to continue that run, or choose another --out"
                )
            if committed < len(data):
                os.ftruncate(fd, committed)  # drop the partial line of a killed writer
                os.fsync(fd)
            if created:
                _fsync_dir(self.path.parent)
        except BaseException:
            os.close(fd)
            raise
        self._fd: int | None = fd
        self._records = records
        self.resumed = len(records)

    def __contains__(self, key: object) -> bool:
        return key in self._records

    def __len__(self) -> int:
        return len(self._records)

    def __getitem__(self, key: str) -> dict[str, Any]:
        return self._records[key]

    def append(self, key: str, row: Mapping[str, Any]) -> None:
        """Commit one finished episode: written and on disk when this returns. A key that is
        already there is not written again."""
        if self._fd is None:
            raise ResultsError(f"{self.path}: the store is closed")
        if key in self._records:
            return
        row = dict(row)
        line = json.dumps({"key": key, "row": row}, default=_plain) + "\n"
        # json.loads of the line gives back exactly these values (floats round-trip).
        data = line.encode("utf-8")
        view = memoryview(data)
        while view:
            n = os.write(self._fd, view)
            view = view[n:]
        os.fsync(self._fd)
        self._records[key] = json.loads(line)["row"]

    def close(self) -> None:
        if self._fd is not None:
            os.close(self._fd)  # releases the lock
            self._fd = None

    def __enter__(self) -> ResultStore:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()


def _read_all(fd: int) -> bytes:
    chunks: list[bytes] = []
    offset = 0
    while True:
        chunk = os.pread(fd, 1 << 20, offset)
        if not chunk:
            return b"".join(chunks)
        chunks.append(chunk)
        offset += len(chunk)


def _fsync_dir(path: Path) -> None:
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


# --- resumable runs -----------------------------------------------------------------------------


def resumable_bench(
    specs: Sequence[EpisodeSpec],
    planners: Sequence[str],
    params: Mapping[str, Mapping[str, Any]] | None,
    store: ResultStore,
    on_episode: Callable[[dict[str, Any]], None] | None = None,
    *,
    request: SuiteRequest | None = None,
    workers: int = 1,
    scheduler: str | None = None,
) -> pd.DataFrame:
    """:func:`probavoid.bench.run_bench` that commits each finished episode to ``store`` and
    skips those already there; returns the whole table, in ``run_bench``'s order. Given
    the ``request`` that made ``specs``, on ``workers`` processes or a dask ``scheduler``
    (:func:`probavoid.parallel.run_bench_parallel`)."""
    import pandas as pd

    from probavoid.bench import run_bench
    from probavoid.parallel import run_bench_parallel

    params = params or {}

    def key(spec: EpisodeSpec, planner: str) -> str:
        return episode_key(spec.suite, spec.group, spec.seed, planner, params.get(planner))

    def commit(row: dict[str, Any]) -> None:
        k = episode_key(row["suite"], row["group"], row["seed"], row["planner"],
                        params.get(row["planner"]))
        store.append(k, row)
        if on_episode is not None:
            on_episode(row)

    plain = {p: dict(v) for p, v in params.items()}
    done = lambda spec, planner: key(spec, planner) in store  # noqa: E731
    if request is None:
        run_bench(specs, planners, plain, on_episode=commit, skip=done)
    else:
        run_bench_parallel(request, planners, plain, workers=workers, scheduler=scheduler,
                           on_episode=commit, skip=done)  # fmt: skip
    return pd.DataFrame([store[key(s, p)] for s in specs for p in planners])


def pending_bench(
    specs: Sequence[EpisodeSpec],
    planners: Sequence[str],
    params: Mapping[str, Mapping[str, Any]] | None,
    store: ResultStore,
) -> int:
    """How many episodes of the run are not in ``store`` yet."""
    params = params or {}
    return sum(
        episode_key(s.suite, s.group, s.seed, p, params.get(p)) not in store
        for s in specs
        for p in planners
    )


def resumable_sweep(
    suite: str,
    planner: str,
    grid: dict[str, list[Any]],
    store: ResultStore,
    episodes: int | None = None,
    first_seed: int = 0,
    pattern: str | None = None,
    data: Sequence[str | Path] | None = None,
    humans: int | None = None,
    **sweep_options: Any,
) -> pd.DataFrame:
    """:func:`probavoid.sweep.run_sweep` that commits each finished task's episodes to
    ``store`` and skips those already there; returns the whole table, sorted as
    ``run_sweep`` sorts it."""
    import pandas as pd

    from probavoid.bench import suite_episodes
    from probavoid.sweep import grid_points, run_sweep

    specs = suite_episodes(
        suite, episodes, first_seed, pattern, data, humans, **sweep_options.get("options", {})
    )
    points = grid_points(grid)

    def key(group: str, seed: int, point: Mapping[str, Any]) -> str:
        return episode_key(suite, group, seed, planner, point)

    def commit(rows: list[dict[str, Any]]) -> None:
        for row in rows:
            point = {k: row[f"param.{k}"] for k in grid}
            store.append(key(row["group"], row["seed"], point), row)

    run_sweep(
        suite, planner, grid, episodes, first_seed, pattern, data, humans,
        on_rows=commit, done=lambda point, group, seed: key(group, seed, point) in store,
        **sweep_options,
    )
    df = pd.DataFrame([store[key(s.group, s.seed, p)] for p in points for s in specs])
    if df.empty:
        return df
    order = [f"param.{k}" for k in grid] + ["group", "seed"]
    return df.sort_values(order, kind="stable").reset_index(drop=True)
