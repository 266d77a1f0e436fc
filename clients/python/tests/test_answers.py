"""Every answer field as the HTTP JSON answer has it (defaults included), the capacity and
workspace calls, targets that are not gRPC, and the shipped example's CSV: through the real
client against the real release server, compared with the HTTP JSON of the same request."""

import math
import pathlib
import subprocess
import sys

import numpy as np
import pytest

import hexaslide

from helpers import HOME, http_post


def test_plan_blocks_warnings_and_checks_equal_the_http_json(server):
    # Line 2 starts at t = 0 and has no N word; line 3 has one (N20); no M2: a warning with a
    # line, a column and a count.
    program = "G21 G90\nG1 X10 F600\nN20 G1 Y10\nG1 X0 Y0\n"
    with hexaslide.Client(server.grpc) as c:
        p = c.plan(gcode=program, sample_period=0.01, include=[])
    j = http_post(server, "/v1/plan", {"gcode": program, "sample_period": 0.01, "include": []})
    assert p.blocks == j["blocks"]
    assert p.blocks[0]["t_start"] == 0 and p.blocks[0]["n"] is None and p.blocks[1]["n"] == 20
    assert isinstance(p.blocks[1]["n"], int)
    assert p.warnings == j["warnings"] and p.warnings[0]["line"] == 4
    assert p.checks == j["checks"]

    # Violations (coordinate timing checks without slowing down): leg 0 and the other
    # defaults travel back; a waypoint warning has no line, column or count.
    body = {
        "waypoints": [{"pose": HOME}, {"pose": HOME}, {"pose": [0.0, 0.0, HOME[2], 0.0, 0.0, 0.5]}],
        "timing": "coordinate",
        "limits": {"velocity": [1, 1, 1, 20, 20, 20], "acceleration": [1, 1, 1, 400, 400, 400]},
        "sample_period": 0.01,
        "include": [],
    }
    with hexaslide.Client(server.grpc) as c:
        p = c.plan(
            [w["pose"] for w in body["waypoints"]],
            timing="coordinate",
            limits=body["limits"],
            sample_period=0.01,
            include=[],
        )
    j = http_post(server, "/v1/plan", body)
    assert j["checks"]["violations"], "the request breaks limits"
    assert any(v.get("leg") == 0 for v in j["checks"]["violations"]), "a violation on leg 0 (proto3 drops 0)"
    assert p.checks == j["checks"]
    assert p.warnings == j["warnings"] and "line" not in p.warnings[0]
    assert p.blocks == [] and "blocks" not in j


def test_fk_and_evaluate_violations_equal_the_http_json(server):
    far = [0.0, 0.0, HOME[2], 0.0, 0.0, 0.55]
    with hexaslide.Client(server.grpc) as c:
        e = c.evaluate([HOME, far], [[0] * 6, [3.0, 0, 0, 0, 0, 3.0]])
        fk = c.fk(e.slider_position[0])
    j = http_post(
        server,
        "/v1/evaluate",
        {"samples": [{"pose": HOME}, {"pose": far, "velocity": [3.0, 0, 0, 0, 0, 3.0]}]},
    )
    assert e.violations == [s["violations"] for s in j["samples"]]
    assert any(e.violations), "the second sample breaks a limit"
    jf = http_post(server, "/v1/fk", {"slider_position": e.slider_position[0].tolist()})
    assert fk.singularity == jf["singularity"]
    assert fk.iterations == jf["iterations"] and isinstance(fk.iterations, int)


def test_capacity_equals_the_http_json(server):
    payload = {"mass": 5, "cg": [0, 0, 0.05], "inertia": [0, 0, 0]}
    with hexaslide.Client(server.grpc) as c:
        got = c.capacity(payload=payload)
        lifted = c.capacity(reference=[0, 0, HOME[2] + 0.05, 0, 0, 0], friction=False)
    assert got == http_post(server, "/v1/capacity", {"payload": payload})
    assert lifted == http_post(
        server, "/v1/capacity", {"reference": [0, 0, HOME[2] + 0.05, 0, 0, 0], "friction": False}
    )
    # Leg 0 binds somewhere (proto3 does not send 0: it comes back).
    legs = [b.get("leg") for r in got["travel"].values() for b in r.values()]
    assert 0 in legs, legs
    with hexaslide.Client(server.grpc) as c:
        with pytest.raises(hexaslide.InvalidInput) as e:
            c.capacity(payload={"mass": -1, "cg": [0, 0, 0], "inertia": [0, 0, 0]})
    assert e.value.field == "payload.mass"


def test_workspace_equals_the_http_json(server):
    grid = {"kind": "slice", "x": {"min": -0.6, "max": 0.6, "step": 0.1}, "y": {"min": -0.3, "max": 0.3, "step": 0.1}}
    with hexaslide.Client(server.grpc) as c:
        w = c.workspace(grid, heatmap="stroke_margin")
        summary_only = c.workspace(grid, points=False)
        tilt = c.workspace({"kind": "tilt", "tilt": {"min": 0, "max": 0.6, "step": 0.2}})
    j = http_post(server, "/v1/workspace", {"grid": grid, "heatmap": "stroke_margin"})
    assert (w.robot, w.reference, w.kind, w.dims) == (j["robot"], j["reference"], j["kind"], j["dims"])
    assert w.summary == j["summary"]
    assert len(w) == len(j["points"]) == 13 * 7
    assert [w.point(i) for i in range(len(w))] == j["points"]
    assert w.points["pose"].shape == (91, 6) and w.points["reachable"].dtype == bool
    assert not all(w.points["reachable"]) and any(w.points["reachable"])
    assert w.svg == j["svg"] and w.svg.startswith("<svg")
    assert summary_only.summary == http_post(server, "/v1/workspace", {"grid": grid, "points": False})["summary"]
    jt = http_post(server, "/v1/workspace", {"grid": {"kind": "tilt", "tilt": {"min": 0, "max": 0.6, "step": 0.2}}})
    assert tilt.kind == "tilt" and tilt.summary == jt["summary"] and tilt.svg is None
    with hexaslide.Client(server.grpc) as c:
        with pytest.raises(hexaslide.InvalidInput) as e:
            c.workspace({"kind": "slice", "x": {"min": 0, "max": 1, "step": 0}, "y": {"min": 0, "max": 0, "step": 1}})
        assert e.value.field.startswith("grid.x")
        with pytest.raises(hexaslide.InvalidInput) as e:
            c.workspace({"kind": "cone"})
        assert e.value.field == "grid.kind"
        with pytest.raises(hexaslide.InvalidInput) as e:
            c.workspace(grid, heatmap="heat")
        assert e.value.field == "heatmap"


def test_a_target_that_is_not_grpc_says_the_client_speaks_grpc(server):
    for target in (server.http, f"http://{server.http}"):
        with hexaslide.Client(target) as c:
            with pytest.raises(hexaslide.NotGrpc) as e:
                c.robots()
        text = str(e.value)
        assert target in text and "speaks gRPC" in text and "50051" in text and "8080" in text, text
        assert isinstance(e.value, hexaslide.Unavailable) and e.value.field == "target"
    # http:// is cleartext gRPC, as the docs list it.
    with hexaslide.Client(f"http://{server.grpc}") as c:
        assert "paper" in c.robots()
    for bad in (f"http://{server.http}/v1/plan", f"grpc://{server.grpc}", ""):
        with pytest.raises(hexaslide.InvalidInput) as e:
            hexaslide.Client(bad)
        assert e.value.field == "target", bad


def test_the_shipped_example_writes_plain_numbers(server, tmp_path):
    out = tmp_path / "square.csv"
    example = pathlib.Path(__file__).resolve().parents[1] / "examples" / "plan_to_csv.py"
    r = subprocess.run([sys.executable, str(example), server.grpc, str(out)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    rows = [line.split(",") for line in out.read_text().splitlines()]
    assert rows[0] == ["t"] + [f"slider_position_{i}" for i in range(1, 7)] + [f"force_{i}" for i in range(1, 7)]
    # The same plan over HTTP: every cell is a plain number, equal to the JSON's.
    z = HOME[2]
    corners = [(0, 0), (0.05, 0), (0.05, 0.05), (0, 0.05), (0, 0)]
    waypoints = [{"pose": [x, y, z, 0, 0, 0], "feed": 0.1} for x, y in corners]
    waypoints[0].pop("feed")
    j = http_post(server, "/v1/plan", {"waypoints": waypoints, "sample_period": 0.002, "include": []})
    assert len(rows) - 1 == j["sample_count"]
    for row, s in zip(rows[1:], j["samples"]):
        for cell in row:
            assert cell.lstrip("-")[:1].isdigit() and "np." not in cell, cell
        numbers = [float(x) for x in row]
        assert numbers == [s["t"], *s["slider_position"], *s["force"]]
    assert not any(math.isnan(x) for row in rows[1:] for x in map(float, row))
    assert np.isfinite(np.array(rows[1:], dtype=float)).all()
