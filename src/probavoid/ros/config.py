"""The ``probavoid ros`` node's configuration: one YAML file, validated like the scenario
files (pydantic; unknown keys are errors; an error is one line naming the field).

Every key has a default (:data:`EXAMPLE_YAML` shows them all, ``probavoid ros config``
prints it), so an empty file is a valid configuration: the node on ``127.0.0.1`` next to an
``rmw_zenohd`` on its default port, the predictive planner, a unicycle robot.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from probavoid.ros.messages import DEFAULT_TOPICS

__all__ = ["EXAMPLE_YAML", "ConfigError", "NodeConfig", "load_config", "parse_config"]

MAX_CONFIG_BYTES = 1 << 20


class ConfigError(ValueError):
    """A configuration that cannot be used: one line, the file, the field and the problem."""


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class NodeSection(_Model):
    """How the node appears in the ROS graph."""

    name: str = "probavoid"
    namespace: str = "/"
    domain_id: int = Field(default=0, ge=0, le=232)  # ROS_DOMAIN_ID's range

    @field_validator("name")
    @classmethod
    def _name(cls, v: str) -> str:
        if not v or not all(c.isalnum() or c == "_" for c in v) or v[0].isdigit():
            raise ValueError("a ROS node name: letters, digits and '_', not starting with a digit")
        return v

    @field_validator("namespace")
    @classmethod
    def _namespace(cls, v: str) -> str:
        if not v.startswith("/") or "//" in v or (len(v) > 1 and v.endswith("/")):
            raise ValueError("a ROS namespace: '/' or '/a/b'")
        return v


class ZenohSection(_Model):
    """The Zenoh session (rmw_zenoh's defaults on the loopback address)."""

    mode: Literal["peer", "client"] = "peer"
    connect: list[str] = Field(default_factory=lambda: ["tcp/127.0.0.1:7447"])
    listen: list[str] = Field(default_factory=lambda: ["tcp/127.0.0.1:0"])
    #: Passed to zenoh as ``transport/link/tls`` unchanged (zenoh's key names).
    tls: dict[str, Any] = Field(default_factory=dict)

    @field_validator("connect", "listen")
    @classmethod
    def _endpoints(cls, v: list[str]) -> list[str]:
        for e in v:
            proto, sep, addr = e.partition("/")
            if not sep or not proto or not addr:
                raise ValueError(f"an endpoint like 'tcp/127.0.0.1:7447', got {e!r}")
        return v


def _topic(v: str) -> str:
    if not v.startswith("/") or v.endswith("/") or "//" in v or any(c in v for c in "*$?# "):
        raise ValueError(f"a ROS topic name like '/odom', got {v!r}")
    return v


class TopicsSection(_Model):
    """Topic names and the types the node takes and sends."""

    odom: str = DEFAULT_TOPICS["odom"]
    people: str = DEFAULT_TOPICS["people"]
    people_type: Literal[
        "spencer_tracking_msgs/msg/TrackedPersons", "geometry_msgs/msg/PoseArray"
    ] = "spencer_tracking_msgs/msg/TrackedPersons"
    goal: str = DEFAULT_TOPICS["goal"]
    cmd_vel: str = DEFAULT_TOPICS["cmd_vel"]
    #: ``TwistStamped`` (Nav2's ``enable_stamped_cmd_vel``) instead of ``Twist``.
    cmd_vel_stamped: bool = False
    #: The prediction regions as a ``MarkerArray``; ``null``: not published.
    regions: str | None = DEFAULT_TOPICS["regions"]

    @field_validator("odom", "people", "goal", "cmd_vel")
    @classmethod
    def _names(cls, v: str) -> str:
        return _topic(v)

    @field_validator("regions")
    @classmethod
    def _regions(cls, v: str | None) -> str | None:
        return None if v is None else _topic(v)


class FramesSection(_Model):
    """``world``: the frame of odometry, people and goals (Nav2's ``odom``); ``base``: the
    robot's, in which ``cmd_vel`` is expressed (``base_link``)."""

    world: str = "odom"
    base: str = "base_link"


class RatesSection(_Model):
    """``control_hz``: the rate of the watchdog that sends zero while inputs are stale (a
    command is computed at every odometry message); ``regions_hz``: markers' rate."""

    control_hz: float = Field(default=20.0, gt=0, le=1000)
    regions_hz: float = Field(default=5.0, gt=0, le=100)


class TimeoutsSection(_Model):
    """Seconds without a message after which the node commands zero (receipt time)."""

    odom: float = Field(default=0.5, gt=0)
    people: float = Field(default=0.5, gt=0)


class WorkspaceSection(_Model):
    """The rectangle goals must lie in (metres, ``world`` frame)."""

    x: tuple[float, float] = (-50.0, 50.0)
    y: tuple[float, float] = (-50.0, 50.0)

    @model_validator(mode="after")
    def _ordered(self) -> WorkspaceSection:
        for name in ("x", "y"):
            lo, hi = getattr(self, name)
            if not lo < hi:
                raise ValueError(f"{name}: expected [min, max] with min < max, got [{lo}, {hi}]")
        return self


class GoalSection(_Model):
    tolerance: float = Field(default=0.2, gt=0)
    workspace: WorkspaceSection = WorkspaceSection()


class PlannerSection(_Model):
    """A registered planner (``probavoid.available_planners()``), its interval and params."""

    name: str = "predictive"
    dt: float = Field(default=0.25, gt=0)
    params: dict[str, Any] = Field(default_factory=dict)

    @field_validator("name")
    @classmethod
    def _known(cls, v: str) -> str:
        from probavoid.planners import available_planners

        known = available_planners()
        if v not in known:
            raise ValueError(f"unknown planner {v!r} (known: {', '.join(known)})")
        return v


class RobotSection(_Model):
    """The robot: its model and limits (``probavoid.robot``), top speed (m/s), radius (m)."""

    kinematics: Literal["holonomic", "unicycle", "diff-drive"] = "unicycle"
    speed: float = Field(default=1.0, gt=0)
    radius: float = Field(default=0.3, ge=0)
    limits: dict[str, float] = Field(default_factory=dict)


class PeopleSection(_Model):
    """``radius``: a person's (m); ``noise``: the tracker's accuracy (m, 0: unknown)."""

    radius: float = Field(default=0.3, ge=0)
    noise: float = Field(default=0.0, ge=0)


class NodeConfig(_Model):
    """The whole file (:data:`EXAMPLE_YAML`)."""

    node: NodeSection = NodeSection()
    zenoh: ZenohSection = ZenohSection()
    topics: TopicsSection = TopicsSection()
    frames: FramesSection = FramesSection()
    rates: RatesSection = RatesSection()
    timeouts: TimeoutsSection = TimeoutsSection()
    goal: GoalSection = GoalSection()
    planner: PlannerSection = PlannerSection()
    robot: RobotSection = RobotSection()
    people: PeopleSection = PeopleSection()

    @model_validator(mode="after")
    def _buildable(self) -> NodeConfig:
        # The robot model and the planner are built here so that a bad limit or planner
        # parameter is a configuration error, not a crash when the node starts.
        from probavoid.robot import robot_model_limits

        allowed = robot_model_limits(self.robot.kinematics)
        for k, v in self.robot.limits.items():
            if self.robot.kinematics == "holonomic" or k not in allowed:
                extra = "" if self.robot.kinematics == "holonomic" else \
                    f" (allowed: {', '.join(allowed)})"
                raise ValueError(f"robot.limits.{k}: not a limit of a "
                                 f"{self.robot.kinematics} robot{extra}")
            if not math.isfinite(v) or v < 0:
                raise ValueError(f"robot.limits.{k}: must be a finite number >= 0, got {v}")
        try:
            self.robot_model()
            from probavoid.planners import make_planner

            make_planner(self.planner.name, **self.planner.params)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"planner.params: {exc}") from None
        return self

    def robot_model(self) -> Any:
        """The configured :class:`probavoid.robot.RobotModel` (``None``: holonomic)."""
        from probavoid.robot import default_limits, make_robot_model

        name = self.robot.kinematics
        if name == "holonomic":
            return None
        return make_robot_model(name, **{**default_limits(name, self.robot.speed),
                                         **self.robot.limits})

    def people_type(self) -> str:
        return str(self.topics.people_type)


def _path(loc: tuple[int | str, ...]) -> str:
    out = ""
    for part in loc:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out


def _allowed(loc: tuple[int | str, ...]) -> list[str]:
    model: Any = NodeConfig
    for part in loc[:-1]:
        field = getattr(model, "model_fields", {}).get(part)
        model = getattr(field, "annotation", None) if field is not None else None
        if not (isinstance(model, type) and issubclass(model, BaseModel)):
            return []
    return list(model.model_fields)


def _message(error: Any) -> str:
    loc = tuple(error.get("loc", ()))
    kind = error.get("type", "")
    where = _path(loc) or "config"
    given = f", got {error['input']!r}"[:60] if "input" in error else ""
    if kind == "extra_forbidden":
        allowed = _allowed(loc)
        return f"{where}: unknown key" + (f" (allowed: {', '.join(allowed)})" if allowed else "")
    if kind == "missing":
        return f"{where}: required key missing"
    if kind == "value_error":
        msg = str(error.get("ctx", {}).get("error", error.get("msg", "")))
        if msg.startswith(("robot.", "planner.")):  # raised for the whole file: already named
            return msg
        return f"{where}: {msg}"
    msg = str(error.get("msg", "invalid value"))
    return f"{where}: {msg[:1].lower() + msg[1:]}{given}"


def _one_line(text: str) -> str:
    return " ".join(text.split())


def parse_config(data: Any, source: str = "config") -> NodeConfig:
    """A :class:`NodeConfig` from parsed YAML (``None``: all defaults); :class:`ConfigError`."""
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ConfigError(f"{source}: expected a mapping (key: value) at the top")
    try:
        return NodeConfig.model_validate(data)
    except ValidationError as exc:
        raise ConfigError(_one_line(f"{source}: {_message(exc.errors()[0])}")) from None


def load_config(path: str | os.PathLike[str]) -> NodeConfig:
    """Read and validate a node configuration (YAML); :class:`ConfigError`, one line."""
    import yaml

    p = Path(path)
    try:
        if p.stat().st_size > MAX_CONFIG_BYTES:
            raise ConfigError(f"{path}: larger than {MAX_CONFIG_BYTES} bytes")
        text = p.read_text(encoding="utf-8-sig")
    except OSError as exc:
        raise ConfigError(_one_line(f"{path}: cannot read ({exc.strerror or exc})")) from None
    except UnicodeDecodeError:
        raise ConfigError(f"{path}: not UTF-8 text") from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        at = f" (line {mark.line + 1})" if mark is not None else ""
        raise ConfigError(_one_line(f"{path}: not valid YAML{at}")) from None
    return parse_config(data, str(path))


def example_yaml() -> str:
    """The example configuration (``examples/ros.yaml``): every key with its default."""
    return EXAMPLE_YAML


EXAMPLE_YAML = """\
# probavoid ros run THIS_FILE — every key is optional; these are the defaults.
node:
  name: probavoid          # as `ros2 node list` shows it
  namespace: /
  domain_id: 0             # ROS_DOMAIN_ID
zenoh:
  mode: peer               # rmw_zenoh's nodes are peers of a router
  connect: [tcp/127.0.0.1:7447]    # where rmw_zenohd listens by default
  listen: [tcp/127.0.0.1:0]        # loopback only unless you name another endpoint
  tls: {}                  # passed to zenoh as transport/link/tls (e.g. root_ca_certificate)
topics:
  odom: /odom                          # nav_msgs/msg/Odometry, in frames.world
  people: /tracked_persons
  people_type: spencer_tracking_msgs/msg/TrackedPersons   # or geometry_msgs/msg/PoseArray
  goal: /goal_pose                     # geometry_msgs/msg/PoseStamped, in frames.world
  cmd_vel: /cmd_vel                    # geometry_msgs/msg/Twist in frames.base
  cmd_vel_stamped: false               # true: TwistStamped (Nav2's enable_stamped_cmd_vel)
  regions: /prediction_regions         # visualization_msgs/msg/MarkerArray; null: off
frames:
  world: odom
  base: base_link
rates:
  control_hz: 20           # watchdog: zero commands at this rate while inputs are stale
  regions_hz: 5
timeouts:                  # seconds without a message -> zero command
  odom: 0.5
  people: 0.5
goal:
  tolerance: 0.2           # metres: reached -> zero command
  workspace: {x: [-50, 50], y: [-50, 50]}   # goals outside are dropped
planner:
  name: predictive         # any of probavoid.available_planners()
  dt: 0.25                 # the planner's interval, seconds
  params: {}
robot:
  kinematics: unicycle     # holonomic | unicycle | diff-drive
  speed: 1.0               # m/s
  radius: 0.3              # m
  limits: {}               # e.g. {w_max: 1.0, a_max: 1.0}
people:
  radius: 0.3
  noise: 0.0               # the people tracker's accuracy, m (0: unknown)
"""
