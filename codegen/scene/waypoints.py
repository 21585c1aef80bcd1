"""Paths as data: [path.waypoints], the object's pose at knots of s (docs/scene-format.md).

A natural cubic spline (C2, zero second derivative at both ends) through the waypoints of
each given coordinate (x, y, theta). Its knots and values are runtime parameters of the
generated C (fields wp_s_<i>, wp_<coord>_<i> and the count wp_n of NAME_params), so a firmware
sets a new path without regenerating; runtime/cc_spline.{h,c} evaluates it.

In the derivation a coordinate given by waypoints is WpSpline(j, k, s, n, knots..., values...):
the spline's k-th s-derivative of coordinate j (the j-th given, in x, y, theta order). It
differentiates into k + 1, evaluates numerically (lambdify, numeric.py, evalf) through the
same formulas as runtime/cc_spline.c, and prints in C as spl[4 j + k], the kernels' array that
cc_spline_eval fills at s. The range is [wp_s_0, WpEnd(n, knots...)], the n-th knot, and the
runtime checks (positive checks of NAME_check_params: BAD_PARAM) are WpCount (n an integer in
[2, max_waypoints]) and WpGap (each used knot interval positive).
"""

import math
from dataclasses import dataclass
from functools import lru_cache

import mpmath
import sympy as sp

from .numeric import as_expr

MAX_WAYPOINTS = 32  # CC_SPLINE_MAX (runtime/cc_spline.h)
PREFIX = "wp_"
COORDS = ("x", "y", "theta")


# -- the interpolant in Python (the same formulas as runtime/cc_spline.c) -------------------------


@lru_cache(maxsize=4096)
def _moments(knots, vals):
    """The natural spline's second derivatives at the knots (Thomas elimination)."""
    n = len(knots)
    m, cp = [0.0] * n, [0.0] * n
    for i in range(1, n - 1):
        h0, h1 = knots[i] - knots[i - 1], knots[i + 1] - knots[i]
        rhs = 6.0 * ((vals[i + 1] - vals[i]) / h1 - (vals[i] - vals[i - 1]) / h0)
        den = 2.0 * (h0 + h1) - h0 * cp[i - 1]
        cp[i] = h1 / den
        m[i] = (rhs - h0 * m[i - 1]) / den
    for i in range(n - 3, 0, -1):
        m[i] -= cp[i] * m[i + 1]
    return tuple(m)


def evaluate(knots, vals, s, k):
    """The k-th derivative (k in 0..3) at s of the natural spline through (knots, vals)."""
    n = len(knots)
    m = _moments(tuple(knots), tuple(vals))
    lo, hi = 0, n - 1
    while hi - lo > 1:
        mid = lo + (hi - lo) // 2
        if s < knots[mid]:
            hi = mid
        else:
            lo = mid
    h = knots[lo + 1] - knots[lo]
    a, b = (knots[lo + 1] - s) / h, (s - knots[lo]) / h
    y0, y1, m0, m1 = vals[lo], vals[lo + 1], m[lo], m[lo + 1]
    if k == 0:
        return a * y0 + b * y1 + ((a * a * a - a) * m0 + (b * b * b - b) * m1) * (h * h) / 6.0
    if k == 1:
        return (y1 - y0) / h - (3.0 * a * a - 1.0) * h * m0 / 6.0 + (3.0 * b * b - 1.0) * h * m1 / 6.0
    if k == 2:
        return a * m0 + b * m1
    return (m1 - m0) / h if k == 3 else 0.0


def _count(n, nmax):
    return int(n) if (n >= 2 and n <= nmax and n == int(n)) else None


def _spline_value(j, k, s, n, *rest):
    nmax = len(rest) // 2
    ni = _count(n, nmax)
    if ni is None or not all(math.isfinite(v) for v in rest[:ni]):
        return math.nan
    return evaluate(list(rest[:ni]), list(rest[nmax : nmax + ni]), s, int(k))


def _end_value(n, *knots):
    ni = _count(n, len(knots))
    return knots[ni - 1] if ni is not None else math.nan


def _count_value(n, nmax):
    return 1.0 if _count(n, int(nmax)) is not None else -1.0


def _gap_value(n, i, a, b):
    return b - a if n > i + 1.5 else 1.0


class _Numeric(sp.Function):
    """A function of numbers with a Python value (lambdify's _imp_, numeric.py's _numeric, evalf)."""

    _pyvalue = None

    @classmethod
    def _numeric(cls, vals):
        if any(v.imag != 0 for v in vals):
            return complex(math.nan, math.nan)
        try:
            return complex(cls._pyvalue(*[v.real for v in vals]))
        except (TypeError, ValueError, ZeroDivisionError, OverflowError):
            return complex(math.nan, math.nan)

    def _eval_evalf(self, prec):
        """The value at SymPy's working precision (the formulas are arithmetic: mpmath at prec bits),
        so that its adaptive evaluation does not raise the precision in vain."""
        if not all(a.is_number for a in self.args):
            return None
        try:
            with mpmath.workprec(prec + 20):
                v = type(self)._pyvalue(*[a._to_mpmath(prec + 20) for a in self.args])
        except (TypeError, ValueError, ZeroDivisionError, OverflowError):
            return None
        return sp.Float(mpmath.mpf(v), precision=prec) if math.isfinite(v) else None

    def _eval_is_real(self):
        return True


class WpSpline(_Numeric):
    """WpSpline(j, k, s, n, knots..., values...): the k-th s-derivative of given coordinate j."""

    _imp_ = staticmethod(_spline_value)
    _pyvalue = staticmethod(_spline_value)

    def fdiff(self, argindex=1):
        if argindex != 3:
            raise sp.ArgumentIndexError(self, argindex)
        j, k = self.args[:2]
        if int(k) >= 3:
            return sp.Integer(0)  # piecewise constant third derivative (delta functions at the knots dropped)
        return WpSpline(j, k + 1, *self.args[2:])

    def _ccode(self, printer):
        j, k = int(self.args[0]), int(self.args[1])
        return f"spl[{4 * j + k}]"

    def _sympystr(self, printer):
        """x_spline(s), theta_spline''(s) (the report); the full form where the values are numbers."""
        first = self.args[4 + (len(self.args) - 4) // 2]
        if not (isinstance(first, sp.Symbol) and first.name.startswith(PREFIX)):
            return printer._print_Function(self)
        coord = first.name[len(PREFIX) :].rsplit("_", 1)[0]
        return f"{coord}_spline{chr(39) * int(self.args[1])}({printer._print(self.args[2])})"


class WpEnd(_Numeric):
    """WpEnd(n, knots...): the n-th knot, the end of the range."""

    _imp_ = staticmethod(_end_value)
    _pyvalue = staticmethod(_end_value)

    def _ccode(self, printer):
        n, knots = printer._print(self.args[0]), [printer._print(a) for a in self.args[1:]]
        text = knots[-1]
        for i in range(len(knots) - 2, 0, -1):  # n < i + 1.5: the (i + 1)-th knot, index i
            text = f"{n} < {printer._lit(i + 1.5)} ? {knots[i]} : {text}"
        return f"({text})"


def _end_str(self, printer):
    return f"wp_s_<{printer._print(self.args[0])} - 1>"


WpEnd._sympystr = _end_str


class WpCount(_Numeric):
    """WpCount(n, nmax): 1 where n is an integer in [2, nmax], else -1 (a positive check)."""

    _imp_ = staticmethod(_count_value)
    _pyvalue = staticmethod(_count_value)

    def _ccode(self, printer):
        n, top = printer._print(self.args[0]), printer._lit(int(self.args[1]))
        return (
            f"(({n} >= {printer._lit(2)} && {n} <= {top} && {n} == (cc_real)(int){n}) "
            f"? {printer._lit(1)} : {printer._lit(-1)})"
        )


class WpGap(_Numeric):
    """WpGap(n, i, a, b): b - a where knot interval i is used (i + 1 < n), else 1 (a positive check)."""

    _imp_ = staticmethod(_gap_value)
    _pyvalue = staticmethod(_gap_value)

    def _ccode(self, printer):
        n, a, b = (printer._print(x) for x in (self.args[0], self.args[2], self.args[3]))
        return f"({n} > {printer._lit(int(self.args[1]) + 1.5)} ? {b} - {a} : {printer._lit(1)})"


# -- the scene's waypoints ----------------------------------------------------------------------


@dataclass
class Waypoints:
    coords: list[str]  # the given coordinates, in x, y, theta order
    nmax: int  # max_waypoints
    knots: list[float]  # the file's (defaults)
    values: dict[str, list[float]]

    def field(self, what, i):
        return f"{PREFIX}{what}_{i}"

    @property
    def count_field(self):
        return f"{PREFIX}n"

    def fields(self):
        """(name, default, doc) of every runtime field, in NAME_params order: knots, values, count."""
        n, out = len(self.knots), []
        for i in range(self.nmax):
            v = self.knots[i] if i < n else self.knots[-1] + (i - n + 1)  # unused slots: finite
            out.append(
                (self.field("s", i), v, f"waypoint knot {i} (s)" if i else "waypoint knot 0 (s): the path's start")
            )
        for c in self.coords:
            vals = self.values[c]
            for i in range(self.nmax):
                out.append((self.field(c, i), vals[i] if i < n else vals[-1], f"{c} at waypoint {i}"))
        out.append((self.count_field, float(n), f"waypoints in use (2 .. {self.nmax}): knots 0 .. wp_n - 1"))
        return out

    def args(self, symbols):
        knots = [symbols[self.field("s", i)] for i in range(self.nmax)]
        return symbols[self.count_field], knots

    def pose(self, symbols, s):
        """{coordinate: WpSpline(j, 0, s, ...)} for the given coordinates."""
        n, knots = self.args(symbols)
        out = {}
        for j, c in enumerate(self.coords):
            vals = [symbols[self.field(c, i)] for i in range(self.nmax)]
            out[c] = WpSpline(j, 0, s, n, *knots, *vals)
        return out

    def s_range(self, symbols):
        n, knots = self.args(symbols)
        return knots[0], WpEnd(n, *knots)

    def checks(self, symbols):
        """(name, expression) of the positive checks of NAME_check_params."""
        n, knots = self.args(symbols)
        out = [("waypoint count wp_n", WpCount(n, self.nmax))]
        out += [(f"waypoint knots {i} < {i + 1}", WpGap(n, i, knots[i], knots[i + 1])) for i in range(self.nmax - 1)]
        return out

    @property
    def size(self):
        """The reals of the prepared spline in NAME_prepared's c (CC_SPLINE_SIZE)."""
        return 1 + self.nmax + 2 * len(self.coords) * self.nmax


def parse(r, pa, params, symbols, param_cls):
    """[path.waypoints] and path.max_waypoints: the Waypoints, their runtime fields appended to
    params and symbols; None without waypoints."""
    if "waypoints" not in pa:
        if "max_waypoints" in pa:
            r.fail("path.max_waypoints", "given without path.waypoints")
        return None
    wp = r.table(pa, "path.waypoints")
    r.known(wp, "path.waypoints", {"s", *COORDS})
    for k in ("s", "range"):
        if k in pa:
            r.fail(f"path.{k}", "not with path.waypoints: s is the waypoints' knot parameter and the range their span")
    knots = _numbers(r, wp, "s")
    if len(knots) < 2:
        r.fail("path.waypoints.s", "expected at least two knots")
    for i in range(len(knots) - 1):
        if not knots[i + 1] > knots[i]:
            r.fail(
                f"path.waypoints.s[{i + 1}]", f"the knots must increase strictly: {knots[i + 1]:g} after {knots[i]:g}"
            )
    coords = [c for c in COORDS if c in wp]
    if not coords:
        r.fail("path.waypoints", f"expected the waypoints of at least one of {', '.join(COORDS)}")
    values = {}
    for c in coords:
        values[c] = _numbers(r, wp, c)
        if len(values[c]) != len(knots):
            r.fail(
                f"path.waypoints.{c}",
                f"expected {len(knots)} values (one per knot of path.waypoints.s), got {len(values[c])}",
            )
    nmax = pa.get("max_waypoints", len(knots))
    if isinstance(nmax, bool) or not isinstance(nmax, int) or not len(knots) <= nmax <= MAX_WAYPOINTS:
        r.fail("path.max_waypoints", f"expected an integer from {len(knots)} (the waypoints given) to {MAX_WAYPOINTS}")
    out = Waypoints(coords, nmax, knots, values)
    for name, default, doc in out.fields():
        if name in symbols:
            r.fail(f"parameters.{name}", f"{name!r} is a field of path.waypoints: rename the parameter")
        params.append(param_cls(name, default, doc, ""))
        symbols[name] = sp.Symbol(name, real=True)
    return out


def _numbers(r, wp, key):
    v = wp.get(key)
    if not isinstance(v, list) or not v:
        r.fail(f"path.waypoints.{key}", "expected a list of numbers")
    if len(v) > MAX_WAYPOINTS:
        r.fail(f"path.waypoints.{key}", f"at most {MAX_WAYPOINTS} waypoints")
    return [r.number(x, f"path.waypoints.{key}[{i}]") for i, x in enumerate(v)]


# -- the C of the generated scene ------------------------------------------------------------------


@dataclass(frozen=True)
class SplineView:
    """What templates/scene.c.j2 adds for waypoints: NAME_prepare's lines that prepare the spline in
    NAME_prepared's c from offset `off` (size reals), and the kernels' first lines that evaluate it at s."""

    size: int
    off: int
    ncoord: int
    nmax: int
    prep: list[str]
    eval: list[str]
    decl: list[str]  # NAME_set_waypoints in the header (its real type)
    body: list[str]  # and in the .c (cc_real)


def view(sc, printer, nhoist, pfx):
    """The SplineView of scene sc (printer: the model's, its names the fields' C text)."""
    wp = sc.waypoints
    off = nhoist if nhoist else 1  # NAME_NPREP's first part (at least 1)
    name = printer.names

    def rows(items):
        return [", ".join(items[i : i + 4]) for i in range(0, len(items), 4)]

    knots = [name[sc.symbols[wp.field("s", i)]] for i in range(wp.nmax)]
    vals = [name[sc.symbols[wp.field(c, i)]] for c in wp.coords for i in range(wp.nmax)]
    nc = len(wp.coords)
    prep = [
        "{ /* the waypoints' spline (runtime/cc_spline.h), once the checks passed */",
        f"    const cc_real knots[{wp.nmax}] = {{",
    ] + [f"        {r}," for r in rows(knots)]
    prep[-1] = prep[-1][:-1]
    prep += ["    };", f"    const cc_real vals[{nc * wp.nmax}] = {{"] + [f"        {r}," for r in rows(vals)]
    prep[-1] = prep[-1][:-1]
    prep += [
        "    };",
        f"    (void)cc_spline_prepare((int){name[sc.symbols[wp.count_field]]}, {wp.nmax}, {nc}, knots, vals, "
        f"c + {off});",
        "}",
    ]
    ev = [
        f"cc_real spl[{4 * nc}] = {{ {printer._lit(0)} }}; /* {', '.join(wp.coords)}: the spline and its "
        "s-derivatives at s */",
        f"(void)cc_spline_eval(((const {pfx}_prepared *)vpp)->c + {off}, {wp.nmax}, {nc}, s, spl);",
    ]
    return SplineView(wp.size, off, nc, wp.nmax, prep, ev, *setter(sc, pfx, "double"))


def residual_outputs(kin, subst, ctype):
    """The contacts' position residuals along the runtime spline (those not 0 by their form) and their
    magnitudes (rounding.magnitude), as outputs res_i, mag_i of the kinematics kernel's CSE block
    (sharing its trigonometry); residual_tests tests them."""
    from . import rounding

    res = [e for ck in kin.contacts for e in ck.position if as_expr(e).xreplace(subst) != 0]
    return [(f"const {ctype} res_{i}", e) for i, e in enumerate(res)] + [
        (f"const {ctype} mag_{i}", rounding.magnitude(e)) for i, e in enumerate(res)
    ]


def residual_tests(printer, n):
    """The kinematics kernel's test of residual_outputs (n of them), before its return: CONTACT where
    a residual exceeds CC_CONE_TOL_PATH times (1 + its magnitude) (NaN compares false: a closed form
    out of its reach stays the kernel's DOMAIN)."""
    if not n:
        return []
    one = printer._lit(1)
    conds = [f"CC_FABS(res_{i}) > CC_CONE_TOL_PATH * ({one} + mag_{i})" for i in range(n)]
    return [
        "if (" + "\n        || ".join(conds) + ") {",
        "    return CC_CONE_CONTACT; /* the waypoints break a contact (position residual) */",
        "}",
    ]


def setter(sc, pfx, real):
    """NAME_set_waypoints: its declaration (header type `real`) and its definition (the .c's cc_real):
    n waypoints from arrays (knots, then one array per given coordinate) into the fields, then
    NAME_check_params' status; BAD_ARG (p unchanged) for a NULL pointer or n outside [2, max]."""
    wp = sc.waypoints
    args = ["s"] + list(wp.coords)

    def sig(t):
        return f"int {pfx}_set_waypoints({pfx}_params *p, int n, " + ", ".join(f"const {t} *{a}" for a in args) + ")"

    def table(a):
        what = "s" if a == "s" else a
        return (
            f"        cc_real *const f_{a}[{wp.nmax}] = {{ "
            + ", ".join(f"&p->{wp.field(what, i)}" for i in range(wp.nmax))
            + " };"
        )

    nulls = " || ".join(f"!{a}" for a in ["p"] + args)
    body = [
        sig("cc_real"),
        "{",
        f"    if ({nulls} || n < 2 || n > {wp.nmax}) {{",
        f"        return {pfx.upper()}_BAD_ARG;",
        "    }",
        "    {",
        "        int i;",
    ] + [table(a) for a in args]
    body += [
        "        for (i = 0; i < n; ++i) {",
        "            " + " ".join(f"*f_{a}[i] = {a}[i];" for a in args),
        "        }",
        "    }",
        f"    p->{wp.count_field} = (cc_real)n;",
        f"    return {pfx}_check_params(p);",
        "}",
    ]
    decl = [
        f"/* [path.waypoints] from arrays: n waypoints (2 .. {pfx.upper()}_MAX_WAYPOINTS), the knots s[n] and "
        f"{', '.join(f'{c}[n]' for c in wp.coords)},",
        f" * into p's fields wp_* (wp_n = n), then {pfx}_check_params(p)'s status; BAD_ARG for a NULL pointer "
        "or n out of range (p unchanged) */",
        f"#define {pfx.upper()}_MAX_WAYPOINTS {wp.nmax}",
        sig(real) + ";",
    ]
    return decl, body
