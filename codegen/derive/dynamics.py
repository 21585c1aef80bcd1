"""The arm's rigid-body dynamics along the path (for the torque limits).

For the links a scene gives (per joint `mass`, `inertia`, `com`; an arm's `payload` rigid in its
last frame) the planar chain's mass matrix M_r(q) (Lagrange: the sum over bodies of
m J_v^T J_v + I J_w^T J_w), its gravity torques g_r(q) = -sum m J_v^T g and, for q_dot = q' s_dot,
the Coriolis term c(q, q') = (dM/ds) q' - 1/2 d(q'^T M q')/dq. Along the path

    tau = M_r q' s'' + (M_r q'' + c) s_dot^2 + g_r  + sum_k lambda_k J_p^T e_k

the last sum over the cone edges e_k (force on the object, unit) of the contacts on the arm,
lambda_k their multipliers: the force the object exerts on the arm is -sum lambda_k e_k at the
contact point p, whose Jacobian is J_p (kinematics.ContactKin.v_rel_r).
"""

from dataclasses import dataclass

import sympy as sp

from .kinematics import rot


@dataclass
class Torque:
    a: list  # per joint: coefficient of s''
    b: list  # of s_dot^2
    c: list  # constant (gravity)
    h: list  # per joint, per cone edge: coefficient of its multiplier


def _bodies(arm, qsyms):
    """(mass, inertia, world centre of mass, world angle) of each link and the payload."""
    o = sp.Matrix([arm.base[0], arm.base[1]])
    phi = arm.base[2]
    out = []
    for j in arm.joints:
        o = o + rot(phi) * sp.Matrix(j.offset)
        q = qsyms[j.name]
        if j.type == "prismatic":
            ax = sp.Matrix(j.axis)
            o = o + rot(phi) * (ax / sp.sqrt(ax.dot(ax))) * q
        else:
            phi = phi + q
        link = j.limits.link if j.limits is not None else None
        if link is not None:
            out.append((link.mass, link.inertia, o + rot(phi) * sp.Matrix(link.com), phi))
    if arm.payload is not None:
        p = arm.payload
        out.append((p.mass, p.inertia, o + rot(phi) * sp.Matrix(p.com), phi))
    return out


def mass_gravity(scene, q_r):
    """M_r(q) (nr x nr) and g_r(q) (nr) of every arm's links."""
    qsyms = {s.name: s for s in q_r}
    qv = sp.Matrix(q_r)
    nr = len(q_r)
    M, g = sp.zeros(nr, nr), sp.zeros(nr, 1)
    grav = sp.Matrix(scene.gravity)
    for arm in scene.arms:
        for m, inertia, p, phi in _bodies(arm, qsyms):
            Jv = p.jacobian(qv)
            Jw = sp.Matrix([[sp.diff(phi, v) for v in q_r]])
            M += m * Jv.T * Jv + inertia * Jw.T * Jw
            g -= m * Jv.T * grav
    return M, g


def torque(scene, kin, cone, ph):
    """The torque rows (Torque) in the configuration symbols ph.q, ph.dq, ph.ddq."""
    q_r = list(kin.q_r)
    nr, no = len(q_r), len(kin.q_o)
    dq = sp.Matrix(ph.dq[no:])
    ddq = sp.Matrix(ph.ddq[no:])
    M, g = mass_gravity(scene, q_r)
    Mdot = sp.zeros(nr, nr)
    for v, dv in zip(q_r, dq):
        Mdot += M.diff(v) * dv
    quad = (dq.T * M * dq)[0, 0]
    cor = Mdot * dq - sp.Matrix([sp.Rational(1, 2) * sp.diff(quad, v) for v in q_r])
    a = M * dq
    b = M * ddq + cor
    arm_names = {x.name for x in scene.arms}
    h = [[sp.Integer(0)] * len(cone.edges) for _ in range(nr)]
    for ci, (c, ck) in enumerate(zip(scene.contacts, kin.contacts)):
        if c.point_body not in arm_names:
            continue
        for k in (2 * ci, 2 * ci + 1):
            f = cone.edges[k][2]
            col = ck.v_rel_r.T * f
            for i in range(nr):
                h[i][k] = col[i]
    return Torque([a[i] for i in range(nr)], [b[i] for i in range(nr)], [g[i] for i in range(nr)], h)
