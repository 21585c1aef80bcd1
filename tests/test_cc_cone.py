"""runtime/cc_cone.{h,c} on its own, in double and float, against scipy's HiGHS LP.

The reference for a cone(b_1..b_n) is an LP over lambda >= 0: x is in the cone
iff B lambda = x is feasible; the s'' interval of v1 s'' + v2 sd^2 + v3 in the
cone is min / max s'' over (s'', lambda). Random cones include degenerate ones:
rank 2 (a plane sector, a half-plane, a whole plane), a line, a ray, a point
(no or zero generators), duplicated and parallel generators, a half-space and
the whole space. And the generated bounds against an older commit's code.
"""

import glob
import hashlib
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from cffi import FFI
from scipy.optimize import linprog

from contactgen.api import api

ROOT = Path(__file__).resolve().parent.parent
RUNTIME = ROOT / "runtime"
BUILD = ROOT / "build" / "tests" / "cc_cone"
STRICT = [
    "-std=c99",
    "-O2",
    "-Wall",
    "-Wextra",
    "-pedantic",
    "-Werror",
    "-Wdouble-promotion",
    "-Wfloat-conversion",
    "-Wconversion",
]
PRECISIONS = ["double", "float"]
# tolerances of each precision: LP agreement of a bound, a row's value on a point
TOL = {"double": 1e-7, "float": 2e-3}
MARGIN = {"double": 1e-6, "float": 1e-2}

_LIBS = {}


def lib(precision, flags=()):
    """(ffi, lib, suffix) of the library compiled in one precision (flags: extra -D for a test build)."""
    key = (precision, tuple(flags))
    if key in _LIBS:
        return _LIBS[key]
    # the library's files: cc_cone.c and its parts (cc_cone_*.c), or the float wrapper of all of them
    parts = [RUNTIME / "cc_cone.c"] + sorted(p for p in RUNTIME.glob("cc_cone_*.c") if not p.name.endswith("_f32.c"))
    srcs = [RUNTIME / "cc_cone_f32.c"] if precision == "float" else parts
    hdr = (RUNTIME / "cc_cone.h").read_text()
    blob = (
        b"".join(p.read_bytes() for p in parts + [RUNTIME / "cc_cone_f32.c", RUNTIME / "cc_cone_int.h"])
        + hdr.encode()
        + (RUNTIME / "cc_real.h").read_bytes()
        + (RUNTIME / "cc_bounds_cache.h").read_bytes()
        + " ".join(p.name for p in srcs).encode()
        + " ".join(flags).encode()
    )
    BUILD.mkdir(parents=True, exist_ok=True)
    so = BUILD / f"libcc_cone_{precision}_{hashlib.sha1(blob).hexdigest()[:12]}.so"
    if not so.exists():
        tmp = str(so) + f".{os.getpid()}.tmp"
        subprocess.run(
            ["gcc"]
            + STRICT
            + list(flags)
            + ["-fPIC", "-shared", "-I", str(RUNTIME)]
            + [str(p) for p in srcs]
            + ["-o", tmp, "-lm"],
            check=True,
            capture_output=True,
            text=True,
        )
        os.replace(tmp, so)
    if flags:  # the same ffi as the default build's, so that its cdata serve both
        ffi = lib(precision)[0]
    else:
        defs = ["CC_CONE_SINGLE"] if precision == "float" else []
        cdef = api.header_cdef([RUNTIME / "cc_cone.h"], defs)  # the header's own layout (and cc_real.h's)
        ffi = FFI()
        ffi.cdef(cdef)
    out = (ffi, ffi.dlopen(str(so)), "_f32" if precision == "float" else "")
    _LIBS[key] = out
    return out


def fn(precision, name, flags=()):
    ffi, L, sfx = lib(precision, flags)
    return getattr(L, f"cc_cone_{name}{sfx}")


# ---------------------------------------------------------------- references


def lp_member(B, x):
    """x in cone(columns of B)? (HiGHS)"""
    n = B.shape[1]
    if n == 0:
        return bool(np.allclose(x, 0.0))
    r = linprog(np.zeros(n), A_eq=B, b_eq=x, bounds=[(0, None)] * n, method="highs")
    return r.status == 0


def lp_interval(B, v, sd, theta):
    """[lo, hi] of s'' in [-theta, theta] with v0 s'' + v1 sd^2 + v2 in cone(B), or None."""
    n = B.shape[1]
    A = np.hstack([-v[0].reshape(3, 1), B])
    rhs = v[1] * sd * sd + v[2]
    out = []
    for sign in (1.0, -1.0):
        c = np.zeros(n + 1)
        c[0] = sign
        r = linprog(c, A_eq=A, b_eq=rhs, bounds=[(-theta, theta)] + [(0, None)] * n, method="highs")
        if r.status == 2:
            return None
        assert r.status == 0, r.message
        out.append(r.x[0])
    return out[0], out[1]


# ---------------------------------------------------------------- cones


def unit(rng, n=3):
    v = rng.normal(size=n)
    return v / np.linalg.norm(v)


def cone_cases(seed=1):
    """(label, 3 x n generators) for every kind of cone, several random each."""
    rng = np.random.default_rng(seed)
    out = []
    for i in range(6):
        n = int(rng.integers(3, 9))
        out.append((f"generic-{i}-{n}", rng.normal(size=(3, n)) * rng.uniform(0.1, 10.0)))
    for i in range(3):  # a pointed cone in a half-space around a random axis
        a = unit(rng)
        G = np.array([a + 0.6 * unit(rng) for _ in range(6)]).T
        out.append((f"pointed-{i}", G))
    for i in range(3):  # rank 2: generators in a random plane
        e1, e2 = np.linalg.qr(rng.normal(size=(3, 2)))[0].T
        angles = rng.uniform(0, 2 * np.pi, int(rng.integers(2, 5)))
        out.append((f"plane-sector-{i}", np.array([np.cos(t) * e1 + np.sin(t) * e2 for t in angles]).T))
    e1, e2 = np.linalg.qr(rng.normal(size=(3, 2)))[0].T
    out.append(("half-plane", np.array([e1, -e1, e2]).T))
    out.append(("whole-plane", np.array([e1, -e1, e2, -e2]).T))
    d = unit(rng)
    out.append(("line", np.array([d, -2.0 * d]).T))
    out.append(("ray", np.array([d, 3.0 * d]).T))
    out.append(("point-zero-generators", np.zeros((3, 2))))
    out.append(
        ("with-zero-generators", np.array([[1.0, 0.2, 0.1], [0, 0, 0], [0.1, 1.0, 0.3], [0, 0, 0], [0.2, 0.1, 1.0]]).T)
    )
    G = rng.normal(size=(3, 4))
    out.append(("duplicated", np.hstack([G, G[:, :2]])))
    out.append(("duplicated-scaled", np.hstack([G, 2.5 * G[:, 1:3]])))
    out.append(("half-space", np.array([e1, -e1, e2, -e2, np.cross(e1, e2)]).T))
    out.append(("whole-space", np.hstack([np.eye(3), -np.eye(3)])))
    out.append(("box-axes", np.array([[1, 0, 0], [0, 1, 0], [0, 0, 1]], dtype=float)))
    return out


CASES = cone_cases()


def facets(precision, G):
    ffi, _, _ = lib(precision)
    real = precision
    n = G.shape[1]
    b = ffi.new(f"{real}[{max(n, 1)}][3]")
    for k in range(n):
        for j in range(3):
            b[k][j] = float(G[j, k])
    idx = ffi.new(f"int[{max(n, 1)}]", list(range(n)) or [0])
    cap = n * (n - 1) // 2 + n + 3
    rows, eq, nr = ffi.new(f"{real}[{cap}][3]"), ffi.new(f"int[{cap}]"), ffi.new("int *")
    st = fn(precision, "facets")(b, idx, n, rows, eq, cap, nr)
    assert st == 0, f"cc_cone_facets returned {st}"
    R = np.array([[rows[i][j] for j in range(3)] for i in range(nr[0])]).reshape(-1, 3)
    E = np.array([eq[i] for i in range(nr[0])], dtype=bool)
    return R, E


@pytest.mark.parametrize("precision", PRECISIONS)
@pytest.mark.parametrize("label,G", CASES, ids=[c[0] for c in CASES])
def test_facets_classify_points_as_the_lp_does(precision, label, G):
    R, E = facets(precision, G)
    assert np.allclose(np.linalg.norm(R, axis=1), 1.0, atol=1e-5), "rows are not unit vectors"
    rng = np.random.default_rng(7)
    n = G.shape[1]
    pts = [G @ rng.uniform(0, 1, n) for _ in range(60)] + [rng.normal(size=3) * 3 for _ in range(140)]
    m = MARGIN[precision]
    checked, bad = 0, []
    for x in pts:
        scale = max(1.0, np.linalg.norm(x))
        vals = R @ x / scale
        ineq = vals[~E].max() if (~E).any() else -np.inf
        eqv = np.abs(vals[E]).max() if E.any() else 0.0
        if ineq > m or eqv > m:
            c_inside = False
        elif ineq < -m and eqv < m * 1e-3 or (not (~E).any() and eqv < m * 1e-3):
            c_inside = True
        else:
            continue  # within the margin of the boundary: a matter of tolerance
        checked += 1
        if c_inside != lp_member(G, x):
            bad.append((x, c_inside, ineq, eqv))
    assert checked >= 100, f"{label}: only {checked} of {len(pts)} points away from the boundary"
    assert not bad, f"{label} ({precision}): {len(bad)} points classified unlike the LP, first {bad[0]}"


@pytest.mark.parametrize("precision", PRECISIONS)
def test_facets_refuse_too_small_a_buffer_and_bad_sizes(precision):
    ffi, _, _ = lib(precision)
    b = ffi.new(f"{precision}[6][3]", [[1, 0, 0], [0, 1, 0], [0, 0, 1], [-1, 0, 0], [0, -1, 0], [0, 0, -1.5]])
    idx = ffi.new("int[6]", list(range(6)))
    rows, eq, nr = ffi.new(f"{precision}[2][3]"), ffi.new("int[2]"), ffi.new("int *")
    assert fn(precision, "facets")(b, idx, 3, rows, eq, 2, nr) == 6  # BAD_ARG: 3 facets of the octant
    assert fn(precision, "facets")(b, idx, 17, rows, eq, 2, nr) == 6
    assert fn(precision, "facets")(b, idx, 6, rows, eq, 2, nr) == 0 and nr[0] == 0  # whole space: no rows


# ---------------------------------------------------------------- kin, intervals, bounds


class Kin:
    """A cc_cone_kin over numpy data (kept alive with it)."""

    def __init__(self, precision, G, slide=None, slip=None, GcT=None, u=None, check_path=0):
        ffi, _, _ = lib(precision)
        real = precision
        n = G.shape[1]
        assert n % 2 == 0
        self.ncontact = n // 2
        self.slide = slide if slide is not None else [-1] * self.ncontact
        slip = list(slip) if slip else [0.0]
        GcT = np.eye(3) if GcT is None else GcT
        u = np.zeros((3, GcT.shape[0])) if u is None else u
        self.keep = [
            ffi.new(f"{real}[{n}][3]", G.T.tolist()),
            ffi.new("int[]", self.slide),
            ffi.new(f"{real}[]", slip),
            ffi.new(f"{real}[]", GcT.ravel().tolist()),
        ]
        self.keep += [ffi.new(f"{real}[]", list(u[i])) for i in range(3)]
        k = ffi.new("cc_cone_kin *")
        k.nc, k.ncontact, k.slide_index = GcT.shape[0], self.ncontact, self.keep[1]
        k.GcT, k.u1, k.u2, k.u3 = self.keep[3], self.keep[4], self.keep[5], self.keep[6]
        k.b, k.slip, k.check_path = self.keep[0], self.keep[2], check_path
        self.k = k


def vmat(precision, v):
    ffi, _, _ = lib(precision)
    return ffi.new(f"{precision}[3][3]", [list(map(float, r)) for r in v])


def close(a, b, precision):
    return abs(a - b) <= TOL[precision] * max(1.0, abs(b))


def even_cases():
    out = []
    for label, G in CASES:
        if G.shape[1] % 2:
            G = np.hstack([G, G[:, :1]])  # one more duplicate: two edges per contact
        out.append((label, G))
    return out


EVEN = even_cases()


@pytest.mark.parametrize("precision", PRECISIONS)
@pytest.mark.parametrize("label,G", EVEN, ids=[c[0] for c in EVEN])
def test_interval_is_the_lp_interval(precision, label, G):
    rng = np.random.default_rng(11)
    kin = Kin(precision, G)
    interval = fn(precision, "interval")
    ffi, _, _ = lib(precision)
    lo, hi = ffi.new(f"{precision} *"), ffi.new(f"{precision} *")
    bad, nonempty = [], 0
    flat = np.linalg.matrix_rank(G) < 3
    for trial in range(40):
        v = rng.normal(size=(3, 3))
        sd, theta = float(rng.uniform(-2, 2)), 20.0
        if flat and trial % 2:  # the line of s'' inside the cone's span: an interval, not a point
            v[0], v[1] = G @ rng.normal(size=G.shape[1]), G @ rng.normal(size=G.shape[1])
        if trial % 4 == 0 or (flat and trial % 2):  # a point of the cone at some s'': surely feasible
            v[2] = G @ rng.uniform(0, 1, G.shape[1]) - v[0] * rng.uniform(-1, 1) - v[1] * sd * sd
        ref = lp_interval(G, v, sd, theta)
        got = interval(kin.k, vmat(precision, v), sd, theta, 1, lo, hi)
        if ref is None or ref[1] - ref[0] < 1e-5 * (1 + abs(ref[0])):
            if got and ref is None:
                # a tangency the LP misses by its own tolerance: the C's interval must be a sliver
                if not (hi[0] - lo[0] <= 1e-5):
                    bad.append((trial, "C feasible, LP infeasible", lo[0], hi[0]))
            continue
        nonempty += 1
        if not got or not (close(lo[0], ref[0], precision) and close(hi[0], ref[1], precision)):
            bad.append((trial, ref, (lo[0], hi[0]) if got else None))
    assert not bad, f"{label} ({precision}): {bad[:3]}"
    if label not in ("point-zero-generators", "line", "ray"):
        assert nonempty >= 5, f"{label}: too few feasible trials ({nonempty})"


@pytest.mark.parametrize("precision", PRECISIONS)
def test_bounds_modes_select_edges_and_merge_the_pieces_at_rest(precision):
    """Two contacts, one sliding: paper mode uses the +1 edges always; consistent
    mode follows sign(sd), and at rest is the union of backward sliding (s'' <= 0),
    sticking (s'' = 0) and forward sliding (s'' >= 0), each from its own LP."""
    rng = np.random.default_rng(3)
    ffi, _, _ = lib(precision)
    bounds = fn(precision, "bounds")
    out, n = ffi.new(f"{precision}[3][2]"), ffi.new("int *")
    seen = {1: 0, 2: 0}
    for trial in range(60):
        G = rng.normal(size=(3, 4))
        slip = float(rng.choice([-1.0, 1.0])) * rng.uniform(0.5, 2)
        kin = Kin(precision, G, slide=[0, -1], slip=[slip])
        v = rng.normal(size=(3, 3))
        v[2] = G @ rng.uniform(0, 1, 4) - v[0] * rng.uniform(-3, 3)
        theta = 10.0

        def edges(direction, G=G, slip=slip):
            if direction == 0:
                return G
            keep = [1 if slip * direction > 0 else 0, 2, 3]  # slip along +t: the e- edge
            return G[:, keep]

        for mode, sd in ((0, 1.3), (0, -1.3), (1, 1.3), (1, -1.3), (1, 0.0)):
            st = bounds(kin.k, vmat(precision, v), mode, sd, theta, out, n)
            if mode == 1 and sd == 0.0:
                pieces = []
                for d, (a, b) in ((-1, (-theta, 0.0)), (0, (0.0, 0.0)), (1, (0.0, theta))):
                    r = lp_interval(edges(d), v, 0.0, theta)
                    if r is not None and r[1] >= a - 1e-9 and r[0] <= b + 1e-9:
                        pieces.append((max(r[0], a), min(r[1], b)))
                ref = []
                for p in sorted(pieces):
                    if ref and p[0] <= ref[-1][1] + 1e-9:
                        ref[-1] = (ref[-1][0], max(ref[-1][1], p[1]))
                    else:
                        ref.append(p)
            else:
                d = 1 if (mode == 0 or sd > 0) else -1
                r = lp_interval(edges(d), v, sd, theta)
                ref = [r] if r is not None else []
            if any(b - a < 1e-6 for a, b in ref) or any(abs(a) < 1e-6 or abs(b) < 1e-6 for a, b in ref[1:]):
                continue  # slivers and touching pieces: a matter of tolerance
            got = [(out[i][0], out[i][1]) for i in range(n[0])]
            assert (st == 0) == bool(ref), f"trial {trial} mode {mode} sd {sd}: status {st}, LP {ref}"
            assert len(got) == len(ref), f"trial {trial} mode {mode} sd {sd}: C {got}, LP {ref}"
            for (a, b), (c, e) in zip(got, ref):
                assert close(a, c, precision) and close(b, e, precision), f"trial {trial}: C {got}, LP {ref}"
            if ref:
                seen[len(ref)] = seen.get(len(ref), 0) + 1
    assert seen[1] > 20, seen


def select_reference(slide, slip, direction):
    """The documented rule of cc_cone_select: fixed contacts and direction 0 use both edges
    (2c: e+, 2c + 1: e-); a sliding contact the edge opposing its slip times the direction
    (slip along +t: e-), both when that is zero, e+ when it is NaN (not > 0)."""
    out = []
    for c, j in enumerate(slide):
        sl = slip[j] * direction if j >= 0 else 0.0
        if j < 0 or direction == 0 or sl == 0.0:
            out += [2 * c, 2 * c + 1]
        else:
            out.append(2 * c + 1 if sl > 0.0 else 2 * c)
    return out


@pytest.mark.parametrize("precision", PRECISIONS)
def test_select_follows_the_rule_for_every_slip(precision):
    """Up to 4 contacts (CC_CONE_MAX_GEN = 8), each fixed or sliding, slips of every
    sign including -0, NaN and infinities, the three directions."""
    rng = np.random.default_rng(21)
    ffi, _, _ = lib(precision)
    select = fn(precision, "select")
    idx = ffi.new("int[8]")
    values = [1.5, -0.25, 0.0, -0.0, float("nan"), float("inf"), -float("inf"), 1e-30, -3e30]
    seen = set()
    for trial in range(400):
        nct = int(rng.integers(1, 5))
        slide, slip = [], []
        for c in range(nct):
            if rng.uniform() < 0.6:
                slide.append(len(slip))
                slip.append(values[int(rng.integers(len(values)))])
            else:
                slide.append(-1)
        G = rng.normal(size=(3, 2 * nct))
        kin = Kin(precision, G, slide=slide, slip=slip or None)
        for direction in (-1, 0, 1):
            n = select(kin.k, direction, idx)
            got = [idx[i] for i in range(n)]
            slip32 = [float(np.float32(x)) for x in slip] if precision == "float" else slip
            assert got == select_reference(slide, slip32, direction), (slide, slip, direction, got)
            seen.add(len(got))
    assert seen >= {2, 4, 6, 8}, seen


@pytest.mark.parametrize("precision", PRECISIONS)
def test_finite_is_the_sum_test(precision):
    """cc_cone_finite: 1 for finite values of moderate size, 0 with any NaN or infinity
    at any position (lengths 0 to 45: every tail of the unrolled loop), 0 when the sum
    overflows."""
    rng = np.random.default_rng(22)
    ffi, _, _ = lib(precision)
    finite = fn(precision, "finite")
    big = float(np.finfo(np.float32 if precision == "float" else np.float64).max) / 2
    for n in range(0, 46):
        x = rng.normal(size=n) * 1e3
        assert finite(ffi.new(f"{precision}[]", list(x) or [0.0]), n) == 1, n
        for pos in range(n):
            for bad in (float("nan"), float("inf"), -float("inf")):
                y = list(x)
                y[pos] = bad
                assert finite(ffi.new(f"{precision}[]", y), n) == 0, (n, pos, bad)
        if n >= 12:  # at least three of the largest values in each partial sum
            assert finite(ffi.new(f"{precision}[]", [big] * n), n) == 0, n


@pytest.mark.parametrize("precision", PRECISIONS)
def test_bounds_refuse_bad_arguments(precision):
    ffi, _, _ = lib(precision)
    kin = Kin(precision, np.hstack([np.eye(3), -np.eye(3)]))
    out, n = ffi.new(f"{precision}[3][2]"), ffi.new("int *")
    v = vmat(precision, np.eye(3))
    assert fn(precision, "bounds")(kin.k, v, 2, 0.0, 1.0, out, n) == 6
    assert fn(precision, "bounds")(ffi.NULL, v, 0, 0.0, 1.0, out, n) == 6
    assert fn(precision, "bounds")(kin.k, v, 0, 0.0, 1.0, out, ffi.NULL) == 6


# ---------------------------------------------------------------- G_c and F_A


@pytest.mark.parametrize("precision", PRECISIONS)
def test_object_terms_invert_gct_and_refuse_singular_and_off_range(precision):
    rng = np.random.default_rng(5)
    ffi, _, _ = lib(precision)
    terms = fn(precision, "object_terms")
    G = rng.normal(size=(3, 4))
    for nc in (3, 4, 6):
        GcT = rng.normal(size=(nc, 3))
        x = rng.normal(size=(3, 3))
        u = x @ GcT.T  # u_i = G_c^T x_i
        v = ffi.new(f"{precision}[3][3]")
        kin = Kin(precision, G, GcT=GcT, u=u, check_path=1)
        assert terms(kin.k, v) == 0
        got = np.array([[v[i][j] for j in range(3)] for i in range(3)])
        assert np.allclose(got, x, rtol=TOL[precision] * 10, atol=TOL[precision] * 10), (got, x)
        if nc > 3:  # a u off the range of G_c^T: CONTACT with check_path, ignored without
            off = u.copy()
            off[1] += 0.1 * np.linalg.svd(GcT)[0][:, -1] * np.linalg.norm(u[1])
            assert terms(Kin(precision, G, GcT=GcT, u=off, check_path=1).k, v) == 7
            assert terms(Kin(precision, G, GcT=GcT, u=off, check_path=0).k, v) == 0
    GcT = rng.normal(size=(4, 3))
    GcT[:, 2] = GcT[:, 0] - 2 * GcT[:, 1]  # rank 2
    assert terms(Kin(precision, G, GcT=GcT).k, ffi.new(f"{precision}[3][3]")) == 4


@pytest.mark.parametrize("precision", PRECISIONS)
@pytest.mark.parametrize("label,G", EVEN[:12], ids=[c[0] for c in EVEN[:12]])
def test_contact_space_rows_classify_as_the_lp(precision, label, G):
    """F_A of A = G_c^T cone(b) in a 4-dimensional contact space (equality rows:
    the null space of G_c, and the plane of a rank-2 cone)."""
    rng = np.random.default_rng(13)
    ffi, _, _ = lib(precision)
    GcT = rng.normal(size=(4, 3))
    kin = Kin(precision, G, GcT=GcT)
    cap = 64
    F, nr, ne = ffi.new(f"{precision}[{cap * 4}]"), ffi.new("int *"), ffi.new("int *")
    assert fn(precision, "rows")(kin.k, 1, F, cap, nr, ne) == 0
    R = np.array([F[i] for i in range(nr[0] * 4)]).reshape(-1, 4)
    E = np.zeros(len(R), dtype=bool)
    E[len(R) - ne[0] :] = True
    assert ne[0] >= 2 and ne[0] % 2 == 0, "the null space of G_c gives a +/- pair"
    A = GcT @ G
    n = G.shape[1]
    pts = [A @ rng.uniform(0, 1, n) for _ in range(40)] + [rng.normal(size=4) * 3 for _ in range(40)]
    pts += [GcT @ rng.normal(size=3) for _ in range(40)]
    m, checked = MARGIN[precision], 0
    for g in pts:
        vals = R @ g / max(1.0, np.linalg.norm(g))
        ineq = vals[~E].max() if (~E).any() else -np.inf
        eqv = np.abs(vals[E]).max()
        if ineq > m or eqv > m:
            c_inside = False
        elif ineq < -m and eqv < m * 1e-3 or (not (~E).any() and eqv < m * 1e-3):
            c_inside = True
        else:
            continue
        checked += 1
        assert c_inside == lp_member(A, g), f"{label}: point {g}, rows {vals}"
    assert checked >= 60


@pytest.mark.parametrize("cc", ["gcc", "clang", "arm-none-eabi-gcc"])
@pytest.mark.parametrize("flags", [[], ["-DCC_SINGLE"]], ids=["default", "CC_SINGLE"])
def test_library_compiles_clean_in_both_precisions(cc, flags, tmp_path):
    import shutil

    if shutil.which(cc) is None:
        pytest.skip(f"{cc} not installed")
    mcu = ["-mcpu=cortex-m4", "-mthumb", "-mfloat-abi=hard", "-mfpu=fpv4-sp-d16"] if "arm" in cc else []
    for src in sorted(glob.glob(str(RUNTIME / "cc_cone*.c"))):
        r = subprocess.run(
            [cc] + STRICT + mcu + flags + ["-I", str(RUNTIME), "-c", src, "-o", str(tmp_path / "o.o")],
            capture_output=True,
            text=True,
        )
        assert r.returncode == 0, f"{cc} {flags} {src}:\n{r.stderr}"


# ---------------------------------------------------------------- against the older generated code


def test_generated_bounds_equal_the_pre_library_code():
    """Issue 12 item 5: today's bounds against the generated C of commit 8502d36
    (before the library), at 300 phase points per parameter set, all scenes, both
    modes; skips where git or that commit is not available. The library alone
    gave bitwise the same bounds (commit a04e67f); the object-side form of Eqn 15
    (issue 12 item 4) moves them by rounding: at most 1.5e-13 relative in double
    (4,000 points per set: bench/compare_old.py), and the float build moves
    closer to the double one."""
    sys.path.insert(0, str(ROOT / "bench"))
    import compare_old

    if compare_old.git_file(compare_old.REV, "generated/paper_pr/paper_pr.c") is None:
        pytest.skip(f"git or commit {compare_old.REV} not available")
    for name in compare_old.SCENES:
        r = compare_old.compare(name, npts=300)
        assert r is not None
        tol = 1e-4 if name.endswith("_f32") else 1e-12
        assert not r["status"], "\n".join(r["status"][:5])
        assert r["bounds"] <= tol, f"{name}: bounds differ by {r['bounds']:.3g} relative"
        assert r["cone"] <= (1e-5 if name.endswith("_f32") else 1e-12), f"{name}: F_A differ by {r['cone']:.3g}"
