"""Wall time of a tick of the tracking controller through the Python API (contactgen.Tracker,
codegen/api/track.py): `make bench`. Printed figures, not a test.

For the paper's fig3 plan (consistent mode, 1 ms period), in double and in float, the ticks of
a rollout to the plan's end against a world 5% slower, measured 2 ms late with 1 mrad noise
(measurements computed beforehand, so only the controller is timed), in ticks per second:
  * Tracker.tick (a TrackResult per tick: the numbers, flag names, q_r arrays);
  * Tracker.run over the same arrays;
  * the bare cffi call of cc_track_tick on the tracker's own state (no result built): what
    the C and one cffi call cost, the floor of the API's overhead.
Median and best of 7 repetitions (the machine is shared: wall times vary). The C alone is
counted in instructions by bench/bench_track.py. Also written to build/bench/track_api.txt.
"""

import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))
import contactgen  # noqa: E402
from contactgen.api.track import FLAGS  # noqa: E402
from track_ref import plan_eval  # noqa: E402

OUT = ROOT / "build" / "bench"
REPS = 7
LINES = []


def say(s=""):
    print(s)
    LINES.append(s)


def measurements(tk, scale=0.95, latency=2e-3, seed=0):
    K = tk.knots.astype(float)
    n = int(np.ceil(K[-1, 0] / np.sqrt(scale) / 1e-3)) + 100
    now = np.arange(n) * 1e-3
    t = np.maximum(now - latency, 0.0)
    rng = np.random.default_rng(seed)
    s = np.array([plan_eval(K, min(np.sqrt(scale) * ti, K[-1, 0]), np.float64)[0] for ti in t])
    return now, s + 1e-3 * rng.standard_normal(n), t


def timed(fn, n):
    ts = []
    for _ in range(REPS):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return n / statistics.median(ts), n / min(ts)


def bench(name):
    sc = contactgen.load(ROOT / "generated" / name, cache_dir=ROOT / "build" / "bench")
    c = sc.case(0)
    plan = sc.plan(c.start, c.goal, params=c.params)
    tk = contactgen.Tracker(sc, plan, params=c.params)
    now, s, t = measurements(tk)
    n = len(now)
    rows = [(float(a), float(b), float(d)) for a, b, d in zip(s, t, now)]

    def ticks():
        tk.reset()
        for a, b, d in rows:
            tk.tick(a, b, d)

    def run():
        tk.reset()
        tk.run(now, s, t)

    m, lib, ts, out = tk._m, sc.lib, tk._ts, tk._out

    def bare():
        tk.reset()
        m.has_sd = 0
        for a, b, d in rows:
            m.s, m.t = a, b
            lib.cc_track_tick(ts, m, d, out)

    ticks()
    tk.reset()
    r = tk.run(now, s, t)
    done = int(np.argmax(r.flags & FLAGS["DONE"] > 0))
    assert (r.status == 0).all() and done > 0, "the rollout failed"
    say(f"{name} ({sc.real}): {n} ticks (DONE at tick {done}), ticks per second, median (best) of {REPS}:")
    for label, fn in (("Tracker.tick", ticks), ("Tracker.run", run), ("bare cffi cc_track_tick", bare)):
        med, best = timed(fn, n)
        say(f"  {label:<24} {med:>10,.0f}  ({best:,.0f})   {1e6 / med:6.2f} us per tick")


def main():
    for name in ("paper_pr", "paper_pr_f32"):
        bench(name)
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / "track_api.txt").write_text("\n".join(LINES) + "\n")


if __name__ == "__main__":
    main()
