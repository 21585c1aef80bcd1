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
(codegen/api/cache.py).

load(directory) does the same for C that is already generated (e.g. the
repository's generated/NAME/), without SymPy.

A call whose status is not OK raises StatusError naming the function, the
status and the first failing point; bounds() treats INFEASIBLE (an empty
admissible set, e.g. above the max-velocity curve) as an answer, not an error.
Every call takes params= (None for the scene's defaults, a dict of overrides,
or a struct from Scene.params()).
"""

from __future__ import annotations

import os
import shutil
import tempfile
import warnings
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .. import __version__, resources
from ..emit import output
from . import cache as _cache
from .cache import CacheError  # noqa: F401 (contactgen.CacheError)
from ..errors import ContactgenError  # noqa: F401 (contactgen.api.api.ContactgenError)
from .native import (  # noqa: F401 (the API's names: contactgen.api.api.StatusError, ...)
    CFLAGS,
    CONFIG_CHOICES,
    DEFAULT_MODE,
    DIRECTIONS,
    MODE_CHOICES,
    MODES,
    PHASE_NAMES,
    STATUS_NAMES,
    SWITCH_NAMES,
    CompileError,
    Library,
    OutputError,
    PaperModeWarning,
    StatusError,
    _STEM_UNSAFE,
    _VEC_CDEF,
    _cached_prefix,
    _config_choice,
    _digest,
    _precision,
    _why_bad,
    cache_dir,
    compile_shared,
    compiler,
    header_cdef,
    header_macros,
    int_macros,
    status_name,
)
from .results import (  # noqa: F401
    Bounds,
    Case,
    Controls,
    Params,
    PathValues,
    Phase,
    Plan,
    Samples,
    State,
    Switch,
    _plan_detail,
    _resample,
    _state,
)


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
        (codegen/api/robust.py, docs/robust.md): .bounds(s, s_dot), and Scene.plan(..., robust=it)."""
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
    here = Path(resources.__file__).resolve().parent  # the package's root: every subpackage's sources
    files = sorted(here.rglob("*.py")) + sorted(resources.templates_dir().glob("*.j2"))
    names = [f.relative_to(here).as_posix() if f.is_relative_to(here) else f.name for f in files]
    return _digest([__version__] + [x for n, f in zip(names, files) for x in (n, f.read_bytes())])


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
    30). Each directory is written as the command line writes it (codegen/emit/output.py: a
    manifest, swapped in at once); one that contactgen did not write, or whose files were
    changed, raises OutputError unless force."""
    from .. import budget as budgets
    from ..emit import emit
    from ..derive import pipeline as gen
    from ..derive import path as pth
    from ..scene import scene as scn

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
    from ..scene import scene as scn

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
