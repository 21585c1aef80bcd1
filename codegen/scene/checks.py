"""The checks of a scene's values with the default (and each case's) parameters: finite real
coordinates, a positive mass and inertia, friction angles in [0, pi/2), fixed contacts on their
edges, and each case inside the range (codegen/scene/scene.py runs them after parsing)."""

import math

import sympy as sp

from . import limits
from . import numeric


# -- checks with the default (and each case's) parameter values ---------------------------


def _classify_params(sc):
    """Parameters that alone are the mass, inertia, a friction angle, the bound or a box length get
    runtime checks."""
    kinds = {}
    for e, k in [(sc.mass, "mass"), (sc.inertia, "inertia"), (sc.sdd_bound, "bound")] + [
        (c.friction, "friction") for c in sc.contacts
    ]:
        if isinstance(e, sp.Symbol):
            kinds[e.name] = k
    for p in sc.params:
        if sc.symbols[p.name].is_positive and p.name not in kinds:
            kinds[p.name] = "positive"
        p.kind = kinds.get(p.name, "")


def _value(r, e, subs, key, label):
    if r.budget is not None:
        r.budget.at(key)
    v = numeric.value(e, subs)  # bounded precision (numeric.py)
    if not (math.isfinite(v.real) and math.isfinite(v.imag)) or abs(v.imag) > 1e-12 * max(1.0, abs(v.real)):
        r.fail(key, f"{_short(e)} is not a finite real number with the {label}")
    return v.real


def _short(e):
    t = sp.sstr(e)
    return t if len(t) <= 60 else t[:57] + "..."


def _param_sets(r, sc):
    """(label, substitution) for the defaults and for each case (its overrides evaluated with the defaults)."""
    base = {sc.symbols[p.name]: p.default for p in sc.params}
    sets = [("default parameters", base, None)]
    for i, c in enumerate(sc.cases):
        sub = dict(base)
        for k, v in c.parameters.items():
            sub[sc.symbols[k]] = _value(r, v, base, f"case[{i}].parameters.{k}", "default parameters")
            if sc.symbols[k].is_positive and sub[sc.symbols[k]] <= 0:
                r.fail(f"case[{i}].parameters.{k}", f"the parameter is positive; it is {sub[sc.symbols[k]]:g}")
        sets.append((f"parameters of case {c.name}", sub, i))
    return sets


def _check_values(r, sc, ob):
    """Every coordinate is a finite real number, mass, inertia, friction angles and Theta make sense,
    fixed contacts' points lie on their edges, and each case starts and ends inside the range: with the
    defaults and with every case's parameters."""
    ikey = "object.inertia" if "inertia" in ob else "object.box"
    for label, subs, ci in _param_sets(r, sc):
        where = (lambda k: k) if ci is None else (lambda k, ci=ci: f"case[{ci}].parameters")
        m = _value(r, sc.mass, subs, where("object.mass"), label)
        if m <= 0:
            r.fail(where("object.mass"), f"the mass must be positive; it is {m:g} with the {label}")
        inertia = _value(r, sc.inertia, subs, where(ikey), label)
        if inertia <= 0:
            r.fail(where(ikey), f"the moment of inertia must be positive; it is {inertia:g} with the {label}")
        for k, c in enumerate(sc.contacts):
            a = _value(r, c.friction, subs, where(f"contact[{k}].friction"), label)
            if not (0 <= a < math.pi / 2):
                r.fail(
                    where(f"contact[{k}].friction"),
                    f"a friction angle (rad) must be in [0, pi/2); it is {a:g} with the {label}",
                )
        t = _value(r, sc.sdd_bound, subs, where("path.sdd_bound"), label)
        if t <= 0:
            r.fail(where("path.sdd_bound"), f"Theta must be positive; it is {t:g} with the {label}")
        lo = _value(r, sc.s_range[0], subs, where("path.range[0]"), label)
        hi = _value(r, sc.s_range[1], subs, where("path.range[1]"), label)
        if not lo < hi:
            r.fail(where("path.range"), f"expected start < end with the {label}, got [{lo:.6g}, {hi:.6g}]")
        _check_geometry(r, sc, subs, label, where)
        if ci is not None:
            _check_case_states(r, sc, ci, subs, label, lo, hi)
    _check_object_edges(r, sc)
    limits.check(r, sc, _param_sets(r, sc))


def _check_geometry(r, sc, subs, label, where):
    for body, pts in [("object", sc.object_points), ("environment", sc.env_points)] + [
        (a.name, a.points) for a in sc.arms
    ]:
        key = {"object": "object.points", "environment": "environment.points"}.get(body)
        if key is None:
            key = f"arm[{[a.name for a in sc.arms].index(body)}].points"
        for pn, p in pts.items():
            for i, e in enumerate(p):
                _value(r, e, subs, where(f"{key}.{pn}[{i}]"), label)
    for i, a in enumerate(sc.arms):
        for j, e in enumerate(a.base):
            _value(r, e, subs, where(f"arm[{i}].base[{j}]"), label)
        for k, jt in enumerate(a.joints):
            for what in ("offset", "axis"):
                for j, e in enumerate(getattr(jt, what)):
                    _value(r, e, subs, where(f"arm[{i}].joints[{k}].{what}[{j}]"), label)
            ax = [_value(r, e, subs, where(f"arm[{i}].joints[{k}].axis"), label) for e in jt.axis]
            if jt.type == "prismatic" and math.hypot(*ax) == 0:
                r.fail(where(f"arm[{i}].joints[{k}].axis"), f"a prismatic joint's axis is zero with the {label}")
    for j, e in enumerate(sc.gravity):
        _value(r, e, subs, where(f"environment.gravity[{j}]"), label)
    for (body, en), ed in sc.edges.items():
        key = f"{body}.edges.{en}"
        n = [numeric.real(c, subs) for c in ed.normal]
        if not all(math.isfinite(v) for v in n):
            r.fail(where(key), f"the edge has zero length (or its normal is zero) with the {label}")
    for k, c in enumerate(sc.contacts):
        if c.mode != "fixed":
            continue
        ed = sc.edges[(c.edge_body, c.edge)]
        p = [numeric.real(e, subs) for e in sc.points_of(c.edge_body)[c.at]]
        a = [numeric.real(e, subs) for e in ed.a]
        n = [numeric.real(e, subs) for e in ed.normal]
        scale = 1.0 + max(abs(v) for v in p + a)
        off = (p[0] - a[0]) * n[0] + (p[1] - a[1]) * n[1]
        if abs(off) > 1e-9 * scale:
            r.fail(
                where(f"contact[{k}].at"),
                f"{c.edge_body}.{c.at} is {off:.3g} off the line of edge "
                f"{c.edge_body}.{c.edge} with the {label}: the point a fixed contact stays on must lie on "
                "its edge",
            )
        if ed.is_segment:
            b = [numeric.real(e, subs) for e in ed.b]
            d = [b[0] - a[0], b[1] - a[1]]
            t = ((p[0] - a[0]) * d[0] + (p[1] - a[1]) * d[1]) / (d[0] ** 2 + d[1] ** 2)
            if not (-1e-9 <= t <= 1 + 1e-9):
                r.fail(
                    where(f"contact[{k}].at"),
                    f"{c.edge_body}.{c.at} lies on the line of edge "
                    f"{c.edge_body}.{c.edge} but outside the segment with the {label}",
                )


def _check_case_states(r, sc, ci, subs, label, lo, hi):
    c = sc.cases[ci]
    tol = 1e-12 * max(1.0, abs(lo), abs(hi))
    ends = []
    for what, state in (("start", c.start), ("goal", c.goal)):
        key = f"case[{ci}].{what}"
        s = _value(r, state[0], subs, f"{key}[0]", label)
        sd = _value(r, state[1], subs, f"{key}[1]", label)
        if not (lo - tol <= s <= hi + tol):
            r.fail(f"{key}[0]", f"s = {s:.6g} is outside the path's range [{lo:.6g}, {hi:.6g}] with the {label}")
        if abs(sd) > 1e6:
            r.fail(f"{key}[1]", f"s_dot = {sd:g} is not a plausible speed")
        ends.append((s, sd))
    _check_case_apart(r, c, ci, ends, tol)


def _check_case_apart(r, c, ci, ends, tol):
    """A case is a motion from its start to a goal apart from it, reached moving towards it or at
    rest: cc_plan refuses anything else (BAD_ARG), so such a case is refused here rather than
    planned as a zero-length plan."""
    (s0, _), (s1, sd1) = ends
    if abs(s1 - s0) <= tol:
        r.fail(
            f"case[{ci}].goal",
            f"case {c.name}: start equals goal (s = {s0:.9g}): a case moves "
            "the object along the path; give a goal apart from the start",
        )
    elif (s1 - s0) * sd1 < 0:
        r.fail(
            f"case[{ci}].goal[1]",
            f"case {c.name}: the goal's s_dot = {sd1:g} points away from the start "
            f"(s = {s0:.6g} -> {s1:.6g}): the goal is reached moving towards it or at rest",
        )


def _check_object_edges(r, sc):
    """Object edges must face away from the centre of mass (catches reversed point order)."""
    subs = {sc.symbols[p.name]: p.default for p in sc.params}
    for (body, name), e in sc.edges.items():
        if body != "object":
            continue
        ax, ay = (numeric.real(c, subs) for c in e.a)
        nx, ny = (numeric.real(c, subs) for c in e.normal)
        if nx * ax + ny * ay <= 0:
            r.fail(
                f"object.edges.{name}",
                "its outward normal (on the right of first -> second) points "
                "towards the centre of mass: list its two points the other way round",
            )


# -- [uncertainty] (docs/scene-format.md, docs/robust.md) ---------------------------------
