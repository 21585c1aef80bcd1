"""MuJoCo rollouts of a plan (docs/simulation.md).

A scene file becomes a headless MuJoCo model in the x-z plane (the scene's y
is MuJoCo's z; angles are counter-clockwise seen from -y, so every hinge has
axis (0, -1, 0)):

- the object: one body with slide x, slide z and a hinge, its mass and its
  inertia about the centre of mass from the scene; its collision shape is the
  box spanned by its points (every object point a contact uses must be a
  corner of that box, so the corner touches exactly);
- environment points: capsules across the plane of radius `radius`, centred
  `radius` off the point along the outward normal of the edge they touch at
  the plan's start pose, so that the start pose is exactly the touching pose;
  environment edges: planes;
- each arm: a planar chain of bodies (link mass and inertia from the
  settings, gravity compensated like a real arm's controller does), each
  joint driven by a position servo with a velocity reference,
  force = kp (q_ref - q) + kv (q_ref_dot - q_dot), clipped to the force limit
  (MuJoCo `position` actuators with kv; the control is q_ref + kv/kp q_ref_dot),
  commands held for one control period (zero-order hold).  The arm's contact
  points are capsules on its last link, offset like the environment's;
- one explicit contact pair per scene contact, friction mu = tan(friction
  angle) from the scene's parameters (never the planner's reduced angle),
  with the settings' solref/solimp; no other collisions.

Not supported (ValueError naming it): an object without a rectangular point
set, a contact between an object point that is not a corner and an edge,
edges of an arm, object points touching object edges, a path parameter that
is not an object coordinate.

The core API is data-only: `rollout(scene, plan, params, ...)` takes the
scene (codegen.scene.load's result or a file), the parameter values of the
physical scene (a dict of every parameter; the scene's defaults where
missing) and the plan as numpy arrays at a control period, and returns a
`Rollout` with s(t), every contact's gap, slip and force, the final state and
the verdict against `Criteria`.
"""

import argparse
import math
import sys
import time
from dataclasses import dataclass, field, asdict
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import sympy as sp

from . import kinematics, path as path_mod
from . import scene as scene_mod
from .errors import SceneError
from .scene import S

if TYPE_CHECKING:  # mujoco is imported where a model is built (an optional dependency)
    import mujoco


# ----------------------------------------------------------------- settings
@dataclass
class Settings:
    """Engine and servo settings.  Gains are per joint type; kv comes from
    the damping ratio zeta and the joint's own inertia at the start (the arm
    alone): kv = 2 zeta sqrt(kp I)."""
    timestep: float = 1e-3  # s
    # contact compliance: MuJoCo's solref time constant (smaller is stiffer; >= 2
    # timesteps) and solimp: impedance from 0 at first touch to 0.95 at a penetration
    # of solimp_width (a hard onset, d0 = 0.95, makes the wedged block chatter:
    # one-step impulses of ~100 N at every contact; docs/simulation.md)
    solref_timeconst: float = 0.01  # s
    solref_dampratio: float = 1.0
    solimp_width: float = 0.002  # m
    solimp_d0: float = 0.0  # impedance at first touch (0.95: the hard onset, for comparison)
    impratio: float = 10.0
    cone: str = "elliptic"
    integrator: str = "implicitfast"
    kp_prismatic: float = 2e4  # N/m
    kp_revolute: float = 1e4  # N m/rad
    zeta: float = 1.0
    force_limit: float = 500.0  # N (prismatic joints)
    torque_limit: float = 500.0  # N m (revolute joints)
    link_mass: float = 0.5  # kg per arm link
    gravity_compensation: bool = True
    radius: float = 0.002  # m: rounded environment points and arm tips
    depth: float = 0.1  # m: half-depth of the object and the capsules across the plane
    hold: float = 0.5  # s: end state held after the plan
    record_every: int = 1  # record every n-th step


def neighbourhood(base=None, timesteps=(1e-3, 5e-4), stiffness=((0.01, 0.002), (0.005, 0.001)),
                  gains=(0.5, 2.0)):
    """The engine and servo settings a plan must pass under: every timestep x
    every contact stiffness (solref time constant, solimp width) x every
    servo gain factor (both kp scaled; kv follows from zeta)."""
    base = base or Settings()
    out = []
    for dt in timesteps:
        for tc, wd in stiffness:
            for g in gains:
                d = asdict(base)
                d.update(timestep=dt, solref_timeconst=tc, solimp_width=wd,
                         kp_prismatic=base.kp_prismatic * g, kp_revolute=base.kp_revolute * g)
                out.append(Settings(**d))
    return out


def label(st, base=None):
    """A short name of a setting: dt, contact time constant, gain factor."""
    base = base or Settings()
    return f"dt={1e3 * st.timestep:g}ms tc={1e3 * st.solref_timeconst:g}ms gain={st.kp_revolute / base.kp_revolute:g}"


@dataclass
class Controller:
    """The controller the rollout uses (docs/simulation.md, "The controller").

    kind "open": the plan's commands by time, q_ref(t), q_ref_dot(t), zero-order
    hold at the control period (open loop).

    kind "phase": time-scaling feedback.  The commands are indexed by a plan time
    tau that the controller advances from the object's measured s: every control
    period, the block's lead over the plan in time, e = (s - s_plan(tau)) /
    s_dot_plan(tau) (0 where |s_dot_plan| < speed_floor, e.g. at a turnaround),
    sets the rate dtau/dt = clip(1 + e / time_constant, rate_min, rate_max); the
    servo gets q_r(tau) and q_r_dot(tau) dtau/dt.  When the block lags, the
    arm's motion waits for it instead of running on; when it runs ahead, the arm
    catches up.  The rollout then ends when tau reaches the plan's end (or at
    max_stretch times its duration), and the hold follows.
    """
    kind: str = "open"
    time_constant: float = 0.05  # s
    rate_min: float = 0.0
    rate_max: float = 2.0
    speed_floor: float = 0.05  # rad/s (or m/s)
    max_stretch: float = 3.0
    # feed-forward joint forces from the rigid model (either kind): J^T f for the force f
    # on the object at each robot contact (rigid_contact_forces at the plan's s, s_dot, s''),
    # plus the arm's own M(q) q_r_ddot; added to the servo's output (MuJoCo qfrc_applied)
    feedforward: bool = False
    # the feed-forward's forces chosen within the plan's margins: {"f_min": {contact: N},
    # "delta": {contact: rad}} (rigid_contact_forces); where no force is (the state off the
    # plan's), without them.  None: the scene's cones
    ff_margins: dict = None
    # phase: the time-scaling acts from this plan time on (before it the plan's own clock)
    phase_from: float = 0.0
    # deflection-aware commands (docs/simulation.md, "Deflection-aware commands"): the arm's
    # position references put each fingertip on the object's material point of its contact on
    # the pose the compliant contacts give the object under the planned forces (those of the
    # feed-forward's LP, within ff_margins), pressed in by its own contact's depth
    # (deflected_commands; contact_depth: MuJoCo's soft-contact statics)
    deflection: bool = False
    # the deflection's correction of the references smoothed over this time (s; a zero-phase
    # first-order filter, forward and backward in plan time): the planned forces jump (the
    # brake, the rest), the contacts' depths cannot; its rate is added to the velocity reference
    deflection_smooth: float = 0.02
    deflection_rate: bool = True  # the correction's rate added to the velocity reference


def tracking_controller(ff_margins=None, time_constant=0.05, rate_min=0.5):
    """The controller that plays fig4 across the neighbourhood (docs/simulation.md, "The
    tracking controller"): the time-scaling feedback over the whole plan, its clock never
    slower than rate_min (so it cannot stop while the object lags), the deflection-aware
    references and the feed-forward, its forces within the plan's margins ff_margins."""
    return Controller("phase", time_constant=time_constant, rate_min=rate_min, feedforward=True,
                      ff_margins=ff_margins, deflection=True)


@dataclass
class Criteria:
    goal_tol: float = 0.05  # rad (or m): |s - s_goal| at the end and throughout the hold
    rest_speed: float = 0.05  # |s_dot| at the end of the hold
    gap_tol: float = 0.005  # m: |gap| at every contact, from start to end of hold
    slip_tol: float = 0.005  # m: slip at fixed contacts


# ------------------------------------------------------------------ geometry
def _values(scene, params):
    vals = {p.name: float(p.default) for p in scene.params}
    if params:
        # the generated params' margin_* fields are the planner's margins, not physics: ignored
        params = {k: v for k, v in params.items() if not k.startswith(scene_mod.MARGIN_PREFIX)}
        unknown = set(params) - set(vals)
        if unknown:
            raise ValueError(f"unknown parameters {sorted(unknown)}")
        vals.update({k: float(v) for k, v in params.items()})
    return vals


def _num(expr, subs):
    """A scene expression (already SymPy, never text) at the parameter values."""
    if isinstance(expr, (int, float)):
        return float(expr)
    return float(sp.N(expr.subs(subs)))


def _rot(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s], [s, c]])


class Geometry:
    """The scene's numbers at one set of parameter values: object shape and
    inertia, points, edges, arm chains, the path q(s) (solved symbolically by
    codegen.path, independent of the generated C)."""

    def __init__(self, scene, params=None):
        self.scene = scene
        self.values = _values(scene, params)
        subs = {scene.symbols[k]: v for k, v in self.values.items()}
        self.subs = subs
        n = lambda e: _num(e, subs)  # noqa: E731
        self.mass = n(scene.mass)
        self.inertia = n(scene.inertia)
        self.gravity = np.array([n(scene.gravity[0]), n(scene.gravity[1])])
        self.obj_points = {k: np.array([n(v[0]), n(v[1])]) for k, v in scene.object_points.items()}
        self.env_points = {k: np.array([n(v[0]), n(v[1])]) for k, v in scene.env_points.items()}
        self.arm_points = {a.name: {k: np.array([n(v[0]), n(v[1])]) for k, v in a.points.items()}
                           for a in scene.arms}
        self.edges = {}
        for key, e in scene.edges.items():
            self.edges[key] = dict(a=np.array([n(e.a[0]), n(e.a[1])]),
                                   b=None if e.b is None else np.array([n(e.b[0]), n(e.b[1])]),
                                   normal=np.array([n(e.normal[0]), n(e.normal[1])]),
                                   segment=e.is_segment)
        for e in self.edges.values():
            e["normal"] = e["normal"] / np.linalg.norm(e["normal"])
        self.arms = []
        for a in scene.arms:
            joints = []
            for j in a.joints:
                ax = np.array([n(j.axis[0]), n(j.axis[1])])
                joints.append(dict(name=j.name, type=j.type, offset=np.array([n(j.offset[0]), n(j.offset[1])]),
                                   axis=ax / np.linalg.norm(ax)))
            self.arms.append(dict(name=a.name, base=np.array([n(a.base[0]), n(a.base[1]), n(a.base[2])]),
                                  joints=joints))
        self.friction = {c.name: n(c.friction) for c in scene.contacts}
        self.s_range = (n(scene.s_range[0]), n(scene.s_range[1]))
        # the object's box: the bounding rectangle of its points, which must all lie on it
        P = np.array(list(self.obj_points.values()))
        lo, hi = P.min(axis=0), P.max(axis=0)
        self.box_centre, self.box_half = (lo + hi) / 2, (hi - lo) / 2
        if np.any(self.box_half <= 0):
            raise ValueError("not supported: the object's points do not span a rectangle")
        self.corners = [np.array([x, y]) for x in (lo[0], hi[0]) for y in (lo[1], hi[1])]
        # the path q(s), symbolic (codegen.path) then numeric
        kin = kinematics.build(scene)
        pth = path_mod.solve(scene, kin)
        self.q_names = pth.names
        self._q = sp.lambdify(S, [e.subs(subs) for e in pth.q], "math")
        self._dq = sp.lambdify(S, [sp.diff(e, S).subs(subs) for e in pth.q], "math")
        self._ddq = sp.lambdify(S, [sp.diff(e, S, 2).subs(subs) for e in pth.q], "math")
        if scene.s_coord not in ("x", "y", "theta"):
            raise ValueError("not supported: the path parameter must be an object coordinate")
        self.s_index = ("x", "y", "theta").index(scene.s_coord)

    def q(self, s):
        return np.array(self._q(float(s)), float)

    def dq(self, s):
        return np.array(self._dq(float(s)), float)

    def ddq(self, s):
        return np.array(self._ddq(float(s)), float)

    def arm_frames(self, arm, q_r):
        """World origin and angle of each joint's frame and of the end frame."""
        o = self.arms[arm]["base"][:2].copy()
        phi = self.arms[arm]["base"][2]
        out = []
        for j, qj in zip(self.arms[arm]["joints"], q_r):
            o = o + _rot(phi) @ j["offset"]
            out.append((o.copy(), phi))
            if j["type"] == "prismatic":
                o = o + _rot(phi) @ j["axis"] * qj
            else:
                phi = phi + qj
        return out, (o, phi)


# ------------------------------------------------- rigid-model contact forces
def _perp(v):
    return np.array([-v[1], v[0]])


def _body_frame(G, body, q):
    """origin and rotation of body (object, environment or an arm's end frame) at configuration q"""
    if body == "object":
        return q[:2], _rot(q[2])
    if body == "environment":
        return np.zeros(2), np.eye(2)
    k = [a["name"] for a in G.arms].index(body)
    names = [j["name"] for j in G.arms[k]["joints"]]
    qr = dict(zip(G.q_names[3:], q[3:]))
    _, (o, phi) = G.arm_frames(k, [qr[n] for n in names])
    return o, _rot(phi)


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
            rows.append(np.r_[0.0, [(1.0 if cap == "multipliers" else float(normal[n] @ f)) if o == n else 0.0
                                    for o, f in owner]])
        A_ub, b_ub = np.array(rows), np.array(list(fm.values()))
    c = np.zeros(A.shape[1])
    c[0] = 1.0
    r1 = linprog(c, A_ub=A_ub, b_ub=b_ub, A_eq=A, b_eq=b, bounds=bounds, method="highs")
    if r1.status != 0:
        return None
    r2 = linprog(-c, A_ub=A_ub, b_ub=b_ub, A_eq=A, b_eq=b, bounds=bounds, method="highs")
    return float(r1.x[0]), float(r2.x[0]) if r2.status == 0 else float(r1.x[0])


def _contact_normal(G, c, q):
    """The unit normal of contact c's force on the object at configuration q (world)."""
    e = G.edges[(c.edge_body, c.edge)]
    _, Re = _body_frame(G, c.edge_body, q)
    n_out = Re @ e["normal"]
    return -n_out if c.edge_body == "object" else n_out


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
    q, dq, ddq = G.q(s), G.dq(s), G.ddq(s)
    motion = sd if abs(sd) > 1e-9 else sdd
    # at rest with s'' = 0 (a hold) every contact sticks: full cones
    W, owner, lo = _rigid_columns(G, s, 0 if motion == 0 else (1 if motion > 0 else -1), f_min, delta)
    acc = dq * sdd + ddq * sd * sd
    b = np.array([G.mass * acc[0], G.mass * acc[1], G.inertia * acc[2]]) - \
        np.array([G.mass * G.gravity[0], G.mass * G.gravity[1], 0.0])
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


# ----------------------------------------------------- contact compliance (MuJoCo)
def _impedance(x, dmin, dmax, mid=0.5, power=2.0):
    """MuJoCo's solimp sigmoid at x = penetration / width (getimpedance)"""
    if x >= 1.0:
        return dmax
    if x <= 0.0:
        return dmin
    if x <= mid:
        y = x ** power / mid ** (power - 1)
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
    k = 1.0 / (dmax * dmax * tc * tc * st.solref_dampratio ** 2)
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


def _point_world(G, body, point, q):
    pts = {"object": G.obj_points, "environment": G.env_points}.get(body) or G.arm_points[body]
    o, R = _body_frame(G, body, q)
    return o + R @ pts[point]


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


def _arm_tip(G, arm, q_arm, point):
    _, (o, phi) = G.arm_frames(arm, q_arm)
    return o + _rot(phi) @ G.arm_points[G.arms[arm]["name"]][point]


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
        dp = {c.name: contact_depth(fn[c.name], a_hat[c.name], settings, points,
                                    slide=_sliding_motion(G, c, s, sd_pl[i], sdd_pl[i], settings))
              for c in sc.contacts}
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


# --------------------------------------------------------------------- model
def _vec3(v2, y=0.0):
    return f"{v2[0]:.17g} {y:.17g} {v2[1]:.17g}"


def _quat(phi):
    """MuJoCo quaternion of a planar rotation by phi (counter-clockwise in x-z seen from -y)."""
    return f"{math.cos(phi / 2):.17g} 0 {-math.sin(phi / 2):.17g} 0"


@dataclass
class Model:
    xml: str
    model: "mujoco.MjModel"
    geometry: Geometry
    contacts: list[dict]  # per scene contact: dict(name, geom1, geom2, kind, ...)
    arm_joints: list[int]  # MuJoCo joint ids of the arm joints, scene order
    arm_kp: np.ndarray
    arm_kv: np.ndarray
    q0: np.ndarray  # the plan's start configuration (x, y, theta, q_r...)


def build_model(scene, params=None, s0=None, q_r0=None, settings=None):
    """A MuJoCo model of the scene with exact touching geometry at s0 (the
    path's start by default; q_r0 overrides the arm's start joints)."""
    import mujoco
    st = settings or Settings()
    if isinstance(scene, (str, Path)):
        scene = scene_mod.load(scene)
    G = Geometry(scene, params)
    s0 = G.s_range[0] if s0 is None else float(s0)
    q0 = G.q(s0)
    if q_r0 is not None:
        q0[3:] = np.asarray(q_r0, float)
    xo, yo, tho = q0[:3]
    R0 = _rot(tho)
    r = st.radius
    nr = len(scene.joint_names)
    q_r_start = dict(zip(scene.joint_names, q0[3:]))
    # arm end frames at the start
    ends = {}
    for ai, a in enumerate(G.arms):
        _, ends[a["name"]] = G.arm_frames(ai, [q_r_start[j["name"]] for j in a["joints"]])

    def to_world(body, p):
        if body == "object":
            return np.array([xo, yo]) + R0 @ p
        if body == "environment":
            return p
        o, phi = ends[body]
        return o + _rot(phi) @ p

    def dir_world(body, v):
        if body == "object":
            return R0 @ v
        if body == "environment":
            return v
        return _rot(ends[body][1]) @ v

    def to_local(body, p):
        if body == "object":
            return R0.T @ (p - np.array([xo, yo]))
        if body == "environment":
            return p
        o, phi = ends[body]
        return _rot(phi).T @ (p - o)

    env_geoms, arm_geoms, contacts = [], {a["name"]: [] for a in G.arms}, []
    for c in scene.contacts:
        e = G.edges[(c.edge_body, c.edge)]
        if c.edge_body not in ("object", "environment"):
            raise ValueError(f"not supported: contact {c.name} on an edge of arm {c.edge_body}")
        if c.point_body == c.edge_body or (c.point_body == "object" and c.edge_body != "environment"):
            raise ValueError(f"not supported: contact {c.name} between {c.point_body} and {c.edge_body}")
        n_out = dir_world(c.edge_body, e["normal"])
        mu = math.tan(G.friction[c.name])
        info = dict(name=c.name, mode=c.mode, point_body=c.point_body, point=c.point,
                    edge_body=c.edge_body, edge=c.edge, mu=mu, at=c.at)
        if c.point_body == "object":
            pl = G.obj_points[c.point]
            if not any(np.allclose(pl, k) for k in G.corners):
                raise ValueError(f"not supported: contact {c.name}: object point {c.point} is not a corner of its box")
            if e["segment"]:
                raise ValueError(f"not supported: contact {c.name}: object corner on an environment segment")
            gname = f"env_{c.edge}"
            if gname not in [g[0] for g in env_geoms]:
                env_geoms.append((gname, "plane", e["a"], e["normal"]))
            info.update(geom1="object_box", geom2=gname, rounded=0.0)
        else:
            # a rounded point: capsule across the plane, centred r off the point along
            # the edge's outward normal at the start pose
            p_local = (G.env_points if c.point_body == "environment" else G.arm_points[c.point_body])[c.point]
            pw = to_world(c.point_body, p_local)
            centre = to_local(c.point_body, pw + r * n_out)
            gname = f"{c.point_body}_{c.point}_{c.name}"
            if c.point_body == "environment":
                env_geoms.append((gname, "capsule", centre, None))
            else:
                arm_geoms[c.point_body].append((gname, centre))
            info.update(geom1=gname, geom2="object_box" if c.edge_body == "object" else f"env_{c.edge}",
                        rounded=r, centre_local=centre)
            if c.edge_body == "environment":
                gname2 = f"env_{c.edge}"
                if gname2 not in [g[0] for g in env_geoms]:
                    env_geoms.append((gname2, "plane", e["a"], e["normal"]))
        if c.mode == "fixed":
            at_w = to_world(c.edge_body, (G.obj_points if c.edge_body == "object" else G.env_points)[c.at])
            info["slip_ref"] = to_local(c.edge_body, at_w)
        contacts.append(info)

    # --- XML
    dep = st.depth
    L = []
    L.append(f'<mujoco model="{scene.name}">')
    L.append(f'  <option timestep="{st.timestep:.17g}" gravity="{G.gravity[0]:.17g} 0 {G.gravity[1]:.17g}" '
             f'integrator="{st.integrator}" cone="{st.cone}" impratio="{st.impratio:.17g}"/>')
    L.append('  <default><geom contype="0" conaffinity="0"/></default>')
    L.append('  <worldbody>')
    for gname, kind, a, nrm in env_geoms:
        if kind == "plane":
            L.append(f'    <geom name="{gname}" type="plane" size="0 0 1" pos="{_vec3(a)}" '
                     f'zaxis="{nrm[0]:.17g} 0 {nrm[1]:.17g}" rgba=".8 .8 .8 1"/>')
        else:
            L.append(f'    <geom name="{gname}" type="capsule" size="{r:.17g}" '
                     f'fromto="{a[0]:.17g} {-dep:.17g} {a[1]:.17g} {a[0]:.17g} {dep:.17g} {a[1]:.17g}"/>')
    # object: body at the origin, joints carry its pose
    L.append('    <body name="object">')
    L.append('      <joint name="obj_x" type="slide" axis="1 0 0"/>')
    L.append('      <joint name="obj_y" type="slide" axis="0 0 1"/>')
    L.append('      <joint name="obj_theta" type="hinge" axis="0 -1 0"/>')
    Ii = G.inertia
    L.append(f'      <inertial pos="0 0 0" mass="{G.mass:.17g}" diaginertia="{Ii:.17g} {Ii:.17g} {Ii:.17g}"/>')
    bh = G.box_half
    L.append(f'      <geom name="object_box" type="box" pos="{_vec3(G.box_centre)}" '
             f'size="{bh[0]:.17g} {dep:.17g} {bh[1]:.17g}" mass="0" rgba=".2 .4 .8 1"/>')
    L.append('    </body>')
    # arms
    for a in G.arms:
        base = a["base"]
        L.append(f'    <body name="{a["name"]}_base" pos="{_vec3(base[:2])}" quat="{_quat(base[2])}">')
        depth_open = 1
        js = a["joints"]
        for k, j in enumerate(js):
            nxt = js[k + 1]["offset"] if k + 1 < len(js) else None
            gc = ' gravcomp="1"' if st.gravity_compensation else ""
            L.append('  ' * depth_open + f'    <body name="{a["name"]}_{j["name"]}" pos="{_vec3(j["offset"])}"{gc}>')
            depth_open += 1
            ind = '  ' * depth_open + '  '
            if j["type"] == "prismatic":
                L.append(ind + f'<joint name="{j["name"]}" type="slide" axis="{_vec3(j["axis"])}"/>')
            else:
                L.append(ind + f'<joint name="{j["name"]}" type="hinge" axis="0 -1 0"/>')
            # the link to the next joint (or to the end frame's farthest point)
            if nxt is not None:
                end = nxt
            else:
                pts = list(G.arm_points[a["name"]].values())
                end = max(pts, key=lambda v: float(np.linalg.norm(v))) if pts else np.array([0.1, 0.0])
            ln = max(float(np.linalg.norm(end)), 0.05)
            mid = end / 2
            Irod = st.link_mass * ln * ln / 12 + 1e-4
            L.append(ind + f'<inertial pos="{_vec3(mid)}" mass="{st.link_mass:.17g}" '
                     f'diaginertia="{Irod:.17g} {Irod:.17g} {Irod:.17g}"/>')
            if np.linalg.norm(end) > 0:
                L.append(ind + f'<geom type="capsule" size="0.01" fromto="0 0 0 {_vec3(end)}" '
                         f'mass="0" rgba=".9 .5 .1 1"/>')
        ind = '  ' * depth_open + '  '
        for gname, centre in arm_geoms[a["name"]]:
            L.append(ind + f'<geom name="{gname}" type="capsule" size="{r:.17g}" mass="0" '
                     f'fromto="{centre[0]:.17g} {-dep:.17g} {centre[1]:.17g} {centre[0]:.17g} {dep:.17g} {centre[1]:.17g}"/>')
        for _ in range(depth_open):
            depth_open -= 1
            L.append('  ' * depth_open + '    </body>')
    L.append('  </worldbody>')
    L.append('  <contact>')
    tc, dr = st.solref_timeconst, st.solref_dampratio
    si = f"{st.solimp_d0:.17g} 0.95 {st.solimp_width:.17g} 0.5 2"
    for c in contacts:
        mu = c["mu"]
        L.append(f'    <pair name="{c["name"]}" geom1="{c["geom1"]}" geom2="{c["geom2"]}" condim="3" '
                 f'friction="{mu:.17g} {mu:.17g} 0.005 0.0001 0.0001" solref="{tc:.17g} {dr:.17g}" solimp="{si}"/>')
    L.append('  </contact>')
    L.append('  <actuator>')
    for a in G.arms:
        for j in a["joints"]:
            lim = st.force_limit if j["type"] == "prismatic" else st.torque_limit
            kp = st.kp_prismatic if j["type"] == "prismatic" else st.kp_revolute
            L.append(f'    <position name="servo_{j["name"]}" joint="{j["name"]}" kp="{kp:.17g}" kv="1" '
                     f'forcelimited="true" forcerange="{-lim:.17g} {lim:.17g}"/>')
    L.append('  </actuator>')
    L.append('</mujoco>')
    xml = "\n".join(L) + "\n"
    m = mujoco.MjModel.from_xml_string(xml)
    # kv from the damping ratio and each joint's inertia (the arm alone, at the start)
    jids = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, jn) for jn in scene.joint_names]
    d = mujoco.MjData(m)
    d.qpos[:3] = q0[:3]
    for k, jid in enumerate(jids):
        d.qpos[m.jnt_qposadr[jid]] = q0[3 + k]
    mujoco.mj_forward(m, d)
    M = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, M)
    kp = np.array([st.kp_prismatic if m.jnt_type[j] == mujoco.mjtJoint.mjJNT_SLIDE else st.kp_revolute
                   for j in jids])
    Ij = np.array([M[m.jnt_dofadr[j], m.jnt_dofadr[j]] for j in jids])
    kv = 2 * st.zeta * np.sqrt(kp * Ij)
    for k, jn in enumerate(scene.joint_names):
        aid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, "servo_" + jn)
        m.actuator_biasprm[aid, 2] = -kv[k]
    for c in contacts:
        c["g1"] = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, c["geom1"])
        c["g2"] = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, c["geom2"])
        c["edge_geom_body"] = c["edge_body"]
        # the contact's approximate inverse inertia in MuJoCo's regulariser R = (1 - imp) / imp
        # a_hat (mj_diagApprox: the translation terms of both bodies' body_invweight0)
        c["a_hat"] = float(m.body_invweight0[m.geom_bodyid[c["g1"]], 0] + m.body_invweight0[m.geom_bodyid[c["g2"]], 0])
    return Model(xml, m, G, contacts, jids, kp, kv, q0)


# ------------------------------------------------------------------- rollout
@dataclass
class Rollout:
    t: np.ndarray  # recorded times (s)
    s: np.ndarray  # the rollout's s(t)
    s_dot: np.ndarray
    s_plan: np.ndarray  # the plan's s at the same times (held at the goal after the end)
    q: np.ndarray  # (n, 3 + nq_r): object pose and arm joints
    q_ref: np.ndarray  # (n, nq_r) the servo's position reference
    gap: dict  # contact -> (n,) signed gap (m; > 0 separated, < 0 penetrating)
    slip: dict  # fixed contact -> (n,) tangential slip of the point along the edge (m)
    normal_force: dict  # contact -> (n,) normal force (N)
    tangent_force: dict  # contact -> (n,) |tangential force| (N)
    t_plan_end: float
    final: dict
    passed: bool
    reasons: list
    wall_time: float
    settings: dict
    criteria: dict
    contact_names: list = field(default_factory=list)

    @property
    def real_time_factor(self):
        return float(self.t[-1]) / self.wall_time if self.wall_time > 0 else math.inf

    def summary(self):
        f = self.final
        lines = [f"{'PASS' if self.passed else 'FAIL'}: s_end = {f['s']:.4f} (goal {f['s_goal']:.4f}), "
                 f"|s_dot| = {abs(f['s_dot']):.4f}, max |s - plan| = {f['max_track']:.4f}"]
        for c in self.contact_names:
            g = self.gap[c]
            line = f"  {c}: gap max {1e3 * g.max():+.2f} mm min {1e3 * g.min():+.2f} mm, " \
                   f"normal force max {self.normal_force[c].max():.2f} N"
            if c in self.slip:
                line += f", slip max {1e3 * np.abs(self.slip[c]).max():.2f} mm"
            lines.append(line)
        lines += ["  " + r for r in self.reasons]
        lines.append(f"  wall {self.wall_time:.3f} s for {self.t[-1]:.3f} s simulated "
                     f"(real-time factor {self.real_time_factor:.1f})")
        return "\n".join(lines)


def _as_scene(scene):
    if isinstance(scene, (str, Path)):
        return scene_mod.load(scene)
    return scene


def rollout(scene, plan, params=None, settings=None, criteria=None, s_goal=None, model=None,
            controller=None):
    """Play plan (attributes t, s, sd, sdd, q_r, q_r_dot, q_r_ddot: numpy arrays
    at a control period) on the MuJoCo model of scene with the physical
    parameter values params through the controller (Controller(), open loop in
    time, by default), hold the end for settings.hold, and judge it."""
    import mujoco
    st = settings or Settings()
    ctl = controller or Controller()
    if ctl.kind not in ("open", "phase"):
        raise ValueError(f"unknown controller kind {ctl.kind!r} (open, phase)")
    cr = criteria or Criteria()
    scene = _as_scene(scene)
    t_pl = np.asarray(plan.t, float)
    q_r = np.atleast_2d(np.asarray(plan.q_r, float))
    qd_r = np.atleast_2d(np.asarray(plan.q_r_dot, float))
    s_pl = np.asarray(plan.s, float)
    if model is None:
        model = build_model(scene, params, s0=s_pl[0], q_r0=q_r[0], settings=st)
    M, G = model.model, model.geometry
    d = mujoco.MjData(M)
    q0 = model.q0
    dq0 = G.dq(s_pl[0]) * float(plan.sd[0])
    obj_j = [mujoco.mj_name2id(M, mujoco.mjtObj.mjOBJ_JOINT, n) for n in ("obj_x", "obj_y", "obj_theta")]
    qadr_o = [M.jnt_qposadr[j] for j in obj_j]
    vadr_o = [M.jnt_dofadr[j] for j in obj_j]
    qadr_r = [M.jnt_qposadr[j] for j in model.arm_joints]
    vadr_r = [M.jnt_dofadr[j] for j in model.arm_joints]
    d.qpos[qadr_o] = q0[:3]
    d.qvel[vadr_o] = dq0[:3]
    d.qpos[qadr_r] = q_r[0]
    d.qvel[vadr_r] = qd_r[0]
    ratio = model.arm_kv / model.arm_kp
    period = float(t_pl[1] - t_pl[0]) if len(t_pl) > 1 else st.timestep
    T_end = float(t_pl[-1])
    n_steps = int(math.ceil((T_end + st.hold) / st.timestep - 1e-9))
    sd_pl = np.asarray(plan.sd, float)
    if ctl.kind == "phase":
        n_steps = int(math.ceil((ctl.max_stretch * T_end + st.hold) / st.timestep - 1e-9))
    s_goal = float(s_pl[-1]) if s_goal is None else float(s_goal)
    names = [c["name"] for c in model.contacts]
    rec_t, rec_q, rec_v, rec_ref = [], [], [], []
    gaps = {n: [] for n in names}
    slips = {c["name"]: [] for c in model.contacts if c["mode"] == "fixed"}
    fn = {n: [] for n in names}
    ft = {n: [] for n in names}
    pair_id = -np.ones((M.ngeom, M.ngeom), dtype=int)  # geom pair -> scene contact index
    for i, c in enumerate(model.contacts):
        pair_id[c["g1"], c["g2"]] = pair_id[c["g2"], c["g1"]] = i
    f6 = np.zeros(6)
    obj_bid = mujoco.mj_name2id(M, mujoco.mjtObj.mjOBJ_BODY, "object")

    # per contact, the bodies and body-frame vectors of its edge and point
    last_body = {}
    for c in model.contacts:
        if c["point_body"] not in ("object", "environment"):
            last_body[c["point_body"]] = int(M.geom_bodyid[c["g1"]])
    bid_of = dict(last_body, environment=-1, object=obj_bid)
    prep = []
    for c in model.contacts:
        e = G.edges[(c["edge_body"], c["edge"])]
        pts = {"object": G.obj_points, "environment": G.env_points}.get(c["point_body"]) or \
            G.arm_points[c["point_body"]]
        prep.append((c["name"], bid_of[c["edge_body"]], float(e["normal"][0]), float(e["normal"][1]),
                     float(e["a"][0]), float(e["a"][1]), float(c["rounded"]), c["g1"],
                     bid_of[c["point_body"]], float(pts[c["point"]][0]), float(pts[c["point"]][1]),
                     c["mode"] == "fixed", c.get("slip_ref")))

    def frame(bid):
        """origin and (cos, sin) of a body's planar frame"""
        if bid < 0:
            return 0.0, 0.0, 1.0, 0.0
        X = d.xmat[bid]
        return float(d.xpos[bid, 0]), float(d.xpos[bid, 2]), float(X[0]), float(X[6])

    def record():
        rec_t.append(d.time)
        rec_q.append(np.concatenate([d.qpos[qadr_o], d.qpos[qadr_r]]))
        rec_v.append(np.concatenate([d.qvel[vadr_o], d.qvel[vadr_r]]))
        for (name, eb, nx, ny, ax, ay, rad, g1, pb, px, py, fixed, sref) in prep:
            # gap from the geometry of the sim's poses (planar, exact for these shapes)
            ox, oy, co, si = frame(eb)
            wnx, wny = co * nx - si * ny, si * nx + co * ny
            eax, eay = ox + co * ax - si * ay, oy + si * ax + co * ay
            qx, qy, qc, qs = frame(pb)
            ptx, pty = qx + qc * px - qs * py, qy + qs * px + qc * py  # the planner's point
            if rad > 0:
                gx, gy = float(d.geom_xpos[g1, 0]), float(d.geom_xpos[g1, 2])
                gaps[name].append(wnx * (gx - eax) + wny * (gy - eay) - rad)
            else:
                gaps[name].append(wnx * (ptx - eax) + wny * (pty - eay))
            if fixed:
                # the planner's point (not the capsule's centre, which rolls
                # r * (relative rotation) along the face) against the edge's at-point
                dx, dy = ptx - ox, pty - oy
                lx, ly = co * dx + si * dy, -si * dx + co * dy
                slips[name].append(-ny * (lx - sref[0]) + nx * (ly - sref[1]))
        # contact forces: the sum over a pair's contacts, in the world, split
        # along the first contact's normal
        nc = d.ncon
        if nc:
            con = d.contact
            gid = con.geom[:nc]
            frames = con.frame[:nc].reshape(nc, 3, 3)
            f3 = np.zeros((nc, 3))
            for i in range(nc):
                mujoco.mj_contactForce(M, d, i, f6)
                f3[i] = f6[:3]
            fworld = np.einsum("kij,ki->kj", frames, f3)
        for ci, n in enumerate(names):
            sel = np.nonzero(pair_id[gid[:, 0], gid[:, 1]] == ci)[0] if nc else ()
            if len(sel) == 0:
                fn[n].append(0.0)
                ft[n].append(0.0)
                continue
            nrm = frames[sel[0], 0]
            F = fworld[sel].sum(axis=0)
            f_n = float(F @ nrm)
            fn[n].append(f_n)
            ft[n].append(float(np.linalg.norm(F - f_n * nrm)))
        rec_ref.append(cmd["q"].copy())
        rec_tau.append(cmd["tau"])

    def interp_rows(A, x):
        """rows of A (samples x joints) at plan time x, linear between samples"""
        u = min(max(x / period, 0.0), len(t_pl) - 1.0)
        i = min(int(u), len(t_pl) - 2) if len(t_pl) > 1 else 0
        w = u - i
        return A[i] if len(t_pl) == 1 else (1 - w) * A[i] + w * A[i + 1]

    wall0 = time.perf_counter()  # the wall time includes the feed-forward's LPs
    cmd = dict(q=q_r[0].copy(), tau=0.0)
    ff = None
    ffs = None
    if ctl.feedforward or ctl.deflection:
        sdd_pl = np.asarray(plan.sdd, float)
        fm = dict(ctl.ff_margins or {})

        def ff_forces(i):
            f, res = rigid_contact_forces(G, s_pl[i], sd_pl[i], sdd_pl[i], f_min=fm.get("f_min"),
                                          delta=fm.get("delta", 0.0))
            if res > 0 and fm:
                f, res = rigid_contact_forces(G, s_pl[i], sd_pl[i], sdd_pl[i])
            return f
        ffs = [ff_forces(i) for i in range(len(t_pl))]
    if ctl.deflection:
        # the references for the contacts' deflection under the planned forces (positions only:
        # the velocity references stay the plan's)
        q_def, _ = deflected_commands(G, s_pl, q_r, ffs, {c["name"]: c["a_hat"] for c in model.contacts}, st,
                                      sd_pl=sd_pl, sdd_pl=sdd_pl)
        corr = _smooth(q_def - q_r, period, ctl.deflection_smooth)
        q_r = q_r + corr
        if ctl.deflection_rate:
            qd_r = qd_r + np.gradient(corr, period, axis=0)
    if ctl.feedforward:
        robot_c = [c for c in model.contacts if c["point_body"] not in ("object", "environment")]
        ff = {c["name"]: np.array([f[c["name"]] for f in ffs]) for c in robot_c}
        hold_f = rigid_contact_forces(G, s_pl[-1], 0.0, 0.0)[0]
        ff_hold = {c["name"]: hold_f[c["name"]] for c in robot_c}
        qdd_r = np.atleast_2d(np.asarray(plan.q_r_ddot, float))
        jacp = np.zeros((3, M.nv))
        Mfull = np.zeros((M.nv, M.nv))
        lim = np.array([st.force_limit if M.jnt_type[j] == mujoco.mjtJoint.mjJNT_SLIDE else st.torque_limit
                        for j in model.arm_joints])
        tip = {c["name"]: (bid_of[c["point_body"]],
                           (G.arm_points[c["point_body"]])[c["point"]]) for c in robot_c}

    def feedforward(x):
        """joint forces at plan time x: J^T f at each robot contact plus M_rr q_r_ddot;
        x None: the hold at the goal (at rest, s'' = 0, sticking contacts)"""
        mujoco.mj_fullM(M, d, Mfull)
        tau_ff = Mfull[np.ix_(vadr_r, vadr_r)] @ (interp_rows(qdd_r, x) if x is not None else 0 * qdd_r[-1])
        for name, F in (ff.items() if x is not None else ff_hold.items()):
            bid, pl_local = tip[name]
            ox, oy, co, si = frame(bid)
            pw = np.array([ox + co * pl_local[0] - si * pl_local[1], 0.0, oy + si * pl_local[0] + co * pl_local[1]])
            mujoco.mj_jac(M, d, jacp, None, pw, bid)
            f = interp_rows(F, x) if x is not None else F
            tau_ff = tau_ff + jacp[0, vadr_r] * f[0] + jacp[2, vadr_r] * f[1]
        return np.clip(tau_ff, -lim, lim)
    rec_tau = []
    steps_per_ctrl = max(1, int(round(period / st.timestep)))
    dt_ctrl = steps_per_ctrl * st.timestep  # the phase controller's update interval (period, or a step if longer)
    tau, t_done, si_o = 0.0, None, G.s_index

    def hold_end(t_done):  # past the plan's end: hold its last command; returns when that began
        d.ctrl[:] = q_r[-1]
        cmd["q"], cmd["tau"] = q_r[-1], T_end
        if ff is not None:
            d.qfrc_applied[vadr_r] = feedforward(None)
        return d.time if t_done is None else t_done
    mujoco.mj_forward(M, d)
    record()
    for step in range(n_steps):
        if ctl.kind == "open":
            k = int(d.time / period + 1e-9)  # zero-order hold of the commands
            if k < len(t_pl) - 1:
                d.ctrl[:] = q_r[k] + ratio * qd_r[k]
                cmd["q"], cmd["tau"] = q_r[k], t_pl[k]
                if ff is not None:
                    d.qfrc_applied[vadr_r] = feedforward(t_pl[k])
            else:
                t_done = hold_end(t_done)
        elif step % steps_per_ctrl == 0:
            if tau < T_end:
                s_m, sd_m = float(d.qpos[qadr_o[si_o]]), float(d.qvel[vadr_o[si_o]])
                s_ref, sd_ref = float(np.interp(tau, t_pl, s_pl)), float(np.interp(tau, t_pl, sd_pl))
                lead = (s_m - s_ref) / sd_ref if abs(sd_ref) >= ctl.speed_floor and tau >= ctl.phase_from else 0.0
                rate = min(max(1.0 + lead / ctl.time_constant, ctl.rate_min), ctl.rate_max)
                tau_next = min(tau + rate * dt_ctrl, T_end)
                cmd["q"], cmd["tau"] = interp_rows(q_r, tau), tau
                d.ctrl[:] = cmd["q"] + ratio * interp_rows(qd_r, tau) * rate
                if ff is not None:
                    d.qfrc_applied[vadr_r] = feedforward(tau)
                tau = tau_next
            else:
                t_done = hold_end(t_done)
        if ctl.kind == "phase" and t_done is not None and d.time >= t_done + st.hold - 1e-9:
            break
        mujoco.mj_step(M, d)
        if (step + 1) % st.record_every == 0 or step == n_steps - 1:
            record()
    if t_done is None:
        t_done = d.time
    wall = time.perf_counter() - wall0

    t = np.array(rec_t)
    Q = np.array(rec_q)
    V = np.array(rec_v)
    si = G.s_index
    s = Q[:, si]
    sdot = V[:, si]
    # the plan at the same times: by time (open loop) or at the controller's plan time tau
    s_plan = np.interp(np.array(rec_tau) if ctl.kind == "phase" else t, t_pl, s_pl)
    T_end = float(t_done) if ctl.kind == "phase" else T_end
    gap = {n: np.array(v) for n, v in gaps.items()}
    slip = {n: np.array(v) for n, v in slips.items()}
    fnd = {n: np.array(v) for n, v in fn.items()}
    ftd = {n: np.array(v) for n, v in ft.items()}
    hold = t >= T_end - 1e-9
    reasons = []
    final = dict(s=float(s[-1]), s_dot=float(sdot[-1]), s_goal=s_goal, q=Q[-1].tolist(),
                 max_track=float(np.max(np.abs(s - s_plan))),
                 max_hold_error=float(np.max(np.abs(s[hold] - s_goal))))
    if abs(s[-1] - s_goal) > cr.goal_tol:
        reasons.append(f"end: |s - s_goal| = {abs(s[-1] - s_goal):.4f} > {cr.goal_tol}")
    if final["max_hold_error"] > cr.goal_tol:
        reasons.append(f"hold: max |s - s_goal| = {final['max_hold_error']:.4f} > {cr.goal_tol}")
    if abs(sdot[-1]) > cr.rest_speed:
        reasons.append(f"not at rest: |s_dot| = {abs(sdot[-1]):.4f} > {cr.rest_speed}")
    for n in names:
        gm = float(np.max(np.abs(gap[n])))
        if gm > cr.gap_tol:
            i = int(np.argmax(np.abs(gap[n])))
            reasons.append(f"contact {n}: |gap| = {1e3 * gm:.1f} mm > {1e3 * cr.gap_tol:.0f} mm at t = {t[i]:.3f} s")
    for n in slip:
        sm = float(np.max(np.abs(slip[n])))
        if sm > cr.slip_tol:
            i = int(np.argmax(np.abs(slip[n])))
            reasons.append(f"contact {n}: slip = {1e3 * sm:.1f} mm > {1e3 * cr.slip_tol:.0f} mm at t = {t[i]:.3f} s")
    return Rollout(t, s, sdot, s_plan, Q, np.array(rec_ref), gap, slip, fnd, ftd, T_end, final,
                   not reasons, reasons, wall, asdict(st), asdict(cr), names)


# ----------------------------------------------------------- planning a case
@dataclass
class PlanArrays:
    """A resampled plan: t, s, sd, sdd (m,) and q_r, q_r_dot, q_r_ddot (m, nq_r)."""
    t: np.ndarray
    s: np.ndarray
    sd: np.ndarray
    sdd: np.ndarray
    q_r: np.ndarray
    q_r_dot: np.ndarray
    q_r_ddot: np.ndarray

    @property
    def duration(self):
        return float(self.t[-1])


def sweep(scene, plan, params, controller=None, indices=None, base=None, record_every=2):
    """Rollouts of plan over the settings neighbourhood(base)[i], i in indices (all 8 by
    default), recording every record_every steps: yields (i, settings, Rollout, wall s)."""
    S = neighbourhood(base)
    for i in (range(len(S)) if indices is None else indices):
        st = S[i]
        st.record_every = record_every
        t0 = time.perf_counter()
        r = rollout(scene, plan, params, st, controller=controller)
        yield i, st, r, time.perf_counter() - t0


def plan_case(scene_file, case, mode="consistent", f_min=0.0, delta=0.0, sdd_margin=0.0, plan_params=None,
              dt=1e-3, period=1e-3, generated=None, f_max=0.0, brake_ramp=0.0, brake_sdd=math.inf,
              push_f0=0.0, push_ramp=0.05):
    """Plan a case of the scene file (its name or index) through the Python API
    (codegen.api.build: generated and compiled once, cached; or api.load of the
    already generated directory `generated`) with the margins: f_min (N) on the
    margin_fmin_<contact> fields (a float: every contact with a robot; a dict contact
    -> N: those contacts, the environment's too, e.g. {"A": 3, "B": 3}), delta (rad) on
    margin_delta (a float: every contact's friction angle alpha_c - delta) or on
    margin_delta_<contact> (a dict contact -> rad, e.g. {"C": 0.05}: those contacts
    alone; the global margin_delta then stays 0 unless plan_params sets it),
    f_max (N) on margin_fmax (every contact's normal force at most
    f_max; 0 or inf: no cap), sdd_margin on cc_config.sdd_margin; plan_params change the
    planner's parameters only (e.g. {"Theta": 1}).  Resampled at period with the
    robot's commands.  Returns (PlanArrays, info): info has status, duration,
    switches, the planner's params and the physical params of the case (what
    rollout takes).  A plan that fails raises api.StatusError.

    Re-timing around the plan's rest, inside the generated bounds (docs/simulation.md,
    "The push's start"): brake_ramp (s) > 0, the retreat's brake with s'' rising over that
    time (and at most brake_sdd) to the same rest (soft_brake); push_f0 (N) > 0, the force
    cap ramped from push_f0 at the rest to f_max over push_ramp (rad) (ramped_push); both:
    the brake, then the ramped cap.  info then also has retime (the re-timing's t0, t1 and
    numbers), plan_duration, knots and the samples' bounds_violation (whole plan) and
    bounds_violation_retimed (on [t0, t1])."""
    from . import api
    scene_file = Path(scene_file)
    sc = scene_mod.load(scene_file)
    names = [c.name for c in sc.cases]
    if isinstance(case, str) and not case.isdigit():
        if case not in names:
            raise ValueError(f"{scene_file.name}: no case {case!r} (cases: {', '.join(names) or 'none'})")
        index = names.index(case)
    else:
        index = int(case)
        if not 0 <= index < len(names):
            raise ValueError(f"{scene_file.name}: no case {index} ({len(names)} cases)")
    lib = api.load(generated) if generated else api.build(scene_file)
    c = lib.case(index)
    physical = lib.param_dict(c.params)
    p = lib.case(index).params
    fm_fields = [k for k in lib.param_names if k.startswith(scene_mod.MARGIN_PREFIX + "fmin_")]
    # a float: every contact with a robot (the fingertip); a dict: any contact (e.g. {"A": 3, "B": 3})
    arm_names = {a.name for a in sc.arms}
    robot = [c.name for c in sc.contacts if c.point_body in arm_names or c.edge_body in arm_names]
    fm = f_min if isinstance(f_min, dict) else {name: f_min for name in robot}
    for name, v in fm.items():
        field_name = scene_mod.MARGIN_PREFIX + "fmin_" + name
        if field_name not in fm_fields:
            raise ValueError(f"{scene_file.name}: no robot contact {name!r} with a force margin "
                             f"(fields: {', '.join(fm_fields) or 'none'})")
        setattr(p, field_name, float(v))
    if isinstance(delta, dict):
        dc_prefix = scene_mod.MARGIN_PREFIX + "delta_"
        dc_fields = [k for k in lib.param_names if k.startswith(dc_prefix)]
        for name, v in delta.items():
            if dc_prefix + name not in dc_fields:
                raise ValueError(f"{scene_file.name}: no contact {name!r} with a friction margin "
                                 f"(fields: {', '.join(dc_fields) or 'none'})")
            setattr(p, dc_prefix + name, float(v))
    elif delta:
        setattr(p, scene_mod.MARGIN_PREFIX + "delta", float(delta))
    if f_max:
        setattr(p, scene_mod.MARGIN_PREFIX + "fmax", float(f_max))
    for k, v in (plan_params or {}).items():
        if k not in lib.param_names:
            raise ValueError(f"{scene_file.name}: no parameter {k!r}")
        setattr(p, k, float(v))
    pl = lib.plan(c.start, c.goal, dt=dt, mode=mode, params=p, sdd_margin=float(sdd_margin))
    info = dict(status=pl.status, duration=pl.duration, case=names[index], mode=mode,
                switches=[(w.name, w.t, w.s, w.s_dot) for w in pl.switches],
                params=lib.param_dict(p), scene_params=physical)
    if brake_ramp or push_f0:  # re-timed around the rest (docs/simulation.md, "The push's start")
        rest = [(w.t, w.s) for w in pl.switches if w.name == "REST"]
        if not rest:
            raise ValueError("re-timing the push's start: the plan has no rest")
        knots = np.stack([pl.t, pl.s, pl.s_dot, pl.s_ddot], axis=1)
        ri = {}
        if brake_ramp:
            knots, ri = soft_brake(lib, p, mode, pl, float(brake_ramp), c.goal, dt=dt, sdd_cap=float(brake_sdd))
            rest = [(ri["rest_t"], ri["rest_s"])]
        if push_f0:
            knots, pi = ramped_push(lib, p, mode, knots, rest[0], float(push_f0), float(push_ramp), c.goal, dt=dt)
            ri = dict(pi, t0=ri.get("t0", pi["t0"]), brake=ri or None)
        out = resample_knots(lib, p, knots, period)
        viol = bounds_violation(lib, p, mode, out.s, out.sd, out.sdd)
        seg = (out.t >= ri["t0"]) & (out.t <= ri["t1"])
        info.update(retime=ri, duration=ri["duration"], plan_duration=pl.duration, knots=knots,
                    bounds_violation=float(viol.max()), bounds_violation_retimed=float(viol[seg].max()))
        return out, info
    r = pl.resample(period)
    return PlanArrays(r.t, r.s, r.s_dot, r.s_ddot, r.q_r, r.q_r_dot, r.q_r_ddot), info


# ------------------------------------------- re-timing the push's start (around the rest)
def _retime_error(msg):
    """a re-timing that does not exist (like a plan that fails: api.ContactgenError)"""
    from .api import ContactgenError
    return ContactgenError(msg)


def _admissible(lib, p, mode, s, sd):
    """(intervals [(lo, hi), ...]) of the generated bounds at one state"""
    b = lib.bounds(np.array([float(s)]), np.array([float(sd)]), mode=mode, params=p)
    n = int(b.n[0])
    return [(float(b.lo[0, j]), float(b.hi[0, j])) for j in range(n)]


def _clip_into(a, iv):
    """a clipped into the interval of iv that holds it, else the nearest endpoint (None: empty)"""
    best = None
    for lo, hi in iv:
        c = min(max(a, lo), hi)
        if best is None or abs(c - a) < abs(best - a):
            best = c
    return best


def _ramped_brake(lib, p, mode, k0, jerk, h, a_cap=math.inf, max_time=1.0):
    """From the coast's knot k0 = (t, s, sd, sdd) (sd < 0, moving back), s'' rises at most
    `jerk` per second from k0's s'' and stays inside the generated bounds (clipped into
    them at every knot) until s_dot reaches 0.  s'' linear between knots (the planner's
    and cc_eval's convention), knots every h.  Returns the knots (t, s, sd, sdd) up to the
    rest (its s_dot exactly 0)."""
    t, s, sd, a = map(float, k0)
    a0, t0 = a, t
    out = [(t, s, sd, a)]
    while t - t0 < max_time:
        a_t = min(a0 + jerk * (t + h - t0), a_cap)
        a1 = a
        for _ in range(3):  # the next knot's s'' at its own state
            s1, sd1 = s + h * sd + h * h * (2 * a + a1) / 6, sd + h * (a + a1) / 2
            iv = _admissible(lib, p, mode, s1, sd1)
            if not iv:
                raise _retime_error(f"soft brake: no admissible s'' at s = {s1}, s_dot = {sd1}")
            a1 = _clip_into(a_t, iv)
        s1, sd1 = s + h * sd + h * h * (2 * a + a1) / 6, sd + h * (a + a1) / 2
        if sd1 >= 0.0:  # the rest within this step: sd(x) = sd + a x + (a1 - a) x^2 / (2 h) = 0
            c2, c1, c0 = (a1 - a) / (2 * h), a, sd
            if abs(c2) < 1e-12:
                x = -c0 / c1
            else:
                disc = math.sqrt(max(c1 * c1 - 4 * c2 * c0, 0.0))
                roots = [r for r in ((-c1 + disc) / (2 * c2), (-c1 - disc) / (2 * c2)) if 0 <= r <= h * (1 + 1e-9)]
                x = min(roots)
            ax = a + (a1 - a) * x / h
            sx = s + sd * x + a * x * x / 2 + (a1 - a) * x ** 3 / (6 * h)
            out.append((t + x, sx, 0.0, ax))
            return np.array(out)
        t, s, sd, a = t + h, s1, sd1, a1
        out.append((t, s, sd, a))
    raise _retime_error("soft brake: no rest within max_time")


def soft_brake(lib, p, mode, pl, ramp, goal, h=1e-4, dt=1e-3, sdd_cap=math.inf):
    """Re-time a plan's retreat brake (RETREAT_BRAKE ... REST) with s'' rising at a bounded
    rate instead of jumping to the brake bound: the jerk is (brake bound - coast's s'') /
    ramp at the plan's own switch.  The ramp starts earlier on the coast, chosen (bisection)
    so that the re-timed rest is at the plan's rest or at most 1e-6 below it; the push is
    planned again from that rest (lib.plan).  Returns (knots (n, 4), info)."""
    sw = {w.name: w for w in pl.switches}
    if "RETREAT_BRAKE" not in sw or "REST" not in sw:
        raise ValueError("soft brake: the plan has no retreat brake and rest")
    tb, tr, s_rest = sw["RETREAT_BRAKE"].t, sw["REST"].t, sw["REST"].s
    K = np.stack([pl.t, pl.s, pl.s_dot, pl.s_ddot], axis=1)

    ib = int(np.flatnonzero(K[:, 0] >= tb)[0])  # the switch's first knot (the coast's s'')

    def coast(ta):
        if ta >= K[ib, 0]:
            return tuple(K[ib])
        s, sd, a = (float(v) for v in pl.at(ta))
        return (ta, s, sd, a)
    kb = coast(tb)
    iv = _admissible(lib, p, mode, kb[1], kb[2])
    jerk = (max(hi for _, hi in iv) - kb[3]) / ramp

    def rest_of(ta):
        B = _ramped_brake(lib, p, mode, coast(ta), jerk, h, a_cap=sdd_cap)
        return B, B[-1, 1]
    hi_t, lo_t = tb, None  # hi_t: rests below s_rest; lo_t: above
    B, sr = rest_of(tb)
    if sr > s_rest:
        raise _retime_error("soft brake: the ramp from the plan's switch rests above the plan's rest")
    step = ramp
    while True:
        ta = tb - step
        if ta <= pl.t[0]:
            raise _retime_error("soft brake: the coast is too short for the ramp")
        B2, sr2 = rest_of(ta)
        if sr2 > s_rest:
            lo_t = ta
            break
        hi_t, B, sr = ta, B2, sr2
        step *= 2
    for _ in range(60):
        if s_rest - sr <= 1e-6:
            break
        mid = 0.5 * (lo_t + hi_t)
        B2, sr2 = rest_of(mid)
        if sr2 > s_rest:
            lo_t = mid
        else:
            hi_t, B, sr = mid, B2, sr2
    ta = B[0, 0]
    push = lib.plan((float(B[-1, 1]), 0.0), goal, dt=dt, mode=mode, params=p)
    P = np.stack([push.t, push.s, push.s_dot, push.s_ddot], axis=1)
    P[:, 0] += B[-1, 0] - P[0, 0]
    knots = np.concatenate([K[K[:, 0] < ta], B, P])
    info = dict(t0=float(ta), t1=float(B[-1, 0]), jerk=float(jerk), rest_t=float(B[-1, 0]), rest_s=float(B[-1, 1]),
                plan_rest_t=float(tr), plan_rest_s=float(s_rest),
                push_switches=[(w.name, w.t, w.s, w.s_dot) for w in push.switches],
                duration=float(knots[-1, 0] - knots[0, 0]))
    return knots, info


def ramped_push(lib, p, mode, K, rest, f0, length, goal, h=1e-4, dt=1e-3):
    """Re-plan a plan's push after its rest (REST) with a ramped force cap: from the rest,
    s'' on the upper end of the generated bounds with margin_fmax = f0 + (f_max - f0)
    (s - s_rest) / length (f_max: the plan's own cap), knots every h, until s_rest + length;
    from there the planner again (lib.plan from that state, the plan's own cap).  Every
    knot is inside the bounds of a cap <= the plan's, so inside the plan's bounds.
    K: the plan's knots (n, 4) (t, s, sd, sdd), rest: its rest (t, s).
    Returns (knots (n, 4), info)."""
    tr, s_rest = map(float, rest)
    d = lib.param_dict(p)
    f_max = d[scene_mod.MARGIN_PREFIX + "fmax"]
    if not (0 < f0 < f_max < math.inf):
        raise ValueError(f"ramped push: f0 = {f0} must lie in (0, the plan's cap {f_max})")
    pc = {}

    def upper(s, sd):
        cap = f0 + (f_max - f0) * min(max((s - s_rest) / length, 0.0), 1.0)
        key = round(cap, 9)
        if key not in pc:
            pc[key] = lib.params(**dict(d, **{scene_mod.MARGIN_PREFIX + "fmax": cap}))
        iv = _admissible(lib, pc[key], mode, s, sd)
        if not iv:
            raise _retime_error(f"ramped push: no admissible s'' at s = {s}, s_dot = {sd} (cap {cap} N)")
        return iv[-1][1]
    ir = int(np.flatnonzero((K[:, 0] >= tr) & (K[:, 2] == 0.0))[0])  # the rest's knot(s)
    t, s, sd = K[ir, 0], K[ir, 1], 0.0
    a = upper(s, 1e-9)
    if not a > 0:  # the wedged block: below some cap the fingertip cannot start it forward
        raise _retime_error(f"ramped push: at {f0:g} N the greatest s'' at the rest is {a:.3g} <= 0")
    R = [(t, s, sd, a)]
    while s < s_rest + length:
        a1 = a
        for _ in range(3):
            s1, sd1 = s + h * sd + h * h * (2 * a + a1) / 6, sd + h * (a + a1) / 2
            if not sd1 > 0:  # stalled: the bounds of the backward motion would apply
                raise _retime_error(f"ramped push: the block stops at s = {s1} under the ramped cap")
            a1 = upper(s1, sd1)
        s, sd, t, a = s + h * sd + h * h * (2 * a + a1) / 6, sd + h * (a + a1) / 2, t + h, a1
        R.append((t, s, sd, a))
        if t - K[ir, 0] > 5.0:
            raise _retime_error("ramped push: no progress")
    R = np.array(R)
    push = lib.plan((float(s), float(sd)), goal, dt=dt, mode=mode, params=p)
    P = np.stack([push.t, push.s, push.s_dot, push.s_ddot], axis=1)
    P[:, 0] += R[-1, 0] - P[0, 0]
    knots = np.concatenate([K[:ir + 1], R, P[1:] if P[0, 1] == R[-1, 1] else P])
    info = dict(t0=float(tr), t1=float(R[-1, 0]), f0=float(f0), length=float(length), rest_t=float(tr),
                rest_s=float(s_rest), f_max=float(f_max),
                push_switches=[(w.name, w.t, w.s, w.s_dot) for w in push.switches],
                duration=float(knots[-1, 0] - knots[0, 0]))
    return knots, info


def resample_knots(lib, params, knots, period):
    """cc_resample of a knot array (t, s, sd, sdd) with the robot's commands: PlanArrays"""
    from .api import _resample
    ffi, params = lib.ffi, lib._p(params)
    n = len(knots)
    traj = ffi.new("cc_knot[]", n)
    for i, (t, s, sd, sdd) in enumerate(knots):
        traj[i].t, traj[i].s, traj[i].sd, traj[i].sdd = float(t), float(s), float(sd), float(sdd)
    ctx = ffi.new(f"{lib.name}_cc_ctx *")
    ctx.p = params
    r = _resample(lib, traj, n, float(knots[-1, 0] - knots[0, 0]), period, ctx)
    return PlanArrays(r.t - r.t[0], r.s, r.s_dot, r.s_ddot, r.q_r, r.q_r_dot, r.q_r_ddot)


def bounds_violation(lib, p, mode, s, sd, sdd):
    """Per sample: how far s'' lies outside the generated bounds' admissible set at (s, s_dot)
    (0 inside; inf where the set is empty)"""
    b = lib.bounds(np.asarray(s, float), np.asarray(sd, float), mode=mode, params=p, check=False)
    K = b.lo.shape[-1]
    v = np.full(len(s), np.inf)
    for j in range(K):
        ok = b.n > j
        d = np.maximum(b.lo[:, j] - sdd, sdd - b.hi[:, j])
        v = np.where(ok, np.minimum(v, np.maximum(d, 0.0)), v)
    return v


# ----------------------------------------------------------------------- CLI
def _load_plan_file(path):
    """A plan saved by numpy: an .npz with t, s, sd, sdd, q_r, q_r_dot, q_r_ddot."""
    z = np.load(path)

    class P:
        pass
    p = P()
    for k in ("t", "s", "sd", "sdd", "q_r", "q_r_dot", "q_r_ddot"):
        if k not in z:
            raise ValueError(f"{path}: the plan has no array {k!r}")
        setattr(p, k, z[k])
    return p


def _number(lo=None, hi=None, lo_open=False, integer=False):
    """An argparse type: a finite number in [lo, hi] ((lo, hi] with lo_open); argparse names the
    option in its error ("argument --dt: ...")."""
    def conv(text):
        try:
            v = int(text) if integer else float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not {'an integer' if integer else 'a number'}") from None
        if not math.isfinite(v):
            raise argparse.ArgumentTypeError(f"{text!r}: a finite number is needed")
        if lo is not None and (v <= lo if lo_open else v < lo):
            raise argparse.ArgumentTypeError(f"{text!r}: must be {'>' if lo_open else '>='} {lo:g}")
        if hi is not None and v > hi:
            raise argparse.ArgumentTypeError(f"{text!r}: must be <= {hi:g}")
        return v
    return conv


# The admissible values of the engine and servo settings on the command line (lower bound, open, upper)
_SETTING_RANGES = {"timestep": (0, True, 0.1), "solref_timeconst": (0, True, None), "solref_dampratio": (0, True, None),
                   "solimp_width": (0, True, None), "solimp_d0": (0, False, 0.9999), "impratio": (1, False, None),
                   "kp_prismatic": (0, True, None), "kp_revolute": (0, True, None), "zeta": (0, False, None),
                   "force_limit": (0, True, None), "torque_limit": (0, True, None), "link_mass": (0, False, None),
                   "radius": (0, True, None), "depth": (0, True, None), "hold": (0, False, 60.0),
                   "record_every": (1, False, None)}


def main(argv=None) -> int:
    """contactgen simulate SCENE.toml --plan PLAN.npz [options]"""
    ap = argparse.ArgumentParser(prog="contactgen simulate",
                                 description="Play a resampled plan on a MuJoCo model of the scene (headless).")
    ap.add_argument("scene", help="the scene file (TOML)")
    src = ap.add_mutually_exclusive_group(required=True)
    src.add_argument("--plan",
                     help=".npz with t, s, sd, sdd, q_r, q_r_dot, q_r_ddot (q_r arrays: samples x joints)")
    src.add_argument("--case", help="plan this case of the scene (its name or index) through the Python API")
    ap.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                    help="a physical parameter of the scene (e.g. h=0.3); repeatable (with --case: the "
                         "case's own values by default)")
    pg = ap.add_argument_group("planning a --case")
    pg.add_argument("--mode", choices=("consistent", "paper"), default="consistent",
                    help="sliding-direction mode (default consistent; paper reproduces the paper's numbers)")
    pg.add_argument("--f-min", type=_number(0.0), default=0.0, help="least normal force at every robot contact (N)")
    pg.add_argument("--f-min-contact", action="append", default=[], metavar="CONTACT=N",
                    help="least normal force (N) at one contact, the environment's too (margin_fmin_<contact>), "
                         "e.g. A=3; repeatable; replaces --f-min at that contact")
    pg.add_argument("--delta", type=_number(0.0, math.pi / 2), default=0.0,
                    help="friction margin (rad) at every contact: the planner's alpha - delta (margin_delta)")
    pg.add_argument("--delta-contact", action="append", default=[], metavar="CONTACT=RAD",
                    help="friction margin (rad) at one contact, added to --delta there (margin_delta_<contact>), "
                         "e.g. C=0.05; repeatable")
    pg.add_argument("--f-max", type=_number(0.0), default=0.0,
                    help="greatest normal force at every contact (N; 0: no cap): margin_fmax")
    pg.add_argument("--sdd-margin", type=_number(0.0), default=0.0, help="cc_config.sdd_margin (rad/s^2)")
    pg.add_argument("--plan-param", action="append", default=[], metavar="NAME=VALUE",
                    help="a parameter of the planner only (e.g. Theta=1); repeatable")
    pg.add_argument("--dt", type=_number(0.0, 0.1, lo_open=True), default=1e-3, help="the planner's step (s)")
    pg.add_argument("--period", type=_number(0.0, 1.0, lo_open=True), default=1e-3, help="the control period of the commands (s)")
    pg.add_argument("--generated", help="the scene's generated C directory (default: generate and cache)")
    cg = ap.add_argument_group("the controller (docs/simulation.md)")
    cg.add_argument("--controller", choices=("open", "phase"), default="open")
    cg.add_argument("--time-constant", type=_number(0.0, lo_open=True), default=Controller().time_constant)
    cg.add_argument("--rate-min", type=_number(0.0, 1.0), default=Controller().rate_min,
                    help="phase: the least rate of the plan's clock (0: it may stop while the object lags)")
    cg.add_argument("--feedforward", action="store_true", help="joint forces from the rigid model")
    cg.add_argument("--deflection", action="store_true",
                    help="deflection-aware position references (the contacts' depths under the planned forces)")
    cg.add_argument("--ff-margins", action="store_true",
                    help="the feed-forward's forces within the plan's margins (--delta, --delta-contact, "
                         "--f-min-contact; with --case)")
    for f, v in asdict(Settings()).items():
        if isinstance(v, (int, float)) and not isinstance(v, bool):
            lo, lo_open, hi = _SETTING_RANGES.get(f, (None, False, None))
            ap.add_argument("--" + f.replace("_", "-"), default=v,
                            type=_number(lo, hi, lo_open=lo_open, integer=isinstance(v, int)))
    ap.add_argument("--save", help="write the rollout's arrays to this .npz")
    a = ap.parse_args(argv)
    def pairs(items, what, nonneg=False):
        out = {}
        for kv in items:
            k, eq, v = kv.partition("=")
            if not eq:
                raise ValueError(f"{what} {kv!r}: NAME=VALUE expected")
            try:
                out[k] = float(v)
            except ValueError:
                raise ValueError(f"{what} {kv!r}: {v!r} is not a number") from None
            if not math.isfinite(out[k]) or (nonneg and out[k] < 0):
                raise ValueError(f"{what} {kv!r}: a finite{' non-negative' if nonneg else ''} number is needed")
        return out

    try:
        params = pairs(a.param, "--param")
        st = Settings(**{f: getattr(a, f) for f, v in asdict(Settings()).items()
                         if isinstance(v, (int, float)) and not isinstance(v, bool)})
        if not (0.0 <= a.rate_min <= 1.0):
            raise ValueError(f"--rate-min {a.rate_min}: between 0 and 1")
        ctl = Controller(kind=a.controller, time_constant=a.time_constant, rate_min=a.rate_min,
                         feedforward=a.feedforward, deflection=a.deflection)
        if a.case is not None:
            from .api import ContactgenError
            dc = pairs(a.delta_contact, "--delta-contact", nonneg=True)
            fc = pairs(a.f_min_contact, "--f-min-contact", nonneg=True)
            if fc:
                sc_ = scene_mod.load(a.scene)
                arm_names = {x.name for x in sc_.arms}
                fm = {c.name: a.f_min for c in sc_.contacts if c.point_body in arm_names or c.edge_body in arm_names}
                fm = {k: v for k, v in fm.items() if v} | fc
            else:
                fm = a.f_min
            pp = pairs(a.plan_param, "--plan-param")
            if dc and a.delta:
                pp.setdefault(scene_mod.MARGIN_PREFIX + "delta", a.delta)  # the global margin with the per-contact
            if a.ff_margins:  # the plan's friction angle at c: alpha_c - (delta + delta_c)
                names = [c.name for c in scene_mod.load(a.scene).contacts]
                ctl.ff_margins = {"f_min": fm if isinstance(fm, dict) else None,
                                  "delta": {c: a.delta + dc.get(c, 0.0) for c in names}}
            try:
                plan, info = plan_case(a.scene, a.case, mode=a.mode, f_min=fm, delta=dc or a.delta,
                                       sdd_margin=a.sdd_margin, plan_params=pp,
                                       dt=a.dt, period=a.period, generated=a.generated, f_max=a.f_max)
            except ContactgenError as exc:
                raise ValueError(f"planning case {a.case}: {exc}") from exc
            print(f"plan: case {info['case']}, {a.mode} mode, f_min {a.f_min:g} N, delta {a.delta:g}, "
                  + "".join(f"delta_{k} {v:g}, " for k, v in dc.items())
                  + "".join(f"f_min_{k} {v:g} N, " for k, v in fc.items())
                  + (f"f_max {a.f_max:g} N, " if a.f_max else "") +
                  f"sdd_margin {a.sdd_margin:g}: duration {info['duration']:.4f} s, "
                  f"switches {', '.join(f'{k} at t = {t:.3f}' for k, t, _, _ in info['switches']) or 'none'}")
            params = dict(info["scene_params"], **params)
        else:
            plan = _load_plan_file(a.plan)
        res = rollout(a.scene, plan, params, st, controller=ctl)
    except (ValueError, OSError, SceneError) as exc:
        print(f"contactgen simulate: {exc}", file=sys.stderr)
        return 2
    print(res.summary())
    if a.save:
        np.savez(a.save, t=res.t, s=res.s, s_plan=res.s_plan, q=res.q,
                 **{f"gap_{k}": v for k, v in res.gap.items()},
                 **{f"slip_{k}": v for k, v in res.slip.items()},
                 **{f"fn_{k}": v for k, v in res.normal_force.items()})
    return 0 if res.passed else 1


if __name__ == "__main__":
    sys.exit(main())
