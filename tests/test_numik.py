"""Numeric inverse kinematics (codegen/derive/numik.py): the landed scenes built with `[path] ik = "numeric"`
agree with their closed-form builds (generated/), the numeric q', q'' with finite differences of the
numeric q, and the caller-seeded NAME_ik_path reports a lost branch instead of a wrong OK."""

import re

import numpy as np
import pytest

from contactgen.api import api

from cload import GENERATED, ROOT

SCENES = ["paper_pr", "paper_rr", "squeeze", "block_waypoints"]  # block_waypoints: the IK on the runtime spline


def numeric_variant(name, tmp):
    """scenes/NAME.toml as NAME_num with path.ik = "numeric", generated and compiled under tmp."""
    text = (ROOT / "scenes" / f"{name}.toml").read_text()
    text = re.sub(r'^name = "[^"]*"', f'name = "{name}_num"', text, count=1, flags=re.M)
    text = re.sub(r"^\[path\]$", '[path]\nik = "numeric"', text, count=1, flags=re.M)
    f = tmp / f"{name}_num.toml"
    f.write_text(text)
    out = api.generate(f, tmp / "gen", budget=240)  # a shared machine: wall-clock budget
    return api.load(out)


# each scene's numeric build is a SymPy derivation (10-30 s on a shared machine): slow
@pytest.fixture(scope="module", params=[pytest.param(n, marks=pytest.mark.slow) for n in SCENES])
def pair(request, tmp_path_factory):
    name = request.param
    num = numeric_variant(name, tmp_path_factory.mktemp(name))
    return name, num, api.load(GENERATED / name)


def _grid(sc, n=301):
    lo, hi = sc.range()
    return np.linspace(lo, hi, n)


def test_path_and_controls_agree_with_closed_form(pair):
    name, num, closed = pair
    s = _grid(closed)
    (qa, st_a), (qb, st_b) = (sc._vec3("path", sc.sizes["NQ"], (s,), None, False) for sc in (num, closed))
    assert np.array_equal(st_a, st_b)
    ok = st_b == 0
    assert ok.sum() > 250
    for x, y in zip(qa, qb):
        assert np.max(np.abs(x[ok] - y[ok])) < 1e-10
    for sd, sdd in ((0.7, -1.3), (0.0, 2.0), (-1.1, 0.4)):
        (ca, sa), (cb, sb) = (
            sc._vec3("controls", sc.sizes["NQ_R"], (s, np.full_like(s, sd), np.full_like(s, sdd)), None, False)
            for sc in (num, closed)
        )
        assert np.array_equal(sa, sb)
        for x, y in zip(ca, cb):
            assert np.max(np.abs(x[sa == 0] - y[sa == 0])) < 1e-10


def test_bounds_agree_with_closed_form(pair):
    name, num, closed = pair
    s = _grid(closed, 121)
    for mode in ("paper", "consistent"):
        for sd in (0.0, 0.3, -0.8, 2.0):
            a = num.bounds(s, np.full_like(s, sd), mode, check=False)
            b = closed.bounds(s, np.full_like(s, sd), mode, check=False)
            assert np.array_equal(a.status, b.status) and np.array_equal(a.n, b.n)
            for k in range(b.lo.shape[-1]):
                live = (b.status == 0) & (b.n > k)
                assert np.all(np.abs(a.lo[live, k] - b.lo[live, k]) <= 1e-12 * (1 + np.abs(b.lo[live, k])))
                assert np.all(np.abs(a.hi[live, k] - b.hi[live, k]) <= 1e-12 * (1 + np.abs(b.hi[live, k])))


def test_derivatives_match_finite_differences_of_numeric_q(pair):
    """Independent of the implicit-function formulas: central differences of the solver's own q."""
    name, num, _ = pair
    lo, hi = num.range()
    h = 1e-5
    s = np.linspace(lo + 10 * h, hi - 10 * h, 60)
    q0, dq0, ddq0 = num.path(s)
    qp, dqp, _ = num.path(s + h)
    qm, dqm, _ = num.path(s - h)
    nr = num.sizes["NQ_R"]
    fd1 = (qp - qm)[:, -nr:] / (2 * h)
    fd2 = (qp - 2 * q0 + qm)[:, -nr:] / (h * h)
    fd2b = (dqp - dqm)[:, -nr:] / (2 * h)
    scale = 1 + np.abs(ddq0[:, -nr:])
    assert np.max(np.abs(fd1 - dq0[:, -nr:]) / (1 + np.abs(dq0[:, -nr:]))) < 1e-7
    assert np.max(np.abs(fd2b - ddq0[:, -nr:]) / scale) < 1e-6
    assert np.max(np.abs(fd2 - ddq0[:, -nr:]) / scale) < 1e-3  # second difference: ~eps / h^2


def _ik_path(sc, name, s, seed):
    ffi, nq, nr = sc.ffi, sc.sizes["NQ"], sc.sizes["NQ_R"]
    q, dq, ddq = (ffi.new(f"double[{nq}]") for _ in range(3))
    sd = ffi.new(f"double[{nr}]", list(seed)) if seed is not None else ffi.NULL
    st = sc.fn("ik_path")(sc._p(None), s, sd, q, dq, ddq)
    return st, np.array(list(q)), np.array(list(dq)), np.array(list(ddq))


def test_seeded_ik_path(pair):
    """From the previous solution: NAME_path's values; from a seed farther than IK_JUMP: DOMAIN."""
    name, num, closed = pair
    nr = num.sizes["NQ_R"]
    s = _grid(closed, 41)[1:-1]
    q, dq, ddq = closed.path(s)
    prev = q[0, -nr:]
    for i, si in enumerate(s):
        st, qi, dqi, ddqi = _ik_path(num, name, si, prev)
        assert st == 0
        assert np.max(np.abs(qi - q[i])) < 1e-10 and np.max(np.abs(dqi - dq[i])) < 1e-10
        assert np.max(np.abs(ddqi - ddq[i])) < 1e-9
        prev = qi[-nr:]
    st0, q0, _, _ = _ik_path(num, name, s[5], None)
    assert st0 == 0 and np.max(np.abs(q0 - q[5])) < 1e-10
    far = q[5, -nr:] + 1.5
    st, qf, _, _ = _ik_path(num, name, s[5], far)
    assert st == num.sizes["DOMAIN"] or (st == 0 and np.max(np.abs(qf[-nr:] - far)) <= 0.5)
    assert _ik_path(num, name, float("nan"), prev)[0] == num.sizes["NONFINITE"]
    assert _ik_path(num, name, closed.range()[1] + 1.0, prev)[0] == num.sizes["DOMAIN"]


def test_other_branch_seed_is_domain(pair):
    """paper_rr seeded exactly on the elbow-down solution (the elbow reflected across the line from
    the shoulder to the fingertip, checked here by forward kinematics): a valid solution, but not
    the scene's branch (det J's sign): DOMAIN, never OK."""
    name, num, closed = pair
    if name != "paper_rr":
        pytest.skip("paper_rr's RR arm")
    v = num.param_dict()
    for si in _grid(closed, 9)[1:-1]:
        q = closed.path(np.array([si]))[0][0]
        q1, q2 = q[3:]
        r1 = q1 + 2 * np.arctan2(v["l2"] * np.sin(q2), v["l1"] + v["l2"] * np.cos(q2))
        tip = lambda a, b: _rot(a) @ [v["l1"], 0] + _rot(a + b) @ [v["l2"], 0]
        assert np.max(np.abs(tip(r1, -q2) - tip(q1, q2))) < 1e-12
        assert _ik_path(num, name, si, [r1, -q2])[0] == num.sizes["DOMAIN"]
        assert _ik_path(num, name, si, [q1 + 0.01, q2 - 0.01])[0] == 0


def test_out_of_reach_is_domain_not_ok(pair):
    """paper_rr with shorter links: where the closed form is out of its reach the numeric build is
    not OK either (DOMAIN or SINGULAR), in the path and the bounds."""
    name, num, closed = pair
    if name != "paper_rr":
        pytest.skip("paper_rr's links")
    s = _grid(closed, 201)
    for l1 in (1.0, 0.9, 0.8):  # out of reach from s[194], s[132], s[86] on
        pa, pb = num.params(l1=l1, l2=l1), closed.params(l1=l1, l2=l1)
        (_, st_a), (_, st_b) = (sc._vec3("path", sc.sizes["NQ"], (s,), p, False) for sc, p in ((num, pa), (closed, pb)))
        assert np.any(st_b != 0)
        assert not np.any((st_a == 0) & (st_b != 0))
        assert np.array_equal(st_a == 0, st_b == 0)  # and OK where the closed form is
        ba = num.bounds(s, np.zeros_like(s), "paper", params=pa, check=False)
        bb = closed.bounds(s, np.zeros_like(s), "paper", params=pb, check=False)
        assert not np.any((ba.status <= 1) & (bb.status > 1))


def _rot(a):
    return np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])


@pytest.mark.skipif(not (GENERATED / "block_3r" / "block_3r.c").exists(), reason="generated/block_3r")
@pytest.mark.parametrize("case", [None, "fig3", "fig4"])
def test_block_3r_fingertip_on_contact_point(case):
    """scenes/block_3r.toml (numeric IK, q3 given): forward kinematics written here, from the
    scene file's numbers, puts the fingertip on the object's point C to 1e-10, q3 is the given
    expression, and q', q'' match central differences of q."""
    import tomllib

    spec = tomllib.loads((ROOT / "scenes" / "block_3r.toml").read_text())
    v = {k: p["value"] for k, p in spec["parameters"].items()}
    sc = api.load(GENERATED / "block_3r")
    p = None
    if case is not None:
        v["h"] = {"fig3": 0.3 * v["l"], "fig4": v["l"]}[case]
        p = sc.params(h=v["h"])
    lo, hi = np.arcsin(v["d"] / (2 * v["l"])), np.pi / 2
    s = np.linspace(lo, hi, 101)
    q, dq, ddq = sc.path(s, params=p)
    for qi, si in zip(q, s):
        x, y, th, q1, q2, q3 = qi
        assert th == si
        tip = (
            np.array([v["bx"], v["by"]])
            + _rot(q1) @ [v["l1"], 0]
            + _rot(q1 + q2) @ [v["l2"], 0]
            + _rot(q1 + q2 + q3) @ [v["l3"], 0]
        )
        c = np.array([x, y]) + _rot(th) @ [v["h"] - v["l"], v["w"]]
        assert np.max(np.abs(tip - c)) < 1e-10
        assert abs(q3 - (-0.3 - 0.4 * (si - 0.4))) < 1e-14
        assert abs(y - (np.sin(th) * v["l"] + np.cos(th) * v["w"])) < 1e-12  # corner B on the floor
    h = 1e-5
    t = np.linspace(lo + 1e-3, hi - 1e-3, 30)
    qp, dqp, _ = sc.path(t + h, params=p)
    qm, dqm, _ = sc.path(t - h, params=p)
    _, dq0, ddq0 = sc.path(t, params=p)
    assert np.max(np.abs((qp - qm) / (2 * h) - dq0)) < 1e-7
    assert np.max(np.abs((dqp - dqm) / (2 * h) - ddq0)) < 1e-6


@pytest.mark.slow
def test_redundant_arm_centring(tmp_path):
    """block_3r's arm without a given joint, path.ik_centre instead: the fingertip on C to 1e-10
    (numpy forward kinematics) and q - centre orthogonal to the null space of the fingertip's
    Jacobian (the stationarity of |q - centre|^2 on the constraint), the null space by SVD here."""
    import tomllib

    text = (ROOT / "scenes" / "block_3r.toml").read_text().replace('name = "block_3r"', 'name = "block_3c"')
    text = re.sub(r"^given = .*$", "ik_centre = { arm = { q1 = 0.5, q2 = -1.2, q3 = -0.5 } }", text, flags=re.M)
    f = tmp_path / "block_3c.toml"
    f.write_text(text)
    sc = api.load(api.generate(f, tmp_path / "gen", budget=240))
    v = {k: p["value"] for k, p in tomllib.loads(text)["parameters"].items()}
    centre = np.array([0.5, -1.2, -0.5])
    s = np.linspace(*sc.range(), 61)
    q, dq, ddq = sc.path(s)
    worst = 0.0
    for qi in q:
        x, y, th, q1, q2, q3 = qi
        j2 = np.array([v["bx"], v["by"]]) + _rot(q1) @ [v["l1"], 0]
        j3 = j2 + _rot(q1 + q2) @ [v["l2"], 0]
        tip = j3 + _rot(q1 + q2 + q3) @ [v["l3"], 0]
        c = np.array([x, y]) + _rot(th) @ [v["h"] - v["l"], v["w"]]
        assert np.max(np.abs(tip - c)) < 1e-10
        J = np.array([[-(tip - o)[1], (tip - o)[0]] for o in (np.array([v["bx"], v["by"]]), j2, j3)]).T
        null = np.linalg.svd(J)[2][-1]
        worst = max(worst, abs(null @ (qi[3:] - centre)) / (1 + np.linalg.norm(qi[3:] - centre)))
    assert worst < 1e-10
    h = 1e-5
    t = s[1:-1]
    qp, qm = sc.path(t + h)[0], sc.path(t - h)[0]
    assert np.max(np.abs((qp - qm) / (2 * h) - sc.path(t)[1])) < 1e-7


def test_unreachable_numeric_arm_is_refused_in_one_line(tmp_path):
    """block_3r with a shorter upper arm: the continuation fails inside the range, and the scene
    is refused naming path.branch.arm and the s where it fails (no traceback, no C)."""
    from contactgen.errors import SceneError

    text = (ROOT / "scenes" / "block_3r.toml").read_text()
    text = re.sub(r"^l1 = \{ value = 1.2,", "l1 = { value = 0.7,", text, flags=re.M)
    f = tmp_path / "short.toml"
    f.write_text(text)
    with pytest.raises(SceneError) as e:
        api.generate(f, tmp_path / "gen", budget=240)
    msg = str(e.value)
    assert "\n" not in msg and "path.branch.arm" in msg
    assert "numeric inverse kinematics" in msg
    assert not (tmp_path / "gen").exists() or not any((tmp_path / "gen").rglob("*.c"))


@pytest.mark.slow
def test_cli_ik_numeric_forces_numeric(tmp_path):
    """`contactgen generate --ik numeric` builds paper_rr as path.ik = "numeric" does: the same C text."""
    import subprocess
    import sys

    out = tmp_path / "cli"
    subprocess.run(
        [
            sys.executable,
            "-m",
            "contactgen",
            "generate",
            "--quiet",
            "--ik",
            "numeric",
            "--out",
            str(out),
            str(ROOT / "scenes" / "paper_rr.toml"),
        ],
        check=True,
        cwd=ROOT,
    )
    text = (ROOT / "scenes" / "paper_rr.toml").read_text()
    f = tmp_path / "paper_rr.toml"
    f.write_text(re.sub(r"^\[path\]$", '[path]\nik = "numeric"', text, count=1, flags=re.M))
    out2 = tmp_path / "key"
    subprocess.run(
        [sys.executable, "-m", "contactgen", "generate", "--quiet", "--out", str(out2), str(f)], check=True, cwd=ROOT
    )
    a = (out / "paper_rr" / "paper_rr.c").read_text()
    b = (out2 / "paper_rr" / "paper_rr.c").read_text()
    assert "paper_rr_ik_path" in a
    strip = lambda t: re.sub(r"Generated by contactgen .* from .*\n", "", t)
    assert strip(a) == strip(b)
    assert strip(a) != strip((GENERATED / "paper_rr" / "paper_rr.c").read_text())
