"""Expression strings of a scene file -> SymPy, through a whitelist.

A scene file is data, never code: nothing here hands scene text to Python's
evaluator (`eval`, `exec`, `sympify`, `parse_expr`). The grammar is small and
parsed by hand into a syntax tree, then the SymPy expression is built from the
tree with SymPy's own operators, so a well-formed expression gives exactly the
expression `parse_expr` would have given (Python's precedence and
associativity, `**` binding tighter than unary minus on its left):

    expr   := term   (("+" | "-") term)*
    term   := unary  (("*" | "/") unary)*
    unary  := ("+" | "-") unary | power
    power  := atom ("**" unary)?
    atom   := NUMBER | NAME | NAME "(" expr ("," expr)* ")" | "(" expr ")"

Admitted: int and float literals of bounded size, the names the caller allows
(the scene's parameters, and `s` in path expressions), the constant `pi`, and
calls of the functions in FUNCTIONS with their arity. Everything else is
refused with an ExprError that says what and where. Length, nesting depth,
literals and the magnitude of constant powers are bounded, so no input can make
the parser or SymPy run for long (`9**9**9` is refused, not computed).
"""

import math
import re
from dataclasses import dataclass

import sympy as sp

# name -> (SymPy function, number of arguments)
FUNCTIONS = {
    "sin": (sp.sin, 1),
    "cos": (sp.cos, 1),
    "tan": (sp.tan, 1),
    "asin": (sp.asin, 1),
    "acos": (sp.acos, 1),
    "atan": (sp.atan, 1),
    "atan2": (sp.atan2, 2),
    "sqrt": (sp.sqrt, 1),
    "exp": (sp.exp, 1),
    "log": (sp.log, 1),
}
CONSTANTS = {"pi": sp.pi}

MAX_LENGTH = 1000  # characters of one expression string
MAX_DEPTH = 32  # nesting of parentheses, unary signs and powers
MAX_DIGITS = 18  # digits of one literal (mantissa)
MAX_LITERAL = 1e15  # |literal| (a scene's numbers are physical quantities)
MAX_MAGNITUDE = 1e100  # |any number| SymPy folds while building (e.g. 10**20)
MAX_EXPONENT = 64  # |exponent| of a power with a numeric exponent
MAX_NODES = 400  # operators and operands in one expression

_TOKEN = re.compile(
    r"""
    (?P<ws>[ \t]+)
  | (?P<num>(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?)
  | (?P<name>[A-Za-z][A-Za-z0-9_]*)
  | (?P<op>\*\*|[-+*/(),])
""",
    re.VERBOSE,
)


class ExprError(ValueError):
    """An expression string the whitelist refuses (the message says why)."""


@dataclass(frozen=True)
class Token:
    kind: str  # "num", "name", "op", "end"
    text: str
    pos: int


def tokenize(text):
    if len(text) > MAX_LENGTH:
        raise ExprError(f"expression longer than {MAX_LENGTH} characters")
    out, i = [], 0
    while i < len(text):
        m = _TOKEN.match(text, i)
        if m is None:
            ch = text[i]
            shown = repr(ch) if ch.isprintable() else f"U+{ord(ch):04X}"
            raise ExprError(f"unexpected character {shown} at position {i + 1}")
        if m.lastgroup != "ws":
            out.append(Token(m.lastgroup, m.group(), i))
        i = m.end()
    out.append(Token("end", "", len(text)))
    return out


class _Parser:
    """Recursive descent over the tokens with an explicit depth bound."""

    def __init__(self, tokens, names):
        self.toks, self.i, self.names, self.depth, self.nodes = tokens, 0, names, 0, 0

    # -- helpers ------------------------------------------------------------
    def peek(self):
        return self.toks[self.i]

    def take(self):
        t = self.toks[self.i]
        self.i += 1
        return t

    def expect(self, text):
        t = self.take()
        if t.text != text:
            got = "the end" if t.kind == "end" else repr(t.text)
            raise ExprError(f"expected {text!r} at position {t.pos + 1}, found {got}")

    def enter(self):
        self.depth += 1
        if self.depth > MAX_DEPTH:
            raise ExprError(f"nested more than {MAX_DEPTH} levels deep")

    def node(self, value):
        self.nodes += 1
        if self.nodes > MAX_NODES:
            raise ExprError(f"more than {MAX_NODES} operators and operands")
        return _bounded(value)

    # -- grammar ------------------------------------------------------------
    def expr(self):
        v = self.term()
        while self.peek().text in ("+", "-"):
            op = self.take().text
            w = self.term()
            v = self.node(v + w if op == "+" else v - w)
        return v

    def term(self):
        v = self.unary()
        while self.peek().text in ("*", "/"):
            op = self.take().text
            t = self.peek()
            w = self.unary()
            if op == "/" and w.is_number and complex(sp.N(w)) == 0:
                raise ExprError(f"division by zero at position {t.pos + 1}")
            v = self.node(v * w if op == "*" else v / w)
        return v

    def unary(self):
        if self.peek().text in ("+", "-"):
            op = self.take().text
            self.enter()
            v = self.unary()
            self.depth -= 1
            return self.node(-v if op == "-" else +v)
        return self.power()

    def power(self):
        base = self.atom()
        if self.peek().text != "**":
            return base
        t = self.take()
        self.enter()
        exp = self.unary()
        self.depth -= 1
        return self.node(_power(base, exp, t.pos))

    def atom(self):
        t = self.take()
        if t.kind == "num":
            return self.node(_number(t))
        if t.kind == "name":
            if self.peek().text == "(":
                return self.call(t)
            if t.text in CONSTANTS:
                return self.node(CONSTANTS[t.text])
            if t.text in self.names:
                return self.node(self.names[t.text])
            if t.text in FUNCTIONS:
                raise ExprError(f"function {t.text} at position {t.pos + 1} needs its argument in parentheses")
            raise ExprError(f"unknown name {t.text!r}")
        if t.text == "(":
            self.enter()
            v = self.expr()
            self.expect(")")
            self.depth -= 1
            return v
        got = "end of the expression" if t.kind == "end" else repr(t.text)
        raise ExprError(f"unexpected {got} at position {t.pos + 1}")

    def call(self, name):
        if name.text not in FUNCTIONS:
            known = ", ".join(sorted(FUNCTIONS))
            raise ExprError(f"unknown function {name.text!r}; the functions are {known}")
        fn, arity = FUNCTIONS[name.text]
        self.expect("(")
        self.enter()
        args = [self.expr()]
        while self.peek().text == ",":
            self.take()
            args.append(self.expr())
        self.expect(")")
        self.depth -= 1
        if len(args) != arity:
            raise ExprError(f"{name.text} takes {arity} argument{'s' if arity > 1 else ''}, got {len(args)}")
        if name.text == "log" and args[0].is_number and complex(sp.N(args[0])) == 0:
            raise ExprError("log(0) is not finite")
        return self.node(fn(*args))


def _number(tok):
    mantissa = re.split(r"[eE]", tok.text)[0]
    if sum(c.isdigit() for c in mantissa) > MAX_DIGITS:
        raise ExprError(f"literal {tok.text} has more than {MAX_DIGITS} digits")
    is_int = re.fullmatch(r"[0-9]+", tok.text) is not None
    if is_int:
        v = sp.Integer(int(tok.text))
    else:
        f = float(tok.text)
        if not math.isfinite(f) or (f != 0 and not (1e-300 < abs(f))):
            raise ExprError(f"literal {tok.text} is not a normal finite number")
        v = sp.Float(tok.text)  # as SymPy's own parser spells a float literal
    if abs(float(v)) > MAX_LITERAL:
        raise ExprError(f"literal {tok.text} is larger than {MAX_LITERAL:g}")
    return v


def _power(base, exp, pos):
    if exp.is_number:
        e = complex(sp.N(exp, 17))
        if not math.isfinite(e.real) or e.imag != 0:
            raise ExprError(f"the exponent at position {pos + 1} is not a finite real number")
        if abs(e.real) > MAX_EXPONENT:
            raise ExprError(f"exponent {e.real:g} at position {pos + 1} is larger than {MAX_EXPONENT}")
        if base.is_number:
            b = complex(sp.N(base, 17))
            if b == 0 and e.real <= 0:
                raise ExprError(f"0 to a non-positive power at position {pos + 1}")
            if b != 0 and abs(e.real) * math.log10(abs(b)) > math.log10(MAX_MAGNITUDE):
                raise ExprError(f"the power at position {pos + 1} is larger than {MAX_MAGNITUDE:g}")
    return base**exp


def _bounded(v):
    """Refuse numbers SymPy folded beyond what a C double spells sensibly."""
    if v.has(sp.zoo, sp.nan, sp.oo, -sp.oo):
        raise ExprError("the expression is not finite")
    if not v.free_symbols:
        try:
            z = complex(sp.N(v, 17))
        except (TypeError, ValueError, OverflowError):
            raise ExprError("the expression is not a number") from None
        if not (math.isfinite(z.real) and math.isfinite(z.imag)) or abs(z.imag) > 1e-15 * max(1.0, abs(z.real)):
            raise ExprError(f"the expression is not a finite real number ({sp.sstr(v)[:40]})")
    for a in v.atoms(sp.Number):
        if float(a) != 0.0 and not (1 / MAX_MAGNITUDE < abs(float(a)) < MAX_MAGNITUDE):  # Float(0) != 0 in SymPy
            raise ExprError(f"a constant of the expression is outside [1e-100, 1e100]: {float(a):.3g}")
    return v


def parse(text, names):
    """The SymPy expression of `text` over `names` (str -> sympy Symbol); ExprError if refused."""
    if not isinstance(text, str):
        raise ExprError(f"expected a string, got {type(text).__name__}")
    toks = tokenize(text)
    if len(toks) == 1:
        raise ExprError("empty expression")
    p = _Parser(toks, names)
    v = p.expr()
    t = p.peek()
    if t.kind != "end":
        raise ExprError(f"unexpected {t.text!r} at position {t.pos + 1}")
    return v
