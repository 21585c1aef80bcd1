"""The MuJoCo model of a scene (docs/simulation.md, "The model"): MJCF text from the scene's
numbers, exact touching geometry at the plan's start, servo gains from the arm's inertia."""

import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..scene import scene as scene_mod
from .geometry import Geometry, _rot, _values
from .settings import Settings
from .world import apply_to_geometry

if TYPE_CHECKING:  # mujoco is imported where a model is built (an optional dependency)
    import mujoco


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


class _StartFrames:
    """The bodies' planar frames at the start configuration q0: points and directions of a body
    (object, environment or an arm's end frame) to the world and back."""

    def __init__(self, G, scene, q0):
        self.xo, self.yo, tho = q0[:3]
        self.R0 = _rot(tho)
        q_r_start = dict(zip(scene.joint_names, q0[3:]))
        self.ends = {}
        for ai, a in enumerate(G.arms):
            _, self.ends[a["name"]] = G.arm_frames(ai, [q_r_start[j["name"]] for j in a["joints"]])

    def to_world(self, body, p):
        if body == "object":
            return np.array([self.xo, self.yo]) + self.R0 @ p
        if body == "environment":
            return p
        o, phi = self.ends[body]
        return o + _rot(phi) @ p

    def dir_world(self, body, v):
        if body == "object":
            return self.R0 @ v
        if body == "environment":
            return v
        return _rot(self.ends[body][1]) @ v

    def to_local(self, body, p):
        if body == "object":
            return self.R0.T @ (p - np.array([self.xo, self.yo]))
        if body == "environment":
            return p
        o, phi = self.ends[body]
        return _rot(phi).T @ (p - o)


def _check_contact(c, G):
    """the contact kinds the model supports (a ValueError naming the contact)"""
    if c.edge_body not in ("object", "environment"):
        raise ValueError(f"not supported: contact {c.name} on an edge of arm {c.edge_body}")
    if c.point_body == c.edge_body or (c.point_body == "object" and c.edge_body != "environment"):
        raise ValueError(f"not supported: contact {c.name} between {c.point_body} and {c.edge_body}")
    if c.point_body == "object":
        e = G.edges[(c.edge_body, c.edge)]
        if not any(np.allclose(G.obj_points[c.point], k) for k in G.corners):
            raise ValueError(f"not supported: contact {c.name}: object point {c.point} is not a corner of its box")
        if e["segment"]:
            raise ValueError(f"not supported: contact {c.name}: object corner on an environment segment")


def _add_plane(env_geoms, edge, e):
    gname = f"env_{edge}"
    if gname not in [g[0] for g in env_geoms]:
        env_geoms.append((gname, "plane", e["a"], e["normal"]))
    return gname


def _contact_info(c, G, fr, r, env_geoms, arm_geoms):
    """One scene contact's pair: its geoms (added to env_geoms / arm_geoms) and numbers."""
    _check_contact(c, G)
    e = G.edges[(c.edge_body, c.edge)]
    n_out = fr.dir_world(c.edge_body, e["normal"])
    mu = math.tan(G.friction[c.name])
    info = dict(
        name=c.name,
        mode=c.mode,
        point_body=c.point_body,
        point=c.point,
        edge_body=c.edge_body,
        edge=c.edge,
        mu=mu,
        at=c.at,
    )
    if c.point_body == "object":
        info.update(geom1="object_box", geom2=_add_plane(env_geoms, c.edge, e), rounded=0.0)
    else:
        # a rounded point: capsule across the plane, centred r off the point along
        # the edge's outward normal at the start pose
        p_local = (G.env_points if c.point_body == "environment" else G.arm_points[c.point_body])[c.point]
        pw = fr.to_world(c.point_body, p_local)
        centre = fr.to_local(c.point_body, pw + r * n_out)
        gname = f"{c.point_body}_{c.point}_{c.name}"
        if c.point_body == "environment":
            env_geoms.append((gname, "capsule", centre, None))
        else:
            arm_geoms[c.point_body].append((gname, centre))
        info.update(
            geom1=gname,
            geom2="object_box" if c.edge_body == "object" else f"env_{c.edge}",
            rounded=r,
            centre_local=centre,
        )
        if c.edge_body == "environment":
            _add_plane(env_geoms, c.edge, e)
    if c.mode == "fixed":
        at_w = fr.to_world(c.edge_body, (G.obj_points if c.edge_body == "object" else G.env_points)[c.at])
        info["slip_ref"] = fr.to_local(c.edge_body, at_w)
    return info


def _xml_world(scene, G, st, env_geoms):
    """the MJCF's head, the environment's geoms and the object body"""
    r, dep = st.radius, st.depth
    L = [
        f'<mujoco model="{scene.name}">',
        f'  <option timestep="{st.timestep:.17g}" gravity="{G.gravity[0]:.17g} 0 {G.gravity[1]:.17g}" '
        f'integrator="{st.integrator}" cone="{st.cone}" impratio="{st.impratio:.17g}"/>',
        '  <default><geom contype="0" conaffinity="0"/></default>',
        "  <worldbody>",
    ]
    for gname, kind, a, nrm in env_geoms:
        if kind == "plane":
            L.append(
                f'    <geom name="{gname}" type="plane" size="0 0 1" pos="{_vec3(a)}" '
                f'zaxis="{nrm[0]:.17g} 0 {nrm[1]:.17g}" rgba=".8 .8 .8 1"/>'
            )
        else:
            L.append(
                f'    <geom name="{gname}" type="capsule" size="{r:.17g}" '
                f'fromto="{a[0]:.17g} {-dep:.17g} {a[1]:.17g} {a[0]:.17g} {dep:.17g} {a[1]:.17g}"/>'
            )
    # object: body at the origin, joints carry its pose
    L.append('    <body name="object">')
    L.append('      <joint name="obj_x" type="slide" axis="1 0 0"/>')
    L.append('      <joint name="obj_y" type="slide" axis="0 0 1"/>')
    L.append('      <joint name="obj_theta" type="hinge" axis="0 -1 0"/>')
    Ii = G.inertia
    L.append(f'      <inertial pos="0 0 0" mass="{G.mass:.17g}" diaginertia="{Ii:.17g} {Ii:.17g} {Ii:.17g}"/>')
    bh = G.box_half
    L.append(
        f'      <geom name="object_box" type="box" pos="{_vec3(G.box_centre)}" '
        f'size="{bh[0]:.17g} {dep:.17g} {bh[1]:.17g}" mass="0" rgba=".2 .4 .8 1"/>'
    )
    L.append("    </body>")
    return L


def _xml_link(L, a, k, G, st, ind):
    """one arm joint's link: its joint, inertia and drawn capsule"""
    js = a["joints"]
    j = js[k]
    nxt = js[k + 1]["offset"] if k + 1 < len(js) else None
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
    L.append(
        ind + f'<inertial pos="{_vec3(mid)}" mass="{st.link_mass:.17g}" '
        f'diaginertia="{Irod:.17g} {Irod:.17g} {Irod:.17g}"/>'
    )
    if np.linalg.norm(end) > 0:
        L.append(ind + f'<geom type="capsule" size="0.01" fromto="0 0 0 {_vec3(end)}" mass="0" rgba=".9 .5 .1 1"/>')


def _xml_arm(L, a, G, st, arm_geoms):
    """one arm: a chain of bodies from its base, its contact capsules on the last link"""
    r, dep = st.radius, st.depth
    base = a["base"]
    L.append(f'    <body name="{a["name"]}_base" pos="{_vec3(base[:2])}" quat="{_quat(base[2])}">')
    depth_open = 1
    for k, j in enumerate(a["joints"]):
        gc = ' gravcomp="1"' if st.gravity_compensation else ""
        L.append("  " * depth_open + f'    <body name="{a["name"]}_{j["name"]}" pos="{_vec3(j["offset"])}"{gc}>')
        depth_open += 1
        _xml_link(L, a, k, G, st, "  " * depth_open + "  ")
    ind = "  " * depth_open + "  "
    for gname, centre in arm_geoms[a["name"]]:
        L.append(
            ind + f'<geom name="{gname}" type="capsule" size="{r:.17g}" mass="0" '
            f'fromto="{centre[0]:.17g} {-dep:.17g} {centre[1]:.17g} {centre[0]:.17g} {dep:.17g} {centre[1]:.17g}"/>'
        )
    for _ in range(depth_open):
        depth_open -= 1
        L.append("  " * depth_open + "    </body>")


def _xml_pairs_servos(L, G, st, contacts):
    """the explicit contact pairs (friction, solref, solimp per contact) and the joint servos"""
    L.append("  <contact>")
    for c in contacts:
        mu = c["mu"]
        tc, dr = c["solref"]
        si = c["solimp"] if isinstance(c["solimp"], str) else " ".join(f"{v:.17g}" for v in c["solimp"])
        L.append(
            f'    <pair name="{c["name"]}" geom1="{c["geom1"]}" geom2="{c["geom2"]}" condim="3" '
            f'friction="{mu:.17g} {mu:.17g} 0.005 0.0001 0.0001" solref="{tc:.17g} {dr:.17g}" solimp="{si}"/>'
        )
    L.append("  </contact>")
    L.append("  <actuator>")
    for a in G.arms:
        for j in a["joints"]:
            lim = st.force_limit if j["type"] == "prismatic" else st.torque_limit
            kp = st.kp_prismatic if j["type"] == "prismatic" else st.kp_revolute
            L.append(
                f'    <position name="servo_{j["name"]}" joint="{j["name"]}" kp="{kp:.17g}" kv="1" '
                f'forcelimited="true" forcerange="{-lim:.17g} {lim:.17g}"/>'
            )
    L.append("  </actuator>")
    L.append("</mujoco>")


def _servo_gains(m, scene, st, q0):
    """kv from the damping ratio and each joint's inertia (the arm alone, at the start), written
    into the position actuators' bias; returns (joint ids, kp, kv)"""
    import mujoco

    jids = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, jn) for jn in scene.joint_names]
    d = mujoco.MjData(m)
    d.qpos[:3] = q0[:3]
    for k, jid in enumerate(jids):
        d.qpos[m.jnt_qposadr[jid]] = q0[3 + k]
    mujoco.mj_forward(m, d)
    M = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, M)
    kp = np.array([st.kp_prismatic if m.jnt_type[j] == mujoco.mjtJoint.mjJNT_SLIDE else st.kp_revolute for j in jids])
    Ij = np.array([M[m.jnt_dofadr[j], m.jnt_dofadr[j]] for j in jids])
    kv = 2 * st.zeta * np.sqrt(kp * Ij)
    for k, jn in enumerate(scene.joint_names):
        aid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, "servo_" + jn)
        m.actuator_biasprm[aid, 2] = -kv[k]
    return jids, kp, kv


def _contact_ids(m, contacts):
    """each contact's geom ids and its approximate inverse inertia a_hat"""
    import mujoco

    for c in contacts:
        c["g1"] = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, c["geom1"])
        c["g2"] = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, c["geom2"])
        c["edge_geom_body"] = c["edge_body"]
        # the contact's approximate inverse inertia in MuJoCo's regulariser R = (1 - imp) / imp
        # a_hat (mj_diagApprox: the translation terms of both bodies' body_invweight0)
        c["a_hat"] = float(m.body_invweight0[m.geom_bodyid[c["g1"]], 0] + m.body_invweight0[m.geom_bodyid[c["g2"]], 0])


def _apply_world_pairs(world, contacts, G, fr):
    """the world's friction and contact compliance per pair; a fixed robot contact's slip is
    measured from where its fingertip starts (registration and dimensions move it off the
    at-point)"""
    for c in contacts:
        c["mu"] = world.mu(c["name"], c["mu"])
        if world.solref_at.get(c["name"], world.solref) is not None:
            c["solref"] = tuple(float(v) for v in world.solref_at.get(c["name"], world.solref))
        if world.solimp_at.get(c["name"], world.solimp) is not None:
            c["solimp"] = tuple(float(v) for v in world.solimp_at.get(c["name"], world.solimp))
        if c["mode"] == "fixed" and c["point_body"] in G.arm_points:
            tip_w = fr.to_world(c["point_body"], G.arm_points[c["point_body"]][c["point"]])
            c["slip_ref"] = fr.to_local(c["edge_body"], tip_w)


def build_model(scene, params=None, s0=None, q_r0=None, settings=None, world=None):
    """A MuJoCo model of the scene with exact touching geometry at s0 (the
    path's start by default; q_r0 overrides the arm's start joints); world (a World that
    changes the model): the world's true values, the object at its touching pose for the
    world's dimensions, the arm at the same start joints."""
    import mujoco

    st = settings or Settings()
    if isinstance(scene, (str, Path)):
        scene = scene_mod.load(scene)
    world = world if world is not None and world.changes_model() else None
    if world is not None:
        world.check(scene)
        params = world.true_params(scene, _values(scene, params))
    G = Geometry(scene, params)
    s0 = G.s_range[0] if s0 is None else float(s0)
    q0 = G.q(s0)
    if q_r0 is not None:
        q0[3:] = np.asarray(q_r0, float)
    if world is not None:
        apply_to_geometry(world, G, scene, q0, _rot(q0[2]))
    fr = _StartFrames(G, scene, q0)
    env_geoms, arm_geoms = [], {a["name"]: [] for a in G.arms}
    contacts = [_contact_info(c, G, fr, st.radius, env_geoms, arm_geoms) for c in scene.contacts]
    for c in contacts:
        c["solref"] = (st.solref_timeconst, st.solref_dampratio)
        c["solimp"] = f"{st.solimp_d0:.17g} 0.95 {st.solimp_width:.17g} 0.5 2"
    if world is not None:
        _apply_world_pairs(world, contacts, G, fr)
    L = _xml_world(scene, G, st, env_geoms)
    for a in G.arms:
        _xml_arm(L, a, G, st, arm_geoms)
    L.append("  </worldbody>")
    _xml_pairs_servos(L, G, st, contacts)
    xml = "\n".join(L) + "\n"
    m = mujoco.MjModel.from_xml_string(xml)
    jids, kp, kv = _servo_gains(m, scene, st, q0)
    _contact_ids(m, contacts)
    return Model(xml, m, G, contacts, jids, kp, kv, q0)
