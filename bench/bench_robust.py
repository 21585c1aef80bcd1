"""Robust bounds' cost and the robust plans' time penalty (printed figures, not a test): `make bench`.

The box of issue 22 around each of paper_pr's cases (fig3, fig4): friction x[0.8, 1.2] at each
contact, mass x[0.9, 1.1], w, l, h, d +-1 mm (codegen/api/robust.py, docs/robust.md).

- cost per call, host: cc_robust_bounds_vec over 20,000 phase points inside the box's range (20 %
  at rest), median of 5 runs, for 1 set (the nominal prepared bounds through the same loop), the
  reduced corners (64 sets) and all 2^8 corners (256); the ratio to the nominal;
- each case's plan (cc_plan, dt = 1 ms) with the nominal and with the robust bounds, both modes:
  durations, the time penalty, and the planning wall time.

Aim (issue 22): robust bounds at most twice the nominal bounds' cost per prepared call.
"""

import statistics
import sys
import time
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))

import cload  # noqa: E402
from contactgen.api import api  # noqa: E402
from contactgen.api import robust as rb  # noqa: E402

SCENE_FILE = ROOT / "scenes" / "paper_pr.toml"
BOX = {
    "friction_A": "x[0.8, 1.2]",
    "friction_B": "x[0.8, 1.2]",
    "friction_C": "x[0.8, 1.2]",
    "m": "x[0.9, 1.1]",
    "w": "+-0.001",
    "l": "+-0.001",
    "h": "+-0.001",
    "d": "+-0.001",
}
N_PTS, RUNS = 20_000, 5


def per_call(rob, s, sd):
    rob.bounds(s[:100], sd[:100], check=False)
    ts = []
    for _ in range(RUNS):
        t0 = time.perf_counter()
        rob.bounds(s, sd, check=False)
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts) / s.size


def cost_rows(sc):
    rows = []
    for case in (0, 1):
        c = sc.case(case)
        for mode in ("paper", "consistent"):
            sets = {
                "nominal (1 set)": rb.Robust(sc, [sc.param_dict(c.params)], mode),
                "reduced corners": sc.robust(BOX, params=c.params, mode=mode, scene_file=SCENE_FILE),
                "all 2^8 corners": sc.robust(BOX, params=c.params, mode=mode, scene_file=SCENE_FILE, reduce=False),
            }
            a, b = sets["reduced corners"].s_range
            rng = np.random.default_rng(case)
            s, sd = rng.uniform(a, b, N_PTS), rng.uniform(-2.0 if mode == "consistent" else 0.0, 2.0, N_PTS)
            sd[::5] = 0.0
            base = per_call(sets["nominal (1 set)"], s, sd)
            for label, rob in sets.items():
                t = per_call(rob, s, sd) if rob.K > 1 else base
                rows.append((("fig3", "fig4")[case], mode, label, rob.K, t, t / base))
    return rows


def plan_rows(sc):
    rows = []
    for case in (0, 1):
        c = sc.case(case)
        for mode in ("paper", "consistent"):
            rob = sc.robust(BOX, params=c.params, mode=mode, scene_file=SCENE_FILE)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", api.PaperModeWarning)
                nom = sc.plan(c.start, c.goal, params=c.params, mode=mode, check=False)
                t0 = time.perf_counter()
                pl = sc.plan(c.start, c.goal, params=c.params, mode=mode, robust=rob, check=False)
                wall = time.perf_counter() - t0
            rows.append((case, mode, nom.duration, pl, wall))
    return rows


def main():
    sc = api.load(cload.GENERATED / "paper_pr", cache_dir=cload.BUILD)
    print(f"Robust bounds per call (host, {N_PTS:,} points, median of {RUNS}); box: {BOX}")
    print(f"  {'case':7s} {'mode':11s} {'sets':16s} {'K':>4s} {'us/call':>9s} {'x nominal':>10s}")
    worst = 0.0
    for case, mode, label, K, t, ratio in cost_rows(sc):
        print(f"  {case:7s} {mode:11s} {label:16s} {K:4d} {1e6 * t:9.3f} {ratio:10.1f}")
        if label == "reduced corners":
            worst = max(worst, ratio)
    print(
        f"  aim: robust at most 2 x nominal per call: {'met' if worst <= 2 else 'NOT met'} "
        f"(reduced corners: up to {worst:.1f} x)"
    )
    print("Robust plans (cc_plan, dt = 1 ms): duration against the nominal plan's")
    names = {0: "fig3", 1: "fig4"}
    for case, mode, nom, pl, wall in plan_rows(sc):
        if pl.ok:
            print(
                f"  {names[case]:5s} {mode:11s} nominal {nom:.4f} s, robust {pl.duration:.4f} s "
                f"(+{100 * (pl.duration / nom - 1):.1f} %), planned in {wall:.2f} s"
            )
        else:
            print(f"  {names[case]:5s} {mode:11s} nominal {nom:.4f} s, robust: no plan ({pl.message})")


if __name__ == "__main__":
    main()
