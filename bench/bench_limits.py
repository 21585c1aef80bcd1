"""The robot's own limits (issue 24): what the torque rows cost and what they change. Printed
figures, not a test: `.venv/bin/python bench/bench_limits.py` (after `make generate`).

  * the bounds' cost: paper_pr_torque (the contact force at C coupled to the joints' force and
    torque rows: an LP over C's cone and s'', runtime/cc_limits.c) against paper_pr (the cone's
    facets alone), per call through the vectorised API, 20,000 random (s, s_dot) in each mode,
    median and best of 5 repetitions; and paper_pr_torque with limits that never bind (1e9);
  * the plans: fig3 and fig4 in consistent mode at dt 1e-3, duration and wall time, paper_pr
    against paper_pr_torque with its limits.

  * toppra (tests/test_limits_toppra.py's constraints): the acceleration-limited PR and RR arms,
    two paths each, cc_plan's duration and wall time against toppra's at 2000 and 4000 segments
    and its extrapolation (2 T_4000 - T_2000); the same for the velocity-limited arms
    (test_limits_toppra.VEL_ARMS: toppra's JointVelocityConstraint).
Also written to build/bench/limits.txt.
"""

import statistics
import sys
import time
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
import contactgen  # noqa: E402

OUT = ROOT / "build" / "bench"
REPS = 5
N = 20000
LINES = []


def say(text):
    print(text, flush=True)
    LINES.append(text)


def per_call(sc, s, sd, mode, params):
    times = []
    for _ in range(REPS):
        t0 = time.perf_counter()
        sc.bounds(s, sd, mode=mode, params=params, check=False)
        times.append((time.perf_counter() - t0) / len(s) * 1e6)
    return statistics.median(times), min(times)


def main():
    warnings.simplefilter("ignore")
    cache = ROOT / "build" / "bench" / "cache"
    lim = contactgen.load(ROOT / "generated" / "paper_pr_torque", cache_dir=cache)
    base = contactgen.load(ROOT / "generated" / "paper_pr", cache_dir=cache)
    c, cb = lim.case("fig4"), base.case("fig4")
    loose = lim.params(h=c.params.h, f1max=1e9, t2max=1e9)
    a, b = base.range(cb.params)
    rng = np.random.default_rng(0)
    s = rng.uniform(a, b, N)
    sd = rng.uniform(-1.5, 1.5, N)
    sd[: N // 10] = 0.0
    say(f"bounds per call (us, median / best of {REPS}, {N} points, fig4's parameters):")
    for mode in ("paper", "consistent"):
        m0 = per_call(base, s, sd, mode, cb.params)
        m1 = per_call(lim, s, sd, mode, c.params)
        m2 = per_call(lim, s, sd, mode, loose)
        say(
            f"  {mode:10s} paper_pr {m0[0]:.2f} / {m0[1]:.2f}   paper_pr_torque {m1[0]:.2f} / {m1[1]:.2f} "
            f"(x{m1[0] / m0[0]:.1f})   limits 1e9 {m2[0]:.2f} / {m2[1]:.2f}"
        )
    say("plans (consistent, dt 1e-3): duration s (wall s)")
    for name in ("fig3", "fig4"):
        c, cb = lim.case(name), base.case(name)
        t0 = time.perf_counter()
        p0 = base.plan(cb.start, cb.goal, params=cb.params, mode="consistent")
        t1 = time.perf_counter()
        p1 = lim.plan(c.start, c.goal, params=c.params, mode="consistent")
        t2 = time.perf_counter()
        say(
            f"  {name}: paper_pr {p0.duration:.6f} ({t1 - t0:.3f})   paper_pr_torque {p1.duration:.6f} "
            f"({t2 - t1:.3f})   +{100 * (p1.duration / p0.duration - 1):.1f}%"
        )
    toppra_table()
    velocity_table()
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / "limits.txt").write_text("\n".join(LINES) + "\n")


def toppra_table():
    import tempfile

    sys.path.insert(0, str(ROOT / "tests"))
    import test_limits_toppra as T

    say("toppra vs cc_plan (paper mode, dt 1e-3, acceleration limits): duration s (wall s)")
    with tempfile.TemporaryDirectory() as d:
        for name, (old, new, amax) in T.ARMS.items():
            f = Path(d) / f"{name}_amax.toml"
            f.write_text(
                (ROOT / "scenes" / f"{name}.toml")
                .read_text()
                .replace(old, new)
                .replace(f'name = "{name}"', f'name = "{name}_amax"')
            )
            sc = contactgen.build(f, cache_dir=Path(d) / "cache")
            for h, start in T.PATHS:
                p = sc.params(h=h * float(sc.params().l))
                t0 = time.perf_counter()
                plan = sc.plan((start, 0.0), (float(np.pi / 2), 0.0), params=p, mode="paper", dt=1e-3)
                t1 = time.perf_counter()
                tt = [T.toppra_duration(sc, p, start, float(np.pi / 2), amax, float(p.Theta), n) for n in (2000, 4000)]
                t2 = time.perf_counter()
                ex = 2 * tt[1] - tt[0]
                say(
                    f"  {name} h={h}l from {start}: cc_plan {plan.duration:.6f} ({t1 - t0:.3f})   toppra "
                    f"{tt[0]:.6f}, {tt[1]:.6f} -> {ex:.6f} ({t2 - t1:.3f})   rel diff {plan.duration / ex - 1:+.1e}"
                )


def velocity_table():
    import tempfile

    sys.path.insert(0, str(ROOT / "tests"))
    import test_limits_toppra as T

    say("toppra vs cc_plan (paper mode, dt 1e-3, velocity limits): duration s (wall s)")
    with tempfile.TemporaryDirectory() as d:
        for key, (name, new, vmax) in T.VEL_ARMS.items():
            f = Path(d) / f"vmax_{key}.toml"
            text = (ROOT / "scenes" / f"{name}.toml").read_text()
            f.write_text(text.replace(T.ARMS[name][0], new).replace(f'name = "{name}"', f'name = "vmax_{key}"'))
            sc = contactgen.build(f, cache_dir=Path(d) / "cache")
            for h, start in T.PATHS:
                p = sc.params(h=h * float(sc.params().l))
                goal = float(np.pi / 2)
                t0 = time.perf_counter()
                plan = sc.plan((start, 0.0), (goal, 0.0), params=p, mode="paper", dt=1e-3)
                t1 = time.perf_counter()
                tt = [T.toppra_duration(sc, p, start, goal, None, float(p.Theta), n, vmax=vmax) for n in (2000, 4000)]
                t2 = time.perf_counter()
                ex = 2 * tt[1] - tt[0]
                say(
                    f"  {key} vmax={vmax} h={h}l from {start}: cc_plan {plan.duration:.6f} ({t1 - t0:.3f})   toppra "
                    f"{tt[0]:.6f}, {tt[1]:.6f} -> {ex:.6f} ({t2 - t1:.3f})   rel diff {plan.duration / ex - 1:+.1e}"
                )


if __name__ == "__main__":
    main()
