"""Plans a square in the XY plane on the paper machine and writes the samples to CSV.

    python examples/plan_to_csv.py [TARGET] [OUT.csv]

TARGET defaults to 127.0.0.1:50051 (start the service with `hexaslide serve`).
"""

import csv
import sys

import hexaslide


def main() -> None:
    target = sys.argv[1] if len(sys.argv) > 1 else "127.0.0.1:50051"
    out = sys.argv[2] if len(sys.argv) > 2 else "square.csv"
    z = 0.930172230640337
    corners = [(0, 0), (0.05, 0), (0.05, 0.05), (0, 0.05), (0, 0)]
    waypoints = [{"pose": [x, y, z, 0, 0, 0], "feed": 0.1} for x, y in corners]
    waypoints[0].pop("feed")  # no feed on the first waypoint
    with hexaslide.Client(target) as client:
        plan = client.plan(waypoints, sample_period=0.002)
    print(f"{len(plan.t)} samples over {plan.duration:.3f} s, ok: {plan.checks['ok']}")
    with open(out, "w", newline="") as f:
        w = csv.writer(f)
        legs = range(1, 7)
        w.writerow(["t"] + [f"slider_position_{i}" for i in legs] + [f"force_{i}" for i in legs])
        for k in range(len(plan.t)):
            # float(): plain numbers (numpy 2's repr of a scalar is "np.float64(...)"); repr of a
            # float is the shortest text that reads back to the same number.
            row = [plan.t[k], *plan.slider_position[k], *plan.force[k]]
            w.writerow([repr(float(x)) for x in row])
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
