"""The client: a typed wrapper over the generated gRPC stub, with numpy arrays in and out."""

from __future__ import annotations

import json
import math
import re
from dataclasses import dataclass, field
from typing import Any, Iterable, Mapping, Optional, Sequence, Union

import grpc
import numpy as np
from google.protobuf import json_format

from .errors import HexaslideError, InvalidInput, NotGrpc, from_rpc_error
from .v1 import hexaslide_pb2 as pb
from .v1 import hexaslide_pb2_grpc as pb_grpc

ArrayLike = Union[np.ndarray, Sequence[Sequence[float]], Sequence[float]]

#: The optional groups of an evaluate answer (``include``).
EVALUATE_GROUPS = (
    "reactions",
    "friction",
    "contributions",
    "links",
    "angles",
    "stroke_margin",
    "singularity",
    "violations",
)
#: The optional group of a plan answer.
PLAN_GROUPS = ("pose_state",)

_CONTRIBUTIONS = (
    "slider_inertia",
    "link_inertia",
    "platform",
    "gravity",
    "wrench",
    "slider_friction",
    "u_friction",
    "s_friction",
)
_LINK_MODELS = {"slender": pb.LINK_MODEL_SLENDER, "exact": pb.LINK_MODEL_EXACT}
_TIMINGS = {"machine": pb.TIMING_MACHINE, "coordinate": pb.TIMING_COORDINATE}
_TIMING_NAMES = {pb.TIMING_MACHINE: "machine", pb.TIMING_COORDINATE: "coordinate"}
_POLICIES = {
    "report": pb.ON_VIOLATION_REPORT,
    "reject": pb.ON_VIOLATION_REJECT,
    "slow_down": pb.ON_VIOLATION_SLOW_DOWN,
}
_MOVES = {"linear": pb.MOVE_LINEAR, "arc": pb.MOVE_ARC, "rapid": pb.MOVE_RAPID}
_UNITS = {"mm": pb.GCODE_UNITS_MM, "inch": pb.GCODE_UNITS_INCH}
_ANGLES = {
    "direct": pb.GCODE_ANGLES_DIRECT,
    "linuxcnc_rpy": pb.GCODE_ANGLES_LINUXCNC_RPY,
    "pi_uvw": pb.GCODE_ANGLES_PI_UVW,
}
_RAPIDS = {"linear": pb.GCODE_RAPID_LINEAR, "slider": pb.GCODE_RAPID_SLIDER}


def _rows(value: ArrayLike, name: str, width: int, count: Optional[int] = None) -> np.ndarray:
    """`value` as an (N, width) float array, or InvalidInput naming `name`."""
    a = np.asarray(value, dtype=float)
    if a.ndim == 1 and a.shape[0] == width:
        a = a.reshape(1, width)
    if a.ndim != 2 or a.shape[1] != width:
        raise InvalidInput(f"{name}: expected N x {width} numbers, got shape {a.shape}", field=name)
    if count is not None and a.shape[0] != count:
        raise InvalidInput(f"{name}: {a.shape[0]} rows for {count} poses", field=name)
    return a


def _enum(table: Mapping[str, int], value: str, name: str) -> int:
    try:
        return table[value]
    except KeyError:
        raise InvalidInput(
            f"{name}: unknown value {value!r}, expected one of {', '.join(table)}", field=name
        ) from None


def _wrench(w: Mapping[str, Sequence[float]]) -> pb.Wrench:
    unknown = set(w) - {"force", "moment"}
    if unknown:
        raise InvalidInput(f"wrench: unknown field {sorted(unknown)[0]!r}", field="wrench")
    return pb.Wrench(force=list(w.get("force", ())), moment=list(w.get("moment", ())))


def _body(b: Mapping[str, Any]) -> pb.Body:
    unknown = set(b) - {"mass", "cg", "inertia"}
    if unknown:
        raise InvalidInput(f"payload: unknown field {sorted(unknown)[0]!r}", field="payload")
    inertia = np.asarray(b.get("inertia", [0.0, 0.0, 0.0]), dtype=float).ravel().tolist()
    return pb.Body(mass=float(b.get("mass", 0.0)), cg=list(b.get("cg", (0.0, 0.0, 0.0))), inertia=inertia)


def _robot(robot: Union[str, Mapping[str, Any]]) -> pb.RobotRef:
    if isinstance(robot, str):
        return pb.RobotRef(name=robot)
    # A robot file as a dict in the gRPC form (the `robot(name)` answer's shape).
    return pb.RobotRef(inline=json_format.ParseDict(dict(robot), pb.Robot()))


def _groups(include: Optional[Iterable[str]]) -> Optional[pb.Groups]:
    return None if include is None else pb.Groups(groups=list(include))


@dataclass
class Evaluation:
    """The answer of :meth:`Client.evaluate`: one row per sample, legs in columns.

    ``t`` is (N,); ``slider_position``, ``slider_velocity``, ``slider_acceleration`` and
    ``force`` are (N, 6) (m, m/s, m/s², N). The optional groups are ``None`` unless included:
    ``reactions`` (dict of (N, 6, 3): ``f_a``, ``f_b``, ``normal``, ``u_moment``), ``friction``
    (``slider`` (N, 6), ``u_joint``, ``s_joint`` (N, 6, 3), ``iterations``, ``change`` (N,),
    ``method`` (list)), ``contributions`` (dict of (N, 6)), ``links`` (dict of (N, 6, 3)),
    ``u_angle``, ``s_angle``, ``stroke_margin`` ((N, 6)), ``singularity`` (``t1_condition``
    (N,), infinite where T1 is singular, ``min_transmission``, ``min_transmission_leg``),
    ``violations`` (per sample, a list of dicts), and ``ok`` and ``violation_count``. For a
    robot with drives, ``motor_torque`` (N·m), ``motor_speed`` (rpm) and ``motor_position``
    (encoder counts) are (N, 6); ``None`` without drives (as the HTTP JSON leaves them out).
    """

    robot: str
    link_model: str
    friction_enabled: bool
    link_inertia: bool
    t: np.ndarray
    slider_position: np.ndarray
    slider_velocity: np.ndarray
    slider_acceleration: np.ndarray
    force: np.ndarray
    ok: Optional[bool] = None
    violation_count: Optional[int] = None
    reactions: Optional[dict] = None
    friction: Optional[dict] = None
    contributions: Optional[dict] = None
    links: Optional[dict] = None
    u_angle: Optional[np.ndarray] = None
    s_angle: Optional[np.ndarray] = None
    stroke_margin: Optional[np.ndarray] = None
    singularity: Optional[dict] = None
    violations: Optional[list] = None
    motor_torque: Optional[np.ndarray] = None
    motor_speed: Optional[np.ndarray] = None
    motor_position: Optional[np.ndarray] = None


@dataclass
class Plan:
    """The answer of :meth:`Client.plan`.

    ``t`` is (N,); ``slider_position`` .. ``force`` are (N, 6); ``pose``, ``velocity`` and
    ``acceleration`` are (N, 6), or ``None`` with ``include=[]``. ``checks`` holds ``ok``,
    ``violations`` (dicts), ``peak_slider_speed``, ``peak_force``, ``min_stroke_margin`` and
    ``max_condition``; ``trajectory`` the pieces (as the JSON answer's ``trajectory``). For a
    robot with drives, ``motor_torque`` (N·m), ``motor_speed`` (rpm) and ``motor_position``
    (encoder counts) are (N, 6); ``None`` without drives.
    """

    robot: str
    timing: str
    duration: float
    sample_period: float
    t: np.ndarray
    slider_position: np.ndarray
    slider_velocity: np.ndarray
    slider_acceleration: np.ndarray
    force: np.ndarray
    pose: Optional[np.ndarray]
    velocity: Optional[np.ndarray]
    acceleration: Optional[np.ndarray]
    checks: dict
    trajectory: dict
    warnings: list = field(default_factory=list)
    blocks: list = field(default_factory=list)
    motor_torque: Optional[np.ndarray] = None
    motor_speed: Optional[np.ndarray] = None
    motor_position: Optional[np.ndarray] = None


@dataclass
class ForwardKinematics:
    """The answer of :meth:`Client.fk`: the pose (6,), Newton iterations, residual (m)."""

    robot: str
    pose: np.ndarray
    iterations: int
    residual: float
    singularity: dict


def _dict(message) -> dict:
    return json_format.MessageToDict(message, preserving_proto_field_name=True)


#: Absent fields the HTTP JSON leaves out (``leg`` of a violation or a bound, the G-code
#: position of a warning, the summaries a grid kind has not); every other absent field is
#: ``None`` there (``null``), as here.
_OMITS = frozenset({"leg"})
_WARNING_OMITS = frozenset({"leg", "line", "column", "count"})
_SUMMARY_OMITS = frozenset({"area", "volume", "cube", "cylinder", "cone"})


def _enum_name(field, number: int) -> Optional[str]:
    """An enum value as the JSON spells it: ``GRID_KIND_SLICE`` -> ``"slice"``."""
    prefix = re.sub(r"(?<!^)(?=[A-Z])", "_", field.enum_type.name).upper() + "_"
    value = field.enum_type.values_by_number.get(number)
    if value is None or value.name.endswith("_UNSPECIFIED"):
        return None
    return value.name[len(prefix):].lower() if value.name.startswith(prefix) else value.name.lower()


def _fields(message, omit=_OMITS) -> dict:
    """A message as the HTTP JSON answer has it: every field, defaults included (proto3 does
    not send zeros, ``False`` or ``""``: they come back), an absent optional field ``None``
    (or left out, for the names in `omit`), enums by their JSON name, 64-bit integers as ints.
    """
    out = {}
    for f in message.DESCRIPTOR.fields:
        name = f.name
        value = getattr(message, name)
        if f.is_repeated:
            if f.message_type is not None:
                out[name] = [_fields(v, omit) for v in value]
            elif f.enum_type is not None:
                out[name] = [_enum_name(f, v) for v in value]
            else:
                out[name] = list(value)
        elif f.has_presence and not message.HasField(name):
            if name not in omit:
                out[name] = None
        elif f.message_type is not None:
            out[name] = _fields(value, omit)
        elif f.enum_type is not None:
            out[name] = _enum_name(f, value)
        else:
            out[name] = value
    return out


def _block(b) -> dict:
    """A G-code block as the HTTP JSON has it: ``n`` an int when it is one, ``None`` when absent."""
    out = _fields(b)
    n = out["n"]
    if n is not None and float(n).is_integer() and 0 <= n < 9.0e15:
        out["n"] = int(n)
    return out


_COORDINATES = ("x", "y", "z", "psi", "theta", "phi")
_AXES = ("x", "y", "z")
_GRID_KINDS = {"slice": pb.GRID_KIND_SLICE, "box": pb.GRID_KIND_BOX, "tilt": pb.GRID_KIND_TILT}
_HEAT_VALUES = {
    "stroke_margin": pb.HEAT_VALUE_STROKE_MARGIN,
    "joint_angle": pb.HEAT_VALUE_JOINT_ANGLE,
    "t1_condition": pb.HEAT_VALUE_T1_CONDITION,
    "force_ratio": pb.HEAT_VALUE_FORCE_RATIO,
}
_POINT_MEASURES = ("stroke_margin", "joint_angle", "t1_condition", "force_ratio")


def _capacity(r) -> dict:
    """The datasheet in the HTTP JSON's shape (per coordinate and per axis by name)."""

    def rng(g):
        return {"plus": _fields(g.plus), "minus": _fields(g.minus)}

    return {
        "robot": r.robot,
        "reference": list(r.reference),
        "payload_mass": r.payload_mass,
        "holding_force": list(r.holding_force),
        "travel": dict(zip(_COORDINATES, map(rng, r.travel))),
        "speed": dict(zip(_COORDINATES, map(_fields, r.speed))),
        "acceleration": dict(zip(_COORDINATES, map(rng, r.acceleration))),
        "load": {
            "mass": _fields(r.load_mass),
            "force": dict(zip(_AXES, map(rng, r.load_force))),
            "moment": dict(zip(_AXES, map(rng, r.load_moment))),
        },
    }


@dataclass
class Workspace:
    """The answer of :meth:`Client.workspace`.

    ``kind`` is ``"slice"``, ``"box"`` or ``"tilt"``; ``dims`` the grid's 3 sizes; ``summary``
    the HTTP JSON's summary (``points``, ``reachable``, and ``area``, ``volume``, ``cube``,
    ``cylinder``, ``cone`` where the grid kind has them); ``svg`` the heat map (with
    ``heatmap``) or ``None``. ``points`` holds one entry per grid point (first grid direction
    fastest): ``pose`` (N, 6), ``reachable`` (N,) bool, ``limit`` (a list, ``None`` where
    nothing binds), ``leg`` (N,) int (-1 where none), ``stroke_margin``, ``joint_angle``,
    ``t1_condition``, ``force_ratio`` (N,) with NaN where the JSON has ``null``; empty with
    ``points=False``. :meth:`point` gives one point as the JSON's ``points[i]``.
    """

    robot: str
    reference: list
    kind: str
    dims: list
    summary: dict
    points: dict
    svg: Optional[str] = None

    def __len__(self) -> int:
        return len(self.points["reachable"])

    def point(self, i: int) -> dict:
        """Point `i` as the HTTP JSON's ``points[i]`` (``leg`` left out where none)."""
        p = self.points
        out = {"pose": p["pose"][i].tolist(), "reachable": bool(p["reachable"][i]), "limit": p["limit"][i]}
        if p["leg"][i] >= 0:
            out["leg"] = int(p["leg"][i])
        for k in _POINT_MEASURES:
            v = float(p[k][i])
            out[k] = None if math.isnan(v) else v
        return out


def _workspace(r) -> Workspace:
    c = r.points
    n = len(c.reachable)
    points = {
        "pose": np.asarray(c.pose, dtype=float).reshape(n, 6),
        "reachable": np.asarray(c.reachable, dtype=bool),
        "limit": [x or None for x in c.limit],
        "leg": np.asarray(c.leg, dtype=np.int64),
    }
    for k in _POINT_MEASURES:
        points[k] = np.asarray(getattr(c, k), dtype=float)
    kind = _enum_name(r.DESCRIPTOR.fields_by_name["kind"], r.kind) or "slice"
    return Workspace(
        robot=r.robot,
        reference=list(r.reference),
        kind=kind,
        dims=list(r.dims),
        summary=_fields(r.summary, omit=_OMITS | _SUMMARY_OMITS),
        points=points,
        svg=r.svg if r.HasField("svg") else None,
    )


def _axis(value: Any, name: str) -> pb.GridAxis:
    if not isinstance(value, Mapping) or set(value) - {"min", "max", "step"}:
        raise InvalidInput(f"{name}: expected {{\"min\", \"max\", \"step\"}}", field=name)
    return pb.GridAxis(min=float(value.get("min", 0.0)), max=float(value.get("max", 0.0)), step=float(value.get("step", 0.0)))


def _grid(g: Mapping[str, Any]) -> pb.WorkspaceGrid:
    known = {"kind", "x", "y", "z", "height", "tilt", "azimuth"}
    unknown = set(g) - known
    if unknown:
        bad = sorted(unknown)[0]
        raise InvalidInput(f"grid.{bad}: unknown field", field=f"grid.{bad}")
    out = pb.WorkspaceGrid(kind=_enum(_GRID_KINDS, g["kind"], "grid.kind") if "kind" in g else 0)
    for axis in ("x", "y", "z", "tilt", "azimuth"):
        if axis in g:
            getattr(out, axis).CopyFrom(_axis(g[axis], f"grid.{axis}"))
    if "height" in g:
        out.height = float(g["height"])
    return out


class Client:
    """A connection to a hexaslide service over gRPC.

    Args:
        target: ``HOST:PORT``, ``http://HOST:PORT``, or ``https://HOST:PORT`` (TLS).
        ca: the CA certificate (PEM file path or bytes) of the server's certificate; implies
            TLS.
        token: an access token (``hxs_...``), sent as ``authorization: Bearer TOKEN``.
        timeout: per-call deadline (s); ``None``: none.
        cert, key: a client certificate and key (PEM paths or bytes) for mutual TLS.
        server_name: the name the server's certificate must carry (default: the host).

    Every call raises a :class:`hexaslide.HexaslideError` subclass on failure.
    """

    def __init__(
        self,
        target: str,
        *,
        ca: Union[str, bytes, None] = None,
        token: Optional[str] = None,
        timeout: Optional[float] = None,
        cert: Union[str, bytes, None] = None,
        key: Union[str, bytes, None] = None,
        server_name: Optional[str] = None,
    ) -> None:
        address, https = _parse_target(target)
        tls = https or ca is not None
        self._target = target
        options = [
            ("grpc.max_receive_message_length", 256 << 20),
            ("grpc.max_send_message_length", 256 << 20),
        ]
        if server_name:
            options.append(("grpc.ssl_target_name_override", server_name))
        if tls:

            def read(v):
                if v is None or isinstance(v, bytes):
                    return v
                with open(v, "rb") as f:
                    return f.read()

            creds = grpc.ssl_channel_credentials(read(ca), read(key), read(cert))
            self._channel = grpc.secure_channel(address, creds, options=options)
        else:
            self._channel = grpc.insecure_channel(address, options=options)
        self._stub = pb_grpc.HexaslideStub(self._channel)
        self._metadata = (("authorization", f"Bearer {token}"),) if token else None
        self._timeout = timeout

    def close(self) -> None:
        """Closes the channel."""
        self._channel.close()

    def __enter__(self) -> "Client":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def _call(self, method, request):
        try:
            return method(request, timeout=self._timeout, metadata=self._metadata)
        except grpc.RpcError as e:
            err = from_rpc_error(e)
            if isinstance(err, NotGrpc):
                raise NotGrpc.at(self._target, err) from None
            raise err from None

    def capacity(
        self,
        *,
        robot: Union[str, Mapping[str, Any]] = "paper",
        reference: Optional[ArrayLike] = None,
        payload: Optional[Mapping[str, Any]] = None,
        link_model: Optional[str] = None,
        friction: Optional[bool] = None,
        link_inertia: Optional[bool] = None,
        friction_tolerance: Optional[float] = None,
    ) -> dict:
        """The datasheet at `reference` (default the robot's home) carrying `payload`.

        A dict shaped as the HTTP JSON answer (``POST /v1/capacity``): ``robot``,
        ``reference``, ``payload_mass``, ``holding_force``, ``travel``, ``speed`` and
        ``acceleration`` by coordinate (``x`` .. ``phi``), ``load`` (``mass``, ``force`` and
        ``moment`` by axis); each figure a dict ``value`` (``None`` when unbounded),
        ``limit`` (``None`` when nothing binds) and ``leg`` (0-based, left out when none).
        """
        req = pb.CapacityRequest(
            robot=_robot(robot),
            link_model=_enum(_LINK_MODELS, link_model, "link_model") if link_model else 0,
            friction=friction,
            link_inertia=link_inertia,
            friction_tolerance=friction_tolerance,
            reference=[] if reference is None else _rows(reference, "reference", 6)[0].tolist(),
        )
        if payload is not None:
            req.payload.CopyFrom(_body(payload))
        return _capacity(self._call(self._stub.Capacity, req))

    def calibrate(
        self,
        measurements: Sequence[Mapping[str, Any]],
        *,
        robot: Union[str, Mapping[str, Any]] = "paper",
        noise: Optional[Mapping[str, float]] = None,
        validation: Optional[Sequence[Mapping[str, Any]]] = None,
        parameters: Optional[Sequence[str]] = None,
        name: Optional[str] = None,
        max_iterations: Optional[int] = None,
    ) -> dict:
        """The robot's geometry fitted to `measurements` (README "Calibration"): each a dict
        ``slider_position`` (6) with one of ``pose`` (6), ``points`` (list of ``{"target",
        "position"}``) or ``ball_bar`` (``{"base", "platform", "length"}``), as the JSON.

        A dict shaped as the HTTP JSON answer (``POST /v1/calibrate``): ``parameters``,
        ``residual``, ``rank``, ``condition``, ``iterations``, ``unidentifiable``,
        ``weighted_rms``; ``robot`` is the calibrated robot in the gRPC form of
        :meth:`robot` (pass it back as ``robot=``).
        """
        from . import _calibration as cal

        req = cal.calibrate_request(
            _robot(robot), measurements, noise, validation, parameters, name, max_iterations
        )
        return cal.calibrate_answer(self._call(self._stub.Calibrate, req), _dict)

    def calibration_poses(
        self,
        count: int,
        *,
        kind: str = "pose",
        region: Optional[Mapping[str, ArrayLike]] = None,
        targets: Optional[ArrayLike] = None,
        ball_bar: Optional[Mapping[str, ArrayLike]] = None,
        robot: Union[str, Mapping[str, Any]] = "paper",
        noise: Optional[Mapping[str, float]] = None,
        parameters: Optional[Sequence[str]] = None,
        candidates: Optional[int] = None,
        seed: Optional[int] = None,
    ) -> dict:
        """`count` poses to measure for a calibration (``POST /v1/calibration/poses``):
        ``poses`` an (N, 6) array, ``condition`` reached, ``random_condition`` of random
        poses, their ranks."""
        from . import _calibration as cal

        req = cal.poses_request(
            _robot(robot), count, kind, region, targets, ball_bar, noise, parameters, candidates, seed
        )
        return cal.poses_answer(self._call(self._stub.CalibrationPoses, req))

    def workspace(
        self,
        grid: Mapping[str, Any],
        *,
        robot: Union[str, Mapping[str, Any]] = "paper",
        reference: Optional[ArrayLike] = None,
        payload: Optional[Mapping[str, Any]] = None,
        heatmap: Optional[str] = None,
        points: Optional[bool] = None,
        link_model: Optional[str] = None,
        friction: Optional[bool] = None,
        link_inertia: Optional[bool] = None,
        friction_tolerance: Optional[float] = None,
    ) -> "Workspace":
        """A workspace map over `grid` (as the README's ``grid``: ``kind`` ``"slice"``,
        ``"box"`` or ``"tilt"``, axes ``x``, ``y``, ``z``, ``tilt``, ``azimuth`` as
        ``{"min", "max", "step"}``, ``height``); `heatmap` one of ``"stroke_margin"``,
        ``"joint_angle"``, ``"t1_condition"``, ``"force_ratio"`` adds the SVG; ``points=False``
        answers the summary only.
        """
        if not isinstance(grid, Mapping):
            raise InvalidInput("grid: expected a dict (kind, x, y, z, height, tilt, azimuth)", field="grid")
        req = pb.WorkspaceRequest(
            robot=_robot(robot),
            link_model=_enum(_LINK_MODELS, link_model, "link_model") if link_model else 0,
            friction=friction,
            link_inertia=link_inertia,
            friction_tolerance=friction_tolerance,
            reference=[] if reference is None else _rows(reference, "reference", 6)[0].tolist(),
            grid=_grid(grid),
            heatmap=_enum(_HEAT_VALUES, heatmap, "heatmap") if heatmap else 0,
            points=points,
        )
        if payload is not None:
            req.payload.CopyFrom(_body(payload))
        return _workspace(self._call(self._stub.Workspace, req))

    def robots(self) -> list:
        """The names of the robots the server knows."""
        return list(self._call(self._stub.ListRobots, pb.ListRobotsRequest()).names)

    def robot(self, name: str) -> dict:
        """One robot's description (the gRPC `Robot` as a dict; usable as ``robot=``)."""
        return _dict(self._call(self._stub.GetRobot, pb.GetRobotRequest(name=name)))

    def fk(
        self,
        slider_position: ArrayLike,
        *,
        robot: Union[str, Mapping[str, Any]] = "paper",
        initial: Optional[ArrayLike] = None,
        tolerance: Optional[float] = None,
        max_iterations: Optional[int] = None,
    ) -> ForwardKinematics:
        """Forward kinematics: the pose with these six slider positions (m)."""
        req = pb.FkRequest(
            robot=_robot(robot),
            slider_position=_rows(slider_position, "slider_position", 6)[0].tolist(),
            initial=[] if initial is None else _rows(initial, "initial", 6)[0].tolist(),
            tolerance=tolerance,
            max_iterations=max_iterations,
        )
        r = self._call(self._stub.ForwardKinematics, req)
        return ForwardKinematics(r.robot, np.array(r.pose), r.iterations, r.residual, _fields(r.singularity))

    def evaluate(
        self,
        poses: ArrayLike,
        velocities: Optional[ArrayLike] = None,
        accelerations: Optional[ArrayLike] = None,
        *,
        robot: Union[str, Mapping[str, Any]] = "paper",
        t: Optional[ArrayLike] = None,
        include: Optional[Iterable[str]] = None,
        link_model: Optional[str] = None,
        friction: Optional[bool] = None,
        link_inertia: Optional[bool] = None,
        contributions: Optional[bool] = None,
        friction_tolerance: Optional[float] = None,
        wrench: Optional[Mapping[str, Sequence[float]]] = None,
        payload: Optional[Mapping[str, Any]] = None,
    ) -> Evaluation:
        """Inverse kinematics and dynamics of N platform samples.

        Args:
            poses: N x 6 (``[x, y, z, psi, theta, phi]``, m and rad).
            velocities, accelerations: N x 6 time derivatives of the poses; ``None``: zero.
            robot: a robot name, or a robot dict (as :meth:`robot` answers).
            t: N times (s), echoed; ``None``: zeros.
            include: the optional groups (:data:`EVALUATE_GROUPS`); ``None``: all of them,
                ``[]``: none (the fastest answer).
            link_model: ``"slender"`` (default) or ``"exact"``.
            friction, link_inertia: on by default.
            contributions: the force split by source (default on; not with ``include``).
            friction_tolerance: of the joint friction solve (N).
            wrench: ``{"force": [3], "moment": [3]}`` on the platform (force at C).
            payload: ``{"mass": kg, "cg": [3], "inertia": [3] or 3 x 3}``.
        """
        p = _rows(poses, "poses", 6)
        n = p.shape[0]
        v = () if velocities is None else _rows(velocities, "velocities", 6, n).ravel()
        a = () if accelerations is None else _rows(accelerations, "accelerations", 6, n).ravel()
        times = np.zeros(n) if t is None else np.asarray(t, dtype=float).reshape(-1)
        if times.shape[0] != n:
            raise InvalidInput(f"t: {times.shape[0]} times for {n} poses", field="t")
        # The column form: a handful of packed arrays instead of one message per sample.
        columns = pb.SampleInColumns(t=times, pose=p.ravel(), velocity=v, acceleration=a)
        req = pb.EvaluateRequest(
            robot=_robot(robot),
            link_model=_enum(_LINK_MODELS, link_model, "link_model") if link_model else 0,
            friction=friction,
            link_inertia=link_inertia,
            contributions=contributions,
            friction_tolerance=friction_tolerance,
            sample_columns=columns,
            include=_groups(include),
        )
        if wrench is not None:
            req.wrench.CopyFrom(_wrench(wrench))
        if payload is not None:
            req.payload.CopyFrom(_body(payload))
        r = self._call(self._stub.Evaluate, req)
        return _evaluation(r)

    def plan(
        self,
        waypoints: Optional[Sequence[Union[ArrayLike, Mapping[str, Any]]]] = None,
        *,
        gcode: Optional[str] = None,
        robot: Union[str, Mapping[str, Any]] = "paper",
        timing: Optional[str] = None,
        limits: Optional[Mapping[str, Any]] = None,
        slider_limits: Optional[Mapping[str, float]] = None,
        blend_tolerance: Optional[float] = None,
        sample_period: Optional[float] = None,
        on_violation: Optional[str] = None,
        link_model: Optional[str] = None,
        friction: Optional[bool] = None,
        link_inertia: Optional[bool] = None,
        wrench: Optional[Mapping[str, Sequence[float]]] = None,
        payload: Optional[Mapping[str, Any]] = None,
        friction_tolerance: Optional[float] = None,
        gcode_options: Optional[Mapping[str, Any]] = None,
        include: Optional[Iterable[str]] = None,
        chunk_samples: Optional[int] = None,
    ) -> Plan:
        """Plans a trajectory through waypoints (or a G-code program) and returns its samples.

        Args:
            waypoints: poses (6 numbers each) or dicts with ``pose`` and the move options
                ``move`` (``"linear"``, ``"arc"``, ``"rapid"``), ``center``, ``normal``,
                ``turns``, ``radius_tolerance``, ``feed``, ``blend_tolerance``, ``dwell``.
            gcode: a G-code program in place of ``waypoints``; ``gcode_options`` as in the
                README (``units`` ``"mm"``/``"inch"``, ``start``, ``work_origin``, ``angles``,
                ``rapid``, ``plain_g64_tolerance``).
            timing: ``"machine"`` (default) or ``"coordinate"``.
            limits: ``{"velocity": [6], "acceleration": [6], "jerk": [6], "feed": m/s}``.
            slider_limits: ``{"velocity", "acceleration", "jerk", "force"}``.
            on_violation: ``"report"`` (default), ``"reject"`` or ``"slow_down"``.
            include: ``["pose_state"]`` (default) or ``[]``.
            chunk_samples: samples per streamed chunk (the plan streams underneath).

        The other options are those of :meth:`evaluate` and of the README's plan request.
        """
        req = pb.PlanRequest(
            robot=_robot(robot),
            blend_tolerance=blend_tolerance,
            sample_period=sample_period,
            link_model=_enum(_LINK_MODELS, link_model, "link_model") if link_model else 0,
            friction=friction,
            link_inertia=link_inertia,
            friction_tolerance=friction_tolerance,
            chunk_samples=chunk_samples,
            timing=_enum(_TIMINGS, timing, "timing") if timing else 0,
            on_violation=_enum(_POLICIES, on_violation, "on_violation") if on_violation else 0,
            gcode=gcode,
            include=_groups(include),
        )
        for i, w in enumerate(waypoints or ()):
            req.waypoints.append(_waypoint(w, f"waypoints[{i}]"))
        if limits is not None:
            unknown = set(limits) - {"velocity", "acceleration", "jerk", "feed"}
            if unknown:
                raise InvalidInput(f"limits: unknown field {sorted(unknown)[0]!r}", field="limits")
            req.limits.CopyFrom(
                pb.PoseLimits(
                    velocity=list(limits.get("velocity", ())),
                    acceleration=list(limits.get("acceleration", ())),
                    jerk=list(limits.get("jerk", ())),
                    feed=limits.get("feed"),
                )
            )
        if slider_limits is not None:
            req.slider_limits.CopyFrom(pb.SliderLimits(**dict(slider_limits)))
        if wrench is not None:
            req.wrench.CopyFrom(_wrench(wrench))
        if payload is not None:
            req.payload.CopyFrom(_body(payload))
        if gcode_options is not None:
            req.gcode_options.CopyFrom(_gcode_options(gcode_options))
        try:
            chunks = self._stub.PlanStream(req, timeout=self._timeout, metadata=self._metadata)
            header = None
            columns = []
            for chunk in chunks:
                if chunk.HasField("header"):
                    header = chunk.header
                else:
                    columns.append(chunk.samples)
        except grpc.RpcError as e:
            raise from_rpc_error(e) from None
        if header is None:
            raise HexaslideError("the plan stream ended without a header")
        return _plan(header, columns)


def _parse_target(target: str):
    """``(address, tls)`` of a target: ``HOST:PORT``, ``http://HOST:PORT`` (cleartext gRPC) or
    ``https://HOST:PORT`` (TLS); anything else is InvalidInput naming ``target``."""
    if not isinstance(target, str) or not target:
        raise InvalidInput("target: expected HOST:PORT, http://HOST:PORT or https://HOST:PORT", field="target")
    scheme, sep, rest = target.partition("://")
    if not sep:
        scheme, rest = "", target
    if scheme not in ("", "http", "https"):
        raise InvalidInput(
            f"target: unknown scheme {scheme!r} in {target!r}: this client speaks gRPC, as HOST:PORT or "
            "http://HOST:PORT (cleartext) or https://HOST:PORT (TLS)",
            field="target",
        )
    if rest.endswith("/"):
        rest = rest[:-1]
    if "/" in rest or "?" in rest:
        raise InvalidInput(
            f"target: {target!r} has a path; a gRPC target is the gRPC listener's HOST:PORT only "
            "(default port 50051), not an HTTP/JSON URL",
            field="target",
        )
    if not rest:
        raise InvalidInput(f"target: {target!r} has no host", field="target")
    return rest, scheme == "https"


def _waypoint(w: Union[ArrayLike, Mapping[str, Any]], name: str) -> pb.Waypoint:
    if not isinstance(w, Mapping):
        return pb.Waypoint(pose=_rows(w, f"{name}.pose", 6)[0].tolist())
    known = {"pose", "move", "center", "normal", "turns", "radius_tolerance", "feed", "blend_tolerance", "dwell"}
    unknown = set(w) - known
    if unknown:
        bad = sorted(unknown)[0]
        raise InvalidInput(f"{name}.{bad}: unknown field", field=f"{name}.{bad}")
    if "pose" not in w:
        raise InvalidInput(f"{name}.pose: missing", field=f"{name}.pose")
    return pb.Waypoint(
        pose=_rows(w["pose"], f"{name}.pose", 6)[0].tolist(),
        move=_enum(_MOVES, w["move"], f"{name}.move") if "move" in w else 0,
        center=list(w.get("center", ())),
        normal=list(w.get("normal", ())),
        turns=w.get("turns"),
        radius_tolerance=w.get("radius_tolerance"),
        feed=w.get("feed"),
        blend_tolerance=w.get("blend_tolerance"),
        dwell=w.get("dwell"),
    )


def _matrix3(value: ArrayLike, name: str) -> list:
    """A 3 x 3 matrix as its 9 numbers, rows first, or InvalidInput naming `name`."""
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InvalidInput(f"{name}: expected 3 x 3 numbers (three rows of three)", field=name) from None
    if a.shape != (3, 3):
        raise InvalidInput(f"{name}: expected 3 x 3 numbers (three rows of three), got shape {a.shape}", field=name)
    return a.ravel().tolist()


def _gcode_options(o: Mapping[str, Any]) -> pb.GcodeOptions:
    known = {"units", "start", "work_origin", "work_rotation", "angles", "rapid", "plain_g64_tolerance"}
    unknown = set(o) - known
    if unknown:
        bad = sorted(unknown)[0]
        raise InvalidInput(f"gcode_options.{bad}: unknown field", field=f"gcode_options.{bad}")
    return pb.GcodeOptions(
        units=_enum(_UNITS, o["units"], "gcode_options.units") if "units" in o else 0,
        start=list(o.get("start", ())),
        work_origin=list(o.get("work_origin", ())),
        # Three rows of three (column k = program axis k in the base frame): 9 numbers, rows.
        work_rotation=_matrix3(o["work_rotation"], "gcode_options.work_rotation") if "work_rotation" in o else [],
        angles=_enum(_ANGLES, o["angles"], "gcode_options.angles") if "angles" in o else 0,
        rapid=_enum(_RAPIDS, o["rapid"], "gcode_options.rapid") if "rapid" in o else 0,
        plain_g64_tolerance=o.get("plain_g64_tolerance"),
    )


def _evaluation(r: pb.EvaluateResponse) -> Evaluation:
    c = r.columns
    n = len(c.t)

    def col(values, width: int = 1, dtype=float) -> Optional[np.ndarray]:
        if len(values) == 0 and n > 0:
            return None
        a = np.asarray(values, dtype=dtype)
        return a.reshape(n, width) if width > 1 else a

    def legs3(values) -> Optional[np.ndarray]:
        a = col(values, 18)
        return None if a is None else a.reshape(n, 6, 3)

    out = Evaluation(
        robot=r.robot,
        link_model="exact" if r.link_model == pb.LINK_MODEL_EXACT else "slender",
        friction_enabled=r.friction,
        link_inertia=r.link_inertia,
        t=np.asarray(c.t, dtype=float),
        slider_position=col(c.slider_position, 6),
        slider_velocity=col(c.slider_velocity, 6),
        slider_acceleration=col(c.slider_acceleration, 6),
        force=col(c.force, 6),
        ok=r.ok if r.HasField("ok") else None,
        violation_count=r.violation_count if r.HasField("violation_count") else None,
    )
    if n == 0:
        return out
    if len(c.f_a):
        out.reactions = {k: legs3(getattr(c, k)) for k in ("f_a", "f_b", "normal", "u_moment")}
    if len(c.friction_slider):
        out.friction = {
            "slider": col(c.friction_slider, 6),
            "u_joint": legs3(c.friction_u_joint),
            "s_joint": legs3(c.friction_s_joint),
            "iterations": col(c.friction_iterations, dtype=np.int64),
            "change": col(c.friction_change),
            "method": list(c.friction_method),
        }
    if len(c.slider_inertia):
        out.contributions = {k: col(getattr(c, k), 6) for k in _CONTRIBUTIONS}
    if len(c.link_direction):
        out.links = {
            "direction": legs3(c.link_direction),
            "angular_velocity": legs3(c.link_angular_velocity),
            "angular_acceleration": legs3(c.link_angular_acceleration),
        }
    out.motor_torque = col(c.motor_torque, 6)
    out.motor_speed = col(c.motor_speed, 6)
    out.motor_position = col(c.motor_position, 6)
    out.u_angle = col(c.u_angle, 6)
    out.s_angle = col(c.s_angle, 6)
    out.stroke_margin = col(c.stroke_margin, 6)
    if len(c.t1_condition):
        out.singularity = {
            "t1_condition": col(c.t1_condition),
            "min_transmission": col(c.min_transmission),
            "min_transmission_leg": col(c.min_transmission_leg, dtype=np.int64),
        }
    if r.HasField("violation_count"):
        out.violations = [[] for _ in range(n)]
        for k, v in zip(c.violation_sample, c.violations):
            out.violations[k].append(_fields(v))
    return out


def _plan(h: pb.PlanHeader, columns: list) -> Plan:
    def col(name: str, width: int) -> Optional[np.ndarray]:
        parts = [np.asarray(getattr(c, name), dtype=float) for c in columns]
        flat = np.concatenate(parts) if parts else np.zeros(0)
        if flat.size == 0 and h.sample_count > 0:
            return None
        return flat.reshape(-1, width) if width > 1 else flat

    checks = _fields(h.checks)
    return Plan(
        robot=h.robot,
        timing=_TIMING_NAMES.get(h.timing, "machine"),
        duration=h.duration,
        sample_period=h.sample_period,
        t=col("t", 1),
        slider_position=col("slider_position", 6),
        slider_velocity=col("slider_velocity", 6),
        slider_acceleration=col("slider_acceleration", 6),
        force=col("force", 6),
        pose=col("pose", 6),
        velocity=col("velocity", 6),
        acceleration=col("acceleration", 6),
        checks=checks,
        trajectory={"pieces": json.loads(h.trajectory.pieces_json or "[]"), "time_scale": list(h.trajectory.time_scale)},
        warnings=[_fields(w, omit=_WARNING_OMITS) for w in h.warnings],
        blocks=[_block(b) for b in h.blocks],
        motor_torque=col("motor_torque", 6),
        motor_speed=col("motor_speed", 6),
        motor_position=col("motor_position", 6),
    )
