"""A free arm (no contacts, issue 24 item 4a) against toppra: tests/test_free_arm_toppra.py's 2R, 3R
and PRR arms on their two joint paths each (velocity, acceleration and torque limits), cc_plan's
rest-to-rest duration and wall time (paper mode, dt 1e-3) beside toppra's at 2000 and 4000
segments and their extrapolation (2 T_4000 - T_2000), and the bounds' cost per call (vectorised,
20,000 random (s, s_dot), best of 5). Printed figures, not a test:
`.venv/bin/python bench/bench_free_arm.py`. Also written to build/bench/free_arm.txt.
"""

import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))
import contactgen  # noqa: E402
import test_free_arm_toppra as T  # noqa: E402

OUT = ROOT / "build" / "bench"
LINES = []


def say(text):
    print(text, flush=True)
    LINES.append(text)


def per_call(sc, p, n=20000, reps=5):
    rng = np.random.default_rng(0)
    s, sd = rng.uniform(0.0, 1.0, n), rng.uniform(0.0, 3.0, n)
    best = np.inf
    for _ in range(reps):
        t0 = time.perf_counter()
        sc.bounds(s, sd, mode="paper", params=p, check=False)
        best = min(best, time.perf_counter() - t0)
    return best / n


def main():
    say("free arm: cc_plan vs toppra (paper mode, dt 1e-3): duration s (wall s); bounds per call")
    with tempfile.TemporaryDirectory() as d:
        for name in T.ARMS:
            f = Path(d) / f"{name}.toml"
            f.write_text(T.scene_text(name))
            sc = contactgen.build(f, cache_dir=Path(d) / "cache")
            for k in range(len(T.ARMS[name]["paths"])):
                p = T.path_params(sc, name, k)
                t0 = time.perf_counter()
                plan = sc.plan((0.0, 0.0), (1.0, 0.0), params=p, mode="paper", dt=1e-3)
                t1 = time.perf_counter()
                tt = [T.toppra_duration(name, k, n)[0] for n in (2000, 4000)]
                t2 = time.perf_counter()
                ex = 2 * tt[1] - tt[0]
                say(
                    f"  {name} path {k}: cc_plan {plan.duration:.6f} ({t1 - t0:.3f})   toppra {tt[0]:.6f}, "
                    f"{tt[1]:.6f} -> {ex:.6f} ({t2 - t1:.3f})   rel diff {plan.duration / ex - 1:+.1e}   "
                    f"bounds {per_call(sc, p) * 1e9:.0f} ns/call"
                )
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / "free_arm.txt").write_text("\n".join(LINES) + "\n")


if __name__ == "__main__":
    main()
