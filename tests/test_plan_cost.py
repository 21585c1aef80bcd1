"""The cost of a cold plan (issue 23 item 1): fig4's retreat search runs a
coarse pass (plans at 4 dt) and then the fine plans around its minimiser
(runtime/cc_phase_plan_retreat.c, retreat_search).  bench/bench_plan.c is built on
the host in float and double and plans fig3 and fig4 in both modes; the
bounds calls must be far below the golden-section search's (float: 60,986
paper, 80,318 consistent before), and the durations those of that search,
which sampled T(t_brake) 21 to 23 times down to a 1e-6 s bracket: its
durations are written below, the reference for a search that takes other
samples (float: T(t_brake) is noisy at ~1e-6 s near its minimum)."""

import shutil
import struct

import bench_plan_host
import pytest


# durations of main 1d8f673 (golden section), host glibc
REF = {
    ("f32", 1, 0): 0.715506136417,
    ("f32", 1, 1): 1.05283045769,
    ("f64", 1, 0): 0.715506803564,
    ("f64", 1, 1): 1.05283335292,
    ("f32", 0, 0): 1.51284360886,
    ("f32", 0, 1): 1.51284360886,
    ("f64", 0, 0): 1.51284188989,
    ("f64", 0, 1): 1.51284188989,
}
# the golden-section search's bounds calls (the same build)
BEFORE = {("f32", 1, 0): 60986, ("f32", 1, 1): 80318, ("f64", 1, 0): 85897, ("f64", 1, 1): 115220}

pytestmark = pytest.mark.skipif(shutil.which("gcc") is None, reason="gcc")


def _plans(tmp_path, prec):
    exe = str(tmp_path / ("bp_" + prec))
    out = bench_plan_host.run(exe, prec)
    plans = {}
    for line in out.splitlines():
        f = line.split()
        if f[0] == "P":
            plans[(prec, int(f[1]), int(f[2]))] = (int(f[3]), int(f[4]), struct.unpack(">d", bytes.fromhex(f[6]))[0])
    return plans


@pytest.mark.parametrize("prec", ["f32", "f64"])
def test_cold_plans_cost_less_with_the_same_durations(tmp_path, prec):
    plans = _plans(tmp_path, prec)
    assert len(plans) == 4
    for key, (st, calls, T) in sorted(plans.items()):
        print(key, st, calls, T, REF[key])
        assert st == 0, key
        # within 1e-6 relative of the golden-section search's duration
        assert abs(T - REF[key]) <= 1e-6 * REF[key], (key, T, REF[key])
    # fig4: the coarse pass and the polish take at most 50 % (float) and 75 %
    # (double: the coarse minimiser of the consistent mode is 1e-4 s off, and
    # four Newton steps of fine plans follow) of the golden search's calls
    frac = 0.5 if prec == "f32" else 0.75
    for mode in (0, 1):
        calls = plans[(prec, 1, mode)][1]
        assert calls <= frac * BEFORE[(prec, 1, mode)], (prec, mode, calls)
    # fig3 (a direct plan; the retreat search finds nothing faster) at most
    # 5 % more than before (the coarse pass, then the fine pass as before)
    assert plans[(prec, 0, 0)][1] <= 1.05 * (10353 if prec == "f32" else 12051)
