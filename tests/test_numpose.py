"""The object's pose solved numerically at run time (codegen/derive/numpose.py): scenes/tilted_rail.toml (no
closed form within the 2 s CPU budget) against the rail's geometry written here, its derivatives
against finite differences, its arm against forward kinematics, the statuses where the arm cannot
reach; and paper_pr forced to a numeric pose (path.pose = "numeric") against its closed form."""

import re
import time

import numpy as np
import pytest

from contactgen.api import api

from cload import GENERATED, ROOT


def _rot(a):
    return np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])


@pytest.fixture(scope="module")
def rail():
    return api.load(GENERATED / "tilted_rail")


def test_tilted_rail_generates_fast(tmp_path):
    """SymPy's pose solve is cut at 2 s of CPU, then the numeric pose: the whole generation well under 20 s."""
    t0 = time.process_time()
    out = api.generate(ROOT / "scenes" / "tilted_rail.toml", tmp_path, budget=240)
    assert time.process_time() - t0 < 12.0
    assert "tilted_rail_ik_object_fj" in (out / "tilted_rail.c").read_text()  # the numeric pose's system


@pytest.mark.parametrize("beta", [0.2, 0.35, -0.1])
def test_tilted_rail_pose_on_the_line(rail, beta):
    """Both bottom corners on the line through 0 with normal (-sin beta, cos beta), theta = beta, and
    the analytic y = (x sin beta + b) / cos beta, y' = tan beta, y'' = theta' = theta'' = 0."""
    p = rail.params(beta=beta)
    v = rail.param_dict(p)
    a, b = v["a"], v["b"]
    lo, hi = rail.range(p)
    s = np.linspace(lo, hi, 201)
    q, dq, ddq = rail.path(s, params=p)
    n = np.array([-np.sin(beta), np.cos(beta)])
    for i in range(len(s)):
        x, y, th = q[i, :3]
        for corner in ([-a, -b], [a, -b]):
            assert abs(n @ (np.array([x, y]) + _rot(th) @ corner)) < 1e-10
    assert np.max(np.abs(q[:, 0] - s)) == 0
    assert np.max(np.abs(q[:, 2] - beta)) < 1e-10
    assert np.max(np.abs(q[:, 1] - (s * np.sin(beta) + b) / np.cos(beta))) < 1e-10
    assert np.max(np.abs(dq[:, 1] - np.tan(beta))) < 1e-10
    assert np.max(np.abs(dq[:, 2])) < 1e-10 and np.max(np.abs(ddq[:, 1:3])) < 1e-10
    # the fingertip (forward kinematics of the RR arm) on the box's point P = (-a, 0)
    base = np.array([v["bx"], v["by"]])
    for i in range(len(s)):
        q1, q2 = q[i, 3:]
        tip = base + _rot(q1) @ [v["l1"], 0] + _rot(q1 + q2) @ [v["l2"], 0]
        assert np.max(np.abs(tip - (q[i, :2] + _rot(q[i, 2]) @ [-a, 0]))) < 1e-10


def test_tilted_rail_derivatives_match_finite_differences(rail):
    """q' and q'' (the implicit function theorem) against central differences of the solver's own q."""
    lo, hi = rail.range()
    h = 1e-5
    s = np.linspace(lo + 10 * h, hi - 10 * h, 60)
    q0, dq0, ddq0 = rail.path(s)
    qp, dqp, _ = rail.path(s + h)
    qm, dqm, _ = rail.path(s - h)
    fd1 = (qp - qm) / (2 * h)
    fd2b = (dqp - dqm) / (2 * h)
    assert np.max(np.abs(fd1 - dq0) / (1 + np.abs(dq0))) < 1e-7
    assert np.max(np.abs(fd2b - ddq0) / (1 + np.abs(ddq0))) < 1e-6
    assert np.max(np.abs((qp - 2 * q0 + qm) / (h * h) - ddq0) / (1 + np.abs(ddq0))) < 1e-3


def test_tilted_rail_out_of_reach_is_not_ok(rail):
    """Short links: where the fingertip's target is farther from the shoulder than l1 + l2 (the geometry
    here), neither the path nor the bounds are OK; where it is well inside, both are."""
    v = rail.param_dict()
    p = rail.params(l1=0.5, l2=0.45)
    lo, hi = rail.range(p)
    s = np.linspace(lo, hi, 101)
    beta, a, b = v["beta"], v["a"], v["b"]
    y = (s * np.sin(beta) + b) / np.cos(beta)
    target = np.stack([s, y], axis=1) + (_rot(beta) @ [-a, 0])
    dist = np.linalg.norm(target - [v["bx"], v["by"]], axis=1)
    _, st = rail._vec3("path", rail.sizes["NQ"], (s,), p, False)
    out, inside = dist > 0.95, dist < 0.95 - 1e-3
    assert out.any() and inside.any()
    assert np.all(st[out] != 0) and np.all(st[inside] == 0)
    bd = rail.bounds(s, np.zeros_like(s), "consistent", params=p, check=False)
    assert np.all(bd.status[out] > 1)


def test_tilted_rail_braking_bound_is_friction_and_gravity(rail):
    """Sliding up the rail (s_dot > 0) the finger can only push: the least s'' = x'' is friction and
    gravity alone, -g (sin beta + tan mu cos beta) cos beta (the box's acceleration along the rail, in x)."""
    v = rail.param_dict()
    s = np.linspace(0.05, 0.45, 9)
    bd = rail.bounds(s, np.full_like(s, 1.0), "consistent")
    want = -v["g"] * (np.sin(v["beta"]) + np.tan(v["mu"]) * np.cos(v["beta"])) * np.cos(v["beta"])
    assert np.all(bd.n >= 1)
    assert np.max(np.abs(bd.lo[:, 0] - want)) < 1e-9


# paper_pr with a numeric pose: a SymPy derivation of ~6-9 s here
@pytest.fixture(scope="module")
def paper_pair(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("paper_pose")
    text = (ROOT / "scenes" / "paper_pr.toml").read_text()
    text = re.sub(r'^name = "[^"]*"', 'name = "paper_pr_np"', text, count=1, flags=re.M)
    text = re.sub(r"^\[path\]$", '[path]\npose = "numeric"', text, count=1, flags=re.M)
    f = tmp / "paper_pr_np.toml"
    f.write_text(text)
    out = api.generate(f, tmp / "gen", budget=240)
    assert "paper_pr_np_ik_object_fj" in (out / "paper_pr_np.c").read_text()
    return api.load(out), api.load(GENERATED / "paper_pr")


def test_paper_pr_numeric_pose_agrees_with_closed_form(paper_pair):
    num, closed = paper_pair
    for case in (None, "fig4"):
        pa = num.params(h=num.param_dict()["l"]) if case else None
        pb = closed.params(h=closed.param_dict()["l"]) if case else None
        lo, hi = closed.range(pb)
        # the exact ends left out: there the apex is at the end of the lower face (tau 0), which the
        # numeric pose may round to just outside [0, 1] (DOMAIN, never a wrong OK; asserted below)
        s = np.linspace(lo, hi, 303)[1:-1]
        (qa, st_a), (qb, st_b) = (
            sc._vec3("path", sc.sizes["NQ"], (s,), p, False) for sc, p in ((num, pa), (closed, pb))
        )
        assert np.array_equal(st_a, st_b)
        ok = st_b == 0
        assert ok.sum() > 250
        for x, y in zip(qa, qb):
            assert np.max(np.abs(x[ok] - y[ok]) / (1 + np.abs(y[ok]))) < 1e-10
        st_end = num._vec3("path", num.sizes["NQ"], (np.array([lo, hi]),), pa, False)[1]
        assert np.all((st_end == 0) | (st_end == num.sizes["DOMAIN"]))
        s = s[::3]
        for mode in ("paper", "consistent"):
            for sd in (0.0, 0.3, -0.8, 2.0):
                a = num.bounds(s, np.full_like(s, sd), mode, params=pa, check=False)
                b = closed.bounds(s, np.full_like(s, sd), mode, params=pb, check=False)
                assert np.array_equal(a.status, b.status) and np.array_equal(a.n, b.n)
                for k in range(b.lo.shape[-1]):
                    live = (b.status == 0) & (b.n > k)
                    assert np.all(np.abs(a.lo[live, k] - b.lo[live, k]) <= 1e-12 * (1 + np.abs(b.lo[live, k])))
                    assert np.all(np.abs(a.hi[live, k] - b.hi[live, k]) <= 1e-12 * (1 + np.abs(b.hi[live, k])))


def test_bad_path_pose_is_one_line_naming_the_key(tmp_path):
    import subprocess
    import sys

    text = (ROOT / "scenes" / "tilted_rail.toml").read_text().replace("[path]\n", '[path]\npose = "sympy"\n', 1)
    f = tmp_path / "bad.toml"
    f.write_text(text)
    r = subprocess.run(
        [sys.executable, "-m", "contactgen", "generate", "-o", str(tmp_path / "o"), str(f)],
        capture_output=True,
        text=True,
    )
    assert r.returncode != 0 and "Traceback" not in r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "path.pose" in lines[0] and '"numeric"' in lines[0]


def _ik_path(sc, s, seed):
    ffi, nq, nr = sc.ffi, sc.sizes["NQ"], sc.sizes["NQ_R"]
    q, dq, ddq = (ffi.new(f"double[{nq}]") for _ in range(3))
    sd = ffi.new(f"double[{nr}]", list(seed)) if seed is not None else ffi.NULL
    st = sc.fn("ik_path")(sc._p(None), s, sd, q, dq, ddq)
    return st, np.array(list(q))


def test_tilted_rail_seeded_ik_path(rail):
    """The caller's seed chooses the arm's branch: the previous solution gives NAME_path's q; the other
    elbow (reflected across shoulder-fingertip, checked by forward kinematics) is DOMAIN, never OK."""
    v = rail.param_dict()
    lo, hi = rail.range()
    s = np.linspace(lo, hi, 23)[1:-1]
    q = rail.path(s).q
    tip = lambda a, b: _rot(a) @ [v["l1"], 0] + _rot(a + b) @ [v["l2"], 0]
    for i, si in enumerate(s):
        st, qi = _ik_path(rail, si, q[max(i - 1, 0), 3:])
        assert st == 0 and np.max(np.abs(qi - q[i])) < 1e-10
        q1, q2 = q[i, 3:]
        r1 = q1 + 2 * np.arctan2(v["l2"] * np.sin(q2), v["l1"] + v["l2"] * np.cos(q2))
        assert np.max(np.abs(tip(r1, -q2) - tip(q1, q2))) < 1e-12
        assert _ik_path(rail, si, [r1, -q2])[0] == rail.sizes["DOMAIN"]


def test_tilted_rail_degenerate_box_is_not_ok(rail):
    """A box of half-width 1e-9: both corners nearly one point, theta barely fixed by the contacts (the
    pose's Jacobian nearly singular): SINGULAR or DOMAIN in the path and the bounds, never OK."""
    p = rail.params(a=1e-9)
    s = np.linspace(0.0, 0.5, 11)
    _, st = rail._vec3("path", rail.sizes["NQ"], (s,), p, False)
    assert np.all(np.isin(st, [rail.sizes["SINGULAR"], rail.sizes["DOMAIN"]]))
    bd = rail.bounds(s, np.zeros_like(s), "consistent", params=p, check=False)
    assert np.all(np.isin(bd.status, [rail.sizes["SINGULAR"], rail.sizes["DOMAIN"]]))


def test_two_poses_without_a_branch_are_refused_in_one_line(tmp_path):
    """Without path.branch.object the upright box and the box upside down (theta = beta + pi) both put
    the corners on the rail: refused, naming path.branch.object, as for closed-form branches."""
    import subprocess
    import sys

    text = (ROOT / "scenes" / "tilted_rail.toml").read_text()
    text = text.replace("branch = { object = { theta = 0.0 }, arm", "branch = { arm")
    assert "object = {" not in text
    f = tmp_path / "two.toml"
    f.write_text(text)
    r = subprocess.run(
        [sys.executable, "-m", "contactgen", "generate", "-o", str(tmp_path / "o"), str(f)],
        capture_output=True,
        text=True,
    )
    assert r.returncode != 0 and "Traceback" not in r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "path.branch.object" in lines[0] and "2 branches" in lines[0], lines


@pytest.mark.slow
def test_redundant_arm_with_numeric_pose(tmp_path):
    """block_3r's 3R arm without its given wrist (path.ik_centre instead) and a numeric pose: the block's
    corner B on the floor and its face on the apex (the geometry here), the fingertip on C (numpy
    forward kinematics), q - centre orthogonal to the fingertip Jacobian's null space (SVD here)."""
    import tomllib

    text = (ROOT / "scenes" / "block_3r.toml").read_text().replace('name = "block_3r"', 'name = "block_3p"')
    text = re.sub(
        r"^given = .*$", 'pose = "numeric"\nik_centre = { arm = { q1 = 0.5, q2 = -1.2, q3 = -0.5 } }', text, flags=re.M
    )
    f = tmp_path / "block_3p.toml"
    f.write_text(text)
    out = api.generate(f, tmp_path / "gen", budget=240)
    assert "block_3p_ik_object_fj" in (out / "block_3p.c").read_text()
    sc = api.load(out)
    v = {k: p["value"] for k, p in tomllib.loads(text)["parameters"].items()}
    centre = np.array([0.5, -1.2, -0.5])
    lo, hi = sc.range()
    s = np.linspace(lo, hi, 61)[1:-1]
    q = sc.path(s)[0]
    worst = 0.0
    for qi in q:
        x, y, th, q1, q2, q3 = qi
        B = np.array([x, y]) + _rot(th) @ [-v["l"], -v["w"]]
        n_lower = _rot(th) @ [0, -1]  # outward normal of the lower face
        assert abs(B[1]) < 1e-10 and abs(n_lower @ (np.array([0, v["d"]]) - B)) < 1e-10
        j2 = np.array([v["bx"], v["by"]]) + _rot(q1) @ [v["l1"], 0]
        j3 = j2 + _rot(q1 + q2) @ [v["l2"], 0]
        tip = j3 + _rot(q1 + q2 + q3) @ [v["l3"], 0]
        assert np.max(np.abs(tip - (np.array([x, y]) + _rot(th) @ [v["h"] - v["l"], v["w"]]))) < 1e-10
        J = np.array([[-(tip - o)[1], (tip - o)[0]] for o in (np.array([v["bx"], v["by"]]), j2, j3)]).T
        null = np.linalg.svd(J)[2][-1]
        worst = max(worst, abs(null @ (qi[3:] - centre)) / (1 + np.linalg.norm(qi[3:] - centre)))
    assert worst < 1e-10


def test_tilted_rail_controls_are_the_chain_rule_of_the_path(rail):
    """NAME_controls from the numeric path: q_r, q_r' s_dot, q_r'' s_dot^2 + q_r' s_ddot."""
    lo, hi = rail.range()
    s = np.linspace(lo, hi, 41)
    q, dq, ddq = rail.path(s)
    for sd, sdd in ((0.7, -1.3), (0.0, 2.0), (-1.1, 0.4)):
        c = rail.controls(s, np.full_like(s, sd), np.full_like(s, sdd))
        assert np.max(np.abs(c[0] - q[:, 3:])) < 1e-12
        assert np.max(np.abs(c[1] - dq[:, 3:] * sd)) < 1e-12
        assert np.max(np.abs(c[2] - (ddq[:, 3:] * sd * sd + dq[:, 3:] * sdd))) < 1e-11
