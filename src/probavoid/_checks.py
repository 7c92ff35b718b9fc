"""Input guards shared by the public functions: shapes and finiteness, named in the error."""

from __future__ import annotations

import math
import os
import warnings
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray


def as_float_array(value: ArrayLike, name: str) -> NDArray[np.float64]:
    """``value`` as a float array; anything that is not numbers (``None``, text, ragged
    lists, complex) is a ``ValueError`` naming ``name``."""
    if isinstance(value, np.ndarray) and value.dtype.kind in "fiub":
        return np.asarray(value, dtype=np.float64)  # real numbers already: nothing to catch
    if value is None:
        raise ValueError(f"{name}: expected an array of numbers, got None")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error", np.exceptions.ComplexWarning)
            return np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError, np.exceptions.ComplexWarning) as exc:
        raise ValueError(f"{name}: expected an array of numbers ({exc})") from None


def as_points(value: ArrayLike, name: str) -> NDArray[np.float64]:
    """``value`` as a float array whose last axis has length 2, all finite."""
    arr = as_float_array(value, name)
    if arr.ndim < 1 or arr.shape[-1] != 2:
        raise ValueError(f"{name}: expected shape (..., 2), got {arr.shape}")
    if not np.isfinite(arr).all():
        raise ValueError(f"{name}: contains NaN or infinite values")
    return arr


def as_history(value: ArrayLike, name: str = "history") -> NDArray[np.float64]:
    """A position history ``(..., T, 2)`` with ``T >= 1``, all finite."""
    arr = as_points(value, name)
    if arr.ndim < 2 or arr.shape[-2] < 1:
        raise ValueError(f"{name}: expected shape (..., T, 2) with T >= 1, got {arr.shape}")
    return arr


def as_cov(value: ArrayLike, name: str = "cov") -> NDArray[np.float64]:
    """A covariance ``(..., 2, 2)``: finite, symmetric, positive semi-definite."""
    arr = as_float_array(value, name)
    if arr.ndim < 2 or arr.shape[-2:] != (2, 2):
        raise ValueError(f"{name}: expected shape (..., 2, 2), got {arr.shape}")
    if not np.isfinite(arr).all():
        raise ValueError(f"{name}: contains NaN or infinite values")
    a, b, b2, c = arr[..., 0, 0], arr[..., 0, 1], arr[..., 1, 0], arr[..., 1, 1]
    scale = np.maximum(np.abs(a) + np.abs(c), 1e-300)
    if np.any(np.abs(b - b2) > 1e-9 * scale):
        raise ValueError(f"{name}: must be symmetric")
    tol = 1e-12 * scale
    if np.any(a < -tol) or np.any(c < -tol) or np.any(a * c - b * b < -1e-9 * scale**2):
        raise ValueError(f"{name}: must be positive semi-definite")
    return arr


def positive(value: float, name: str, *, allow_zero: bool = False) -> float:
    """A finite float that is > 0 (or >= 0)."""
    bound = ">= 0" if allow_zero else "> 0"
    v = _real(value, name, f"finite and {bound}")
    if not np.isfinite(v) or v < 0 or (v == 0 and not allow_zero):
        raise ValueError(f"{name}: must be finite and {bound}, got {_short(value)}")
    return v


def _short(value: object) -> str:
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


def _real(value: object, name: str, what: str) -> float:
    if isinstance(value, bool | str | bytes) or value is None:
        raise ValueError(f"{name}: must be a number, {what}, got {_short(value)}")
    try:
        return float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError, OverflowError):
        raise ValueError(f"{name}: must be a number, {what}, got {_short(value)}") from None


def positive_int(value: object, name: str, *, allow_zero: bool = False) -> int:
    """An integer (``int`` or an integral float) that is >= 1 (or >= 0)."""
    bound = 0 if allow_zero else 1
    v = _real(value, name, f"an integer >= {bound}")
    if not np.isfinite(v) or v != int(v) or v < bound:
        raise ValueError(f"{name}: must be an integer >= {bound}, got {_short(value)}")
    return int(v)


def flag(value: object, name: str) -> bool:
    """A boolean switch: ``True``/``False`` (or the integers 1/0). Anything else, notably the
    string ``"False"`` (which ``bool()`` would read as true), is an error naming ``name``."""
    if isinstance(value, bool | np.bool_):
        return bool(value)
    if isinstance(value, int | np.integer) and value in (0, 1):
        return bool(value)
    raise ValueError(f"{name}: must be true or false, got {_short(value)}")


def parse_scalar(raw: str) -> int | float | bool | str:
    """A command-line value: ``true``/``false`` (any case) are booleans, then an int, then
    a float, else the string itself (``"gradient"``)."""
    text = raw.strip()
    if text.lower() in ("true", "false"):
        return text.lower() == "true"
    try:
        return int(text)
    except ValueError:
        pass
    try:
        return float(text)
    except ValueError:
        return text


def positive_list(
    value: object, name: str, *, allow_empty: bool = False
) -> tuple[float, ...]:
    """Positive finite numbers from a number, a sequence or a string ``"1,3"``; with
    ``allow_empty``, ``None``, ``""`` or an empty sequence give ``()`` (off)."""
    if value is None:
        value = ()
    if isinstance(value, str):
        try:
            values = tuple(float(v) for v in value.replace(";", ",").split(",") if v.strip())
        except ValueError as exc:
            raise ValueError(f"{name}: expected numbers, got {value!r}") from exc
    elif isinstance(value, tuple | list):
        values = tuple(float(v) for v in value)
    else:
        values = (_real(value, name, "a number"),)
    if not values and allow_empty:
        return ()
    if not values or any(not (v > 0) or not math.isfinite(v) for v in values):
        raise ValueError(f"{name}: each must be finite and > 0, got {value!r}")
    return values


def read_user_file(
    path: str | os.PathLike[str],
    what: str,
    max_bytes: int,
    error: type[ValueError],
    encoding: str = "utf-8",
) -> str:
    """The text of a file a user named (``what``: "scenario file", "model file"), or
    ``error`` as one line ``"<path>: <problem>"``: missing, a directory, unreadable, larger
    than ``max_bytes``, or not text in ``encoding``."""
    label = str(path)
    p = Path(path)
    try:
        if p.is_dir():
            raise error(f"{label}: is a directory, expected a {what}")
        size = p.stat().st_size
        if size > max_bytes:
            raise error(f"{label}: {size} bytes, more than {max_bytes} allowed for a {what}")
        raw = p.read_bytes()
    except FileNotFoundError:
        raise error(f"{label}: {what} not found") from None
    except OSError as exc:
        raise error(f"{label}: cannot be read ({exc.strerror or exc})") from None
    try:
        return raw.decode(encoding)
    except UnicodeDecodeError as exc:
        raise error(f"{label}: not UTF-8 text ({exc.reason} at byte {exc.start})") from None


def unique_json_object(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    """``json.loads(..., object_pairs_hook=unique_json_object)``: a key given twice in one
    object is an error, not silently the last value."""
    out: dict[str, Any] = {}
    for key, value in pairs:
        if key in out:
            raise ValueError(f"key {key!r} is given twice")
        out[key] = value
    return out
