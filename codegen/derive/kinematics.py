"""Contact kinematics (paper Sec. III, VI-A): world geometry, G_c^T and J_c (Eqn 3).

Everything is symbolic in the configuration q = (x, y, theta, q_r...). The
path module later substitutes q(s).
"""

from dataclasses import dataclass

import sympy as sp

X, Y, TH = sp.symbols("x y theta", real=True)
Q_O = (X, Y, TH)


def rot(a):
    c, s = sp.cos(a), sp.sin(a)
    return sp.Matrix([[c, -s], [s, c]])


def perp(v):
    """Rotate a 2-vector by +90 degrees."""
    return sp.Matrix([-v[1], v[0]])


@dataclass
class ContactKin:
    name: str
    mode: str
    rows: list[int]  # indices of this contact's rows in G_c^T / J_c
    p: sp.Matrix  # contact location (world)
    r: sp.Matrix  # lever arm from the object's centre of mass
    n: sp.Matrix  # unit normal of the force on the object (into the object)
    t: sp.Matrix  # unit tangent: n rotated by +90 degrees
    friction: sp.Expr
    v_rel_o: sp.Matrix  # 2x3: object-side material velocity at p = v_rel_o q_o_dot
    v_rel_r: sp.Matrix  # 2xnr: other side's material velocity at p = v_rel_r q_r_dot
    position: list[sp.Expr]  # position-level constraint residuals (zero on a feasible path)
    tau: sp.Expr | None  # location along a segment edge, in [0, 1] while the contact exists
    edge_name: str


@dataclass
class Kin:
    q_o: tuple[sp.Symbol, ...]
    q_r: tuple[sp.Symbol, ...]
    contacts: list[ContactKin]
    GcT: sp.Matrix  # m x 3
    Jc: sp.Matrix  # m x nr


def arm_frames(arm, qsyms):
    """Forward kinematics of a planar serial chain: frame origin and angle after each joint."""
    o = sp.Matrix([arm.base[0], arm.base[1]])
    phi = arm.base[2]
    for j in arm.joints:
        o = o + rot(phi) * sp.Matrix(j.offset)
        q = qsyms[j.name]
        if j.type == "prismatic":
            ax = sp.Matrix(j.axis)
            ax = ax / sp.sqrt(ax.dot(ax))
            o = o + rot(phi) * ax * q
        else:
            phi = phi + q
    return o, phi


def _placers(scene, qsyms, com):
    """world(body, local) and world_dir(body, local): a body's point and direction in the world."""
    R = rot(TH)
    ends = {a.name: arm_frames(a, qsyms) for a in scene.arms}

    def world(body, local):
        v = sp.Matrix(local)
        if body == "object":
            return com + R * v
        if body == "environment":
            return v
        o, phi = ends[body]
        return o + rot(phi) * v

    def world_dir(body, local):
        v = sp.Matrix(local)
        if body == "object":
            return R * v
        if body == "environment":
            return v
        return rot(ends[body][1]) * v

    return world, world_dir


def build(scene, object_side=False):
    """G_c^T, J_c and each contact's terms. With object_side (numeric inverse kinematics: the arm's
    joints have no expressions in s), a fixed contact's location is its edge body's point (`at`),
    equal to the arm's point on the path, so G_c^T, the cones and tau hold no arm joint."""
    qsyms = {n: sp.Symbol(n, real=True) for n in scene.joint_names}
    q_r = tuple(qsyms[n] for n in scene.joint_names)
    nr = len(q_r)
    com = sp.Matrix([X, Y])
    world, world_dir = _placers(scene, qsyms, com)
    contacts, G_rows, J_rows = [], [], []
    for c in scene.contacts:
        pt_local = scene.points_of(c.point_body)[c.point]
        p = world(c.point_body, pt_local)
        p_arm = p
        if object_side and c.mode == "fixed" and c.point_body not in ("object", "environment"):
            p = world(c.edge_body, scene.points_of(c.edge_body)[c.at])
        e = scene.edges[(c.edge_body, c.edge)]
        n_out = world_dir(c.edge_body, e.normal)
        n = -n_out if c.edge_body == "object" else n_out
        t = perp(n)
        r = p - com
        # object material point velocity at p: v + omega x r
        v_o = sp.Matrix([[1, 0, -r[1]], [0, 1, r[0]]])
        other = c.edge_body if c.point_body == "object" else c.point_body
        if other == "environment":
            v_r = sp.zeros(2, nr)
        else:
            v_r = p_arm.jacobian(sp.Matrix(q_r))  # the arm's side is always its point here
        ea = world(c.edge_body, e.a)
        if c.mode == "sliding":
            position = [sp.expand(n_out.dot(p - ea))]
            proj = [n]
        else:
            at = world(c.edge_body, scene.points_of(c.edge_body)[c.at])
            position = list(p_arm - at)
            proj = [sp.Matrix([1, 0]), sp.Matrix([0, 1])]
        tau = None
        if e.is_segment:
            eb = world(c.edge_body, e.b)
            d = eb - ea
            tau = (p - ea).dot(d) / d.dot(d)
        rows = []
        for u in proj:
            rows.append(len(G_rows))
            G_rows.append((u.T * v_o))
            J_rows.append((u.T * v_r))
        contacts.append(
            ContactKin(c.name, c.mode, rows, p, r, n, t, c.friction, v_o, v_r, position, tau, f"{c.edge_body}.{c.edge}")
        )
    GcT = sp.Matrix.vstack(*G_rows)
    Jc = sp.Matrix.vstack(*J_rows) if nr else sp.zeros(len(G_rows), 0)
    return Kin(Q_O, q_r, contacts, GcT, Jc)
