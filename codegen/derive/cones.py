"""Friction cones F (Eqn 4), grasp map G and the object-space acceleration cone.

Each contact has two edge generators, e+ and e-, of the force on the object:
n cos(alpha) +/- t sin(alpha). A fixed contact uses both (any force in its cone);
a sliding contact uses the one whose tangential part opposes the slip (chosen at
runtime from the sign of the slip velocity, see phase.py); a sliding contact at
rest with s'' = 0 is sticking and uses both.

The contact acceleration cone (Theorem 1) is A = G_c^T M^-1 G(F); its
generators are G_c^T b_k with b_k = M^-1 w_k the object accelerations of the
unit edge wrenches w_k = (f_k, r_k x f_k).
"""

from dataclasses import dataclass

import sympy as sp


@dataclass
class Cone:
    edges: list[tuple[str, int, sp.Matrix]]  # (contact name, sign, force 2-vector)
    b: list[sp.Matrix]  # object-space generators M^-1 w_k (3-vectors), same order as edges
    Minv_no: sp.Matrix  # M^-1 n_o
    M: sp.Matrix


def build(scene, kin):
    m, inertia = scene.mass, scene.inertia
    M = sp.diag(m, m, inertia)
    edges, b = [], []
    for ck in kin.contacts:
        a = ck.friction
        for sign in (1, -1):
            f = ck.n * sp.cos(a) + sign * ck.t * sp.sin(a)
            torque = ck.r[0] * f[1] - ck.r[1] * f[0]
            edges.append((ck.name, sign, f))
            b.append(sp.Matrix([f[0] / m, f[1] / m, torque / inertia]))
    gx, gy = scene.gravity
    # n_o = (m g_x, m g_y, 0): M^-1 n_o is the free-fall acceleration
    return Cone(edges, b, sp.Matrix([gx, gy, 0]), M)
