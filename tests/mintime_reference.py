"""An independent minimum-time reference for plans that may reverse.

It does not use runtime/cc_phase: it takes only the admissible s'' of a scene
(the generated NAME_bounds, compiled and called in batches through a few
lines of C below, or any vectorised Python function) and solves the
time-optimal problem by a dynamic program on an s grid.

Why the decomposition is exact.  A motion from rest to rest whose s_dot
changes sign passes through s_dot = 0 at each reversal, so it is a chain of
monotone rest-to-rest pieces.  The bounds depend on the state only, so each
piece of an optimal chain is itself a time-optimal monotone rest-to-rest
motion (principle of optimality), and the optimum over chains with one
reversal (back from the start to a rest point r, then forward to the goal;
r = start is the direct plan) is

    T* = min_r  T_back(s_start -> r) + T_fwd(r -> s_goal),

with no assumption on the structure of the pieces (bang-bang or not).

Each monotone piece is solved as in TOPP-RA (Pham & Pham 2018), in the
variable w = s_dot^2 along the direction of motion: controllable sets
K_k = [kmin_k, kmax_k] computed backward from the piece's end, then the
greedy forward pass w_{k+1} = min(w_k + 2 ds hi_k(w_k), kmax_{k+1}), which is
optimal for the discretised problem (u constant on each grid interval and
admissible at its left end), and dt = 2 ds / (sqrt(w_k) + sqrt(w_{k+1})).
The backward piece s_start -> r is solved in reversed time: tau = -t turns it
into a motion from r to s_start with s increasing, speed -s_dot and
acceleration s'' admissible at (s, s_dot = -sqrt(w)).  Both pieces thus have
one fixed end (s_start, s_goal) and the rest point r as their free start, so
one controllable set per piece and vectorised forward passes over all r
give T(r) on the whole grid.

Bounds as tables.  At fixed s and a fixed sign of s_dot the generated set is
{u : rows(u, w) <= 0} with rows affine in (u, w) (Eqn 16), so its ends are
piecewise linear in w (hi concave, lo convex) and its w-range is an
interval [0, w_mvc(s)].  They are tabulated at J + 1 speeds
s_dot_j = sign * (j / J) * sd_mvc(s) (the MVC by bisection, all s at once),
s_dot = sign * rest_eps at rest (the one-sided limit), and interpolated
linearly in w: between two table points this is exact, and across a kink of
the active row the chord lies inside the set (conservative).

Accuracy.  The scheme is first order in ds (u is held at its left end
value); durations are computed on a sequence of grids and extrapolated
(Richardson, order 1), and the difference between the last extrapolations
is stated as the reference's error.  Where the bounds jump in s (theta_crit)
the jump is located to one grid interval, which is also first order.

Moving ends (tests/test_phase_plane.py).  A goal moving forward
(sd_goal > 0) ends the forward pieces' controllable sets at w = sd_goal^2
instead of rest.  A start moving forward (sd_start > 0) starts the direct
pass at w = sd_start^2.  A start moving backward (sd_start < 0) has no
direct plan; its backward piece (reversed time, as above) ends at w =
sd_start^2 at the start instead of rest, the rest point r strictly below
the start.  A goal below the start is the same problem in sigma = -s:
mirrored(bounds) is the admissible set at (sigma, sigma_dot) = (-s, -s_dot),
negated (an exact change of variables: no symmetry of the bounds assumed).
Plans with two reversals from rest (forward to a rest point r1, back to r2,
forward to the goal): min_time2, a minimum over r1 of a forward rest-to-rest
piece and a one-reversal plan from r1.

Scope (what it does not do): a start moving forward followed by a retreat
(only its direct plan, and the value of a given turning point), plans with
three or more reversals, a w-range at some s that does not contain rest.
"""

import math

import numpy as np

import cload
from contactgen.api import api
from contactgen import resources

REST_EPS = 1e-9


# ---------------------------------------------------------------- bounds
class SceneBounds:
    """Vectorised bounds of a generated scene: f(s, sd) -> (ok, lo, hi),
    lo/hi the outermost ends of the admissible set (one interval wherever
    s_dot != 0 or in paper mode).  A dozen lines of C loop over the arrays,
    compiled with the scene's C into build/tests/<scene>/."""

    def __init__(self, scene, params, mode):
        self.scene = scene
        sc = cload.load(scene)
        self.sc = sc
        self.p = params
        self.mode = sc.modes[mode] if isinstance(mode, str) else int(mode)
        name = scene
        src = f"""
#include "{name}.h"
int {name}_batch_bounds(const {name}_params *p, int mode, int n, const double *s,
                        const double *sd, int *st, double *lo, double *hi)
{{
    int i;
    for (i = 0; i < n; ++i) {{
        {name}_interval iv[{name.upper()}_MAX_INTERVALS];
        int m = 0;
        st[i] = {name}_bounds(p, mode, s[i], sd[i], iv, &m);
        if (st[i] == 0 && m > 0) {{ lo[i] = iv[0].lo; hi[i] = iv[m - 1].hi; }}
        else {{ lo[i] = 0.0; hi[i] = 0.0; if (st[i] == 0) st[i] = -1; }}
    }}
    return 0;
}}
"""
        c, h = cload.sources(scene)
        out = cload.BUILD / scene
        loop = cload.source_file(out, f"batch_{scene}", src)
        # the scene's C links the scene-independent runtime (the scene and cone libraries); its header
        # includes the runtime's cc_scene_api.h
        so = api.compile_shared(
            [loop, c] + resources.runtime_sources(),
            [c.parent, resources.runtime_dir()],
            out_dir=out,
            stem=f"libbatch_{scene}",
        )
        L = api.Library(
            so,
            api.header_cdef([h], include_dirs=[resources.runtime_dir()])
            + f"""
int {name}_batch_bounds(const {name}_params *p, int mode, int n, const double *s,
                        const double *sd, int *st, double *lo, double *hi);""",
        )
        self.ffi, self.lib = L.ffi, L.lib
        self.fn = getattr(self.lib, f"{name}_batch_bounds")
        # the params struct of cload's ffi, copied into this ffi's type
        self.pp = self.ffi.new(f"{name}_params *")
        for k in sc.param_names:
            setattr(self.pp, k, float(getattr(params, k)))
        self.calls = 0

    def __call__(self, s, sd):
        s = np.ascontiguousarray(np.broadcast_to(s, np.broadcast(s, sd).shape), dtype=float)
        sd = np.ascontiguousarray(np.broadcast_to(sd, s.shape), dtype=float)
        shape = s.shape
        s, sd = s.ravel(), sd.ravel()
        n = s.size
        st = np.empty(n, dtype=np.intc)
        lo = np.empty(n)
        hi = np.empty(n)
        f = self.ffi.from_buffer
        self.fn(
            self.pp,
            self.mode,
            n,
            f("double[]", s),
            f("double[]", sd),
            f("int[]", st),
            f("double[]", lo),
            f("double[]", hi),
        )
        self.calls += n
        return (st == 0).reshape(shape), lo.reshape(shape), hi.reshape(shape)


# ---------------------------------------------------------------- tables
def api_bounds(sc, p, mode):
    """The bounds of a scene loaded or built through the Python API (contactgen.build: e.g. a
    scene written by a test, not in generated/) as min_time takes them: f(s, sd) -> (ok, lo, hi),
    lo / hi the outermost ends."""

    def flat(s, sd):
        b = sc.bounds(s, sd, mode=mode, params=p, check=False)
        n, lo, hi = np.asarray(b.n), np.asarray(b.lo), np.asarray(b.hi)
        ok = (np.asarray(b.status) == 0) & (n > 0)
        top = np.take_along_axis(hi, np.clip(n - 1, 0, None)[:, None], 1)[:, 0]
        return ok, np.where(ok, lo[:, 0], np.nan), np.where(ok, top, np.nan)

    def f(s, sd):
        s, sd = np.broadcast_arrays(np.asarray(s, float), np.asarray(sd, float))
        return tuple(x.reshape(s.shape) for x in flat(s.ravel(), sd.ravel()))

    return f


def tables(bounds, ys, sign, J=8, sd_cap=50.0, iters=48, rounds=4):
    """Per grid point y_k: the MVC w_mvc[k] (-1 where even rest is not
    admissible), table nodes W[k, :] in w and the set's ends LO/HI there,
    for motion with sign(s_dot) = sign.  J + 1 nodes evenly spaced in s_dot
    up to the MVC, then `rounds` refinements, each of which puts one node in
    every interval: at the kink of hi (or of lo) where the interval's
    midpoint shows one, located where the lines of the neighbouring
    intervals meet, else at the midpoint."""
    N = ys.size
    ok0, _, _ = bounds(ys, sign * REST_EPS * np.ones(N))
    okc, _, _ = bounds(ys, sign * sd_cap * np.ones(N))
    a = np.zeros(N)
    b = np.full(N, sd_cap)
    for _ in range(iters):  # bisection for the MVC, all y at once
        m = 0.5 * (a + b)
        ok, _, _ = bounds(ys, sign * np.maximum(m, REST_EPS))
        a = np.where(ok, m, a)
        b = np.where(ok, b, m)
    sdm = np.where(okc, sd_cap, a)

    def ev(w):
        return bounds(np.repeat(ys[:, None], w.shape[1], axis=1), sign * np.maximum(np.sqrt(w), REST_EPS))

    W = (sdm[:, None] * (np.arange(J + 1) / J)[None, :]) ** 2
    ok, LO, HI = ev(W)
    good = ok0 & ok.all(axis=1)
    # the slopes at both ends of the w range (for the kinks in the first and
    # the last interval, which have only one neighbour)
    We = np.stack([1e-6 * W[:, -1], (1 - 1e-6) * W[:, -1]], axis=1)
    oke, LOe, HIe = ev(We)
    good &= oke.all(axis=1)
    dw = np.maximum(1e-6 * W[:, -1], 1e-300)
    end_slopes = {
        id(LO): ((LOe[:, 0] - LO[:, 0]) / dw, (LO[:, -1] - LOe[:, 1]) / dw),
        id(HI): ((HIe[:, 0] - HI[:, 0]) / dw, (HI[:, -1] - HIe[:, 1]) / dw),
    }
    s_end = [end_slopes[id(LO)], end_slopes[id(HI)]]
    for _ in range(rounds):
        Wm = 0.5 * (W[:, 1:] + W[:, :-1])
        okm, LOm, HIm = ev(Wm)
        good &= okm.all(axis=1)
        scale = 1e-9 * (1.0 + np.abs(HI).max(axis=1, keepdims=True) + np.abs(LO).max(axis=1, keepdims=True))
        new = Wm.copy()
        todo = np.zeros(Wm.shape, bool)
        for (V, Vm), (s0, s1) in zip(((LO, LOm), (HI, HIm)), s_end):
            err = np.abs(Vm - 0.5 * (V[:, 1:] + V[:, :-1])) > scale
            sl = np.diff(V, axis=1) / np.maximum(np.diff(W, axis=1), 1e-300)
            sL = np.concatenate([s0[:, None], sl[:, :-1]], axis=1)  # slope left of interval j
            sR = np.concatenate([sl[:, 1:], s1[:, None]], axis=1)  # slope right of it
            d = sL - sR
            with np.errstate(divide="ignore", invalid="ignore"):
                wk = (V[:, 1:] - V[:, :-1] + sL * W[:, :-1] - sR * W[:, 1:]) / d
            mar = 1e-3 * (W[:, 1:] - W[:, :-1])
            inside = err & np.isfinite(wk) & (wk > W[:, :-1] + mar) & (wk < W[:, 1:] - mar)
            new = np.where(inside, wk, new)  # HI (second) wins where both kink
            todo |= inside
        okk, LOk, HIk = ev(np.where(todo, new, Wm))
        good &= okk.all(axis=1)
        LOn = np.where(todo, LOk, LOm)
        HIn = np.where(todo, HIk, HIm)
        W = np.concatenate([W, new], axis=1)
        LO = np.concatenate([LO, LOn], axis=1)
        HI = np.concatenate([HI, HIn], axis=1)
        o = np.argsort(W, axis=1, kind="stable")
        W = np.take_along_axis(W, o, axis=1)
        LO = np.take_along_axis(LO, o, axis=1)
        HI = np.take_along_axis(HI, o, axis=1)
    wm = np.where(good, sdm * sdm, -1.0)
    return dict(wmvc=wm, W=W, LO=LO, HI=HI, good=good)


def _interp_rows(W, V, k, w):
    return np.interp(w, W[k], V[k])


# ---------------------------------------------------------------- one piece
def controllable(tab, ds, w_end=0.0):
    """TOPP-RA controllable sets [kmin_k, kmax_k] (w) of reaching rest
    (w = w_end) at the last grid point; empty sets are (inf, -inf)."""
    W, LO, HI, good = tab["W"], tab["LO"], tab["HI"], tab["good"]
    N = W.shape[0]
    kmin = np.full(N, np.inf)
    kmax = np.full(N, -np.inf)
    if good[-1]:
        kmin[-1] = kmax[-1] = w_end
    for k in range(N - 2, -1, -1):
        a1, b1 = kmin[k + 1], kmax[k + 1]
        if not good[k] or not (a1 <= b1):
            continue
        w = W[k]
        glo = w + 2 * ds * LO[k]  # least reachable w at k+1 from (k, w)
        ghi = w + 2 * ds * HI[k]  # greatest
        # slack for rounding (the end set {0} is a point)
        tol = 1e-12 * (1.0 + b1)
        c = (glo <= b1 + tol) & (ghi >= a1 - tol)
        idx = np.nonzero(c)[0]
        if idx.size == 0:
            # the set may lie inside one table interval: try each interval
            lo_w, hi_w = _inside_segments(w, glo, ghi, a1, b1)
            if lo_w is None:
                continue
            kmin[k], kmax[k] = lo_w, hi_w
            continue
        j0, j1 = idx[0], idx[-1]
        kmax[k] = w[j1] if j1 == w.size - 1 else _edge(w, glo, ghi, a1, b1, j1, j1 + 1)
        kmin[k] = w[j0] if j0 == 0 else _edge(w, glo, ghi, a1, b1, j0, j0 - 1)
    return kmin, kmax


def _edge(w, glo, ghi, a1, b1, j_in, j_out):
    """The w between table points j_in (inside) and j_out (outside) where the
    linear interpolants of glo <= b1 and ghi >= a1 stop holding."""
    t = 1.0
    dlo = glo[j_out] - glo[j_in]
    if glo[j_out] > b1 and dlo > 0:
        t = min(t, (b1 - glo[j_in]) / dlo)
    dhi = ghi[j_out] - ghi[j_in]
    if ghi[j_out] < a1 and dhi < 0:
        t = min(t, (a1 - ghi[j_in]) / dhi)
    t = max(0.0, t)
    return w[j_in] + t * (w[j_out] - w[j_in])


def _inside_segments(w, glo, ghi, a1, b1):
    for j in range(w.size - 1):
        # t in [0,1] with glo(t) <= b1 and ghi(t) >= a1, both linear
        lo_t, hi_t = 0.0, 1.0
        for g0, g1, bound, le in ((glo[j], glo[j + 1], b1, True), (ghi[j], ghi[j + 1], a1, False)):
            d = g1 - g0
            if abs(d) < 1e-300:
                if (g0 > bound) if le else (g0 < bound):
                    lo_t, hi_t = 1.0, 0.0
                continue
            t = (bound - g0) / d
            if (d > 0) == le:
                hi_t = min(hi_t, t)
            else:
                lo_t = max(lo_t, t)
        if lo_t <= hi_t:
            return w[j] + lo_t * (w[j + 1] - w[j]), w[j] + hi_t * (w[j + 1] - w[j])
    return None, None


def forward_times(tab, K, ds, starts, w0=0.0):
    """Greedy forward passes from rest (or from w = w0) at grid indices
    `starts` (array) to the last grid point; returns the durations (inf where
    the start is not controllable or a pass stalls)."""
    kmin, kmax = K
    W, HI = tab["W"], tab["HI"]
    N = W.shape[0]
    starts = np.asarray(starts)
    M = starts.size
    tol = 1e-9
    if w0 == 0:
        alive = (kmin[starts] <= tol) & (kmax[starts] >= 0)
    else:
        alive = (kmin[starts] <= w0 + tol * (1 + w0)) & (kmax[starts] >= w0 - tol * (1 + w0))
    w = np.full(M, float(w0))
    T = np.where(alive, 0.0, np.inf)
    k0 = int(starts.min()) if M else N
    for k in range(k0, N - 1):
        act = alive & (starts <= k)
        if not act.any():
            continue
        hi = np.interp(w, W[k], HI[k])
        wn = np.minimum(w + 2 * ds * hi, kmax[k + 1])
        bad = act & ((wn < kmin[k + 1] - tol * (1 + kmax[k + 1])) | (wn < 0) & (w <= 0))
        wn = np.maximum(wn, 0.0)
        den = np.sqrt(w) + np.sqrt(wn)
        stall = act & (den <= 0)
        dt = np.where(act & ~stall, 2 * ds / np.where(den > 0, den, 1.0), 0.0)
        T = T + dt
        alive = alive & ~bad & ~stall
        T = np.where(alive, T, np.inf)
        w = np.where(act, wn, w)
    return T


def profile(tab, K, ds, start):
    """The greedy pass from rest at one grid index: (w along the grid from
    the start, times)."""
    kmin, kmax = K
    W, HI = tab["W"], tab["HI"]
    N = W.shape[0]
    w = [0.0]
    t = [0.0]
    for k in range(start, N - 1):
        hi = np.interp(w[-1], W[k], HI[k])
        wn = max(0.0, min(w[-1] + 2 * ds * hi, kmax[k + 1]))
        den = math.sqrt(w[-1]) + math.sqrt(wn)
        t.append(t[-1] + (2 * ds / den if den > 0 else math.inf))
        w.append(wn)
    return np.array(w), np.array(t)


# ---------------------------------------------------------------- plans
def mirrored(bounds):
    """The admissible set in sigma = -s: at (sigma, sigma_dot) the set of
    -s'' for s'' admissible at (-sigma, -sigma_dot), i.e. [-hi, -lo]."""

    def mb(s, sd):
        ok, lo, hi = bounds(-np.asarray(s, float), -np.asarray(sd, float))
        return ok, -hi, -lo

    return mb


def min_time(bounds, s_start, s_goal, s_lo, n, J=8, sd_cap=50.0, retreat=True, coarse=8, sd_start=0.0, sd_goal=0.0):
    """Minimum time from (s_start, sd_start) to (s_goal, sd_goal) (s_goal >
    s_start, sd_goal >= 0) over the direct plan and every plan with one
    reversal whose rest point r lies in [s_lo, s_start] on a grid of n
    intervals over [s_start, s_goal] (extended backward with the same
    spacing).  sd_start > 0: the direct plan only; sd_start < 0: no direct
    plan, r < s_start.  Returns a dict: T (the optimum), r (its rest point),
    T_direct, and the curve (r_grid, T(r))."""
    assert s_goal > s_start and sd_goal >= 0
    ds = (s_goal - s_start) / n
    nb = max(0, int(math.floor((s_start - s_lo) / ds + 1e-9))) if retreat and sd_start <= 0 else 0
    ys = s_start + ds * np.arange(-nb, n + 1)
    i0 = nb  # index of s_start
    # forward pieces r -> goal: s increasing, s_dot > 0
    tf = tables(bounds, ys, +1.0, J, sd_cap)
    Kf = controllable(tf, ds, w_end=sd_goal**2)
    out = dict(ds=ds, n=n)
    if sd_start < 0 and nb == 0:
        raise ValueError("a start moving backward needs the retreat (s_lo below the start)")
    if nb == 0:
        Tf = forward_times(tf, Kf, ds, np.array([i0]), w0=sd_start**2)
        out.update(T=float(Tf[0]), r=s_start, T_direct=float(Tf[0]), r_grid=np.array([s_start]), T_r=Tf)
        return out
    # backward pieces start -> r in reversed time: s increasing from r to the
    # start (arriving there at rest, or at |sd_start|), admissible s'' at
    # s_dot = -sqrt(w)
    yb = ys[: i0 + 1]
    tb = tables(bounds, yb, -1.0, J, sd_cap)
    Kb = controllable(tb, ds, w_end=sd_start**2)
    # coarse scan of the rest points, then every grid point near the best
    top = i0 if sd_start == 0 else i0 - 1  # moving backward: r below the start
    cand = np.arange(0, top + 1, coarse)
    if cand[-1] != top:
        cand = np.append(cand, top)
    T_c = _total(tf, Kf, tb, Kb, ds, cand, i0)
    best = cand[int(np.argmin(T_c))]
    fine = np.arange(max(0, best - 2 * coarse), min(top, best + 2 * coarse) + 1)
    T_fi = _total(tf, Kf, tb, Kb, ds, fine, i0)
    allc = np.concatenate([cand, fine])
    allT = np.concatenate([T_c, T_fi])
    order = np.argsort(allc)
    allc, allT = allc[order], allT[order]
    j = int(np.argmin(allT))
    T_direct = float(allT[allc == i0][0]) if sd_start == 0 else math.inf
    out.update(
        T=float(allT[j]), r=float(ys[allc[j]]), T_direct=T_direct, r_grid=ys[allc], T_r=allT, i_best=int(allc[j])
    )
    return out


def _total(tf, Kf, tb, Kb, ds, cand, i0):
    Tf = forward_times(tf, Kf, ds, cand)
    back = cand < i0
    Tb = np.zeros(cand.size)
    if back.any():
        Tb[back] = forward_times(tb, Kb, ds, cand[back])
    return Tf + Tb


def min_time2(bounds, s_start, s_goal, s_lo, s_hi, ds, r1s, **kw):
    """Plans with two reversals from rest: forward from s_start to rest at
    r1 (in (s_start, s_hi]), back to a rest point r2 >= s_lo, forward to the
    goal: min over the rest points r1 in r1s of T_fwd(s_start -> r1) (a
    monotone rest-to-rest piece) + min_time(r1 -> s_goal) (direct or one
    reversal), each on a grid of spacing about ds.  Returns (T, r1, [(r1,
    T1, T2)])."""
    rows = []
    for r1 in r1s:
        assert s_start < r1 <= s_hi
        n1 = max(2, int(round((r1 - s_start) / ds)))
        t1 = min_time(bounds, s_start, r1, s_start, n1, retreat=False, **kw)["T"]
        n2 = max(2, int(round(abs(s_goal - r1) / ds)))
        if s_goal > r1:
            t2 = min_time(bounds, r1, s_goal, s_lo, n2, **kw)["T"]
        else:
            t2 = math.inf
        rows.append((r1, t1, t2))
    tot = [a + b for _, a, b in rows]
    j = int(np.argmin(tot))
    return float(tot[j]), rows[j][0], rows


def converged(bounds, s_start, s_goal, s_lo, ns=(1000, 2000, 4000), **kw):
    """min_time on grids of ns intervals (each twice the previous), with
    first-order Richardson extrapolation.  Returns (T_extrapolated, error
    estimate, [results])."""
    res = [min_time(bounds, s_start, s_goal, s_lo, n, **kw) for n in ns]
    T = np.array([r["T"] for r in res])
    R = 2 * T[1:] - T[:-1]  # order-1 extrapolations
    if R.size >= 2:
        err = abs(R[-1] - R[-2])
    else:
        err = abs(T[-1] - T[-2])
    return float(R[-1]), float(err), res
