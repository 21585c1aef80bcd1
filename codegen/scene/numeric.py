"""Numbers of scene-derived expressions, at bounded cost.

SymPy's ``N(e, 17)`` raises its working precision until the digits are right:
``cos(exp(exp(exp(exp(exp(0))))))`` needs about a million digits (the argument's
size in bits) and takes minutes. Here every expression is first evaluated in
double precision (complex floats, node by node, shared subexpressions once). Only
when every intermediate value is finite and moderate (|v| <= TAME, so no
argument reduction of a huge angle and no exp near overflow) is it handed to
``N(e, 17, maxn=MAXN)``: then its precision is capped (at most MAXN digits of
adaptive precision over arguments of at most about 100 bits), and its value is
the one the generator always used (the checked-in C and reports are unchanged).
Otherwise the double-precision value stands, inf or nan included: a value the
generator refuses or skips, as it would an overflow.
"""

import cmath
import math

import sympy as sp

TAME = 1e30  # |intermediate| up to which the bounded-precision SymPy evaluation is used
MAXN = 60  # digits: SymPy's cap on its adaptive working precision (its default is 100)

_NAN = complex(math.nan, math.nan)

_F1 = {
    sp.sin: cmath.sin,
    sp.cos: cmath.cos,
    sp.tan: cmath.tan,
    sp.asin: cmath.asin,
    sp.acos: cmath.acos,
    sp.atan: cmath.atan,
    sp.exp: cmath.exp,
    sp.log: cmath.log,
    sp.sinh: cmath.sinh,
    sp.cosh: cmath.cosh,
    sp.tanh: cmath.tanh,
    sp.Abs: abs,
    sp.re: lambda z: complex(z.real),
    sp.im: lambda z: complex(z.imag),
    sp.conjugate: lambda z: z.conjugate(),
    sp.sign: lambda z: complex(0.0) if z == 0 else z / abs(z),
}


def _atan2(y, x):
    if y.imag != 0 or x.imag != 0:
        return _NAN
    return complex(math.atan2(y.real, x.real))


def _node(e, vals):
    """The double value of node e from its arguments' values (vals); None: unknown node type."""
    if e.is_Number or e.is_NumberSymbol:
        return complex(e)
    if isinstance(e, sp.Add):
        return sum(vals, complex(0.0))
    if isinstance(e, sp.Mul):
        out = complex(1.0)
        for v in vals:
            out *= v
        return out
    if isinstance(e, sp.Pow):
        b, x = vals
        if b == 0:
            return complex(0.0) if x.real > 0 else _NAN
        if e.exp == sp.Rational(1, 2):
            return cmath.sqrt(b)
        return b**x
    if isinstance(e, sp.atan2):
        return _atan2(*vals)
    imp = getattr(type(e), "_numeric", None)  # a function of numbers with its own value (waypoints.py)
    if imp is not None:
        return imp(vals)
    fn = _F1.get(type(e))
    return fn(vals[0]) if fn is not None and len(vals) == 1 else None


def float_value(e, subs=None):
    """(complex value of e in double precision, whether every intermediate was tame)."""
    subs = subs or {}
    memo = {}
    tame = True
    stack = [(e, False)]
    while stack:
        node, ready = stack.pop()
        if node in memo:
            continue
        if node.is_Symbol:
            v = subs.get(node)
            memo[node] = _NAN if v is None else complex(v)
        elif not ready and node.args and not (node.is_Number or node.is_NumberSymbol):
            stack.append((node, True))
            stack.extend((a, False) for a in node.args if a not in memo)
            continue
        else:
            try:
                v = _node(node, [memo[a] for a in node.args] if node.args else [])
            except (OverflowError, ZeroDivisionError, ValueError, TypeError):
                v = _NAN
            if v is None:
                return _NAN, False
            memo[node] = v
        v = memo[node]
        if not (cmath.isfinite(v) and abs(v) <= TAME):
            tame = False
    return memo[e], tame


def as_expr(x):
    """x as a SymPy expression without parsing anything: a SymPy object as it is, a Python number as a
    SymPy number; anything else (a string from a scene file) is a TypeError, never evaluated."""
    if isinstance(x, sp.Basic):
        return x
    if isinstance(x, bool) or not isinstance(x, (int, float)):
        raise TypeError(f"not a SymPy expression or a number: {x!r}")
    return sp.Integer(x) if isinstance(x, int) else sp.Float(x)


def _bound(e, subs):
    """e with subs substituted: subs(), or at once (xreplace) where e has a function with its own value
    (codegen/scene/waypoints.py: a spline of the runtime waypoints), whose arguments SymPy's one-by-one
    substitution would leave half numeric on the way (atan2 of them then spends seconds on signs)."""
    if any(hasattr(type(f), "_numeric") for f in e.atoms(sp.Function)):
        return e.xreplace({k: as_expr(v) for k, v in subs.items()})
    return e.subs(subs)


def value(e, subs=None, digits=17):
    """The complex value of e (a SymPy expression, subs: symbol -> number) at bounded cost: SymPy's
    N(e, digits) with its precision capped where every intermediate is moderate, else double precision.
    nan where e is not a number (a free symbol, an operation SymPy and double both refuse)."""
    e = sp.sympify(e, strict=True)  # a SymPy expression or a number, never text
    v, tame = float_value(e, subs)
    if not tame:
        return v
    try:
        z = complex(sp.N(_bound(e, subs) if subs else e, digits, maxn=MAXN))
    except (TypeError, ValueError, ZeroDivisionError, OverflowError):
        return _NAN
    return z


def real(e, subs=None, digits=17):
    """value(e, subs, digits) as a float; nan unless finite and real (|imaginary part| <= 1e-12 of it, or of 1)."""
    z = value(e, subs, digits)
    if not (cmath.isfinite(z) and abs(z.imag) <= 1e-12 * max(1.0, abs(z.real))):
        return math.nan
    return z.real
