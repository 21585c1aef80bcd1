"""fig4's best margin plan with its push's start re-timed, across the neighbourhood
(bench/results/simulation.md, "The push's start (measured)").

    .venv/bin/python examples/sim_push_start.py                                   # the plan as planned
    .venv/bin/python examples/sim_push_start.py --brake-ramp 0.02 [--brake-sdd 2]   # (b) a jerk-limited brake
    .venv/bin/python examples/sim_push_start.py --push-f0 50 --push-ramp 0.01       # (a) a ramped force cap
    .venv/bin/python examples/sim_push_start.py --deflection                      # deflection-aware commands
    .venv/bin/python examples/sim_push_start.py --deflection --phase --period 5e-4  # and the time-scaling: 8/8
    ... [--period 5e-4] [--settings 1 5]

The plan: paper_pr fig4, consistent mode, margin_fmax 100 N, margin_delta_C 0.05,
margin_fmin_A 3 N (codegen.simulate.plan_case), played open loop with the feed-forward
within those margins; prints the plan's duration, how far its samples leave the generated
bounds, and one markdown row per setting of codegen.simulate.neighbourhood() (about 10 s
a setting at 1 kHz commands, 15 s at 2 kHz).  Writes no file.
"""

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path[:0] = [str(ROOT)]
from codegen.api import api  # noqa: E402
from codegen import simulate as sim  # noqa: E402

MARGINS = dict(mode="consistent", f_max=100.0, delta={"C": 0.05}, f_min={"A": 3.0})
FF = {"f_min": {"A": 3.0}, "delta": {"C": 0.05}}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--brake-ramp", type=float, default=0.0, help="s: the brake's s'' ramp (0: none)")
    ap.add_argument("--brake-sdd", type=float, default=np.inf, help="rad/s^2: the brake's s'' at most this")
    ap.add_argument("--push-f0", type=float, default=0.0, help="N: the force cap at the rest (0: none)")
    ap.add_argument("--push-ramp", type=float, default=0.05, help="rad: the cap rises to 100 N over this")
    ap.add_argument("--period", type=float, default=1e-3, help="s: the command period")
    ap.add_argument("--settings", type=int, nargs="*", default=list(range(8)))
    ap.add_argument(
        "--deflection",
        action="store_true",
        help="deflection-aware commands (Controller(deflection=True); docs/simulation.md)",
    )
    ap.add_argument(
        "--phase", action="store_true", help="the time-scaling feedback (Controller('phase')) over the whole plan"
    )
    ap.add_argument("--rate-min", type=float, default=0.5, help="with --phase: the plan clock's least rate")
    ap.add_argument("--mode", choices=("consistent", "paper"), default="consistent", help="the planner's mode")
    ap.add_argument("--time-constant", type=float, default=0.05, help="with --phase: its time constant (s)")
    a = ap.parse_args(argv)
    f, gen = ROOT / "scenes" / "paper_pr.toml", ROOT / "generated" / "paper_pr"
    plan, info = sim.plan_case(
        f,
        "fig4",
        generated=gen,
        period=a.period,
        brake_ramp=a.brake_ramp,
        brake_sdd=a.brake_sdd,
        push_f0=a.push_f0,
        push_ramp=a.push_ramp,
        **dict(MARGINS, mode=a.mode),
    )
    lib = api.load(gen)
    viol = sim.bounds_violation(lib, info["params"], a.mode, plan.s, plan.sd, plan.sdd)
    line = f"duration {info['duration']:.4f} s"
    if "retime" in info:
        ri = info["retime"]
        line += (
            f" (as planned {info['plan_duration']:.4f} s), re-timed from t = {ri['t0']:.4f} to {ri['t1']:.4f} s: "
            f"samples outside the bounds there by at most {info['bounds_violation_retimed']:.2g}"
        )
    print(line + f"; the whole plan's samples by at most {viol.max():.2g} rad/s^2", flush=True)
    print("| setting | verdict | s_end | max slip C (mm, at t) | max gap A / B / C (mm) | reasons |")
    print("|---|---|---|---|---|---|")
    ctl = sim.Controller(
        "phase" if a.phase else "open",
        time_constant=a.time_constant,
        rate_min=a.rate_min,
        feedforward=True,
        ff_margins=FF,
        deflection=a.deflection,
    )
    n = 0
    for i, st, r, wall in sim.sweep(f, plan, info["scene_params"], ctl, a.settings):
        n += r.passed
        k = int(np.argmax(np.abs(r.slip["C"])))
        gaps = " / ".join(f"{1e3 * np.abs(r.gap[c]).max():.2f}" for c in ("A", "B", "C"))
        print(
            f"| {i}: {sim.label(st)} | {'PASS' if r.passed else 'FAIL'} | {r.final['s']:.3f} | "
            f"{1e3 * abs(r.slip['C'][k]):.1f} at {r.t[k]:.3f} | {gaps} | {'; '.join(r.reasons) or '-'} |"
            f" <!-- {wall:.0f} s -->",
            flush=True,
        )
    print(f"passes: {n}/{len(a.settings)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
