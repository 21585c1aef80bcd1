"""An independent reference for the robot's limits (issue 24): tests/reference.py's LP over the
cone edges' multipliers and s'' with the joints' rows added. Nothing here imports the generator.

From the scene file (tomllib, reference.evaluate) per joint: limits = [lo, hi], vmax, amax,
tmax (a number: [-t, t]), and its link (mass, inertia, com in the frame after the joint), and an
arm's payload (rigid in the last frame). Along the path, at a reference.PathPoint pp (q, q', q''):

* velocity: |q_i'| s_dot <= vmax_i, else the set is empty;
* acceleration: -amax_i <= q_i' s'' + q_i'' s_dot^2 <= amax_i: two rows on s'';
* torque: the arm's Lagrangian dynamics, written here from the geometry alone: the centre of mass
  Jacobians of the links column by column (a revolute joint i moves a point P by perp(P - o_i),
  a prismatic one by its world axis), M = sum m Jv^T Jv + I Jw^T Jw, gravity -sum m Jv^T g, and
  the Coriolis vector c = (dM/ds) q' - 1/2 grad_q (q'^T M q') by central differences of M in q.
  tau = M q' s'' + (M q'' + c) s_dot^2 + g_r + sum_k lambda_k J_p^T f_k over the edges f_k (force
  on the object) of the contacts whose point is on the arm (the object pushes back with -f_k).

Margins are reference._system's: the edges f_k are those of the shrunk cones (alpha_c - delta -
delta_c), a least normal force is a multiplier's lower bound (on a sliding contact's edge, or on
the extra normal n of a contact that uses both edges, whose torque column is J_p^T n), and the
force cap its rows; the torque rows are added over all of these columns.
"""

import math

import numpy as np

import reference as R

DM_STEP = 1e-6  # central differences of M(q)


def _pair(v, values, symmetric):
    if isinstance(v, list):
        return (R.evaluate(v[0], values), R.evaluate(v[1], values))
    t = R.evaluate(v, values)
    return (-t, t) if symmetric else (t, t)


def parse(data, model):
    """Per joint of q (index 3..): a dict of its limits and link; None when the scene has none."""
    keys = ("limits", "vmax", "amax", "tmax", "mass", "inertia", "com")
    arms = data.get("arm", [])
    if not any(k in j for a in arms for j in a["joints"] for k in keys) and not any("payload" in a for a in arms):
        return None
    out, ev = [], model.ev
    for a in arms:
        for k, j in enumerate(a["joints"]):
            d = {"arm": a["name"], "k": k}
            d["pos"] = _pair(j["limits"], model.values, False) if "limits" in j else (-math.inf, math.inf)
            d["vmax"] = ev(j["vmax"]) if "vmax" in j else math.inf
            d["amax"] = ev(j["amax"]) if "amax" in j else math.inf
            d["tau"] = _pair(j["tmax"], model.values, True) if "tmax" in j else None
            d["link"] = _link(j, ev) if any(x in j for x in ("mass", "inertia", "com")) else None
            out.append(d)
    return {"joints": out, "payload": {a["name"]: _link(a["payload"], ev) for a in arms if "payload" in a}}


def _link(t, ev):
    com = np.array([ev(c) for c in t.get("com", [0, 0])])
    return (ev(t.get("mass", 0)), ev(t.get("inertia", 0)), com)


def _chain(model, arm, q):
    """Per joint of the arm: (its q index, type, origin at the joint, world axis, frame after the joint)."""
    p = np.array(arm.base[:2], dtype=float)
    ang = float(arm.base[2])
    out = []
    for j in arm.joints:
        p = p + rot_(ang) @ j.offset
        axis = rot_(ang) @ j.axis
        if j.type == "prismatic":
            p = p + q[j.index] * axis
        else:
            ang += q[j.index]
        out.append((j.index, j.type, p.copy(), axis, (p.copy(), ang)))
    return out


def rot_(a):
    return R.rot(a)


def _jac(chain, upto, P, nq):
    """Jacobian (2 x nq) of a point P moved with joint `upto`'s frame, and of the frame's angle (nq)."""
    Jv, Jw = np.zeros((2, nq)), np.zeros(nq)
    for idx, typ, o, axis, _ in chain[: upto + 1]:
        if typ == "prismatic":
            Jv[:, idx] = axis
        else:
            Jv[:, idx] = R.perp(P - o)
            Jw[idx] = 1.0
    return Jv, Jw


def mass_gravity(model, lim, q):
    """M (nq x nq, the arm block is what matters) and g_r (nq) at q."""
    nq = model.nq
    M, g = np.zeros((nq, nq)), np.zeros(nq)
    for arm in model.arms.values():
        chain = _chain(model, arm, q)
        bodies = []
        for k, (idx, *_rest) in enumerate(chain):
            link = next(d["link"] for d in lim["joints"] if d["arm"] == arm.name and d["k"] == k)
            if link is not None:
                bodies.append((k, link))
        if arm.name in lim["payload"]:
            bodies.append((len(chain) - 1, lim["payload"][arm.name]))
        for k, (m, inertia, com) in bodies:
            o, ang = chain[k][4]
            P = o + rot_(ang) @ com
            Jv, Jw = _jac(chain, k, P, nq)
            M += m * Jv.T @ Jv + inertia * np.outer(Jw, Jw)
            g -= m * Jv.T @ model.gravity
    return M, g


def torque_terms(pp, lim):
    """(a, b, c) per joint of q (nq; the object's 3 first are 0): tau = a s'' + b s_dot^2 + c."""
    model, q, dq, ddq = pp.model, pp.q, pp.dq, pp.ddq
    M, g = mass_gravity(model, lim, q)
    nq = model.nq
    dM = []
    for k in range(nq):
        e = np.zeros(nq)
        e[k] = DM_STEP
        dM.append((mass_gravity(model, lim, q + e)[0] - mass_gravity(model, lim, q - e)[0]) / (2 * DM_STEP))
    Mdot = sum(dM[k] * dq[k] for k in range(nq))
    cor = Mdot @ dq - 0.5 * np.array([dq @ dM[i] @ dq for i in range(nq)])
    return M @ dq, M @ ddq + cor, g


def contact_columns(pp, gens):
    """Per generator (reference.generators' order): J_p^T f (nq) for a contact on an arm, else 0."""
    model = pp.model
    cols = []
    for st, f in gens:
        c = next(c for c in model.contacts if c.name == st.name)
        col = np.zeros(model.nq)
        if c.point_body in model.arms:
            chain = _chain(model, model.arms[c.point_body], pp.q)
            Jv, _ = _jac(chain, len(chain) - 1, st.position, model.nq)
            col = Jv.T @ f
        cols.append(col)
    return cols


def _fmin_normals(pp, motion):
    """The forces reference._system adds after the edges for the least normal forces: at a contact
    with margin_fmin_<contact> > 0 that uses both edges (fixed, or all at rest), its normal n with
    a multiplier >= f_min (a sliding contact's one edge has its lower bound on the edge's own
    multiplier instead). Their torques are J_p^T n like the edges' (contact_columns)."""
    fmin = {k for k, v in pp.model.fmin.items() if v > 0}
    both = [st for st in pp.contacts if st.mode == "fixed" or motion == 0]
    return [(st, st.n) for st in both if st.name in fmin]


def _rows(pp, sd, motion):
    """reference._system with the joints' rows: (A_eq, b_eq, bounds, (A_ub, b_ub)) or None (too fast)."""
    lim = pp.model.limits
    A_eq, b_eq, lam, ub = R._system(pp, sd, motion)
    K = A_eq.shape[1]
    gens = R.generators(pp, motion) + _fmin_normals(pp, motion)
    assert len(gens) == K - 1, (len(gens), K)  # reference._system's force columns, in its order
    rows, rhs = ([], []) if ub is None else (list(ub[0]), list(ub[1]))
    a, b, c = torque_terms(pp, lim) if any(d["tau"] for d in lim["joints"]) else (None, None, None)
    cols = contact_columns(pp, gens) if a is not None else None
    for i, d in enumerate(lim["joints"]):
        qi = 3 + i
        if abs(pp.dq[qi]) * abs(sd) > d["vmax"]:
            return None
        if math.isfinite(d["amax"]):
            r = np.zeros(K)
            r[0] = pp.dq[qi]
            rows += [r, -r]
            rhs += [d["amax"] - pp.ddq[qi] * sd * sd, d["amax"] + pp.ddq[qi] * sd * sd]
        if d["tau"] is not None:
            r = np.zeros(K)
            r[0] = a[qi]
            r[1 : 1 + len(gens)] = [col[qi] for col in cols]
            base = b[qi] * sd * sd + c[qi]
            rows += [r, -r]
            rhs += [d["tau"][1] - base, base - d["tau"][0]]
    ub = (np.array(rows), np.array(rhs)) if rows else None
    return A_eq, b_eq, lam, ub


def position_ok(pp):
    return all(d["pos"][0] <= pp.q[3 + i] <= d["pos"][1] for i, d in enumerate(pp.model.limits["joints"]))


def sdd_interval(pp, sd, motion, lo, hi):
    sysm = _rows(pp, sd, motion)
    if sysm is None:
        return None
    A_eq, b_eq, lam, ub = sysm
    K = A_eq.shape[1]
    cvec = np.zeros(K)
    cvec[0] = 1.0
    r1 = R._lp(cvec, A_eq, b_eq, [(lo, hi)] + lam, ub)
    if r1 is None:
        return None
    r2 = R._lp(-cvec, A_eq, b_eq, [(lo, hi)] + lam, ub)
    return (float(r1.x[0]), float(r1.x[0] if r2 is None else r2.x[0]))


def bounds(pp, sd, mode):
    """reference.bounds with the joints' rows (its modes, its parts, merged)."""
    T = pp.model.sdd_bound
    if mode == "paper" or sd != 0:
        motion = 1 if mode == "paper" or sd > 0 else -1
        specs = [("moving", motion, -T, T)]
    else:
        specs = [("forward", 1, 0.0, T), ("backward", -1, -T, 0.0), ("static", 0, 0.0, 0.0)]
    parts = [R.Part(kind, mot, lo, hi, sdd_interval(pp, sd, mot, lo, hi)) for kind, mot, lo, hi in specs]
    ivs = R.merge([p.interval for p in parts if p.interval is not None])
    amb = [k for k, v in pp.slip.items() if abs(v) < R.SLIP_TOL]
    return R.Bounds(pp.s, sd, mode, parts, ivs, amb)
