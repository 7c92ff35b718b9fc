"""Calibrated prediction regions: an uncertainty model whose k-sigma ellipse tells the truth.

The paper's region (eq 7–14, covariance scaled by ``h``) holds the true next position of a
real pedestrian 44–62 % of the time against a nominal 86.5 %, and 1–28 % at 4.8 s. Its
centre (eq 1, ``r_i + h (r_i - r_{i-1})``) is kept; its covariance at horizon ``h``
(``t = h dt`` seconds ahead) is replaced by a sum of physically distinct terms::

    Σ(h) = floor^2 I                                   annotation / measurement floor
         + noise_gain h^noise_power S_acc              velocity-estimate noise
         + speed_gain^2 s^speed_power t^speed_time_power (u u^T + cross_ratio n n^T)
                                                       manoeuvres, growing with speed
         + growth^2 t^growth_power I                   starting, stopping, turning
         + accel_gain^2 |a|^2 t^accel_power I          an acceleration already under way

- ``S_acc`` (m^2): the second moment of the observed second differences
  ``r_k - 2 r_{k-1} + r_{k-2}`` — exactly the one-step error of eq (1) on the past, so it
  measures how well eq (1) has been doing for *this* obstacle (noisy annotations, jerky
  motion); ``h^noise_power`` carries it forward (a velocity error grows like ``h``, its
  variance like ``h^2``).
- ``s`` (m/s): the speed of eq (1)'s velocity; ``u`` its direction, ``n`` the normal.
- ``a`` (m/s^2): the change of velocity across the observed movements.
- the statistics use the last ``obs_window`` movements (fewer if the history is shorter;
  with one position everything but the floor and ``growth`` is zero: a static obstacle).

Units are metres and seconds, so the same model serves any observation interval ``dt``.

Per-track adaptation. ``Σ(h)`` above is the global model ``Σ_0(h)``; the region uses
``c λ_h Σ_0(h)``, where ``λ_h`` is the track's own scale, estimated from its past residuals
of eq (1) — observed positions only, so it is available at prediction time::

    λ_h = (ν + Σ_j e_j^T Σ_0(h_j)^-1 e_j) / (ν + 2 n_h)

over its past ``h_j``-step residuals ``e_j`` (``h_j <= min(h, R)``, one-step always) within
the last ``obs_window + 1`` positions: the posterior mean of an inverse-gamma scale with
``ν`` pseudo-observations of the global model (a Student-t / empirical-Bayes shrinkage of
the global model toward the track's residual scale). A track whose recent motion is
erratic gets a wider region, a smooth or interpolated one a narrower one; a static person
(all residuals zero) keeps the calibrated floor ``c ν/(ν + 2n) Σ_0`` (floor and growth
terms: starting to walk). ``R = 0`` switches the adaptation off (``λ = 1``).

The defaults of :class:`CalibratedModel` are the values fitted by ``probavoid fit`` on the
three development scenes (``shared/data/ethucy``: ETH, Hotel, Zara 1) and on nothing else,
from :data:`FIT_START` (``R = 1``; ``S_acc`` and acceleration terms off — their
information enters through ``λ``; isotropic speed term), over the seven parameters of
:data:`FIT_PARAMETERS`. The fit maximises calibration — it minimises, over scenes weighted
equally and horizons 1..12, the squared difference between the coverage of the k-sigma
region (a smoothed indicator) and the nominal ``1 - exp(-k^2/2)``, plus a small
negative-log-likelihood term that picks the sharpest of equally calibrated models — with a
Nelder–Mead search over the logarithms of the gains. Re-run it with ``probavoid fit
--out FILE``: it writes the fitted model as a model file (versioned JSON,
:func:`model_file_data`), which ``probavoid predict | run | bench --model-file FILE``,
the ``model`` parameter of the ``predictive`` planner and every function here that takes a
model load instead of the defaults (:func:`as_calibrated_model`). ``probavoid fit --loso``
prints the leave-one-scene-out table (fit on two
scenes, score the third), the estimate of the coverage on an unseen scene. ``R`` was
chosen by that table: ``R = 1`` generalised best (``R = 4, 6`` fit as well in-sample but
held out Hotel at 0.95–0.99 from h = 4 on).

Online scene adaptation. Scenes differ systematically in how predictable their people
are, so a model fitted on some scenes misses on another (held out, the offline model above
covered 0.78–0.81 on ETH and up to 0.94 on Hotel). Without refitting, :func:`evaluate_model`
rescales it per recording and horizon, online, the way a running robot could: the region
of a prediction made at time ``t`` is the k-sigma ellipse of ``s_h(t) Σ(h)``, with ``Σ(h)``
the offline covariance above (per-track ``λ`` and ``c`` included) and::

    s_h(t) = q_h(t) exp(θ_h(t))

computed only from the predictions of the same recording (all tracks) that are *complete*
at ``t``: made at ``t_j`` and with their whole window observed, ``t_j + pred_len dt <= t``
(so they are the same population the coverage is measured on, and no position after ``t``
is used; a window is counted as a prediction when it is made, whatever happens later).
With ``m_j^2 = e_j^T Σ(h)^-1 e_j`` their offline Mahalanobis squares at horizon ``h``:

- ``q_h(t)``, the scene quantile: the scale at which a weighted share ``1 - exp(-k^2/2)``
  of them falls inside, i.e. the solution of::

      [w_0 F_0(q) + Σ_j w_j 1{m_j^2 <= k^2 q}] / (w_0 + Σ_j w_j) = 1 - exp(-k^2/2)

  (a conformal quantile). ``w_0`` weighs pseudo-predictions of the fitted model with
  ``χ²₂`` scores, ``F_0(q) = 1 - exp(-k^2 q/2)`` (``q = 1`` is what the fitted model
  claims), ``n_0`` of them at the start; all weights, ``w_0`` included, decay with time as
  ``exp(-Δt/τ)`` (the scene's predictability drifts: a crowd arrives, people stop) except
  that forgetting never takes the total below ``n_0``: a sparse scene's quantile rests on
  its last ``~n_0`` predictions however old, never on a handful. Before the first
  prediction completes ``q = 1``: the cold start is the offline model. Solved on a log
  grid of scales 0.77 % apart, 0.01–100.
- ``θ_h(t)``, coverage feedback (adaptive conformal inference, Gibbs & Candès 2021): each
  completed prediction moves it by ``γ (1{m_j^2 > k^2 s_h(t_j)} - exp(-k^2/2))`` — up if
  its region (the one it was given) missed, down if it held — with ``γ = g / (1 + g N)``
  and ``N`` the predictions in flight (made, not yet complete). Summed over a recording
  with a constant step this telescopes: the coverage at ``h`` is
  ``nominal - θ_h(end) / (γ n_h)``, so a persistent miss of ``q`` is corrected; the step
  shrinks with ``N`` so that the delayed loop (``N`` outcomes still on the way) stays
  stable in dense crowds.

Parameters (``CalibratedModel.scene_prior``, ``scene_memory``, ``scene_gain``):
``n_0 = 60``, ``τ = 20 s``, ``g = 0.05``. ``τ`` and ``g`` were chosen by leave-one-scene-out
on the development scenes (held out, ETH, Hotel and Zara 1 within 1.2 pp of nominal at
h = 1, 4, 8, 12, from 0.78–0.94 offline; ``τ = 15``–``20 s`` did best, ``30 s`` left up to
2.3 pp; ``g`` from 0.03 to 0.1 barely mattered). ``n_0`` barely matters there either (1.1–1.3
pp for 20 to 80), but it sets how many predictions a *sparse* scene's quantile rests on: at
``n_0 = 20`` the 364-window ETH played backwards fell 4.0 pp under nominal, at 60 it is
within 1.6 pp, and over the three scenes and eight altered copies of
``studies/variants.py`` the worst deviation goes from 4.0 to 2.1 pp (``studies/scene_memory.py
--prior``). Dense scenes keep well over ``n_0`` within ``τ`` and are unaffected.
``scene_prior=None`` (``probavoid predict --no-adapt``) is the offline model; ``probavoid
fit`` fits the offline part only.
The price of a short memory is a scale that moves with the scene: on the development
scenes the standard deviation of ``log s_h`` over a recording is about 0.3–0.4 at h = 1 and
0.9–1.1 at h = 12 (a factor of 2.5–3 in variance). A recording at a time: nothing is
carried from one file to the next.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import math
import os
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from probavoid._checks import as_history, positive, read_user_file, unique_json_object
from probavoid.data.ethucy import DataError, Recording, load_ethucy
from probavoid.evaluate import (
    coverage_interval,
    evaluate_prediction,
    nominal_coverage,
    prediction_windows_at,
    window_tracks,
)
from probavoid.prediction import last_velocity, predict_mean
from probavoid.region import PredictionRegion

__all__ = [
    "CalibratedModel",
    "FitResult",
    "MODEL_FORMAT",
    "MODEL_VERSION",
    "ModelFile",
    "ModelFileError",
    "ModelLike",
    "PredictionModel",
    "as_calibrated_model",
    "calibrated_covariance",
    "calibrated_model_planners",
    "calibrated_region",
    "evaluate_model",
    "fit_calibration",
    "gaussian_nll",
    "loso_calibration",
    "LosoResult",
    "model_file_data",
    "nelder_mead",
    "online_scene_scales",
    "parse_model_file",
    "read_model_file",
    "scene_scales",
    "SceneScale",
]

FloatArray = NDArray[np.float64]
PredictionModel = Literal["paper", "calibrated"]
MODELS: tuple[PredictionModel, ...] = ("paper", "calibrated")


_INTEGER_FIELDS = {"obs_window", "residual_horizons"}

#: Defaults of the online scene adaptation, ``n_0``, ``τ`` (s) and ``g`` (module docstring):
#: chosen by leave-one-scene-out on the development scenes.
SCENE_PRIOR, SCENE_MEMORY, SCENE_GAIN = 60.0, 20.0, 0.05
_NONZERO_FIELDS = {"prior_strength", "scale", "scene_prior", "scene_memory"}


@dataclass(frozen=True)
class CalibratedModel:
    """The parameters of the calibrated covariance (module docstring for the formula).

    Defaults: fitted by ``probavoid fit`` on the three development scenes (k = 2,
    8 observed / 12 predicted positions, every full window). A fitted model is a file:
    :meth:`save` (``probavoid fit --out FILE``) and :meth:`load`.

    Attributes
    ----------
    floor : metres; the standard deviation of the isotropic floor.
    noise_gain, noise_power : multiplier and horizon exponent of ``S_acc``.
    speed_gain : m^(1 - speed_power/2) s^(speed_power/2 - speed_time_power/2); with
        ``speed_power = 2`` a fraction of the distance covered.
    speed_power, speed_time_power : exponents of the speed (m/s) and the time (s).
    cross_ratio : cross-track / along-track variance of the speed term.
    growth, growth_power : isotropic growth, m / s^(growth_power/2), and its exponent.
    accel_gain, accel_power : observed-acceleration term, s^(2 - accel_power/2), exponent.
    obs_window : movements the statistics use (7 = all of 8 observed positions).
    residual_horizons : ``R``, the longest of the track's own past ``h'``-step residuals
        that rescale its covariance (0: no per-track adaptation, ``λ = 1``).
    prior_strength : ``ν``, pseudo-observations of the global model in the per-track
        scale ``λ`` (shrinkage; large: trust the global model).
    scale : ``c``, a global multiplier of the whole covariance.
    scene_prior : ``n_0``, pseudo-predictions of the fitted model (χ²₂ scores) the online
        scene scale starts from (they fade like real ones), and the least weight the
        scene quantile keeps when forgetting. ``None``: no scene adaptation, the offline
        model (``probavoid predict --no-adapt``).
    scene_memory : ``τ``, seconds; weights in the scene quantile decay as
        ``exp(-age / τ)`` (down to a total of ``n_0``).
    scene_gain : ``g``, step of the coverage feedback (adaptive conformal inference) on
        the scene scale's logarithm; 0: the quantile alone.

    The three ``scene_*`` fields act only in :func:`evaluate_model` (and
    :class:`SceneScale`): the scale is a property of a recording, not of one history, so
    :func:`calibrated_covariance` is the offline model. They were chosen by
    leave-one-scene-out on the development scenes; the fit does not change them.
    """

    floor: float = 0.00654186
    noise_gain: float = 0.0
    noise_power: float = 1.57
    speed_gain: float = 0.0597186
    speed_power: float = 2.0
    speed_time_power: float = 3.44086
    cross_ratio: float = 1.0
    growth: float = 0.0381006
    growth_power: float = 1.27679
    accel_gain: float = 0.0
    accel_power: float = 1.58
    obs_window: int = 7
    residual_horizons: int = 1
    prior_strength: float = 5.38842
    scale: float = 1.80828
    scene_prior: float | None = SCENE_PRIOR
    scene_memory: float = SCENE_MEMORY
    scene_gain: float = SCENE_GAIN

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            if f.name in _INTEGER_FIELDS or (f.name == "scene_prior" and self.scene_prior is None):
                continue
            positive(getattr(self, f.name), f.name, allow_zero=f.name not in _NONZERO_FIELDS)
        if int(self.obs_window) != self.obs_window or self.obs_window < 1:
            raise ValueError(f"obs_window: must be a positive integer, got {self.obs_window!r}")
        r = self.residual_horizons
        if isinstance(r, bool) or int(r) != r or r < 0:
            raise ValueError(f"residual_horizons: must be an integer >= 0, got {r!r}")

    def to_dict(self) -> dict[str, float | None]:
        return dataclasses.asdict(self)

    def to_json(self, k: float = 2.0, fitted_on: Sequence[str] = ()) -> str:
        """The model as the text of a model file (:func:`model_file_data`)."""
        return json.dumps(model_file_data(self, k, fitted_on), indent=2, allow_nan=False) + "\n"

    def save(
        self, path: str | os.PathLike[str], k: float = 2.0, fitted_on: Sequence[str] = ()
    ) -> Path:
        """Write the model file ``path`` (:func:`model_file_data`; ``k`` and ``fitted_on``
        record what it was fitted for and on). Atomic: the text goes to a temporary file
        beside ``path``, renamed into place; an error leaves ``path`` as it was.
        ``CalibratedModel.load(path) == self``, bit for bit."""
        return _write_atomic(Path(path), self.to_json(k, fitted_on))

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> CalibratedModel:
        """Read a model file (:meth:`save`, ``probavoid fit --out``). A missing, malformed or
        incompatible file is a :class:`ModelFileError`: one line naming the file and field."""
        return read_model_file(path).model

    @classmethod
    def from_json(cls, text: str, source: str = "model") -> CalibratedModel:
        """The model in the text of a model file; errors as :meth:`load`, named ``source``."""
        return parse_model_file(text, source).model

    @property
    def adapts(self) -> bool:
        """Whether :func:`evaluate_model` adapts the scale online to the recording."""
        return self.scene_prior is not None

    def offline(self) -> CalibratedModel:
        """The same model without the online scene adaptation."""
        return dataclasses.replace(self, scene_prior=None)

    def base(self) -> CalibratedModel:
        """The same model without the per-track adaptation and global scale (``Σ_0``)."""
        return _base_of(self)


@functools.lru_cache(maxsize=32)
def _base_of(m: CalibratedModel) -> CalibratedModel:
    """:meth:`CalibratedModel.base`, built once per model (the planners ask at every step)."""
    return dataclasses.replace(m, residual_horizons=0, prior_strength=1.0, scale=1.0)


# --- model files ---------------------------------------------------------------------------

#: The ``format`` and ``version`` of a model file (:func:`model_file_data`).
MODEL_FORMAT = "probavoid.calibrated-model"
MODEL_VERSION = 1
#: Model files larger than this are refused before parsing.
MAX_MODEL_FILE_BYTES = 2**20
#: Upper bound of the integer parameters in a file (``R`` loops over its horizons).
_MAX_INTEGER = 1000


#: What the functions taking a calibrated model accept (:func:`as_calibrated_model`).
ModelLike = CalibratedModel | str | os.PathLike[str] | None


class ModelFileError(ValueError):
    """A model file cannot be used; the message is one line: the file, the field, the problem."""


@dataclass(frozen=True)
class ModelFile:
    """A model file's content: the model, and what it was fitted for and on."""

    model: CalibratedModel
    #: the Mahalanobis radius the model was calibrated for
    k: float
    #: the recordings it was fitted on (as ``probavoid fit`` was given them)
    fitted_on: tuple[str, ...]
    #: where it was read from (the name in error messages)
    source: str


def model_file_data(
    model: CalibratedModel, k: float = 2.0, fitted_on: Sequence[str] = ()
) -> dict[str, Any]:
    """The JSON object of a model file, version 1::

        {"format": "probavoid.calibrated-model", "version": 1,
         "k": 2.0, "fitted_on": ["biwi_eth.txt", ...],
         "params": {"floor": 0.00654186, ..., "scene_prior": 60.0, ...}}

    ``params`` holds every field of :class:`CalibratedModel`, all required (``scene_prior``
    ``null``: no online scene adaptation); ``k`` is the radius the model was calibrated for,
    ``fitted_on`` the recordings of the fit. No other key is allowed. Floats are written
    with ``repr`` precision, so reading the file gives the same model bit for bit.
    """
    kk = positive(k, "k")
    if isinstance(fitted_on, str) or not all(isinstance(f, str) for f in fitted_on):
        raise ValueError(f"fitted_on: expected a list of file names, got {fitted_on!r}")
    params: dict[str, Any] = {}
    for f in dataclasses.fields(model):
        v = getattr(model, f.name)
        params[f.name] = int(v) if f.name in _INTEGER_FIELDS else (None if v is None else float(v))
    return {
        "format": MODEL_FORMAT,
        "version": MODEL_VERSION,
        "k": kk,
        "fitted_on": list(fitted_on),
        "params": params,
    }


def read_model_file(path: str | os.PathLike[str]) -> ModelFile:
    """Read and validate a model file (:func:`model_file_data`).

    Raises
    ------
    ModelFileError
        One line ``"<file>: <field>: <problem>"``: a missing or unreadable file, invalid
        JSON, a wrong ``format`` or ``version``, an unknown or missing key, a value of the
        wrong type, NaN or infinite, or outside its domain.
    """
    text = read_user_file(path, "model file", MAX_MODEL_FILE_BYTES, ModelFileError)
    return parse_model_file(text, str(path))


def parse_model_file(text: str, source: str = "model") -> ModelFile:
    """Validate the text of a model file; errors as :func:`read_model_file`, named ``source``."""
    try:
        data = json.loads(text, object_pairs_hook=unique_json_object)
    except json.JSONDecodeError as exc:
        raise ModelFileError(
            _one_line(f"{source}: invalid JSON at line {exc.lineno}, column {exc.colno}: {exc.msg}")
        ) from None
    except RecursionError:
        raise ModelFileError(f"{source}: nested too deeply") from None
    except ValueError as exc:  # a key given twice, an integer too long to convert
        raise ModelFileError(_one_line(f"{source}: {exc}")) from None
    try:
        return _parse_model_data(data, source)
    except ModelFileError as exc:
        raise ModelFileError(_one_line(f"{source}: {exc}")) from None


def as_calibrated_model(
    value: CalibratedModel | str | os.PathLike[str] | None, name: str = "model"
) -> CalibratedModel:
    """A calibrated model from what a caller may give for one: ``None`` (the shipped
    defaults, :class:`CalibratedModel`), a :class:`CalibratedModel`, or the path of a
    model file (:meth:`CalibratedModel.load`; its errors name the file and the field)."""
    if isinstance(value, CalibratedModel):
        return value
    if value is None:
        return CalibratedModel()
    if isinstance(value, str | os.PathLike):
        if isinstance(value, str) and not value.strip():
            raise ValueError(f"{name}: expected the path of a model file, got {value!r}")
        return CalibratedModel.load(value)
    raise ValueError(
        f"{name}: expected a CalibratedModel or the path of a model file, got {_short(value)}"
    )


def calibrated_model_planners(names: Iterable[str]) -> list[str]:
    """The planners among ``names`` whose ``model`` parameter is a calibrated model (those
    that ``--model-file`` is given to; today ``predictive``). An unknown name is a
    ``ValueError`` naming it."""
    from probavoid.planners import available_planners, make_planner, planner_parameters

    known = available_planners()
    out = []
    for name in names:
        if name not in known:
            raise ValueError(f"planner: unknown name {name!r} (known: {', '.join(known)})")
        if "model" not in planner_parameters(name):
            continue
        try:
            planner = make_planner(name)
        except ValueError:  # needs parameters to be built: not one with a default model
            continue
        if isinstance(getattr(planner, "model", None), CalibratedModel):
            out.append(name)
    return out


def _parse_model_data(data: Any, source: str) -> ModelFile:
    if not isinstance(data, dict):
        raise ModelFileError(f"expected a JSON object at the top level, got {type(data).__name__}")
    if "format" not in data:
        raise ModelFileError(f"format: required key missing (expected {MODEL_FORMAT!r})")
    if data["format"] != MODEL_FORMAT:
        raise ModelFileError(f"format: expected {MODEL_FORMAT!r}, got {_short(data['format'])}")
    if "version" not in data:
        raise ModelFileError("version: required key missing")
    version = data["version"]
    if isinstance(version, bool) or not isinstance(version, int):
        raise ModelFileError(f"version: expected an integer, got {_short(version)}")
    if version != MODEL_VERSION:
        raise ModelFileError(
            f"version: unsupported version {version} (this probavoid reads version {MODEL_VERSION})"
        )
    from pydantic import ValidationError

    try:
        parsed = _file_schema().model_validate(data)
    except ValidationError as exc:
        errors = exc.errors(include_url=False)
        more = f" (and {len(errors) - 1} more problem(s))" if len(errors) > 1 else ""
        raise ModelFileError(_message(errors[0]) + more) from None
    try:
        model = CalibratedModel(**parsed.params.model_dump())
    except ValueError as exc:  # the schema's bounds should make this unreachable
        raise ModelFileError(f"params.{exc}") from None
    return ModelFile(model, float(parsed.k), tuple(parsed.fitted_on), source)


@functools.cache
def _file_schema() -> Any:
    """The pydantic model of a model file (built on first use: pydantic is not imported
    with this module)."""
    from pydantic import BaseModel, ConfigDict, Field, create_model

    config = ConfigDict(strict=True, extra="forbid", allow_inf_nan=False, frozen=True)
    fields: dict[str, Any] = {}
    for f in dataclasses.fields(CalibratedModel):
        if f.name in _INTEGER_FIELDS:
            low = 1 if f.name == "obs_window" else 0
            fields[f.name] = (Annotated[int, Field(ge=low, le=_MAX_INTEGER)], ...)
        elif f.name == "scene_prior":
            fields[f.name] = (Annotated[float, Field(gt=0)] | None, ...)
        elif f.name in _NONZERO_FIELDS:
            fields[f.name] = (Annotated[float, Field(gt=0)], ...)
        else:
            fields[f.name] = (Annotated[float, Field(ge=0)], ...)
    params = create_model("CalibratedModelParams", __config__=config, **fields)

    class ModelFileSchema(BaseModel):
        model_config = config

        format: str
        version: int
        k: Annotated[float, Field(gt=0)]
        fitted_on: list[str]
        params: params  # type: ignore[valid-type]

    return ModelFileSchema


_MESSAGES = {
    "missing": "required key missing",
    "float_type": "expected a number",
    "int_type": "expected an integer",
    "string_type": "expected a string",
    "list_type": "expected a list",
    "model_type": "expected a JSON object",
    "dict_type": "expected a JSON object",
    "finite_number": "must be finite",
}
_BOUNDS = {"greater_than": ">", "greater_than_equal": ">=", "less_than": "<",
           "less_than_equal": "<="}  # fmt: skip


def _message(error: Any) -> str:
    """One pydantic error as ``"<field path>: <problem>[, got <value>]"``."""
    where = ""
    for part in error.get("loc", ()):
        if isinstance(part, int):
            where += f"[{part}]"
        elif part not in ("float", "none"):  # the branches of ``float | None``
            where += f".{part}" if where else str(part)
    kind = error.get("type", "")
    given = f", got {_short(error['input'])}" if "input" in error else ""
    if kind == "extra_forbidden":
        loc = tuple(error.get("loc", ()))
        fields = _file_schema().model_fields
        allowed = list(fields) if len(loc) == 1 else list(fields["params"].annotation.model_fields)
        return f"{where}: unknown key (allowed: {', '.join(allowed)})"
    if kind == "missing":
        return f"{where}: {_MESSAGES[kind]}"
    if kind in _BOUNDS:
        bound = next(iter((error.get("ctx") or {}).values()), "?")
        if isinstance(bound, float) and bound.is_integer():
            bound = int(bound)
        return f"{where or 'model'}: must be {_BOUNDS[kind]} {bound}{given}"
    if kind in _MESSAGES:
        return f"{where or 'model'}: {_MESSAGES[kind]}{given}"
    msg = str(error.get("msg", "invalid value"))
    return f"{where or 'model'}: {msg[:1].lower() + msg[1:]}{given}"


def _one_line(text: str) -> str:
    return " ".join(text.split())


def _short(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


def _write_atomic(path: Path, text: str) -> Path:
    """``text`` to ``path`` through a temporary file beside it and a rename: ``path`` is
    either as it was or complete."""
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        with open(tmp, "w", encoding="utf-8") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            tmp.unlink()
        except OSError:
            pass
        raise
    return path


def _features(
    history: FloatArray, obs_window: int, dt: float
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Velocity per step ``(..., 2)``, ``S_acc`` ``(..., 2, 2)`` and acceleration ``(..., 2)``."""
    batch = history.shape[:-2]
    vel = last_velocity(history)
    recent = history[..., -(obs_window + 1) :, :]
    moves = np.diff(recent, axis=-2)
    n = moves.shape[-2]
    if n >= 2:
        acc = np.diff(moves, axis=-2)
        s_acc = np.einsum("...ki,...kj->...ij", acc, acc) / acc.shape[-2]
        accel = (moves[..., -1, :] - moves[..., 0, :]) / (dt * dt * (n - 1))
    else:
        s_acc = np.zeros(batch + (2, 2))
        accel = np.zeros(batch + (2,))
    return vel, s_acc, accel


def _covariance_from_features(
    vel: FloatArray,
    s_acc: FloatArray,
    accel: FloatArray,
    horizons: FloatArray,
    dt: float,
    m: CalibratedModel,
) -> FloatArray:
    """``(..., H, 2, 2)`` from features ``(..., 2)``, ``(..., 2, 2)``, ``(..., 2)``."""
    h = horizons
    t = h * dt
    eye = np.eye(2)
    step = np.hypot(vel[..., 0], vel[..., 1])
    speed = step / dt
    safe = np.where(step > 0, step, 1.0)
    u = np.where((step > 0)[..., None], vel / safe[..., None], np.array([1.0, 0.0]))
    uu = u[..., :, None] * u[..., None, :]
    aniso = uu + m.cross_ratio * (eye - uu)
    speed_term = (m.speed_gain**2) * np.where(speed > 0, speed, 0.0) ** m.speed_power
    a2 = accel[..., 0] ** 2 + accel[..., 1] ** 2
    sig = (
        (m.floor**2 + m.growth**2 * t**m.growth_power)[:, None, None] * eye
        + (m.noise_gain * h**m.noise_power)[:, None, None] * s_acc[..., None, :, :]
        + speed_term[..., None, None, None]
        * (t**m.speed_time_power)[:, None, None]
        * aniso[..., None, :, :]
        + (m.accel_gain**2 * a2)[..., None, None, None] * (t**m.accel_power)[:, None, None] * eye
    )
    return np.asarray(sig, dtype=np.float64)


Features = tuple[FloatArray, FloatArray, FloatArray]


@dataclass(frozen=True)
class _TrackFeatures:
    """Everything the covariance needs from a batch of histories (parameter-free)."""

    now: Features
    #: one entry per past residual: (h', features at the prediction time, residual (..., 2))
    past: list[tuple[int, Features, FloatArray]]


def _track_features(history: FloatArray, m: CalibratedModel, dt: float) -> _TrackFeatures:
    """Features now and, for the adaptation, every past ``h'``-step residual of eq (1),
    ``r_k - r_{k-h'} - h' (r_{k-h'} - r_{k-h'-1})``, ``h' = 1..R``, within the last
    ``obs_window + 1`` positions, with the features of the history ending at ``r_{k-h'}``."""
    now = _features(history, m.obs_window, dt)
    recent = history[..., -(m.obs_window + 1) :, :]
    n = recent.shape[-2]
    past = []
    for hp in range(1, m.residual_horizons + 1):
        for k in range(hp + 1, n):  # 0-based index of the position being predicted
            prefix = recent[..., : k - hp + 1, :]
            res = recent[..., k, :] - predict_mean(prefix, hp)
            past.append((hp, _features(prefix, m.obs_window, dt), res))
    return _TrackFeatures(now, past)


def _adaptive_covariance(
    tf: _TrackFeatures, horizons: FloatArray, dt: float, m: CalibratedModel
) -> FloatArray:
    """``c λ_h Σ_0(h)``, ``(..., H, 2, 2)``: the global covariance ``Σ_0`` (the formula of the
    module docstring) times the track's own scale ``λ_h`` and the global ``c``.

    ``λ_h = (ν + Σ_j m_j^2) / (ν + 2 n_h)``: the empirical-Bayes (inverse-gamma posterior
    mean) estimate of how much larger the track's errors are than ``Σ_0`` says, from its
    past ``h'``-step residuals ``e_j`` with ``h' <= h`` (all ``h' <= R`` beyond ``R``; the
    one-step residuals always), ``m_j^2 = e_j^T Σ_0(h')^-1 e_j`` (two degrees of freedom
    each), shrunk toward 1 with ``ν`` pseudo-observations. No residual: ``λ = 1``.
    """
    base = m.base()
    vel, s_acc, accel = tf.now
    cov = _covariance_from_features(vel, s_acc, accel, horizons, dt, base)
    if m.residual_horizons > 0 and tf.past:
        nu = m.prior_strength
        num = np.full(cov.shape[:-2], nu)
        den = np.full(cov.shape[:-2], nu)
        for hp, (pv, ps, pa), res in tf.past:
            c0 = _covariance_from_features(pv, ps, pa, np.array([float(hp)]), dt, base)
            m2, _ = _mahalanobis_and_logdet(res, c0[..., 0, :, :])
            m2 = np.minimum(np.where(np.isfinite(m2), m2, _M2_CAP), _M2_CAP)
            use = (horizons >= hp) | (hp == 1)
            num = num + np.where(use, m2[..., None], 0.0)
            den = den + np.where(use, 2.0, 0.0)
        cov = cov * (num / den)[..., None, None]
    return np.asarray(m.scale * cov, dtype=np.float64)


#: A past residual counts at most this Mahalanobis square (finite where ``Σ_0`` is singular).
_M2_CAP = 1e4


def calibrated_covariance(
    history: ArrayLike,
    horizons: int | Sequence[int] | ArrayLike,
    dt: float,
    model: ModelLike = None,
) -> FloatArray:
    """The calibrated covariance of the predicted position ``h`` steps ahead.

    Parameters
    ----------
    history : (..., T, 2) positions, oldest first, ``dt`` seconds apart.
    horizons : a horizon ``h >= 1`` or a sequence of them, ``(H,)``.
    dt : observation interval, seconds.
    model : a :class:`CalibratedModel` or the path of a model file (default: the shipped,
        fitted :class:`CalibratedModel`).

    Returns
    -------
    ``(..., 2, 2)`` for a single horizon, ``(..., H, 2, 2)`` for a sequence.
    """
    m = as_calibrated_model(model)
    hist = as_history(history)
    dt = positive(dt, "dt")
    hs = np.atleast_1d(np.asarray(horizons, dtype=np.float64))
    if hs.ndim != 1 or np.any(hs < 1) or np.any(hs != np.round(hs)):
        raise ValueError(f"horizons: must be positive integers, got {horizons!r}")
    cov = _compiled_covariance(hist, hs, dt, m)
    return cov[..., 0, :, :] if np.ndim(horizons) == 0 else cov


def _horizon_terms(h: FloatArray, dt: float, m: CalibratedModel) -> FloatArray:
    """``(4, H)``: the terms of :func:`_covariance_from_features` that depend on the
    horizons ``h`` alone (its diagonal, noise, speed and acceleration factors)."""
    t = h * dt
    return np.stack([m.floor**2 + m.growth**2 * t**m.growth_power, m.noise_gain * h**m.noise_power,
                     t**m.speed_time_power, t**m.accel_power])  # fmt: skip


def _compiled_covariance(
    hist: FloatArray, hs: FloatArray, dt: float, m: CalibratedModel
) -> FloatArray:
    """``_adaptive_covariance(_track_features(hist, m, dt), hs, dt, m)``, ``(..., H, 2, 2)``,
    compiled (:mod:`probavoid._covariance_jit`: the same numbers, bit for bit)."""
    from probavoid._covariance_jit import adaptive_covariance
    from probavoid._vecmath import SVML

    base = m.base()
    batch = hist.shape[:-2]
    flat = np.ascontiguousarray(hist.reshape((-1,) + hist.shape[-2:]), dtype=np.float64)
    past = np.arange(1, m.residual_horizons + 1, dtype=np.float64)
    cov = adaptive_covariance(
        flat, np.ascontiguousarray(hs), float(dt), int(m.obs_window), int(m.residual_horizons),
        _horizon_terms(hs, dt, base), np.ascontiguousarray(_horizon_terms(past, dt, base)),
        float(base.speed_gain**2), float(base.speed_power), float(base.cross_ratio),
        float(base.accel_gain**2), float(m.prior_strength), float(m.scale), _M2_CAP, SVML,
    )  # fmt: skip
    return np.asarray(cov.reshape(batch + cov.shape[1:]))


def calibrated_region(
    history: ArrayLike,
    horizon: int = 1,
    dt: float = 0.4,
    k: float = 2.0,
    model: ModelLike = None,
) -> PredictionRegion:
    """The calibrated prediction region: eq (1)'s centre, the calibrated covariance."""
    if int(horizon) != horizon or horizon < 1:
        raise ValueError(f"horizon: must be a positive integer, got {horizon!r}")
    hist = as_history(history)
    cov = calibrated_covariance(hist, int(horizon), dt, model)
    return PredictionRegion(predict_mean(hist, int(horizon)), cov, k, last_velocity(hist))


# --- scoring -------------------------------------------------------------------------------


def _mahalanobis_and_logdet(err: FloatArray, cov: FloatArray) -> tuple[FloatArray, FloatArray]:
    """``err^T Σ^-1 err`` and ``log det Σ``; ``inf`` / ``-inf`` where ``Σ`` is singular."""
    a, b, c = cov[..., 0, 0], cov[..., 0, 1], cov[..., 1, 1]
    det = a * c - b * b
    regular = det > 1e-300
    safe = np.where(regular, det, 1.0)
    m2 = (c * err[..., 0] ** 2 - 2 * b * err[..., 0] * err[..., 1] + a * err[..., 1] ** 2) / safe
    m2 = np.where(regular, m2, np.inf)
    logdet = np.where(regular, np.log(safe), -np.inf)
    return m2, logdet


def gaussian_nll(err: ArrayLike, cov: ArrayLike) -> FloatArray:
    """Negative log-likelihood (nats) of errors ``(..., 2)`` under ``N(0, cov)``.

    ``inf`` where the covariance is singular (the paper's region for uniform motion).
    """
    e = np.asarray(err, dtype=np.float64)
    m2, logdet = _mahalanobis_and_logdet(e, np.asarray(cov, dtype=np.float64))
    with np.errstate(invalid="ignore"):
        out = 0.5 * m2 + 0.5 * logdet + math.log(2.0 * math.pi)
    return np.asarray(np.where(np.isfinite(m2), out, np.inf), dtype=np.float64)


# --- online scene adaptation ---------------------------------------------------------------

#: The scene quantile is solved on this log-uniform grid of scales (0.77 % steps, 1 exactly
#: on it); beyond it the quantile saturates (the feedback term still moves).
_SCENE_GRID = np.exp(np.linspace(-math.log(100.0), math.log(100.0), 1201))
#: Bound on the feedback term ``|log|`` (a guard, far beyond what a real scene needs).
_THETA_CAP = 5.0


class SceneScale:
    """The online scene scale ``s_h(t)`` of one recording (module docstring), as a state.

    Feed it, in time order, the predictions as they are made (:meth:`predict`: returns the
    scale to use now) and as their outcome is observed (:meth:`complete`: their offline
    Mahalanobis squares and the scales they were given). Nothing else enters: it is causal
    by construction. :func:`online_scene_scales` drives it over a whole recording.

    Parameters
    ----------
    horizons : ``H``, the number of horizons (each has its own scale).
    k : Mahalanobis radius of the region; the target coverage is ``1 - exp(-k^2/2)``.
    prior : ``n_0`` (``CalibratedModel.scene_prior``).
    memory : ``τ``, seconds (``CalibratedModel.scene_memory``).
    gain : ``g`` (``CalibratedModel.scene_gain``).
    """

    def __init__(
        self, horizons: int, k: float = 2.0, prior: float = SCENE_PRIOR,
        memory: float = SCENE_MEMORY, gain: float = SCENE_GAIN,
    ) -> None:  # fmt: skip
        self.k2 = positive(k, "k") ** 2
        self.nominal = nominal_coverage(k)
        self.memory = positive(memory, "memory")
        self.gain = positive(gain, "gain", allow_zero=True)
        n = len(_SCENE_GRID)
        #: weight of the completed predictions per grid bucket: ``[h, b]`` covered from
        #: ``_SCENE_GRID[b]`` on; ``b = n``: not even at the largest scale
        self._hist = np.zeros((int(horizons), n + 1))
        self._prior = self._floor = positive(prior, "prior")
        self._prior_cdf = 1.0 - np.exp(-self.k2 * _SCENE_GRID / 2.0)  # χ²₂: what Σ claims
        self._theta = np.zeros(int(horizons))
        self._time: float | None = None
        self._completed = 0
        self._in_flight = 0

    def _advance(self, t: float) -> None:
        if self._time is not None:
            if t < self._time:
                raise ValueError(f"t: must not decrease ({t} after {self._time})")
            # forget with age, but keep at least n_0 predictions' weight (prior included):
            # a sparse scene's quantile rests on its last predictions, however old
            total = self._prior + float(self._hist[0].sum())
            decay = max(math.exp(-(t - self._time) / self.memory), min(1.0, self._floor / total))
            self._hist *= decay
            self._prior *= decay
        self._time = float(t)

    def scale(self) -> FloatArray:
        """``s_h`` now, ``(H,)``: the scene quantile times the feedback term."""
        q = np.ones(self._theta.shape)
        if self._completed:
            cover = np.cumsum(self._hist, axis=1)[:, :-1]
            cdf = (self._prior * self._prior_cdf + cover) / (
                self._prior + cover[:, -1:] + self._hist[:, -1:]
            )
            above = cdf >= self.nominal
            g = np.where(above.any(axis=1), np.argmax(above, axis=1), len(_SCENE_GRID) - 1)
            g0 = np.maximum(g - 1, 0)
            rows = np.arange(g.size)
            f0, f1 = cdf[rows, g0], cdf[rows, g]
            frac = np.clip((self.nominal - f0) / np.where(f1 > f0, f1 - f0, 1.0), 0.0, 1.0)
            log_grid = np.log(_SCENE_GRID)
            q = np.exp(log_grid[g0] + frac * (log_grid[g] - log_grid[g0]))
        return np.asarray(q * np.exp(self._theta), dtype=np.float64)

    def predict(self, t: float, n: int = 1) -> FloatArray:
        """``n`` predictions are made at time ``t`` (seconds): the scale they get, ``(H,)``."""
        self._advance(t)
        self._in_flight += int(n)
        return self.scale()

    def complete(self, t: float, scores: ArrayLike, used: ArrayLike) -> None:
        """Predictions whose outcome is observed at time ``t``.

        scores : ``(B, H)`` their Mahalanobis squares ``e^T Σ(h)^-1 e`` under the offline
            model (``inf`` / NaN: never covered).
        used : ``(B, H)`` or ``(H,)`` the scales they were made with (:meth:`predict`).
        """
        self._advance(t)
        m2 = np.asarray(scores, dtype=np.float64).reshape(-1, self._theta.size)
        b = m2.shape[0]
        if b == 0:
            return
        m2 = np.where(np.isnan(m2), np.inf, m2)
        # adaptive conformal inference on log s; the step shrinks with the predictions in
        # flight so that the delayed feedback loop stays stable in dense scenes
        step = self.gain / (1.0 + self.gain * max(self._in_flight, b))
        miss = m2 > self.k2 * np.asarray(used, dtype=np.float64)
        self._theta = np.clip(
            self._theta + step * (miss.sum(axis=0) - (1.0 - self.nominal) * b),
            -_THETA_CAP, _THETA_CAP,
        )  # fmt: skip
        bucket = np.searchsorted(_SCENE_GRID, m2 / self.k2, side="left")  # (B, H)
        n = self._hist.shape[1]
        flat = (np.arange(m2.shape[1]) * n + bucket).ravel()
        self._hist += np.bincount(flat, minlength=self._hist.size).reshape(self._hist.shape)
        self._completed += b
        self._in_flight = max(self._in_flight - b, 0)


def online_scene_scales(
    scores: ArrayLike,
    made: ArrayLike,
    ready: ArrayLike,
    k: float = 2.0,
    prior: float = SCENE_PRIOR,
    memory: float = SCENE_MEMORY,
    gain: float = SCENE_GAIN,
) -> FloatArray:
    """The scene scale each prediction of a recording gets, made causally in time order.

    Parameters
    ----------
    scores : ``(N, H)`` offline Mahalanobis squares ``e^T Σ(h)^-1 e`` of all predictions.
    made : ``(N,)`` when each prediction is made (its last observation); seconds, or any
        unit ``memory`` is given in.
    ready : ``(N,)`` ``> made``: when its outcome is observed and may enter the scale of
        later predictions (at equal times, outcomes enter before the new predictions).
    k, prior, memory, gain : as :class:`SceneScale`.

    Returns
    -------
    ``(N, H)`` scales; the prediction's region is the k-sigma ellipse of ``s Σ(h)``. A
    prediction's scale depends only on the predictions with ``ready <= made``.
    """
    m2 = np.asarray(scores, dtype=np.float64)
    t_made = np.asarray(made, dtype=np.float64)
    t_ready = np.asarray(ready, dtype=np.float64)
    if m2.ndim != 2 or t_made.shape != (m2.shape[0],) or t_ready.shape != t_made.shape:
        raise ValueError(
            f"scores (N, H), made and ready (N,): got {m2.shape}, {t_made.shape}, {t_ready.shape}"
        )
    if np.any(~(t_ready > t_made)):
        raise ValueError("ready: each outcome must be observed after its prediction is made")
    state = SceneScale(m2.shape[1], k=k, prior=prior, memory=memory, gain=gain)
    out = np.ones_like(m2)
    times, index = np.unique(np.concatenate([t_ready, t_made]), return_inverse=True)
    n = m2.shape[0]
    ready_at, made_at = index[:n], index[n:]
    by_ready = np.argsort(ready_at, kind="stable")
    by_made = np.argsort(made_at, kind="stable")
    r_bounds = np.searchsorted(ready_at[by_ready], np.arange(times.size + 1))
    m_bounds = np.searchsorted(made_at[by_made], np.arange(times.size + 1))
    for j, t in enumerate(times.tolist()):
        done = by_ready[r_bounds[j] : r_bounds[j + 1]]
        if done.size:
            state.complete(t, m2[done], out[done])
        new = by_made[m_bounds[j] : m_bounds[j + 1]]
        if new.size:
            out[new] = state.predict(t, new.size)
    return out


def _load(recording_or_path: Recording | str | os.PathLike[str]) -> Recording:
    if isinstance(recording_or_path, Recording):
        return recording_or_path
    return load_ethucy(recording_or_path)


def evaluate_model(
    recording_or_path: Recording | str | os.PathLike[str],
    model: PredictionModel = "paper",
    k: float = 2.0,
    window: int = 5,
    calibration: ModelLike = None,
    obs_len: int = 8,
    pred_len: int = 12,
) -> dict[str, Any]:
    """ADE/FDE, coverage per horizon 1..12 and negative log-likelihood of a region model.

    ``model="paper"``: :func:`probavoid.evaluate.evaluate_prediction` (eq 7–14 over the
    last ``window`` movements, covariance ``× h``); ``"calibrated"``: this module's model.
    Both share eq (1)'s centre, so ADE/FDE are the same.

    Returns the keys of :func:`~probavoid.evaluate.evaluate_prediction` plus ``model``,
    ``nll`` (mean over windows and horizons, nats per 2-D position; ``inf`` when some
    covariance is singular), ``nll_regular`` (the mean over the non-singular ones),
    ``singular_fraction`` and ``nll_by_horizon``.

    ``calibration``: the calibrated model, a :class:`CalibratedModel` or the path of a
    model file (default: the shipped fit).

    With ``"calibrated"`` and the online scene adaptation on (``calibration.scene_prior``
    not ``None``, the default), ``coverage`` and the NLL are those of the adapted regions
    ``s_h(t) Σ(h)``: each window's prediction is made at the frame of its last observed
    position, and ``s_h`` comes only from the windows completed by then (module
    docstring). The offline model's figures are kept as ``coverage_offline`` and
    ``nll_offline``; ``scene_scale`` holds the median of ``s_h`` over the windows per
    horizon (1 without adaptation). ``coverage_ci95`` is always the 95 % interval of
    ``coverage``, resampling whole tracks.
    """
    if model not in MODELS:
        raise ValueError(f"model: unknown name {model!r} (known: {', '.join(MODELS)})")
    rec = _load(recording_or_path)
    base = evaluate_prediction(rec, obs_len=obs_len, pred_len=pred_len, window=window, k=k)
    obs, err, last_frames = _prediction_errors(rec, obs_len, pred_len)
    hs = np.arange(1, pred_len + 1)
    if model == "paper":
        from probavoid.prediction import movement_statistics

        _, c = movement_statistics(obs, window)
        cov = hs[None, :, None, None] * c[:, None]
    else:
        m = as_calibrated_model(calibration, "calibration")
        cov = calibrated_covariance(obs, hs, rec.dt, m)
        m2, _ = _mahalanobis_and_logdet(err, cov)
        base["coverage_offline"] = _coverage(m2, hs, k)
        base["nll_offline"] = _mean_nll(gaussian_nll(err, cov))
        scales = _scene_scales(m2, last_frames, rec, m, k, pred_len)
        cov = scales[..., None, None] * cov
        base["coverage"] = _coverage(m2 / scales, hs, k)
        base["coverage_ci95"] = coverage_interval(
            _inside(m2 / scales, k), window_tracks(rec, obs_len, pred_len), list(hs)
        )
        base["scene_scale"] = {
            str(int(h)): float(np.median(scales[:, i])) for i, h in enumerate(hs)
        }
        base.pop("window", None)
        base["calibration"] = m.to_dict()
    nll = gaussian_nll(err, cov)
    finite = np.isfinite(nll)
    base["model"] = model
    base["nll"] = _mean_nll(nll)
    base["nll_regular"] = float(nll[finite].mean()) if finite.any() else math.inf
    base["singular_fraction"] = float(1.0 - finite.mean())
    base["nll_by_horizon"] = {
        str(int(h)): (float(nll[:, i].mean()) if finite[:, i].all() else math.inf)
        for i, h in enumerate(hs)
    }
    return base


def scene_scales(
    recording_or_path: Recording | str | os.PathLike[str],
    calibration: ModelLike = None,
    k: float = 2.0,
    obs_len: int = 8,
    pred_len: int = 12,
) -> FloatArray:
    """The online scene scale ``s_h(t)`` of every window, ``(W, H = pred_len)``.

    Windows in the order of :func:`probavoid.evaluate.prediction_windows`; the calibrated
    region of window ``w`` at horizon ``h`` is the k-sigma ellipse of
    ``s[w, h-1] * calibrated_covariance(...)``, as scored by :func:`evaluate_model`.
    All ones when ``calibration.scene_prior`` is ``None``.
    """
    m = as_calibrated_model(calibration, "calibration")
    rec = _load(recording_or_path)
    obs, err, last_frames = _prediction_errors(rec, obs_len, pred_len)
    cov = calibrated_covariance(obs, np.arange(1, pred_len + 1), rec.dt, m)
    m2, _ = _mahalanobis_and_logdet(err, cov)
    return _scene_scales(m2, last_frames, rec, m, k, pred_len)


def _prediction_errors(
    rec: Recording, obs_len: int, pred_len: int
) -> tuple[FloatArray, FloatArray, NDArray[np.int64]]:
    """Observed parts ``(W, obs_len, 2)``, errors of eq (1) ``(W, pred_len, 2)`` and the
    frame of each window's last observation ``(W,)``."""
    windows, last_frames = prediction_windows_at(rec, obs_len, pred_len)
    obs, fut = windows[:, :obs_len], windows[:, obs_len:]
    pred = np.stack([predict_mean(obs, h) for h in range(1, pred_len + 1)], axis=1)
    return obs, fut - pred, last_frames


def _scene_scales(
    m2: FloatArray,
    last_frames: NDArray[np.int64],
    rec: Recording,
    m: CalibratedModel,
    k: float,
    pred_len: int,
) -> FloatArray:
    """:func:`online_scene_scales` of windows with offline scores ``m2`` ``(W, H)``."""
    if m.scene_prior is None:
        return np.ones(m2.shape)
    # time in steps of the recording (exact integers); a window completes pred_len steps
    # after its prediction, when its last target is observed
    made = (last_frames - rec.first_frame) // rec.frame_step
    return online_scene_scales(
        m2, made, made + pred_len, k=k, prior=m.scene_prior, memory=m.scene_memory / rec.dt,
        gain=m.scene_gain,
    )  # fmt: skip


def _inside(m2: FloatArray, k: float) -> NDArray[np.bool_]:
    """Inside the k-sigma ellipse (boundary included)."""
    return np.asarray(m2 <= k * k * (1.0 + 1e-12))


def _coverage(m2: FloatArray, hs: NDArray[Any], k: float) -> dict[str, float]:
    """Fraction of windows inside the k-sigma ellipse per horizon (boundary included)."""
    inside = _inside(m2, k)
    return {str(int(h)): float(inside[:, i].mean()) for i, h in enumerate(hs)}


def _mean_nll(nll: FloatArray) -> float:
    return float(nll.mean()) if np.isfinite(nll).all() else math.inf


# --- fitting -------------------------------------------------------------------------------

#: Parameters the fit searches (``log`` of gains, exponents as they are) and their order.
FIT_PARAMETERS = (
    "floor", "speed_gain", "speed_time_power", "growth", "growth_power", "prior_strength",
    "scale",
)  # fmt: skip
_LOG_PARAMETERS = {
    "floor", "noise_gain", "speed_gain", "cross_ratio", "growth", "accel_gain",
    "prior_strength", "scale",
}  # fmt: skip

#: Where ``probavoid fit`` starts (so that it reproduces the defaults exactly): the few
#: global terms of ``Σ_0`` (floor, isotropic speed and growth terms; the ``S_acc`` and
#: acceleration terms off, their information enters through the per-track scale) and the
#: one-step adaptation.
FIT_START = CalibratedModel(
    floor=0.02, noise_gain=0.0, speed_gain=0.2, speed_time_power=3.0, cross_ratio=1.0,
    growth=0.1, growth_power=1.0, accel_gain=0.0, residual_horizons=1, prior_strength=4.0,
    scale=1.0,
)  # fmt: skip


@dataclass(frozen=True)
class FitResult:
    """What ``probavoid fit`` found: the model, the objective, per-scene coverage."""

    model: CalibratedModel
    objective: float
    evaluations: int
    coverage: dict[str, dict[str, float]]
    files: list[str]


def nelder_mead(
    f: Callable[[FloatArray], float],
    x0: ArrayLike,
    step: float = 0.3,
    max_evals: int = 4000,
    tol: float = 1e-10,
) -> tuple[FloatArray, float, int]:
    """Minimise ``f`` from ``x0`` with the Nelder–Mead simplex (standard coefficients).

    Returns the best point, its value and the number of evaluations.
    """
    x = np.asarray(x0, dtype=np.float64)
    n = x.size
    simplex = np.vstack([x] + [x + step * np.eye(n)[i] for i in range(n)])
    values = np.array([f(p) for p in simplex])
    evals = n + 1
    while evals < max_evals:
        order = np.argsort(values)
        simplex, values = simplex[order], values[order]
        if abs(values[-1] - values[0]) <= tol * (abs(values[0]) + tol):
            break
        centroid = simplex[:-1].mean(axis=0)
        xr = centroid + (centroid - simplex[-1])
        fr = f(xr)
        evals += 1
        if fr < values[0]:
            xe = centroid + 2.0 * (centroid - simplex[-1])
            fe = f(xe)
            evals += 1
            simplex[-1], values[-1] = (xe, fe) if fe < fr else (xr, fr)
        elif fr < values[-2]:
            simplex[-1], values[-1] = xr, fr
        else:
            if fr < values[-1]:  # outside contraction
                xc = centroid + 0.5 * (xr - centroid)
                fc = f(xc)
                accept = fc <= fr
            else:  # inside contraction
                xc = centroid + 0.5 * (simplex[-1] - centroid)
                fc = f(xc)
                accept = fc < values[-1]
            evals += 1
            if accept:
                simplex[-1], values[-1] = xc, fc
            else:
                simplex[1:] = simplex[0] + 0.5 * (simplex[1:] - simplex[0])
                values[1:] = [f(p) for p in simplex[1:]]
                evals += n
    best = int(np.argmin(values))
    return simplex[best], float(values[best]), evals


def _encode(model: CalibratedModel, names: Sequence[str]) -> FloatArray:
    vals = []
    for name in names:
        v = float(getattr(model, name))
        vals.append(math.log(max(v, 1e-12)) if name in _LOG_PARAMETERS else v)
    return np.array(vals)


def _decode(theta: FloatArray, names: Sequence[str], base: CalibratedModel) -> CalibratedModel:
    values: dict[str, Any] = {}
    for name, v in zip(names, theta, strict=True):
        if name in _LOG_PARAMETERS:
            values[name] = math.exp(min(float(v), 50.0))
        else:
            values[name] = min(max(float(v), 0.0), 8.0)  # exponents stay in a sane range
    return dataclasses.replace(base, **values)


def fit_calibration(
    data: Sequence[Recording | str | os.PathLike[str]],
    k: float = 2.0,
    obs_len: int = 8,
    pred_len: int = 12,
    start: CalibratedModel | None = None,
    parameters: Sequence[str] = FIT_PARAMETERS,
    max_evals: int = 4000,
    nll_weight: float = 1e-3,
) -> FitResult:
    """Fit :class:`CalibratedModel` to recordings (the development scenes, and only those).

    The objective (module docstring): per scene and horizon, the squared gap between the
    smoothed coverage ``mean(sigmoid((k^2 - m^2) / temp))`` and nominal, summed over the
    horizons and averaged over the scenes (equal weights: a big scene does not drown a
    small one), plus ``nll_weight`` times the mean NLL. Two passes, ``temp = 0.3`` then
    ``0.1`` (smooth first, then close to the true indicator).
    """
    unknown = sorted(set(parameters) - {f.name for f in dataclasses.fields(CalibratedModel)})
    fixed = sorted(set(parameters) & _INTEGER_FIELDS)
    if unknown or fixed:
        raise ValueError(f"parameters: cannot fit {unknown or fixed}")
    if not data:
        raise ValueError("data: give at least one recording to fit on")
    base = start if start is not None else FIT_START
    nominal = nominal_coverage(k)
    hs = np.arange(1, pred_len + 1, dtype=np.float64)
    scenes = []
    names_of_files = []
    for item in data:
        rec = _load(item)
        obs, err, _ = _prediction_errors(rec, obs_len, pred_len)
        if obs.shape[0] == 0:
            raise DataError(f"{rec.name}: no full window of {obs_len + pred_len} positions")
        feats = _track_features(obs, base, rec.dt)
        scenes.append((feats, err, rec.dt, rec.name))
        names_of_files.append(str(rec.path) if rec.path is not None else rec.name)

    def objective(theta: FloatArray, temp: float) -> float:
        m = _decode(theta, parameters, base)
        total = 0.0
        for feats, err, dt, _ in scenes:
            cov = _adaptive_covariance(feats, hs, dt, m)
            m2, logdet = _mahalanobis_and_logdet(err, cov)
            z = np.clip((k * k - m2) / temp, -60.0, 60.0)
            soft = 1.0 / (1.0 + np.exp(-z))
            gap = soft.mean(axis=0) - nominal
            nll = np.where(np.isfinite(m2), 0.5 * m2 + 0.5 * logdet, 1e6)
            total += float(np.sum(gap**2)) + nll_weight * float(np.mean(np.minimum(nll, 1e6)))
        return total / len(scenes)

    theta = _encode(base, parameters)
    evals = 0
    value = math.inf
    for temp in (0.3, 0.1):

        def at_temp(t: FloatArray, temp: float = temp) -> float:
            return objective(t, temp)

        theta, value, n = nelder_mead(at_temp, theta, max_evals=max_evals)
        evals += n
    fitted = _decode(theta, parameters, base)
    coverage: dict[str, dict[str, float]] = {}
    for feats, err, dt, name in scenes:
        cov = _adaptive_covariance(feats, hs, dt, fitted)
        m2, _ = _mahalanobis_and_logdet(err, cov)
        inside = m2 <= k * k * (1.0 + 1e-12)
        coverage[name] = {str(int(h)): float(inside[:, i].mean()) for i, h in enumerate(hs)}
    return FitResult(fitted, value, evals, coverage, names_of_files)


@dataclass(frozen=True)
class LosoResult:
    """Leave-one-scene-out cross-validation: each scene scored by the model fitted on the
    others — the honest estimate of the coverage on a scene the fit has not seen."""

    #: held-out scene -> the :func:`evaluate_model` result of the model fitted without it
    held_out: dict[str, dict[str, Any]]
    #: held-out scene -> the parameters fitted on the other scenes
    models: dict[str, CalibratedModel]


def loso_calibration(
    data: Sequence[Recording | str | os.PathLike[str]],
    k: float = 2.0,
    obs_len: int = 8,
    pred_len: int = 12,
    start: CalibratedModel | None = None,
    parameters: Sequence[str] = FIT_PARAMETERS,
    max_evals: int = 4000,
) -> LosoResult:
    """Fit on all scenes but one (:func:`fit_calibration`, same start and settings), score the
    one left out with :func:`evaluate_model`; every scene in turn. Needs two scenes or more."""
    recs = [_load(item) for item in data]
    if len(recs) < 2:
        raise ValueError("data: leave-one-scene-out needs at least two recordings")
    held: dict[str, dict[str, Any]] = {}
    models: dict[str, CalibratedModel] = {}
    for i, rec in enumerate(recs):
        others = recs[:i] + recs[i + 1 :]
        fitted = fit_calibration(
            others,
            k=k,
            obs_len=obs_len,
            pred_len=pred_len,
            start=start,
            parameters=parameters,
            max_evals=max_evals,
        ).model
        held[rec.name] = evaluate_model(
            rec, "calibrated", k=k, calibration=fitted, obs_len=obs_len, pred_len=pred_len
        )
        models[rec.name] = fitted
    return LosoResult(held, models)
