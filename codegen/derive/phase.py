"""Phase-plane terms (Eqn 15) and the sliding directions along the path.

With q_dot = q' s_dot and q_ddot = q' s_ddot + q'' s_dot^2, Theorem 1 (Eqn 6/11)
becomes u1 s_ddot + u2 s_dot^2 + u3 in A(s) with (physics notes, Sec. 1)

    u1 = J_c q_r'                              (= G_c^T q_o'  by Eqn 14)
    u2 = J_c q_r'' + J_c' q_r' - G_c^T' q_o'   (= G_c^T q_o'')
    u3 = -G_c^T M^-1 n_o

Derivatives along the path use the chain rule on the configuration symbols
(J_c' = sum_i dJ_c/dq_i q_i'), so q, q', q'' stay shared intermediates in C.
"""

from dataclasses import dataclass

import sympy as sp


@dataclass
class Phase:
    q: list  # configuration symbols (x, y, theta, q_r...)
    dq: list  # symbols for q'
    ddq: list  # symbols for q''
    u1: sp.Matrix
    u2: sp.Matrix
    u3: sp.Matrix
    u1_alt: sp.Matrix
    u2_alt: sp.Matrix
    slip: list  # (contact name, t^T (relative velocity) per unit s_dot), sliding contacts only
    dq_r: list
    ddq_r: list


def _along(Mx, q, dq):
    """d/ds of a matrix of configuration functions along the path."""
    out = sp.zeros(*Mx.shape)
    for qi, dqi in zip(q, dq):
        out += Mx.diff(qi) * dqi
    return out


def build(scene, kin, cone):
    q = list(kin.q_o) + list(kin.q_r)
    dq = [sp.Symbol(f"d_{v}", real=True) for v in q]
    ddq = [sp.Symbol(f"dd_{v}", real=True) for v in q]
    no = len(kin.q_o)
    dqo, dqr = sp.Matrix(dq[:no]), sp.Matrix(dq[no:])
    ddqo, ddqr = sp.Matrix(ddq[:no]), sp.Matrix(ddq[no:])
    GcT, Jc = kin.GcT, kin.Jc
    u1 = Jc * dqr
    u2 = Jc * ddqr + _along(Jc, q, dq) * dqr - _along(GcT, q, dq) * dqo
    u3 = -GcT * cone.Minv_no
    slip = []
    for ck in kin.contacts:
        if ck.mode == "sliding":
            rel = ck.v_rel_o * dqo - ck.v_rel_r * dqr
            slip.append((ck.name, ck.t.dot(rel)))
    return Phase(q, dq, ddq, u1, u2, u3, GcT * dqo, GcT * ddqo, slip, list(dqr), list(ddqr))
