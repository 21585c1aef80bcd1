"""The paper's example (Sec. VI-C): theta_crit computed twice, its direction, and cross-checks
between builds that do not share a derivation path (PR vs RR arm; baked vs runtime params)."""

import math
import subprocess

import numpy as np
import pytest
from scipy.optimize import brentq

import cload
import reference as R

ROOT = cload.ROOT
H_OVER_L = (1.0, 0.95, 0.9, 0.85, 0.8)


def _upper_at_rest(lib, p, th):
    st, ivs = lib.bounds(p, "paper", th, 0.0)
    if st == lib.INFEASIBLE:
        return -math.inf
    assert st == lib.OK, f"status {st} at theta = {th}"
    return ivs[-1][1]


def theta_crit_from_bounds(lib, p, n=2000):
    """First theta where the at-rest upper bound (paper mode) changes sign, by scan + bisection."""
    st, a, b = lib.range(p)
    assert st == lib.OK
    grid = np.linspace(a + 1e-9, b, n)
    vals = [_upper_at_rest(lib, p, float(t)) for t in grid]
    for i in range(n - 1):
        if (vals[i] > 0) != (vals[i + 1] > 0):
            lo, hi, flo = float(grid[i]), float(grid[i + 1]), vals[i]
            for _ in range(200):
                mid = 0.5 * (lo + hi)
                if (_upper_at_rest(lib, p, mid) > 0) == (flo > 0):
                    lo = mid
                else:
                    hi = mid
                if hi - lo < 1e-14:
                    break
            return 0.5 * (lo + hi)
    return None


def theta_crit_from_geometry(data, values, qfun, s_range):
    """Where the line through C along C's cone edge e+ (towards the block's top) passes through A.

    Geometry from the scene file (reference.Model): the apex A, the object point C and the
    upper edge's outward normal, evaluated with the pose q(s); no bounds are involved."""
    m = R.Model(data, values)
    A = m.points["environment"]["apex"]
    C_local = m.points["object"]["C"]
    upper = m.edges[("object", "upper")]
    alpha = values["alpha"]

    def miss(th):
        q = qfun(th)
        C = m.to_world("object", C_local, q)
        n = -(R.rot(q[2]) @ upper.normal)  # force on the block at C points into it
        t = R.perp(n)
        e = n * math.cos(alpha) + t * math.sin(alpha)
        return R.cross2(A - C, e)

    a, b = s_range
    grid = np.linspace(a + 1e-9, b, 2000)
    vals = [miss(float(t)) for t in grid]
    for i in range(len(grid) - 1):
        if (vals[i] > 0) != (vals[i + 1] > 0):
            return brentq(miss, float(grid[i]), float(grid[i + 1]), xtol=1e-15, rtol=1e-15)
    return None


@pytest.fixture(scope="module")
def paper():
    return cload.require("paper_pr"), cload.scene_data("paper_pr")


@pytest.mark.parametrize("h_over_l", H_OVER_L)
def test_theta_crit_from_the_bounds_equals_theta_crit_from_the_geometry(paper, h_over_l):
    lib, data = paper
    values = dict(R.default_values(data))
    values["h"] = h_over_l * values["l"]
    p = lib.params_from(values)
    _, a, b = lib.range(p)
    tb = theta_crit_from_bounds(lib, p)
    tg = theta_crit_from_geometry(data, values, lib.qfun(p), (a, b))
    assert tb is not None and tg is not None, f"h = {h_over_l} l: bounds {tb}, geometry {tg}"
    assert abs(tb - tg) <= 1e-6, f"h = {h_over_l} l: from the bounds {tb:.12f}, from the geometry {tg:.12f}"
    # and the closed form of that geometry: sin(theta) = d / (h + 2 w tan(alpha))
    closed = math.asin(values["d"] / (values["h"] + 2 * values["w"] * math.tan(values["alpha"])))
    assert abs(tg - closed) <= 1e-9, f"h = {h_over_l} l: geometry {tg}, closed form {closed}"


def test_lowering_C_raises_theta_crit(paper):
    lib, data = paper
    values = dict(R.default_values(data))
    crit = []
    for k in H_OVER_L:
        values["h"] = k * values["l"]
        crit.append(theta_crit_from_bounds(lib, lib.params_from(values)))
    assert all(x < y for x, y in zip(crit, crit[1:])), f"theta_crit for h/l = {H_OVER_L}: {crit}"


def test_fig3_starts_below_theta_crit_and_fig4_above(paper):
    lib, data = paper
    for i, below in ((0, True), (1, False)):
        st, p, start, _ = lib.case(i)
        tc = theta_crit_from_bounds(lib, p)
        if below:  # Fig 3: forward admissible at rest, no critical angle on the way to pi/2, or above start
            assert tc is None or tc > start[0], f"case {i}: theta_crit {tc}, start {start[0]}"
        else:
            assert tc is not None and tc < start[0], f"case {i}: theta_crit {tc}, start {start[0]}"


def _grid(lib, p, n=300):
    _, a, b = lib.range(p)
    for i, s in enumerate(np.linspace(a, b, n)):
        for sd in (0.0, 0.7, -1.3, 3.0):
            yield float(s), sd


def test_pr_and_rr_arms_give_the_same_bounds():
    """The bounds depend on the object's motion and contacts only; the two scenes reach them
    through different inverse kinematics and J_c (Eqn 15's robot-side u1, u2)."""
    pr, rr = cload.require("paper_pr"), cload.require("paper_rr")
    for case in (0, 1):
        _, ppr, _, _ = pr.case(case)
        _, prr, _, _ = rr.case(case)
        for mode in ("paper", "consistent"):
            for s, sd in _grid(pr, ppr):
                a = pr.bounds(ppr, mode, s, sd)
                b = rr.bounds(prr, mode, s, sd)
                if b[0] == rr.DOMAIN:  # the RR arm cannot reach there
                    continue
                assert a[0] == b[0], f"case {case} {mode} s={s} sd={sd}: PR {a}, RR {b}"
                for (x0, x1), (y0, y1) in zip(a[1], b[1]):
                    assert abs(x0 - y0) <= 1e-8 * max(1, abs(x0)) and abs(x1 - y1) <= 1e-8 * max(1, abs(x1)), (
                        f"case {case} {mode} s={s} sd={sd}: PR {a}, RR {b}"
                    )


BAKED_MAIN = r"""
#include <math.h>
#include <stdio.h>
#include "paper_pr.h"
#include "paper_pr_baked.h"
int main(void)
{
    paper_pr_params p; paper_pr_baked_params pb;
    double s0, s1;
    int i, k, mode, bad = 0;
    paper_pr_default_params(&p);
    paper_pr_baked_default_params(&pb);
    paper_pr_range(&p, &s0, &s1);
    for (mode = 0; mode < 2; ++mode)
        for (i = 0; i <= 400; ++i)
            for (k = 0; k < 3; ++k) {
                double s = s0 + (s1 - s0) * i / 400.0, sd = k == 0 ? 0.0 : (k == 1 ? 1.1 : -0.9);
                paper_pr_interval a[3]; paper_pr_baked_interval b[3];
                int na, nb, j;
                int sa = paper_pr_bounds(&p, mode, s, sd, a, &na);
                int sb = paper_pr_baked_bounds(&pb, mode, s, sd, b, &nb);
                if (sa != sb || na != nb) { ++bad; continue; }
                for (j = 0; j < na; ++j)
                    if (fabs(a[j].lo - b[j].lo) > 1e-12 * (1 + fabs(a[j].lo))
                        || fabs(a[j].hi - b[j].hi) > 1e-12 * (1 + fabs(a[j].hi))) ++bad;
            }
    printf("%d\n", bad);
    return bad != 0;
}
"""


def test_baked_parameters_give_the_runtime_build_s_bounds(tmp_path):
    import sys

    out = tmp_path / "gen"
    subprocess.run(
        [
            sys.executable,
            "-m",
            "codegen",
            "generate",
            "--bake",
            "--quiet",
            "--out",
            str(out),
            str(ROOT / "scenes" / "paper_pr.toml"),
        ],
        cwd=ROOT,
        check=True,
    )
    (tmp_path / "main.c").write_text(BAKED_MAIN)
    exe = tmp_path / "cmp"
    r = subprocess.run(
        [
            "gcc",
            "-std=c99",
            "-O2",
            "-Wall",
            "-Wextra",
            "-pedantic",
            "-Werror",
            f"-I{ROOT / 'generated' / 'paper_pr'}",
            f"-I{out / 'paper_pr_baked'}",
            f"-I{ROOT / 'runtime'}",
            str(tmp_path / "main.c"),
            str(ROOT / "generated/paper_pr/paper_pr.c"),
            str(out / "paper_pr_baked/paper_pr_baked.c"),
        ]
        + [str(f) for f in sorted((ROOT / "runtime").glob("cc_*.c"))]
        + ["-lm", "-o", str(exe)],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stderr
    r = subprocess.run([str(exe)], capture_output=True, text=True)
    assert r.returncode == 0, f"{r.stdout.strip()} phase points differ between the baked and the runtime build"
