"""Kinks of the policy (issue 11, item 4; docs/integrator.md, "Kinks"): a
toy upper bound max(f(s, sd), f(s, sd) + K (s - s_k)) whose slope jumps at the
known s_k, against solve_ivp (DOP853, rtol = atol = 1e-12) restarted at s_k
(an event), so that the reference never steps across the kink.

Run:  .venv/bin/python -m pytest -q tests/test_kinks.py
"""

import hashlib
import math
import os

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from contactgen.api import api
from contactgen import resources
from integrator_harness import POLICY_MAX, _build_dir

KINK_C = r"""
#include <math.h>
#include "cc_phase.h"
typedef struct { double sk, K; } kink_params;
/* s_ddot in [-10, f + K max(0, s - sk)], f = 1 + 0.5 sin(3 s) - 0.3 sd^2 */
int kink_bounds(const void *ctx, double s, double sd, double lohi[][2], int *n)
{
    const kink_params *p = (const kink_params *)ctx;
    double f = 1.0 + 0.5 * sin(3.0 * s) - 0.3 * sd * sd;
    if (!p || !n) return 6;
    *n = 0;
    if (!isfinite(s) || !isfinite(sd)) return 3;
    if (s < -2.0 || s > 5.0) return 2;
    lohi[0][0] = -10.0;
    lohi[0][1] = f + p->K * (s > p->sk ? s - p->sk : 0.0);
    *n = 1;
    return 0;
}
"""
CDEF = """
typedef struct { double sk, K; } kink_params;
int kink_bounds(const void *ctx, double s, double sd, double (*lohi)[2], int *n);
"""
K = 2.0
DTS = [0.04, 0.02, 0.01, 0.005]
T_END = 1.0
ODE = dict(method="DOP853", rtol=1e-12, atol=1e-12)


def _lib(kinks):
    bdir = _build_dir()
    bdir.mkdir(parents=True, exist_ok=True)
    f = bdir / f"kink-{hashlib.sha1(KINK_C.encode()).hexdigest()[:12]}.c"
    if not f.exists():
        tmp = f.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_text(KINK_C)
        os.replace(tmp, f)
    so = api.compile_shared(
        [f] + list(resources.runtime_sources()),
        [resources.runtime_dir()],
        defines=["CC_PHASE_KINKS=%d" % kinks],
        out_dir=bdir,
        stem="cckink%d" % kinks,
    )
    return api.Library(so, api.header_cdef(list(resources.runtime_headers())) + CDEF)


@pytest.fixture(scope="module")
def L():
    """the runtime with kink detection (-DCC_PHASE_KINKS=1)"""
    return _lib(1)


@pytest.fixture(scope="module")
def L0():
    """the runtime as built by default (no kink detection)"""
    return _lib(0)


def _rhs(sk, right):
    def f(t, y):
        s, sd = y
        return [sd, 1.0 + 0.5 * math.sin(3.0 * s) - 0.3 * sd * sd + (K * (s - sk) if right else 0.0)]

    return f


def _reference(sk, s0, sd0):
    """(state at T_END, time of the kink)"""
    ev = lambda t, y: y[0] - sk
    ev.terminal, ev.direction = True, 1
    r1 = solve_ivp(_rhs(sk, False), [0, T_END], [s0, sd0], events=ev, **ODE)
    tk = r1.t_events[0][0]
    r2 = solve_ivp(_rhs(sk, True), [tk, T_END], r1.y[:, -1], **ODE)
    return r2.y[:, -1], tk


def _run(L, sk, dt, s0=0.0, sd0=0.5):
    ffi, lib = L.ffi, L.lib
    cfg = ffi.new("cc_config *")
    assert lib.cc_config_default(cfg, -2.0, 5.0, dt) == 0
    p = ffi.new("kink_params *", dict(sk=sk, K=K))
    cap = 100000
    kn = ffi.new("cc_knot[]", cap)
    n = ffi.new("int *")
    res = ffi.new("cc_result *")
    st = lib.cc_integrate(cfg, lib.kink_bounds, p, 1, POLICY_MAX, 0.0, s0, sd0, T_END, 0, kn, cap, n, res)
    assert st == 0, st
    return np.array([[kn[i].t, kn[i].s, kn[i].sd, kn[i].sdd] for i in range(n[0])])


# kink places at several phases relative to the step grid
SKS = [0.4, 0.4013, 0.4047, 0.4091]


@pytest.mark.parametrize("sk", SKS)
def test_kink_is_a_knot_at_its_place(L, sk):
    """at every dt (0.04 .. 0.005 s), a knot lies on the kink: |s - s_k| < 1e-8
    and its time within 1e-8 s of the reference's (measured at most 6e-9 at
    dt = 0.04, the RK4 state's own error there)"""
    _, tk = _reference(sk, 0.0, 0.5)
    for dt in DTS:
        arr = _run(L, sk, dt)
        i = int(np.argmin(np.abs(arr[:, 1] - sk)))
        assert abs(arr[i, 1] - sk) < 1e-8 and abs(arr[i, 0] - tk) < 1e-8, (dt, arr[i, 1] - sk, arr[i, 0] - tk)


def _order(L, sk):
    ref, _ = _reference(sk, 0.0, 0.5)
    errs = []
    for dt in DTS:
        arr = _run(L, sk, dt)
        assert arr[-1, 0] == pytest.approx(T_END, abs=1e-12)
        errs.append(np.max(np.abs(arr[-1, 1:3] - ref)))
    return errs, np.polyfit(np.log(DTS), np.log(errs), 1)[0]


@pytest.mark.parametrize("sk", SKS)
def test_order_is_restored_across_a_kink(L, sk):
    """the end state converges at order ~4 (least-squares over 4 step sizes
    above 3.8; measured 4.01 .. 4.02, 2.3e-11 at dt = 0.005)"""
    errs, order = _order(L, sk)
    print("kink at %.4f: errors %s, fitted order %.2f" % (sk, errs, order))
    assert order > 3.8 and errs[-1] < 1e-10, (errs, order)


@pytest.mark.parametrize("sk", SKS)
def test_without_detection_the_kink_costs_order(L0, sk):
    """the same cases through the kink (the default build): errors 100 times
    larger or more at the finest dt, or an order below 3 (RK4 over a kink is
    second order; the error's sign changes with the kink's place in its step)"""
    errs, order = _order(L0, sk)
    print("no detection, kink at %.4f: errors %s, fitted order %.2f" % (sk, errs, order))
    assert order < 3.0 or errs[-1] > 1e-9, (errs, order)
