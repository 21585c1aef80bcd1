"""An independent reference for the controllable sets of runtime/cc_track.c (cc_track_table_build):
TOPP-RA's backward recursion (Pham and Pham) in which each one-step set is computed exactly by two
linear programs over (s'', lambda, x), x = s_dot^2, on the object's Newton-Euler equations of
tests/reference.py (scipy's HiGHS), not with the C bounds:

    m (q_o' s'' + q_o'' x)[x, y] = sum_k lambda_k f_k + m g,   I (...)[theta] = sum_k lambda_k (r_k x f_k)
    -Theta <= s'' <= Theta,   lambda_k >= its margin's floor,   0 <= x <= x_cap,
    x_lo_{i+1} <= x + 2 s'' (s_{i+1} - s_i) <= x_hi_{i+1}

and (the scheme of both ends, the C's default) the same equations at s_{i+1} with x + 2 s'' d and
their own multipliers. min x and max x give K_i = [x_lo_i, x_hi_i] exactly: the sliding edges are
fixed by the sign of the motion (dir, the one-sided limit at x = 0), so the constraints are linear in (s'', lambda, x) and the
one-step set is the projection of a polyhedron, an interval. The path's pose q(s) (and so q_o', q_o''
by finite differences) comes from the compiled scene's path function, checked separately against
the contacts by tests/test_bounds_vs_lp.py.
"""

import numpy as np
from scipy.optimize import linprog

import cload
import reference as R


def model_and_path(sc, case):
    """The reference Model of the scene's case, its path function q(s) and range."""
    data = cload.scene_data(sc.name.removesuffix("_f32"))
    c = sc.case(case)
    values = dict(R.parameter_sets(data))[f"case {data['case'][case]['name']}"]
    a, b = sc.range(c.params)
    return R.Model(data, values), (lambda x: sc.path(x, params=c.params).q), (a, b)


class Points:
    """Reference path points at the grid's s, computed once."""

    def __init__(self, sc, case):
        self.model, self.qf, (self.a, self.b) = model_and_path(sc, case)
        self.cache = {}

    def at(self, s):
        s = float(s)
        if s not in self.cache:
            self.cache[s] = R.path_point(self.model, self.qf, min(max(s, self.a), self.b), self.a, self.b)
        return self.cache[s]


def _linear_system(pp, motion):
    """(A, g, lambda bounds, cap rows): A [s'', lambda, x] = g, the dynamics linear in x = s_dot^2."""
    A0, g, lam, ub = R._system(pp, 0.0, motion)
    _, b1, _, _ = R._system(pp, 1.0, motion)
    coef = g - b1  # b_eq = g - coef s_dot^2
    A = np.hstack([A0, coef.reshape(3, 1)])
    cap = None if ub is None else (np.hstack([ub[0], np.zeros((len(ub[1]), 1))]), ub[1])
    return A, g, lam, cap


def one_step(pp, motion, d, lo_next, hi_next, x_cap, pp_next=None):
    """[min x, max x] of the states at pp.s that reach [lo_next, hi_next] at distance d, or None.
    With pp_next (the scheme of both ends) the same s'' must also satisfy the dynamics at pp_next
    with x + 2 d s'': variables [s'', lambda, lambda_next, x]."""
    A, g, lam, cap = _linear_system(pp, motion)
    if pp_next is not None:
        B, g1, lam1, cap1 = _linear_system(pp_next, motion)
        k, k1 = A.shape[1] - 2, B.shape[1] - 2  # the multipliers' counts
        top = np.hstack([A[:, : 1 + k], np.zeros((3, k1)), A[:, -1:]])
        u1 = B[:, :1] + 2.0 * d * B[:, -1:]  # s'' enters the next dynamics through x + 2 d s''
        bot = np.hstack([u1, np.zeros((3, k)), B[:, 1 : 1 + k1], B[:, -1:]])
        A, g, lam = np.vstack([top, bot]), np.r_[g, g1], list(lam) + list(lam1)
        caps = []
        if cap is not None:
            caps.append((np.hstack([cap[0][:, : 1 + k], np.zeros((len(cap[1]), k1)), cap[0][:, -1:]]), cap[1]))
        if cap1 is not None:
            M = cap1[0]
            caps.append((np.hstack([M[:, :1], np.zeros((len(cap1[1]), k)), M[:, 1 : 1 + k1], M[:, -1:]]), cap1[1]))
        cap = (np.vstack([c[0] for c in caps]), np.concatenate([c[1] for c in caps])) if caps else None
    n = A.shape[1]
    T = pp.model.sdd_bound
    row = np.zeros(n)
    row[0], row[-1] = 2.0 * d, 1.0
    A_ub, b_ub = [row, -row], [hi_next, -lo_next]
    if cap is not None:
        A_ub, b_ub = np.vstack([np.array(A_ub), cap[0]]), np.r_[b_ub, cap[1]]
    bounds = [(-T, T)] + list(lam) + [(0.0, x_cap)]
    out = []
    for sign in (1.0, -1.0):
        c = np.zeros(n)
        c[-1] = sign
        r = linprog(c, A_ub=A_ub, b_ub=b_ub, A_eq=A, b_eq=g, bounds=bounds, method="highs", options=R.HIGHS)
        if r.status == 2:
            return None
        if r.status != 0:
            raise R.ReferenceLPError(f"one-step LP at s={pp.s}: {r.message}")
        out.append(float(r.x[-1]))
    return out[0], out[1]


def table(points, grid, goal, dir_=1, x_cap=2500.0, ends=True):
    """The reference sets (x_lo, x_hi) over grid for goal set goal, or (index, None) where one is
    empty; ends: the s'' of each step admissible at both its ends (cc_track_table_config.ends)."""
    n = len(grid)
    lo, hi = np.zeros(n), np.zeros(n)
    lo[-1], hi[-1] = goal
    for i in range(n - 2, -1, -1):
        k = one_step(
            points.at(grid[i]),
            dir_,
            grid[i + 1] - grid[i],
            lo[i + 1],
            hi[i + 1],
            x_cap,
            points.at(grid[i + 1]) if ends else None,
        )
        if k is None:
            return i, None
        lo[i], hi[i] = k
    return lo, hi


def admissible(points, s, sd, mode):
    """The reference's admissible s'' intervals at (s, sd) (tests/reference.py's LP)."""
    return R.bounds(points.at(s), sd, mode).intervals
