"""Scene files (TOML) -> validated plain data.

The format is documented in docs/scene-format.md. A scene file is data, never
code: expression strings go through the whitelist parser of codegen/scene/expr.py,
free text is checked so that it cannot leave a C comment, names are checked
against everything they could collide with in C and in the derivation, and
sizes are bounded. Every mistake raises SceneError naming the file, the key and
what was expected; nothing here lets a Python traceback reach a user.
"""

import os
import stat
import tomllib
from pathlib import Path

import sympy as sp

from .. import budget as budgets
from . import free_arm
from . import limits
from . import names as name_rules
from . import waypoints as waypoints_mod
from ..errors import SceneError
from .checks import _check_values, _classify_params, _param_sets  # noqa: F401 (scene._param_sets)
from .data import (  # noqa: F401 (a scene's data and limits: scene.S, scene.Scene, scene.MARGIN_PREFIX, ...)
    Arm,
    C_KEYWORDS,
    Case,
    Contact,
    DERIVATION_NAMES,
    Edge,
    Joint,
    MARGIN_PREFIX,
    MAX_FILE_BYTES,
    MAX_ITEMS,
    MAX_NAME,
    MAX_TEXT,
    MODES,
    NAME_RE,
    OBJECT_COORDS,
    Param,
    S,
    SCENE_NAME_RE,
    Scene,
    Vec2,
    _BAD_TEXT,
    _Reader,
    _check_text,
    _kind,
)
from .uncertainty import _parse_uncertainty


def _reserved_why(name, scene_name):
    """Why `name` cannot name a parameter or joint, or None (codegen/scene/names.py)."""
    return name_rules.reserved_why(name, scene_name)


# -- the file -------------------------------------------------------------------------


def load(path, budget=None):
    """Read and validate a scene file under `budget` (budget.Budget or seconds; default
    budget.DEFAULT_SECONDS). Raises SceneError on any mistake."""
    return parse_bytes(read_bytes(path), path, budget)


def read_bytes(path):
    """The bytes of a scene file; SceneError naming the file when it is not a readable regular file
    of at most MAX_FILE_BYTES."""
    path = Path(path)
    try:
        st = os.stat(path)
    except OSError as exc:
        raise SceneError(path, "", f"cannot read the file: {exc.strerror}") from None
    if stat.S_ISDIR(st.st_mode):
        raise SceneError(path, "", "is a directory, not a scene file")
    if not stat.S_ISREG(st.st_mode):
        raise SceneError(path, "", "not a regular file (a device, pipe or socket is not a scene file)")
    if st.st_size > MAX_FILE_BYTES:
        raise SceneError(path, "", f"larger than {MAX_FILE_BYTES // 1024} KiB: not a scene file")
    try:
        with open(path, "rb") as fh:
            raw = fh.read(MAX_FILE_BYTES + 1)
    except OSError as exc:
        raise SceneError(path, "", f"cannot read the file: {exc.strerror}") from None
    if len(raw) > MAX_FILE_BYTES:
        raise SceneError(path, "", f"larger than {MAX_FILE_BYTES // 1024} KiB: not a scene file")
    return raw


def parse_bytes(raw, path="<scene>", budget=None):
    """Validate a scene file's bytes (UTF-8 TOML); SceneError naming `path` and the key on any mistake
    (under `budget`, as load)."""
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        raise SceneError(path, "", "not UTF-8 text") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SceneError(path, "", f"not valid TOML: {exc}") from None
    except RecursionError:
        raise SceneError(path, "", "not a scene file: arrays or tables nested too deeply") from None
    except (ValueError, OverflowError) as exc:  # e.g. an integer beyond Python's digit limit
        raise SceneError(path, "", f"not valid TOML: {str(exc).splitlines()[0][:120]}") from None
    return parse(data, path, budget)


def parse(data, path="<scene>", budget=None):
    """Validate the TOML data of a scene, section by section (under `budget`, as load)."""
    bud = budgets.ensure(budget, path)
    with bud.running("reading the scene", ""):
        return _parse(_Reader(path, bud), data, path)


def _parse_edges(r, ob, env, bodies, ex):
    """[object.edges] and [environment.edges]: (body, name) -> Edge."""
    edges = {}
    for body, tbl, key in (("object", ob, "object.edges"), ("environment", env, "environment.edges")):
        for en, ev in r.table(tbl, key, required=False).items():
            r.name(en, f"{key}.{en}", "an edge's name")
            edges[(body, en)] = _edge(r, f"{key}.{en}", body, en, ev, bodies[body], ex)
    return edges


def _parse(r, data, path):
    r.known(data, "", {"scene", "parameters", "object", "environment", "arm", "contact", "path", "case", "uncertainty"})
    data, free = free_arm.lower(r, data)  # a free arm: no [[contact]], no [object]
    name, title = _parse_scene_table(r, data)
    params, symbols = _parse_parameters(r, data, name)

    def ex(v, key, allow_s=False):
        return r.expr(v, key, symbols, allow_s)

    ob = r.table(data, "object")
    mass, inertia, obj_points = _parse_object(r, ob, ex)
    env = r.table(data, "environment", required=False)
    r.known(env, "environment", {"points", "edges", "gravity"})
    env_points = _points(r, env, "environment.points", ex)
    gravity = r.vec(env.get("gravity", [0, -9.81]), "environment.gravity", symbols)
    arms = _parse_arms(r, data, symbols, ex, name)

    bodies = {"object": obj_points, "environment": env_points}
    bodies.update({a.name: a.points for a in arms})
    edges = _parse_edges(r, ob, env, bodies, ex)
    contacts = _parse_contacts(r, data, bodies, edges, arms, ex, free)

    pa = r.table(data, "path")
    wp = waypoints_mod.parse(r, pa, params, symbols, Param)  # its fields join the parameters
    s_coord, s_range, sdd_bound, given, branches = _parse_path(r, pa, arms, symbols, ex, wp)
    cases = _parse_cases(r, data, symbols, ex)

    sc = Scene(
        str(path),
        name,
        title,
        params,
        symbols,
        mass,
        inertia,
        gravity,
        obj_points,
        env_points,
        edges,
        arms,
        contacts,
        s_coord,
        s_range,
        sdd_bound,
        given,
        branches,
        cases,
    )
    _classify_params(sc)
    _check_values(r, sc, ob)
    sc.uncertainty = _parse_uncertainty(r, data, sc)
    sc.ik, sc.ik_centre = _parse_ik(r, pa, arms)
    sc.waypoints = wp
    sc.pose = pa.get("pose", "closed")
    sc.free_arm = free
    if sc.pose not in ("closed", "numeric"):
        r.fail("path.pose", 'expected "closed" (closed forms where they exist) or "numeric"')
    return sc


# -- the sections ---------------------------------------------------------------------


def _parse_scene_table(r, data):
    sc = r.table(data, "scene")
    r.known(sc, "scene", {"name", "title"})
    name = r.string(sc, "scene.name")
    if SCENE_NAME_RE.fullmatch(name) is None:
        r.fail("scene.name", f"{name[:40]!r}: expected lower-case letters, digits and _ (a C prefix)")
    if len(name) > MAX_NAME - 8:
        r.fail("scene.name", f"at most {MAX_NAME - 8} characters (it prefixes every C name and file)")
    why = name_rules.scene_name_why(name)
    if why:
        r.fail("scene.name", f"{name!r} cannot name a scene (the prefix of its C names): it is {why}")
    title = r.text(sc, "scene.title", default=name)
    return name, title


def _box_lengths(data):
    """Parameter names the box gives alone as its half-length or half-width: lengths, declared positive."""
    ob = data.get("object")
    box = ob.get("box") if isinstance(ob, dict) else None
    if not isinstance(box, dict):
        return set()
    return {
        v.strip()
        for v in (box.get("half_length"), box.get("half_width"))
        if isinstance(v, str) and NAME_RE.fullmatch(v.strip())
    }


def _parse_parameters(r, data, scene_name):
    params, symbols = [], {}
    lengths = _box_lengths(data)
    for pname, pv in r.table(data, "parameters").items():
        key = f"parameters.{pname}"
        r.name(pname, key, "a parameter's name")
        why = _reserved_why(pname, scene_name)
        if why:
            r.fail(key, f"{pname!r} cannot be a parameter name: it is {why}")
        doc, positive = "", pname in lengths
        if isinstance(pv, dict):
            r.known(pv, key, {"value", "doc", "positive"})
            doc = r.text(pv, f"{key}.doc")
            if "value" not in pv:
                r.fail(f"{key}.value", "missing: expected a number")
            value = r.number(pv["value"], f"{key}.value")
            if "positive" in pv:
                if not isinstance(pv["positive"], bool):
                    r.fail(f"{key}.positive", f"expected true or false, got {_kind(pv['positive'])}")
                if pname in lengths and not pv["positive"]:
                    r.fail(f"{key}.positive", "the box's half-length and half-width are lengths: positive")
                positive = pv["positive"]
        else:
            if isinstance(pv, bool) or not isinstance(pv, (int, float)):
                r.fail(key, "expected a finite number (or a table with value and doc)")
            value = r.number(pv, key)
        if positive and value <= 0:
            what = "a length (the box's half-length or half-width)" if pname in lengths else "declared positive"
            r.fail(key, f"{what}: the value must be positive; it is {value:g}")
        params.append(Param(pname, value, doc, ""))
        # positive parameters are declared so to SymPy (no |l| in the output) and checked at runtime
        symbols[pname] = sp.Symbol(pname, positive=True) if positive else sp.Symbol(pname, real=True)
    if not params:
        r.fail("parameters", "expected at least one parameter")
    return params, symbols


def _parse_object(r, ob, ex):
    r.known(ob, "object", {"mass", "inertia", "box", "points", "edges"})
    if "mass" not in ob:
        r.fail("object.mass", "missing: expected a number or an expression of the parameters")
    mass = ex(ob["mass"], "object.mass")
    if "inertia" in ob and "box" in ob:
        r.fail("object.inertia", "give either inertia or box, not both")
    if "inertia" in ob:
        inertia = ex(ob["inertia"], "object.inertia")
    elif "box" in ob:
        box = r.table(ob, "object.box")
        r.known(box, "object.box", {"half_length", "half_width"})
        for k in ("half_length", "half_width"):
            if k not in box:
                r.fail(f"object.box.{k}", "missing: expected a number or expression")
        hl = ex(box["half_length"], "object.box.half_length")
        hw = ex(box["half_width"], "object.box.half_width")
        inertia = mass * (hl**2 + hw**2) / 3  # rectangle 2hl x 2hw about its centre
    else:
        r.fail("object.inertia", "missing: give inertia (about the centre of mass) or box")
    return mass, inertia, _points(r, ob, "object.points", ex)


def _parse_arms(r, data, symbols, ex, scene_name):
    arms, seen_joints = [], set()
    for i, a in enumerate(r.array(data, "arm")):
        key = f"arm[{i}]"
        if not isinstance(a, dict):
            r.fail(key, "expected a table")
        r.known(a, key, {"name", "base", "joints", "points"} | limits.ARM_KEYS)
        aname = r.name(r.string(a, f"{key}.name"), f"{key}.name", "an arm's name")
        if aname in ("object", "environment"):
            r.fail(f"{key}.name", f"{aname!r} is a body of every scene: it cannot name an arm")
        if any(x.name == aname for x in arms):
            r.fail(f"{key}.name", f"arm {aname!r} defined twice")
        base = r.vec(a.get("base", [0, 0, 0]), f"{key}.base", symbols, n=3)
        jl = a.get("joints")
        if not isinstance(jl, list) or not jl:
            r.fail(f"{key}.joints", "expected a non-empty array of joint tables")
        if len(jl) > MAX_ITEMS:
            r.fail(f"{key}.joints", f"more than {MAX_ITEMS} joints")
        joints = []
        for k, j in enumerate(jl):
            joints.append(_parse_joint(r, f"{key}.joints[{k}]", j, symbols, seen_joints, scene_name))
        arms.append(
            Arm(aname, base, joints, _points(r, a, f"{key}.points", ex), limits.parse_payload(r, key, a, symbols))
        )
    return arms


def _parse_joint(r, jk, j, symbols, seen_joints, scene_name):
    if not isinstance(j, dict):
        r.fail(jk, "expected a table")
    r.known(j, jk, {"name", "type", "offset", "axis"} | limits.JOINT_KEYS)
    jn = r.name(r.string(j, f"{jk}.name"), f"{jk}.name", "a joint's name")
    why = _reserved_why(jn, scene_name)
    if why:
        r.fail(f"{jk}.name", f"{jn!r} cannot name a joint: it is {why}")
    if jn in symbols or jn in seen_joints:
        r.fail(f"{jk}.name", f"{jn!r} is used twice (as a parameter or a joint)")
    seen_joints.add(jn)
    jt = r.string(j, f"{jk}.type")
    if jt not in ("prismatic", "revolute"):
        r.fail(f"{jk}.type", f'{jt[:20]!r}: expected "prismatic" or "revolute"')
    if jt == "revolute" and "axis" in j:
        r.fail(f"{jk}.axis", "a revolute joint of a planar arm has no axis to give")
    off = r.vec(j.get("offset", [0, 0]), f"{jk}.offset", symbols)
    axis = r.vec(j.get("axis", [1, 0]), f"{jk}.axis", symbols)
    return Joint(jn, jt, off, axis, limits.parse_joint(r, jk, j, symbols))


def _parse_contacts(r, data, bodies, edges, arms, ex, free=False):
    contacts = []
    cl = r.array(data, "contact")
    if not cl:
        r.fail("contact", "missing: expected an array of tables [[contact]]")
    for i, c in enumerate(cl):
        key = f"contact[{i}]"
        if not isinstance(c, dict):
            r.fail(key, "expected a table")
        r.known(c, key, {"name", "point", "edge", "mode", "friction", "at"})
        cn = r.name(r.string(c, f"{key}.name"), f"{key}.name", "a contact's name")
        if any(x.name == cn for x in contacts):
            r.fail(f"{key}.name", f"{cn!r}: expected a unique name (contact {cn} is defined twice)")
        pb, pn = _ref(r, c, f"{key}.point", bodies, "point")
        eb, en = _ref(r, c, f"{key}.edge", bodies, "edge")
        if (eb, en) not in edges:
            have = ", ".join(f"{b}.{n}" for b, n in sorted(edges)) or "none"
            r.fail(f"{key}.edge", f"no edge {eb}.{en}; edges defined: {have}")
        if pb == eb:
            r.fail(key, "a contact is between two different bodies")
        if "object" not in (pb, eb):
            r.fail(key, "every contact must involve the object")
        if eb not in ("object", "environment"):
            r.fail(f"{key}.edge", "edges of arms are not supported yet: the arm's side must be a point")
        mode = r.string(c, f"{key}.mode")
        if mode not in MODES:
            r.fail(f"{key}.mode", f'{mode[:20]!r}: expected "fixed" or "sliding"')
        if "friction" not in c:
            r.fail(f"{key}.friction", "missing: expected the friction angle (rad), a number or expression")
        fr = ex(c["friction"], f"{key}.friction")
        at = None
        if mode == "fixed":
            if "at" not in c:
                r.fail(f"{key}.at", f"missing: a fixed contact needs the point of {eb} that {pb}.{pn} stays on")
            ab, an = _ref(r, c, f"{key}.at", bodies, "point")
            if ab != eb:
                r.fail(f"{key}.at", f"expected a point of {eb} (the body of the edge)")
            at = an
        elif "at" in c:
            r.fail(f"{key}.at", "only a fixed contact has an 'at' point")
        contacts.append(Contact(cn, pb, pn, eb, en, mode, fr, at))
    for i, a in enumerate(arms):
        if not free and not any(a.name in (c.point_body, c.edge_body) for c in contacts):
            r.fail(f"arm[{i}]", f"arm {a.name} touches nothing: every arm needs a contact")
    return contacts


def _parse_ik(r, pa, arms):
    """path.ik ("closed" or "numeric") and path.ik_centre: arm -> {joint: centre} (codegen/derive/numik.py)."""
    ik = pa.get("ik", "closed")
    if ik not in ("closed", "numeric"):
        r.fail("path.ik", 'expected "closed" (closed forms where they exist) or "numeric"')
    centre = {}
    for an, tbl in r.table(pa, "path.ik_centre", required=False).items():
        arm = next((a for a in arms if a.name == an), None)
        if arm is None or not isinstance(tbl, dict):
            r.fail(f"path.ik_centre.{an}", "expected an arm's name = { joint = centre, ... }")
        names = {j.name for j in arm.joints}
        for k, v in tbl.items():
            if k not in names:
                r.fail(f"path.ik_centre.{an}.{k}", f"not a joint of {an}; expected one of {', '.join(sorted(names))}")
        missing = sorted(names - set(tbl))
        if missing:
            r.fail(f"path.ik_centre.{an}", f"missing the centre of {', '.join(missing)}")
        centre[an] = {k: r.number(v, f"path.ik_centre.{an}.{k}") for k, v in tbl.items()}
    return ik, centre


def _parse_path(r, pa, arms, symbols, ex, wp=None):
    r.known(
        pa,
        "path",
        {"s", "range", "sdd_bound", "given", "branch", "ik", "ik_centre", "pose", "waypoints", "max_waypoints"},
    )
    s_coord = pa.get("s")
    if s_coord is not None and s_coord not in OBJECT_COORDS:
        shown = repr(s_coord[:20]) if isinstance(s_coord, str) else _kind(s_coord)
        r.fail("path.s", f"{shown}: expected one of {', '.join(OBJECT_COORDS)} (or omit it and give every coordinate)")
    rng = pa.get("range") if wp is None else list(wp.s_range(symbols))
    if not isinstance(rng, list) or len(rng) != 2:
        r.fail("path.range", "expected [start, end] (numbers or expressions of the parameters)")
    s_range = (ex(rng[0], "path.range[0]"), ex(rng[1], "path.range[1]")) if wp is None else tuple(rng)
    if "sdd_bound" not in pa:
        r.fail("path.sdd_bound", "missing: expected the user bound Theta on |s''| (number or parameter)")
    sdd_bound = ex(pa["sdd_bound"], "path.sdd_bound")
    joints = {j.name for a in arms for j in a.joints}
    coords = set(OBJECT_COORDS) | joints
    given = {}
    for gn, gv in r.table(pa, "path.given", required=False).items():
        if gn not in coords:
            r.fail(f"path.given.{gn}", f"not a coordinate; expected one of {', '.join(sorted(coords))}")
        if gn == s_coord:
            r.fail(f"path.given.{gn}", "this coordinate is the path parameter s itself")
        if wp is not None and gn in wp.coords:
            r.fail(f"path.given.{gn}", "also given by path.waypoints: give it once")
        given[gn] = ex(gv, f"path.given.{gn}", allow_s=True)
    branches = {}
    for an, bv in r.table(pa, "path.branch", required=False).items():
        if an == "object":
            allowed = set(OBJECT_COORDS)
        else:
            arm = next((a for a in arms if a.name == an), None)
            if arm is None:
                names = ", ".join(["object"] + [a.name for a in arms])
                r.fail(f"path.branch.{an}", f"not a body of this scene with coordinates; expected one of {names}")
            allowed = {j.name for j in arm.joints}
        if not isinstance(bv, dict):
            r.fail(f"path.branch.{an}", "expected a table of coordinate = value near the start")
        branches[an] = {}
        for k, v in bv.items():
            if k not in allowed:
                r.fail(
                    f"path.branch.{an}.{k}", f"not a coordinate of {an}; expected one of {', '.join(sorted(allowed))}"
                )
            branches[an][k] = r.number(v, f"path.branch.{an}.{k}")
    return s_coord, s_range, sdd_bound, given, branches


def _parse_cases(r, data, symbols, ex):
    cases = []
    for i, c in enumerate(r.array(data, "case")):
        key = f"case[{i}]"
        if not isinstance(c, dict):
            r.fail(key, "expected a table")
        r.known(c, key, {"name", "doc", "parameters", "start", "goal"})
        cn = r.name(r.string(c, f"{key}.name"), f"{key}.name", "a case's name")
        if any(x.name == cn for x in cases):
            r.fail(f"{key}.name", f"case {cn!r} is defined twice")
        doc = r.text(c, f"{key}.doc")
        over = {}
        for k, v in r.table(c, f"{key}.parameters", required=False).items():
            if k not in symbols:
                r.fail(f"{key}.parameters.{k}", "not a parameter of this scene")
            over[k] = ex(v, f"{key}.parameters.{k}")
        for k in ("start", "goal"):
            if k not in c:
                r.fail(f"{key}.{k}", "missing: expected [s, s_dot]")
        cases.append(
            Case(cn, doc, over, r.vec(c["start"], f"{key}.start", symbols), r.vec(c["goal"], f"{key}.goal", symbols))
        )
    return cases


# -- points, edges, references ----------------------------------------------------------


def _points(r, tbl, key, ex):
    pts = {}
    for pn, pv in r.table(tbl, key, required=False).items():
        r.name(pn, f"{key}.{pn}", "a point's name")
        if not isinstance(pv, list) or len(pv) != 2:
            r.fail(f"{key}.{pn}", "expected [x, y]: two numbers or expressions")
        pts[pn] = tuple(ex(v, f"{key}.{pn}[{i}]") for i, v in enumerate(pv))
    return pts


def _edge(r, key, body, name, ev, points, ex):
    if isinstance(ev, list):
        if len(ev) != 2 or not all(isinstance(x, str) for x in ev):
            r.fail(key, "expected [first_point, second_point] naming two points of the body")
        for x in ev:
            if x not in points:
                r.fail(key, f"no point {x[:40]!r} on {body}; points: {', '.join(sorted(points)) or 'none'}")
        a, b = points[ev[0]], points[ev[1]]
        dx, dy = b[0] - a[0], b[1] - a[1]
        ln = sp.sqrt(dx**2 + dy**2)
        # outward normal: on the right of first -> second
        return Edge(name, body, a, b, (dy / ln, -dx / ln), True)
    if isinstance(ev, dict):
        r.known(ev, key, {"point", "normal"})
        if "point" not in ev or "normal" not in ev:
            r.fail(key, "a line needs point = [x, y] and normal = [nx, ny] (outward)")
        p = tuple(ex(v, f"{key}.point[{i}]") for i, v in enumerate(_pair(r, ev["point"], f"{key}.point")))
        n = tuple(ex(v, f"{key}.normal[{i}]") for i, v in enumerate(_pair(r, ev["normal"], f"{key}.normal")))
        ln = sp.sqrt(n[0] ** 2 + n[1] ** 2)
        return Edge(name, body, p, None, (n[0] / ln, n[1] / ln), False)
    r.fail(key, "expected [point, point] (a segment) or {point, normal} (a line)")


def _pair(r, v, key):
    if not isinstance(v, list) or len(v) != 2:
        r.fail(key, "expected [x, y]: two numbers or expressions")
    return v


def _ref(r, c, key, bodies, what):
    v = r.string(c, key)
    if "." not in v:
        r.fail(key, f"{v[:40]!r}: expected body.{what} (body: object, environment or an arm's name)")
    b, n = v.split(".", 1)
    if b not in bodies:
        r.fail(key, f"no body {b[:40]!r}; bodies: {', '.join(bodies)}")
    if what == "point" and n not in bodies[b]:
        r.fail(key, f"no point {n[:40]!r} on {b}; points: {', '.join(sorted(bodies[b])) or 'none'}")
    return b, n
