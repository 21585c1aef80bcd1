"""MuJoCo's soft contacts in steady state (contact_depth) and the deflection-aware commands
(docs/simulation.md, "Deflection-aware commands")."""

import math

import numpy as np

from .geometry import _perp, _rot, _contact_normal, _point_world, _arm_tip


# ----------------------------------------------------- contact compliance (MuJoCo)
def _impedance(x, dmin, dmax, mid=0.5, power=2.0):
    """MuJoCo's solimp sigmoid at x = penetration / width (getimpedance)"""
    if x >= 1.0:
        return dmax
    if x <= 0.0:
        return dmin
    if x <= mid:
        y = x**power / mid ** (power - 1)
    else:
        y = 1.0 - (1.0 - x) ** power / (1.0 - mid) ** (power - 1)
    return dmin + y * (dmax - dmin)


def contact_depth(f, a_hat, settings, points=2, slide=None, dmax=0.95):
    """Penetration (m) of a MuJoCo soft contact pair in steady state under a normal force f (N,
    the pair's total, shared equally by its `points` contact points), from the solver's
    soft-constraint model (docs/simulation.md, "Deflection-aware commands"):

    - the normal row's reference acceleration a_ref = k imp(p) p at rest (v = 0), with
      k = 1 / (dmax^2 tc^2 dr^2) (solref; tc at least 2 timesteps), imp(p) the solimp
      sigmoid (d0 .. dmax over the width, midpoint 0.5, power 2), and the regulariser
      R = (1 - imp) / imp * a_hat (a_hat: the contact's approximate inverse inertia, the two
      bodies' body_invweight0 translation terms), D = 1 / R;
    - sticking (slide None): the force per point is D k imp p (the cone's interior, J a = 0);
    - sliding (slide = (j_t, mu): |a_t + b v_t| of the contact's tangential motion, b =
      2 / (dmax tc), and the friction coefficient): the elliptic cone's middle zone,
      D / (1 + mu_r^2) (k imp p + mu j_t), mu_r = mu / sqrt(impratio): the faster it slides,
      the shallower at the same force.

    The depth p solves that force = f / points (bisection).  0 for f <= 0."""
    if not f > 0:
        return 0.0
    st = settings
    tc = max(st.solref_timeconst, 2 * st.timestep)
    k = 1.0 / (dmax * dmax * tc * tc * st.solref_dampratio**2)
    w, d0 = st.solimp_width, st.solimp_d0
    target = f / points
    if slide is None:
        scale, extra = 1.0, 0.0
    else:
        j_t, mu = slide
        scale, extra = 1.0 / (1.0 + mu * mu / st.impratio), mu * abs(j_t)

    def g(p):  # the contact point's force at depth p, less the target
        i = _impedance(p / w, d0, dmax)
        if i <= 0.0:
            return -target
        return scale * i / ((1.0 - i) * a_hat) * (k * i * p + extra) - target

    lo, hi = 0.0, w
    while g(hi) < 0:
        hi *= 2
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        if g(mid) > 0:
            hi = mid
        else:
            lo = mid
    return 0.5 * (lo + hi)


def _sliding_motion(G, c, s, sd, sdd, settings, dmax=0.95):
    """(|a_t + b v_t|, mu) of a sliding object-environment contact at the plan's (s, s_dot, s''):
    the object's material point at the contact against the environment, along the contact's
    tangent (contact_depth's slide); None for a fixed contact or one on an arm"""
    if c.mode != "sliding" or {c.point_body, c.edge_body} != {"object", "environment"}:
        return None
    q, dq, ddq = G.q(s), G.dq(s), G.ddq(s)
    P = _point_world(G, c.point_body, c.point, q)
    r = P - q[:2]
    vel = (dq[:2] + dq[2] * _perp(r)) * sd
    acc = (dq[:2] + dq[2] * _perp(r)) * sdd + (ddq[:2] + ddq[2] * _perp(r) - dq[2] ** 2 * r) * sd * sd
    t = _perp(_contact_normal(G, c, q))
    b = 2.0 / (dmax * max(settings.solref_timeconst, 2 * settings.timestep))
    return abs(float(t @ acc) + b * float(t @ vel)), math.tan(G.friction[c.name])


def _smooth(x, dt, tau):
    """zero-phase first-order low-pass of the rows of x (samples x columns) sampled every dt:
    an exponential filter of time constant tau forward, then backward (tau <= 0: x itself)"""
    if not tau > 0 or len(x) < 2:
        return np.array(x, float, copy=True)
    a = dt / (tau + dt)
    y = np.array(x, float, copy=True)
    for rng in (range(1, len(y)), range(len(y) - 2, -1, -1)):
        for i in rng:
            j = i - 1 if rng.step == 1 else i + 1
            y[i] = y[j] + a * (y[i] - y[j])
    return y


def _normal_forces(G, s, forces):
    """each contact's normal force (N) from its force on the object (world 2-vectors) at q(s)"""
    q = G.q(s)
    return {c.name: max(float(forces[c.name] @ _contact_normal(G, c, q)), 0.0) for c in G.scene.contacts}


def deflected_pose(G, s, depth):
    """The object's pose (x, y, theta) near q(s) with every object-environment contact pressed
    in by depth[name] (m) along its normal: the angle (the path coordinate) kept at the plan's,
    the object translated by the least displacement that gives those depths (the contacts'
    distances are linear in a translation; lstsq: two contacts fix it, one leaves the least
    norm).  Only for s = the object's angle (a ValueError otherwise)."""
    q = G.q(s)
    rows, rhs = [], []
    for c in G.scene.contacts:
        if {c.point_body, c.edge_body} != {"object", "environment"}:
            continue
        n = _contact_normal(G, c, q)  # the force on the object: out of the environment
        # the object moved by u changes the contact's distance by n . u (n points from the
        # environment into the object), so a depth p wants n . u = -p
        rows.append(n)
        rhs.append(-float(depth.get(c.name, 0.0)))
    if G.s_index != 2:
        raise ValueError("deflection: supported for a path parameter that is the object's angle")
    out = q[:3].copy()
    if rows:
        out[:2] += np.linalg.lstsq(np.array(rows), np.array(rhs), rcond=None)[0]
    return out


def deflected_commands(G, s_pl, q_r, forces, a_hat, settings, points=2, sd_pl=None, sdd_pl=None):
    """The arm's joint references (samples x joints, the columns of q_r: G.q_names[3:]) that put
    each fingertip (an arm point on an object edge, fixed at the object's point `at`) on that
    material point of the object's deflected pose (deflected_pose with every object-environment
    contact's contact_depth under its planned normal force), pressed into the edge by its own
    contact's depth: the inverse kinematics (Newton, least-norm steps, from the plan's q_r).
    The sliding contacts' depths at the plan's s_dot, s'' (sd_pl, sdd_pl; None: at rest).
    forces: per sample, the planned forces on the object (rigid_contact_forces' dicts).
    a_hat: contact name -> MuJoCo's approximate inverse inertia of the contact (Model).
    Returns (q_ref, info) with info's per-sample depths and object poses."""
    sc = G.scene
    arm_names = [a["name"] for a in G.arms]
    tips = [c for c in sc.contacts if c.point_body in arm_names]
    for c in tips:
        if c.edge_body != "object" or c.mode != "fixed":
            raise ValueError(f"deflection: contact {c.name} is not a fixed arm point on an object edge")
    if len({c.point_body for c in tips}) != len(tips):
        raise ValueError("deflection: more than one contact on one arm")
    names = G.q_names[3:]
    cols = {a["name"]: [names.index(j["name"]) for j in a["joints"]] for a in G.arms}
    out = np.array(q_r, float, copy=True)
    depths = {c.name: np.zeros(len(s_pl)) for c in sc.contacts}
    poses = np.zeros((len(s_pl), 3))
    sd_pl = np.zeros(len(s_pl)) if sd_pl is None else sd_pl
    sdd_pl = np.zeros(len(s_pl)) if sdd_pl is None else sdd_pl
    for i, s in enumerate(s_pl):
        fn = _normal_forces(G, s, forces[i])
        dp = {
            c.name: contact_depth(
                fn[c.name],
                a_hat[c.name],
                settings,
                points,
                slide=_sliding_motion(G, c, s, sd_pl[i], sdd_pl[i], settings),
            )
            for c in sc.contacts
        }
        for n, v in dp.items():
            depths[n][i] = v
        qo = deflected_pose(G, s, dp)
        poses[i] = qo
        qd = G.q(s).copy()
        qd[:3] = qo
        for c in tips:
            ai = arm_names.index(c.point_body)
            e = G.edges[(c.edge_body, c.edge)]
            target = qo[:2] + _rot(qo[2]) @ (G.obj_points[c.at] - dp[c.name] * e["normal"])
            qa = out[i, cols[c.point_body]].copy()
            for _ in range(20):
                err = target - _arm_tip(G, ai, qa, c.point)
                if float(np.linalg.norm(err)) < 1e-12:
                    break
                J = np.zeros((2, len(qa)))
                for k in range(len(qa)):
                    dq = np.zeros(len(qa))
                    dq[k] = 1e-7
                    J[:, k] = (_arm_tip(G, ai, qa + dq, c.point) - _arm_tip(G, ai, qa - dq, c.point)) / 2e-7
                qa = qa + np.linalg.lstsq(J, err, rcond=None)[0]
            out[i, cols[c.point_body]] = qa
    return out, dict(depth=depths, pose=poses)
