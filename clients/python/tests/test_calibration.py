"""Calibration through the Python client (issue 22): a perturbed machine's readings (its IK by
the server's evaluate) are fitted, and the calibrated robot, passed back as ``robot=``, puts
the platform where the true machine does; the answer equals the HTTP JSON's, bit for bit."""

import numpy as np
import pytest

import hexaslide

from helpers import HOME, http_post

SCALE = np.array([0.06, 0.06, 0.03, 0.1, 0.1, 0.1])


def truth(c):
    r = c.robot("paper")
    rng = np.random.default_rng(5)
    for leg in r["legs"]:
        leg["rail_start"] = (np.array(leg["rail_start"]) + rng.normal(0, 3e-4, 3)).tolist()
        leg["platform_joint"] = (np.array(leg["platform_joint"]) + rng.normal(0, 3e-4, 3)).tolist()
        leg["zero"] = float(rng.normal(0, 3e-4))
        leg["link_length"] = r["link"]["length"] + float(rng.normal(0, 3e-4))
    r["name"] = "truth"
    return r


def measured(c, robot, n, seed):
    poses = np.array(HOME) + np.random.default_rng(seed).uniform(-1, 1, (n, 6)) * SCALE
    sliders = c.evaluate(poses, robot=robot).slider_position
    return poses, [{"slider_position": s.tolist(), "pose": p.tolist()} for s, p in zip(sliders, poses)]


def test_calibrate_recovers_the_true_machine_and_equals_the_json_answer(server):
    with hexaslide.Client(server.grpc, timeout=120) as c:
        t = truth(c)
        _, fit = measured(c, t, 30, 1)
        held_poses, held = measured(c, t, 4, 2)
        a = c.calibrate(fit, validation=held)
        assert a["rank"] == 54
        assert len(a["parameters"]) == 54
        assert a["residual"]["validation"]["after"]["position"]["max"] < 1e-9
        assert a["residual"]["validation"]["before"]["position"]["max"] > 1e-4
        for m, pose in zip(held, held_poses):
            after = c.fk(m["slider_position"], robot=a["robot"], tolerance=1e-13).pose
            before = c.fk(m["slider_position"], tolerance=1e-13).pose
            assert np.abs(after[:3] - pose[:3]).max() < 1e-9
            assert np.abs(before[:3] - pose[:3]).max() > 1e-5
        j = http_post(server, "/v1/calibrate", {"measurements": fit, "validation": held})
        assert [p["calibrated"] for p in j["parameters"]] == [p["calibrated"] for p in a["parameters"]]
        assert [p["std"] for p in j["parameters"]] == [p["std"] for p in a["parameters"]]
        assert j["condition"] == a["condition"] and j["iterations"] == a["iterations"]
        assert j["residual"] == a["residual"]
        assert j["weighted_rms"] == a["weighted_rms"]


def test_calibrate_errors_name_their_field(server):
    with hexaslide.Client(server.grpc, timeout=120) as c:
        _, fit = measured(c, "paper", 12, 3)
        with pytest.raises(hexaslide.Infeasible) as e:
            c.calibrate(fit[:3])
        assert e.value.field == "measurements"
        assert "18 measurement equations cannot determine 54 parameters" in str(e.value)
        with pytest.raises(hexaslide.InvalidInput) as e:
            c.calibrate(fit, noise={"position": -1})
        assert e.value.field == "noise.position"
        bad = [dict(fit[0], slider_position=[0.3] * 5)] + fit[1:]
        with pytest.raises(hexaslide.InvalidInput) as e:
            c.calibrate(bad)
        assert e.value.field == "measurements[0].slider_position"
        with pytest.raises(hexaslide.InvalidInput) as e:
            c.calibrate(fit, parameters=["rail"])
        assert e.value.field == "parameters[0]"


def test_calibration_poses_equal_the_json_answer(server):
    with hexaslide.Client(server.grpc, timeout=120) as c:
        a = c.calibration_poses(12, kind="points", candidates=60, seed=3)
        j = http_post(server, "/v1/calibration/poses", {"count": 12, "kind": "points", "candidates": 60, "seed": 3})
        assert a["poses"].shape == (12, 6)
        assert a["poses"].tolist() == j["poses"]
        assert (a["condition"], a["random_condition"], a["rank"]) == (j["condition"], j["random_condition"], j["rank"])
        assert a["condition"] < a["random_condition"]
        with pytest.raises(hexaslide.InvalidInput) as e:
            c.calibration_poses(0)
        assert e.value.field == "count"
