"""The robot's own limits: per joint position, velocity, acceleration and
torque limits, and per link mass, inertia and centre of mass (and an arm's payload), read from
`[[arm]]` (docs/scene-format.md, "The robot's limits").

Parsing and the value checks live here; codegen/scene/scene.py calls `parse_joint`, `parse_payload`
and `check` (hooks). Every value is an expression over the parameters, like other scene values.
"""

import math
from dataclasses import dataclass

import sympy as sp

from .numeric import as_expr

JOINT_KEYS = {"limits", "vmax", "amax", "tmax", "mass", "inertia", "com"}
ARM_KEYS = {"payload"}


@dataclass
class Link:
    """The rigid body a joint moves (up to the next joint), in that joint's frame after the joint."""

    mass: sp.Expr
    inertia: sp.Expr  # about its centre of mass
    com: tuple  # centre of mass (x, y) in the frame after the joint


@dataclass
class JointLimits:
    position: tuple | None = None  # (lo, hi)
    vmax: sp.Expr | None = None
    amax: sp.Expr | None = None
    torque: tuple | None = None  # (lo, hi): force for a prismatic joint
    link: Link | None = None

    def any_kinematic(self):
        return self.position is not None or self.vmax is not None or self.amax is not None


def _pair(r, v, key, symbols, symmetric):
    """[lo, hi], or (symmetric) one value v meaning [-v, v]."""
    if symmetric and not isinstance(v, list):
        e = r.expr(v, key, symbols)
        return (-e, e)
    if not isinstance(v, list) or len(v) != 2:
        what = "a number or expression (symmetric) or [lo, hi]" if symmetric else "[lo, hi]"
        r.fail(key, f"expected {what}")
    return r.vec(v, key, symbols)


def _link(r, key, tbl, symbols):
    mass = r.expr(tbl["mass"], f"{key}.mass", symbols) if "mass" in tbl else sp.Integer(0)
    inertia = r.expr(tbl["inertia"], f"{key}.inertia", symbols) if "inertia" in tbl else sp.Integer(0)
    com = r.vec(tbl["com"], f"{key}.com", symbols) if "com" in tbl else (sp.Integer(0), sp.Integer(0))
    return Link(mass, inertia, com)


def parse_joint(r, jk, j, symbols):
    """The limits and the link of one joint table (None when it gives none of them)."""
    if not any(k in j for k in JOINT_KEYS):
        return None
    lim = JointLimits()
    if "limits" in j:
        lim.position = _pair(r, j["limits"], f"{jk}.limits", symbols, symmetric=False)
    if "vmax" in j:
        lim.vmax = r.expr(j["vmax"], f"{jk}.vmax", symbols)
    if "amax" in j:
        lim.amax = r.expr(j["amax"], f"{jk}.amax", symbols)
    if "tmax" in j:
        lim.torque = _pair(r, j["tmax"], f"{jk}.tmax", symbols, symmetric=True)
    if any(k in j for k in ("mass", "inertia", "com")):
        lim.link = _link(r, jk, j, symbols)
    return lim


def parse_payload(r, key, a, symbols):
    """An arm's `payload = { mass, inertia, com }`: rigid in the last joint's frame (None if absent)."""
    if "payload" not in a:
        return None
    p = a["payload"]
    if not isinstance(p, dict):
        r.fail(f"{key}.payload", "expected a table { mass, inertia, com }")
    r.known(p, f"{key}.payload", {"mass", "inertia", "com"})
    if "mass" not in p:
        r.fail(f"{key}.payload.mass", "missing: a payload has a mass")
    return _link(r, f"{key}.payload", p, symbols)


def _num(r, e, subs, key, label):
    try:
        v = float(sp.N(as_expr(e).xreplace(subs), 17))
    except (TypeError, ValueError):
        r.fail(key, f"not a finite real number with the {label}")
    if not math.isfinite(v):
        r.fail(key, f"not a finite real number with the {label}")
    return v


def _check_link(r, link, key, subs, label, massive):
    m = _num(r, link.mass, subs, f"{key}.mass", label)
    if m < 0 or (massive and m == 0):
        r.fail(
            f"{key}.mass", f"the mass must be {'positive' if massive else 'at least 0'}; it is {m:g} with the {label}"
        )
    i = _num(r, link.inertia, subs, f"{key}.inertia", label)
    if i < 0:
        r.fail(f"{key}.inertia", f"the moment of inertia must be at least 0; it is {i:g} with the {label}")
    for k, c in enumerate(link.com):
        _num(r, c, subs, f"{key}.com[{k}]", label)


def _check_joint(r, lim, jk, subs, label):
    if lim.position is not None:
        lo, hi = (_num(r, e, subs, f"{jk}.limits[{k}]", label) for k, e in enumerate(lim.position))
        if not lo < hi:
            r.fail(f"{jk}.limits", f"expected lo < hi with the {label}, got [{lo:.6g}, {hi:.6g}]")
    for what, e in (("vmax", lim.vmax), ("amax", lim.amax)):
        v = None if e is None else _num(r, e, subs, f"{jk}.{what}", label)
        if v is not None and not v > 0:
            r.fail(f"{jk}.{what}", f"must be positive; it is {v:g} with the {label}")
    if lim.torque is not None:
        lo, hi = (_num(r, e, subs, f"{jk}.tmax", label) for e in lim.torque)
        if not lo < hi:
            r.fail(f"{jk}.tmax", f"expected a positive bound or lo < hi with the {label}, got [{lo:.6g}, {hi:.6g}]")
    if lim.link is not None:
        _check_link(r, lim.link, jk, subs, label, massive=False)


def check(r, sc, param_sets):
    """Each limit and link value is a finite real number that makes sense, with the defaults and
    with every case's parameters (param_sets: scene._param_sets)."""
    for label, subs, ci in param_sets:
        for i, a in enumerate(sc.arms):
            for k, jt in enumerate(a.joints):
                lim = getattr(jt, "limits", None)
                if lim is not None:
                    key = f"arm[{i}].joints[{k}]" if ci is None else f"case[{ci}].parameters"
                    _check_joint(r, lim, key, subs, label)
            if getattr(a, "payload", None) is not None:
                key = f"arm[{i}].payload" if ci is None else f"case[{ci}].parameters"
                _check_link(r, a.payload, key, subs, label, massive=True)


def has_limits(sc):
    return any(getattr(j, "limits", None) is not None for a in sc.arms for j in a.joints) or any(
        getattr(a, "payload", None) is not None for a in sc.arms
    )


def has_torque(sc):
    return any(
        getattr(j, "limits", None) is not None and j.limits.torque is not None for a in sc.arms for j in a.joints
    )
