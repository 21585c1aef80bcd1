"""Property tests of the scene-expression parser (codegen/scene/expr.py).

- Well-formed expressions over the whitelist, drawn at random as syntax trees, parse to exactly the
  SymPy expression built from the same tree with SymPy's operators (what SymPy's own parser
  produced before), and to the value the independent reference evaluator (tests/reference.py,
  Python's ast) computes.
- Random and hostile strings are refused or accepted within 1 s and never execute anything: a
  sentinel file that the hostile fragments try to create is never created, and nothing but
  ExprError ever escapes.
"""

import ast
import math
import os
import time
from pathlib import Path

import pytest
import sympy as sp
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import reference as R
from codegen.scene import expr

SYMS = {n: sp.Symbol(n, real=True) for n in ("a", "b", "h", "l")}
VALUES = {"a": 0.7, "b": 1.3, "h": 0.4, "l": 2.1}
SENTINEL = Path("/tmp/SENTINEL_contactgen_expr")

# -- well-formed expressions: (text, SymPy built from the same tree) ----------------------------

leaf = st.one_of(
    st.sampled_from(sorted(SYMS)).map(lambda n: (n, SYMS[n])),
    st.integers(1, 999).map(lambda i: (str(i), sp.Integer(i))),
    st.sampled_from(["0.5", "2.5", "0.844", "1e-3", "3.25e2", "0.0"]).map(lambda t: (t, sp.Float(t))),
    st.just(("pi", sp.pi)),
)

UNARY_FUNCS = ["sin", "cos", "atan", "exp", "sqrt"]


INVALID = sp.Symbol("INVALID")  # marks a tree SymPy cannot build; it propagates and is filtered


def _safe(f):
    def g(*args):
        if any(isinstance(a, sp.Basic) and a.has(INVALID) for a in args):
            return INVALID
        try:
            return f(*args)
        except (ZeroDivisionError, TypeError):  # Float / Float(0.0); a comparison with nan
            return INVALID

    return g


_div = _safe(lambda x, y: x / y)


def _extend(children):
    binary = st.tuples(st.sampled_from(["+", "-", "*", "/"]), children, children).map(
        lambda t: (
            f"({t[1][0]} {t[0]} {t[2][0]})",
            {"+": lambda x, y: x + y, "-": lambda x, y: x - y, "*": lambda x, y: x * y, "/": _div}[t[0]](
                t[1][1], t[2][1]
            ),
        )
    )
    power = st.tuples(children, st.sampled_from(["2", "3", "-1", "0.5"])).map(
        lambda t: (f"({t[0][0]})**{t[1]}", t[0][1] ** (sp.Integer(t[1]) if "." not in t[1] else sp.Float(t[1])))
    )
    neg = children.map(lambda c: (f"-({c[0]})", -c[1]))
    call = st.tuples(st.sampled_from(UNARY_FUNCS), children).map(
        lambda t: (f"{t[0]}({t[1][0]})", _safe(getattr(sp, t[0]))(t[1][1]))
    )
    atan2 = st.tuples(children, children).map(
        lambda t: (f"atan2({t[0][0]}, {t[1][0]})", _safe(sp.atan2)(t[0][1], t[1][1]))
    )
    return st.one_of(binary, power, neg, call, atan2)


trees = st.recursive(leaf, _extend, max_leaves=12)


def _admissible(e):
    if e.has(INVALID, sp.zoo, sp.nan, sp.oo, -sp.oo, sp.I) or e.atoms(sp.AccumBounds):
        return False
    return all(a == 0 or 1e-100 < abs(float(a)) < 1e100 for a in e.atoms(sp.Number))


def _well_conditioned(text):
    """The float reference rounds: sin/cos/exp of a large argument, or atan2 on its branch cut
    (y = 0, x < 0, where a rounding residue such as sin(pi) = 1.2e-16 flips pi to -pi), cannot be
    compared with the exact value. Those trees are checked by their structure only. Judged on the
    text's own calls (SymPy has folded them away in the tree)."""
    for node in ast.walk(ast.parse(text, mode="eval")):
        if not isinstance(node, ast.Call):
            continue
        try:
            args = [R.evaluate(ast.unparse(a), VALUES) for a in node.args]
        except (ValueError, ZeroDivisionError, OverflowError, TypeError):
            return False
        if any(not math.isfinite(v) or abs(v) > 50 for v in args):
            return False
        if node.func.id == "atan2" and abs(args[0]) < 1e-6 and args[1] < 0:
            return False
    return True


@settings(max_examples=300, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(trees)
def test_well_formed_expressions_parse_to_the_tree_built_with_sympy(tree):
    text, want = tree
    assume(_admissible(want))
    assume(len(text) <= expr.MAX_LENGTH)
    try:
        got = expr.parse(text, SYMS)
    except expr.ExprError as e:
        # refused only for a stated bound (depth, a constant's magnitude, a non-real constant)
        assert any(
            w in str(e)
            for w in ("nested", "constant", "finite real", "larger than", "non-positive power", "division by zero")
        ), (text, e)
        return
    assert got == want, (text, got, want)
    # and the independent evaluator agrees on the value where it is a real number
    try:
        ref = R.evaluate(text, VALUES)
    except (ValueError, ZeroDivisionError, OverflowError, TypeError):  # outside the reals
        return
    subs = {SYMS[k]: v for k, v in VALUES.items()}
    val = complex(sp.N(got.subs(subs), 17))
    if math.isfinite(ref) and _well_conditioned(text) and abs(val.imag) < 1e-12 and abs(ref) < 1e12:
        # the reference rounds in floats: sin(pi + 256**3) is off by 1e-9, sqrt(sin(pi)) by 1e-8
        assert val.real == pytest.approx(ref, rel=1e-6, abs=1e-6), text


# -- hostile and random strings -------------------------------------------------------------------

HOSTILE = [
    f"__import__('os').system('touch {SENTINEL}')",
    f"open('{SENTINEL}', 'w')",
    "eval",
    "exec",
    "compile",
    "lambda: 0",
    "().__class__.__bases__[0].__subclasses__()",
    "globals()",
    "getattr",
    "import os",
    "9**9**9",
    "10**5000",
    "factorial(10**8)",
    "(",
    ")",
    "**",
    "*",
    "/",
    "-",
    "+",
    ",",
    ".",
    "[",
    "]",
    "{",
    "}",
    "'",
    '"',
    "\\",
    "\n",
    "\x00",
    "\u202e",
    "m",
    "a",
    "pi",
    "sin(",
    "atan2(a, ",
    "1e308",
    "1e-320",
    "0x1f",
    "1_000",
    "True",
    "None",
    "I",
    "E",
    "oo",
    "zoo",
    "nan",
    "Symbol('x')",
    "S(1)",
    "Integer(9)**99",
    "a if b else h",
    "a @ b",
    "a // b",
    "a % b",
    "~a",
    "a ^ b",
    "a << 99",
    ";",
    "#",
    ":=",
    "await",
    "yield",
]


@settings(max_examples=400, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(
    st.one_of(
        st.lists(st.sampled_from(HOSTILE), min_size=1, max_size=8).map(" ".join),
        st.lists(st.sampled_from(HOSTILE), min_size=1, max_size=8).map("".join),
        st.text(max_size=200),
        st.text(alphabet="0123456789.eE+-*/()asinco2 ,pi", max_size=120),
    )
)
def test_hostile_strings_never_execute_and_are_decided_quickly(text):
    t0 = time.perf_counter()
    try:
        v = expr.parse(text, SYMS)
        assert isinstance(v, sp.Expr)
        assert v.free_symbols <= set(SYMS.values())
    except expr.ExprError:
        pass
    assert time.perf_counter() - t0 < 1.0, text
    assert not SENTINEL.exists()


def test_the_bounds_are_refused_in_milliseconds():
    for text in (
        "9**9**9",
        "factorial(10**8)",
        "m*10**5000",
        "(" * 5000 + "m" + ")" * 5000,
        "+".join(["m"] * 5000),
        "2**2**2**2**2**2",
        "(10**60)**(10**60)",
    ):
        t0 = time.perf_counter()
        with pytest.raises(expr.ExprError):
            expr.parse(text, {"m": sp.Symbol("m", real=True)})
        assert time.perf_counter() - t0 < 0.05, text


def test_the_parser_module_calls_no_evaluator():
    src = Path(expr.__file__).read_text()
    code = "\n".join(ln for ln in src.splitlines() if not ln.lstrip().startswith(("#", "`")))
    import re

    calls = re.findall(r"(?<![\w.])(eval|exec|sympify|parse_expr|compile|__import__)\s*\(", code)
    assert not calls, calls


@pytest.fixture(autouse=True, scope="module")
def _no_sentinel():
    if SENTINEL.exists():
        os.unlink(SENTINEL)
    yield
    assert not SENTINEL.exists()


def test_zero_literals_are_numbers_not_out_of_range_constants():
    """SymPy's Float(0) != 0: a zero written as 0.0 is a number like 0, and division by it is refused."""
    m = sp.Symbol("m", real=True)
    assert float(expr.parse("0.0", {})) == 0.0 and float(expr.parse("-0.0", {})) == 0.0
    assert expr.parse("m*0.0 + 1", {"m": m}) == 1
    for text in ("1/0.0", "m/(2.5 - 2.5)", "log(0.0)"):
        with pytest.raises(expr.ExprError):
            expr.parse(text, {"m": m})
