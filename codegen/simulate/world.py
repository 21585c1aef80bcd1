"""How the simulated world differs from the model the plan and the controller assume
(docs/simulation.md, "Worlds that differ from the model").

`rollout(..., world=World(...))` builds the MuJoCo model from the world's true values; the
plan and the controller keep the nominal ones (the scene's parameters), and the controller sees
the world only through its measurements (sensing.py).  World() is no difference at all."""

import math
from dataclasses import dataclass, field

import numpy as np


@dataclass
class World:
    # friction coefficient mu = tan(alpha) at each contact: a value (friction_value_at[c], else
    # friction_value at every contact, else the scene's), times a scale (friction_at[c], else
    # friction at every contact)
    friction: float = 1.0
    friction_at: dict = field(default_factory=dict)  # contact -> scale
    friction_value: float = None  # mu at every contact
    friction_value_at: dict = field(default_factory=dict)  # contact -> mu
    # the object's mass and inertia: scales (inertia None: the mass's, the same shape denser)
    mass: float = 1.0
    inertia: float = None
    # the object's dimensions: per parameter its points use (e.g. the block's w, l), an offset
    # (m) added to the physical value, or a scale of it (dims_scale; both: scaled, then offset)
    dims: dict = field(default_factory=dict)
    dims_scale: dict = field(default_factory=dict)
    # fingertip registration (m): the arm's base shifted so that the fingertip of a robot contact
    # starts that far off its planned point along the contact's face (the face's direction: its
    # edge's second point less its first), and stays off it (joint commands are the plan's)
    registration: float = 0.0  # every robot contact
    registration_at: dict = field(default_factory=dict)  # robot contact -> m
    # contact compliance of the world's pairs: solref (time constant s, damping ratio), solimp
    # (d0, dmax, width m, midpoint, power); None: the settings' (which the controller keeps)
    solref: tuple = None
    solref_at: dict = field(default_factory=dict)
    solimp: tuple = None
    solimp_at: dict = field(default_factory=dict)
    # sensing: Gaussian noise (standard deviations) on the measured s (rad or m) and on the arm's
    # measured joint positions (rad or m), from a generator seeded with seed; latency (s) of
    # every measurement plus a uniform jitter in [0, jitter) (s)
    noise_s: float = 0.0
    noise_q: float = 0.0
    seed: int = 0
    latency: float = 0.0
    jitter: float = 0.0
    # the controller's command period (s; a whole number of engine steps, rounded); None: the
    # plan's period (open loop: every engine step, as the plan's zero-order hold)
    period: float = None

    def changes_model(self):
        """whether the MuJoCo model differs from the nominal one"""
        d = World()
        return any(
            getattr(self, f) != getattr(d, f)
            for f in (
                "friction",
                "friction_at",
                "friction_value",
                "friction_value_at",
                "mass",
                "inertia",
                "dims",
                "dims_scale",
                "registration",
                "registration_at",
                "solref",
                "solref_at",
                "solimp",
                "solimp_at",
            )
        )

    def mu(self, contact, mu_scene):
        """the world's friction coefficient at a contact whose scene value is mu_scene"""
        base = self.friction_value_at.get(contact, self.friction_value)
        return (mu_scene if base is None else float(base)) * self.friction_at.get(contact, self.friction)

    def true_params(self, scene, values):
        """the physical parameter values (a full dict) with the world's dimensions"""
        out = dict(values)
        for k, v in self.dims_scale.items():
            out[k] = out[k] * v
        for k, v in self.dims.items():
            out[k] = out[k] + v
        return out

    def registration_of(self, contact):
        return float(self.registration_at.get(contact, self.registration))

    def check(self, scene, label=None):
        """ValueError naming the field (label: field -> the name a user gave it, e.g. an
        option) of a value or name that is not admissible for the scene"""
        name = lambda f: (label or {}).get(f, f"World.{f}")
        _check_numbers(self, name)
        contacts = [c.name for c in scene.contacts]
        for f in ("friction_at", "friction_value_at", "solref_at", "solimp_at"):
            for k in getattr(self, f):
                if k not in contacts:
                    raise ValueError(f"{name(f)}: no contact {k!r} (contacts: {', '.join(contacts)})")
        robot = robot_contacts(scene)
        for k in self.registration_at:
            if k not in robot:
                raise ValueError(
                    f"{name('registration_at')}: {k!r} is not a robot contact on an object edge "
                    f"(robot contacts: {', '.join(robot) or 'none'})"
                )
        dims = dimension_params(scene)
        for f in ("dims", "dims_scale"):
            for k in getattr(self, f):
                if k not in dims:
                    raise ValueError(
                        f"{name(f)}: {k!r} is not a parameter of the object's points "
                        f"(dimensions: {', '.join(dims) or 'none'})"
                    )


def _finite(v):
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _check_numbers(w, name):
    """every number of the world in its admissible range"""
    rules = dict(
        friction=(0, True),
        mass=(0, True),
        inertia=(0, True),
        friction_value=(0, False),
        noise_s=(0, False),
        noise_q=(0, False),
        latency=(0, False),
        jitter=(0, False),
        period=(0, True),
        registration=(None, False),
    )
    for f, (lo, lo_open) in rules.items():
        v = getattr(w, f)
        if v is None:
            continue
        if not _finite(v) or (lo is not None and (v <= lo if lo_open else v < lo)):
            raise ValueError(
                f"{name(f)}: {v!r}: a finite number {'>' if lo_open else '>='} {lo} is needed"
                if lo is not None
                else f"{name(f)}: {v!r}: a finite number is needed"
            )
    for f, lo, lo_open in (
        ("friction_at", 0, True),
        ("friction_value_at", 0, False),
        ("dims_scale", 0, True),
        ("dims", None, False),
        ("registration_at", None, False),
    ):
        for k, v in getattr(w, f).items():
            if not _finite(v) or (lo is not None and (v <= lo if lo_open else v < lo)):
                raise ValueError(f"{name(f)}: {k}={v!r}: a finite number{' > 0' if lo_open else ''} is needed")
    if not isinstance(w.seed, (int, np.integer)) or isinstance(w.seed, bool) or w.seed < 0:
        raise ValueError(f"{name('seed')}: {w.seed!r}: a non-negative integer is needed")
    for f, n in (("solref", 2), ("solimp", 5)):
        for k, v in ([("", getattr(w, f))] if getattr(w, f) is not None else []) + list(getattr(w, f + "_at").items()):
            _check_solver(v, n, name(f) if not k else f"{name(f + '_at')}: {k}")


def _check_solver(v, n, what):
    """solref (time constant > 0, damping ratio > 0) or solimp (0 <= d0 <= dmax < 1, width > 0,
    0 < midpoint < 1, power >= 1)"""
    if len(v) != n or not all(_finite(x) for x in v):
        raise ValueError(f"{what}: {v!r}: {n} finite numbers are needed")
    if n == 2 and not (v[0] > 0 and v[1] > 0):
        raise ValueError(f"{what}: {v!r}: a time constant and a damping ratio > 0 are needed")
    if n == 5 and not (0 <= v[0] <= v[1] < 1 and v[2] > 0 and 0 < v[3] < 1 and v[4] >= 1):
        raise ValueError(f"{what}: {v!r}: 0 <= d0 <= dmax < 1, width > 0, 0 < midpoint < 1, power >= 1 needed")


def robot_contacts(scene):
    """the contacts of an arm's point on an object edge (those a registration offset moves)"""
    arms = {a.name for a in scene.arms}
    return [c.name for c in scene.contacts if c.point_body in arms and c.edge_body == "object"]


def dimension_params(scene):
    """the parameters the object's points depend on (its dimensions)"""
    syms = set()
    for v in scene.object_points.values():
        for e in v:
            syms |= getattr(e, "free_symbols", set())
    names = {str(s) for s in syms}
    return [p.name for p in scene.params if p.name in names]


def apply_to_geometry(world, G, scene, q0, fr_rot):
    """the world's object mass and inertia, and its registration offsets (each arm's base shifted
    along its robot contact's face at the start pose, fr_rot: the object's rotation there)"""
    G.mass = G.mass * world.mass
    G.inertia = G.inertia * (world.mass if world.inertia is None else world.inertia)
    arm_names = [a["name"] for a in G.arms]
    shifted = {}
    for c in scene.contacts:
        if c.name not in robot_contacts(scene) or world.registration_of(c.name) == 0.0:
            continue
        if c.point_body in shifted:
            raise ValueError(
                f"registration: arm {c.point_body} has more than one robot contact ({shifted[c.point_body]}, {c.name})"
            )
        shifted[c.point_body] = c.name
        G.arms[arm_names.index(c.point_body)]["base"][:2] += world.registration_of(c.name) * (
            fr_rot @ face_direction(G, c)
        )


def face_direction(G, c):
    """the unit direction of contact c's edge in its body's frame: its second point less its
    first (a half-plane: the outward normal turned by +90 degrees)"""
    e = G.edges[(c.edge_body, c.edge)]
    if e["b"] is None:
        return np.array([-e["normal"][1], e["normal"][0]])
    v = e["b"] - e["a"]
    return v / np.linalg.norm(v)
