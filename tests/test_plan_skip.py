"""The retreat search's check of its polished plan skips the knots that hold
their curve's policy value at their own state (runtime/cc_phase_plan.c,
ccp_check_knots' n_lo; plan.n_head): such a knot passes the test, so the
plans must be those of a check that evaluates every knot.  bench/bench_plan.c
(fig3 and fig4 in both modes, and fig4's replans from 8 perturbed states
per mode) is built on the host twice, as it is and with -DCCP_CHECK_ALL
(every knot evaluated): the same statuses and durations to the bit, and
fewer bounds calls with the skip (it is not vacuous)."""

import shutil

import bench_plan_host
import pytest


pytestmark = pytest.mark.skipif(shutil.which("gcc") is None, reason="gcc")


def _run(tmp_path, prec, extra):
    """{(kind, case, mode, k): (status, duration hex)} and the bounds calls in all"""
    exe = str(tmp_path / ("bp_%s%s" % (prec, "_all" if extra else "")))
    out = bench_plan_host.run(exe, prec, ["-DBP_REPLAN", "-DBP_NPERT=8"] + list(extra))
    res, calls = {}, 0
    for line in out.splitlines():
        f = line.split()
        if f[0] == "P":  # P case mode st calls ticks duration
            res[("P", f[1], f[2], "-")] = (f[3], f[6])
            calls += int(f[4])
        elif f[0] == "W":  # W case mode k ds dsd stc stw callsc callsw ticksc ticksw durc durw
            res[("W", f[1], f[2], f[3])] = (f[6], f[7], f[12], f[13])
            calls += int(f[8]) + int(f[9])
    return res, calls


@pytest.mark.slow
@pytest.mark.parametrize("prec", ["f32", "f64"])
def test_skipped_knots_leave_every_plan_unchanged(tmp_path, prec):
    skip, calls_skip = _run(tmp_path, prec, [])
    full, calls_full = _run(tmp_path, prec, ["-DCCP_CHECK_ALL"])
    assert len(skip) == 4 + 16 and skip.keys() == full.keys()
    assert sum(v[0] == "0" for k, v in skip.items() if k[0] == "P") == 4
    diff = [(k, skip[k], full[k]) for k in sorted(skip) if skip[k] != full[k]]
    assert not diff, diff
    print(prec, "bounds calls with the skip", calls_skip, "every knot evaluated", calls_full)
    # the knots skipped: 6,527 in float, 5,077 in double when written
    assert calls_full - calls_skip > 2000, (calls_skip, calls_full)
