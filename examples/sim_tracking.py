"""Other plans under sim.tracking_controller, commands at 2 kHz, across the neighbourhood
(bench/results/simulation.md, "The tracking controller (measured)"): the negative
controls, fig3's margin plan, the RR arm and fig4 in paper mode.

    .venv/bin/python examples/sim_tracking.py                  # every plan below (about 12 minutes)
    .venv/bin/python examples/sim_tracking.py fig4-zero fig4-direct [--settings 0 3] [--period 1e-3]

Plans: fig4-zero (consistent, zero margin), fig4-direct (quintic rest to rest in the paper-mode
plan's duration and in 3 times it), fig3 (PR, paper mode: Theta 1, zero margin, Theta 1
compressed by 1.5), rr (RR fig3: Theta 1, zero margin), rr-fig4 (RR fig4 with fig4's margins),
fig4-paper (paper mode with fig4's margins: 100 N cap, 0.05 at C, 3 N at A).  The RR arm's
settings are the neighbourhood of its base gains (kp_revolute 4e4, as its tests use).  Prints a line per rollout and the passes per plan;
writes no file.  fig4's own acceptance run is examples/sim_push_start.py --deflection --phase.
"""

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path[:0] = [str(ROOT), str(ROOT / "tests")]
from codegen import simulate as sim  # noqa: E402
import sim_plans  # noqa: E402  (the negative controls' plans, as the tests build them)

PLANS = ("fig4-zero", "fig4-direct", "fig3", "rr", "rr-fig4", "fig4-paper")
FIG4 = dict(mode="consistent", f_max=100.0, delta={"C": 0.05}, f_min={"A": 3.0})  # fig4's margins
FIG4_FF = {"f_min": {"A": 3.0}, "delta": {"C": 0.05}}
BASE = {"paper_pr": sim.Settings(), "paper_rr": sim.Settings(kp_revolute=4e4)}  # the RR arm's 1.2 m links


def plans(which, period):
    pr, rr = ROOT / "scenes" / "paper_pr.toml", ROOT / "scenes" / "paper_rr.toml"
    P = sim_plans.planner("paper_pr")
    if which == "fig4-zero":
        z, zi = P.plan(1, mode="consistent", period=period)
        return [("fig4 consistent, zero margin", pr, z, zi, None)]
    if which == "fig4-direct":
        f4, fi4 = P.plan(1, mode="paper", period=period)
        return [
            (f"fig4 pushed forward directly ({T:.3f} s)", pr, P.direct(1, T, period=period), fi4, None)
            for T in (f4.duration, 3 * f4.duration)
        ]
    if which == "fig3":
        m, mi = P.plan(0, mode="paper", overrides=dict(Theta=1.0), period=period)
        z, zi = P.plan(0, mode="paper", period=period)
        return [
            ("PR fig3 Theta 1", pr, m, mi, None),
            ("PR fig3 zero margin", pr, z, zi, None),
            (
                "PR fig3 Theta 1 compressed x1.5",
                pr,
                P.compressed(0, m, 1.5, period=period, params=P.case(0)[0]),
                mi,
                None,
            ),
        ]
    if which == "rr":
        R = sim_plans.planner("paper_rr")
        m, mi = R.plan(0, mode="paper", overrides=dict(Theta=1.0), period=period)
        z, zi = R.plan(0, mode="paper", period=period)
        return [("RR fig3 Theta 1", rr, m, mi, None), ("RR fig3 zero margin", rr, z, zi, None)]
    if which == "rr-fig4":
        pl, info = sim.plan_case(rr, "fig4", generated=ROOT / "generated" / "paper_rr", period=period, **FIG4)
        return [("RR fig4 with fig4's margins", rr, pl, info, FIG4_FF)]
    pl, info = sim.plan_case(
        pr, "fig4", generated=ROOT / "generated" / "paper_pr", period=period, **dict(FIG4, mode="paper")
    )
    return [("fig4 paper mode with fig4's margins", pr, pl, info, FIG4_FF)]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("plans", nargs="*", help=f"of {', '.join(PLANS)} (default: all)")
    ap.add_argument("--period", type=float, default=5e-4, help="s: the command period")
    ap.add_argument("--settings", type=int, nargs="*", default=list(range(8)))
    a = ap.parse_args(argv)
    bad = [p for p in a.plans if p not in PLANS]
    if bad:
        ap.error(f"unknown plan {bad[0]!r}: one of {', '.join(PLANS)}")
    for which in a.plans or PLANS:
        for name, f, plan, info, ff in plans(which, a.period):
            n = 0
            for i, st, r, wall in sim.sweep(
                f, plan, info["scene_params"], sim.tracking_controller(ff), a.settings, base=BASE[Path(f).stem]
            ):
                n += r.passed
                gaps = " / ".join(f"{1e3 * np.abs(r.gap[c]).max():.2f}" for c in sorted(r.gap))
                print(
                    f"{name} | {i}: {sim.label(st)} | {'PASS' if r.passed else 'FAIL'} | s_end {r.final['s']:.3f} | "
                    f"slip C {1e3 * np.abs(r.slip['C']).max():.2f} | gaps {gaps} | {'; '.join(r.reasons) or '-'}"
                    f" ({wall:.0f} s)",
                    flush=True,
                )
            print(f"== {name}: {n}/{len(a.settings)}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
