"""A scene's plain data (Param, Edge, Joint, Arm, Contact, Case, Scene), the format's limits and
names, and the reader of TOML values whose every refusal names the file and the key
(codegen/scene/scene.py reads a file with it)."""

import math
import re
import unicodedata
from dataclasses import dataclass, field

import sympy as sp

from . import expr as expr_parser
from . import names as name_rules
from ..errors import SceneError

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
# prefix, the derivation's names, the margin fields): codegen/scene/names.py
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
    limits: object = None  # codegen/scene/limits.py JointLimits: the robot's limits and link (or None)


@dataclass
class Arm:
    name: str
    base: tuple[sp.Expr, sp.Expr, sp.Expr]  # x, y, angle
    joints: list[Joint]
    points: dict[str, Vec2]
    payload: object = None  # codegen/scene/limits.py Link: a payload rigid in the last frame (or None)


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
    ik: str = "closed"  # path.ik: "closed" (closed forms where SymPy finds them) or "numeric" (codegen/derive/numik.py)
    ik_centre: dict = field(default_factory=dict)  # path.ik_centre: arm -> {joint: centre} (redundant arms)
    waypoints: object = None  # [path.waypoints]: a waypoints.Waypoints (runtime spline of the pose), or None
    pose: str = (
        "closed"  # path.pose: "closed" (closed forms where SymPy finds them) or "numeric" (codegen/derive/numpose.py)
    )
    free_arm: bool = False  # no [[contact]], no [object]: lowered onto a held object (codegen/scene/free_arm.py)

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
