"""Issue 21 item 7: near an arm's reach limit the answer is correct or SINGULAR, never CONTACT.

The scene (tests/user_scenes/push_rr.toml) is the tutorial's push scene (docs/tutorial.md) with an RR arm: the box's
pose is given ([path.given]), the arm's joints are the law-of-cosines inverse kinematics, so the
runtime checks Theorem 2 with the robot-side u1, u2, whose terms grow like m^(-1/2), m^(-3/2)
near the arm's full stretch (m: the closed form's margin) and cancel. The check used to compare
the residual with 1e-7 |u| and an absolute 1e-12 (float 1e-3, 1e-6): with u2 = 0 on this path
(x'' = 0) it returned CONTACT from 3e-3 of the limit on (float: everywhere). It now judges the
residual against its rounding error (codegen/scene/rounding.py, cc_cone_check): SINGULAR where rho,
the bound on the path derivatives' relative error, reaches the tolerance; CONTACT only where a
row's residual exceeds the tolerance times the magnitude of its terms.

A base moved left (bx) puts the full stretch l1 + l2 at x = 0.3, inside the range [0, 0.5]. The
walk goes from 1e-3 to 1e-9 of the limit (float: 1e-1 to 1e-7) and calls every function that
depends on s; every status must be OK, SINGULAR or DOMAIN, and every OK is compared with
independent references: the bounds with the LP on the object's Newton-Euler equations
(tests/reference.py, q(s) from an mpmath inverse kinematics), the path and the controls with
that inverse kinematics at 50 digits (to 1e-6, float 1e-3: NAME_path and NAME_controls say SINGULAR
where rho reaches the tolerance, as the bounds do).
"""

import math

import mpmath as mp
import pytest

import cload
import contactgen
import reference as R

from pathlib import Path
import tomllib

ROOT = Path(__file__).resolve().parent.parent
SCENE = ROOT / "tests" / "user_scenes" / "push_rr.toml"
X_LIMIT = 0.3  # where the test puts the arm's full stretch
DISTANCES = {
    "double": (1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9),
    "float": (1e-1, 3e-2, 1e-2, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7),
}
# where the C must still answer OK (the SINGULAR zone is rho's: about 1e-7 of the limit in double,
# 1e-2 in float, measured)
OK_DOWN_TO = {"double": 1e-6, "float": 3e-2}
BOUNDS_TOL = {"double": 1e-6, "float": 2e-3}  # |C - LP| / max(1, |LP|) (tests/test_bounds_vs_lp.py)
SPEEDS = (0.0, 1.0, -1.0)
MODES = ("paper", "consistent")


def _wrap(sc):
    """contactgen.Scene -> the tests' one-point view (cload.CScene) of the same library."""
    lib = cload.CScene.__new__(cload.CScene)
    lib.name, lib.api = sc.name, sc
    lib.so, lib.ffi, lib.lib, lib.macros = sc.so, sc.ffi, sc.lib, sc.macros
    lib.prefix = sc.name + "_"
    for k, v in sc.sizes.items():
        setattr(lib, k, v)
    lib.modes = {"paper": lib.MODE_PAPER, "consistent": lib.MODE_CONSISTENT}
    lib.param_names, lib.real = list(sc.param_names), sc.real
    return lib


@pytest.fixture(scope="module")
def scenes(tmp_path_factory):
    """The double and the float build of one generation (single=True writes both)."""
    f32 = contactgen.build(SCENE, single=True, cache_dir=tmp_path_factory.mktemp("cache"))
    dbl = contactgen.load(f32.directory.parent / "push_rr", cache_dir=tmp_path_factory.mktemp("lib"))
    return {"double": _wrap(dbl), "float": _wrap(f32)}


def _at_limit(lib, lift=0.0):
    """Parameters with the full stretch at x = X_LIMIT (bx moved left)."""
    p = lib.default_params()
    p.lift = lift
    p.bx = X_LIMIT - p.a - math.sqrt((p.l1 + p.l2) ** 2 - (p.b + lift * X_LIMIT - p.by) ** 2)
    return p


class IK:
    """The arm's joints along the given path at 50 digits: the law of cosines (elbow down, as the
    scene's branch), independent of the generated code; derivatives by central differences
    with a 1e-25 step."""

    def __init__(self, p):
        mp.mp.dps = 50
        self.v = {k: mp.mpf(float(getattr(p, k))) for k in ("a", "b", "bx", "by", "l1", "l2", "lift")}

    def pose(self, s):
        v = self.v
        return s, v["b"] + v["lift"] * s, mp.mpf(0)

    def joints(self, s):
        v = self.v
        x, y, _ = self.pose(s)
        dx, dy = x - v["a"] - v["bx"], y - v["by"]  # the fingertip holds P = (-a, 0) of the box
        c = (dx * dx + dy * dy - v["l1"] ** 2 - v["l2"] ** 2) / (2 * v["l1"] * v["l2"])
        q2 = mp.acos(min(c, mp.mpf(1)))
        q1 = mp.atan2(dy, dx) - mp.atan2(v["l2"] * mp.sin(q2), v["l1"] + v["l2"] * mp.cos(q2))
        return q1, q2

    def limit(self):
        """The x of the full stretch (the reach limit), inside the range."""
        v = self.v
        return mp.findroot(
            lambda s: (s - v["a"] - v["bx"]) ** 2 + (v["b"] + v["lift"] * s - v["by"]) ** 2 - (v["l1"] + v["l2"]) ** 2,
            mp.mpf(X_LIMIT),
        )

    def derivatives(self, s):
        s = mp.mpf(s)
        out = []
        for i in range(2):
            f = lambda t, i=i: self.joints(t)[i]
            out.append([f(s), mp.diff(f, s, 1, h=mp.mpf("1e-25")), mp.diff(f, s, 2, h=mp.mpf("1e-25"))])
        return out  # [[q1, q1', q1''], [q2, q2', q2'']]

    def qfun(self, s):
        x, y, th = self.pose(mp.mpf(s))
        return [float(x), float(y), float(th)] + [float(q) for q in self.joints(mp.mpf(s))]


def _rel(c, ref):
    return abs(c - ref) / max(1.0, abs(ref))


def _status(lib, st):
    return {
        v: k
        for k, v in lib.api.sizes.items()
        if k in ("OK", "INFEASIBLE", "DOMAIN", "NONFINITE", "SINGULAR", "BAD_PARAM", "BAD_ARG", "CONTACT")
    }.get(st, str(st))


def _cc_bounds(lib, p, mode, s, sd):
    ctx = lib.ffi.new(f"{lib.name}_cc_ctx *")
    ctx.p, ctx.mode = p, lib.modes[mode]
    lohi, n = lib.ffi.new(f"{lib.real}[3][2]"), lib.ffi.new("int *")
    st = lib.fn("cc_bounds")(ctx, s, sd, lohi, n)
    return st, [(lohi[i][0], lohi[i][1]) for i in range(n[0] if st == lib.OK else 0)]


def _walk(lib, precision):
    """Every (distance, function, status, outputs) of the walk, and the model's parameters."""
    p = _at_limit(lib)
    ik = IK(p)
    lim = float(ik.limit())
    out = []
    for dist in DISTANCES[precision]:
        s = lim - dist
        out.append((dist, "path", lib.path(p, s)))
        out.append((dist, "controls", lib.controls(p, s, 1.0, 0.5)))
        out.append((dist, "slip", lib.slip(p, s)))
        for mode in MODES:
            for sd in SPEEDS:
                out.append((dist, f"bounds {mode} sd {sd:+g}", lib.bounds(p, mode, s, sd)))
                out.append((dist, f"cc_bounds {mode} sd {sd:+g}", _cc_bounds(lib, p, mode, s, sd)))
    return p, ik, lim, out


@pytest.mark.parametrize("precision", ["double", "float"])
def test_walking_to_the_reach_limit_never_gives_contact(scenes, precision):
    lib = scenes[precision]
    _, _, _, walk = _walk(lib, precision)
    allowed = {lib.OK, lib.SINGULAR, lib.DOMAIN}
    bad = [f"{d:g} from the limit: {fn} returned {_status(lib, r[0])}" for d, fn, r in walk if r[0] not in allowed]
    assert not bad, "\n".join(bad[:12])
    # not vacuous: far enough from the limit the C answers, for every function
    far = [f"{d:g}: {fn} {_status(lib, r[0])}" for d, fn, r in walk if d >= OK_DOWN_TO[precision] and r[0] != lib.OK]
    assert not far, "\n".join(far[:12])


@pytest.mark.parametrize("precision", ["double", "float"])
def test_every_ok_bound_near_the_reach_limit_agrees_with_the_lp(scenes, precision):
    lib = scenes[precision]
    p, ik, lim, walk = _walk(lib, precision)
    data = tomllib.loads(SCENE.read_text())
    values = R.default_values(data)
    values.update(bx=float(p.bx), lift=0.0)
    model = R.Model(data, values)
    bad, checked = [], 0
    for d, fn, (st, *rest) in walk:
        if not fn.startswith(("bounds", "cc_bounds")) or st != lib.OK:
            continue
        mode, sd = fn.split()[1], float(fn.split()[-1])
        pp = R.path_point(model, ik.qfun, lim - d, 0.0, lim)
        ref = R.bounds(pp, sd, mode)
        if ref.ambiguous:
            continue
        ivs = rest[0]
        checked += 1
        if len(ivs) != len(ref.intervals) or any(
            max(_rel(a, c), _rel(b, e)) > BOUNDS_TOL[precision] for (a, b), (c, e) in zip(ivs, ref.intervals)
        ):
            bad.append(f"{d:g} from the limit, {fn}: C {ivs}, LP {ref.intervals}")
    assert checked >= 24, f"only {checked} OK bounds checked"
    assert not bad, "\n".join(bad[:8])


# |C - IK| / max(1, |IK|) of every OK q_r, q_r', q_r'' and control (measured, q_r'' in double: 1.9e-13
# at 1e-3 of the limit, 2.1e-10 at 1e-6; float: 5e-7 at 1e-1, 3.1e-6 at 3e-2; before the path and the
# controls said SINGULAR where rho reaches the tolerance, float gave OK with 7e-4 at 1e-4, 3e-2 at 1e-6,
# 0.66 at 1e-7, where this fails)
DERIV_TOL = {"double": 1e-6, "float": 1e-3}


def _path_controls_errors(lib, precision, walk, ik, lim):
    """Per path/controls call of the walk: (distance, function, status, the largest relative error
    against the 50-digit inverse kinematics or None where the status is not OK)."""
    out = []
    for d, fn, (st, *rest) in walk:
        if fn not in ("path", "controls"):
            continue
        if st != lib.OK:
            out.append((d, fn, st, None))
            continue
        ref = ik.derivatives(mp.mpf(lim) - mp.mpf(d))
        if fn == "path":
            q, dq, ddq = rest
            got = [(q[3 + j], dq[3 + j], ddq[3 + j]) for j in range(2)]
        else:
            qr, dqr, ddqr = rest  # s_dot = 1, s'' = 0.5: q_r' and q_r' 0.5 + q_r''
            got = [(qr[j], dqr[j], ddqr[j]) for j in range(2)]
            ref = [[r[0], r[1], r[1] * mp.mpf("0.5") + r[2]] for r in ref]
        out.append(
            (
                d,
                fn,
                st,
                max(
                    abs(got[j][k] - float(ref[j][k])) / max(1.0, abs(float(ref[j][k])))
                    for j in range(2)
                    for k in range(3)
                ),
            )
        )
    return out


@pytest.mark.parametrize("precision", ["double", "float"])
def test_every_ok_path_and_controls_near_the_reach_limit_agree_with_the_ik_at_50_digits(scenes, precision):
    """NAME_path and NAME_controls near the limit: OK with q_r, q_r', q_r'' (and the controls) within
    DERIV_TOL of the mpmath inverse kinematics, else SINGULAR (rho, the bound on the derivatives'
    relative error, at the tolerance: cc_scene.c, derivatives_trusted), never another status."""
    lib = scenes[precision]
    _, ik, lim, walk = _walk(lib, precision)
    rows = _path_controls_errors(lib, precision, walk, ik, lim)
    bad = [
        f"{d:g} from the limit, {fn}: {_status(lib, st)}" + (f", relative error {e:.1e}" if e is not None else "")
        for d, fn, st, e in rows
        if (st == lib.OK and e > DERIV_TOL[precision]) or st not in (lib.OK, lib.SINGULAR)
    ]
    assert not bad, "\n".join(bad[:8])
    # not vacuous: OK outside the SINGULAR zone (as the bounds), SINGULAR close to the limit, for both functions
    for fn in ("path", "controls"):
        assert all(st == lib.OK for d, f, st, _ in rows if f == fn and d >= OK_DOWN_TO[precision]), fn
        assert any(st == lib.SINGULAR for d, f, st, _ in rows if f == fn), fn


@pytest.mark.parametrize("precision", ["double", "float"])
def test_vec_path_and_vec_controls_near_the_reach_limit_are_the_scalar_calls(scenes, precision):
    """NAME_vec_path and NAME_vec_controls give, point by point, the scalar calls' status and outputs
    (SINGULAR near the limit included; NaN outputs where not OK)."""
    lib = scenes[precision]
    p = _at_limit(lib)
    lim = float(IK(p).limit())
    s = [lim - d for d in DISTANCES[precision]]
    (q, dq, ddq), st = lib.api._vec3("path", lib.api.sizes["NQ"], (s,), p, False)
    (qr, dqr, ddqr), stc = lib.api._vec3(
        "controls", lib.api.sizes["NQ_R"], (s, [1.0] * len(s), [0.5] * len(s)), p, False
    )
    assert lib.SINGULAR in list(st) and lib.OK in list(st)
    for i, si in enumerate(s):
        one, onec = lib.path(p, si), lib.controls(p, si, 1.0, 0.5)
        assert (st[i], stc[i]) == (one[0], onec[0]), f"{DISTANCES[precision][i]:g} from the limit"
        if one[0] == lib.OK:
            assert list(ddq[i]) == list(one[3]) and list(ddqr[i]) == list(onec[3])
        else:
            assert all(math.isnan(x) for x in list(ddq[i]) + list(ddqr[i]))


@pytest.mark.parametrize("precision", ["double", "float"])
def test_the_reach_limit_is_where_the_ik_says_and_past_it_is_domain(scenes, precision):
    lib = scenes[precision]
    p = _at_limit(lib)
    lim = float(IK(p).limit())
    ulp = 4e-8 if precision == "float" else 1e-14
    # just inside: not DOMAIN (SINGULAR: rho, the derivatives' error bound, is far above the tolerance)
    assert lib.path(p, lim - 10 * ulp)[0] == lib.SINGULAR
    for dist in (10 * ulp, 1e-6, 1e-3):
        assert lib.bounds(p, "consistent", lim + dist, 1.0)[0] == lib.DOMAIN
        assert lib.path(p, lim + dist)[0] == lib.DOMAIN


@pytest.mark.parametrize("precision", ["double", "float"])
def test_a_given_path_that_leaves_the_floor_is_still_contact(scenes, precision):
    """The check still sees a real violation: the given height y = b + lift s with lift > 0 lifts
    the box off the floor (u1's floor rows: G_c^T q_o' = lift, robot side 0), far from the limit
    and near it (outside the SINGULAR zone)."""
    lib = scenes[precision]
    for lift in (1e-5, 1e-2):
        p = _at_limit(lib, lift)
        lim = float(IK(p).limit())
        for dist in (0.2, 0.1) + ((1e-3, 1e-6) if precision == "double" else ()):
            for mode in MODES:
                st = lib.bounds(p, mode, lim - dist, 1.0)[0]
                assert st == lib.CONTACT, f"lift {lift}, {dist:g} from the limit, {mode}: {_status(lib, st)}"
        p.lift = 0.0
        assert lib.bounds(p, "consistent", 0.1, 1.0)[0] == lib.OK
