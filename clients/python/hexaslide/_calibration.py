"""The messages of :meth:`Client.calibrate` and :meth:`Client.calibration_poses` (issue 22):
the JSON request's dicts to protobuf, and the answers back to dicts shaped as the HTTP JSON
(``POST /v1/calibrate``, ``POST /v1/calibration/poses``)."""

from __future__ import annotations

from typing import Any, Iterable, Mapping, Optional, Sequence

import numpy as np

from .errors import InvalidInput
from .v1 import hexaslide_pb2 as pb

_GROUPS = {
    "rails": pb.CALIBRATION_GROUP_RAILS,
    "zeros": pb.CALIBRATION_GROUP_ZEROS,
    "platform_joints": pb.CALIBRATION_GROUP_PLATFORM_JOINTS,
    "link_lengths": pb.CALIBRATION_GROUP_LINK_LENGTHS,
}
_KINDS = {"pose": pb.CALIBRATION_KIND_POSE, "points": pb.CALIBRATION_KIND_POINTS, "ball_bar": pb.CALIBRATION_KIND_BALL_BAR}
_KIND_NAMES = {v: k for k, v in _KINDS.items()}


def _numbers(value: Any, name: str, n: int) -> list:
    a = np.asarray(value, dtype=float).ravel()
    if a.shape[0] != n:
        raise InvalidInput(f"{name}: invalid length {a.shape[0]}, expected {n} numbers", field=name)
    return a.tolist()


def _known(d: Mapping[str, Any], allowed: Iterable[str], name: str) -> None:
    if not isinstance(d, Mapping):
        raise InvalidInput(f"{name}: expected a dict", field=name)
    unknown = set(d) - set(allowed)
    if unknown:
        field = f"{name}.{sorted(unknown)[0]}" if name else sorted(unknown)[0]
        raise InvalidInput(f"{field}: unknown field", field=field)


def _measurement(m: Mapping[str, Any], at: str) -> pb.CalibrationMeasurement:
    _known(m, ("slider_position", "pose", "points", "ball_bar"), at)
    if "slider_position" not in m:
        raise InvalidInput(f"{at}: missing field `slider_position`", field=at)
    out = pb.CalibrationMeasurement(slider_position=_numbers(m["slider_position"], f"{at}.slider_position", 6))
    if m.get("pose") is not None:
        out.pose.extend(_numbers(m["pose"], f"{at}.pose", 6))
    for k, p in enumerate(m.get("points") or ()):
        _known(p, ("target", "position"), f"{at}.points[{k}]")
        out.points.append(
            pb.CalibrationPoint(
                target=_numbers(p.get("target", ()), f"{at}.points[{k}].target", 3),
                position=_numbers(p.get("position", ()), f"{at}.points[{k}].position", 3),
            )
        )
    if m.get("ball_bar") is not None:
        b = m["ball_bar"]
        _known(b, ("base", "platform", "length"), f"{at}.ball_bar")
        out.ball_bar.CopyFrom(
            pb.BallBar(
                base=_numbers(b.get("base", ()), f"{at}.ball_bar.base", 3),
                platform=_numbers(b.get("platform", ()), f"{at}.ball_bar.platform", 3),
                length=float(b.get("length", 0.0)),
            )
        )
    return out


def _noise(noise: Optional[Mapping[str, float]]) -> Optional[pb.CalibrationNoise]:
    if noise is None:
        return None
    _known(noise, ("position", "orientation", "length", "slider"), "noise")
    return pb.CalibrationNoise(**{k: float(v) for k, v in noise.items()})


def _groups(parameters: Optional[Sequence[str]]) -> list:
    out = []
    for k, g in enumerate(parameters or ()):
        if g not in _GROUPS:
            raise InvalidInput(
                f"parameters[{k}]: unknown group {g!r}, expected one of {', '.join(_GROUPS)}", field=f"parameters[{k}]"
            )
        out.append(_GROUPS[g])
    return out


def calibrate_request(robot, measurements, noise, validation, parameters, name, max_iterations) -> pb.CalibrateRequest:
    req = pb.CalibrateRequest(
        robot=robot,
        measurements=[_measurement(m, f"measurements[{i}]") for i, m in enumerate(measurements)],
        validation=[_measurement(m, f"validation[{i}]") for i, m in enumerate(validation or ())],
        parameters=_groups(parameters),
        name=name,
        max_iterations=max_iterations,
    )
    n = _noise(noise)
    if n is not None:
        req.noise.CopyFrom(n)
    return req


def _stats(message, has: bool) -> Optional[dict]:
    return {"rms": message.rms, "max": message.max, "count": int(message.count)} if has else None


def _errors(e) -> dict:
    out = {}
    for kind in ("position", "orientation", "point", "ball_bar"):
        if e.HasField(kind):
            out[kind] = _stats(getattr(e, kind), True)
    out["per_measurement"] = list(e.per_measurement)
    return out


def calibrate_answer(r, robot_dict) -> dict:
    """The answer as the HTTP JSON's dict; ``robot`` in the gRPC form (usable as ``robot=``)."""
    validation = None
    if r.HasField("validation_before"):
        validation = {"before": _errors(r.validation_before), "after": _errors(r.validation_after)}
    return {
        "robot": robot_dict(r.robot),
        "parameters": [
            {
                "name": p.name,
                "unit": p.unit,
                "nominal": p.nominal,
                "calibrated": p.calibrated,
                "std": p.std if p.HasField("std") else None,
                "identifiable": p.identifiable,
                "fitted": p.fitted,
            }
            for p in r.parameters
        ],
        "residual": {"fit": {"before": _errors(r.fit_before), "after": _errors(r.fit_after)}, "validation": validation},
        "rank": r.rank,
        "condition": r.condition,
        "iterations": r.iterations,
        "unidentifiable": [
            {"terms": [{"name": t.name, "coefficient": t.coefficient} for t in c.terms]} for c in r.unidentifiable
        ],
        "weighted_rms": {"before": r.weighted_rms_before, "after": r.weighted_rms_after},
    }


def poses_request(robot, count, kind, region, targets, ball_bar, noise, parameters, candidates, seed):
    if kind not in _KINDS:
        raise InvalidInput(f"kind: unknown value {kind!r}, expected one of {', '.join(_KINDS)}", field="kind")
    req = pb.CalibrationPosesRequest(
        robot=robot,
        count=int(count),
        kind=_KINDS[kind],
        parameters=_groups(parameters),
        candidates=candidates,
        seed=seed,
    )
    if region is not None:
        _known(region, ("min", "max"), "region")
        req.region_min.extend(_numbers(region.get("min", ()), "region.min", 6))
        req.region_max.extend(_numbers(region.get("max", ()), "region.max", 6))
    if targets is not None:
        t = np.asarray(targets, dtype=float)
        if t.ndim != 2 or t.shape[1] != 3:
            raise InvalidInput(f"targets: expected N x 3 numbers, got shape {t.shape}", field="targets")
        req.targets.extend(t.ravel().tolist())
    if ball_bar is not None:
        _known(ball_bar, ("base", "platform"), "ball_bar")
        req.ball_bar_base.extend(_numbers(ball_bar.get("base", ()), "ball_bar.base", 3))
        req.ball_bar_platform.extend(_numbers(ball_bar.get("platform", ()), "ball_bar.platform", 3))
    n = _noise(noise)
    if n is not None:
        req.noise.CopyFrom(n)
    return req


def poses_answer(r) -> dict:
    """The answer as the HTTP JSON's dict, ``poses`` an (N, 6) array."""
    return {
        "robot": r.robot,
        "kind": _KIND_NAMES.get(r.kind, "pose"),
        "poses": np.asarray(r.poses, dtype=float).reshape(-1, 6),
        "condition": r.condition,
        "rank": r.rank,
        "random_condition": r.random_condition,
        "random_rank": r.random_rank,
    }
