"""The Python client against the real release server: every call, every error class, and the
numbers equal to the JSON answer of the same request, bit for bit."""

import json
import math
import os
import pathlib
import subprocess
import sys
import threading
import urllib.error
import urllib.request

import numpy as np
import pytest

import hexaslide

from helpers import HOME, http_post


def bits(a):
    a = np.ascontiguousarray(np.asarray(a, dtype=float))
    return a.view(np.uint64)


def same(a, b, what):
    assert np.array_equal(bits(a), bits(b)), f"{what}: the client's numbers differ from the JSON answer"


def random_states(n, seed):
    rng = np.random.default_rng(seed)
    scale_p = np.array([0.03, 0.03, 0.03, 0.1, 0.1, 0.1])
    poses = np.array(HOME) + rng.uniform(-1, 1, (n, 6)) * scale_p
    vel = rng.uniform(-1, 1, (n, 6)) * np.array([0.5, 0.5, 0.5, 2, 2, 2])
    acc = rng.uniform(-1, 1, (n, 6)) * np.array([30, 30, 30, 100, 100, 100])
    return poses, vel, acc


def json_samples(poses, vel, acc, t):
    return [
        {"t": float(t[k]), "pose": poses[k].tolist(), "velocity": vel[k].tolist(), "acceleration": acc[k].tolist()}
        for k in range(len(t))
    ]


def test_evaluate_equals_the_json_answer_bit_for_bit(server):
    poses, vel, acc = random_states(300, 1)
    t = np.arange(300) * 1e-3
    with hexaslide.Client(server.grpc) as c:
        e = c.evaluate(poses, vel, acc, t=t, link_model="exact")
    j = http_post(server, "/v1/evaluate", {"link_model": "exact", "samples": json_samples(poses, vel, acc, t)})
    js = j["samples"]
    assert e.force.shape == (300, 6) and e.reactions["f_a"].shape == (300, 6, 3)
    same(e.t, [s["t"] for s in js], "t")
    for k in ("slider_position", "slider_velocity", "slider_acceleration", "force", "u_angle", "s_angle", "stroke_margin"):
        same(getattr(e, k), [s[k] for s in js], k)
    for k in ("f_a", "f_b", "normal", "u_moment"):
        same(e.reactions[k], [s["reactions"][k] for s in js], f"reactions.{k}")
    for k in ("direction", "angular_velocity", "angular_acceleration"):
        same(e.links[k], [s["links"][k] for s in js], f"links.{k}")
    for k in ("slider", "u_joint", "s_joint", "change"):
        same(e.friction[k], [s["friction"][k] for s in js], f"friction.{k}")
    assert e.friction["method"] == [s["friction"]["method"] for s in js]
    for k in e.contributions:
        same(e.contributions[k], [s["contributions"][k] for s in js], f"contributions.{k}")
    same(
        e.singularity["t1_condition"],
        [math.inf if s["singularity"]["t1_condition"] is None else s["singularity"]["t1_condition"] for s in js],
        "t1_condition",
    )
    assert (e.ok, e.violation_count) == (j["ok"], j["violation_count"])
    assert e.violation_count > 0, "the states should break some limits"
    assert [len(v) for v in e.violations] == [len(s["violations"]) for s in js]


def test_evaluate_include_gives_only_the_groups_asked_for(server):
    poses, vel, acc = random_states(20, 2)
    with hexaslide.Client(server.grpc) as c:
        lean = c.evaluate(poses, vel, acc, include=[], friction=False)
        some = c.evaluate(poses, vel, acc, include=["stroke_margin", "violations"], friction=False)
        full = c.evaluate(poses, vel, acc, friction=False)
    for e in (lean, some):
        assert e.reactions is None and e.links is None and e.friction is None and e.contributions is None
        assert e.singularity is None and e.u_angle is None
        same(e.force, full.force, "force")
    assert lean.stroke_margin is None and lean.ok is None and lean.violations is None
    same(some.stroke_margin, full.stroke_margin, "stroke_margin")
    assert some.violation_count == full.violation_count


def test_plan_of_10000_samples_equals_the_json_answer(server):
    waypoints = [HOME, [0.05, 0.02, HOME[2], 0, 0, 0.1], [0.0, 0.04, HOME[2] + 0.01, 0.05, 0, 0]]
    with hexaslide.Client(server.grpc) as c:
        p = c.plan(waypoints, limits={"feed": 0.02}, sample_period=5e-4, chunk_samples=1500)
        lean = c.plan(waypoints, limits={"feed": 0.02}, sample_period=5e-4, include=[])
    body = {"waypoints": [{"pose": w} for w in waypoints], "limits": {"feed": 0.02}, "sample_period": 5e-4}
    j = http_post(server, "/v1/plan", body)
    assert len(p.t) >= 10000, f"only {len(p.t)} samples"
    assert len(p.t) == j["sample_count"] and p.duration == j["duration"]
    js = j["samples"]
    same(p.t, [s["t"] for s in js], "t")
    for k in ("pose", "velocity", "acceleration", "slider_position", "slider_velocity", "slider_acceleration", "force"):
        same(getattr(p, k), [s[k] for s in js], k)
    assert p.checks["ok"] == j["checks"]["ok"] and p.timing == j["timing"]
    assert len(p.trajectory["pieces"]) == len(j["trajectory"]["pieces"])
    assert lean.pose is None and lean.velocity is None
    same(lean.force, p.force, "force without the pose state")


# A program of four and a half minutes: a 50 mm square and its diagonal at 1 mm/s (F60).
LONG_PROGRAM = "G21 G90\nG1 X50 F60\nG1 Y50\nG1 X0\nG1 Y0\nG1 X50 Y50\nM2\n"
LONG_PATH_M = 0.2 + 0.05 * math.sqrt(2)


def sample_count(duration, period):
    """Every period from 0 below the end (1e-9 periods of slack), then the end."""
    return math.ceil(duration / period - 1e-9) + 1


def peak_rss_kib(pid):
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            if line.startswith("VmHWM:"):
                return int(line.split()[1])
    raise AssertionError("no VmHWM in /proc/PID/status")


def test_a_long_program_streams_at_1_ms_over_grpc_and_http_with_bounded_server_memory(make_server):
    s = make_server()
    with hexaslide.Client(s.grpc, timeout=120) as c:
        # The planning alone (the same trajectory and checks: they do not depend on the period).
        coarse = c.plan(gcode=LONG_PROGRAM, sample_period=1.0)
        duration = coarse.duration
        assert LONG_PATH_M / 0.001 < duration < LONG_PATH_M / 0.001 + 5, duration
        n = sample_count(duration, 0.001)
        assert n > 100_000, "more samples than the whole-body cap (limits.max_samples)"
        # A whole answer is refused with the ways out.
        with pytest.raises(urllib.error.HTTPError) as e:
            http_post(s, "/v1/plan", {"gcode": LONG_PROGRAM})
        problem = json.loads(e.value.read())
        assert e.value.code == 413 and problem["field"] == "sample_period"
        assert f"the plan has {n} samples" in problem["detail"], problem["detail"]
        assert "limits.max_samples = 100000" in problem["detail"] and "text/csv" in problem["detail"]
        base = peak_rss_kib(s.proc.pid)
        p = c.plan(gcode=LONG_PROGRAM, include=[])
    assert len(p.t) == n and p.force.shape == (n, 6)
    assert p.t[1000] == 1000 * 0.001 and p.t[-1] == duration
    # The same plan as CSV over HTTP, read in 1 MiB blocks.
    req = urllib.request.Request(
        f"http://{s.http}/v1/plan",
        data=json.dumps({"gcode": LONG_PROGRAM}).encode(),
        headers={"content-type": "application/json", "accept": "text/csv"},
    )
    lines = size = 0
    with urllib.request.urlopen(req, timeout=120) as r:
        assert r.headers["content-type"].startswith("text/csv")
        first = r.readline()
        assert first.startswith(b"t_s,x_m,y_m,z_m,") and first.rstrip().endswith(b",force_6_N")
        size = len(first)
        while True:
            block = r.read(1 << 20)
            if not block:
                break
            lines += block.count(b"\n")
            size += len(block)
    assert lines == n, f"{lines} rows for {n} samples"
    grown_mib = (peak_rss_kib(s.proc.pid) - base) / 1024
    print(f"streamed {n} samples twice ({size / 2**20:.0f} MiB of CSV); server peak RSS grew {grown_mib:.1f} MiB")
    # A whole answer held in memory would be larger than the CSV itself.
    assert size > 150 * 2**20
    assert grown_mib < 48, f"the server's peak RSS grew {grown_mib:.1f} MiB while streaming"


def test_plan_from_gcode_and_waypoint_options(server):
    program = "G21 G90\nG1 X10 F600\nG4 P0.1\nG1 Y10\nM2\n"
    with hexaslide.Client(server.grpc) as c:
        p = c.plan(gcode=program, sample_period=0.01)
        w = c.plan([HOME, {"pose": [0.02, 0, HOME[2], 0, 0, 0], "feed": 0.05, "dwell": 0.1}], sample_period=0.01)
    assert p.duration > 0 and p.blocks, "a G-code plan has blocks"
    assert w.duration > 0.1


def test_gcode_options_work_rotation(server):
    # The default work frame: program +Z against gravity, so G0 Z5 goes up (base -z) 5 mm.
    program = "G21 G0 Z5\nM2\n"
    identity = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
    with hexaslide.Client(server.grpc) as c:
        up = c.plan(gcode=program, sample_period=0.01)
        same_axes = c.plan(gcode=program, gcode_options={"work_rotation": identity}, sample_period=0.01)
        assert abs(up.pose[-1][2] - (HOME[2] - 0.005)) <= 1e-12
        assert abs(same_axes.pose[-1][2] - (HOME[2] + 0.005)) <= 1e-12
        with pytest.raises(hexaslide.InvalidInput) as e:
            c.plan(gcode=program, gcode_options={"work_rotation": [[1, 0, 0], [0, 1, 0]]})
        assert e.value.field == "gcode_options.work_rotation"
        with pytest.raises(hexaslide.Infeasible) as e:
            c.plan(gcode=program, gcode_options={"work_rotation": [[1, 0, 0], [0, 1, 0], [0, 0, -1]]})
        assert e.value.field == "gcode_options.work_rotation" and "left-handed" in str(e.value)


def test_fk_robots_and_robot(server):
    with hexaslide.Client(server.grpc) as c:
        assert "paper" in c.robots()
        robot = c.robot("paper")
        assert robot["name"] == "paper" and len(robot["legs"]) == 6
        e = c.evaluate([HOME])
        fk = c.fk(e.slider_position[0])
        assert np.max(np.abs(fk.pose - np.array(HOME))) < 1e-9 and fk.residual <= 1e-12
        # An inline robot (the robot dict) gives the same numbers as the name.
        inline = c.evaluate([HOME], robot=robot)
        same(inline.force, e.force, "force with the inline robot")


def test_errors_are_typed_exceptions(server):
    with hexaslide.Client(server.grpc) as c:
        with pytest.raises(hexaslide.InvalidInput) as e:
            c.evaluate([HOME], friction_tolerance=-1.0)
        assert e.value.field == "friction_tolerance"
        with pytest.raises(hexaslide.InvalidInput) as e:
            c.evaluate([HOME], include=["reactions", "everything"])
        assert e.value.field == "include[1]"
        with pytest.raises(hexaslide.InvalidInput) as e:
            c.evaluate([[0, 0, 0.9, 0, 0]])
        assert e.value.field == "poses"
        with pytest.raises(hexaslide.NotFound):
            c.evaluate([HOME], robot="nonesuch")
        with pytest.raises(hexaslide.Infeasible) as e:
            c.evaluate([HOME, [0, 0, 3, 0, 0, 0]])
        assert e.value.field == "samples[1].pose"
        # A rejected plan: the violations come with the exception.
        with pytest.raises(hexaslide.Infeasible) as e:
            c.plan(
                [HOME, [0, 0, HOME[2], 0, 0, 0.5]],
                timing="coordinate",
                limits={"velocity": [0.1, 0.1, 0.1, 100, 100, 100], "acceleration": [1, 1, 1, 1000, 1000, 1000]},
                on_violation="reject",
            )
        assert e.value.violations and "worst_value" in e.value.violations[0]
        # Self-locking: the paper machine with 20 times its joint Coulomb coefficients.
        stiff = c.robot("paper")
        stiff["name"] = "stiff"
        for k in ("u_coulomb", "s_coulomb"):
            stiff["friction"][k] *= 20
        with pytest.raises(hexaslide.SelfLocking) as e:
            c.evaluate([HOME, [0.01, 0, HOME[2], 0, 0, 0]], [[0] * 6, [0.3, 0.2, 0.1, 1, -1, 0.5]], robot=stiff)
        assert isinstance(e.value, hexaslide.Infeasible)
        assert 0 < e.value.scale < 1 and e.value.joints
    with hexaslide.Client(server.grpc, timeout=1e-4) as c:
        poses, vel, acc = random_states(20000, 3)
        with pytest.raises(hexaslide.Timeout):
            c.evaluate(poses, vel, acc)
    with hexaslide.Client("127.0.0.1:1", timeout=2) as c:
        with pytest.raises(hexaslide.Unavailable):
            c.robots()


def test_too_large_overloaded_and_rate_limited(make_server):
    small = make_server({"HEXASLIDE_MAX_SAMPLES": "100", "HEXASLIDE_MAX_STREAM_SAMPLES": "500"})
    with hexaslide.Client(small.grpc) as c:
        with pytest.raises(hexaslide.TooLarge) as e:
            c.evaluate(np.tile(HOME, (101, 1)))
        assert "100" in str(e.value)
        # The plan streams underneath: only the streamed answer's own cap applies.
        assert len(c.plan([HOME, [0.05, 0, HOME[2], 0, 0, 0]], sample_period=5e-4).t) > 100
        with pytest.raises(hexaslide.TooLarge) as e:
            c.plan([HOME, [0.05, 0, HOME[2], 0, 0, 0]], sample_period=1e-4)
        assert e.value.field == "sample_period"
        assert "limits.max_stream_samples = 500" in str(e.value), str(e.value)
    busy = make_server({"HEXASLIDE_WORKERS": "1", "HEXASLIDE_MAX_PENDING": "1"})
    poses, vel, acc = random_states(20000, 4)
    errors = []

    def hammer():
        with hexaslide.Client(busy.grpc) as c:
            for _ in range(3):
                try:
                    c.evaluate(poses, vel, acc, link_model="exact")
                except hexaslide.HexaslideError as e:
                    errors.append(e)

    threads = [threading.Thread(target=hammer) for _ in range(4)]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    assert errors and all(isinstance(e, hexaslide.Overloaded) for e in errors), errors
    limited = make_server({"HEXASLIDE_RATE_PER_S": "0.2", "HEXASLIDE_BURST": "1"})
    with hexaslide.Client(limited.grpc) as c:
        c.robots()
        with pytest.raises(hexaslide.RateLimited) as e:
            c.robots()
        assert isinstance(e.value, hexaslide.Overloaded) and e.value.retry_after > 0


def test_tokens_unauthenticated_and_permission_denied(make_server, tmp_path):
    from conftest import BIN

    entries, secrets = [], {}
    for name, scope in (("cam", "compute,robots"), ("viewer", "robots")):
        out = subprocess.run([BIN, "token", "--name", name, "--scope", scope], capture_output=True, text=True, check=True)
        entries.append(out.stdout)
        secrets[name] = out.stderr.strip().split("secret: ")[1]
    tokens = tmp_path / "tokens.toml"
    tokens.write_text("\n".join(entries))
    s = make_server({"HEXASLIDE_TOKENS_FILE": str(tokens)})
    with hexaslide.Client(s.grpc) as c:
        with pytest.raises(hexaslide.Unauthenticated):
            c.robots()
    with hexaslide.Client(s.grpc, token="hxs_not_a_token") as c:
        with pytest.raises(hexaslide.Unauthenticated):
            c.robots()
    with hexaslide.Client(s.grpc, token=secrets["viewer"]) as c:
        assert "paper" in c.robots()
        with pytest.raises(hexaslide.PermissionDenied) as e:
            c.evaluate([HOME])
        assert secrets["viewer"] not in str(e.value)
    with hexaslide.Client(s.grpc, token=secrets["cam"]) as c:
        assert c.evaluate([HOME], include=[]).force.shape == (1, 6)


def test_the_example_writes_the_csv(server, tmp_path):
    out = tmp_path / "square.csv"
    example = pathlib.Path(__file__).resolve().parents[1] / "examples" / "plan_to_csv.py"
    r = subprocess.run([sys.executable, str(example), server.grpc, str(out)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    rows = out.read_text().splitlines()
    assert rows[0].startswith("t,slider_position_1") and len(rows) > 10
