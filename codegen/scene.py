"""Scene files (TOML) -> validated plain data.

The format is documented in docs/scene-format.md. Every mistake raises
SceneError naming the file, the key and what was expected; nothing here lets a
Python traceback reach a user.
"""

import math
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import sympy as sp
from sympy.parsing.sympy_parser import parse_expr, standard_transformations

from .errors import SceneError

# Names an expression may use besides the parameters (and s, in path expressions).
FUNCTIONS = {
    "sin": sp.sin, "cos": sp.cos, "tan": sp.tan, "asin": sp.asin, "acos": sp.acos,
    "atan": sp.atan, "atan2": sp.atan2, "sqrt": sp.sqrt, "exp": sp.exp, "log": sp.log,
    "pi": sp.pi,
}
OBJECT_COORDS = ("x", "y", "theta")
C_KEYWORDS = {"auto", "break", "case", "char", "const", "continue", "default", "do", "double", "else", "enum",
              "extern", "float", "for", "goto", "if", "inline", "int", "long", "register", "restrict", "return",
              "short", "signed", "sizeof", "static", "struct", "switch", "typedef", "union", "unsigned", "void",
              "volatile", "while", "_Bool", "_Complex", "_Imaginary"}
RESERVED = set(FUNCTIONS) | {"s", "x", "y", "theta", "E", "I"} | C_KEYWORDS
NAME_RE = re.compile(r"^[A-Za-z][A-Za-z0-9_]*$")
MODES = ("fixed", "sliding")


@dataclass
class Param:
    name: str
    default: float
    doc: str
    kind: str  # "mass", "inertia", "friction", "bound" or "" (checked at runtime)


@dataclass
class Edge:
    name: str
    body: str
    a: tuple  # first point (segment) or a point on the line, body frame (sympy exprs)
    b: tuple  # second point (segment) or None for a line
    normal: tuple  # outward unit normal in the body frame (sympy exprs)
    is_segment: bool


@dataclass
class Joint:
    name: str
    type: str  # "prismatic" | "revolute"
    offset: tuple  # fixed translation in the current frame before the joint
    axis: tuple  # prismatic direction in the current frame


@dataclass
class Arm:
    name: str
    base: tuple  # x, y, angle
    joints: list
    points: dict


@dataclass
class Contact:
    name: str
    point_body: str
    point: str
    edge_body: str
    edge: str
    mode: str
    friction: object  # sympy expr (friction angle, rad)
    at: str | None  # for fixed contacts: the point of the edge's body the point stays on


@dataclass
class Case:
    name: str
    doc: str
    parameters: dict
    start: tuple
    goal: tuple


@dataclass
class Scene:
    file: str
    name: str
    title: str
    params: list
    symbols: dict  # parameter name -> sympy Symbol
    mass: object
    inertia: object
    gravity: tuple
    object_points: dict
    env_points: dict
    edges: dict  # (body, name) -> Edge
    arms: list
    contacts: list
    s_coord: str | None
    s_range: tuple
    sdd_bound: object
    given: dict  # coordinate name -> expr in s
    branches: dict  # arm name -> {joint: value}
    cases: list = field(default_factory=list)

    @property
    def joint_names(self):
        return [j.name for a in self.arms for j in a.joints]

    def points_of(self, body):
        if body == "object":
            return self.object_points
        if body == "environment":
            return self.env_points
        for a in self.arms:
            if a.name == body:
                return a.points
        return None


class _Reader:
    def __init__(self, file):
        self.file = str(file)

    def fail(self, key, msg):
        raise SceneError(self.file, key, msg)

    def table(self, data, key, required=True):
        v = data.get(key.split(".")[-1])
        if v is None:
            if required:
                self.fail(key, "missing: expected a table")
            return {}
        if not isinstance(v, dict):
            self.fail(key, f"expected a table, got {type(v).__name__}")
        return v

    def known(self, data, key, allowed):
        for k in data:
            if k not in allowed:
                where = f"{key}.{k}" if key else k
                self.fail(where, f"unknown key; expected one of: {', '.join(sorted(allowed))}")

    def string(self, data, key, required=True, default=None):
        v = data.get(key.split(".")[-1])
        if v is None:
            if required:
                self.fail(key, "missing: expected a string")
            return default
        if not isinstance(v, str):
            self.fail(key, f"expected a string, got {type(v).__name__}")
        return v

    def expr(self, value, key, names, allow_s=False):
        """Parse a number or an expression string with the given names."""
        if isinstance(value, bool):
            self.fail(key, "expected a number or an expression string, got a boolean")
        if isinstance(value, (int, float)):
            if not math.isfinite(value):
                self.fail(key, "expected a finite number")
            return sp.nsimplify(value) if isinstance(value, int) else sp.Float(value, 17)
        if not isinstance(value, str):
            self.fail(key, f"expected a number or an expression string, got {type(value).__name__}")
        local = dict(FUNCTIONS)
        local.update(names)
        if allow_s:
            local["s"] = S
        try:
            e = parse_expr(value, local_dict=local, transformations=standard_transformations,
                           evaluate=True)
        except Exception as exc:  # sympy raises many kinds for bad syntax
            self.fail(key, f"cannot parse expression {value!r}: {type(exc).__name__}")
        if not isinstance(e, sp.Expr):
            self.fail(key, f"expression {value!r} is not a scalar expression")
        allowed = set(names.values()) | ({S} if allow_s else set())
        bad = sorted(str(x) for x in e.free_symbols - allowed)
        if bad:
            extra = " and s" if allow_s else ""
            self.fail(key, f"unknown name(s) {', '.join(bad)} in {value!r}; known: the parameters{extra}")
        if e.has(sp.zoo, sp.nan, sp.oo, -sp.oo):
            self.fail(key, f"expression {value!r} is not finite")
        return e

    def vec(self, value, key, names, n=2, allow_s=False):
        if not isinstance(value, list) or len(value) != n:
            self.fail(key, f"expected a list of {n} numbers or expressions")
        return tuple(self.expr(v, f"{key}[{i}]", names, allow_s) for i, v in enumerate(value))


S = sp.Symbol("s", real=True)


def load(path):
    """Read and validate a scene file. Raises SceneError on any mistake."""
    path = Path(path)
    r = _Reader(path)
    try:
        text = path.read_bytes()
    except OSError as exc:
        raise SceneError(path, "", f"cannot read the file: {exc.strerror}") from None
    try:
        data = tomllib.loads(text.decode("utf-8"))
    except UnicodeDecodeError:
        raise SceneError(path, "", "not UTF-8 text") from None
    except tomllib.TOMLDecodeError as exc:
        raise SceneError(path, "", f"not valid TOML: {exc}") from None
    return parse(data, path)


def parse(data, path="<scene>"):
    r = _Reader(path)
    r.known(data, "", {"scene", "parameters", "object", "environment", "arm", "contact", "path",
                       "case"})

    sc = r.table(data, "scene")
    r.known(sc, "scene", {"name", "title"})
    name = r.string(sc, "scene.name")
    if not re.match(r"^[a-z][a-z0-9_]*$", name):
        r.fail("scene.name", f"{name!r}: expected lower-case letters, digits and _ (a C prefix)")
    title = r.string(sc, "scene.title", required=False, default=name)

    # -- parameters ---------------------------------------------------------
    params, symbols = [], {}
    for pname, pv in r.table(data, "parameters").items():
        key = f"parameters.{pname}"
        if not NAME_RE.match(pname) or pname in RESERVED:
            r.fail(key, f"{pname!r} cannot be a parameter name (reserved or not an identifier)")
        doc = ""
        if isinstance(pv, dict):
            r.known(pv, key, {"value", "doc"})
            doc = pv.get("doc", "")
            if not isinstance(doc, str):
                r.fail(f"{key}.doc", "expected a string")
            if "value" not in pv:
                r.fail(f"{key}.value", "missing: expected a number")
            pv = pv["value"]
        if isinstance(pv, bool) or not isinstance(pv, (int, float)) or not math.isfinite(pv):
            r.fail(key, "expected a finite number (or a table with value and doc)")
        params.append(Param(pname, float(pv), doc, ""))
        symbols[pname] = sp.Symbol(pname, real=True)
    if not params:
        r.fail("parameters", "expected at least one parameter")

    def ex(v, key, allow_s=False):
        return r.expr(v, key, symbols, allow_s)

    # -- object -------------------------------------------------------------
    ob = r.table(data, "object")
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
        hl, hw = ex(box["half_length"], "object.box.half_length"), ex(box["half_width"], "object.box.half_width")
        inertia = mass * (hl**2 + hw**2) / 3  # rectangle 2hl x 2hw about its centre
    else:
        r.fail("object.inertia", "missing: give inertia (about the centre of mass) or box")
    obj_points = _points(r, ob, "object.points", ex)

    env = r.table(data, "environment", required=False)
    r.known(env, "environment", {"points", "edges", "gravity"})
    env_points = _points(r, env, "environment.points", ex, required=False)

    gravity = r.vec(env.get("gravity", [0, -9.81]), "environment.gravity", symbols)

    # -- arms ---------------------------------------------------------------
    arms = []
    arm_list = data.get("arm", [])
    if not isinstance(arm_list, list):
        r.fail("arm", "expected an array of tables: [[arm]]")
    seen_joints = set()
    for i, a in enumerate(arm_list):
        key = f"arm[{i}]"
        if not isinstance(a, dict):
            r.fail(key, "expected a table")
        r.known(a, key, {"name", "base", "joints", "points"})
        aname = r.string(a, f"{key}.name")
        if not NAME_RE.match(aname) or aname in ("object", "environment"):
            r.fail(f"{key}.name", f"{aname!r} cannot name an arm")
        if any(x.name == aname for x in arms):
            r.fail(f"{key}.name", f"arm {aname!r} defined twice")
        base = r.vec(a.get("base", [0, 0, 0]), f"{key}.base", symbols, n=3)
        jl = a.get("joints")
        if not isinstance(jl, list) or not jl:
            r.fail(f"{key}.joints", "expected a non-empty array of joint tables")
        joints = []
        for k, j in enumerate(jl):
            jk = f"{key}.joints[{k}]"
            if not isinstance(j, dict):
                r.fail(jk, "expected a table")
            r.known(j, jk, {"name", "type", "offset", "axis"})
            jn = r.string(j, f"{jk}.name")
            if not NAME_RE.match(jn) or jn in RESERVED or jn in symbols or jn in seen_joints:
                r.fail(f"{jk}.name", f"{jn!r} is reserved, a parameter, or used twice")
            seen_joints.add(jn)
            jt = r.string(j, f"{jk}.type")
            if jt not in ("prismatic", "revolute"):
                r.fail(f"{jk}.type", f"{jt!r}: expected \"prismatic\" or \"revolute\"")
            off = r.vec(j.get("offset", [0, 0]), f"{jk}.offset", symbols)
            axis = r.vec(j.get("axis", [1, 0]), f"{jk}.axis", symbols)
            if jt == "revolute" and "axis" in j:
                r.fail(f"{jk}.axis", "a revolute joint of a planar arm has no axis to give")
            joints.append(Joint(jn, jt, off, axis))
        pts = _points(r, a, f"{key}.points", ex)
        arms.append(Arm(aname, base, joints, pts))

    bodies = {"object": obj_points, "environment": env_points}
    bodies.update({a.name: a.points for a in arms})

    # -- edges --------------------------------------------------------------
    edges = {}
    for body, tbl, key in (("object", ob, "object.edges"), ("environment", env, "environment.edges")):
        for en, ev in r.table(tbl, key, required=False).items():
            ek = f"{key}.{en}"
            edges[(body, en)] = _edge(r, ek, body, en, ev, bodies[body], ex)
    _check_object_edges(r, edges, params, symbols)

    # -- contacts -----------------------------------------------------------
    contacts = []
    cl = data.get("contact")
    if not isinstance(cl, list) or not cl:
        r.fail("contact", "missing: expected an array of tables [[contact]]")
    for i, c in enumerate(cl):
        key = f"contact[{i}]"
        if not isinstance(c, dict):
            r.fail(key, "expected a table")
        r.known(c, key, {"name", "point", "edge", "mode", "friction", "at"})
        cn = r.string(c, f"{key}.name")
        if not NAME_RE.match(cn) or any(x.name == cn for x in contacts):
            r.fail(f"{key}.name", f"{cn!r}: expected a unique identifier")
        pb, pn = _ref(r, c, f"{key}.point", bodies, "point")
        eb, en = _ref(r, c, f"{key}.edge", bodies, "edge")
        if (eb, en) not in edges:
            have = ", ".join(f"{b}.{n}" for b, n in sorted(edges)) or "none"
            r.fail(f"{key}.edge", f"no edge {eb}.{en}; edges defined: {have}")
        if pb == eb:
            r.fail(key, "a contact is between two different bodies")
        if "object" not in (pb, eb):
            r.fail(key, "every contact must involve the object")
        mode = r.string(c, f"{key}.mode")
        if mode not in MODES:
            r.fail(f"{key}.mode", f"{mode!r}: expected \"fixed\" or \"sliding\"")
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
    for a in arms:
        if not any(a.name in (c.point_body, c.edge_body) for c in contacts):
            r.fail(f"arm {a.name}", "the arm touches nothing: every arm needs a contact")
    for c in contacts:
        if c.edge_body not in ("object", "environment"):
            r.fail(f"contact {c.name}.edge", "edges of arms are not supported yet: the arm's side must be a point")

    # -- path ---------------------------------------------------------------
    pa = r.table(data, "path")
    r.known(pa, "path", {"s", "range", "sdd_bound", "given", "branch"})
    s_coord = pa.get("s")
    if s_coord is not None and s_coord not in OBJECT_COORDS:
        r.fail("path.s", f"{s_coord!r}: expected one of {', '.join(OBJECT_COORDS)} (or omit it and give every coordinate)")
    rng = pa.get("range")
    if not isinstance(rng, list) or len(rng) != 2:
        r.fail("path.range", "expected [start, end] (numbers or expressions of the parameters)")
    s_range = (ex(rng[0], "path.range[0]"), ex(rng[1], "path.range[1]"))
    if "sdd_bound" not in pa:
        r.fail("path.sdd_bound", "missing: expected the user bound Theta on |s''| (number or parameter)")
    sdd_bound = ex(pa["sdd_bound"], "path.sdd_bound")
    coords = set(OBJECT_COORDS) | set(seen_joints)
    given = {}
    for gn, gv in r.table(pa, "path.given", required=False).items():
        if gn not in coords:
            r.fail(f"path.given.{gn}", f"not a coordinate; expected one of {', '.join(sorted(coords))}")
        if gn == s_coord:
            r.fail(f"path.given.{gn}", "this coordinate is the path parameter s itself")
        given[gn] = ex(gv, f"path.given.{gn}", allow_s=True)
    branches = {}
    for an, bv in r.table(pa, "path.branch", required=False).items():
        arm = next((a for a in arms if a.name == an), None)
        if arm is None:
            r.fail(f"path.branch.{an}", "not an arm of this scene")
        if not isinstance(bv, dict):
            r.fail(f"path.branch.{an}", "expected a table of joint = value near the start")
        jn = {j.name for j in arm.joints}
        branches[an] = {}
        for k, v in bv.items():
            if k not in jn:
                r.fail(f"path.branch.{an}.{k}", f"not a joint of arm {an}")
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                r.fail(f"path.branch.{an}.{k}", "expected a number")
            branches[an][k] = float(v)

    # -- cases --------------------------------------------------------------
    cases = []
    cl = data.get("case", [])
    if not isinstance(cl, list):
        r.fail("case", "expected an array of tables [[case]]")
    for i, c in enumerate(cl):
        key = f"case[{i}]"
        if not isinstance(c, dict):
            r.fail(key, "expected a table")
        r.known(c, key, {"name", "doc", "parameters", "start", "goal"})
        cn = r.string(c, f"{key}.name")
        doc = r.string(c, f"{key}.doc", required=False, default="")
        pv = r.table(c, f"{key}.parameters", required=False)
        over = {}
        for k, v in pv.items():
            if k not in symbols:
                r.fail(f"{key}.parameters.{k}", "not a parameter of this scene")
            over[k] = ex(v, f"{key}.parameters.{k}")
        st = r.vec(c.get("start"), f"{key}.start", symbols) if "start" in c else r.fail(f"{key}.start", "missing: expected [s, sdot]")
        go = r.vec(c.get("goal"), f"{key}.goal", symbols) if "goal" in c else r.fail(f"{key}.goal", "missing: expected [s, sdot]")
        cases.append(Case(cn, doc, over, st, go))

    _classify_params(params, symbols, mass, inertia, contacts, sdd_bound)
    _check_default_values(r, params, symbols, mass, inertia, contacts, sdd_bound, ob)
    return Scene(str(path), name, title, params, symbols, mass, inertia, gravity, obj_points,
                 env_points, edges, arms, contacts, s_coord, s_range, sdd_bound, given, branches, cases)


def _check_default_values(r, params, symbols, mass, inertia, contacts, bound, ob):
    """Mass, inertia, friction angles and Theta must make sense with the default parameters."""
    subs = {symbols[p.name]: p.default for p in params}

    def val(e, key):
        try:
            v = complex(sp.N(e.subs(subs)))
        except (TypeError, ValueError, ZeroDivisionError):
            v = complex(math.nan)
        if not math.isfinite(v.real) or abs(v.imag) > 1e-12:
            r.fail(key, f"{sp.sstr(e)} is not a finite real number with the default parameters")
        return v.real

    m = val(mass, "object.mass")
    if m <= 0:
        r.fail("object.mass", f"the mass must be positive; it is {m:g} with the default parameters")
    ikey = "object.inertia" if "inertia" in ob else "object.box"
    i = val(inertia, ikey)
    if i <= 0:
        r.fail(ikey, f"the moment of inertia must be positive; it is {i:g} with the default parameters")
    for k, c in enumerate(contacts):
        a = val(c.friction, f"contact[{k}].friction")
        if not (0 <= a < math.pi / 2):
            r.fail(f"contact[{k}].friction", f"a friction angle (rad) must be in [0, pi/2); it is {a:g} "
                   "with the default parameters")
    t = val(bound, "path.sdd_bound")
    if t <= 0:
        r.fail("path.sdd_bound", f"Theta must be positive; it is {t:g} with the default parameters")


def _points(r, tbl, key, ex, required=False):
    pts = {}
    for pn, pv in r.table(tbl, key, required=required).items():
        if not NAME_RE.match(pn):
            r.fail(f"{key}.{pn}", "a point name must be an identifier")
        pts[pn] = tuple(ex(v, f"{key}.{pn}[{i}]") for i, v in enumerate(_pair(r, pv, f"{key}.{pn}")))
    return pts


def _pair(r, v, key):
    if not isinstance(v, list) or len(v) != 2:
        r.fail(key, "expected [x, y]: two numbers or expressions")
    return v


def _edge(r, key, body, name, ev, points, ex):
    if isinstance(ev, list):
        if len(ev) != 2 or not all(isinstance(x, str) for x in ev):
            r.fail(key, "expected [first_point, second_point] naming two points of the body")
        for x in ev:
            if x not in points:
                r.fail(key, f"no point {x!r} on {body}; points: {', '.join(sorted(points)) or 'none'}")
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


def _check_object_edges(r, edges, params, symbols):
    """Object edges must face away from the centre of mass (catches reversed point order)."""
    subs = {symbols[p.name]: p.default for p in params}
    for (body, name), e in edges.items():
        if body != "object":
            continue
        try:
            ax, ay = (float(c.subs(subs)) for c in e.a)
            nx, ny = (float(c.subs(subs)) for c in e.normal)
        except (TypeError, ValueError, ZeroDivisionError):
            r.fail(f"object.edges.{name}", "the edge is degenerate with the default parameters")
        if not (math.isfinite(nx) and math.isfinite(ny)):
            r.fail(f"object.edges.{name}", "the edge has zero length with the default parameters")
        if nx * ax + ny * ay <= 0:
            r.fail(f"object.edges.{name}", "its outward normal (on the right of first -> second) points "
                   "towards the centre of mass: list its two points the other way round")


def _ref(r, c, key, bodies, what):
    v = r.string(c, key)
    if "." not in v:
        r.fail(key, f"{v!r}: expected body.{what} (body: object, environment or an arm's name)")
    b, n = v.split(".", 1)
    if b not in bodies:
        r.fail(key, f"no body {b!r}; bodies: {', '.join(bodies)}")
    if what == "point" and n not in bodies[b]:
        r.fail(key, f"no point {n!r} on {b}; points: {', '.join(sorted(bodies[b])) or 'none'}")
    return b, n


def _classify_params(params, symbols, mass, inertia, contacts, bound):
    """Parameters that alone are the mass, inertia, a friction angle or the bound get runtime checks."""
    kinds = {}
    for e, k in [(mass, "mass"), (inertia, "inertia"), (bound, "bound")] + [(c.friction, "friction") for c in contacts]:
        if isinstance(e, sp.Symbol):
            kinds[e.name] = k
    for p in params:
        p.kind = kinds.get(p.name, "")
