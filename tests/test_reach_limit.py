"""Issue 12 item 4: the bounds stay exact up to an arm's reach limit.

The paper's PR arm holds C with its revolute link; with the rail raised to
by = y_C(theta*) + lr the link hangs straight down at theta*, and the arm
cannot reach past it. The robot-side form of u2 (J_c q_r'' + ...) has terms
that grow like (distance to the limit)^(-3/2) and cancel there; the bounds use
the object-side form G_c^T q_o'' instead. This test walks up to the limit
(1e-2 .. 1e-11 away) and compares the C's bounds with the independent LP on
the object's Newton-Euler equations (tests/reference.py), which never looks at
the arm's joints.
"""

import math

import numpy as np
import pytest

import cload
import reference as R

DISTANCES = (1e-2, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11)
SPEEDS = (0.5, 1.0, 2.0, -1.0)
VALUE_TOL = 1e-6


def _limit(lib, p, a, b):
    """The reach limit between a (reachable) and b (not), by bisection on the path's status."""
    for _ in range(200):
        mid = 0.5 * (a + b)
        if mid in (a, b):
            break
        if lib.path(p, mid)[0] == lib.OK:
            a = mid
        else:
            b = mid
    return a


def test_bounds_agree_with_the_lp_walking_up_to_the_reach_limit():
    lib = cload.require("paper_pr")
    data = cload.scene_data("paper_pr")
    p = lib.default_params()
    theta_star = 1.0
    st, q, _, _ = lib.path(p, theta_star)
    assert st == lib.OK
    x, y, th = q[:3]
    y_c = y + math.sin(th) * (p.h - p.l) + math.cos(th) * p.w  # C = (h - l, w) on the block
    p.by = y_c + p.lr
    st, s0, s1 = lib.range(p)
    assert st == lib.OK
    ok_above = lib.path(p, theta_star + 1e-3)[0] == lib.OK
    ok_below = lib.path(p, theta_star - 1e-3)[0] == lib.OK
    assert ok_above != ok_below, "the limit must separate a reachable side from an unreachable one"
    side = 1.0 if ok_above else -1.0
    lim = _limit(lib, p, theta_star + side * 1e-3, theta_star - side * 1e-3)
    lo_end, hi_end = (lim, s1) if side > 0 else (s0, lim)
    values = R.default_values(data)
    values["by"] = float(p.by)
    model, qf = R.Model(data, values), lib.qfun(p)
    bad, checked = [], 0
    for dist in DISTANCES:
        s = lim + side * dist
        pp = R.path_point(model, qf, s, lo_end, hi_end)
        for mode in ("paper", "consistent"):
            for sd in SPEEDS:
                st, ivs = lib.bounds(p, mode, s, sd)
                ref = R.bounds(pp, sd, mode)
                if ref.ambiguous:
                    continue
                checked += 1
                if (st == lib.OK) != ref.feasible or len(ivs) != len(ref.intervals):
                    bad.append(f"{dist:g} from the limit, {mode}, sd {sd}: C status {st} {ivs}, LP {ref.intervals}")
                    continue
                for (a, b), (c, d) in zip(ivs, ref.intervals):
                    err = max(abs(a - c) / max(1.0, abs(c)), abs(b - d) / max(1.0, abs(d)))
                    if err > VALUE_TOL:
                        bad.append(f"{dist:g} from the limit, {mode}, sd {sd}: C {ivs}, LP {ref.intervals} "
                                   f"(relative error {err:.2e})")
    assert checked >= 60, f"only {checked} points checked"
    assert not bad, "\n".join(bad[:8])
    # past the limit the arm cannot reach: DOMAIN, never numbers
    assert lib.bounds(p, "paper", lim - side * 1e-9, 1.0)[0] == lib.DOMAIN
