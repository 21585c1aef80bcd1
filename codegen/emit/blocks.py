"""The plain data the templates read: CSE'd blocks of C (Block), the views of a scene's
parameters, contacts, reach, margins and cases, and TemplateModel (codegen/emit/emit.py fills it)."""

from dataclasses import dataclass, field, fields
from typing import Callable

import sympy as sp

from ..scene import waypoints


def _expr(e):
    """A derived quantity as a SymPy expression: SymPy objects as they are, Python numbers as SymPy
    numbers; text is refused (scene text never reaches the printer, and nothing here parses)."""
    if isinstance(e, sp.Basic):
        return e
    if isinstance(e, bool) or not isinstance(e, (int, float)):
        raise TypeError(f"not a derived expression: {type(e).__name__}")
    return sp.Integer(e) if isinstance(e, int) else sp.Float(e)


class Block:
    """One CSE'd block of straight-line C: temporaries, then output assignments.

    With `invariant` (the parameter symbols), the temporaries that depend on
    the parameters alone are split off into `hoisted`: assignments to
    `c[j]` that NAME_prepare runs once per parameter set; the block's own
    lines read them from `c[j]`.
    """

    def __init__(self, printer, outputs, ctype, prefix="t", invariant=None, guard=None):
        # outputs: list of (C lvalue, sympy expr); with guard (an index), the outputs from it on and
        # the temporaries only they need go to `guarded` (lines a condition encloses)
        exprs = [_expr(e) for _, e in outputs]
        repl, reduced = sp.cse(exprs, symbols=sp.numbered_symbols(prefix), order="canonical")
        self.lines, self.hoisted, self.guarded = [], [], []
        inv = set(invariant) if invariant is not None else None
        outer = _needed(repl, reduced[:guard]) if guard is not None else None
        named = []
        for t, e in repl:
            if inv is not None and e.free_symbols <= inv:
                inv.add(t)
                name = f"c[{len(self.hoisted)}]"
                self.hoisted.append(f"{name} = {printer.doprint(e)};")
            else:
                name = str(t)
                dest = self.lines if outer is None or t in outer else self.guarded
                dest.append(f"const {ctype} {t} = {printer.doprint(e)};")
            printer.names[t] = name
            named.append(t)
        for i, ((lv, _), e) in enumerate(zip(outputs, reduced)):
            dest = self.guarded if guard is not None and i >= guard else self.lines
            dest.append(f"{lv} = {printer.doprint(e)};")
        for t in named:
            del printer.names[t]
        self.ops = sum(sp.count_ops(e) for _, e in repl) + sum(sp.count_ops(e) for e in reduced)


def _needed(repl, exprs):
    """The CSE temporaries of repl that exprs need, directly or through other temporaries."""
    need = set().union(*[e.free_symbols for e in exprs]) if exprs else set()
    for t, e in reversed(repl):
        if t in need:
            need |= e.free_symbols
    return need


def _rows(items, width=88, sep=","):
    """Items joined by sep, wrapped into lines (an initializer's body, a long sum)."""
    rows, cur = [], ""
    for i, it in enumerate(items):
        piece = it + (sep if i < len(items) - 1 else "")
        if cur and len(cur) + 1 + len(piece) > width:
            rows.append(cur)
            cur = piece
        else:
            cur = f"{cur} {piece}" if cur else piece
    return rows + ([cur] if cur else [])


REACH_WHY = {"nonneg": "square root", "unit": "asin/acos", "pos": "log"}


@dataclass(frozen=True)
class ParamView:
    """A runtime parameter as the header documents it."""

    name: str
    default: str  # the C literal
    doc: str


@dataclass(frozen=True)
class ContactView:
    """A contact as the scene file's comment lists it."""

    name: str
    mode: str  # "fixed" or "sliding"
    rows: list[int]  # its rows of G_c^T
    slide_index: int  # its index in slip, or -1 (fixed)
    desc: str  # which point on which edge


@dataclass(frozen=True)
class ReachView:
    """A closed form's reach condition, as the header's comment lists it."""

    why: str


@dataclass(frozen=True)
class MarginView:
    """The least normal force parameter of a contact."""

    field: str  # its NAME_params field
    contact: int
    name: str
    slides: bool  # a contact that can slide: its force on the friction edge while it does


@dataclass(frozen=True)
class CaseView:
    """A scene file's case: its C lines over the defaults."""

    name: str
    doc: str
    block: list[str]


@dataclass(frozen=True)
class TemplateModel:
    """Everything the templates read, as printed C text and sizes (Python computes, templates loop)."""

    version: str
    source: str
    title: str
    pfx: str
    PFX: str
    twin: str  # the prefix of the float build that compiles this double text (NAME_f32[_baked]), or ""
    real: str  # the header's type, "double" (the .c's is cc_real; its float build compiles it in float)
    bake: bool
    lit: Callable[[float], str]  # a number as a C literal of either precision (CC_R(x))
    params: list[ParamView]
    coords: list[str]
    param_fields: list[str]  # the NAME_params body
    param_macro: list[str]  # its fields as NAME_PARAM_FIELDS(NAME_REAL)'s lines (a float twin's too)
    param_names: list[str]  # NAME_PARAM_NAMES's lines: the fields' names, in order
    nfields: int  # the fields of NAME_params
    check_field: list[int]  # per check (checks): its field's index, or -1
    default_rows: list[str]  # its initializer
    check_rows: list[str]  # the checks kernel's assignments
    nq: int
    nr: int
    nc: int
    ncontact: int
    nslide: int
    ngen: int
    fa_rows: int
    ntau: int
    ncases: int
    desc_sizes: list[int]  # cc_scene_desc's sizes, in its order
    nw_args: list[int]  # CC_SCENE_NW's arguments
    contacts: list[ContactView]
    reach: list[ReachView]
    margins: list[MarginView]
    cases: list[CaseView]
    checks: list[str]  # what the positive and friction checks are, in order
    nhoist: int
    hoisted: list[str]  # NAME_prepare's parameter-only terms
    kin_tail: list[str]  # the kinematics kernel's tests and its status
    blocks: dict[str, list[str]]  # each CSE'd block's C lines
    voids: dict[str, str]  # per kernel, the (void) of the arguments its lines do not use
    ops: dict[str, int]  # each block's operation count (the report)
    check_path: bool
    internal_moving: bool
    internal_rest: bool
    ik_funcs: list[str] = field(default_factory=list)  # numeric inverse kinematics (codegen/emit/numik_c.py)
    ik_path: list[str] = field(default_factory=list)  # its lines in NAME_path_ik, after the path block
    ntau_ik: int = 0  # the path kernel's scratch slot of its status (DOMAIN: 2)
    spline: waypoints.SplineView | None = None  # [path.waypoints]: the runtime spline's lines (waypoints.py)
    limits: object = None  # codegen/emit/limits_emit.py LimitsView: the robot's limits kernel, or None

    def context(self):
        """The template variables (the fields, one level deep: views stay objects)."""
        return {f.name: getattr(self, f.name) for f in fields(self)}
