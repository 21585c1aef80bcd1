"""What a scene's names cannot be: the rules codegen/scene/scene.py applies to parameter and
joint names (`reserved_why`) and to the scene's name (`scene_name_why`).

A parameter becomes a field of NAME_params (and a Python attribute through cffi), so a
name must survive every build the C is compiled in: no keyword of C or C++, no
identifier the C and C++ standards reserve, no macro of any build (measured:
codegen/scene/reserved.py, the data file reserved_names.txt), nothing in the namespaces of
contactgen's own macros and of the scene's, nothing the expressions or the derivation
use, and no margin field the generator adds.
"""

import re

from . import expr as expr_parser
from . import reserved

# C and C++ keywords (the header is usable from C++), C11/C23 keywords included.
C_KEYWORDS = frozenset(
    """
    auto break case char const continue default do double else enum extern float for goto if inline int
    long register restrict return short signed sizeof static struct switch typedef union unsigned void
    volatile while _Bool _Complex _Imaginary _Alignas _Alignof _Atomic _Generic _Noreturn _Static_assert
    _Thread_local bool true false alignas alignof constexpr nullptr static_assert thread_local typeof
    typeof_unqual and and_eq asm bitand bitor catch char8_t char16_t char32_t class compl concept
    consteval constinit const_cast co_await co_return co_yield decltype delete dynamic_cast explicit
    export friend mutable namespace new noexcept not not_eq operator or or_eq private protected public
    reinterpret_cast requires static_cast template this throw try typeid typename using virtual wchar_t
    xor xor_eq
""".split()
)
# Prefixes the C standard reserves for macros of the headers the code includes (C23 7.33
# "future library directions": <float.h> FLT_, DBL_, LDBL_, DEC_; <math.h> FP_, MATH_;
# POSIX <math.h> M_; <stdint.h> INT*/UINT* ending in _MAX, _MIN, _C or _WIDTH): a
# later C library may add any of them, so none is measured once and for all.
LIBRARY_PREFIXES = ("M_", "FLT_", "DBL_", "LDBL_", "DEC_", "FP_", "MATH_")
STDINT_RE = re.compile(r"U?INT[A-Za-z0-9_]*_(MAX|MIN|C|WIDTH)")
# contactgen's own macro namespaces: the runtime (CC_*, cc_* of the float build, CCP_*)
# and the Python API's codegen/vec.c (CG_*, cg_*)
PROJECT_PREFIXES = ("CC_", "cc_", "CCP_", "ccp_", "CG_", "cg_")
# Names the derivation itself uses for its symbols (kinematics, path, phase).
DERIVATION_NAMES = frozenset({"s", "x", "y", "theta", "target_x", "target_y", "E", "I"})
DERIVATION_PREFIXES = ("d_", "dd_")
# The fields the generator adds to every scene's params struct (margin_delta,
# margin_delta_<contact>, margin_fmin_<contact>, margin_fmax: docs/c-interface.md, "Margins").
MARGIN_PREFIX = "margin_"


def macro_why(name):
    """Why `name` would not survive the preprocessor of some build (or None)."""
    if name.startswith("_") and len(name) > 1 and (name[1].isupper() or name[1] == "_") or "__" in name:
        return (
            "an identifier the C and C++ standards reserve (a double underscore, or _ and a capital): "
            "a macro of some compiler or C library"
        )
    if name in reserved.names():
        return f"a macro {reserved.table()[name]} (measured: codegen/scene/reserved_names.txt)"
    if name.startswith(PROJECT_PREFIXES):
        return "a macro prefix of contactgen's runtime and API (CC_*, cc_*, CCP_*, CG_*, cg_*)"
    if name.endswith("_t"):
        return "a type name: POSIX reserves names ending in _t (size_t, int8_t, ...) for the C library's types"
    if name.startswith(LIBRARY_PREFIXES) or STDINT_RE.fullmatch(name):
        return "a macro prefix the C library reserves (<math.h> M_*, FP_*; <float.h> DBL_*, FLT_*; INT*_MAX)"
    return None


def reserved_why(name, scene_name):
    """Why `name` cannot name a parameter or joint, or None."""
    if name in C_KEYWORDS:
        return "a C or C++ keyword"
    why = macro_why(name)
    if why:
        return why
    if name.upper().startswith(scene_name.upper() + "_") or name.upper() == scene_name.upper():
        return f"the prefix of the scene's own {scene_name.upper()}_* macros and functions"
    if name in expr_parser.FUNCTIONS or name in expr_parser.CONSTANTS:
        return "a function or constant of the expressions"
    if name in DERIVATION_NAMES or name.startswith(DERIVATION_PREFIXES):
        return "a name the derivation uses (s, x, y, theta, d_*, dd_*, ...)"
    if name.startswith(MARGIN_PREFIX):
        return (
            "a margin field the generator adds to every scene (margin_delta, margin_delta_<contact>, "
            "margin_fmin_<contact>, margin_fmax)"
        )
    return None


def scene_name_why(name):
    """Why `name` (lower case, digits, _) cannot prefix a scene's C names, or None: it is a
    keyword or a macro itself (the API passes it as -DCG_P=name), or NAME_x / name_x would
    be a macro somewhere."""
    if name in C_KEYWORDS:
        return "a C or C++ keyword"
    why = macro_why(name)
    if why:
        return why
    for form in (name + "_", name.upper() + "_"):
        hit = sorted(n for n in reserved.names() if n.startswith(form))
        if hit or form.startswith(PROJECT_PREFIXES) or form.startswith(LIBRARY_PREFIXES):
            return f"the prefix of macros of the C library or of contactgen ({(hit or [form + '*'])[0]})"
    return None
