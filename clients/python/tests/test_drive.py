"""The drive side through the real client: a robot with drives answers motor torque, speed and
encoder counts in evaluate and plan (the streamed plan underneath), as the HTTP JSON has them
and as the equations computed here give them; without drives the fields are None."""

import json
import math
import urllib.request

import numpy as np

import hexaslide

from helpers import HOME, http_post

DRIVE = {
    "screw_lead": 0.01,
    "efficiency": 0.9,
    "motor_inertia": 5e-5,
    "screw_inertia": 2e-4,
    "gear_ratio": 2.0,
    "encoder_counts": 131072.0,
}
LEG3 = {"gear_ratio": 3.0, "efficiency": 0.8}


def _http_get(server, path):
    with urllib.request.urlopen(f"http://{server.http}{path}", timeout=60) as r:
        return json.loads(r.read())


def _with_drives(robot: dict) -> dict:
    robot = json.loads(json.dumps(robot))
    robot["name"] = "driven"
    robot["drive"] = dict(DRIVE)
    robot["legs"][2]["drive"] = dict(LEG3)
    return robot


def _expected(lam, lam_dot, lam_ddot, force):
    """tau_m = k F lead / (2 pi n) + (J_m + J_s / n^2) 2 pi n lambdaddot / lead, with k = 1/eta
    when the motor drives the slider (F lambdadot >= 0) and eta when the slider back-drives
    the motor; the speed in rpm and the position in counts."""
    lead, jm, js, counts = 0.01, 5e-5, 2e-4, 131072.0
    n = np.array([2.0, 2.0, 3.0, 2.0, 2.0, 2.0])
    eta = np.array([0.9, 0.9, 0.8, 0.9, 0.9, 0.9])
    k = np.where(force * lam_dot < 0, eta, 1 / eta)
    alpha = 2 * math.pi * n * lam_ddot / lead
    torque = k * force * lead / (2 * math.pi * n) + (jm + js / n**2) * alpha
    return torque, 60 * n * lam_dot / lead, counts * n * lam / lead


def test_evaluate_and_plan_carry_the_motor_setpoints(server):
    pose = [0.02, -0.01, 0.94, 0.02, -0.03, 0.05]
    vel = [0.3, -0.2, 0.1, 0.4, 0.2, -0.3]
    acc = [6.0, -4.0, 3.0, 8.0, -5.0, 10.0]
    with hexaslide.Client(server.grpc) as c:
        robot = _with_drives(c.robot("paper"))
        e = c.evaluate([pose, HOME], [vel, [0] * 6], [acc, [0] * 6], robot=robot)
        plain = c.evaluate([pose], [vel], [acc])
        p = c.plan([HOME, [0.03, 0.0, HOME[2], 0.05, 0.0, 0.0]], robot=robot, sample_period=0.004)

    assert e.motor_torque.shape == e.motor_speed.shape == e.motor_position.shape == (2, 6)
    torque, rpm, counts = _expected(e.slider_position, e.slider_velocity, e.slider_acceleration, e.force)
    np.testing.assert_allclose(e.motor_torque, torque, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(e.motor_speed, rpm, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(e.motor_position, counts, rtol=1e-9, atol=1e-9)
    assert plain.motor_torque is None and plain.motor_speed is None and plain.motor_position is None

    # The HTTP JSON of the same request (the robot file form, from GET /v1/robots/paper).
    file = _with_drives(_http_get(server, "/v1/robots/paper"))
    j = http_post(
        server,
        "/v1/evaluate",
        {"robot": file, "samples": [{"pose": pose, "velocity": vel, "acceleration": acc}, {"pose": HOME}]},
    )
    for k in ("motor_torque", "motor_speed", "motor_position"):
        assert np.array_equal(getattr(e, k), np.array([s[k] for s in j["samples"]])), k

    assert p.motor_torque.shape == (len(p.t), 6)
    torque, rpm, counts = _expected(p.slider_position, p.slider_velocity, p.slider_acceleration, p.force)
    np.testing.assert_allclose(p.motor_torque, torque, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(p.motor_speed, rpm, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(p.motor_position, counts, rtol=1e-9, atol=1e-9)
    # Both sides of the efficiency occur in the plan: legs driven and legs back-driving.
    power = p.force * p.slider_velocity
    assert (power < 0).any() and (power > 0).any()
    jp = http_post(
        server,
        "/v1/plan",
        {"robot": file, "waypoints": [{"pose": HOME}, {"pose": [0.03, 0.0, HOME[2], 0.05, 0.0, 0.0]}], "sample_period": 0.004},
    )
    assert np.array_equal(p.motor_torque, np.array([s["motor_torque"] for s in jp["samples"]]))


def test_a_bad_drive_field_is_refused_naming_it(server):
    with hexaslide.Client(server.grpc) as c:
        robot = _with_drives(c.robot("paper"))
        robot["drive"]["efficiency"] = 1.5
        try:
            c.evaluate([HOME], robot=robot)
        except hexaslide.InvalidInput as e:
            assert e.field == "robot.drive.efficiency" and "<= 1" in str(e)
        else:
            raise AssertionError("an efficiency of 1.5 was accepted")
