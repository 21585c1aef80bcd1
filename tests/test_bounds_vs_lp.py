"""The generated C's s'' bounds against the independent LP reference (tests/reference.py).

For every scene with generated code, with the default parameters and each
[[case]]'s, in both sliding-direction modes, over more than 1,000 phase points
(s across the range, including points 1e-6..1e-3 from both ends; s_dot of both
signs, exactly zero, and up to 4 rad/s):

* the C returns OK or INFEASIBLE (no error status inside the range);
* its output keeps the documented contract (sorted disjoint intervals in
  [-Theta, Theta], n_out = 0 exactly when INFEASIBLE, one interval when moving);
* it agrees with the LP on feasibility. Disagreement is allowed only at
  near-tangencies: where the LP's admissible set is narrower than 1e-7
  (WIDTH_TOL), or where the C reports a set narrower than 1e-7 at which the
  LP's equations are violated by less than 1e-7 (relative); at rest in the
  consistent mode an isolated s'' = 0 (static equilibrium) must be reported
  when the equilibrium survives shrinking every friction cone by 1e-6 rad;
* the interval ends agree with the LP's to 1e-6 relative to max(1, |value|).

The sliding direction is undefined where a sliding contact's slip is ~0
(|slip| < reference.SLIP_TOL); such points are left out and counted.
"""

import fcntl
import functools
import hashlib
import math
import os
import pickle
import shutil
import time
from dataclasses import dataclass

import numpy as np
import pytest

import cload
import reference as R

WIDTH_TOL = 1e-7  # near-tangency: admissible sets narrower than this may disagree on feasibility
VALUE_TOL = 1e-6  # interval ends: |C - LP| <= VALUE_TOL * max(1, |LP|)
RESID_TOL = 1e-7  # relative violation of the LP's equations tolerated for a C-only sliver
STATIC_SHRINK = 1e-6  # rad: robust static equilibrium
SD_MAGNITUDES = (0.05, 0.2, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5, 4.0)
END_OFFSETS = (1e-6, 1e-5, 1e-4, 1e-3)
MODES = ("paper", "consistent")

SCENES = cload.scenes()


def _param_keys():
    keys = []
    for name, _ in SCENES:
        for label, _ in R.parameter_sets(cload.scene_data(name)):
            keys.append((name, label))
    return keys


KEYS = [(n, lab, m) for n, lab in _param_keys() for m in MODES]
IDS = [f"{n}-{lab.replace(' ', '_')}-{m}" for n, lab, m in KEYS]


@dataclass
class Row:
    s: float
    sd: float
    status: int
    civs: list
    n_out: int
    ref: R.Bounds
    pp: R.PathPoint


@dataclass
class Grid:
    scene: str
    label: str
    mode: str
    lib: object
    params: object
    values: dict
    s_range: tuple
    rows: list
    skipped: list  # (s, reason)


def phase_points(a, b, extra_s=(), seed=1):
    """[(s, [s_dot...])]: ends, an even grid and the cases' starts with every s_dot, plus random points."""
    s_vals = [a + o for o in END_OFFSETS] + [b - o for o in END_OFFSETS]
    s_vals += list(a + (b - a) * np.linspace(0.0, 1.0, 34)[1:-1])
    s_vals += [x for x in extra_s if a < x < b]
    sds = [0.0] + [v for m in SD_MAGNITUDES for v in (m, -m)]
    pts = [(float(s), sds) for s in s_vals]
    rng = np.random.default_rng(seed)
    for s in rng.uniform(a, b, 150):
        pts.append((float(s), [0.0, float(rng.uniform(-4.0, 4.0))]))
    return pts


def _values(scene, label):
    return dict(R.parameter_sets(cload.scene_data(scene)))[label]


def _compute_rows(lib, p, model, a, b, starts, mode):
    qf = lib.qfun(p)
    rows, skipped = [], []
    for s, sds in phase_points(a, b, starts):
        pp = R.path_point(model, qf, s, a, b)
        amb = [k for k, v in pp.slip.items() if abs(v) < R.SLIP_TOL]
        if amb:
            skipped.append((s, f"slip ~0 at {', '.join(amb)}"))
            continue
        for sd in sds:
            ref = R.bounds(pp, sd, mode)
            cst, civs, n = lib.bounds_raw(p, mode, s, sd)
            k = max(0, min(n, lib.MAX_INTERVALS))
            rows.append(Row(s, sd, cst, civs[:k], n, ref, pp))
    return rows, skipped


def _shared_cache_file(scene, label, mode, lib):
    """Under pytest-xdist, workers share each grid through a file (computed once, under a lock)."""
    uid = os.environ.get("PYTEST_XDIST_TESTRUNUID")
    if not uid:
        return None
    root = cload.BUILD / "refcache"
    d = root / uid
    if not d.exists():
        for old in root.glob("*") if root.exists() else []:
            if old.is_dir() and time.time() - old.stat().st_mtime > 3600:
                shutil.rmtree(old, ignore_errors=True)  # earlier runs' grids
    d.mkdir(parents=True, exist_ok=True)
    tag = hashlib.sha1(f"{scene}|{label}|{mode}|{lib.so.name}".encode()).hexdigest()[:16]
    return d / f"{scene}-{tag}.pkl"


@functools.lru_cache(maxsize=None)
def grid(scene, label, mode):
    lib = cload.require(scene)
    data = cload.scene_data(scene)
    values = _values(scene, label)
    p = lib.params_from(values)
    st, a, b = lib.range(p)
    assert st == lib.OK, f"{scene} [{label}]: {scene}_range returned status {st}"
    model = R.Model(data, values)
    starts = [R.evaluate(c["start"][0], values) for c in data.get("case", [])]
    f = _shared_cache_file(scene, label, mode, lib)
    if f is None:
        rows, skipped = _compute_rows(lib, p, model, a, b, starts, mode)
    else:
        with open(f.with_suffix(".lock"), "w") as lk:
            fcntl.flock(lk, fcntl.LOCK_EX)
            if f.exists():
                rows, skipped = pickle.loads(f.read_bytes())
            else:
                rows, skipped = _compute_rows(lib, p, model, a, b, starts, mode)
                tmp = f.with_suffix(".tmp")
                tmp.write_bytes(pickle.dumps((rows, skipped)))
                os.replace(tmp, f)
    return Grid(scene, label, mode, lib, p, values, (a, b), rows, skipped)


def where(g, r):
    return f"{g.scene} [{g.label}] mode={g.mode} s={r.s!r} s_dot={r.sd!r}"


def width(ivs):
    return sum(hi - lo for lo, hi in ivs)


def fmt(ivs):
    return "[" + ", ".join(f"[{lo:.12g}, {hi:.12g}]" for lo, hi in ivs) + "]" if ivs else "empty"


def near_feasible(r, ivs):
    """Do the LP's equations hold to RESID_TOL somewhere in these intervals (with the mode's edges)?"""
    for lo, hi in ivs:
        for part in r.ref.parts:
            a, b = max(lo, part.lo), min(hi, part.hi)
            if a > b + 1e-9:
                continue
            a, b = min(a, b), max(a, b)
            if R.residual(r.pp, r.sd, part.motion, a, b) <= RESID_TOL:
                return True
    return False


def robust_static(g, r):
    return g.mode == "consistent" and r.sd == 0.0 and R.static_feasible(r.pp, -STATIC_SHRINK)


def close(c, ref):
    return abs(c - ref) <= VALUE_TOL * max(1.0, abs(ref))


def compare_values(g, r):
    """Problems with the interval ends of a row where both sides are feasible."""
    lp = R.merge(r.ref.intervals, WIDTH_TOL)
    cc = R.merge(r.civs, WIDTH_TOL)
    static = None
    problems = []
    used = set()
    for lo, hi in lp:
        tiny = hi - lo < WIDTH_TOL
        if tiny:
            if static is None:
                static = robust_static(g, r) and lo <= 0.0 <= hi
            if not static:
                continue  # a near-tangency sliver: allowed to be missing
        best = min(range(len(cc)), key=lambda i: abs(cc[i][0] - lo) + abs(cc[i][1] - hi), default=None)
        if best is None or not (close(cc[best][0], lo) and close(cc[best][1], hi)):
            got = fmt([cc[best]]) if best is not None else "nothing"
            problems.append(
                f"{where(g, r)}: LP interval {fmt([(lo, hi)])}, C {got} "
                f"(all: C {fmt(r.civs)}, LP {fmt(r.ref.intervals)})"
            )
        else:
            used.add(best)
    for i, (lo, hi) in enumerate(cc):
        if i in used:
            continue
        if hi - lo < WIDTH_TOL and near_feasible(r, [(lo, hi)]):
            continue
        problems.append(
            f"{where(g, r)}: C interval {fmt([(lo, hi)])} not in the LP's set "
            f"(all: C {fmt(r.civs)}, LP {fmt(r.ref.intervals)})"
        )
    return problems


def feasibility_problem(g, r):
    c_feas = r.status == g.lib.OK and bool(r.civs)
    lp = r.ref.intervals
    if c_feas == bool(lp):
        return None
    if lp and not c_feas:
        if width(lp) < WIDTH_TOL and not robust_static(g, r):
            return None  # near-tangency: allowed
        return (
            f"{where(g, r)}: C says INFEASIBLE (status {r.status}) but the LP admits {fmt(lp)} "
            f"(width {width(lp):.3g} >= {WIDTH_TOL:g}"
            f"{'; robust static equilibrium' if robust_static(g, r) else ''})"
        )
    if width(r.civs) < WIDTH_TOL and near_feasible(r, r.civs):
        return None  # near-tangency: allowed
    return (
        f"{where(g, r)}: C admits {fmt(r.civs)} but the LP finds no admissible s'' "
        f"(the LP's equations are violated by more than {RESID_TOL:g} there)"
    )


def report(problems, what, g, limit=12):
    n = len(problems)
    head = "\n".join(problems[:limit])
    more = f"\n... and {n - limit} more" if n > limit else ""
    return f"{n} of {len(g.rows)} phase points: {what}\n{head}{more}"


def knots_outside_lp(plan, model, qf, a, b, mode, tol=2e-3, stride=1):
    """The knots of a plan (every stride-th) whose s'' is outside the LP's
    admissible set at their state, as messages; at s_dot = 0 the set on the
    side the plan leaves to or arrives from (as in tests/test_integrator.py):
    a rest inside the plan is two knots at the same t, the first ending the
    segment that arrives (its s'' that segment's), the second starting the next."""
    fails = []
    n = len(plan.t)
    for i in range(0, n, stride):
        s, sd, sdd = float(plan.s[i]), float(plan.s_dot[i]), float(plan.s_ddot[i])
        if sd == 0.0:
            j = i + 1 if i + 1 < n and plan.t[i + 1] > plan.t[i] else i - 1
            sd = math.copysign(1e-12, float(plan.s_dot[j]))
            if mode == "paper":
                sd = abs(sd)
        pp = R.path_point(model, qf, min(max(s, a), b), a, b)
        ref = R.bounds(pp, sd, mode)
        if not any(lo - tol <= sdd <= hi + tol for lo, hi in ref.intervals):
            fails.append(f"knot {i}: t={plan.t[i]:.6f} s={s:.6f} s_dot={sd:.6g} s''={sdd:.5g}: LP {ref.intervals}")
    return fails


def param_check_problems(lib, base, s, cases):
    """Parameter sets (over base) against the status each should give (cases: (over, want)):
    check_params, range, bounds (paper mode at s, s_dot 0.5; INFEASIBLE counts as OK) and
    prepare each, as messages for those that differ (the margin tests' checks)."""
    problems = []
    for over, want in cases:
        p = lib.params_from({**base, **over})
        got = [("check_params", lib.check_params(p)), ("range", lib.range(p)[0])]
        b = lib.bounds(p, 0, s, 0.5)[0]
        got.append(("bounds", b if want != lib.OK or b != lib.INFEASIBLE else lib.OK))
        pp = lib.ffi.new(f"{lib.name}_prepared *")
        got.append(("prepare", lib.fn("prepare")(p, pp)))
        problems += [f"{over}: {n} returned {st}, expected {want}" for n, st in got if st != want]
    return problems


def grid_values(spec, over=None):
    """The parameter values of a grid spec (scene, label, margins): the label's set with the
    margins over it (or with over instead of them)"""
    scene, label, mg = spec
    v = dict(R.parameter_sets(cload.scene_data(scene)))[label]
    v.update(mg if over is None else over)
    return v


def margin_grid(scene, label, margins, mode):
    """The Grid of a scene's parameter set (label, e.g. "case fig4") with margin fields
    set over it (tests/test_margin_delta_contact.py, tests/test_fmin_contact.py): the C's
    bounds and the reference's at the usual phase points, both with those margins.
    Returns (grid, the reference's Model)."""
    lib = cload.require(scene)
    data = cload.scene_data(scene)
    values = dict(R.parameter_sets(data))[label]
    values.update(margins)
    assert set(margins) <= set(R.margin_fields(data)) | {"margin_fmax"} <= set(lib.param_names)
    p = lib.params_from(values)
    st, a, b = lib.range(p)
    assert st == lib.OK
    model = R.Model(data, values)
    starts = [R.evaluate(c["start"][0], values) for c in data.get("case", [])]
    rows, skipped = _compute_rows(lib, p, model, a, b, starts, mode)
    return Grid(scene, f"{label} with {margins}", mode, lib, p, values, (a, b), rows, skipped), model


def coarse_against_lp(lib, values, modes=("paper", "consistent")):
    """The C's bounds against the reference's at 15 s x 3 s_dot x the modes (a quick check
    of an extreme margin: tests/test_margins.py, tests/test_margin_delta_contact.py):
    the mismatches as messages, and how many points had an admissible set."""
    data = cload.scene_data(lib.name.replace("_f32", ""))
    p = lib.params_from(values)
    st, a, b = lib.range(p)
    model = R.Model(data, values)
    qf = lib.qfun(p)
    bad, n_ok = [], 0
    for s in np.linspace(a + 0.01, b - 0.01, 15):
        pp = R.path_point(model, qf, float(s), a, b)
        for sd in (0.5, -0.5, 1.5):
            for mode in modes:
                ref = R.bounds(pp, sd, mode)
                cst, civs, n = lib.bounds_raw(p, mode, float(s), sd)
                got = civs[: max(0, min(n, lib.MAX_INTERVALS))]
                lp = [iv for iv in ref.intervals if iv[1] - iv[0] >= WIDTH_TOL]
                if bool(lp) != bool(cst == lib.OK and got) and (lp or got[0][1] - got[0][0] >= WIDTH_TOL):
                    bad.append(f"s={s} sd={sd} {mode}: C {cst} {got}, LP {ref.intervals}")
                elif lp and not all(close(x[0], y[0]) and close(x[1], y[1]) for x, y in zip(got, lp)):
                    bad.append(f"s={s} sd={sd} {mode}: C {got}, LP {ref.intervals}")
                n_ok += bool(lp)
    return bad, n_ok


def assert_grid_matches_lp(g, what):
    """A margin or cap grid (tests/test_margins.py, tests/test_fmax.py) against
    the LP: enough points, every status OK or INFEASIBLE, the same
    feasibility, the same interval ends.  what names the grid's setting."""
    assert len(g.rows) >= 1000, f"{g.scene} {g.mode}: only {len(g.rows)} phase points"
    assert len(g.skipped) <= 5, g.skipped
    bad = [f"{where(g, r)}: status {r.status}" for r in g.rows if r.status not in (g.lib.OK, g.lib.INFEASIBLE)]
    assert not bad, report(bad, f"error status with {what}", g)
    feas = [x for x in (feasibility_problem(g, r) for r in g.rows) if x]
    assert not feas, report(feas, f"feasibility differs from the LP with {what}", g)
    vals = []
    for r in g.rows:
        if r.status == g.lib.OK and r.civs and r.ref.intervals:
            vals += compare_values(g, r)
    assert not vals, report(vals, f"interval ends differ from the LP with {what}", g)


F32_TOL = 2e-3  # the float build: |f32 - LP| <= F32_TOL * max(1, |LP|)


def assert_float_grid_matches_lp(g, f32, what, min_checked=300):
    """The float build f32 of g's scene at g's phase points and parameters against g's
    reference (tests/test_fmax.py, tests/test_margin_delta_contact.py): every status OK or
    INFEASIBLE; each LP interval wider than 1e-3 matched by a float interval to F32_TOL;
    where the LP is empty, at most a float sliver (1e-3)."""
    p32 = f32.params_from(g.values)
    assert len(g.rows) >= 1000
    bad, checked = [], 0
    for r64 in g.rows:
        st, civs, n = f32.bounds_raw(p32, g.mode, r64.s, r64.sd)
        r = Row(r64.s, r64.sd, st, civs[: max(0, min(n, f32.MAX_INTERVALS))], n, r64.ref, r64.pp)
        if r.status not in (f32.OK, f32.INFEASIBLE):
            bad.append(f"{where(g, r)}: status {r.status}")
            continue
        lp = [iv for iv in R.merge(r.ref.intervals, 1e-6) if iv[1] - iv[0] > 1e-3]
        cc = R.merge(r.civs, 1e-6) if r.status == f32.OK else []
        if not lp:
            # where the LP has nothing wide, the float C may have at most a sliver
            if width(cc) > 1e-3 and not r.ref.intervals:
                bad.append(f"{where(g, r)}: f32 {fmt(cc)}, LP empty")
            continue
        for lo, hi in lp:
            checked += 1
            if not any(
                abs(x - lo) <= F32_TOL * max(1, abs(lo)) and abs(y - hi) <= F32_TOL * max(1, abs(hi)) for x, y in cc
            ):
                bad.append(f"{where(g, r)}: LP {fmt([(lo, hi)])}, f32 {fmt(cc)}")
    assert checked > min_checked
    assert not bad, report(bad, f"float build differs from the LP with {what}", g)


# ---------------------------------------------------------------------------


@pytest.mark.parametrize("scene,label,mode", KEYS, ids=IDS)
def test_bounds_grid_is_large_enough(scene, label, mode):
    g = grid(scene, label, mode)
    assert len(g.rows) >= 1000, (
        f"{scene} [{label}] mode={mode}: only {len(g.rows)} phase points compared "
        f"({len(g.skipped)} s values skipped: {g.skipped[:5]})"
    )
    assert len(g.skipped) <= 5, f"{scene} [{label}]: too many s with an undefined sliding direction: {g.skipped}"


@pytest.mark.parametrize("scene,label,mode", KEYS, ids=IDS)
def test_bounds_status_ok_or_infeasible_inside_range(scene, label, mode):
    g = grid(scene, label, mode)
    ok = (g.lib.OK, g.lib.INFEASIBLE)
    bad = [f"{where(g, r)}: status {r.status} (LP: {fmt(r.ref.intervals)})" for r in g.rows if r.status not in ok]
    assert not bad, report(bad, "bounds returned an error status inside the range", g)


@pytest.mark.parametrize("scene,label,mode", KEYS, ids=IDS)
def test_bounds_output_contract(scene, label, mode):
    g = grid(scene, label, mode)
    T = R.Model(cload.scene_data(scene), g.values).sdd_bound
    bad = []
    for r in g.rows:
        w = where(g, r)
        if r.status == g.lib.INFEASIBLE:
            if r.n_out != 0:
                bad.append(f"{w}: INFEASIBLE with n_out = {r.n_out}")
            continue
        if r.status != g.lib.OK:
            continue
        if not 1 <= r.n_out <= g.lib.MAX_INTERVALS:
            bad.append(f"{w}: OK with n_out = {r.n_out}")
            continue
        moving = mode == "paper" or r.sd != 0.0
        if moving and r.n_out != 1:
            bad.append(f"{w}: {r.n_out} intervals while moving (the set is convex): {fmt(r.civs)}")
        for i, (lo, hi) in enumerate(r.civs):
            if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi):
                bad.append(f"{w}: bad interval {fmt([(lo, hi)])}")
            if lo < -T * (1 + 1e-12) or hi > T * (1 + 1e-12):
                bad.append(f"{w}: interval {fmt([(lo, hi)])} outside [-Theta, Theta] = [{-T}, {T}]")
            if i and not r.civs[i - 1][1] < lo:
                bad.append(f"{w}: intervals not sorted and disjoint: {fmt(r.civs)}")
    assert not bad, report(bad, "bounds output breaks the documented contract", g)


@pytest.mark.parametrize("scene,label,mode", KEYS, ids=IDS)
def test_bounds_feasibility_matches_lp(scene, label, mode):
    """Feasibility agrees, except at near-tangencies (LP set narrower than WIDTH_TOL = 1e-7)."""
    g = grid(scene, label, mode)
    bad = [m for r in g.rows if r.status in (g.lib.OK, g.lib.INFEASIBLE) for m in [feasibility_problem(g, r)] if m]
    assert not bad, report(bad, "C and LP disagree on feasibility", g)


@pytest.mark.parametrize("scene,label,mode", KEYS, ids=IDS)
def test_bounds_values_match_lp(scene, label, mode):
    g = grid(scene, label, mode)
    bad = []
    for r in g.rows:
        if r.status == g.lib.OK and r.civs and r.ref.intervals:
            bad += compare_values(g, r)
    assert not bad, report(bad, f"interval ends differ from the LP's by more than {VALUE_TOL:g} (relative)", g)


# -- the exact ends of the range --------------------------------------------------


END_KEYS = [(n, lab, m, end) for n, lab, m in KEYS for end in ("s_min", "s_max")]


@pytest.mark.parametrize(
    "scene,label,mode,end", END_KEYS, ids=[f"{n}-{lab.replace(' ', '_')}-{m}-{e}" for n, lab, m, e in END_KEYS]
)
def test_bounds_at_exact_range_end(scene, label, mode, end):
    """At s = s_min and s = s_max exactly (inside the documented range): OK/INFEASIBLE and the LP's values."""
    lib = cload.require(scene)
    data = cload.scene_data(scene)
    values = _values(scene, label)
    p = lib.params_from(values)
    _, a, b = lib.range(p)
    s = a if end == "s_min" else b
    pp = R.path_point(R.Model(data, values), lib.qfun(p), s, a, b)
    amb = [k for k, v in pp.slip.items() if abs(v) < R.SLIP_TOL]
    bad = []
    for sd in (0.0, 1.0, -1.0, 3.0):
        cst, civs = lib.bounds(p, mode, s, sd)
        w = f"{scene} [{label}] mode={mode} s={s!r} ({end}) s_dot={sd!r}"
        if cst not in (lib.OK, lib.INFEASIBLE):
            bad.append(f"{w}: status {cst}")
            continue
        if amb:
            continue  # the sliding direction is undefined here: only the status is checked
        ref = R.bounds(pp, sd, mode)
        c_ivs = R.merge(civs, WIDTH_TOL)
        l_ivs = R.merge(ref.intervals, WIDTH_TOL)
        if len(c_ivs) != len(l_ivs) or not all(close(c[0], l[0]) and close(c[1], l[1]) for c, l in zip(c_ivs, l_ivs)):
            bad.append(f"{w}: C {fmt(civs)} vs LP {fmt(ref.intervals)}")
    assert not bad, "\n".join(bad) + (f"\n(slip ~0 at {amb}: values not compared)" if amb else "")


# -- the paper's example (Sec. VI-C) --------------------------------------------------


def _paper_case(name):
    lib = cload.require("paper_pr")
    data = cload.scene_data("paper_pr")
    case = next(c for c in data["case"] if c["name"] == name)
    values = R.case_values(data, case)
    p = lib.params_from(values)
    _, a, b = lib.range(p)
    s = R.evaluate(case["start"][0], values)
    pp = R.path_point(R.Model(data, values), lib.qfun(p), s, a, b)
    st, civs = lib.bounds(p, "paper", s, 0.0)
    ref = R.bounds(pp, 0.0, "paper")
    return lib, s, st, civs, ref


paper_only = pytest.mark.skipif("paper_pr" not in [n for n, _ in SCENES], reason="no scenes/paper_pr.toml")


@paper_only
def test_paper_fig3_start_admits_forward_acceleration():
    """h = 0.3 l, theta = 0.7, at rest: the paper's [-20, 20] includes s'' > 0 (push forward from rest)."""
    lib, s, st, civs, ref = _paper_case("fig3")
    assert ref.intervals and ref.intervals[-1][1] > 0, f"LP at fig3 start s={s}: {fmt(ref.intervals)}"
    assert st == lib.OK and civs and civs[-1][1] > 0, (
        f"paper_pr fig3 mode=paper s={s} s_dot=0: C status {st} {fmt(civs)} (LP {fmt(ref.intervals)}; paper [-20, 20])"
    )
    assert close(civs[0][0], ref.intervals[0][0]) and close(civs[-1][1], ref.intervals[-1][1]), (
        f"paper_pr fig3 mode=paper s={s} s_dot=0: C {fmt(civs)} vs LP {fmt(ref.intervals)}"
    )


@paper_only
def test_paper_fig4_start_admits_only_backward_acceleration():
    """h = l, theta = pi/3, at rest: the paper's [-20, -10.83]: only s'' < 0 (move backward first)."""
    lib, s, st, civs, ref = _paper_case("fig4")
    assert ref.intervals and ref.intervals[-1][1] < 0, f"LP at fig4 start s={s}: {fmt(ref.intervals)}"
    assert st == lib.OK and civs and civs[-1][1] < 0, (
        f"paper_pr fig4 mode=paper s={s} s_dot=0: C status {st} "
        f"{fmt(civs)} (LP {fmt(ref.intervals)}; paper [-20, -10.83])"
    )
    assert close(civs[0][0], ref.intervals[0][0]) and close(civs[-1][1], ref.intervals[-1][1]), (
        f"paper_pr fig4 mode=paper s={s} s_dot=0: C {fmt(civs)} vs LP {fmt(ref.intervals)}"
    )


@paper_only
@pytest.mark.parametrize("case,paper", [("fig3", (-20.0, 20.0)), ("fig4", (-20.0, -10.83))])
def test_paper_start_intervals_reproduce_published_numbers(case, paper):
    """The scene's defaults are calibrated to the paper's printed start intervals (2 decimals)."""
    lib, s, st, civs, ref = _paper_case(case)
    assert len(ref.intervals) == 1 and all(abs(x - y) <= 0.005 for x, y in zip(ref.intervals[0], paper)), (
        f"paper_pr {case} mode=paper s={s} s_dot=0: LP {fmt(ref.intervals)}, paper {list(paper)}"
    )
    assert st == lib.OK and len(civs) == 1 and all(abs(x - y) <= 0.005 for x, y in zip(civs[0], paper)), (
        f"paper_pr {case} mode=paper s={s} s_dot=0: C {fmt(civs)} (status {st}), paper {list(paper)}"
    )


# -- unions at rest (consistent mode) ----------------------------------------------


def _friction_params(data):
    return sorted(
        {
            c["friction"].strip()
            for c in data["contact"]
            if isinstance(c["friction"], str) and c["friction"].strip() in data["parameters"]
        }
    )


@pytest.mark.parametrize("scene", [n for n, _ in SCENES])
def test_consistent_rest_unions_match_lp(scene):
    """At rest the consistent-mode set can be backward sliding plus an isolated static s'' = 0.

    Scanned on a squat block on a low step (w = 0.25, l = 0.5, d = 0.1, h = 0.15) with
    larger friction angles (0.5, 0.6), where such unions occur in the paper's scenes
    (with the defaults they do not); every point is compared with the LP like the
    main grid.
    """
    lib = cload.require(scene)
    data = cload.scene_data(scene)
    fps = _friction_params(data)
    if not fps or not any(c["mode"] == "sliding" for c in data["contact"]):
        pytest.skip(f"{scene}: no sliding contact with a friction-angle parameter")
    bad, unions = [], 0
    for alpha in (0.5, 0.6):
        values = dict(R.default_values(data), **{k: alpha for k in fps})
        squat = dict(w=0.25, l=0.5, d=0.1, h=0.15, by=0.4, lr=0.5)
        values.update({k: v for k, v in squat.items() if k in values})
        label = ", ".join(f"{k}={alpha}" for k in fps)
        p = lib.params_from(values)
        st, a, b = lib.range(p)
        if st != lib.OK:
            continue
        model, qf = R.Model(data, values), lib.qfun(p)
        rows = []
        for s in a + (b - a) * np.linspace(0.0, 1.0, 162)[1:-1]:
            pp = R.path_point(model, qf, float(s), a, b)
            if any(abs(v) < R.SLIP_TOL for v in pp.slip.values()):
                continue
            cst, civs, n = lib.bounds_raw(p, "consistent", float(s), 0.0)
            rows.append(
                Row(
                    float(s),
                    0.0,
                    cst,
                    civs[: max(0, min(n, lib.MAX_INTERVALS))],
                    n,
                    R.bounds(pp, 0.0, "consistent"),
                    pp,
                )
            )
        g = Grid(scene, label, "consistent", lib, p, values, (a, b), rows, [])
        for r in rows:
            unions += len(r.ref.intervals) > 1
            if r.status not in (lib.OK, lib.INFEASIBLE):
                bad.append(f"{where(g, r)}: status {r.status}")
                continue
            m = feasibility_problem(g, r)
            if m:
                bad.append(m)
            elif r.status == lib.OK and r.civs and r.ref.intervals:
                bad += compare_values(g, r)
    assert not bad, "\n".join(bad[:12])
    if scene.startswith("paper"):
        assert unions > 0, f"{scene}: no union found at rest with friction angles 0.5, 0.6 (the scan lost its point)"
