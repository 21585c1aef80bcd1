"""The rigid model of the contact forces (LPs, scipy's HiGHS): the feed-forward's forces and the
admissible s'' of tests/sim_plans.py's force-bounded sketch."""

import math

import numpy as np

from .geometry import _perp, _body_frame, _contact_normal


# ------------------------------------------------- rigid-model contact forces
def rigid_sdd_interval(G, s, sd, motion, f_max=None, theta=None, f_min=None, delta=0.0, cap="multipliers"):
    """[min, max] of s'' at (s, s_dot) for the rigid model of rigid_contact_forces
    (sliding contacts on the cone edge against the slip of the given motion sign,
    fixed contacts in their cone), with every contact's force bounded by
    f_max[name] (N; a float for every contact): with cap="multipliers" the sum of
    its cone multipliers (tests/sim_plans.py's sketch), with cap="normal" its
    normal force (the generated bounds' margin_fmax: docs/c-interface.md)
    and |s''| <= theta, at least f_min[name] along each named contact's normal and
    friction angles reduced by delta (the planner's margins, here in the rigid
    model); None where no s'' is feasible.  Two LPs (HiGHS)."""
    from scipy.optimize import linprog

    W, owner, lo = _rigid_columns(G, s, motion, f_min, delta)
    q, dq, ddq = G.q(s), G.dq(s), G.ddq(s)
    Mv = np.array([G.mass, G.mass, G.inertia])
    # [-M dq | W] [s''; lambda] = M ddq sd^2 - m g
    A = np.hstack([(-Mv * dq[:3]).reshape(3, 1), W])
    b = Mv * ddq[:3] * sd * sd - np.array([G.mass * G.gravity[0], G.mass * G.gravity[1], 0.0])
    bounds = [(-theta, theta) if theta else (-1e4, 1e4)] + list(zip(lo, [None] * len(lo)))
    A_ub, b_ub = None, None
    if f_max is not None:
        names = [c.name for c in G.scene.contacts]
        fm = f_max if isinstance(f_max, dict) else {n: float(f_max) for n in names}
        rows = []
        normal = {c.name: _contact_normal(G, c, q) for c in G.scene.contacts}
        for n, v in fm.items():
            rows.append(
                np.r_[
                    0.0, [(1.0 if cap == "multipliers" else float(normal[n] @ f)) if o == n else 0.0 for o, f in owner]
                ]
            )
        A_ub, b_ub = np.array(rows), np.array(list(fm.values()))
    c = np.zeros(A.shape[1])
    c[0] = 1.0
    r1 = linprog(c, A_ub=A_ub, b_ub=b_ub, A_eq=A, b_eq=b, bounds=bounds, method="highs")
    if r1.status != 0:
        return None
    r2 = linprog(-c, A_ub=A_ub, b_ub=b_ub, A_eq=A, b_eq=b, bounds=bounds, method="highs")
    return float(r1.x[0]), float(r2.x[0]) if r2.status == 0 else float(r1.x[0])


def _rigid_columns(G, s, motion, f_min=None, delta=0.0):
    """Unit-multiplier wrenches (3 x K) on the object at q(s), their contacts and
    directions, and the multipliers' lower bounds (rigid_contact_forces)."""
    sc = G.scene
    q, dq = G.q(s), G.dq(s)
    cols, owner, lo = [], [], []
    for c in sc.contacts:
        e = G.edges[(c.edge_body, c.edge)]
        pts = {"object": G.obj_points, "environment": G.env_points}.get(c.point_body) or G.arm_points[c.point_body]
        o, R = _body_frame(G, c.point_body, q)
        P = o + R @ pts[c.point]
        _, Re = _body_frame(G, c.edge_body, q)
        n_out = Re @ e["normal"]
        n = -n_out if c.edge_body == "object" else n_out  # the force direction on the object
        t = _perp(n)
        a = G.friction[c.name] - (delta.get(c.name, 0.0) if isinstance(delta, dict) else delta)
        r = P - q[:2]
        ep, em = n * math.cos(a) + t * math.sin(a), n * math.cos(a) - t * math.sin(a)
        if c.mode == "fixed" or motion == 0:
            gens = [ep, em]
        else:
            # the object's material point at P against the environment (the paper's
            # scenes slide only object points on the environment and the environment's
            # points on the object)
            v = dq[:2] + dq[2] * _perp(r)
            gens = [em if float(t @ v) * motion > 0 else ep]
        fm = (f_min or {}).get(c.name, 0.0)
        for f in gens:
            cols.append(np.array([f[0], f[1], r[0] * f[1] - r[1] * f[0]]))
            owner.append((c.name, f))
            # sliding: the one edge carries the least normal force (its multiplier >= f_min / cos a)
            lo.append(fm / math.cos(a) if fm > 0 and len(gens) == 1 else 0.0)
        if fm > 0 and len(gens) == 2:
            cols.append(np.array([n[0], n[1], r[0] * n[1] - r[1] * n[0]]))
            owner.append((c.name, n))
            lo.append(fm)
    return np.array(cols).T, owner, lo


def rigid_contact_forces(G, s, sd, sdd, f_min=None, delta=0.0):
    """The forces on the object (world, per contact name) of the rigid model at
    (s, s_dot, s''): Newton-Euler of the object with each sliding contact's
    force on the friction-cone edge that opposes its actual slip (the
    'consistent' sense; at s_dot = 0 the sense of s''), fixed contacts anywhere
    in their cone with at least f_min[name] along the normal (a sliding contact:
    on its edge with at least that normal force), the scene's own friction angles
    less delta (rad; a dict: per contact).  Of the forces that balance (internal forces of a wedge
    leave a family), the one with the least force at the robot's contacts (an
    LP, scipy's HiGHS).  Returns (dict name -> 2-vector, residual): a residual
    > 0 is the least-squares misfit where no such forces exist."""
    from scipy.optimize import linprog, nnls

    sc = G.scene
    dq, ddq = G.dq(s), G.ddq(s)
    motion = sd if abs(sd) > 1e-9 else sdd
    # at rest with s'' = 0 (a hold) every contact sticks: full cones
    W, owner, lo = _rigid_columns(G, s, 0 if motion == 0 else (1 if motion > 0 else -1), f_min, delta)
    acc = dq * sdd + ddq * sd * sd
    b = np.array([G.mass * acc[0], G.mass * acc[1], G.inertia * acc[2]]) - np.array(
        [G.mass * G.gravity[0], G.mass * G.gravity[1], 0.0]
    )
    on_robot = {c.name for c in sc.contacts if c.point_body not in ("object", "environment")}
    # the least force at the robot's contacts (and, of those, a little the least elsewhere)
    weight = [1.0 if name in on_robot else 1e-3 for name, _ in owner]
    res = linprog(np.array(weight), A_eq=W, b_eq=b, bounds=list(zip(lo, [None] * len(lo))), method="highs")
    if res.status == 0:
        lam, resid = res.x, 0.0
    else:
        shift = W @ np.array(lo)
        x, rn = nnls(W, b - shift)
        lam, resid = x + np.array(lo), float(rn)
    out = {c.name: np.zeros(2) for c in sc.contacts}
    for (name, f), lk in zip(owner, lam):
        out[name] = out[name] + lk * f
    return out, resid
