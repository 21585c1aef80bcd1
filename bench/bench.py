"""Benchmarks (printed figures, not tests): `make bench`.

In one run:
- generation time per scene (fresh process each, median of 3);
- the compiled C bounds per call: ns (median of 9 runs over 1,000 phase points)
  and callgrind instructions per call (repeatable);
- the independent LP reference (tests/reference.py) per phase point, and the ratio.

Aims (issue 2): generation of the paper's scene under 10 s; the bounds under 250 ns
a call on this machine, at least 10,000 times cheaper than the LP per point.
"""

import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))
PY = sys.executable
SCENES = sorted((ROOT / "scenes").glob("*.toml"))
GLIBC = dict(os.environ, GLIBC_TUNABLES="glibc.cpu.hwcaps=-FMA,-AVX2")


def generation_times(tmp):
    out = {}
    for sf in SCENES:
        ts = []
        for _ in range(3):
            t0 = time.perf_counter()
            subprocess.run(
                [PY, "-m", "codegen", "generate", "--quiet", "--out", str(tmp / "gen"), str(sf)], cwd=ROOT, check=True
            )
            ts.append(time.perf_counter() - t0)
        out[sf.stem] = statistics.median(ts)
    return out


def build_bench(name, tmp):
    exe = tmp / f"bench_{name}"
    runtime = [str(p.relative_to(ROOT)) for p in sorted((ROOT / "runtime").glob("cc_*.c"))]
    subprocess.run(
        [
            "gcc",
            "-std=c99",
            "-O2",
            f"-DSCENE={name}",
            "-include",
            f"generated/{name}/{name}.h",
            "-Iruntime",
            "bench/bench_bounds.c",
            f"generated/{name}/{name}.c",
        ]
        + runtime
        + ["-lm", "-o", str(exe)],
        cwd=ROOT,
        check=True,
    )
    return exe


def c_ns(exe, mode, prep=0):
    r = subprocess.run([str(exe), str(mode), "200", str(prep)], capture_output=True, text=True, check=True)
    return float(r.stdout.split()[0])


def c_instructions(exe, mode, tmp, prep=0):
    if shutil.which("valgrind") is None:
        return None
    out = tmp / "cg.out"
    fn = {0: "run_points", 1: "run_points_prepared", 2: "run_points_cached"}[prep]
    r = subprocess.run(
        [
            "valgrind",
            "--tool=callgrind",
            f"--callgrind-out-file={out}",
            f"--toggle-collect={fn}",
            str(exe),
            str(mode),
            "1",
            str(prep),
        ],
        capture_output=True,
        text=True,
        env=GLIBC,
    )
    for line in r.stderr.splitlines():
        if "Collected" in line:
            return int(line.split()[-1]) / (9 * 1000)  # 9 runs x 1,000 points
    return None


def lp_seconds_per_point(name, npts=40):
    import tomllib

    import numpy as np

    import cload
    import reference as ref

    cs = cload.load(name)
    data = tomllib.loads((ROOT / "scenes" / f"{name}.toml").read_text())
    values = ref.default_values(data)
    model = ref.Model(data, values)
    p = cs.default_params()
    _, s0, s1 = cs.range(p)

    def qfun(s):
        st, q, _, _ = cs.path(p, s)
        if st != 0:
            raise ref.PathDomainError(st)
        return np.asarray(q)

    ts = []
    for i in range(npts):
        s = s0 + (s1 - s0) * (i + 0.5) / npts
        sd = -2.0 + 4.0 * ((i * 7919) % 1000) / 999.0
        t0 = time.perf_counter()
        pp = ref.path_point(model, qfun, s, s0, s1)
        ref.bounds(pp, sd, "paper")
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts)


def main():
    with tempfile.TemporaryDirectory() as t:
        tmp = Path(t)
        print("contactgen benchmarks (one run; medians)\n")
        gen = generation_times(tmp)
        print("Generation time per scene (fresh process, median of 3)")
        for k, v in gen.items():
            print(f"  {k:<12} {v:6.2f} s")
        print(f"  aim: paper_pr under 10 s -> {'met' if gen.get('paper_pr', 99) < 10 else 'NOT met'}\n")

        print("C bounds per call (gcc -O2; 1,000 phase points, s_dot in [-2, 2] with 20% at rest);")
        print("  'prepared': NAME_bounds_prepared on a NAME_prepare'd parameter set, else NAME_bounds")
        print(
            f"  {'scene':<12} {'mode':<11} {'ns/call':>8} {'instr/call':>11} {'prepared':>9} {'instr':>7} "
            f"{'LP ms/pt':>9} {'LP/C':>9}"
        )
        prepared = {}
        for sf in SCENES:
            name = sf.stem
            exe = build_bench(name, tmp)
            try:
                lp = lp_seconds_per_point(name)
            except Exception as exc:  # the reference may not cover a scene; say so
                lp = None
                print(f"  ({name}: LP reference unavailable: {type(exc).__name__}: {exc})")
            for mode, label in ((0, "paper"), (1, "consistent")):
                ns, nsp = c_ns(exe, mode), c_ns(exe, mode, 1)
                ins, insp = c_instructions(exe, mode, tmp), c_instructions(exe, mode, tmp, 1)
                prepared[(name, label)] = insp
                ratio = f"{lp * 1e9 / nsp:9.0f}" if lp else "        -"
                lps = f"{lp * 1e3:9.2f}" if lp else "        -"
                ins_s = f"{ins:11.0f}" if ins else "          -"
                insp_s = f"{insp:7.0f}" if insp else "      -"
                print(f"  {name:<12} {label:<11} {ns:8.1f} {ins_s} {nsp:9.1f} {insp_s} {lps} {ratio}")
        print("\n  aims: under 250 ns a call; LP/C (against the prepared call) at least 10,000;")
        print("  instructions per call (issue 12): at most 1,500 paper mode, 2,000 consistent mode, paper_pr;")
        for label, aim in (("paper", 1500), ("consistent", 2000)):
            got = prepared.get(("paper_pr", label))
            verdict = "-" if got is None else ("met" if got <= aim else "NOT met")
            print(f"    paper_pr {label:<10} prepared {got if got is None else round(got):>6} against {aim}: {verdict}")
        print("  (LP per point: the reference's finite-difference path point and its two LPs, paper mode)")


if __name__ == "__main__":
    main()
