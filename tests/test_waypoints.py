"""Paths as data: [path.waypoints] (codegen/scene/waypoints.py, runtime/cc_spline.c, docs/scene-format.md).

scenes/block_waypoints.toml gives the plank's x and theta as waypoints; here a firmware-style caller
sets a different set of waypoints at run time (another count, other knots and values: no
regeneration) and the generated C is checked against independent references:

* the pose and its s-derivatives against scipy.interpolate.CubicSpline (bc_type="natural") of the
  same waypoints, and y, y', y'' against the floor contact's geometry (y = l sin theta + w cos theta,
  differentiated by hand);
* every coordinate's q', q'' (the arm's too) against finite differences of the C's q within a
  spline piece (tests/reference.py);
* the contacts (B on the floor, the fingertip at C) along the new path, from the C's q;
* a plan (cc_plan) over the new path, and the s'' bounds against the LP of tests/reference.py at
  random phase points and at the plan's own knots (its s'' inside the LP's admissible set);
* bad waypoint data is a status (BAD_PARAM, NONFINITE with the field), never NaN;
* a variant with y given by waypoints: the runtime's contact check (CONTACT) where the new y leaves
  the floor, and the scene file's mistakes are one-line SceneErrors.
"""

import math
import tomllib

import numpy as np
import pytest
from scipy.interpolate import CubicSpline

import cload
import reference as R
from contactgen.api import api
from contactgen.scene import scene as scene_mod, waypoints as W
from contactgen.errors import SceneError

NAME = "block_waypoints"
L_, W_ = 0.5, 0.1  # the plank's l and w (the scene's defaults)
# new waypoints: 7 of the 8 slots, uneven knots, theta rises and dips, B slides left
KNOTS = [0.0, 0.3, 0.5, 0.9, 1.2, 1.4, 1.6]
THETA = [0.15, 0.3, 0.42, 0.5, 0.47, 0.55, 0.65]
XB = [0.0, -0.02, -0.035, -0.06, -0.08, -0.09, -0.11]
XS = [xb + L_ * math.cos(t) - W_ * math.sin(t) for xb, t in zip(XB, THETA)]


@pytest.fixture(scope="module")
def lib():
    return cload.require(NAME)


def new_params(lib, knots=KNOTS, xs=XS, thetas=THETA, **extra):
    fields = {f"wp_s_{i}": v for i, v in enumerate(knots)}
    fields.update({f"wp_x_{i}": v for i, v in enumerate(xs)})
    fields.update({f"wp_theta_{i}": v for i, v in enumerate(thetas)})
    fields["wp_n"] = len(knots)
    fields.update(extra)
    return lib.params(**fields)


def model_for(lib, p):
    return R.Model(cload.scene_data(NAME), lib.param_dict(p))


def test_python_spline_is_scipys_natural_spline():
    """codegen/scene/waypoints.py's evaluate (the generator's numbers) against scipy, all four derivatives."""
    rng = np.random.default_rng(3)
    for n in (2, 3, 5, 8, 32):
        knots = np.cumsum(rng.uniform(0.05, 1.0, n))
        vals = rng.normal(size=n)
        ref = CubicSpline(knots, vals, bc_type="natural")
        for s in np.r_[knots, rng.uniform(knots[0], knots[-1], 50)]:
            for k in range(4):
                got, want = W.evaluate(list(knots), list(vals), float(s), k), float(ref(s, nu=k))
                if k == 3 and n > 2 and np.min(np.abs(s - knots[1:-1])) < 1e-12:
                    continue  # the third derivative jumps at an inner knot (either side is right)
                assert got == pytest.approx(want, rel=1e-9, abs=1e-9 * (1 + abs(want))), (n, s, k)


def test_runtime_spline_is_scipys_and_refuses_bad_arguments(lib):
    """runtime/cc_spline.c called directly: three coordinates of random waypoints against scipy (four
    derivatives), then its statuses: OK 0, NONFINITE 3, BAD_PARAM 5, BAD_ARG 6."""
    ffi, C = lib.ffi, lib.lib
    rng = np.random.default_rng(8)
    for n, nmax in ((2, 2), (4, 6), (9, 32)):
        knots = np.r_[np.cumsum(rng.uniform(0.01, 2.0, n)), np.zeros(nmax - n)]
        vals = rng.normal(size=(3, nmax))
        c = ffi.new("double[]", 1 + nmax + 6 * nmax)
        assert (
            C.cc_spline_prepare(
                n, nmax, 3, ffi.new("double[]", list(knots)), ffi.new("double[]", list(vals.ravel())), c
            )
            == 0
        )
        out = ffi.new("double[12]")
        refs = [CubicSpline(knots[:n], vals[j, :n], bc_type="natural") for j in range(3)]
        for s in np.r_[knots[:n], rng.uniform(knots[0], knots[n - 1], 30)]:
            assert C.cc_spline_eval(c, nmax, 3, float(s), out) == 0
            for j in range(3):
                want = [float(refs[j](s, nu=k)) for k in range(3)]
                assert list(out[4 * j : 4 * j + 3]) == pytest.approx(want, rel=1e-10, abs=1e-10)
        assert C.cc_spline_eval(c, nmax, 3, math.nan, out) == 3
        assert C.cc_spline_eval(c, n - 1, 3, 0.5, out) == 6  # its count above nmax: not prepared for it
        assert C.cc_spline_eval(ffi.NULL, nmax, 3, 0.5, out) == 6
    k = ffi.new("double[]", [0.0, 1.0, 1.0, 2.0])
    assert C.cc_spline_check(4, 4, k) == 5 and C.cc_spline_check(3, 4, k) == 5 and C.cc_spline_check(2, 4, k) == 0
    assert C.cc_spline_check(1, 4, k) == 5 and C.cc_spline_check(5, 4, k) == 5 and C.cc_spline_check(2, 33, k) == 5
    assert C.cc_spline_check(2, 4, ffi.NULL) == 6
    assert C.cc_spline_check(2, 2, ffi.new("double[]", [0.0, math.inf])) == 3
    c = ffi.new("double[]", 9)
    assert C.cc_spline_prepare(2, 2, 1, ffi.new("double[]", [0.0, 1.0]), ffi.new("double[]", [0.0, math.nan]), c) == 3
    assert C.cc_spline_prepare(2, 2, 0, ffi.new("double[]", [0.0, 1.0]), ffi.new("double[]", [0.0, 1.0]), c) == 6


def test_new_waypoints_at_run_time_are_scipys_spline(lib):
    p = new_params(lib)
    assert lib.check_params(p) == lib.OK
    assert lib.range(p) == (lib.OK, KNOTS[0], KNOTS[-1])
    xs, ths = CubicSpline(KNOTS, XS, bc_type="natural"), CubicSpline(KNOTS, THETA, bc_type="natural")
    for s in np.r_[KNOTS, np.linspace(0, 1.6, 57)]:
        st, q, dq, ddq = lib.path(p, s)
        assert st == lib.OK
        for i, sp_ in ((0, xs), (2, ths)):
            assert [q[i], dq[i], ddq[i]] == pytest.approx([float(sp_(s, nu=k)) for k in range(3)], abs=1e-12)
        t, t1, t2 = (float(ths(s, nu=k)) for k in range(3))
        c, si = math.cos(t), math.sin(t)
        y = L_ * si + W_ * c  # B on the floor
        y1 = (L_ * c - W_ * si) * t1
        y2 = (L_ * c - W_ * si) * t2 - (L_ * si + W_ * c) * t1 * t1
        assert [q[1], dq[1], ddq[1]] == pytest.approx([y, y1, y2], abs=1e-12)


def test_derivatives_against_finite_differences(lib):
    p = new_params(lib)
    qf = lib.qfun(p)
    rng = np.random.default_rng(5)
    for s in np.r_[KNOTS, rng.uniform(0, 1.6, 40)]:
        _, q, dq, ddq = lib.path(p, s)
        fd1, fd2 = R.fd_derivatives(qf, s, 0.0, 1.6, knots=KNOTS)
        assert dq == pytest.approx(fd1, abs=1e-8)
        assert ddq == pytest.approx(fd2, abs=1e-5)


def test_contacts_hold_along_the_new_path(lib):
    p = new_params(lib)
    h = lib.param_dict(p)["h"]
    for s in np.linspace(0, 1.6, 33):
        _, q, _, _ = lib.path(p, s)
        x, y, t, q1, q2 = q
        b = np.array([x, y]) + R.rot(t) @ np.array([-L_, -W_])
        assert b[1] == pytest.approx(0.0, abs=1e-12)  # B on the floor
        c_obj = np.array([x, y]) + R.rot(t) @ np.array([h - L_, -W_])
        tip = (
            np.array([1.3, -0.2])
            + 0.7 * np.array([math.cos(q1), math.sin(q1)])
            + 0.7 * np.array([math.cos(q1 + q2), math.sin(q1 + q2)])
        )
        assert tip == pytest.approx(c_obj, abs=1e-12)  # the fingertip at C


def test_plan_over_new_waypoints_against_the_lp(lib):
    p = new_params(lib)
    plan = lib.api.plan(0.0, 1.6, dt=1e-3, params=p)
    assert plan.ok and plan.s[0] == 0.0 and plan.s[-1] == pytest.approx(1.6)
    model = model_for(lib, p)
    assert model.s_range == (0.0, 1.6)
    qf = lib.qfun(p)
    rng = np.random.default_rng(11)
    idx = rng.choice(len(plan.s), 25, replace=False)
    points = [(float(plan.s[i]), float(plan.s_dot[i]), float(plan.s_ddot[i])) for i in idx]
    points += [(float(s), float(rng.uniform(0, 1.5)), None) for s in rng.uniform(0, 1.6, 25)]
    checked = 0
    for s, sd, sdd in points:
        pp = R.path_point(model, qf, s, 0.0, 1.6)
        if any(abs(v) < R.SLIP_TOL for v in pp.slip.values()):
            continue
        ref = R.bounds(pp, sd, "paper")
        st, ivs = lib.bounds(p, "paper", s, sd)
        assert (st == lib.OK) == ref.feasible, (s, sd)
        if st != lib.OK:
            continue
        for (lo, hi), (rlo, rhi) in zip(ivs, ref.intervals):
            assert lo == pytest.approx(rlo, rel=1e-6, abs=1e-6) and hi == pytest.approx(rhi, rel=1e-6, abs=1e-6)
        if sdd is not None:  # the plan's s'' is admissible (a switch's ends up to the integrator's step)
            assert ref.intervals[0][0] - 1e-6 <= sdd <= ref.intervals[-1][1] + 1e-6, (s, sd, sdd)
        checked += 1
    assert checked >= 40


def test_bad_waypoints_are_statuses(lib):
    names = lib.param_names

    def field(p):
        f = lib.ffi.new("int *")
        return lib.fn("check_params_field")(p, f), f[0]

    knots = list(KNOTS)
    knots[3] = knots[2]  # not strictly increasing
    assert field(new_params(lib, knots=knots)) == (lib.BAD_PARAM, names.index("wp_s_2"))
    for n in (1, 9, 3.5, -2):
        assert field(new_params(lib, wp_n=n)) == (lib.BAD_PARAM, names.index("wp_n")), n
    assert field(new_params(lib, wp_s_4=math.nan)) == (lib.NONFINITE, names.index("wp_s_4"))
    assert field(new_params(lib, wp_theta_7=math.inf)) == (lib.NONFINITE, names.index("wp_theta_7"))
    # an unused slot need not increase; a used one must
    assert lib.check_params(new_params(lib, wp_s_7=-5.0)) == lib.OK
    assert lib.check_params(new_params(lib, wp_n=8, wp_s_7=-5.0)) == lib.BAD_PARAM
    st, ivs = lib.bounds(new_params(lib, knots=knots), "paper", 0.5, 0.0)
    assert st == lib.BAD_PARAM and ivs == []
    # waypoints the arm cannot reach: DOMAIN where it cannot, never NaN
    far = [x + 2.0 for x in XS]
    assert lib.check_params(new_params(lib, xs=far)) == lib.OK
    st, q, _, _ = lib.path(new_params(lib, xs=far), 0.8)
    assert st == lib.DOMAIN
    assert lib.bounds(new_params(lib, xs=far), "paper", 0.8, 0.0)[0] == lib.DOMAIN
    # two waypoints: a straight line
    p = new_params(lib, knots=[0.0, 1.0], xs=[0.47, 0.4], thetas=[0.2, 0.3])
    assert lib.range(p) == (lib.OK, 0.0, 1.0)
    _, q, dq, ddq = lib.path(p, 0.25)
    assert [q[0], dq[0], ddq[0], q[2], dq[2], ddq[2]] == pytest.approx([0.4525, -0.07, 0.0, 0.225, 0.1, 0.0])


def test_set_waypoints_from_arrays(lib):
    """NAME_set_waypoints: the arrays into the fields, then NAME_check_params' status."""
    ffi, fn = lib.ffi, lib.fn("set_waypoints")
    arr = [ffi.new("double[]", v) for v in (KNOTS, XS, THETA)]
    p = lib.default_params()
    assert fn(p, len(KNOTS), *arr) == lib.OK
    want = new_params(lib)
    assert lib.param_dict(p) == lib.param_dict(want)
    assert lib.path(p, 1.1)[1] == pytest.approx(lib.path(want, 1.1)[1], abs=0)
    assert lib.MAX_WAYPOINTS == 8
    for n in (1, 9):
        q = lib.default_params()
        assert fn(q, n, *arr) == lib.BAD_ARG and lib.param_dict(q) == lib.param_dict(lib.default_params())
    assert fn(p, 3, arr[0], ffi.NULL, arr[2]) == lib.BAD_ARG
    bad = ffi.new("double[]", [0.0, 0.5, 0.4])
    assert fn(p, 3, bad, arr[1], arr[2]) == lib.BAD_PARAM


def _variant_text():
    """The scene with y given by waypoints too: the floor contact then holds only where they agree."""
    text = (cload.SCENES_DIR / f"{NAME}.toml").read_text()
    text = text.replace('name = "block_waypoints"', 'name = "block_waypoints_y"')
    xs = [0.470166, 0.428116, 0.381589, 0.330849, 0.276204, 0.217999]
    # a flat plank (theta 0, y = w): B stays on the floor for any x
    text = text.replace(
        "theta = [0.2, 0.3, 0.4, 0.5, 0.6, 0.7]", "theta = [0, 0, 0, 0, 0, 0]\ny = [0.1, 0.1, 0.1, 0.1, 0.1, 0.1]"
    )
    assert f"x = {xs}".replace("'", "") in text
    return text


@pytest.fixture(scope="module")
def variant(tmp_path_factory):
    d = tmp_path_factory.mktemp("wp")
    f = d / "block_waypoints_y.toml"
    f.write_text(_variant_text())
    api.generate(f, d / "out", single=True)  # and its float build
    return (
        api.load(d / "out" / "block_waypoints_y", cache_dir=cload.BUILD),
        api.load(d / "out" / "block_waypoints_y_f32", cache_dir=cload.BUILD),
    )


@pytest.mark.parametrize("precision", ["double", "float"])
def test_runtime_contact_check_of_waypoints(variant, precision):
    S = variant[precision == "float"]
    ok = S.params()
    assert S.fn("check_params")(ok) == 0
    CONTACT, OK, INFEASIBLE = S.sizes["CONTACT"], S.sizes["OK"], S.sizes["INFEASIBLE"]
    out, n = S.ffi.new(f"{S.name}_interval[3]"), S.ffi.new("int *")

    def status(p, s, sd=0.3):
        return S.fn("bounds")(p, 0, s, sd, out, n)

    # (in float the rounding bound rho of the arm's closed forms reaches 1e-3 for s < 0.2: SINGULAR there)
    a = 0.3 if precision == "float" else 0.0
    assert all(status(ok, s) in (OK, INFEASIBLE) for s in np.linspace(a, 1, 11))
    lifted = S.params(wp_y_3=0.12)  # one waypoint 2 cm above the floor: B leaves it around s = 0.6
    assert status(lifted, 0.6) == CONTACT
    assert status(lifted, 0.5) == CONTACT  # the spline moves y between the knots too
    high = S.params(**{f"wp_y_{i}": 0.15 for i in range(8)})  # all 5 cm up: velocities agree, positions not
    assert status(high, 0.5, 0.0) == CONTACT
    tilted = S.params(**{f"wp_theta_{i}": 0.05 for i in range(8)})  # theta 0.05: B below y = w
    assert status(tilted, 0.5) == CONTACT


def test_float_build_follows_the_double_one(variant):
    """The float build of a waypoint scene (the double text compiled in float): the runtime spline in
    float, within float rounding of the double path and plan."""
    D, F = variant
    p, pf = D.params(wp_x_2=0.35, wp_s_5=1.3), F.params(wp_x_2=0.35, wp_s_5=1.3)
    assert F.range(pf) == pytest.approx(D.range(p), abs=1e-7)
    s = np.linspace(0.3, 1.3, 27)  # (float: SINGULAR below 0.2, the rounding bound of the arm's closed forms)
    for a, b in zip(D.path(s, params=p), F.path(s, params=pf)):
        assert np.asarray(b, dtype=float) == pytest.approx(np.asarray(a), abs=2e-4, rel=1e-4)
    assert F.plan(0.3, 1.3, params=pf).duration == pytest.approx(D.plan(0.3, 1.3, params=p).duration, rel=1e-3)


BASE = tomllib.loads((cload.SCENES_DIR / f"{NAME}.toml").read_text())


@pytest.mark.parametrize(
    "change,key",
    [
        (lambda pa: pa.update(range=[0, 1]), "path.range"),
        (lambda pa: pa.update(s="theta"), "path.s"),
        (lambda pa: pa["waypoints"].update(x=[0.4, 0.3]), "path.waypoints.x"),
        (lambda pa: pa["waypoints"].update(s=[0, 0.2, 0.2, 0.6, 0.8, 1]), "path.waypoints.s[2]"),
        (lambda pa: pa["waypoints"].update(s=[0]), "path.waypoints.s"),
        (lambda pa: pa.update(max_waypoints=5), "path.max_waypoints"),
        (lambda pa: pa.update(max_waypoints=33), "path.max_waypoints"),
        (lambda pa: pa["waypoints"].update(z=[1, 2]), "path.waypoints.z"),
        (lambda pa: pa["waypoints"].update(theta="s"), "path.waypoints.theta"),
        (lambda pa: pa.update(given={"theta": "s"}), "path.given.theta"),
    ],
)
def test_scene_file_mistakes(change, key):
    import copy

    data = copy.deepcopy(BASE)
    change(data["path"])
    with pytest.raises(SceneError) as e:
        scene_mod.parse(data, "w.toml")
    assert e.value.key == key and "\n" not in str(e.value)


def test_numeric_inverse_kinematics_on_the_spline():
    """Waypoints with path.ik = "numeric": the arm's joints are numeric inverse kinematics of the
    spline's pose (tests/test_waypoints_numik.py checks its C against the closed form and the LP)."""
    import copy
    from contactgen.derive import pipeline as generate

    data = copy.deepcopy(BASE)
    data["path"]["ik"] = "numeric"
    d = generate.derive(scene_mod.parse(data, "w.toml"))
    assert [str(u) for ik in d.path.ik for u in ik.unknown] == ["q1", "q2"]
    assert d.path.solved["x"] == "waypoints" and d.path.solved["q1"].startswith("numeric inverse kinematics")
