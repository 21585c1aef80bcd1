"""The generated C's path, phase terms, slips, cones, controls and statuses.

Everything is checked against tests/reference.py (numpy only: the scene's
geometry from its TOML, finite differences of the C's q(s)) or against the
documented interface (docs/c-interface.md). No import of codegen.
"""

import math

import numpy as np
import pytest
from scipy.optimize import linprog

import cload
import reference as R

SCENES = cload.scenes()
SCENE_IDS = [n for n, _ in SCENES]


def _param_keys():
    return [(n, lab) for n, _ in SCENES for lab, _ in R.parameter_sets(cload.scene_data(n))]


PKEYS = _param_keys()
PIDS = [f"{n}-{lab.replace(' ', '_')}" for n, lab in PKEYS]

POS_TOL = 1e-10  # contact position residuals (scene length units)
DQ_TOL = 1e-8  # C q' vs finite differences, relative to max(1, |value|)
DDQ_TOL = 1e-7  # C q'' vs finite differences (FD error ~1e-8 at the ends)
PHASE_TOL = 1e-9  # phase vs phase_alt
SLIP_TOL = 1e-8


class Setup:
    def __init__(self, scene, label):
        self.scene, self.label = scene, label
        self.lib = cload.require(scene)
        self.data = cload.scene_data(scene)
        self.values = dict(R.parameter_sets(self.data))[label]
        self.p = self.lib.params_from(self.values)
        self.model = R.Model(self.data, self.values)
        st, self.a, self.b = self.lib.range(self.p)
        assert st == self.lib.OK, f"{scene} [{label}]: range returned status {st}"
        self.qf = self.lib.qfun(self.p)

    def s_grid(self, ends=True, n=41):
        a, b = self.a, self.b
        pts = list(a + (b - a) * np.linspace(0.0, 1.0, n)[1:-1])
        pts += [a + o for o in (1e-6, 1e-5, 1e-4, 1e-3)] + [b - o for o in (1e-6, 1e-5, 1e-4, 1e-3)]
        if ends:
            pts += [a, b]
        return sorted(float(x) for x in pts)

    def where(self, s):
        return f"{self.scene} [{self.label}] s={s!r}"

    def fd(self, s):
        return R.fd_derivatives(self.qf, s, self.a, self.b, knots=self.model.knots)  # within a waypoint piece


def setup(scene, label="defaults"):
    return Setup(scene, label)


def rel(a, b):
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b)) / np.maximum(1.0, np.abs(np.asarray(b)))))


def listing(bad, limit=12):
    more = f"\n... and {len(bad) - limit} more" if len(bad) > limit else ""
    return "\n".join(bad[:limit]) + more


# ---------------------------------------------------------------------------
# parameters and range


@pytest.mark.parametrize("scene", SCENE_IDS)
def test_default_params_match_scene_file(scene):
    lib = cload.require(scene)
    data = cload.scene_data(scene)
    want = R.default_values(data)
    # the margins the generator adds (docs/c-interface.md, "Margins"): 0 by default
    want.update({k: 0.0 for k in R.margin_fields(data)})
    want["margin_fmax"] = 0.0  # the force cap (0: none)
    got = lib.param_dict(lib.default_params())
    assert set(got) == set(want), f"{scene}: params fields {sorted(got)} vs scene parameters {sorted(want)}"
    bad = [f"{k}: C {got[k]!r}, scene {want[k]!r}" for k in want if got[k] != pytest.approx(want[k], rel=1e-15)]
    assert not bad, f"{scene}: default parameters differ:\n" + "\n".join(bad)


@pytest.mark.parametrize("scene", SCENE_IDS)
def test_case_function_matches_scene_file(scene):
    lib = cload.require(scene)
    if not hasattr(lib.lib, f"{scene}_case"):
        pytest.skip(f"{scene}_case is not generated")
    data = cload.scene_data(scene)
    bad = []
    for i, case in enumerate(data.get("case", [])):
        st, p, start, goal = lib.case(i)
        values = R.case_values(data, case)
        if st != lib.OK:
            bad.append(f"case {i} ({case['name']}): status {st}")
            continue
        got = lib.param_dict(p)
        for k, v in values.items():
            if got[k] != pytest.approx(v, rel=1e-14, abs=1e-15):
                bad.append(f"case {case['name']}: {k} = {got[k]!r}, scene {v!r}")
        want_s = [R.evaluate(x, values) for x in case["start"]]
        want_g = [R.evaluate(x, values) for x in case["goal"]]
        if rel(start, want_s) > 1e-14 or rel(goal, want_g) > 1e-14:
            bad.append(f"case {case['name']}: start {start} goal {goal}, scene {want_s} {want_g}")
    assert not bad, f"{scene}:\n" + "\n".join(bad)


@pytest.mark.parametrize("scene,label", PKEYS, ids=PIDS)
def test_range_matches_scene_file(scene, label):
    S = setup(scene, label)
    want = S.model.s_range
    assert rel([S.a, S.b], want) < 1e-14, f"{scene} [{label}]: C range [{S.a!r}, {S.b!r}], scene {want}"


# ---------------------------------------------------------------------------
# the path


@pytest.mark.parametrize("scene,label", PKEYS, ids=PIDS)
def test_path_status_ok_across_range(scene, label):
    S = setup(scene, label)
    bad = [f"{S.where(s)}: path status {st}" for s in S.s_grid() for st in [S.lib.path(S.p, s)[0]] if st != S.lib.OK]
    assert not bad, listing(bad)


@pytest.mark.parametrize("scene,label", PKEYS, ids=PIDS)
def test_path_satisfies_every_contact_constraint(scene, label):
    """Sliding: the point on its edge's line; fixed: the point on its 'at' point. To 1e-10."""
    S = setup(scene, label)
    bad = []
    for s in S.s_grid():
        q = S.qf(s)
        for st in S.model.contact_states(q):
            r = float(np.max(np.abs(st.residual)))
            if r > POS_TOL * max(1.0, float(np.max(np.abs(q[:2])))):
                bad.append(f"{S.where(s)}: contact {st.name} ({st.mode}) position residual {r:.3g}")
    assert not bad, listing(bad)


@pytest.mark.parametrize("scene,label", PKEYS, ids=PIDS)
def test_path_contacts_stay_on_their_segments(scene, label):
    S = setup(scene, label)
    bad = []
    for s in S.s_grid():
        for st in S.model.contact_states(S.qf(s)):
            if st.segment_u is not None and not (-1e-12 <= st.segment_u <= 1 + 1e-12):
                bad.append(f"{S.where(s)}: contact {st.name} at {st.segment_u:.6g} along its segment (0..1)")
    assert not bad, listing(bad)


@pytest.mark.parametrize("scene,label", PKEYS, ids=PIDS)
def test_path_follows_s_and_given_coordinates(scene, label):
    S = setup(scene, label)
    names = ["x", "y", "theta"] + S.model.joint_names
    pa = S.data["path"]
    bad = []
    for s in S.s_grid():
        q = S.qf(s)
        if "s" in pa and abs(q[names.index(pa["s"])] - s) > 1e-15 * max(1.0, abs(s)):
            bad.append(f"{S.where(s)}: {pa['s']} = {q[names.index(pa['s'])]!r}, expected s")
        for k, e in pa.get("given", {}).items():
            want = R.evaluate(e, dict(S.values, s=s))
            if abs(q[names.index(k)] - want) > 1e-12 * max(1.0, abs(want)):
                bad.append(f"{S.where(s)}: {k} = {q[names.index(k)]!r}, given {e!r} = {want!r}")
    assert not bad, listing(bad)


def _deriv_check(S, ends_only, which):
    bad = []
    grid = [S.a, S.b] if ends_only else S.s_grid(ends=False)
    for s in grid:
        st, q, dq, ddq = S.lib.path(S.p, s)
        fd1, fd2 = S.fd(s)
        got, want, tol = (dq, fd1, DQ_TOL) if which == 1 else (ddq, fd2, DDQ_TOL)
        e = rel(got, want)
        if st != S.lib.OK or e > tol:
            bad.append(
                f"{S.where(s)}: status {st}, C q{chr(39) * which} = {np.array2string(got, precision=12)}, "
                f"finite differences {np.array2string(want, precision=12)} (rel. error {e:.3g} > {tol:g})"
            )
    return bad


@pytest.mark.parametrize("scene,label", PKEYS, ids=PIDS)
def test_path_first_derivative_matches_finite_differences(scene, label):
    bad = _deriv_check(setup(scene, label), False, 1)
    assert not bad, listing(bad)


@pytest.mark.parametrize("scene,label", PKEYS, ids=PIDS)
def test_path_second_derivative_matches_finite_differences(scene, label):
    bad = _deriv_check(setup(scene, label), False, 2)
    assert not bad, listing(bad)


@pytest.mark.parametrize("scene,label", PKEYS, ids=PIDS)
def test_path_derivatives_at_exact_range_ends(scene, label):
    S = setup(scene, label)
    bad = _deriv_check(S, True, 1) + _deriv_check(S, True, 2)
    assert not bad, listing(bad)


# ---------------------------------------------------------------------------
# phase terms, slips, controls


@pytest.mark.parametrize("which", ["u1", "u2"])
@pytest.mark.parametrize("scene,label", PKEYS, ids=PIDS)
def test_phase_robot_and_object_forms_agree(scene, label, which):
    """u1 = J_c q_r' = G_c^T q_o' and u2 = J_c q_r'' + J_c' q_r' - G_c^T' q_o' = G_c^T q_o'' (Eqn 14)."""
    S = setup(scene, label)
    k = 1 if which == "u1" else 2
    bad = []
    for s in S.s_grid():
        ph, alt = S.lib.phase(S.p, s), S.lib.phase_alt(S.p, s)
        if ph[0] != S.lib.OK or alt[0] != S.lib.OK:
            bad.append(f"{S.where(s)}: phase status {ph[0]}, phase_alt status {alt[0]}")
            continue
        a, b = ph[k], alt[k]
        e = float(np.max(np.abs(a - b))) / max(1.0, float(np.max(np.abs(b))))
        if e > PHASE_TOL:
            bad.append(
                f"{S.where(s)}: {which} phase {np.array2string(a, precision=14)} vs phase_alt "
                f"{np.array2string(b, precision=14)} (rel. {e:.3g})"
            )
    assert not bad, listing(bad)


def _slips(S):
    out = []
    for s in S.s_grid():
        st, c = S.lib.slip(S.p, s)
        pp = R.path_point(S.model, S.qf, s, S.a, S.b)
        out.append((s, st, c, [pp.slip[c_.name] for c_ in S.model.sliding]))
    return out


@pytest.mark.parametrize("scene,label", PKEYS, ids=PIDS)
def test_slip_signs_match_finite_differences(scene, label):
    S = setup(scene, label)
    names = [c.name for c in S.model.sliding]
    bad = []
    for s, st, c, ref in _slips(S):
        if st != S.lib.OK:
            bad.append(f"{S.where(s)}: slip status {st}")
            continue
        for name, x, y in zip(names, c, ref):
            if abs(y) >= R.SLIP_TOL and np.sign(x) != np.sign(y):
                bad.append(f"{S.where(s)}: contact {name}: C slip {x!r}, finite differences {y!r}")
    assert not bad, listing(bad)


@pytest.mark.parametrize("scene,label", PKEYS, ids=PIDS)
def test_slip_values_match_finite_differences(scene, label):
    S = setup(scene, label)
    names = [c.name for c in S.model.sliding]
    bad = []
    for s, st, c, ref in _slips(S):
        if st == S.lib.OK:
            for name, x, y in zip(names, c, ref):
                if abs(x - y) > SLIP_TOL * max(1.0, abs(y)):
                    bad.append(f"{S.where(s)}: contact {name}: C slip {x!r}, finite differences {y!r}")
    assert not bad, listing(bad)


@pytest.mark.parametrize("scene,label", PKEYS, ids=PIDS)
def test_controls_match_finite_differences_of_arm_path(scene, label):
    """qr = q_r(s), qr_dot = q_r' s_dot, qr_ddot = q_r' s'' + q_r'' s_dot^2."""
    S = setup(scene, label)
    rng = np.random.default_rng(7)
    bad = []
    for s in S.s_grid():
        q = S.qf(s)
        d1, d2 = S.fd(s)
        for sd, sdd in [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0)] + [tuple(rng.uniform(-4, 4, 2)) for _ in range(3)]:
            st, qr, dqr, ddqr = S.lib.controls(S.p, s, sd, sdd)
            w = f"{S.where(s)} s_dot={sd!r} s''={sdd!r}"
            if st != S.lib.OK:
                bad.append(f"{w}: controls status {st}")
                continue
            want = (q[3:], d1[3:] * sd, d1[3:] * sdd + d2[3:] * sd * sd)
            for name, got, exp, tol in zip(
                ("qr", "qr_dot", "qr_ddot"), (qr, dqr, ddqr), want, (1e-14, DQ_TOL, DDQ_TOL * max(1.0, sd * sd))
            ):
                if rel(got, exp) > tol:
                    bad.append(
                        f"{w}: {name} C {np.array2string(got, precision=12)}, "
                        f"expected {np.array2string(exp, precision=12)}"
                    )
    assert not bad, listing(bad)


# ---------------------------------------------------------------------------
# the cone F_A (Eqn 16)
#
# F_A acts on contact-space accelerations g = G_c^T a (a: object acceleration).
# The reference builds its own rows of G_c^T per contact (sliding: [n, r x n];
# fixed: [[1, 0, -r_y], [0, 1, r_x]]); the C's rows for a contact (in scene
# order, 1 per sliding and 2 per fixed contact) may be any invertible
# combination T_i of them. T_i is read off the C's phase terms, which are
# G_c^T applied to known vectors: G_c^T q_o' = u1 and G_c^T q_o'' = u2
# (phase_alt) and G_c^T M^-1 n_o = -u3 (phase). A C whose rows do not fit
# this block structure fails here. The object accelerations a = M^-1 w_k come
# from the reference's own friction-cone edges.


def _my_gct_rows(pp):
    rows = []
    for st in pp.contacts:
        if st.mode == "sliding":
            rows.append(np.array([[st.n[0], st.n[1], R.cross2(st.r, st.n)]]))
        else:
            rows.append(np.array([[1.0, 0.0, -st.r[1]], [0.0, 1.0, st.r[0]]]))
    return rows


def _gct(S, s, pp):
    """The C's G_c^T (NC x 3), or (None, reason)."""
    st, q, dq, ddq = S.lib.path(S.p, s)
    st2, u1a, u2a = S.lib.phase_alt(S.p, s)
    st3, _, _, u3 = S.lib.phase(S.p, s)
    if st != S.lib.OK or st2 != S.lib.OK or st3 != S.lib.OK:
        return None, f"status path {st}, phase_alt {st2}, phase {st3}"
    g = S.model.gravity
    V = np.column_stack([dq[:3], ddq[:3], [g[0], g[1], 0.0]])  # 3 known vectors
    Y = np.column_stack([u1a, u2a, -u3])  # the C's G_c^T applied to them
    blocks, r0 = [], 0
    for Rm in _my_gct_rows(pp):
        k = Rm.shape[0]
        X = Rm @ V
        if np.linalg.matrix_rank(X, tol=1e-8 * max(1.0, np.abs(X).max())) < k:
            return None, "phase terms do not determine the C's rows here"
        Yi = Y[r0 : r0 + k]
        T = Yi @ np.linalg.pinv(X)
        if np.abs(T @ X - Yi).max() > 1e-8 * max(1.0, np.abs(Yi).max()):
            return None, (
                f"the C's G_c^T rows {r0}..{r0 + k - 1} are not a combination of contact "
                f"{pp.contacts[len(blocks)].name}'s rows"
            )
        blocks.append(T @ Rm)
        r0 += k
    if r0 != Y.shape[0]:
        return None, f"NC = {Y.shape[0]} but the contacts have {r0} rows"
    return np.vstack(blocks), None


def _accel(S, st, f):
    w = st.wrench(f)
    return np.array([w[0] / S.model.mass, w[1] / S.model.mass, w[2] / S.model.inertia])


def _cone_cases(scene, direction):
    S = setup(scene)
    out, why = [], []
    for s in S.s_grid(ends=False, n=25):
        pp = R.path_point(S.model, S.qf, s, S.a, S.b)
        if any(abs(v) < R.SLIP_TOL for v in pp.slip.values()):
            continue
        G, reason = _gct(S, s, pp)
        if G is None:
            why.append(f"s={s!r}: {reason}")
            continue
        st, FA, neq = S.lib.cone(S.p, s, direction)
        out.append((S, s, G, pp, st, FA, neq))
    return out, why


def _row_violation(FA, g):
    """max_i (F_A g)_i / (|F_A_i| |g|): > 0 means outside."""
    if FA.shape[0] == 0:
        return -math.inf
    n = np.linalg.norm(FA, axis=1)
    n[n == 0] = 1.0
    return float(np.max(FA @ g / n)) / max(np.linalg.norm(g), 1e-300)


DIRS = [1, -1, 0]


@pytest.mark.parametrize("direction", DIRS)
@pytest.mark.parametrize("scene", SCENE_IDS)
def test_cone_contains_mapped_edge_accelerations(scene, direction):
    """Every G_c^T M^-1 w_k (edges of this direction) and random lambda >= 0 combinations satisfy F_A g <= 0."""
    rng = np.random.default_rng(3)
    bad = []
    cases, why = _cone_cases(scene, direction)
    assert not why, f"{scene}: the C's G_c^T could not be read off its phase terms:\n" + listing(why)
    for S, s, G, pp, st, FA, neq in cases:
        if st != S.lib.OK:
            bad.append(f"{S.where(s)} direction={direction}: cone status {st}")
            continue
        B = np.array([_accel(S, c, f) for c, f in R.generators(pp, direction)]).T
        tests = list(B.T) + [B @ rng.exponential(size=B.shape[1]) for _ in range(30)]
        for a in tests:
            v = _row_violation(FA, G @ a)
            if v > 1e-9:
                bad.append(
                    f"{S.where(s)} direction={direction}: F_A g = {v:.3g} (relative) > 0 for an allowed "
                    f"acceleration a = {np.array2string(a, precision=10)}"
                )
                break
    assert not bad, listing(bad)


def _outside(B, a):
    """Relative distance of a from cone(B) (1-norm LP)."""
    K = B.shape[1]
    A = np.hstack([B, np.eye(3), -np.eye(3)])
    res = linprog(np.r_[np.zeros(K), np.ones(6)], A_eq=A, b_eq=a, bounds=[(0, None)] * (K + 6), method="highs")
    return float(res.fun) / max(np.linalg.norm(a, 1), 1e-300)


@pytest.mark.parametrize("direction", DIRS)
@pytest.mark.parametrize("scene", SCENE_IDS)
def test_cone_excludes_accelerations_outside(scene, direction):
    """Object accelerations outside cone(M^-1 w_k), mapped by G_c^T, violate some row of F_A."""
    rng = np.random.default_rng(5)
    bad, checked = [], 0
    for S, s, G, pp, st, FA, neq in _cone_cases(scene, direction)[0]:
        if st != S.lib.OK:
            continue
        B = np.array([_accel(S, c, f) for c, f in R.generators(pp, direction)]).T
        for _ in range(40):
            a = B @ rng.normal(size=B.shape[1]) + rng.normal(size=3) * 0.1 * np.abs(B).max()
            if _outside(B, a) < 1e-3:
                continue
            checked += 1
            v = _row_violation(FA, G @ a)
            if not v > 1e-9:
                bad.append(
                    f"{S.where(s)} direction={direction}: a = {np.array2string(a, precision=10)} is outside "
                    f"the cone (rel. distance {_outside(B, a):.3g}) but max F_A g = {v:.3g}"
                )
                break
    if not bad and checked == 0:
        pytest.skip(f"{scene} direction={direction}: the cone is the whole space at every sampled s")
    assert not bad, listing(bad)


@pytest.mark.parametrize("scene", SCENE_IDS)
def test_cone_rejects_accelerations_off_the_image_of_gct(scene):
    """Where NC > 3, contact accelerations off range(G_c^T) break an (equality) row of F_A."""
    bad, checked = [], 0
    cases = _cone_cases(scene, 1)[0]
    if not cases:
        pytest.skip(f"{scene}: the C's G_c^T could not be read off (see test_cone_contains_mapped_edge_accelerations)")
    for S, s, G, pp, st, FA, neq in cases:
        if st != S.lib.OK or G.shape[0] <= 3:
            continue
        u, sv, vt = np.linalg.svd(G)
        null = u[:, 3:]
        B = np.array([_accel(S, c, f) for c, f in R.generators(pp, 1)]).T
        g = G @ B.sum(axis=1)
        for k in range(null.shape[1]):
            for sign in (1, -1):
                checked += 1
                h = g + sign * 1e-3 * np.linalg.norm(g) * null[:, k]
                if not _row_violation(FA, h) > 1e-9:
                    bad.append(f"{S.where(s)}: g + {sign}e-3 |g| nu (nu in the left null space of G_c^T) passes F_A")
    if checked == 0:
        pytest.skip(f"{scene}: NC = 3, G_c^T is square")
    assert not bad, listing(bad)


@pytest.mark.parametrize("scene", SCENE_IDS)
def test_cone_equality_rows_come_in_pairs(scene):
    bad = []
    for direction in DIRS:
        for S, s, G, pp, st, FA, neq in _cone_cases(scene, direction)[0]:
            if st != S.lib.OK:
                continue
            if neq % 2 or neq > FA.shape[0]:
                bad.append(f"{S.where(s)} direction={direction}: n_eq_rows = {neq} of {FA.shape[0]}")
                continue
            E = FA[FA.shape[0] - neq :]
            for i in range(0, neq, 2):
                if np.max(np.abs(E[i] + E[i + 1])) > 1e-12 * max(1.0, np.max(np.abs(E[i]))):
                    bad.append(f"{S.where(s)} direction={direction}: equality rows {E[i]} and {E[i + 1]} not +/-")
    assert not bad, listing(bad)


# ---------------------------------------------------------------------------
# statuses


def _all_calls(lib, p, s, sd=0.5, sdd=0.5, mode=0, direction=1):
    """Every s-taking function: name -> status."""
    return {
        "path": lib.path(p, s)[0],
        "phase": lib.phase(p, s)[0],
        "phase_alt": lib.phase_alt(p, s)[0],
        "slip": lib.slip(p, s)[0],
        "cone": lib.cone(p, s, direction)[0],
        "bounds": lib.bounds(p, mode, s, sd)[0],
        "controls": lib.controls(p, s, sd, sdd)[0],
    }


@pytest.mark.parametrize("scene", SCENE_IDS)
def test_status_domain_outside_range(scene):
    S = setup(scene)
    span = S.b - S.a
    bad = []
    for s in (S.a - 1e-9 * max(1.0, abs(S.a)), S.b + 1e-9 * max(1.0, abs(S.b)), S.a - span, S.b + span):
        for name, st in _all_calls(S.lib, S.p, s).items():
            if st != S.lib.DOMAIN:
                bad.append(f"{scene}_{name}(s={s!r}) returned {st}, expected DOMAIN ({S.lib.DOMAIN})")
    assert not bad, listing(bad)


@pytest.mark.parametrize("scene", SCENE_IDS)
def test_status_nonfinite_s(scene):
    S = setup(scene)
    bad = []
    for s in (math.nan, math.inf, -math.inf):
        for name, st in _all_calls(S.lib, S.p, s).items():
            if st != S.lib.NONFINITE:
                bad.append(f"{scene}_{name}(s={s!r}) returned {st}, expected NONFINITE ({S.lib.NONFINITE})")
    assert not bad, listing(bad)


@pytest.mark.parametrize("scene", SCENE_IDS)
def test_status_nonfinite_sdot_and_sddot(scene):
    S = setup(scene)
    s = 0.5 * (S.a + S.b)
    bad = []
    for v in (math.nan, math.inf, -math.inf):
        for mode in (0, 1):
            st = S.lib.bounds(S.p, mode, s, v)[0]
            if st != S.lib.NONFINITE:
                bad.append(f"{scene}_bounds(mode={mode}, s={s!r}, s_dot={v!r}) returned {st}, expected NONFINITE")
        for sd, sdd in ((v, 0.0), (0.0, v)):
            st = S.lib.controls(S.p, s, sd, sdd)[0]
            if st != S.lib.NONFINITE:
                bad.append(f"{scene}_controls(s={s!r}, s_dot={sd!r}, s''={sdd!r}) returned {st}, expected NONFINITE")
    assert not bad, listing(bad)


@pytest.mark.parametrize("scene", SCENE_IDS)
def test_status_nonfinite_parameter(scene):
    S = setup(scene)
    bad = []
    s = 0.5 * (S.a + S.b)
    for k in S.lib.param_names:
        # margin_fmax = +inf is allowed: no cap (tests/test_fmax.py checks NaN there)
        for v in (math.nan,) if k == "margin_fmax" else (math.nan, math.inf):
            p = S.lib.params(**{k: v})
            for name, st in [
                ("check_params", S.lib.check_params(p)),
                ("bounds", S.lib.bounds(p, 0, s, 0.0)[0]),
                ("path", S.lib.path(p, s)[0]),
            ]:
                if st != S.lib.NONFINITE:
                    bad.append(f"{scene}_{name} with {k} = {v!r} returned {st}, expected NONFINITE")
    assert not bad, listing(bad)


def _symbol_param(data, expr):
    """The parameter a scene expression is, if it is exactly one parameter's name."""
    if isinstance(expr, str) and expr.strip() in data["parameters"]:
        return expr.strip()
    return None


@pytest.mark.parametrize("scene", SCENE_IDS)
def test_status_bad_param_mass(scene):
    S = setup(scene)
    k = _symbol_param(S.data, S.data["object"]["mass"])
    if k is None:
        pytest.skip(f"{scene}: the mass is not a single parameter")
    s = 0.5 * (S.a + S.b)
    bad = []
    for v in (0.0, -1.0):
        p = S.lib.params(**{k: v})
        for name, st in [
            ("check_params", S.lib.check_params(p)),
            ("bounds", S.lib.bounds(p, 0, s, 0.0)[0]),
            ("cone", S.lib.cone(p, s, 1)[0]),
        ]:
            if st != S.lib.BAD_PARAM:
                bad.append(f"{scene}_{name} with mass {k} = {v} returned {st}, expected BAD_PARAM ({S.lib.BAD_PARAM})")
    assert not bad, listing(bad)


@pytest.mark.parametrize("scene", SCENE_IDS)
def test_status_bad_param_positive_lengths(scene):
    """The box's half-length and half-width, and parameters declared `positive` in the scene file,
    were positive symbols in the derivation (|l| is l in the C): a value <= 0 is BAD_PARAM, never
    a silently wrong bound."""
    S = setup(scene)
    box = S.data["object"].get("box", {})
    ks = sorted(
        {v for v in box.values() if isinstance(v, str) and v in S.data["parameters"]}
        | {k for k, v in S.data["parameters"].items() if isinstance(v, dict) and v.get("positive")}
    )
    if not ks:
        pytest.skip(f"{scene}: no parameter is declared positive")
    s = 0.5 * (S.a + S.b)
    bad = []
    for k in ks:
        for v in (0.0, -1e-3, -1.0):
            p = S.lib.params(**{k: v})
            for name, st in [
                ("check_params", S.lib.check_params(p)),
                ("bounds", S.lib.bounds(p, 0, s, 0.0)[0]),
                ("cone", S.lib.cone(p, s, 1)[0]),
            ]:
                if st != S.lib.BAD_PARAM:
                    bad.append(f"{scene}_{name} with {k} = {v!r} returned {st}, expected BAD_PARAM")
    assert not bad, listing(bad)


@pytest.mark.parametrize("scene", SCENE_IDS)
def test_status_bad_param_friction_angle(scene):
    S = setup(scene)
    ks = sorted({k for c in S.data["contact"] for k in [_symbol_param(S.data, c["friction"])] if k})
    if not ks:
        pytest.skip(f"{scene}: no friction angle is a single parameter")
    s = 0.5 * (S.a + S.b)
    bad = []
    for k in ks:
        for v in (math.pi / 2, math.pi / 2 + 0.1, 2.0, -1e-3, -0.5):
            p = S.lib.params(**{k: v})
            for name, st in [
                ("check_params", S.lib.check_params(p)),
                ("bounds", S.lib.bounds(p, 0, s, 0.0)[0]),
                ("cone", S.lib.cone(p, s, 1)[0]),
            ]:
                if st != S.lib.BAD_PARAM:
                    bad.append(f"{scene}_{name} with friction angle {k} = {v!r} returned {st}, expected BAD_PARAM")
        p = S.lib.params(**{k: 0.0})
        if S.lib.check_params(p) != S.lib.OK:
            bad.append(
                f"{scene}_check_params with friction angle {k} = 0 returned {S.lib.check_params(p)}, "
                f"expected OK (the range is [0, pi/2))"
            )
    assert not bad, listing(bad)


@pytest.mark.parametrize("scene", SCENE_IDS)
def test_status_bad_param_theta_bound(scene):
    S = setup(scene)
    k = _symbol_param(S.data, S.data["path"]["sdd_bound"])
    if k is None:
        pytest.skip(f"{scene}: the s'' bound is not a single parameter")
    bad = []
    for v in (0.0, -1.0):
        p = S.lib.params(**{k: v})
        st = S.lib.check_params(p)
        st2 = S.lib.bounds(p, 0, 0.5 * (S.a + S.b), 0.0)[0]
        if st != S.lib.BAD_PARAM or st2 != S.lib.BAD_PARAM:
            bad.append(f"{scene}: {k} = {v}: check_params {st}, bounds {st2}, expected BAD_PARAM")
    assert not bad, listing(bad)


@pytest.mark.parametrize("scene", SCENE_IDS)
def test_status_bad_arg_mode_direction_null(scene):
    S = setup(scene)
    lib, ffi = S.lib, S.lib.ffi
    s = 0.5 * (S.a + S.b)
    bad = []
    for mode in (-1, 2, 99):
        st = lib.bounds(S.p, mode, s, 0.0)[0]
        if st != lib.BAD_ARG:
            bad.append(f"{scene}_bounds(mode={mode}) returned {st}, expected BAD_ARG")
    for d in (-2, 2, 7):
        st = lib.cone(S.p, s, d)[0]
        if st != lib.BAD_ARG:
            bad.append(f"{scene}_cone(direction={d}) returned {st}, expected BAD_ARG")
    null = ffi.NULL
    calls = {
        "default_params": lambda: lib.fn("default_params")(null),
        "check_params": lambda: lib.fn("check_params")(null),
        "range(p=NULL)": lambda: lib.fn("range")(null, ffi.new("double *"), ffi.new("double *")),
        "range(s_min=NULL)": lambda: lib.fn("range")(S.p, null, ffi.new("double *")),
        "path(p=NULL)": lambda: lib.fn("path")(null, s, lib._arr(lib.NQ), lib._arr(lib.NQ), lib._arr(lib.NQ)),
        "path(q=NULL)": lambda: lib.fn("path")(S.p, s, null, lib._arr(lib.NQ), lib._arr(lib.NQ)),
        "bounds(out=NULL)": lambda: lib.fn("bounds")(S.p, 0, s, 0.0, null, ffi.new("int *")),
        "bounds(n_out=NULL)": lambda: lib.fn("bounds")(
            S.p, 0, s, 0.0, ffi.new(f"{scene}_interval[{lib.MAX_INTERVALS}]"), null
        ),
        "controls(p=NULL)": lambda: lib.fn("controls")(
            null, s, 0.0, 0.0, lib._arr(lib.NQ_R), lib._arr(lib.NQ_R), lib._arr(lib.NQ_R)
        ),
    }
    for name, call in calls.items():
        st = call()
        if st != lib.BAD_ARG:
            bad.append(f"{scene}_{name} returned {st}, expected BAD_ARG")
    assert not bad, listing(bad)


@pytest.mark.skipif("paper_pr" not in SCENE_IDS, reason="no scenes/paper_pr.toml")
def test_paper_step_too_high_is_domain():
    """With d / sin(theta) > 2 l the apex A is past the top of the block's lower face: no path there."""
    S = setup("paper_pr")
    lib = S.lib
    l = S.values["l"]
    d = 1.8 * l  # apex on the face only while sin(theta) > d / (2 l) = 0.9
    p = lib.params(d=d)
    theta_star = math.asin(d / (2 * l))
    bad = []
    for s in (0.5, 0.9, theta_star - 1e-6):
        assert d / math.sin(s) > 2 * l
        for name, st in _all_calls(lib, p, s).items():
            if st != lib.DOMAIN:
                bad.append(
                    f"paper_pr_{name}(s={s!r}) with d = {d} (d/sin(s) = {d / math.sin(s):.6g} > 2l = {2 * l}) "
                    f"returned {st}, expected DOMAIN"
                )
    for s in (theta_star + 1e-6, 1.5):
        st = lib.path(p, s)[0]
        if st != lib.OK:
            bad.append(
                f"paper_pr_path(s={s!r}) with d = {d} (d/sin(s) = {d / math.sin(s):.6g} < 2l) returned {st}, "
                f"expected OK"
            )
    assert not bad, listing(bad)


@pytest.mark.skipif("paper_pr" not in SCENE_IDS, reason="no scenes/paper_pr.toml")
def test_paper_step_higher_than_block_is_domain_everywhere():
    """With d > 2 l, d / sin(theta) > 2 l at every theta: the apex is never on the lower face. DOMAIN, not SINGULAR."""
    S = setup("paper_pr")
    lib = S.lib
    l = S.values["l"]
    d = 2.2 * l
    p = lib.params(d=d)
    bad = []
    st, a, b = lib.range(p)
    if st != lib.DOMAIN:
        bad.append(f"paper_pr_range with d = {d} (> 2l = {2 * l}) returned {st} ([{a!r}, {b!r}]), expected DOMAIN")
    for s in (0.3, 0.8, 1.2, 1.5, math.pi / 2):
        for name, st in _all_calls(lib, p, s).items():
            if st != lib.DOMAIN:
                bad.append(
                    f"paper_pr_{name}(s={s!r}) with d = {d} (d/sin(s) = {d / math.sin(s):.6g} > 2l = {2 * l}) "
                    f"returned {st}, expected DOMAIN ({lib.DOMAIN})"
                )
    assert not bad, listing(bad)
