"""The one place that decides how SymPy expressions are spelled in C.

- integer powers become products (x*x, 1.0/(x*x*x)); never pow(x, 2)
- pi and other constants are literals (M_PI is not C99)
- single precision: literals get an f suffix and sinf/cosf/sqrtf are used
- neutral (the generated scenes): one text for both precisions, literals as
  CC_R(x) and calls as CC_SIN(...) (runtime/cc_real.h: x or xf, sin or sinf)
- symbols are mapped to C lvalues (p->w, q[2], ...) by the caller
"""

import sympy as sp
from sympy.printing.c import C99CodePrinter

from ..errors import UnprintableError

FUNCS = ("sin", "cos", "tan", "asin", "acos", "atan", "atan2", "sqrt", "exp", "log", "fabs")


class CPrinter(C99CodePrinter):
    def __init__(self, names, single=False, neutral=False):
        super().__init__({"strict": False, "math_macros": {}})
        self.names = names  # sympy Symbol -> C text
        self.single = single and not neutral
        self.neutral = neutral

    # -- spelling of numbers --------------------------------------------------
    def _lit(self, v):
        # neutral: the shortest text that reads back as the same double (repr)
        txt = repr(float(v)) if self.neutral else ("%.9g" if self.single else "%.17g") % float(v)
        if "e" not in txt and "." not in txt and "inf" not in txt and "nan" not in txt:
            txt += ".0"
        if self.neutral:
            return f"CC_R({txt})"  # parenthesised: a baked -2.2 negated is -(-2.2)
        return txt + ("f" if self.single else "")

    def _print_Float(self, expr):
        return self._lit(expr)

    def _print_Integer(self, expr):
        return self._lit(int(expr))

    def _print_Rational(self, expr):
        return f"({self._lit(expr.p)}/{self._lit(expr.q)})"

    def _print_Pi(self, expr):
        return self._lit(sp.pi.evalf(20))

    def _print_Exp1(self, expr):
        return self._lit(sp.E.evalf(20))

    def _print_Half(self, expr):
        return self._lit(0.5)

    def _print_NegativeOne(self, expr):
        return self._lit(-1)

    def _print_One(self, expr):
        return self._lit(1)

    def _print_Zero(self, expr):
        return self._lit(0)

    def _print_Symbol(self, expr):
        if expr in self.names:
            return self.names[expr]
        raise KeyError(f"symbol {expr} has no C name")

    # -- functions -------------------------------------------------------------
    def _fn(self, name, *args):
        name = "CC_" + name.upper() if self.neutral else name + ("f" if self.single else "")
        return f"{name}({', '.join(self._print(a) for a in args)})"

    def _print_Function(self, expr):
        name = type(expr).__name__
        if name in FUNCS:
            return self._fn(name, *expr.args)
        raise UnprintableError(f"no C spelling for {name}")

    def _refuse(self, expr):
        raise UnprintableError(f"no C spelling for {expr}")

    # constants other than pi and e, the imaginary unit and the infinities never reach C
    _print_NumberSymbol = _print_ImaginaryUnit = _print_Infinity = _print_NegativeInfinity = _refuse
    _print_ComplexInfinity = _print_NaN = _refuse

    def _print_not_supported(self, expr):
        raise UnprintableError(f"no C spelling for {type(expr).__name__}")

    _print_sin = _print_cos = _print_tan = _print_asin = _print_acos = _print_atan = _print_Function
    _print_exp = _print_log = _print_Function

    def _print_atan2(self, expr):
        return self._fn("atan2", *expr.args)

    def _print_Abs(self, expr):
        return self._fn("fabs", expr.args[0])

    def _print_Pow(self, expr):
        b, e = expr.base, expr.exp
        bs = self.parenthesize(b, sp.printing.precedence.PRECEDENCE["Mul"] + 1)
        if e.is_Integer:
            n = int(e)
            if n == 0:
                return self._lit(1)
            prod = "*".join([bs] * abs(n))
            if n > 0:
                return prod if n == 1 else f"({prod})"
            return f"({self._lit(1)}/({prod}))"
        if e == sp.Rational(1, 2):
            return self._fn("sqrt", b)
        if e == sp.Rational(-1, 2):
            return f"({self._lit(1)}/{self._fn('sqrt', b)})"
        if e.is_Rational and e.q == 2:
            n = int(e.p)
            root = self._fn("sqrt", b)
            powi = "*".join([bs] * ((abs(n) - 1) // 2))
            v = f"{root}*{powi}" if powi else root
            return f"({v})" if n > 0 else f"({self._lit(1)}/({v}))"
        return self._fn("pow", b, e)
