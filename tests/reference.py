"""An independent numerical reference for the generated C.

Nothing here imports the generator (codegen) or SymPy: the scene file is read
with tomllib, its expressions are evaluated with a tiny math-namespace
evaluator, and every quantity is computed numerically with numpy:

* forward kinematics of the object, the environment and each planar arm;
* each contact's world position, force normal n (on the object), tangent
  t = n rotated by +90 degrees, friction-cone edges n cos(a) +/- t sin(a) and
  the unit-force wrenches (f, r x f) about the centre of mass;
* the object's q_o' and q_o'' by finite differences of a pose function q(s)
  (in the tests: the compiled C's path, which the tests check separately
  against every contact constraint), and each sliding contact's slip by
  finite differences of the two bodies' material points at the contact;
* the admissible s'' at (s, s_dot) from linear programs (scipy's HiGHS) over
  (s'', lambda_k >= 0) with the Newton-Euler equations of the object:

      m (q_o' s'' + q_o'' s_dot^2)[x, y] = sum_k lambda_k f_k + m g
      I (q_o' s'' + q_o'' s_dot^2)[theta] = sum_k lambda_k (r_k x f_k)
      -Theta <= s'' <= Theta

  minimising and maximising s''. The two sliding-direction modes are those of
  docs/c-interface.md ('paper' and 'consistent').

Margins (docs/c-interface.md, "Margins"), read from the values' margin_delta,
margin_delta_<contact> and margin_fmin_<contact> (0 when absent): the friction
angle of contact c is alpha_c - margin_delta - margin_delta_c, and a contact that uses
both edges (a fixed contact, or any contact while it sticks) gets one more force, its
normal n with a multiplier lambda_n >= margin_fmin_<contact> (so the force
there is lambda_n n + lambda_+ e_+ + lambda_- e_-, i.e. f_min n plus the cone);
a sliding contact's one edge e gets the lower bound lambda_e >= f_min / (n . e)
instead (its normal force is at least f_min).
The force cap margin_fmax (0 or +inf when absent: none) bounds every contact's
normal force: n . (sum of that contact's forces) <= margin_fmax, one inequality
per contact, the coefficients n . e of its force columns computed here.
"""

import ast
import math
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import linprog

# --------------------------------------------------------------------------
# expressions

_NAMESPACE = {
    name: getattr(math, name) for name in ("sin", "cos", "tan", "asin", "acos", "atan", "atan2", "sqrt", "exp", "log")
}
_NAMESPACE["pi"] = math.pi


_BINARY = {
    ast.Add: lambda a, b: a + b,
    ast.Sub: lambda a, b: a - b,
    ast.Mult: lambda a, b: a * b,
    ast.Div: lambda a, b: a / b,
    ast.Pow: lambda a, b: a**b,
}
_UNARY = {ast.UAdd: lambda a: +a, ast.USub: lambda a: -a}


def evaluate(expr, values):
    """A number, or an expression string of the parameters (Python's arithmetic syntax).

    Scene text is data: it is parsed into a syntax tree (ast.parse compiles nothing) and the tree
    is walked over a whitelist of nodes (numbers, names, + - * / **, unary signs, calls of the math
    functions), independently of the generator's own parser. Anything else is a ValueError."""
    if isinstance(expr, bool):
        raise TypeError(f"a boolean is not an expression: {expr!r}")
    if isinstance(expr, (int, float)):
        return float(expr)
    if not isinstance(expr, str) or len(expr) > 1000:
        raise TypeError(f"not an expression: {expr!r}")
    ns = dict(_NAMESPACE)
    ns.update(values)

    def walk(node, depth=0):  # every value + 0.0: the reals have no signed zero (SymPy neither)
        return _walk(node, depth) + 0.0

    def _walk(node, depth):
        if depth > 64:
            raise ValueError("expression nested too deeply")
        if isinstance(node, ast.Expression):
            return walk(node.body, depth + 1)
        if isinstance(node, ast.Constant) and type(node.value) in (int, float):
            return float(node.value)
        if isinstance(node, ast.Name) and node.id in ns and not callable(ns[node.id]):
            return float(ns[node.id])
        if isinstance(node, ast.BinOp) and type(node.op) in _BINARY:
            return float(_BINARY[type(node.op)](walk(node.left, depth + 1), walk(node.right, depth + 1)))
        if isinstance(node, ast.UnaryOp) and type(node.op) in _UNARY:
            return _UNARY[type(node.op)](walk(node.operand, depth + 1))
        if (
            isinstance(node, ast.Call)
            and isinstance(node.func, ast.Name)
            and callable(ns.get(node.func.id))
            and not node.keywords
        ):
            return float(ns[node.func.id](*[walk(a, depth + 1) for a in node.args]))
        raise ValueError(f"not allowed in a scene expression: {ast.dump(node)[:60]}")

    return walk(ast.parse(expr, mode="eval"))


def default_values(data):
    """Parameter name -> default value, from the scene's [parameters] table."""
    out = {}
    for name, v in data["parameters"].items():
        out[name] = float(v["value"] if isinstance(v, dict) else v)
    out.update(waypoint_values(data))
    return out


def waypoint_values(data):
    """The runtime fields of [path.waypoints] (docs/scene-format.md): wp_s_<i> and wp_<coord>_<i> for
    i < max_waypoints (slots past the given waypoints: knots continued by +1, values repeated), wp_n."""
    pa = data.get("path", {})
    wp = pa.get("waypoints")
    if wp is None:
        return {}
    knots = [float(v) for v in wp["s"]]
    n, nmax = len(knots), int(pa.get("max_waypoints", len(knots)))
    out = {f"wp_s_{i}": knots[i] if i < n else knots[-1] + (i - n + 1) for i in range(nmax)}
    for c in ("x", "y", "theta"):
        if c in wp:
            vals = [float(v) for v in wp[c]]
            out.update({f"wp_{c}_{i}": vals[min(i, n - 1)] for i in range(nmax)})
    out["wp_n"] = float(n)
    return out


def case_values(data, case):
    """Parameters of a [[case]]: the defaults with its overrides (evaluated with the defaults)."""
    base = default_values(data)
    out = dict(base)
    for k, v in case.get("parameters", {}).items():
        out[k] = evaluate(v, base)
    return out


def margin_fields(data):
    """The margin fields the generator adds to a scene's params (margin_fmax aside): margin_delta,
    margin_delta_<contact> for every contact, and margin_fmin_<contact> for every contact."""
    out = ["margin_delta"] + [f"margin_delta_{c['name']}" for c in data["contact"]]
    return out + [f"margin_fmin_{c['name']}" for c in data["contact"]]


def parameter_sets(data):
    """[(label, values)]: the defaults, then each [[case]]'s parameters."""
    sets = [("defaults", default_values(data))]
    for c in data.get("case", []):
        sets.append((f"case {c['name']}", case_values(data, c)))
    return sets


# --------------------------------------------------------------------------
# geometry


def rot(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s], [s, c]])


def perp(v):
    """v rotated by +90 degrees."""
    return np.array([-v[1], v[0]])


def cross2(a, b):
    return a[0] * b[1] - a[1] * b[0]


@dataclass
class Joint:
    type: str
    offset: np.ndarray
    axis: np.ndarray  # unit vector (prismatic)
    index: int  # position in q


@dataclass
class Arm:
    name: str
    base: tuple  # x, y, angle
    joints: list
    points: dict


@dataclass
class Edge:
    body: str
    point: np.ndarray  # first point (segment) or a point on the line, body frame
    normal: np.ndarray  # outward unit normal, body frame
    end: np.ndarray | None  # second point of a segment, body frame


@dataclass
class Contact:
    name: str
    point_body: str
    point: np.ndarray  # body frame
    edge_body: str
    edge: Edge
    mode: str
    alpha: float
    at: np.ndarray | None  # fixed: the point of the edge's body it stays on

    @property
    def other(self):
        """The body that is not the object."""
        return self.edge_body if self.point_body == "object" else self.point_body


@dataclass
class ContactState:
    """One contact at one configuration (world frame)."""

    name: str
    mode: str
    position: np.ndarray
    n: np.ndarray  # direction of the normal force on the object
    t: np.ndarray  # n rotated +90 degrees
    r: np.ndarray  # from the centre of mass to the contact
    e_plus: np.ndarray  # n cos(a) + t sin(a)
    e_minus: np.ndarray  # n cos(a) - t sin(a)
    residual: np.ndarray  # sliding: signed distance to the edge's line; fixed: position - at
    segment_u: float | None  # position along a segment edge (0..1 on it), None for lines

    def wrench(self, f):
        return np.array([f[0], f[1], cross2(self.r, f)])


class Model:
    """A scene (parsed TOML) with numeric parameter values."""

    def __init__(self, data, values):
        self.data = data
        self.values = dict(values)
        ev = self.ev
        ob = data["object"]
        self.mass = ev(ob["mass"])
        if "inertia" in ob:
            self.inertia = ev(ob["inertia"])
        else:
            a, b = ev(ob["box"]["half_length"]), ev(ob["box"]["half_width"])
            self.inertia = self.mass * (a * a + b * b) / 3.0
        env = data.get("environment", {})
        self.gravity = np.array([ev(g) for g in env.get("gravity", [0, -9.81])])

        self.points = {"object": self._pts(ob.get("points", {})), "environment": self._pts(env.get("points", {}))}
        self.arms = {}
        self.joint_names = []
        index = 3
        for a in data.get("arm", []):
            base = tuple(ev(v) for v in a.get("base", [0, 0, 0]))
            joints = []
            for j in a["joints"]:
                off = np.array([ev(v) for v in j.get("offset", [0, 0])])
                axis = np.array([ev(v) for v in j.get("axis", [1, 0])])
                axis = axis / np.linalg.norm(axis)
                joints.append(Joint(j["type"], off, axis, index))
                self.joint_names.append(j["name"])
                index += 1
            self.arms[a["name"]] = Arm(a["name"], base, joints, self._pts(a.get("points", {})))
            self.points[a["name"]] = self.arms[a["name"]].points
        self.nq = index

        self.edges = {}
        for body, tbl in (("object", ob), ("environment", env)):
            for name, e in tbl.get("edges", {}).items():
                if isinstance(e, list):
                    p, q = self.points[body][e[0]], self.points[body][e[1]]
                    d = q - p
                    nrm = np.array([d[1], -d[0]]) / np.linalg.norm(d)  # right of p -> q
                    self.edges[(body, name)] = Edge(body, p, nrm, q)
                else:
                    p = np.array([ev(v) for v in e["point"]])
                    nrm = np.array([ev(v) for v in e["normal"]])
                    self.edges[(body, name)] = Edge(body, p, nrm / np.linalg.norm(nrm), None)

        self.contacts = []
        for c in data["contact"]:
            pb, pn = c["point"].split(".", 1)
            eb, en = c["edge"].split(".", 1)
            at = None
            if c["mode"] == "fixed":
                ab, an = c["at"].split(".", 1)
                assert ab == eb
                at = self.points[ab][an]
            self.contacts.append(
                Contact(c["name"], pb, self.points[pb][pn], eb, self.edges[(eb, en)], c["mode"], ev(c["friction"]), at)
            )
        self.sliding = [c for c in self.contacts if c.mode == "sliding"]
        # margins: 0 unless the values set them
        self.delta = float(values.get("margin_delta", 0.0))
        # per contact (margin_delta_<contact>): added to margin_delta at that contact only
        self.delta_c = {c["name"]: float(values.get(f"margin_delta_{c['name']}", 0.0)) for c in data["contact"]}
        self.fmin = {}
        for f in [f for f in margin_fields(data) if f.startswith("margin_fmin_")]:
            v = float(values.get(f, 0.0))
            if v > 0.0:
                self.fmin[f[len("margin_fmin_") :]] = v
        fmax = float(values.get("margin_fmax", 0.0))
        self.fmax = fmax if 0.0 < fmax < math.inf else None

        pa = data["path"]
        self.knots = ()  # a waypoint path's knots: its pieces are polynomials, its third derivative jumps
        if "waypoints" in pa:  # the knots' span: wp_s_0 .. wp_s_<wp_n - 1>
            self.knots = tuple(float(values[f"wp_s_{i}"]) for i in range(int(values["wp_n"])))
            self.s_range = (self.knots[0], self.knots[-1])
        else:
            self.s_range = (ev(pa["range"][0]), ev(pa["range"][1]))
        self.sdd_bound = ev(pa["sdd_bound"])
        # the robot's limits and links (tests/limits_reference.py), None for a scene without them
        import limits_reference

        self.limits = limits_reference.parse(data, self)

    def ev(self, e):
        return evaluate(e, self.values)

    def _pts(self, tbl):
        return {k: np.array([self.ev(v[0]), self.ev(v[1])]) for k, v in tbl.items()}

    # -- frames --------------------------------------------------------------
    def frame(self, body, q):
        """(origin, angle) of a body's frame in the world at configuration q."""
        if body == "object":
            return np.array([q[0], q[1]]), float(q[2])
        if body == "environment":
            return np.zeros(2), 0.0
        arm = self.arms[body]
        p = np.array(arm.base[:2], dtype=float)
        ang = float(arm.base[2])
        for j in arm.joints:
            R = rot(ang)
            p = p + R @ j.offset
            if j.type == "prismatic":
                p = p + q[j.index] * (R @ j.axis)
            else:
                ang += q[j.index]
        return p, ang

    def to_world(self, body, local, q):
        o, a = self.frame(body, q)
        return o + rot(a) @ local

    def to_local(self, body, world, q):
        o, a = self.frame(body, q)
        return rot(a).T @ (world - o)

    # -- contacts ------------------------------------------------------------
    def contact_state(self, c, q, widen=0.0):
        pos = self.to_world(c.point_body, c.point, q)
        eo, ea = self.frame(c.edge_body, q)
        Re = rot(ea)
        n_edge = Re @ c.edge.normal
        e_pt = eo + Re @ c.edge.point
        n = -n_edge if c.edge_body == "object" else n_edge
        t = perp(n)
        r = pos - np.array([q[0], q[1]])
        a = c.alpha - self.delta - self.delta_c[c.name] + widen  # the planner's friction angle
        ca, sa = math.cos(a), math.sin(a)
        if c.mode == "sliding":
            res = np.array([float(np.dot(pos - e_pt, n_edge))])
        else:
            res = pos - (eo + Re @ c.at)
        u = None
        if c.edge.end is not None:
            d = Re @ (c.edge.end - c.edge.point)
            u = float(np.dot(pos - e_pt, d) / np.dot(d, d))
        return ContactState(c.name, c.mode, pos, n, t, r, n * ca + t * sa, n * ca - t * sa, res, u)

    def contact_states(self, q):
        return [self.contact_state(c, q) for c in self.contacts]


# --------------------------------------------------------------------------
# finite differences along the path


def fd_weights(offsets, order):
    """Weights w with sum_i w_i f(s + o_i h) ~ h^order f^(order)(s) (Fornberg's algorithm)."""
    x = [float(v) for v in offsets]
    n = len(x)
    c = np.zeros((n, order + 1))
    c1, c4 = 1.0, x[0]
    c[0, 0] = 1.0
    for i in range(1, n):
        mn = min(i, order)
        c2, c5, c4 = 1.0, c4, x[i]
        for j in range(i):
            c3 = x[i] - x[j]
            c2 *= c3
            if j == i - 1:
                for k in range(mn, 0, -1):
                    c[i, k] = c1 * (k * c[i - 1, k - 1] - c5 * c[i - 1, k]) / c2
                c[i, 0] = -c1 * c5 * c[i - 1, 0] / c2
            for k in range(mn, 0, -1):
                c[j, k] = (c4 * c[j, k] - k * c[j, k - 1]) / c3
            c[j, 0] = c4 * c[j, 0] / c3
        c1 = c2
    return c[:, order]


FD_STEP = 2e-3


def stencil(s, s_min, s_max, h=FD_STEP):
    """Sample points and (first, second) derivative weights around s inside [s_min, s_max].

    A central 7-point stencil where it fits; otherwise a 9-point stencil that
    starts (ends) exactly at the end of the range (one-sided at the ends).
    Errors, measured on the paper's path: about 1e-13 (q') and 1e-10 (q'')
    inside, 1e-11 and 1e-8 at the ends.
    """
    h = min(h, (s_max - s_min) / 20.0)
    if s - 3 * h >= s_min and s + 3 * h <= s_max:
        pts = s + h * np.arange(-3.0, 4.0)
    elif s - 3 * h < s_min:
        pts = s_min + h * np.arange(0.0, 9.0)
    else:
        pts = s_max - h * np.arange(8.0, -1.0, -1.0)
    offs = (pts - s) / h
    return pts, fd_weights(offs, 1) / h, fd_weights(offs, 2) / (h * h)


@dataclass
class PathPoint:
    """Everything the reference needs at one s."""

    s: float
    q: np.ndarray
    dq: np.ndarray  # finite differences of q(s)
    ddq: np.ndarray
    contacts: list  # ContactState at q(s)
    slip: dict  # sliding contact name -> relative tangential velocity per unit s_dot
    model: "Model" = field(repr=False)


def piece(s, s_min, s_max, knots=()):
    """The part of [s_min, s_max] between the knots around s (a waypoint path is a cubic there: a
    stencil across a knot would see its third derivative jump), or [s_min, s_max] without knots."""
    inner = [k for k in knots if s_min < k < s_max]
    lo = max([s_min] + [k for k in inner if k <= s])
    hi = min([s_max] + [k for k in inner if k > s])
    return lo, hi


def path_point(model, qfun, s, s_min, s_max, h=FD_STEP):
    """q(s) from qfun (whatever qfun raises passes through), derivatives and slips by FD (within the
    piece of a waypoint path that holds s)."""
    pts, w1, w2 = stencil(s, *piece(s, s_min, s_max, getattr(model, "knots", ())), h)
    Q = np.array([qfun(float(x)) for x in pts])  # n_pts x nq
    q = np.asarray(qfun(float(s)), dtype=float)
    dq = w1 @ Q
    ddq = w2 @ Q
    cs = model.contact_states(q)
    slip = {}
    for c, st in zip(model.contacts, cs):
        if c.mode != "sliding":
            continue
        # material points of both bodies at the contact location, held in their frames
        p_obj = model.to_local("object", st.position, q)
        p_oth = model.to_local(c.other, st.position, q)
        W_obj = np.array([model.to_world("object", p_obj, Qi) for Qi in Q])
        W_oth = np.array([model.to_world(c.other, p_oth, Qi) for Qi in Q])
        v_rel = w1 @ W_obj - w1 @ W_oth
        slip[c.name] = float(np.dot(v_rel, st.t))
    return PathPoint(float(s), q, dq, ddq, cs, slip, model)


def fd_derivatives(qfun, s, s_min, s_max, h=FD_STEP, knots=()):
    pts, w1, w2 = stencil(s, *piece(s, s_min, s_max, knots), h)
    Q = np.array([qfun(float(x)) for x in pts])
    return w1 @ Q, w2 @ Q


# --------------------------------------------------------------------------
# the linear programs

HIGHS = {"primal_feasibility_tolerance": 1e-10, "dual_feasibility_tolerance": 1e-10}
SLIP_TOL = 1e-9  # |slip| below this: the sliding direction is ambiguous


def generators(pp, motion):
    """Unit force directions on the object (contact state, force) allowed at pp.

    motion: +1 or -1, the sign of the motion (s_dot, or s'' at rest) that
    decides each sliding contact's edge; 0 for full cones everywhere (sticking).
    """
    out = []
    for st in pp.contacts:
        if st.mode == "fixed" or motion == 0:
            out += [(st, st.e_plus), (st, st.e_minus)]
        else:
            v = pp.slip[st.name] * motion  # slip velocity sign of the object along t
            # friction opposes the slip: tangential part of the force against it
            out.append((st, st.e_minus if v > 0 else st.e_plus))
    return out


def _system(pp, sd, motion, edge_fmin=True):
    m, inertia = pp.model.mass, pp.model.inertia
    gens = generators(pp, motion)
    # margins: a least normal force f_min; where a contact uses both edges one more force,
    # its normal with lambda_n >= f_min; a sliding contact's one edge e: lambda_e >= f_min / (n . e)
    fmin = {k: v for k, v in pp.model.fmin.items() if v > 0}
    edges = {}
    for st, _ in gens:
        edges[st.name] = edges.get(st.name, 0) + 1
    # (edge_fmin False: the extra normal at every contact, the fixed contacts' form, which is not
    # the model's force at a sliding contact: only tests/test_fmin_contact.py's contrast uses it)
    extra = [
        (st, st.n, fmin[st.name])
        for st in pp.contacts
        if st.name in fmin and (edges.get(st.name) == 2 or not edge_fmin)
    ]
    lam_gens = [
        (fmin[st.name] / float(np.dot(st.n, f)), None)
        if edge_fmin and st.name in fmin and edges[st.name] == 1
        else (0, None)
        for st, f in gens
    ]
    cols = [st.wrench(f) for st, f in gens] + [st.wrench(n) for st, n, _ in extra]
    W = np.array(cols).T.reshape(3, len(cols))  # 3 x K
    a = np.array([m * pp.dq[0], m * pp.dq[1], inertia * pp.dq[2]])
    c = np.array([m * pp.ddq[0], m * pp.ddq[1], inertia * pp.ddq[2]]) * sd * sd
    g = np.array([m * pp.model.gravity[0], m * pp.model.gravity[1], 0.0])
    # a s'' - W lambda = g - c
    A_eq = np.hstack([a.reshape(3, 1), -W])
    b_eq = g - c
    lam = lam_gens + [(fm, None) for _, _, fm in extra]
    if pp.model.fmax is None:
        return A_eq, b_eq, lam, None
    # the cap: each contact's normal force n . sum_k lambda_k f_k <= f_max
    owners = [st for st, _ in gens] + [st for st, _, _ in extra]
    dirs = [f for _, f in gens] + [n for _, n, _ in extra]
    rows = [
        [0.0] + [float(np.dot(st.n, f)) if o.name == st.name else 0.0 for o, f in zip(owners, dirs)]
        for st in pp.contacts
    ]
    return A_eq, b_eq, lam, (np.array(rows), np.full(len(rows), pp.model.fmax))


class ReferenceLPError(RuntimeError):
    pass


def _lp(cvec, A_eq, b_eq, bounds, ub=None):
    A_ub, b_ub = ub if ub is not None else (None, None)
    res = linprog(cvec, A_ub=A_ub, b_ub=b_ub, A_eq=A_eq, b_eq=b_eq, bounds=bounds, method="highs-ds", options=HIGHS)
    if res.status == 2:
        return None
    if res.status != 0:
        res = linprog(
            cvec, A_ub=A_ub, b_ub=b_ub, A_eq=A_eq, b_eq=b_eq, bounds=bounds, method="highs-ipm", options=HIGHS
        )
        if res.status == 2:
            return None
        if res.status != 0:
            raise ReferenceLPError(f"linprog failed: status {res.status}: {res.message}")
    return res


def sdd_interval(pp, sd, motion, lo, hi, edge_fmin=True):
    """[min, max] of s'' in [lo, hi] for which the object's dynamics hold with the given edges, or None."""
    A_eq, b_eq, lam, ub = _system(pp, sd, motion, edge_fmin)
    K = A_eq.shape[1]
    bounds = [(lo, hi)] + lam
    c = np.zeros(K)
    c[0] = 1.0
    r1 = _lp(c, A_eq, b_eq, bounds, ub)
    if r1 is None:
        return None
    r2 = _lp(-c, A_eq, b_eq, bounds, ub)
    if r2 is None:  # numerically borderline: the first LP said feasible
        return (float(r1.x[0]), float(r1.x[0]))
    return (float(r1.x[0]), float(r2.x[0]))


def _feasible_at(pp, sd, motion, sdd):
    """(sdd, sdd) if the dynamics hold at this one s'' (a single feasibility LP), else None."""
    A_eq, b_eq, lam, ub = _system(pp, sd, motion)
    K = A_eq.shape[1]
    r = _lp(np.zeros(K), A_eq, b_eq, [(sdd, sdd)] + lam, ub)
    return None if r is None else (float(sdd), float(sdd))


def residual(pp, sd, motion, lo, hi):
    """Least violation (1-norm of the equation residual, relative) of the dynamics for s'' in [lo, hi]."""
    A_eq, b_eq, lam, ub = _system(pp, sd, motion)
    K = A_eq.shape[1]
    A = np.hstack([A_eq, np.eye(3), -np.eye(3)])
    c = np.r_[np.zeros(K), np.ones(6)]
    bounds = [(lo, hi)] + lam + [(0, None)] * 6
    A_ub, b_ub = (np.hstack([ub[0], np.zeros((len(ub[1]), 6))]), ub[1]) if ub is not None else (None, None)
    res = linprog(c, A_ub=A_ub, b_ub=b_ub, A_eq=A, b_eq=b_eq, bounds=bounds, method="highs", options=HIGHS)
    if res.status != 0:
        raise ReferenceLPError(f"residual LP failed: {res.message}")
    scale = max(1.0, float(np.abs(b_eq).max()), float(np.abs(A_eq[:, 0]).max()) * max(abs(lo), abs(hi)))
    return float(res.fun) / scale


@dataclass
class Part:
    kind: str  # "moving", "forward", "backward" or "static"
    motion: int
    lo: float  # the s'' range searched
    hi: float
    interval: tuple | None


@dataclass
class Bounds:
    s: float
    sd: float
    mode: str
    parts: list
    intervals: list  # merged, sorted
    ambiguous: list  # sliding contacts whose slip is ~0 here (direction undefined)

    @property
    def feasible(self):
        return bool(self.intervals)


def merge(intervals, gap=0.0):
    out = []
    for lo, hi in sorted(intervals):
        if out and lo <= out[-1][1] + gap:
            out[-1] = (out[-1][0], max(out[-1][1], hi))
        else:
            out.append((lo, hi))
    return out


def bounds(pp, sd, mode):
    """The admissible s'' set at (pp.s, sd) in the given mode ('paper' or 'consistent')."""
    if getattr(pp.model, "limits", None) is not None:  # with the joints' rows (tests/limits_reference.py)
        import limits_reference

        return limits_reference.bounds(pp, sd, mode)
    T = pp.model.sdd_bound
    ambiguous = [k for k, v in pp.slip.items() if abs(v) < SLIP_TOL]
    if mode == "paper":
        specs = [("moving", 1, -T, T)]
    elif mode == "consistent":
        if sd > 0:
            specs = [("moving", 1, -T, T)]
        elif sd < 0:
            specs = [("moving", -1, -T, T)]
        else:
            specs = [("forward", 1, 0.0, T), ("backward", -1, -T, 0.0), ("static", 0, 0.0, 0.0)]
    else:
        raise ValueError(mode)
    parts = [
        Part(kind, mot, lo, hi, (_feasible_at(pp, sd, mot, lo) if lo == hi else sdd_interval(pp, sd, mot, lo, hi)))
        for kind, mot, lo, hi in specs
    ]
    ivs = merge([p.interval for p in parts if p.interval is not None])
    return Bounds(pp.s, sd, mode, parts, ivs, ambiguous)


def static_feasible(pp, widen=0.0):
    """Static equilibrium at rest with full cones everywhere, every friction angle changed by widen (rad)."""
    m = pp.model
    cs = [m.contact_state(c, pp.q, widen) for c in m.contacts]
    p2 = PathPoint(pp.s, pp.q, pp.dq, pp.ddq, cs, pp.slip, m)
    return _feasible_at(p2, 0.0, 0, 0.0) is not None
