"""Scene files (TOML) -> validated plain data.

The format is documented in docs/scene-format.md. A scene file is data, never
code: expression strings go through the whitelist parser of codegen/expr.py,
free text is checked so that it cannot leave a C comment, names are checked
against everything they could collide with in C and in the derivation, and
sizes are bounded. Every mistake raises SceneError naming the file, the key and
what was expected; nothing here lets a Python traceback reach a user.
"""

import math
import os
import re
import stat
import tomllib
import unicodedata
from dataclasses import dataclass, field
from pathlib import Path

import sympy as sp

from . import budget as budgets
from . import expr as expr_parser
from . import free_arm
from . import limits
from . import names as name_rules
from . import numeric
from . import waypoints as waypoints_mod
from .errors import SceneError

S = sp.Symbol("s", real=True)

OBJECT_COORDS = ("x", "y", "theta")
MODES = ("fixed", "sliding")

MAX_FILE_BYTES = 1 << 20  # a scene file is a few kB; /dev/zero is not one
MAX_NAME = 40  # characters of a name (C99 keeps 63 significant)
MAX_TEXT = 200  # characters of a title or doc string (one line)
MAX_ITEMS = 64  # parameters, points, edges, arms, joints, contacts, cases

NAME_RE = re.compile(r"[A-Za-z][A-Za-z0-9_]*")
SCENE_NAME_RE = re.compile(r"[a-z][a-z0-9_]*")

# The rules on names (keywords, the measured macros, reserved identifiers, the scene's
# prefix, the derivation's names, the margin fields): codegen/names.py
C_KEYWORDS, DERIVATION_NAMES = name_rules.C_KEYWORDS, name_rules.DERIVATION_NAMES
MARGIN_PREFIX = name_rules.MARGIN_PREFIX


# -- the plain data ---------------------------------------------------------------

Vec2 = tuple[sp.Expr, sp.Expr]


@dataclass
class Param:
    name: str
    default: float
    doc: str
    kind: str  # "mass", "inertia", "friction", "bound", "positive" or "" (checked at runtime)


@dataclass
class Edge:
    name: str
    body: str
    a: Vec2  # first point (segment) or a point on the line, body frame
    b: Vec2 | None  # second point (segment) or None for a line
    normal: Vec2  # outward unit normal in the body frame
    is_segment: bool


@dataclass
class Joint:
    name: str
    type: str  # "prismatic" | "revolute"
    offset: Vec2  # fixed translation in the current frame before the joint
    axis: Vec2  # prismatic direction in the current frame
    limits: object = None  # codegen/limits.py JointLimits: the robot's limits and link (or None)


@dataclass
class Arm:
    name: str
    base: tuple[sp.Expr, sp.Expr, sp.Expr]  # x, y, angle
    joints: list[Joint]
    points: dict[str, Vec2]
    payload: object = None  # codegen/limits.py Link: a payload rigid in the last frame (or None)


@dataclass
class Contact:
    name: str
    point_body: str
    point: str
    edge_body: str
    edge: str
    mode: str
    friction: sp.Expr  # friction angle (rad)
    at: str | None  # fixed contacts: the point of the edge's body the point stays on


@dataclass
class Case:
    name: str
    doc: str
    parameters: dict[str, sp.Expr]
    start: Vec2
    goal: Vec2


@dataclass
class Scene:
    file: str
    name: str
    title: str
    params: list[Param]
    symbols: dict[str, sp.Symbol]  # parameter name -> sympy Symbol
    mass: sp.Expr
    inertia: sp.Expr
    gravity: Vec2
    object_points: dict[str, Vec2]
    env_points: dict[str, Vec2]
    edges: dict[tuple[str, str], Edge]
    arms: list[Arm]
    contacts: list[Contact]
    s_coord: str | None
    s_range: Vec2
    sdd_bound: sp.Expr
    given: dict[str, sp.Expr]  # coordinate name -> expr in s
    branches: dict[str, dict[str, float]]  # "object" or an arm's name -> {coordinate: value}
    cases: list[Case] = field(default_factory=list)
    uncertainty: dict = field(default_factory=dict)  # [uncertainty]: key -> its interval as written
    ik: str = "closed"  # path.ik: "closed" (closed forms where SymPy finds them) or "numeric" (codegen/numik.py)
    ik_centre: dict = field(default_factory=dict)  # path.ik_centre: arm -> {joint: centre} (redundant arms)
    waypoints: object = None  # [path.waypoints]: a waypoints.Waypoints (runtime spline of the pose), or None
    pose: str = "closed"  # path.pose: "closed" (closed forms where SymPy finds them) or "numeric" (codegen/numpose.py)
    free_arm: bool = False  # no [[contact]], no [object]: lowered onto a held object (codegen/free_arm.py)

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


# -- reading values -----------------------------------------------------------------


class _Reader:
    """Typed access to the TOML data; every refusal names the file and the key."""

    def __init__(self, file, budget=None):
        self.file = str(file)
        self.budget = budget  # told of each key read (budget.at), so a stage out of time names it

    def fail(self, key, msg):
        raise SceneError(self.file, key, msg)

    def table(self, data, key, required=True):
        v = data.get(key.split(".")[-1])
        if v is None:
            if required:
                self.fail(key, "missing: expected a table")
            return {}
        if not isinstance(v, dict):
            self.fail(key, f"expected a table, got {_kind(v)}")
        if len(v) > MAX_ITEMS:
            self.fail(key, f"more than {MAX_ITEMS} entries")
        return v

    def array(self, data, key, required=False):
        v = data.get(key.split(".")[-1].split("[")[0])
        if v is None:
            if required:
                self.fail(key, "missing: expected an array of tables")
            return []
        if not isinstance(v, list):
            self.fail(key, f"expected an array of tables, got {_kind(v)}")
        if len(v) > MAX_ITEMS:
            self.fail(key, f"more than {MAX_ITEMS} entries")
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
            self.fail(key, f"expected a string, got {_kind(v)}")
        return v

    def text(self, data, key, default=""):
        """Free text (a title or doc): one line that cannot leave a C comment."""
        v = self.string(data, key, required=False, default=default)
        _check_text(self, key, v)
        return v

    def name(self, value, key, what="a name"):
        if not isinstance(value, str):
            self.fail(key, f"expected {what} (a string), got {_kind(value)}")
        if NAME_RE.fullmatch(value) is None:
            self.fail(key, f"{value!r} is not an identifier: {what} is a letter followed by letters, digits and _")
        if len(value) > MAX_NAME:
            self.fail(key, f"{value[:20]!r}...: {what} has at most {MAX_NAME} characters")
        return value

    def number(self, value, key):
        """A finite real number given as a TOML number."""
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.fail(key, f"expected a number, got {_kind(value)}")
        try:
            f = float(value)
        except OverflowError:
            f = math.inf
        if not math.isfinite(f) or abs(f) > expr_parser.MAX_LITERAL:
            self.fail(key, f"expected a finite number of magnitude at most {expr_parser.MAX_LITERAL:g}")
        return f

    def expr(self, value, key, names, allow_s=False):
        """A number or an expression string over `names` (and s where allowed)."""
        if isinstance(value, bool):
            self.fail(key, "expected a number or an expression string, got a boolean")
        if isinstance(value, (int, float)):
            f = self.number(value, key)
            return sp.nsimplify(int(value)) if isinstance(value, int) else sp.Float(f, 17)
        if not isinstance(value, str):
            self.fail(key, f"expected a number or an expression string, got {_kind(value)}")
        allowed = dict(names)
        if allow_s:
            allowed["s"] = S
        if self.budget is not None:
            self.budget.at(key)
        try:
            return expr_parser.parse(value, allowed)
        except expr_parser.ExprError as exc:
            shown = value if len(value) <= 60 else value[:57] + "..."
            extra = ", s" if allow_s else ""
            hint = f"; known names: the parameters{extra}, pi" if "unknown name" in str(exc) else ""
            self.fail(key, f"cannot parse expression {shown!r}: {exc}{hint}")

    def vec(self, value, key, names, n=2, allow_s=False):
        if not isinstance(value, list) or len(value) != n:
            self.fail(key, f"expected a list of {n} numbers or expressions")
        return tuple(self.expr(v, f"{key}[{i}]", names, allow_s) for i, v in enumerate(value))


def _kind(v):
    return {
        dict: "a table",
        list: "an array",
        str: "a string",
        bool: "a boolean",
        int: "an integer",
        float: "a float",
    }.get(type(v), type(v).__name__)


_BAD_TEXT = ("/*", "*/", "//", "??")  # C comment delimiters (and trigraph starts)


def _check_text(r, key, v):
    if len(v) > MAX_TEXT:
        r.fail(key, f"at most {MAX_TEXT} characters (one line of text)")
    for ch in v:
        cat = unicodedata.category(ch)
        # control characters, line and paragraph separators, and format characters
        # (bidirectional overrides could make a comment read as code in review)
        if cat in ("Cc", "Cf", "Zl", "Zp", "Co", "Cs", "Cn"):
            r.fail(key, f"one line of printable text: character U+{ord(ch):04X} is not allowed")
    for bad in _BAD_TEXT:
        if bad in v:
            r.fail(key, f"{bad!r} is not allowed in text that goes into a C comment")
    if v.endswith("\\"):
        r.fail(key, "text may not end with a backslash")


def _reserved_why(name, scene_name):
    """Why `name` cannot name a parameter or joint, or None (codegen/names.py)."""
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
    edges = {}
    for body, tbl, key in (("object", ob, "object.edges"), ("environment", env, "environment.edges")):
        for en, ev in r.table(tbl, key, required=False).items():
            r.name(en, f"{key}.{en}", "an edge's name")
            edges[(body, en)] = _edge(r, f"{key}.{en}", body, en, ev, bodies[body], ex)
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
    """path.ik ("closed" or "numeric") and path.ik_centre: arm -> {joint: centre} (codegen/numik.py)."""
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


def _uncertain_nominal(r, sc, key, by_name):
    """The nominal value a box entry's interval is taken around (friction_<c>: mu = tan of its angle),
    and the range its ends must keep ((lo_min, hi_max), exclusive)."""
    if key.startswith("friction_") and key[len("friction_") :] in {c.name for c in sc.contacts}:
        c = next(c for c in sc.contacts if c.name == key[len("friction_") :])
        if not (isinstance(c.friction, sp.Symbol) and c.friction.name in by_name):
            r.fail(
                f"uncertainty.{key}",
                f"contact {c.name}'s friction is not one parameter: put the interval on its parameters",
            )
        return math.tan(by_name[c.friction.name].default), (0.0, math.inf)
    if key in by_name:
        p = by_name[key]
        if p.kind == "friction":
            return p.default, (-1e-300, math.pi / 2)
        return p.default, (
            (0.0, math.inf) if p.kind in ("mass", "inertia", "bound", "positive") else (-math.inf, math.inf)
        )
    r.fail(
        f"uncertainty.{key}",
        "unknown key; expected a parameter's name or friction_<contact> (contacts: "
        f"{', '.join(c.name for c in sc.contacts)})",
    )


def _parse_uncertainty(r, data, sc):
    """The [uncertainty] table: per parameter (or friction_<contact>) an interval, "x[a, b]"
    (relative), "+-e" or [lo, hi] (absolute), checked around the defaults."""
    from . import robust

    tbl = r.table(data, "uncertainty", required=False)
    by_name = {p.name: p for p in sc.params}
    out = {}
    for key, spec in tbl.items():
        nominal, (lo_min, hi_max) = _uncertain_nominal(r, sc, key, by_name)
        try:
            lo, hi = robust.interval(key, spec, nominal)
        except robust.BoxError as e:
            r.fail(f"uncertainty.{key}", e.why)
        if not (lo > lo_min and hi < hi_max):
            r.fail(
                f"uncertainty.{key}",
                f"[{lo:g}, {hi:g}] leaves the parameter's range ({'positive' if lo_min == 0 else '[0, pi/2) rad'})",
            )
        out[key] = spec if isinstance(spec, str) else [float(spec[0]), float(spec[1])]
    return out
