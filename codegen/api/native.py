"""The Python API's C side: the runtime's status names, the API's errors, compiling a scene's
C with the runtime into a shared library and declaring it to cffi from its headers."""

from __future__ import annotations

import ast
import hashlib
import math
import os
import re
import subprocess
import tempfile
from collections.abc import Sequence
from pathlib import Path


import numpy as np

from .. import resources
from . import cache as _cache
from .cache import CacheError
from ..errors import ContactgenError


def _runtime_names():
    """The runtime's status, switch and phase names from cc_phase.h itself (one source of truth)."""
    text = (resources.runtime_dir() / "cc_phase.h").read_text()
    status, switch, phase = {}, {}, {}
    block = text[text.index("---- status codes") : text.index("---- policies")]
    for name, val in re.findall(r"^#define CC_(\w+)\s+(\d+)", block, re.M):
        status[int(val)] = name
    for name, val in re.findall(r"^#define CC_SW_(\w+)\s+(\d+)", text, re.M):
        switch[int(val)] = name
    for name, val in re.findall(r"^#define CC_PH_(\w+)\s+(\d+)", text, re.M):
        phase[int(val)] = name
    return status, switch, phase


STATUS_NAMES, SWITCH_NAMES, PHASE_NAMES = _runtime_names()


def _runtime_choices():
    """cc_config's enumerated fields: {field: {name: value}} from cc_phase.h's CC_POLICY_* and
    CC_RETREAT_* (names lower-cased: "max", "if_stuck", ...)."""
    text = (resources.runtime_dir() / "cc_phase.h").read_text()
    out = {}
    for field, prefix in (("policy", "CC_POLICY_"), ("allow_retreat", "CC_RETREAT_")):
        out[field] = {n.lower(): int(v) for n, v in re.findall(rf"^#define {prefix}(\w+)\s+(\d+)", text, re.M)}
    return out


CONFIG_CHOICES = _runtime_choices()
MODES = {"paper": 0, "consistent": 1}
# The physically consistent mode is the default everywhere; paper mode reproduces the paper's
# numbers and is asked for by name (it keeps the friction edges of s_dot > 0 when the object
# moves backward, so its plans can be physically wrong there: Plan.backward_sliding).
DEFAULT_MODE = "consistent"
MODE_CHOICES = ("consistent", "paper")
DIRECTIONS = (1, -1, 0)
CFLAGS = ["-std=c99", "-O2", "-fPIC", "-Wall", "-Wextra", "-pedantic", "-Werror"]


def status_name(st: int) -> str:
    return STATUS_NAMES.get(int(st), f"unknown status {int(st)}")


class PaperModeWarning(UserWarning):
    """A paper-mode plan moves backward over a sliding contact (its friction edges are those of
    forward motion there): see Plan.backward_sliding."""


class CompileError(ContactgenError):
    """The C compiler or preprocessor failed (the message has the command and its output)."""


class OutputError(ContactgenError):
    """generate() would replace files contactgen did not write (codegen/emit/output.py)."""


class StatusError(ContactgenError):
    """A C function returned a status other than OK: .function, .status, .status_name, .index, and
    .field: the parameter at fault of a NONFINITE or BAD_PARAM parameter set (else None)."""

    field: str | None = None

    def __init__(self, function: str, status: int, index: int | None = None, detail: str = "") -> None:
        self.function, self.status, self.status_name, self.index = function, int(status), status_name(status), index
        where = "" if index is None else f" at point {index}"
        super().__init__(f"{function} returned {self.status_name} ({self.status}){where}{detail}")


# ---------------------------------------------------------------- compiling


def cache_dir(override: str | os.PathLike[str] | None = None) -> Path:
    """The cache root: the argument, else $CONTACTGEN_CACHE, else the user cache directory."""
    if override is not None:
        return Path(override)
    if os.environ.get("CONTACTGEN_CACHE"):
        return Path(os.environ["CONTACTGEN_CACHE"])
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "contactgen"


def compiler(cc: str | None = None) -> str:
    """The C compiler: the argument, else $CC, else `cc`."""
    return cc or os.environ.get("CC") or "cc"


def _digest(parts):
    h = hashlib.sha256()
    for p in parts:
        h.update(p if isinstance(p, bytes) else str(p).encode())
        h.update(b"\0")
    return h.hexdigest()


def compile_shared(
    sources: Sequence[str | os.PathLike[str]],
    include_dirs: Sequence[str | os.PathLike[str]] = (),
    defines: Sequence[str] = (),
    out_dir: str | os.PathLike[str] | None = None,
    stem: str = "lib",
    flags: Sequence[str] = (),
    cc: str | None = None,
) -> Path:
    """Compile C sources into one shared library, cached under out_dir by the
    sources' and the include directories' headers' contents and the command.
    Returns its path, verified against the SHA-256 recorded when it was compiled (a
    library without a record or with another hash is compiled again, never returned;
    codegen/api/cache.py). Written atomically: concurrent builds are safe."""
    cc = compiler(cc)
    srcs = [Path(s) for s in sources]
    incs = [Path(d) for d in include_dirs]
    cmd_flags = CFLAGS + ["-shared"] + list(flags) + [f"-D{d}" for d in defines]
    parts: list[str | bytes] = [cc, *cmd_flags]
    for s in srcs:
        parts += [s.name, s.read_bytes()]
    for d in incs:
        for h in sorted(d.glob("*.h")):
            parts += [h.name, h.read_bytes()]
    key = _digest(parts)[:16]
    if out_dir is None:
        _cache.private_dir(cache_dir())
    out_dir = _cache.private_dir(Path(out_dir) if out_dir is not None else cache_dir() / "lib")
    so = _cache.verified(out_dir, stem, key)
    if so is not None:
        return so
    fd, tmp = tempfile.mkstemp(suffix=".so", prefix=f".{stem}-", dir=out_dir)
    os.close(fd)
    cmd = (
        [cc]
        + cmd_flags
        + [x for d in include_dirs for x in ("-I", str(d))]
        + ["-o", tmp]
        + [str(s) for s in sources]
        + ["-lm"]
    )
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        os.unlink(tmp)
        raise CompileError(f"{' '.join(cmd)}\nfailed:\n{r.stderr}")
    _cache.install(tmp, out_dir, stem, key)
    so = _cache.verified(out_dir, stem, key)
    if so is None:
        raise CacheError(
            f"{_cache.record_path(out_dir, stem, key)}: the library just compiled does not match "
            "its record (something else writes this cache); " + _cache.FIX
        )
    return so


def header_cdef(
    headers: Sequence[str | os.PathLike[str]],
    defines: Sequence[str] = (),
    cc: str | None = None,
    include_dirs: Sequence[str | os.PathLike[str]] = (),
) -> str:
    """cffi declarations of C headers: each header (and the project headers it
    includes, from its own directory or include_dirs) is preprocessed without its
    system #include <...> lines, so the sizes are substituted and the layout is
    the header's own, never a hand-written copy."""
    headers = [Path(h) for h in headers]
    dirs = list(dict.fromkeys([Path(d) for d in include_dirs] + [h.parent for h in headers]))
    # a float twin's header includes its double's from the sibling folder ("../NAME/NAME.h")
    for h in headers:
        for inc in re.findall(r'^\s*#\s*include\s*"([^"]*/[^"]*)"', h.read_text(), flags=re.M):
            dirs.append((h.parent / inc).parent)
    dirs = list(dict.fromkeys(dirs))
    with tempfile.TemporaryDirectory(prefix="contactgen-cdef-") as tmp_name:
        tmp = Path(tmp_name)
        for d in dirs:
            for h in sorted(d.glob("*.h")):
                text = re.sub(r"^\s*#\s*include\s*<[^>]*>.*$", "", h.read_text(), flags=re.M)
                text = re.sub(r'^(\s*#\s*include\s*")[^"]*/([^"/]*")', r"\1\2", text, flags=re.M)
                (tmp / h.name).write_text(text)
        driver = "".join(f'#include "{h.name}"\n' for h in headers)
        cmd = [compiler(cc), "-E", "-P", "-x", "c", "-I", str(tmp)] + [f"-D{d}" for d in defines] + ["-"]
        r = subprocess.run(cmd, input=driver, capture_output=True, text=True)
    if r.returncode != 0:
        raise CompileError(f"preprocessing {', '.join(map(str, headers))} failed:\n{r.stderr}")
    return r.stdout


_OPS = {
    ast.Add: lambda a, b: a + b,
    ast.Sub: lambda a, b: a - b,
    ast.Mult: lambda a, b: a * b,
    ast.FloorDiv: lambda a, b: a // b,
    ast.LShift: lambda a, b: a << b,
    ast.RShift: lambda a, b: a >> b,
}


def _int_expr(node, known):
    """An integer constant expression of a #define (literals, earlier macros, + - * << >>, parentheses)."""
    if isinstance(node, ast.Expression):
        return _int_expr(node.body, known)
    if isinstance(node, ast.Constant) and isinstance(node.value, int) and not isinstance(node.value, bool):
        return node.value
    if isinstance(node, ast.Name) and node.id in known:
        return known[node.id]
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
        v = _int_expr(node.operand, known)
        return -v if isinstance(node.op, ast.USub) else v
    if isinstance(node, ast.BinOp) and type(node.op) in _OPS:
        return _OPS[type(node.op)](_int_expr(node.left, known), _int_expr(node.right, known))
    raise ValueError("not an integer constant")


def int_macros(header_text: str) -> dict[str, int]:
    """The integer-valued object-like #defines of a header, in order (no eval)."""
    out: dict[str, int] = {}
    for m in re.finditer(r"^\s*#\s*define\s+(\w+)[ \t]+(.+?)\s*$", header_text, re.M):
        val = re.sub(r"/\*.*?\*/|//.*$", "", m.group(2)).strip()
        val = re.sub(r"\b(0[xX][0-9a-fA-F]+|\d+)[uUlL]+\b", r"\1", val)
        if not val:
            continue
        try:
            out[m.group(1)] = _int_expr(ast.parse(val, mode="eval"), out)
        except (SyntaxError, ValueError, ZeroDivisionError, RecursionError):
            continue
    return out


def header_macros(path: str | os.PathLike[str]) -> dict[str, int]:
    """int_macros of a generated header, after those of the header it includes from a
    sibling folder (a float twin's "../NAME/NAME.h": its PFX_X are NAME's X)."""
    path = Path(path)
    text = path.read_text()
    pre = [(path.parent / inc).read_text() for inc in re.findall(r'^\s*#\s*include\s*"(\.\./[^"]*)"', text, flags=re.M)]
    return int_macros("\n".join(pre + [text]))


def _precision(header, prefix, include_dirs, cc):
    """'float' or 'double': the type of the scene's interval ends, read from its header."""
    from cffi import FFI

    ffi = FFI()
    ffi.cdef(header_cdef([header], cc=cc, include_dirs=include_dirs))
    return ffi.typeof(f"{prefix}_interval").fields[0][1].type.cname


class Library:
    """A compiled shared library opened through cffi, declared from headers."""

    def __init__(self, so: str | os.PathLike[str], cdef: str) -> None:
        from cffi import FFI

        self.so = Path(so)
        self.ffi = FFI()
        self.ffi.cdef(cdef)
        self.lib = self.ffi.dlopen(str(self.so))


def _config_choice(field, value):
    """An enumerated cc_config field by name ("max", "if_stuck", ...) or by its C value; anything
    else is a ValueError listing the choices."""
    choices = CONFIG_CHOICES[field]
    if isinstance(value, str) and value.lower() in choices:
        return choices[value.lower()]
    if isinstance(value, (int, np.integer)) and not isinstance(value, bool) and int(value) in choices.values():
        return int(value)
    raise ValueError(f"{field} {value!r}: one of " + ", ".join(f"{n!r} ({v})" for n, v in choices.items()))


def _why_bad(field, v):
    """Why NAME_check_params_field blamed field = v (its checks: codegen/emit/emit.py's checks)."""
    if not math.isfinite(v):
        return "is not finite"
    if field.startswith("margin_"):
        return (
            "is not a valid margin (>= 0, below its contact's friction angle; margin_fmax 0, inf "
            "or at least every margin_fmin)"
        )
    if v >= math.pi / 2:
        return "is outside [0, pi/2) (a friction angle)"
    if v <= 0:
        return "is not positive" if v == 0 else "is negative"
    return "is out of range (a mass, inertia or bound of it is not positive)"


_VEC_CDEF = """
int PFX_vec_bounds(const PFX_params *p, int mode, long n, const REAL *s, const REAL *sd,
                   int *status, int *n_out, REAL *lo, REAL *hi);
int PFX_vec_path(const PFX_params *p, long n, const REAL *s, int *status, REAL *q, REAL *dq, REAL *ddq);
int PFX_vec_phase(const PFX_params *p, long n, const REAL *s, int *status, REAL *u1, REAL *u2, REAL *u3);
int PFX_vec_controls(const PFX_params *p, long n, const REAL *s, const REAL *sd, const REAL *sdd,
                     int *status, REAL *qr, REAL *dqr, REAL *ddqr);
"""


_STEM_UNSAFE = re.compile(r"[^A-Za-z0-9_.-]")


def _cached_prefix(entry, single):
    """The generated directory's name inside a complete cache entry (written by build() after the
    scene validated), or None when the entry is absent or incomplete."""
    try:
        dirs = sorted(d.name for d in entry.iterdir() if d.is_dir() and not d.is_symlink())
    except OSError:
        return None
    for name in dirs:
        if (
            name.endswith("_f32") == bool(single)
            and re.fullmatch(r"[a-z][a-z0-9_]*", name)
            and (entry / name / f"{name}.c").is_file()
            and (entry / name / f"{name}.h").is_file()
        ):
            return name
    return None
