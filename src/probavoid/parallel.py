"""``bench`` on every core: a suite's episodes spread over local processes or a dask cluster.

Episodes are seeded and independent, so they can run anywhere. The episodes of a suite
are cut into contiguous chunks of its episode list. Each worker rebuilds the list from the
:class:`SuiteRequest`, because a scenario with live humans holds closures that do not
pickle. It runs its chunk with :func:`probavoid.bench.run_bench`, so the paper suite keeps
its batch kernel inside a chunk. The parent puts the rows back in the serial order. The
table, and every figure computed from it, is the same for any number of workers
(``tests/test_parallel.py``).

- ``workers=1`` and no ``scheduler``: in this process, exactly :func:`run_bench`. So too a
  run of fewer than :data:`SERIAL_BELOW` episodes, and one whose planners are all compiled
  batch kernels (``paper``, ``apf``, ``straight``: a whole suite in a second).
- ``workers=N``: ``N`` local processes (``spawn``: a worker imports probavoid afresh,
  nothing inherited from the parent's threads).
- ``scheduler=ADDRESS``: the workers of an existing dask.distributed cluster (each needs
  probavoid installed and the suite's data files at the same paths).
"""

from __future__ import annotations

import math
import multiprocessing
import os
from collections.abc import Callable, Iterator, Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any

import pandas as pd

__all__ = ["SuiteRequest", "default_workers", "run_bench_parallel", "chunk_bounds"]

#: Fewest episodes in a chunk (but the last).
MIN_CHUNK = 4
#: Chunks per worker: episodes differ in length tenfold, so many small chunks finish
#: evenly (and move the progress bar); a chunk costs one pickled request and its rows.
CHUNKS_PER_WORKER = 16
#: A run of fewer episodes stays in this process: starting a worker costs about a second.
SERIAL_BELOW = 16


def default_workers() -> int:
    """The cores this process may run on (``--workers`` default)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


@dataclass(frozen=True)
class SuiteRequest:
    """The arguments of :func:`probavoid.bench.suite_episodes`, in a form that pickles."""

    suite: str
    episodes: int | None = None
    first_seed: int = 0
    pattern: str | None = None
    data: tuple[str, ...] | None = None
    humans: int | None = None
    dt: float | None = None
    variant: str | None = None
    visible: bool = False
    kinematics: str | None = None
    robot: tuple[tuple[str, Any], ...] | None = None
    perception: str | None = None

    @classmethod
    def of(
        cls,
        suite: str,
        episodes: int | None = None,
        first_seed: int = 0,
        pattern: str | None = None,
        data: Sequence[str | Path] | None = None,
        humans: int | None = None,
        dt: float | None = None,
        *,
        variant: str | None = None,
        visible: bool = False,
        kinematics: str | None = None,
        robot: Mapping[str, Any] | None = None,
        perception: str | None = None,
    ) -> SuiteRequest:
        """The request for ``suite_episodes`` called with these arguments."""
        return cls(
            suite, episodes, first_seed, pattern,
            tuple(str(d) for d in data) if data else None, humans, dt, variant, visible,
            kinematics, tuple(sorted(robot.items())) if robot else None, perception or None,
        )  # fmt: skip

    def specs(self) -> list[Any]:
        """The suite's episodes (:func:`probavoid.bench.suite_episodes`), built once per
        process."""
        return list(_specs_of(self))


@lru_cache(maxsize=4)
def _specs_of(request: SuiteRequest) -> tuple[Any, ...]:
    from probavoid.bench import suite_episodes

    r = request
    return tuple(
        suite_episodes(
            r.suite, r.episodes, r.first_seed, r.pattern, list(r.data) if r.data else None,
            r.humans, r.dt, variant=r.variant, visible=r.visible, kinematics=r.kinematics,
            robot=dict(r.robot) if r.robot else None, perception=r.perception,
        )
    )  # fmt: skip


def chunk_bounds(n: int, workers: int) -> list[tuple[int, int]]:
    """``[lo, hi)`` index ranges cutting ``n`` episodes into chunks for ``workers``: about
    :data:`CHUNKS_PER_WORKER` per worker, none smaller than :data:`MIN_CHUNK` (but the
    last)."""
    if n <= 0:
        return []
    size = max(MIN_CHUNK, math.ceil(n / (workers * CHUNKS_PER_WORKER)))
    return [(lo, min(lo + size, n)) for lo in range(0, n, size)]


def _run_chunk(
    request: SuiteRequest,
    lo: int,
    hi: int,
    todo: dict[int, tuple[str, ...]],
    planners: tuple[str, ...],
    params: dict[str, dict[str, Any]],
) -> list[dict[str, Any]]:
    """The rows of episodes ``lo .. hi-1`` of ``request``: for episode ``i``, the planners
    ``todo[i]``; in :func:`probavoid.bench.run_bench`'s order."""
    from probavoid.bench import bench_rows

    specs = _specs_of(request)[lo:hi]
    wanted = {id(specs[i - lo]): set(ps) for i, ps in todo.items()}
    return bench_rows(
        specs, planners, params, skip=lambda s, p: p not in wanted.get(id(s), ())
    )


def run_bench_parallel(
    request: SuiteRequest,
    planners: Sequence[str],
    params: Mapping[str, Mapping[str, Any]] | None = None,
    *,
    workers: int = 1,
    scheduler: str | None = None,
    on_episode: Callable[[dict[str, Any]], None] | None = None,
    skip: Callable[[Any, str], bool] | None = None,
) -> pd.DataFrame:
    """:func:`probavoid.bench.run_bench` of ``request``'s episodes on ``workers`` local
    processes or on the dask cluster at ``scheduler``; the same table for any number of
    workers. ``on_episode`` is called in this process with each finished row (a chunk's
    rows at once); ``skip(spec, planner)`` marks episodes not to run."""
    from probavoid.bench import bench_rows
    from probavoid.planners.base import make_planner

    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ValueError(f"workers: must be an integer >= 1, got {workers!r}")
    plist = tuple(planners)
    pdict = {p: dict(v) for p, v in (params or {}).items()}
    batched = True
    for p in plist:
        planner = make_planner(p, **pdict.get(p, {}))  # fail fast on a bad name or parameter
        batched = batched and planner.kernel() is not None
    specs = request.specs()
    todo = {
        i: ps
        for i, s in enumerate(specs)
        if (ps := tuple(p for p in plist if skip is None or not skip(s, p)))
    }
    chunks = [
        (lo, hi, {i: todo[i] for i in range(lo, hi) if i in todo})
        for lo, hi in chunk_bounds(len(specs), workers)
    ]
    chunks = [c for c in chunks if c[2]]
    # Compiled planners run thousands of episodes a second in one batch: starting workers
    # would cost more than it saves (the paper suite with paper: 3.3 s here, 5.2 s on two).
    if scheduler is None and (
        workers == 1 or batched or len(chunks) <= 1 or len(todo) < SERIAL_BELOW
    ):
        rows = bench_rows(specs, plist, pdict, on_episode=on_episode, skip=skip)
        return pd.DataFrame(rows)
    done: dict[int, list[dict[str, Any]]] = {}
    jobs = [(request, lo, hi, t, plist, pdict) for lo, hi, t in chunks]
    for k, chunk_rows in _map_unordered(_run_chunk, jobs, workers, scheduler):
        done[k] = chunk_rows
        if on_episode is not None:
            for row in chunk_rows:
                on_episode(row)
    return pd.DataFrame([row for k in range(len(jobs)) for row in done[k]])


def _map_unordered(
    fn: Callable[..., list[dict[str, Any]]],
    jobs: Sequence[tuple[Any, ...]],
    workers: int,
    scheduler: str | None,
) -> Iterator[tuple[int, list[dict[str, Any]]]]:
    """``(k, fn(*jobs[k]))`` as the jobs finish."""
    if scheduler is not None:
        from dask.distributed import Client
        from dask.distributed import as_completed as dask_completed

        client = Client(scheduler)
        try:
            futures = {client.submit(fn, *job, pure=False): k for k, job in enumerate(jobs)}
            for fut in dask_completed(list(futures)):
                yield futures[fut], fut.result()
        finally:
            client.close()
        return
    context = multiprocessing.get_context("spawn")
    pool = ProcessPoolExecutor(
        max_workers=min(workers, len(jobs)), mp_context=context,
        initializer=_exit_with_parent, initargs=(os.getpid(),),
    )  # fmt: skip
    try:
        pending = {pool.submit(fn, *job): k for k, job in enumerate(jobs)}
        for fut in as_completed(pending):
            yield pending[fut], fut.result()
    finally:  # on an error or Ctrl-C, the workers' chunks are not waited for
        pool.shutdown(wait=True, cancel_futures=True)


#: Seconds between a worker's looks at whether its parent still runs.
PARENT_POLL_S = 0.5


def _exit_with_parent(parent: int) -> None:
    """A worker's initializer: end the worker when the process that started it is gone
    (killed, say, before it could shut its pool down), instead of running on orphaned."""
    import threading
    import time

    def watch() -> None:
        while True:
            time.sleep(PARENT_POLL_S)
            if os.getppid() != parent:
                os._exit(1)

    threading.Thread(target=watch, name="probavoid-parent-watch", daemon=True).start()
