"""The scene's numbers at one set of parameter values (Geometry) and the planar frames of its bodies."""

import math

import numpy as np
import sympy as sp

from ..derive import kinematics, path as path_mod
from ..scene import scene as scene_mod
from ..scene.scene import S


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

    def __init__(self, scene, params=None, path=True):
        """path=False: the numbers only (no box from the points, no path q(s)), e.g. to draw the scene."""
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
        self.arm_points = {a.name: {k: np.array([n(v[0]), n(v[1])]) for k, v in a.points.items()} for a in scene.arms}
        self.edges = {}
        for key, e in scene.edges.items():
            self.edges[key] = dict(
                a=np.array([n(e.a[0]), n(e.a[1])]),
                b=None if e.b is None else np.array([n(e.b[0]), n(e.b[1])]),
                normal=np.array([n(e.normal[0]), n(e.normal[1])]),
                segment=e.is_segment,
            )
        for e in self.edges.values():
            e["normal"] = e["normal"] / np.linalg.norm(e["normal"])
        self.arms = []
        for a in scene.arms:
            joints = []
            for j in a.joints:
                ax = np.array([n(j.axis[0]), n(j.axis[1])])
                joints.append(
                    dict(
                        name=j.name,
                        type=j.type,
                        offset=np.array([n(j.offset[0]), n(j.offset[1])]),
                        axis=ax / np.linalg.norm(ax),
                    )
                )
            self.arms.append(
                dict(name=a.name, base=np.array([n(a.base[0]), n(a.base[1]), n(a.base[2])]), joints=joints)
            )
        self.friction = {c.name: n(c.friction) for c in scene.contacts}
        self.s_range = (n(scene.s_range[0]), n(scene.s_range[1]))
        if not path:
            return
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


def _contact_normal(G, c, q):
    """The unit normal of contact c's force on the object at configuration q (world)."""
    e = G.edges[(c.edge_body, c.edge)]
    _, Re = _body_frame(G, c.edge_body, q)
    n_out = Re @ e["normal"]
    return -n_out if c.edge_body == "object" else n_out


def _point_world(G, body, point, q):
    pts = {"object": G.obj_points, "environment": G.env_points}.get(body) or G.arm_points[body]
    o, R = _body_frame(G, body, q)
    return o + R @ pts[point]


def _arm_tip(G, arm, q_arm, point):
    _, (o, phi) = G.arm_frames(arm, q_arm)
    return o + _rot(phi) @ G.arm_points[G.arms[arm]["name"]][point]
