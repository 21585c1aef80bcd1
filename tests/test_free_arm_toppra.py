"""A free arm (no contacts: codegen/scene/free_arm.py, docs/scene-format.md "A free arm") against toppra
(toppra==0.6.10, the test extras) and an independent inverse dynamics (issue 24, item 4a).

Three arms in a vertical plane (2R, 3R, PRR: link masses, inertias and a payload), each along two
joint paths q_i(s) = c_i0 + c_i1 s + c_i2 s^2 + c_i3 s^3 on s in [0, 1] (the coefficients are the
scene's parameters, so that one build serves both paths), with per joint amax, tmax and vmax.

The reference, written here from the geometry alone (nothing from codegen/): the joint torques by
the Newton-Euler equations of each body with its acceleration from the forward recursion of the
chain (exact, no differences), projected on the joints by the bodies' Jacobian columns (Kane);
codegen/derive/dynamics.py derives M, C and g from the Lagrangian symbolically, a different route.

* bounds: at 300 random (s, s_dot) per arm and path (30 at rest), the generator's s'' interval
  (paper and consistent mode) is the intersection of |s''| <= Theta, -amax <= q' s'' + q'' s_dot^2
  <= amax and tau_lo <= a s'' + b s_dot^2 + c <= tau_hi (a, b, c from the reference's torques),
  empty above a velocity limit |q_i'| s_dot > vmax_i; amax, tmax and vmax each decide some points;
* durations: rest to rest over [0, 1], cc_plan (paper and consistent mode, dt 1e-3) against
  toppra's TOPPRA with its JointVelocityConstraint, JointAccelerationConstraint and
  JointTorqueConstraint (inv_dyn: the reference), extrapolated from 2000 and 4000 grid segments
  (Richardson, as tests/test_limits_toppra.py: toppra's collocation converges to first order):
  1e-3 relative. The torque limits bind (toppra without them is faster by more than 1%), Theta
  does not.

The velocity limits of the random bounds points decide which points are infeasible; on
free_2r's path 0 a vmax of 1.76 on q0 (2.2 without it) makes the plan ride a velocity-limit arc,
and that duration agrees with toppra's too.
"""

import math
from pathlib import Path

import numpy as np
import pytest

toppra = pytest.importorskip("toppra")
from toppra import algorithm as algo  # noqa: E402
from toppra import constraint  # noqa: E402
from toppra.interpolator import AbstractGeometricPath  # noqa: E402


ROOT = Path(__file__).resolve().parent.parent
G = 9.81
THETA = 1000.0
# per joint: type, offset (before the joint, current frame), axis (prismatic), mass, inertia, com
# (frame after the joint), amax, tmax, vmax; an arm's payload (mass, inertia, com in the last frame)
ARMS = {
    "free_2r": {
        "joints": [
            ("revolute", (0.0, 0.0), None, 2.0, 2.0 * 0.5**2 / 12, (0.25, 0.0), 4.0, 30.0, 3.0),
            ("revolute", (0.5, 0.0), None, 1.0, 1.0 * 0.4**2 / 12, (0.2, 0.0), 6.0, 4.0, 4.0),
        ],
        "payload": (0.5, 0.002, (0.4, 0.0)),
        "paths": [
            [(-1.2, 2.0, 0.0, 0.0), (0.3, 1.5, -0.8, 0.0)],
            [(0.2, -1.0, 1.6, -0.6), (1.4, -2.0, 0.0, 0.5)],
        ],
    },
    "free_3r": {
        "joints": [
            ("revolute", (0.0, 0.0), None, 2.0, 2.0 * 0.4**2 / 12, (0.2, 0.0), 5.0, 25.0, 3.0),
            ("revolute", (0.4, 0.0), None, 1.5, 1.5 * 0.35**2 / 12, (0.175, 0.0), 6.0, 9.0, 4.0),
            ("revolute", (0.35, 0.0), None, 0.8, 0.8 * 0.25**2 / 12, (0.125, 0.0), 8.0, 2.0, 5.0),
        ],
        "payload": (0.3, 0.001, (0.25, 0.0)),
        "paths": [
            [(-0.9, 1.4, 0.0, 0.0), (0.5, -1.0, 0.6, 0.0), (0.0, 1.2, -0.4, 0.0)],
            [(0.3, 0.8, -1.2, 0.4), (-0.4, 1.6, 0.0, -0.5), (1.0, -0.5, -0.5, 0.3)],
        ],
    },
    "free_prr": {
        "joints": [
            ("prismatic", (0.0, 0.0), (1.0, 0.0), 3.0, 0.0, (0.0, 0.0), 2.0, 12.0, 1.5),
            ("revolute", (0.0, 0.1), None, 1.2, 1.2 * 0.45**2 / 12, (0.225, 0.0), 5.0, 10.0, 3.0),
            ("revolute", (0.45, 0.0), None, 0.6, 0.6 * 0.3**2 / 12, (0.15, 0.0), 7.0, 2.5, 4.0),
        ],
        "payload": (0.4, 0.001, (0.3, 0.0)),
        "paths": [
            [(-0.4, 0.8, 0.0, 0.0), (0.2, 1.1, -0.3, 0.0), (-0.6, 0.4, 0.9, 0.0)],
            [(0.3, -0.6, 0.3, 0.0), (1.2, -0.9, -0.4, 0.3), (0.4, 0.8, -1.5, 0.6)],
        ],
    },
}


# -- the scene file ----------------------------------------------------------------------


def _num(x):
    return repr(float(x))


def scene_text(name):
    arm = ARMS[name]
    n = len(arm["joints"])
    params = [f"c{i}{k} = 0.0" for i in range(n) for k in range(4)] + [f"Theta = {THETA!r}"]
    params += [f"{w}{i} = {_num(j[x])}" for i, j in enumerate(arm["joints"]) for w, x in (("a", 6), ("t", 7), ("v", 8))]
    joints = []
    for i, (typ, off, axis, m, inertia, com, amax, tmax, vmax) in enumerate(arm["joints"]):
        t = f'{{ name = "q{i}", type = "{typ}", offset = [{_num(off[0])}, {_num(off[1])}]'
        t += f", axis = [{_num(axis[0])}, {_num(axis[1])}]" if axis else ""
        t += f", mass = {_num(m)}, inertia = {_num(inertia)}, com = [{_num(com[0])}, {_num(com[1])}]"
        t += f', amax = "a{i}", tmax = "t{i}", vmax = "v{i}" }}'
        joints.append(t)
    pm, pi_, pc = arm["payload"]
    given = ", ".join(f'q{i} = "c{i}0 + c{i}1*s + c{i}2*s**2 + c{i}3*s**3"' for i in range(n))
    return "\n".join(
        [
            f'[scene]\nname = "{name}"\n\n[parameters]',
            *params,
            "\n[environment]\ngravity = [0, -9.81]\n",
            '[[arm]]\nname = "arm"\njoints = [',
            *[f"  {j}," for j in joints],
            "]",
            f"payload = {{ mass = {_num(pm)}, inertia = {_num(pi_)}, com = [{_num(pc[0])}, {_num(pc[1])}] }}",
            f'\n[path]\nrange = [0, 1]\nsdd_bound = "Theta"\ngiven = {{ {given} }}\n',
        ]
    )


def limits(name, vmax=None):
    """Per joint (amax, tmax, vmax), vmax overridden by {joint index: value}."""
    return [(j[6], j[7], (vmax or {}).get(i, j[8])) for i, j in enumerate(ARMS[name]["joints"])]


def path_params(sc, name, k, vmax=None):
    coef = ARMS[name]["paths"][k]
    over = {f"c{i}{j}": c for i, row in enumerate(coef) for j, c in enumerate(row)}
    over.update({f"v{i}": v for i, (_, _, v) in enumerate(limits(name, vmax))})
    return sc.params(**over)


# -- the reference: the path, the chain's kinematics and Newton-Euler ----------------------------


def joint_path(name, k, s, order):
    """q, q' or q'' of path k at s (the polynomials' own derivatives)."""
    out = []
    for c in ARMS[name]["paths"][k]:
        p = np.polynomial.Polynomial(c)
        out.append(p.deriv(order)(s) if order else p(s))
    return np.array(out, dtype=float)


def _perp(v):
    return np.array([-v[1], v[0]])


def _rot(a):
    return np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])


def _carry(frame, d):
    """A point at world offset d from the frame's origin: its position, velocity, acceleration."""
    o, v, a, _phi, w, al = frame
    return o + d, v + w * _perp(d), a + al * _perp(d) - w * w * d


def _bodies(name, q, qd, qdd):
    """Per body (mass, inertia, com acceleration, angular acceleration, index of its joint), and per
    joint its (type, world point on the axis, world axis): the forward recursion of the chain."""
    arm = ARMS[name] if isinstance(name, str) else name
    frame = (np.zeros(2), np.zeros(2), np.zeros(2), 0.0, 0.0, 0.0)
    bodies, joints = [], []
    for i, (typ, off, axis, m, inertia, com, *_lim) in enumerate(arm["joints"]):
        o, v, a = _carry(frame, _rot(frame[3]) @ np.array(off))
        phi, w, al = frame[3], frame[4], frame[5]
        if typ == "prismatic":
            u = _rot(phi) @ (np.array(axis) / np.hypot(*axis))
            joints.append((typ, o.copy(), u))
            o = o + q[i] * u
            v = v + qd[i] * u + q[i] * w * _perp(u)
            a = a + qdd[i] * u + 2 * qd[i] * w * _perp(u) + q[i] * (al * _perp(u) - w * w * u)
        else:
            joints.append((typ, o.copy(), None))
            phi, w, al = phi + q[i], w + qd[i], al + qdd[i]
        frame = (o, v, a, phi, w, al)
        p, _, acc = _carry(frame, _rot(phi) @ np.array(com))
        bodies.append((m, inertia, p, acc, al, i))
    pm, pi_, pc = arm["payload"]
    p, _, acc = _carry(frame, _rot(frame[3]) @ np.array(pc))
    bodies.append((pm, pi_, p, acc, frame[5], len(arm["joints"]) - 1))
    return bodies, joints


def inverse_dynamics(name, q, qd, qdd):
    """tau_j = sum over the bodies j moves of J_v,j . m (a - g) + J_w,j I alpha (Kane / Newton-Euler)."""
    bodies, joints = _bodies(name, np.asarray(q), np.asarray(qd), np.asarray(qdd))
    gvec = np.array([0.0, -G])
    tau = np.zeros(len(joints))
    for j, (typ, oj, u) in enumerate(joints):
        for m, inertia, p, acc, al, i in bodies:
            if i < j:
                continue
            jv = u if typ == "prismatic" else _perp(p - oj)
            tau[j] += jv @ (m * (acc - gvec)) + (0.0 if typ == "prismatic" else inertia * al)
    return tau


def reference_interval(name, k, s, sd, vmax=None):
    """(lo, hi, what bounds lo, what bounds hi) of s'' at (s, s_dot) from the limits ("Theta",
    "amax" or "tmax"), or None (empty)."""
    q, dq, ddq = (joint_path(name, k, s, o) for o in range(3))
    c = inverse_dynamics(name, q, 0 * q, 0 * q)
    a = inverse_dynamics(name, q, 0 * q, dq) - c
    b = inverse_dynamics(name, q, dq, ddq) - c
    lo, hi = (-THETA, "Theta"), (THETA, "Theta")
    for i, (amax, tmax, vm) in enumerate(limits(name, vmax)):
        if abs(dq[i]) * sd > vm:
            return None
        for coef, rest, bound, what in (
            (dq[i], ddq[i] * sd * sd, amax, "amax"),
            (a[i], b[i] * sd * sd + c[i], tmax, "tmax"),
        ):
            if coef == 0:
                if abs(rest) > bound:
                    return None
                continue
            x0, x1 = sorted(((-bound - rest) / coef, (bound - rest) / coef))
            lo, hi = max(lo, (x0, what)), min(hi, (x1, what))
    return (lo[0], hi[0], lo[1], hi[1]) if lo[0] <= hi[0] else None


# -- toppra ------------------------------------------------------------------------------


class PolyPath(AbstractGeometricPath):
    def __init__(self, name, k):
        self.name, self.k = name, k

    def __call__(self, ss, order=0):
        scalar = np.isscalar(ss)
        ss = np.atleast_1d(np.asarray(ss, dtype=float))
        out = np.stack([joint_path(self.name, self.k, ss, order)[i] for i in range(self.dof)], axis=1)
        return out[0] if scalar else out

    @property
    def dof(self):
        return len(ARMS[self.name]["joints"])

    @property
    def path_interval(self):
        return np.array([0.0, 1.0])


def toppra_duration(name, k, n, vmax=None, torque=True):
    """(duration, grid, s_dot at the grid) of toppra's time-optimal rest-to-rest profile."""
    lim = np.array(limits(name, vmax))
    a, t, v = (np.stack([-lim[:, x], lim[:, x]], axis=1) for x in range(3))
    cons = [constraint.JointAccelerationConstraint(a), constraint.JointVelocityConstraint(v)]
    if torque:
        inv = lambda q, qd, qdd: inverse_dynamics(name, q, qd, qdd)  # noqa: E731
        cons.append(constraint.JointTorqueConstraint(inv, t, np.zeros(len(lim))))
    grid = np.linspace(0.0, 1.0, n + 1)
    inst = algo.TOPPRA(cons, PolyPath(name, k), gridpoints=grid, solver_wrapper="seidel")
    _, sd, _, _ = inst.compute_parameterization(0, 0, return_data=True)
    assert sd is not None and np.all(np.isfinite(sd))
    return float(np.sum(2 * np.diff(grid) / (sd[:-1] + sd[1:]))), grid, sd


# -- the tests ---------------------------------------------------------------------------

_BUILT = {}


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    """build(name): the arm's scene, generated and compiled once per module."""
    import contactgen

    d = tmp_path_factory.mktemp("free_arm")

    def build(name):
        if name not in _BUILT:
            f = d / f"{name}.toml"
            f.write_text(scene_text(name))
            _BUILT[name] = contactgen.build(f, cache_dir=d / "cache")
        return _BUILT[name]

    return build


def test_the_reference_dynamics_is_the_textbook_2r():
    """The Newton-Euler reference against the closed-form dynamics of a planar 2R arm (Spong,
    Hutchinson, Vidyasagar, Sec. 7.4) at random states: the reference is right on its own."""
    m1, m2, l1, c1, c2, i1, i2 = 2.0, 1.3, 0.5, 0.2, 0.15, 0.04, 0.02
    arm = {
        "joints": [("revolute", (0, 0), None, m1, i1, (c1, 0)), ("revolute", (l1, 0), None, m2, i2, (c2, 0))],
        "payload": (0.0, 0.0, (0.0, 0.0)),
    }
    rng = np.random.default_rng(7)
    for q, qd, qdd in rng.uniform(-2, 2, (50, 3, 2)):
        m11 = m1 * c1**2 + m2 * (l1**2 + c2**2 + 2 * l1 * c2 * math.cos(q[1])) + i1 + i2
        m12 = m2 * (c2**2 + l1 * c2 * math.cos(q[1])) + i2
        m22 = m2 * c2**2 + i2
        h = -m2 * l1 * c2 * math.sin(q[1])
        g2 = m2 * c2 * G * math.cos(q[0] + q[1])
        g1 = (m1 * c1 + m2 * l1) * G * math.cos(q[0]) + g2
        tau = [
            m11 * qdd[0] + m12 * qdd[1] + h * qd[1] ** 2 + 2 * h * qd[0] * qd[1] + g1,
            m12 * qdd[0] + m22 * qdd[1] - h * qd[0] ** 2 + g2,
        ]
        assert np.allclose(inverse_dynamics(arm, q, qd, qdd), tau, rtol=1e-12, atol=1e-12)


def test_a_free_arm_is_lowered_onto_a_held_object(tmp_path):
    """The scene as parsed (no derivation): the arm's joints as given, the object fixed at the
    origin on the two frictionless supports, and no contact on the arm."""
    from contactgen.scene import scene

    f = tmp_path / "free_3r.toml"
    f.write_text(scene_text("free_3r"))
    sc = scene.load(f)
    assert sc.free_arm and [c.name for c in sc.contacts] == ["hold1", "hold2"]
    assert all(c.mode == "fixed" and c.friction == 0 and "arm" not in (c.point_body, c.edge_body) for c in sc.contacts)
    assert {k: str(v) for k, v in sc.given.items() if k in ("x", "y", "theta")} == {"x": "0", "y": "0", "theta": "0"}
    assert str(sc.given["q2"]) == "c20 + c21*s + c22*s**2 + c23*s**3"
    g = np.array([float(v) for v in sc.gravity])
    n = np.array([float(v) for v in sc.edges[("environment", "hold")].normal])
    assert np.allclose(n, -g / np.linalg.norm(g))  # the supports push against gravity
    assert not scene.load(ROOT / "scenes" / "paper_pr.toml").free_arm


@pytest.mark.slow  # (the build: about 10 s of CPU per arm)
@pytest.mark.parametrize("name", sorted(ARMS))
@pytest.mark.parametrize("k", [0, 1])
def test_bounds_agree_with_newton_euler(built, name, k):
    sc = built(name)
    p = path_params(sc, name, k)
    rng = np.random.default_rng(24 + k)
    s, sd = rng.uniform(0.0, 1.0, 300), rng.uniform(0.0, 3.0, 300)
    sd[:30] = 0.0  # at rest: consistent mode's union of its parts is the one interval
    active = set()
    for mode in ("paper", "consistent"):
        _check_bounds(name, k, s, sd, sc.bounds(s, sd, mode=mode, params=p, check=False), active)
    assert {"empty", "amax", "tmax"} <= active, active  # each kind of limit bounds some points


def _check_bounds(name, k, s, sd, b, active):
    for i in range(len(s)):
        ref = reference_interval(name, k, s[i], sd[i])
        if ref is None:
            assert b.status[i] == 1, (s[i], sd[i], b.status[i])  # INFEASIBLE
            active.add("empty")
            continue
        assert b.status[i] == 0 and b.n[i] == 1, (s[i], sd[i], b.status[i], b.n[i])
        tol = 1e-9 * (1.0 + abs(ref[0]) + abs(ref[1]))
        assert abs(b.lo[i, 0] - ref[0]) <= tol and abs(b.hi[i, 0] - ref[1]) <= tol, (s[i], sd[i], b.lo[i], ref)
        active.update(ref[2:])


_EXTRAPOLATED = {}


def _extrapolated(name, k, vmax=None):
    """toppra's duration extrapolated from 2000 and 4000 segments (computed once per module)."""
    key = (name, k, tuple(sorted((vmax or {}).items())))
    if key not in _EXTRAPOLATED:
        t1, t2, t4 = (toppra_duration(name, k, n, vmax)[0] for n in (1000, 2000, 4000))
        assert abs((t2 - t1) / (t4 - t2) - 2.0) < 0.3, (t1, t2, t4)  # first order: the extrapolation holds
        _EXTRAPOLATED[key] = 2 * t4 - t2
    return _EXTRAPOLATED[key]


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(ARMS))
@pytest.mark.parametrize("k", [0, 1])
def test_duration_agrees_with_toppra(built, name, k):
    sc = built(name)
    plan = sc.plan((0.0, 0.0), (1.0, 0.0), params=path_params(sc, name, k), mode="paper", dt=1e-3)
    ref = _extrapolated(name, k)
    assert abs(plan.duration - ref) <= 1e-3 * ref, (plan.duration, ref)
    both = sc.plan((0.0, 0.0), (1.0, 0.0), params=path_params(sc, name, k), mode="consistent", dt=1e-3)
    assert abs(both.duration - ref) <= 1e-3 * ref, (both.duration, ref)
    # the torque limits bind (the duration without them is shorter), and Theta does not
    assert toppra_duration(name, k, 1000, torque=False)[0] < 0.99 * ref
    assert plan.duration > 10 * 2 * math.sqrt(1.0 / THETA)


@pytest.mark.slow
def test_duration_with_a_binding_velocity_limit(built):
    """q0's vmax 1.76 below the 2.2 it reaches on free_2r's path 0 without it: an arc of the MVC."""
    name, k, vmax = "free_2r", 0, {0: 1.76}
    sc = built(name)
    ref = _extrapolated(name, k, vmax)
    assert ref > 1.01 * _extrapolated(name, k)  # the velocity limit binds (toppra)
    plan = sc.plan((0.0, 0.0), (1.0, 0.0), params=path_params(sc, name, k, vmax), mode="paper", dt=1e-3)
    assert abs(plan.duration - ref) <= 1e-3 * ref, (plan.duration, ref)
