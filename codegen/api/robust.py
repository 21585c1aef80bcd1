"""Robust s'' bounds over a parameter box (docs/robust.md).

    import contactgen
    sc = contactgen.build("scenes/paper_pr.toml")
    box = {"friction_A": "x[0.8, 1.2]", "friction_B": "x[0.8, 1.2]", "friction_C": "x[0.8, 1.2]",
           "m": "x[0.9, 1.1]", "w": "+-0.001", "l": "+-0.001", "h": "+-0.001", "d": "+-0.001"}
    rb = sc.robust(box, params=sc.case(0).params)     # the box's corners, prepared
    b = rb.bounds(s, s_dot)                            # Bounds, as Scene.bounds
    plan = sc.plan(0.7, math.pi / 2, robust=rb)        # cc_plan with cc_robust_bounds

A box entry is a parameter field's name or friction_<contact>, with an interval:
"x[a, b]" (relative: the nominal value times a..b; for friction the coefficient mu = tan(angle)),
"+-e" (absolute: nominal - e .. nominal + e) or [lo, hi] (absolute values; for friction mu values).
The robust set is the intersection (runtime/cc_robust.c) of the admissible sets of the box's
corners, reduced where a parameter provably takes its worst case at one end (docs/robust.md):
a fixed contact's friction at its lower end, and the mass left out where the bounds do not depend
on it (inertia from the object's box, no least or greatest normal force).
"""

from __future__ import annotations

import itertools
import math
import os
import re
import tomllib
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..scene.uncertainty import BoxError, interval  # noqa: F401 (contactgen.api.robust.BoxError)


def scene_facts(toml_path):
    """What the reductions need from the scene file: {contact: (mode, friction expression)}, the
    object's mass expression, whether its inertia is derived from its box (proportional to the mass)."""
    with open(toml_path, "rb") as f:
        data = tomllib.load(f)
    contacts = {c["name"]: (c["mode"], str(c["friction"]).strip()) for c in data["contact"]}
    ob = data["object"]
    mass = str(ob.get("mass", "")).strip()
    # the expressions other than the contacts' friction and the object's mass: a parameter used there
    # too changes more than its friction (or mass) when the box moves it
    rest = dict(data)
    rest.pop("parameters", None)
    rest.pop("uncertainty", None)
    rest["contact"] = [{k: v for k, v in c.items() if k != "friction"} for c in data["contact"]]
    rest["object"] = {k: v for k, v in ob.items() if k != "mass"}
    rest.pop("case", None)
    text = " ".join(_strings(rest))
    return {
        "contacts": contacts,
        "mass": mass,
        "inertia_from_box": "inertia" not in ob and "box" in ob,
        "box": dict(data.get("uncertainty", {})),
        "elsewhere": {n for n in data.get("parameters", {}) if re.search(rf"\b{re.escape(n)}\b", text)},
    }


def _strings(v):
    """Every string in a TOML value (tables, arrays)."""
    if isinstance(v, str):
        yield v
    elif isinstance(v, dict):
        for x in v.values():
            yield from _strings(x)
    elif isinstance(v, list):
        for x in v:
            yield from _strings(x)


def axes(box, nominal, facts, reduce=True):
    """[(key, values)] per box axis: the ends to take (one where a reduction applies)."""
    fmin = any(v > 0 for k, v in nominal.items() if k.startswith("margin_fmin_"))
    fmax = 0 < nominal.get("margin_fmax", 0.0) < math.inf
    out = []
    for key, spec in box.items():
        if key.startswith("friction_"):
            c = key[len("friction_") :]
            if c not in facts["contacts"]:
                raise BoxError(key, f"no contact {c!r} (contacts: {', '.join(facts['contacts'])})")
            mode, expr = facts["contacts"][c]
            if expr not in nominal:
                raise BoxError(
                    key, f"contact {c}'s friction {expr!r} is not one parameter; put the interval on its parameters"
                )
            if expr in facts.get("elsewhere", ()) or expr in box:
                raise BoxError(
                    key,
                    f"contact {c}'s friction parameter {expr!r} is also used elsewhere "
                    "(in the scene or the box): put the interval on it",
                )
            lo, hi = interval(key, spec, math.tan(nominal[expr]))
            if lo <= 0:
                raise BoxError(key, "friction coefficients must be positive")
            # a fixed contact's cone grows with mu: its admissible set too (docs/robust.md, R1)
            out.append((key, (lo,) if reduce and mode == "fixed" else (lo, hi)))
        elif key in nominal and not key.startswith("margin_"):
            lo, hi = interval(key, spec, nominal[key])
            alone = key == facts["mass"] and facts["inertia_from_box"] and key not in facts.get("elsewhere", ())
            if reduce and alone and not (fmin or fmax):
                out.append((key, (nominal[key],)))  # R2: the bounds do not depend on the mass
            elif reduce and alone and fmin != fmax:
                out.append((key, (lo,) if fmin else (hi,)))  # R3: monotone with one force limit
            else:
                out.append((key, (lo, hi) if lo != hi else (lo,)))
        else:
            raise BoxError(key, "not a parameter field or friction_<contact>")
    return out


def corner_values(box, nominal, facts, reduce=True, extra=()):
    """The parameter dicts of the box's corners (after the reductions), then the extra points
    (dicts of box values, the rest nominal)."""
    ax = axes(box, nominal, facts, reduce)
    out = []
    for combo in itertools.product(*[v for _, v in ax]):
        out.append(realize(dict(zip([k for k, _ in ax], combo)), nominal, facts))
    for e in extra:
        out.append(realize(dict(e), nominal, facts))
    return out


def realize(point, nominal, facts):
    """A parameter dict for a box point {key: value} (friction_<c>: mu): a contact's friction
    through its parameter (raised to the greatest angle asked for) and margin_delta_<c> (the rest)."""
    vals = dict(nominal)
    for k, v in point.items():
        if not k.startswith("friction_"):
            vals[k] = float(v)
    groups: dict[str, list[str]] = {}
    for c, (_, expr) in facts["contacts"].items():
        groups.setdefault(expr, []).append(c)
    for expr, cs in groups.items():
        if not any(f"friction_{c}" in point for c in cs):
            continue
        a0 = nominal[expr]
        target = {c: math.atan(point[f"friction_{c}"]) if f"friction_{c}" in point else a0 for c in cs}
        top = max(target.values())
        vals[expr] = top
        for c in cs:
            vals[f"margin_delta_{c}"] = nominal.get(f"margin_delta_{c}", 0.0) + (top - target[c])
    return vals


class Robust:
    """K prepared parameter sets and the cc_robust_ctx over them (keeps every buffer alive)."""

    def __init__(self, scene: Any, sets: Sequence[Mapping[str, float]], mode: str | int) -> None:
        ffi, N = scene.ffi, scene.name
        self.scene, self.values, self.K = scene, sets, len(sets)
        self.mode = scene._mode(mode)
        self.params = [scene.params(**v) for v in sets]
        self.pp = ffi.new(f"{N}_prepared[]", self.K)
        self.pctx = ffi.new(f"{N}_cc_pctx[]", self.K)
        self.ptrs = ffi.new("void *[]", self.K)
        lo, hi = -math.inf, math.inf
        for k, p in enumerate(self.params):
            st = scene.fn("prepare")(p, self.pp + k)
            if st != 0:
                raise scene._status_error(f"{N}_prepare (robust set {k}: {_diff(sets[k], scene)})", st, p)
            self.pctx[k].pp, self.pctx[k].mode = self.pp + k, self.mode
            self.ptrs[k] = self.pctx + k
            a, b = scene.range(p)
            lo, hi = max(lo, a), min(hi, b)
        self.s_range = (lo, hi)
        self.ctx = ffi.new("cc_robust_ctx *")
        self.ctx.fn, self.ctx.ctx, self.ctx.n_sets = scene.fn("cc_bounds_prepared"), self.ptrs, self.K

    def bounds(self, s: ArrayLike, s_dot: ArrayLike, check: bool = True) -> Any:
        """The robust admissible s'' at each (s, s_dot): Bounds as Scene.bounds (status OK or
        INFEASIBLE; another raises StatusError with check)."""
        from .api import Bounds, StatusError

        sc = self.scene
        shape, (s_, sd_) = sc._in(s, s_dot)
        N, K = s_.size, sc.sizes["MAX_INTERVALS"]
        st, n = np.empty(N, dtype=np.intc), np.empty(N, dtype=np.intc)
        lohi = np.full(N * K * 2, np.nan, dtype=sc.dtype)
        r = sc.lib.cc_robust_bounds_vec(
            self.ctx,
            N,
            sc._ptr(s_),
            sc._ptr(sd_),
            sc._ptr(st, "int"),
            sc._ptr(n, "int"),
            sc.ffi.cast(f"{sc.real} (*)[2]", sc._ptr(lohi)),
        )
        if r != 0:
            raise StatusError("cc_robust_bounds_vec", r)
        if check:
            sc._raise_first("robust bounds", st, (0, 1))
        a = lohi.reshape(N, K, 2)
        mask = np.arange(K)[None, :] >= n[:, None]
        lo, hi = np.where(mask, np.nan, a[..., 0]), np.where(mask, np.nan, a[..., 1])
        return Bounds(lo.reshape(shape + (K,)), hi.reshape(shape + (K,)), n.reshape(shape), st.reshape(shape))


def _diff(vals, scene):
    d = scene.param_dict()
    return ", ".join(f"{k}={v:.6g}" for k, v in vals.items() if d.get(k) != v) or "nominal"


def robust(
    scene: Any,
    box: Mapping[str, Any] | None = None,
    params: Any = None,
    mode: str | int = "consistent",
    reduce: bool = True,
    extra: Sequence[Any] = (),
    scene_file: str | os.PathLike[str] | None = None,
) -> Robust:
    """Robust bounds of a scene over a box (module docstring; None: the scene file's [uncertainty]
    table) around params: a Robust with .bounds and .s_range, for Scene.plan(robust=...)."""
    src = scene_file or getattr(scene, "scene_file", None)
    if src is None:
        raise BoxError(
            "scene_file",
            "the scene's file is needed (scene_file=...): the reductions and friction per contact read its contacts",
        )
    facts = scene_facts(src)
    nominal = scene.param_dict(params)
    box = facts["box"] if box is None else box
    if not box:
        raise BoxError("box", "empty: give a box, or an [uncertainty] table in the scene file")
    return Robust(scene, corner_values(box, nominal, facts, reduce, extra), mode)
