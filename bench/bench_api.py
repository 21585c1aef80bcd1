"""Throughput of the Python API's vectorized bounds (printed figures, not a test): `make bench`.

For each scene and mode, in points per second:
- contactgen's Scene.bounds over arrays of 1,000,000 random phase points (one C call;
  the median and the best of 5 runs: the machine is shared, wall times vary);
- a Python loop of single calls: Scene.bounds on one point at a time, and the bare cffi
  call of NAME_bounds (what a hand-written loop over the C does);
- the independent LP reference (tests/reference.py) on 20 points.

Aim (issue 10): at least 1 million points per second from Python.
"""

import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))

import cload  # noqa: E402
import reference as R  # noqa: E402

N_VEC, N_API_LOOP, N_CFFI_LOOP, N_LP = 1_000_000, 5_000, 50_000, 20


def points(sc, n, seed=0):
    a, b = sc.range()
    rng = np.random.default_rng(seed)
    s, sd = rng.uniform(a, b, n), rng.uniform(-3.0, 3.0, n)
    sd[::5] = 0.0  # 20% at rest (the consistent mode's three cone edge sets)
    return s, sd


def rate(n, seconds):
    return n / seconds


def bench(name):
    lib = cload.load(name)
    sc = lib.api
    rows = []
    for mode in ("paper", "consistent"):
        s, sd = points(sc, N_VEC)
        sc.bounds(s[:1000], sd[:1000], mode)  # warm-up
        ts = []
        for _ in range(5):
            t0 = time.perf_counter()
            sc.bounds(s, sd, mode)
            ts.append(time.perf_counter() - t0)
        vec = (rate(N_VEC, statistics.median(ts)), rate(N_VEC, min(ts)))

        t0 = time.perf_counter()
        for i in range(N_API_LOOP):
            sc.bounds(s[i], sd[i], mode)
        api_loop = rate(N_API_LOOP, time.perf_counter() - t0)

        ffi, f, m = lib.ffi, lib.fn("bounds"), lib.modes[mode]
        out, k, p = ffi.new(f"{name}_interval[{lib.MAX_INTERVALS}]"), ffi.new("int *"), lib.default_params()
        sl, sdl = s[:N_CFFI_LOOP].tolist(), sd[:N_CFFI_LOOP].tolist()
        t0 = time.perf_counter()
        for i in range(N_CFFI_LOOP):
            f(p, m, sl[i], sdl[i], out, k)
        cffi_loop = rate(N_CFFI_LOOP, time.perf_counter() - t0)

        data = cload.scene_data(name)
        model = R.Model(data, R.default_values(data))
        a, b = sc.range()
        qf = lib.qfun(p)
        t0 = time.perf_counter()
        for i in range(N_LP):
            R.bounds(R.path_point(model, qf, float(s[i]), a, b), float(sd[i]), mode)
        lp = rate(N_LP, time.perf_counter() - t0)
        rows.append((name, mode, vec, api_loop, cffi_loop, lp))
    return rows


def main():
    print("Vectorized bounds from Python (contactgen.Scene.bounds), points per second")
    print(
        f"  {'scene':10s} {'mode':11s} {'arrays: median / best':>24s} {'loop of API calls':>18s} "
        f"{'loop of cffi calls':>19s} {'LP reference':>13s} {'arrays / LP':>12s}"
    )
    worst = None
    for name, _ in cload.scenes():
        if not cload.available(name):
            print(f"  {name}: no generated C (make generate)")
            continue
        for name_, mode, vec, api_loop, cffi_loop, lp in bench(name):
            worst = vec[0] if worst is None else min(worst, vec[0])
            print(
                f"  {name_:10s} {mode:11s} {vec[0]:11,.0f} / {vec[1]:10,.0f} {api_loop:18,.0f} {cffi_loop:19,.0f} "
                f"{lp:13,.1f} {vec[0] / lp:12,.0f}"
            )
    if worst is not None:
        verdict = "met" if worst >= 1e6 else "NOT met"
        print(f"  slowest vectorized (median): {worst:,.0f} points/s; aim 1,000,000 points/s: {verdict}")


if __name__ == "__main__":
    main()
