"""Which backend computes the fused kernels, and on how many threads (a leaf module:
:mod:`probavoid.field` and :mod:`probavoid.kernel` both ask it).

``"numba"`` (the compiled kernels of :mod:`probavoid._jit`, default when numba is
installed) or ``"numpy"`` (the library's vectorised functions); ``PROBAVOID_KERNEL=
numba|numpy|auto`` or :func:`set_backend` / :func:`use_backend` choose. The two give the
same results (``tests/test_kernel.py``).
"""

from __future__ import annotations

import contextlib
import importlib
import importlib.util
import os
from collections.abc import Iterator
from types import ModuleType
from typing import Literal

__all__ = [
    "BACKENDS",
    "ENV_VAR",
    "THREADS_VAR",
    "backend",
    "jit",
    "set_backend",
    "set_threads",
    "threads",
    "use_backend",
]

Backend = Literal["numba", "numpy"]

BACKENDS: tuple[Backend, ...] = ("numba", "numpy")
ENV_VAR = "PROBAVOID_KERNEL"
THREADS_VAR = "PROBAVOID_THREADS"

_chosen: str | None = None
_threads: int | None = None
_jit_module: ModuleType | None = None


def _numba_installed() -> bool:
    return importlib.util.find_spec("numba") is not None


def backend() -> Backend:
    """The backend in use: :func:`set_backend`'s choice, else ``$PROBAVOID_KERNEL``, else
    ``numba`` when it is installed, else ``numpy``."""
    choice = _chosen if _chosen is not None else os.environ.get(ENV_VAR, "auto").strip()
    if choice == "numpy":
        return "numpy"
    if choice in ("numba", "auto", ""):
        if _numba_installed():
            return "numba"
        if choice == "numba":
            raise RuntimeError(f"{ENV_VAR}=numba: numba is not installed (pip install numba)")
        return "numpy"
    raise ValueError(f"{ENV_VAR}: expected numba, numpy or auto, got {choice!r}")


def set_backend(name: str | None) -> None:
    """Use ``"numba"`` or ``"numpy"`` from now on; ``None`` returns to the default."""
    global _chosen
    if name is not None and name not in (*BACKENDS, "auto"):
        raise ValueError(f"backend: expected numba, numpy or auto, got {name!r}")
    _chosen = name
    backend()  # fail now if numba was asked for and is missing


@contextlib.contextmanager
def use_backend(name: str) -> Iterator[None]:
    """``with use_backend("numpy"): ...`` — a backend for a block of code."""
    global _chosen
    before = _chosen
    set_backend(name)
    try:
        yield
    finally:
        _chosen = before


def threads() -> int:
    """Threads of the compiled batch engine: :func:`set_threads`'s choice, else
    ``$PROBAVOID_THREADS``, else 1 (episodes spread over threads give the same results)."""
    n = _threads if _threads is not None else os.environ.get(THREADS_VAR, "1").strip()
    try:
        value = int(n)
    except ValueError:
        raise ValueError(f"{THREADS_VAR}: expected a positive integer, got {n!r}") from None
    if value < 1:
        raise ValueError(f"{THREADS_VAR}: expected a positive integer, got {n!r}")
    if value > 1:
        import numba

        value = min(value, int(getattr(numba.config, "NUMBA_NUM_THREADS", value)))
        numba.set_num_threads(value)
    return value


def set_threads(n: int | None) -> None:
    """Run the compiled batch engine on ``n`` threads (``None``: back to the default)."""
    global _threads
    if n is not None and (int(n) != n or n < 1):
        raise ValueError(f"threads: expected a positive integer, got {n!r}")
    _threads = None if n is None else int(n)


def jit() -> ModuleType:
    """The compiled kernel module (imports numba on first use)."""
    global _jit_module
    if _jit_module is None:
        _jit_module = importlib.import_module("probavoid._jit")
    return _jit_module
