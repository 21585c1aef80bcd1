"""The Python API: a scene file in, its compiled C out, called with NumPy arrays.

    import contactgen
    sc = contactgen.build("my_scene.toml")          # generate + compile, cached
    b = sc.bounds(s, s_dot, mode="consistent")      # arrays in, arrays out: one C call
    plan = sc.plan(start=0.7, goal=1.5708, dt=1e-3)
    cmds = plan.resample(1e-3)                      # the robot's q_r, q_r_dot, q_r_ddot

build() derives the scene (SymPy) into a cache keyed by the scene file's bytes,
the precision and the generator (its version and the digest of its sources and
templates), then compiles the generated C, the runtime's cc_*.c and the
array loops of vec.c with the system C compiler into one shared library that
cffi opens (ABI mode: no Python headers needed). A second build() of the same
scene reuses both. The cache is $CONTACTGEN_CACHE, else
$XDG_CACHE_HOME/contactgen, else ~/.cache/contactgen; build(cache_dir=...)
overrides it. The compiler is $CC, else `cc`. The cache is private (directories
created 0700; one that others may write is refused with CacheError) and a library
is loaded only when its bytes have the SHA-256 recorded when it was compiled
(codegen/cache.py).

load(directory) does the same for C that is already generated (e.g. the
repository's generated/NAME/), without SymPy.

A call whose status is not OK raises StatusError naming the function, the
status and the first failing point; bounds() treats INFEASIBLE (an empty
admissible set, e.g. above the max-velocity curve) as an answer, not an error.
Every call takes params= (None for the scene's defaults, a dict of overrides,
or a struct from Scene.params()).
"""

from __future__ import annotations

import ast
import hashlib
import math
import os
import re
import shutil
import subprocess
import tempfile
import warnings
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, NamedTuple, Union

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import __version__, output, resources
from . import cache as _cache
from .cache import CacheError  # noqa: F401 (contactgen.CacheError)
from .errors import ContactgenError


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
    """generate() would replace files contactgen did not write (codegen/output.py)."""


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
    codegen/cache.py). Written atomically: concurrent builds are safe."""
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


# ---------------------------------------------------------------- results

#: parameters as every call takes them: None (the scene's defaults), a mapping of fields to
#: change (an unknown field is a KeyError naming it), or a struct from Scene.params()
Params = Union[None, Mapping[str, float], Any]
#: a start or goal: s (at rest) or (s, s_dot)
State = Union[float, Sequence[float]]


class Bounds(NamedTuple):
    """Admissible s'' per point: intervals [lo[..., k], hi[..., k]] for k < n (NaN beyond),
    status per point (OK, or INFEASIBLE with n = 0)."""

    lo: NDArray[Any]
    hi: NDArray[Any]
    n: NDArray[Any]
    status: NDArray[Any]

    @property
    def lower(self) -> NDArray[Any]:
        """least admissible s'' (NaN where empty)"""
        return _lower_upper(self)[0]

    @property
    def upper(self) -> NDArray[Any]:
        """greatest admissible s'' (NaN where empty)"""
        return _lower_upper(self)[1]


class PathValues(NamedTuple):
    """q(s), q'(s), q''(s), each of shape (..., NQ)."""

    q: NDArray[Any]
    dq: NDArray[Any]
    ddq: NDArray[Any]


class Phase(NamedTuple):
    """The phase terms u1, u2, u3 of Eqn 15, each of shape (..., NC)."""

    u1: NDArray[Any]
    u2: NDArray[Any]
    u3: NDArray[Any]


class Controls(NamedTuple):
    """The robot's joint commands, each of shape (..., NQ_R)."""

    q_r: NDArray[Any]
    q_r_dot: NDArray[Any]
    q_r_ddot: NDArray[Any]


class Switch(NamedTuple):
    """A switch point of a plan: its kind (the C value and its name), time and state."""

    kind: int
    name: str
    t: float
    s: float
    s_dot: float


class Case(NamedTuple):
    """A case of the scene file: its parameter struct, start and goal (s, s_dot)."""

    params: Any
    start: tuple[float, float]
    goal: tuple[float, float]


class Samples(NamedTuple):
    """A plan sampled at a fixed period; q_r and its derivatives of shape (samples, NQ_R), or None."""

    t: NDArray[Any]
    s: NDArray[Any]
    s_dot: NDArray[Any]
    s_ddot: NDArray[Any]
    q_r: NDArray[Any] | None
    q_r_dot: NDArray[Any] | None
    q_r_ddot: NDArray[Any] | None


def _lower_upper(b: Bounds) -> tuple[NDArray[Any], NDArray[Any]]:
    """The least and the greatest admissible s'' of a Bounds (NaN where empty)."""
    lo = b.lo[..., 0]
    k = np.clip(b.n - 1, 0, b.hi.shape[-1] - 1)
    hi = np.take_along_axis(b.hi, k[..., None], axis=-1)[..., 0]
    return lo, np.where(b.n > 0, hi, np.nan)


def _resample(sc, traj, n, duration, period, ctx):
    """cc_resample of the n knots traj (a cc_knot[] lasting duration), with the robot's
    commands through NAME_cc_controls on ctx (a NAME_cc_ctx *), or without them (ctx
    None): Samples (q_r, q_r_dot, q_r_ddot of shape (samples, NQ_R), or None)."""
    ffi, nr = sc.ffi, sc.sizes["NQ_R"]
    cap = int(np.floor(duration / float(period))) + 3 if period > 0 else 1
    smp = ffi.new("cc_knot[]", max(cap, 1))
    qr, dqr, ddqr = (ffi.new(f"{sc.real}[]", max(cap * nr, 1)) for _ in range(3))
    ns = ffi.new("int *")
    cf = sc.fn("cc_controls") if ctx is not None else ffi.NULL
    st = sc.lib.cc_resample(
        traj, n, period, cf, ctx if ctx is not None else ffi.NULL, nr, smp, qr, dqr, ddqr, max(cap, 1), ns
    )
    if st != 0:
        raise StatusError("cc_resample", st)
    m = ns[0]
    a = np.frombuffer(ffi.buffer(smp, m * ffi.sizeof("cc_knot")), dtype=sc.dtype).reshape(m, 4).copy()

    def arr(x):
        return np.frombuffer(ffi.buffer(x, m * nr * ffi.sizeof(sc.real)), dtype=sc.dtype).reshape(m, nr).copy()

    Q = (arr(qr), arr(dqr), arr(ddqr)) if ctx is not None else (None, None, None)
    return Samples(a[:, 0], a[:, 1], a[:, 2], a[:, 3], *Q)


class Plan:
    """A planned time-scaling: arrays t, s, s_dot, s_ddot (the knots), the switch
    points, and cc_result's fields (status, phase, duration, ...)."""

    def __init__(self, scene: Scene, traj: Any, n: int, res: Any, ctx_keep: Any) -> None:
        self._scene, self._traj, self._n, self._keep = scene, traj, n, ctx_keep
        ffi = scene.ffi
        a = np.frombuffer(ffi.buffer(traj, n * ffi.sizeof("cc_knot")), dtype=scene.dtype).reshape(n, 4).copy()
        self.t, self.s, self.s_dot, self.s_ddot = a[:, 0], a[:, 1], a[:, 2], a[:, 3]
        self.status, self.status_name = int(res.status), status_name(res.status)
        self.phase, self.phase_name = int(res.phase), PHASE_NAMES.get(int(res.phase), str(res.phase))
        self.cb_status = int(res.cb_status)
        self.fail_s, self.fail_sd = float(res.fail_s), float(res.fail_sd)
        self.duration = float(res.duration)
        self.n_knots = int(res.n_knots)
        self.direct_status = int(res.direct_status)
        self.retreat_candidates = int(res.retreat_candidates)
        self.retreat_last = int(res.retreat_last)
        self.mode: str | None = None  # the sliding-direction mode's name (set by Scene.plan)
        # (s, s_dot) planned from and to (set by Scene.plan)
        self.start: tuple[float, float] | None = None
        self.goal: tuple[float, float] | None = None
        # paper mode: (s_lo, s_hi) where it moves backward over a sliding contact
        self.backward_sliding: tuple[float, float] | None = None
        self.switches = [
            Switch(int(w.kind), SWITCH_NAMES.get(int(w.kind), str(w.kind)), float(w.t), float(w.s), float(w.sd))
            for w in (res.sw[i] for i in range(res.n_switch))
        ]

    @property
    def ok(self) -> bool:
        return self.status == 0

    @property
    def message(self) -> str:
        """One line: OK, or why the plan failed (an infeasible start or goal named as such)."""
        return "OK" if self.ok else f"{self.status_name}{_plan_detail(self)}"

    def __repr__(self) -> str:
        return (
            f"<Plan {self.status_name}: {self.n_knots} knots, duration {self.duration:.6g} s, "
            f"{len(self.switches)} switches>"
        )

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write the plan to a JSON file (codegen/planfile.py: format "contactgen-plan", version 1)."""
        from . import planfile

        return planfile.save(self, path)

    @staticmethod
    def load(path: str | os.PathLike[str], scene: Scene) -> Plan:
        """The plan saved at path, for scene (the Scene that planned it; PlanFileError otherwise)."""
        from . import planfile

        return planfile.load(path, scene)

    def resample(self, period: float, controls: bool = True) -> Samples:
        """Samples at t_k = k period up to the end (the last sample is the end point),
        with the robot's commands q_r, q_r_dot, q_r_ddot of shape (samples, NQ_R)."""
        if self.n_knots < 1:
            raise StatusError("cc_resample", 6, detail=": the plan has no knots")
        return _resample(self._scene, self._traj, self._n, self.duration, period, self._keep[0] if controls else None)

    def at(self, t: ArrayLike) -> tuple[NDArray[Any], NDArray[Any], NDArray[Any]]:
        """(s, s_dot, s_ddot) at times t (cc_eval: cubic Hermite between knots)."""
        sc, ffi = self._scene, self._scene.ffi
        t = np.asarray(t, dtype=float)
        out = np.empty(t.shape + (3,), dtype=sc.dtype)
        k = ffi.new("cc_knot *")
        for i, ti in np.ndenumerate(t):
            st = sc.lib.cc_eval(self._traj, self._n, float(ti), k)
            if st != 0:
                raise StatusError("cc_eval", st, detail=f" at t = {ti!r}")
            out[i] = (k.s, k.sd, k.sdd)
        return out[..., 0], out[..., 1], out[..., 2]


# ---------------------------------------------------------------- the scene


class Scene:
    """A generated scene compiled with the runtime: NumPy-vectorized calls.

    Attributes: name (the C prefix), single (float build), dtype, sizes (NQ, NQ_R,
    NC, NSLIDE, FA_MAX_ROWS, MAX_INTERVALS, NCASES, ...), macros (every integer
    #define of the header), param_names, directory (the generated C), so (the
    shared library), ffi and lib (cffi, for direct calls)."""

    def __init__(
        self,
        directory: str | os.PathLike[str],
        prefix: str | None = None,
        cache: str | os.PathLike[str] | None = None,
        cc: str | None = None,
    ) -> None:
        directory = Path(directory)
        self.name = prefix or directory.name
        self.directory = directory
        c, h = directory / f"{self.name}.c", directory / f"{self.name}.h"
        if not (c.is_file() and h.is_file()):
            raise FileNotFoundError(f"no generated C for {self.name!r} in {directory} ({c.name}, {h.name})")
        P = self.name.upper() + "_"
        self.macros = header_macros(h)
        self.sizes = {k[len(P) :]: v for k, v in self.macros.items() if k.startswith(P)}
        rt = resources.runtime_dir()
        self.single = _precision(h, self.name, [directory, rt], cc) == "float"
        self.real = "float" if self.single else "double"
        self.dtype = np.float32 if self.single else np.float64
        defines = [f"CG_P={self.name}", f"CG_PU={self.name.upper()}", f"CG_REAL={self.real}"]
        defines += ["CC_SINGLE"] if self.single else []
        cdir = cache_dir(cache) / "lib"
        _cache.private_dir(cache_dir(cache))
        self.so = compile_shared(
            [c, resources.vec_source()] + resources.runtime_sources(),
            [directory, rt],
            defines,
            cdir,
            stem=self.name,
            flags=["-include", str(h)],
            cc=cc,
        )
        cdef = header_cdef(
            resources.runtime_headers() + [h], ["CC_SINGLE"] if self.single else [], cc=cc, include_dirs=[directory, rt]
        )
        cdef += _VEC_CDEF.replace("PFX", self.name).replace("REAL", self.real)
        L = Library(self.so, cdef)
        self.ffi, self.lib = L.ffi, L.lib
        self.param_names = [n for n, _ in self.ffi.typeof(f"{self.name}_params").fields]
        self.modes = {"paper": self.sizes.get("MODE_PAPER", 0), "consistent": self.sizes.get("MODE_CONSISTENT", 1)}
        self._defaults = self.params()
        # the scene file it was built from, and its text (build(); Scene.robust reads its contacts)
        self.scene_file: str | None = None
        self.scene_text: str | None = None

    def __repr__(self) -> str:
        return f"<contactgen.Scene {self.name} ({self.real}) from {self.directory}>"

    # -- access ---------------------------------------------------------------
    def fn(self, name: str) -> Any:
        """The C function NAME_<name>."""
        return getattr(self.lib, f"{self.name}_{name}")

    def _call(self, name, *args):
        st = self.fn(name)(*args)
        if st != 0:
            raise self._status_error(f"{self.name}_{name}", st, args[0] if args else None)

    def _status_error(self, function, st, p, index=None):
        """StatusError; for NONFINITE or BAD_PARAM of a parameter set p, naming the field at fault
        (NAME_check_params_field) in its text and as .field."""
        field, detail = None, ""
        if (
            int(st) in (3, 5)
            and isinstance(p, self.ffi.CData)
            and self.ffi.typeof(p) == self.ffi.typeof(f"{self.name}_params *")
        ):
            f = self.ffi.new("int *")
            if self.fn("check_params_field")(p, f) in (3, 5) and 0 <= f[0] < len(self.param_names):
                field = self.param_names[f[0]]
                v = float(getattr(p, field))
                detail = f": parameter {field} = {v:g} {_why_bad(field, v)}"
        err = StatusError(function, st, index, detail)
        err.field = field
        return err

    # -- parameters -----------------------------------------------------------
    def params(self, **overrides: float) -> Any:
        """A new parameter struct: the scene's defaults with these fields changed."""
        p = self.ffi.new(f"{self.name}_params *")
        self._call("default_params", p)
        for k, v in overrides.items():
            if k not in self.param_names:
                raise KeyError(f"{self.name}_params has no field {k!r} (fields: {', '.join(self.param_names)})")
            setattr(p, k, float(v))
        return p

    def param_dict(self, params: Params = None) -> dict[str, float]:
        """The parameters as a dict of every field (the defaults with params applied)."""
        p = self._p(params)
        return {k: float(getattr(p, k)) for k in self.param_names}

    def _p(self, params):
        if params is None:
            return self._defaults
        if isinstance(params, dict):
            return self.params(**params)
        return params

    def check_params(self, params: Params = None) -> None:
        """Raise StatusError unless the parameters are valid."""
        self._call("check_params", self._p(params))

    @property
    def case_names(self) -> list[str]:
        """The scene file's case names, in order (NAME_case_name)."""
        out, name = [], self.ffi.new("const char **")
        for i in range(self.ncases):
            self._call("case_name", i, name)
            out.append(self.ffi.string(name[0]).decode())
        return out

    def case(self, i: int | str) -> Case:
        """A case of the scene file by name or index: Case(params struct, (s, s_dot) start,
        (s, s_dot) goal). An unknown name is a KeyError listing the cases."""
        if isinstance(i, str):
            names = self.case_names
            if i not in names:
                raise KeyError(f"{self.name} has no case {i!r} (cases: {', '.join(names) or 'none'})")
            i = names.index(i)
        elif isinstance(i, bool) or not isinstance(i, (int, np.integer)) or not 0 <= i < self.ncases:
            raise KeyError(
                f"{self.name} has no case {i!r} ({self.ncases} cases: index 0 to {self.ncases - 1}, or a name)"
            )
        p = self.ffi.new(f"{self.name}_params *")
        a, b = self.ffi.new(f"{self.real}[2]"), self.ffi.new(f"{self.real}[2]")
        self._call("case", int(i), p, a, b)
        return Case(p, (float(a[0]), float(a[1])), (float(b[0]), float(b[1])))

    @property
    def ncases(self) -> int:
        """The number of cases in the scene file."""
        return self.sizes.get("NCASES", 0)

    def range(self, params: Params = None) -> tuple[float, float]:
        """(s_min, s_max): the path's domain with these parameters."""
        a, b = self.ffi.new(f"{self.real} *"), self.ffi.new(f"{self.real} *")
        self._call("range", self._p(params), a, b)
        return float(a[0]), float(b[0])

    # -- vectorized calls -----------------------------------------------------
    def _in(self, *xs):
        arrs = np.broadcast_arrays(*[np.asarray(x, dtype=self.dtype) for x in xs])
        shape = arrs[0].shape
        return shape, [np.ascontiguousarray(a.reshape(-1)) for a in arrs]

    def _ptr(self, a, ctype=None):
        return self.ffi.from_buffer(f"{ctype or self.real}[]", a)

    def _raise_first(self, func, status, allowed=(0,), p=None):
        bad = ~np.isin(status, allowed)
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise self._status_error(f"{self.name}_{func}", status[i], p, i)

    def _mode(self, mode):
        """The C value of a sliding-direction mode given by name ("consistent", "paper") or as the
        C value itself; anything else is a ValueError listing the choices."""
        if isinstance(mode, str) and mode in self.modes:
            return self.modes[mode]
        if isinstance(mode, (int, np.integer)) and not isinstance(mode, bool) and int(mode) in self.modes.values():
            return int(mode)
        raise ValueError(
            f"mode {mode!r}: one of {', '.join(repr(m) for m in MODE_CHOICES)} "
            f"(or their C values {', '.join(str(self.modes[m]) for m in MODE_CHOICES)})"
        )

    def bounds(
        self, s: ArrayLike, s_dot: ArrayLike, mode: str | int = DEFAULT_MODE, params: Params = None, check: bool = True
    ) -> Bounds:
        """Admissible s'' at each (s, s_dot) (broadcast): Bounds(lo, hi, n, status), lo and hi of
        shape (..., MAX_INTERVALS). One C call for the whole array. With check, a status other
        than OK or INFEASIBLE raises StatusError; check=False returns every status."""
        shape, (s_, sd_) = self._in(s, s_dot)
        N, K = s_.size, self.sizes["MAX_INTERVALS"]
        st = np.empty(N, dtype=np.intc)
        n = np.empty(N, dtype=np.intc)
        lo, hi = np.empty(N * K, dtype=self.dtype), np.empty(N * K, dtype=self.dtype)
        p = self._p(params)
        r = self.fn("vec_bounds")(
            p,
            self._mode(mode),
            N,
            self._ptr(s_),
            self._ptr(sd_),
            self._ptr(st, "int"),
            self._ptr(n, "int"),
            self._ptr(lo),
            self._ptr(hi),
        )
        if r != 0:
            raise StatusError(f"{self.name}_vec_bounds", r)
        if check:
            self._raise_first("bounds", st, (0, 1), p)
        return Bounds(lo.reshape(shape + (K,)), hi.reshape(shape + (K,)), n.reshape(shape), st.reshape(shape))

    def _vec3(self, func, size, args, params, check):
        shape, flat = self._in(*args)
        N, m = flat[0].size, size
        st = np.empty(N, dtype=np.intc)
        outs = [np.empty(N * m, dtype=self.dtype) for _ in range(3)]
        p = self._p(params)
        r = self.fn(f"vec_{func}")(
            p, N, *[self._ptr(a) for a in flat], self._ptr(st, "int"), *[self._ptr(o) for o in outs]
        )
        if r != 0:
            raise StatusError(f"{self.name}_vec_{func}", r)
        if check:
            self._raise_first(func, st, p=p)
        return [o.reshape(shape + (m,)) for o in outs], st.reshape(shape)

    def path(self, s: ArrayLike, params: Params = None, check: bool = True) -> PathValues:
        """q(s), q'(s), q''(s) at each s: PathValues(q, dq, ddq), each of shape (..., NQ)."""
        outs, _ = self._vec3("path", self.sizes["NQ"], (s,), params, check)
        return PathValues(*outs)

    def phase(self, s: ArrayLike, params: Params = None, check: bool = True) -> Phase:
        """The phase terms u1, u2, u3 (Eqn 15) at each s: Phase(u1, u2, u3), each (..., NC)."""
        outs, _ = self._vec3("phase", self.sizes["NC"], (s,), params, check)
        return Phase(*outs)

    def controls(
        self, s: ArrayLike, s_dot: ArrayLike, s_ddot: ArrayLike, params: Params = None, check: bool = True
    ) -> Controls:
        """The robot's q_r, q_r_dot, q_r_ddot realising (s, s_dot, s_ddot), each (..., NQ_R)."""
        outs, _ = self._vec3("controls", self.sizes["NQ_R"], (s, s_dot, s_ddot), params, check)
        return Controls(*outs)

    def slip(self, s: float, params: Params = None) -> NDArray[Any]:
        """Slip velocity per unit s_dot of each sliding contact at s (one point): array (NSLIDE,)."""
        n = self.sizes["NSLIDE"]
        a = self.ffi.new(f"{self.real}[{max(n, 1)}]")
        self._call("slip", self._p(params), float(s), a if n else self.ffi.NULL)
        return np.array([a[i] for i in range(n)], dtype=self.dtype)

    def cone(self, s: float, direction: int = 1, params: Params = None) -> tuple[NDArray[Any], int]:
        """F_A at s (one point, Eqn 16) for a direction (+1, -1, 0): (F_A rows, number of equality rows)."""
        if isinstance(direction, bool) or direction not in DIRECTIONS:
            raise ValueError(f"direction {direction!r}: one of +1 (forward), -1 (backward), 0 (at rest)")
        R, C = self.sizes["FA_MAX_ROWS"], self.sizes["NC"]
        F = self.ffi.new(f"{self.real}[{R}][{C}]")
        nr, ne = self.ffi.new("int *"), self.ffi.new("int *")
        self._call("cone", self._p(params), float(s), int(direction), F, nr, ne)
        A = np.frombuffer(self.ffi.buffer(F), dtype=self.dtype).reshape(R, C)[: nr[0]].copy()
        return A, int(ne[0])

    # -- time-scaling ---------------------------------------------------------
    def config(self, s_min: float, s_max: float, dt: float, **fields: Any) -> Any:
        """A cc_config with the runtime's defaults for [s_min, s_max] and dt, these fields changed."""
        cfg = self.ffi.new("cc_config *")
        st = self.lib.cc_config_default(cfg, s_min, s_max, dt)
        if st != 0:
            raise StatusError("cc_config_default", st)
        names = [n for n, _ in self.ffi.typeof("cc_config").fields]
        for k, v in fields.items():
            if k not in names:
                raise KeyError(f"cc_config has no field {k!r} (fields: {', '.join(names)})")
            setattr(cfg, k, _config_choice(k, v) if k in CONFIG_CHOICES else v)
        return cfg

    def robust(
        self,
        box: Mapping[str, Any] | None = None,
        params: Params = None,
        mode: str | int = DEFAULT_MODE,
        reduce: bool = True,
        extra: Sequence[Any] = (),
        scene_file: str | os.PathLike[str] | None = None,
    ) -> Any:
        """Robust bounds over an uncertainty box (None: the scene file's [uncertainty]) around params
        (codegen/robust.py, docs/robust.md): .bounds(s, s_dot), and Scene.plan(..., robust=it)."""
        from . import robust as rb

        return rb.robust(self, box, params, mode, reduce, extra, scene_file)

    def plan(
        self,
        start: State,
        goal: State,
        dt: float = 1e-3,
        mode: str | int = DEFAULT_MODE,
        params: Params = None,
        check: bool = True,
        max_knots: int = 1 << 20,
        robust: Any = None,
        **config: Any,
    ) -> Plan:
        """Time-scale the path from start to goal (each s, at rest, or (s, s_dot)) with the
        phase-plane integrator (cc_plan) at step dt. The goal may lie below the start; the
        start may move either way; the goal's s_dot is zero or towards it (docs/integrator.md). config: cc_config fields (policy,
        allow_retreat, ...). Returns a Plan; a failed plan raises StatusError with the
        phase and state it failed at, unless check=False. The knot buffers start at 8192 (the
        scratch at 4 times that) and grow by 4 while the plan runs out of them (CC_MAX_STEPS),
        up to max_knots. robust: a Scene.robust(...) whose bounds the plan keeps (its mode and
        range; the commands are the nominal params')."""
        p = self._p(params)
        s0, sd0 = _state(start)
        s1, sd1 = _state(goal)
        smin, smax = self.range(p) if robust is None else robust.s_range
        # a narrower domain than the path's may be asked for (e.g. keep a retreat above s_min)
        smin, smax = config.pop("s_min", smin), config.pop("s_max", smax)
        cfg = self.config(smin, smax, dt, **config)
        ctx = self.ffi.new(f"{self.name}_cc_ctx *")
        ctx.p, ctx.mode = p, self._mode(mode) if robust is None else robust.mode
        bfn, bctx = (self.fn("cc_bounds"), ctx) if robust is None else (self.lib.cc_robust_bounds, robust.ctx)
        res = self.ffi.new("cc_result *")
        # buffers: a guess, multiplied by 4 while the plan runs out of them (CC_MAX_STEPS)
        cap = 8192
        while True:
            traj, work = self.ffi.new("cc_knot[]", cap), self.ffi.new("cc_knot[]", 4 * cap)
            st = self.lib.cc_plan(cfg, bfn, bctx, s0, sd0, s1, sd1, traj, cap, work, 4 * cap, res)
            if st != 8 or 4 * cap > max_knots:
                break
            cap *= 4
        plan = Plan(self, traj, int(res.n_knots) if st == 0 else 0, res, (ctx, p, cfg, robust))
        plan.mode = next((k for k, v in self.modes.items() if v == ctx.mode), str(ctx.mode))
        plan.start, plan.goal = (s0, sd0), (s1, sd1)
        if check and st != 0:
            raise StatusError("cc_plan", st, detail=_plan_detail(plan))
        if plan.mode == "paper":
            self._flag_backward_sliding(plan, p)
        return plan

    def _flag_backward_sliding(self, plan, p):
        """Paper mode keeps the friction edges of s_dot > 0: where the plan moves backward
        (s_dot < 0) over a contact that slides, its forces are on the wrong edges and the plan
        may be physically wrong. Sets plan.backward_sliding to the (s_lo, s_hi) extent of those
        knots (None when there are none) and warns."""
        if self.sizes.get("NSLIDE", 0) == 0 or plan.n_knots == 0:
            return
        back = np.flatnonzero(plan.s_dot < 0)
        sliding = [i for i in back if np.any(np.abs(self.slip(float(plan.s[i]), params=p)) > 0)]
        if not sliding:
            return
        s_b = plan.s[sliding]
        plan.backward_sliding = (float(s_b.min()), float(s_b.max()))
        warnings.warn(
            PaperModeWarning(
                f"{self.name}: this paper-mode plan moves backward (s_dot < 0) over a sliding contact for s in "
                f"[{s_b.min():.6g}, {s_b.max():.6g}], where paper mode keeps the friction edges of forward "
                'motion: it may be physically wrong there; plan with mode="consistent" (the default)'
            ),
            stacklevel=3,
        )


def _state(x: State) -> tuple[float, float]:
    """(s, s_dot) of a start or goal given as s (at rest) or (s, s_dot)."""
    if np.ndim(x) == 0:
        return float(x), 0.0  # type: ignore[arg-type]
    s, sd = x  # type: ignore[misc]
    return float(s), float(sd)


def _config_choice(field, value):
    """An enumerated cc_config field by name ("max", "if_stuck", ...) or by its C value; anything
    else is a ValueError listing the choices."""
    choices = CONFIG_CHOICES[field]
    if isinstance(value, str) and value.lower() in choices:
        return choices[value.lower()]
    if isinstance(value, (int, np.integer)) and not isinstance(value, bool) and int(value) in choices.values():
        return int(value)
    raise ValueError(f"{field} {value!r}: one of " + ", ".join(f"{n!r} ({v})" for n, v in choices.items()))


def _plan_detail(plan):
    """What a failed plan's StatusError adds to the status: the empty set at an end named, else where it failed."""
    end = {"START_INFEASIBLE": "start", "GOAL_INFEASIBLE": "goal"}.get(plan.status_name)
    if end:
        return (
            f": the {end} (s={plan.fail_s!r}, s_dot={plan.fail_sd!r}) is infeasible: the admissible set of s'' is empty"
        )
    return (
        f" in phase {plan.phase_name} at s = {plan.fail_s!r}, s_dot = {plan.fail_sd!r} "
        f"(callback status {status_name(plan.cb_status)})"
    )


def _why_bad(field, v):
    """Why NAME_check_params_field blamed field = v (its checks: codegen/emit.py's checks)."""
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


def load(
    directory: str | os.PathLike[str],
    prefix: str | None = None,
    cache_dir: str | os.PathLike[str] | None = None,
    cc: str | None = None,
) -> Scene:
    """Compile and open C that is already generated (directory/NAME.c, NAME.h; NAME defaults
    to the directory's name), with the runtime. No SymPy."""
    return Scene(directory, prefix=prefix, cache=cache_dir, cc=cc)


def _generator_digest():
    """The generator's identity for the cache key: its version and the bytes of its
    Python sources and templates (an editable install changes without a new version)."""
    here = Path(__file__).resolve().parent
    files = sorted(here.glob("*.py")) + sorted(resources.templates_dir().glob("*.j2"))
    return _digest([__version__] + [x for f in files for x in (f.name, f.read_bytes())])


def generate(
    scene_file: str | os.PathLike[str],
    out_root: str | os.PathLike[str],
    single: bool = False,
    force: bool = False,
    loaded: Any = None,
    budget: float | None = None,
) -> Path:
    """Derive a scene and write its C into out_root/NAME/ (and, with single, its float
    build into out_root/NAME_f32/); returns the directory of the precision asked for.
    `loaded`: the scene file's validated Scene when the caller has it. Scene errors raise
    SceneError. `budget`: seconds for every stage together (default budget.DEFAULT_SECONDS,
    30). Each directory is written as the command line writes it (codegen/output.py: a
    manifest, swapped in at once); one that contactgen did not write, or whose files were
    changed, raises OutputError unless force."""
    from . import budget as budgets
    from . import emit
    from . import generate as gen
    from . import path as pth
    from . import scene as scn

    bud = budgets.ensure(budget, scene_file)
    sc = loaded if loaded is not None else scn.load(scene_file, bud)
    d = gen.derive(sc, budget=bud)
    prefix = sc.name + ("_f32" if single else "")
    outdir = Path(out_root) / prefix
    with bud.running("printing C (CSE of the kernels)" + pth.given_what(sc), pth.given_key(sc)):
        files, _ = emit.render_scene(d, Path(out_root), sc.name, single=single, source=Path(scene_file).name)
    by_dir: dict[Path, dict[str, str]] = {}
    for path, text in files.items():
        by_dir.setdefault(Path(path).parent, {})[Path(path).name] = text
    try:
        for where in by_dir:  # all refused before any is written
            output.check_target(where, force)
        for where, contents in by_dir.items():
            output.write_atomically(where, contents, force=force)
    except output.OutputError as e:
        raise OutputError(str(e).replace("another -o", "another out_root").replace("--force", "force=True")) from None
    return outdir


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


def build(
    scene_file: str | os.PathLike[str],
    single: bool = False,
    cache_dir: str | os.PathLike[str] | None = None,
    cc: str | None = None,
) -> Scene:
    """Generate (once, cached) and compile a scene file; returns its Scene.

    The whole scene is validated before any of its fields is used (SceneError naming the file
    and the key, also for a path that is not a readable file). The cache key is the scene
    file's bytes, the precision and the generator's version and sources: the same file builds
    once per user and generator. A cached entry was validated when it was written, and its
    C is used only while it is as generated (its manifests); else it is generated again."""
    from . import scene as scn

    scene_file = Path(scene_file)
    data = scn.read_bytes(scene_file)
    root = _cache.private_dir(_cache_root(cache_dir))
    key = _digest([data, "single" if single else "double", _generator_digest()])[:20]
    scenes = _cache.private_dir(root / "scenes")
    entry = scenes / f"{_STEM_UNSAFE.sub('_', scene_file.stem)[:40]}-{key}"
    prefix = _cached_prefix(entry, single)
    if prefix is None or not _cache.valid_entry(root, entry, prefix):
        sc = scn.parse_bytes(data, scene_file)
        tmp = Path(tempfile.mkdtemp(prefix=f".{key}-", dir=scenes))
        try:
            prefix = generate(scene_file, tmp, single=single, loaded=sc).name
            _cache.make_private(tmp)
            _cache.replace_entry(tmp, entry, prefix)
        finally:
            if tmp.exists():
                shutil.rmtree(tmp, ignore_errors=True)
    sc = Scene(entry / prefix, prefix=prefix, cache=root, cc=cc)
    sc.scene_file, sc.scene_text = str(scene_file), data.decode("utf-8", errors="replace")
    return sc


def _cache_root(override):
    return cache_dir(override)
