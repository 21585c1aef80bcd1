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

import mpmath as mp

import pytest

import cload
import reference as R

DISTANCES = (1e-2, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11)
SPEEDS = (0.5, 1.0, 2.0, -1.0)
VALUE_TOL = 1e-6


def _limit(lib, p, a, b):
    """The reach limit between a (reachable) and b (not), by bisection on the path's status (DOMAIN
    past the limit; SINGULAR, where the derivatives cannot be trusted, is still reachable)."""
    for _ in range(200):
        mid = 0.5 * (a + b)
        if mid in (a, b):
            break
        if lib.path(p, mid)[0] != lib.DOMAIN:
            a = mid
        else:
            b = mid
    return a


def _positions(lib, p):
    """s -> q(s) from the C path, SINGULAR accepted: near the limit the positions stay accurate (the
    reference differentiates them), only the derivatives q', q'' lose their digits."""

    def q(s):
        st, qq, _, _ = lib.path(p, s)
        if st not in (lib.OK, lib.SINGULAR):
            raise ValueError(f"{lib.name}_path(s={s!r}) returned status {st}")
        return qq

    return q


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
    model, qf = R.Model(data, values), _positions(lib, p)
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
                        bad.append(
                            f"{dist:g} from the limit, {mode}, sd {sd}: C {ivs}, LP {ref.intervals} "
                            f"(relative error {err:.2e})"
                        )
    assert checked >= 60, f"only {checked} points checked"
    assert not bad, "\n".join(bad[:8])
    # past the limit the arm cannot reach: DOMAIN, never numbers
    assert lib.bounds(p, "paper", lim - side * 1e-9, 1.0)[0] == lib.DOMAIN


class IK:
    """The paper's PR arm on its scene at 50 digits, independent of the generated code: the block's
    corner B on the floor and its lower face on the apex (0, d) give B = (-d cot theta, 0), the
    fingertip holds C = (h - l, w) on the block, the rail at height by, the revolute link lr:
    sin q2 = (y_C - by) / lr (the branch near q2 = 0), q1 = x_C - bx - lr cos q2. Derivatives in s =
    theta by mpmath's differences with a 1e-22 step."""

    def __init__(self, p):
        mp.mp.dps = 50
        self.v = {k: mp.mpf(float(getattr(p, k))) for k in ("w", "l", "d", "h", "bx", "by", "lr")}

    def q(self, th):
        v = self.v
        c, s = mp.cos(th), mp.sin(th)
        ox, oy = -v["d"] * c / s + c * v["l"] - s * v["w"], s * v["l"] + c * v["w"]  # the block's centre
        px, py = v["h"] - v["l"], v["w"]
        xc, yc = ox + c * px - s * py, oy + s * px + c * py
        q2 = mp.asin(max(min((yc - v["by"]) / v["lr"], mp.mpf(1)), mp.mpf(-1)))
        return [ox, oy, th, xc - v["bx"] - v["lr"] * mp.cos(q2), q2], yc

    def limit(self, near):
        """The theta where the link hangs straight down (y_C = by - lr) near `near`."""
        return mp.findroot(lambda t: self.q(t)[1] - self.v["by"] + self.v["lr"], mp.mpf(near))

    def derivatives(self, s):
        s = mp.mpf(s)
        f = [lambda t, i=i: self.q(t)[0][i] for i in range(5)]
        h = mp.mpf("1e-22")
        return (
            [float(g(s)) for g in f],
            [float(mp.diff(g, s, 1, h=h)) for g in f],
            [float(mp.diff(g, s, 2, h=h)) for g in f],
        )


# the limit at theta* = 0.6 (the rail raised to y_C(0.6) + lr), the reachable side above it; the
# derivatives of an OK answer within 1e-6 (float 1e-3) of the 50-digit IK, relative to max(1, |IK|);
# OK at least this far from the limit (SINGULAR nearer: rho's zone; measured, double OK down to 1e-5
# with 1.6e-10, float down to 0.15 with 1.5e-6, SINGULAR from 0.1 where the error is 2.2e-5: rho, a
# first-order worst case, is 30 to 100 times the error; before rho, float gave OK with 6.4e-4 at 1e-3
# and 0.24 at 1e-5 of the limit of theta* = 1, double 2.7e-6 at 1e-8)
REACH_DISTANCES = (0.3, 0.15, 0.1, 1e-2, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9)
REACH_TOL = {"paper_pr": 1e-6, "paper_pr_f32": 1e-3}
REACH_OK_FROM = {"paper_pr": 1e-5, "paper_pr_f32": 0.15}


@pytest.mark.parametrize("name", ["paper_pr", "paper_pr_f32"])
def test_path_and_controls_near_the_reach_limit_are_right_or_singular(name):
    lib = cload.require(name)
    p = lib.default_params()
    ik = IK(p)
    p.by = float(ik.q(mp.mpf(0.6))[1] + ik.v["lr"])
    ik = IK(p)  # with by as the C holds it (float: rounded)
    lim = float(ik.limit(0.6))
    bad, ok = [], 0
    for dist in REACH_DISTANCES:
        s = lim + dist
        q_ref, dq_ref, ddq_ref = ik.derivatives(s)
        st, q, dq, ddq = lib.path(p, s)
        stc, qr, dqr, ddqr = lib.controls(p, s, 1.0, 0.5)
        if dist >= REACH_OK_FROM[name] and (st, stc) != (lib.OK, lib.OK):
            bad.append(f"{dist:g} from the limit: path {st}, controls {stc}, expected OK")
        if st not in (lib.OK, lib.SINGULAR) or stc != st:
            bad.append(f"{dist:g} from the limit: path {st}, controls {stc} (OK or SINGULAR, the same)")
        if st != lib.OK:
            continue
        ok += 1
        ctl_ref = [(q_ref[3 + i], dq_ref[3 + i], dq_ref[3 + i] * 0.5 + ddq_ref[3 + i]) for i in range(2)]
        got = list(zip(q, q_ref)) + list(zip(dq, dq_ref)) + list(zip(ddq, ddq_ref))
        got += [(c, r) for i in range(2) for c, r in zip((qr[i], dqr[i], ddqr[i]), ctl_ref[i])]
        err = max(abs(c - r) / max(1.0, abs(r)) for c, r in got)
        if err > REACH_TOL[name]:
            bad.append(f"{dist:g} from the limit: OK with relative error {err:.2e} against the IK")
    assert ok >= 2, f"only {ok} OK answers"
    assert not bad, "\n".join(bad[:8])
