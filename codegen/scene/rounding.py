"""Rounding-error scales for the Theorem 2 check of a user-given path.

With path coordinates given in the scene file, the runtime checks Theorem 2 (u_i in the
range of G_c^T) by comparing the robot-side u1 = J_c q_r', u2 = J_c q_r'' + J_c' q_r' -
G_c^T' q_o' (from the closed-form inverse kinematics) with the object-side G_c^T q_o',
G_c^T q_o''. Near an arm's reach limit the robot-side terms grow like m^(-1/2) and m^(-3/2)
(m: the closed form's margin, the law-of-cosines argument's distance from +-1) and cancel,
so their difference is rounding, not a violated contact. The generator gives the runtime:

- the magnitude of each robot-side row, ubar = the row evaluated with every sum's terms
  and every product's factors replaced by their absolute values (the scale of its rounding
  error: a computed sum of terms t_j is off by at most about n eps sum |t_j|);
- rho, a first-order bound on the relative error of the path's derivatives q_r', q_r''
  (u the unit roundoff, eps/2): the kernels' own arithmetic (n u for their n operations)
  plus, per closed-form argument r_i with a domain, 2 delta_i / m_i, where
  delta_i = n_i u |r_i|~ bounds r_i's rounding error (n_i operations, |r_i|~ its magnitude
  as above) and m_i is r_i (a square root's or a log's argument) or 1 - |r_i| (asin/acos):
  the derivatives of sqrt, acos, log go like m^(-1/2), m^(-3/2), and a relative error
  delta/m of m gives them at most 3/2 of it.

The runtime (cc_cone_check) then says SINGULAR where rho reaches the check's tolerance TOL
(1e-7 in double, 1e-3 in float: the residual cannot be told from rounding) and CONTACT only
where a row's residual exceeds TOL times the magnitude of the terms it sums (robot side and
object side), which its rounding error, at most about (rho + n u) times that, cannot reach.
"""

import sympy as sp


def magnitude(e):
    """|e|~: e with the terms of every sum and the factors of every product by absolute
    value (positive integer powers likewise); any other function, quotient or root as |value|."""
    e = sp.sympify(e, strict=True)  # a SymPy expression or a number, never text
    if e.is_Number:
        return sp.Abs(e)
    if e.is_Add:
        return sp.Add(*[magnitude(a) for a in e.args])
    if e.is_Mul:
        return sp.Mul(*[magnitude(a) for a in e.args])
    if e.is_Pow and e.exp.is_Integer and e.exp > 0:
        return magnitude(e.base) ** e.exp
    return sp.Abs(e)


def robot_side_magnitudes(ph):
    """The magnitudes of the robot-side rows of u1 and u2 (in q, q', q'' symbols)."""
    return [magnitude(x) for x in list(ph.u1)] + [magnitude(x) for x in list(ph.u2)]


def rho_line(reach, n_arith, lit, lvalue):
    """The C line of rho from the kinematics kernel's reach_i and rd_i = n_i |reach_i|~ (so that
    delta_i = rd_i eps); n_arith: the path and phase kernels' operation count (their own
    rounding, n eps)."""
    # with the unit roundoff eps/2 (CC_EPS is the type's epsilon): n (eps/2) + 2 n_i (eps/2) |r_i|~ / m_i
    terms = [lit(0.5 * n_arith)]
    for i, (_, kind, _) in enumerate(reach):
        m = f"(CC_R(1.0) - CC_FABS(reach_{i}))" if kind == "unit" else f"reach_{i}"
        terms.append(f"rd_{i}/{m}")
    return f"{lvalue} = CC_EPS*(" + " + ".join(terms) + ");"


def reach_scales(reach):
    """Per closed-form argument r_i: n_i |r_i|~ (n_i its operation count), its rounding error
    bound in units of eps."""
    return [max(1, int(sp.count_ops(e))) * magnitude(e) for e, _, _ in reach]
