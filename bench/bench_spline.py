"""The cost of a path given as data (issue 24 item 2): scenes/block_waypoints.toml's spline path
against the same scene with an expression path of the same shape (theta = 0.2 + 0.5 s,
x = -0.1 s + l cos theta - w sin theta: the waypoints are this curve's values at the knots), on
the host in double:

* a plan from rest at s = 0 to rest at s = 1 (cc_plan through contactgen.Scene.plan, dt = 1e-3):
  the CPU time of REPS plans each (the two interleaved; min and median), its duration and knots;
* the s'' bounds (NAME_vec_bounds: one C loop) over 20,000 phase points: CPU ns per call (min of 5);
* the generated kinematics kernel's size (lines of NAME_k_kin).

    .venv/bin/python bench/bench_spline.py [REPS]

Run from the repository root (generates the expression scene into build/bench_spline/).
"""

import math
import re
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
from codegen.api import api  # noqa: E402

OUT = ROOT / "build" / "bench_spline"
EXPR_PATH = """[path]
s = "theta"
range = ["0.2", "0.7"]
sdd_bound = "Theta/2"  # |theta''| <= Theta/2: |s''| <= Theta of the waypoint path (theta = 0.2 + 0.5 s)
branch = { arm = { q2 = 1.5 } }

[path.given]
x = "-0.2*(s - 0.2) + l*cos(s) - w*sin(s)"
"""


def expression_scene():
    """block_waypoints with [path] as expressions: s = theta in [0.2, 0.7] (the waypoints' theta is
    0.2 + 0.5 s on s in [0, 1]: the same curve, traversed by theta instead of s)."""
    text = (ROOT / "scenes" / "block_waypoints.toml").read_text()
    text = text.replace('name = "block_waypoints"', 'name = "block_expr"')
    text = re.sub(r"\[path\].*?(?=\n\[\[case\]\])", EXPR_PATH, text, flags=re.S)
    text = text.replace("start = [0.0, 0]\ngoal = [1.0, 0]", "start = [0.2, 0]\ngoal = [0.7, 0]")
    OUT.mkdir(parents=True, exist_ok=True)
    f = OUT / "block_expr.toml"
    f.write_text(text)
    api.generate(f, OUT)
    return api.load(OUT / "block_expr", cache_dir=OUT / "cache")


def kin_lines(directory, name):
    c = (Path(directory) / f"{name}.c").read_text()
    body = c.split(f"static int {name}_k_kin(")[1].split("\n}\n")[0]
    return body.count("\n")


def plan_once(S, start, goal):
    t0 = time.process_time()  # CPU time: the machine is shared
    plan = S.plan(start, goal, dt=1e-3)
    return time.process_time() - t0, plan


def bounds_cost(S, start, goal, n=20000):
    rng = np.random.default_rng(1)
    s = rng.uniform(start, goal, n)
    sd = rng.uniform(0.0, 1.0, n)
    S.bounds(s[:100], sd[:100])
    best = math.inf
    for _ in range(5):
        t0 = time.process_time()
        b = S.bounds(s, sd, check=False)
        best = min(best, (time.process_time() - t0) / n)
    return best, int(np.sum(b.status == 0))


def main():
    reps = int(sys.argv[1]) if len(sys.argv) > 1 else 15
    spline = api.load(ROOT / "generated" / "block_waypoints", cache_dir=OUT / "cache")
    expr = expression_scene()
    rows = [
        ("spline (waypoints)", spline, 0.0, 1.0, ROOT / "generated" / "block_waypoints"),
        ("expression", expr, 0.2, 0.7, OUT / "block_expr"),
    ]
    times = {label: [] for label, *_ in rows}
    plans = {}
    for _ in range(reps):  # interleaved, so that both see the same machine
        for label, S, a, b, _ in rows:
            t, plans[label] = plan_once(S, a, b)
            times[label].append(t)
    print(
        f"{'path':<20} {'plan CPU ms (min, median)':>26} {'duration (s)':>13} {'knots':>6} "
        f"{'bounds (ns/call, min)':>22} {'OK of 20000':>11} {'k_kin lines':>12}"
    )
    for label, S, a, b, d in rows:
        per, ok = bounds_cost(S, a, b)
        ts, plan = times[label], plans[label]
        print(
            f"{label:<20} {1e3 * min(ts):>12.2f} {1e3 * statistics.median(ts):>13.2f} {plan.duration:>13.6f} "
            f"{plan.n_knots:>6} {1e9 * per:>22.0f} {ok:>11} {kin_lines(d, S.name):>12}"
        )


if __name__ == "__main__":
    main()
