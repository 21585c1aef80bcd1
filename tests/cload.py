"""Compile a scene's generated C into a shared library and call it through cffi (ABI mode).

    lib = load("paper_pr")          # compiled once per scene per process
    p = lib.params(h=0.15)
    st, q, dq, ddq = lib.path(p, 0.7)
    st, intervals = lib.bounds(p, "paper", 0.7, 0.0)

Every method returns the C status first, then its outputs as numpy arrays
(or Python lists). Compiling, declaring (the header through the C preprocessor, so that the
sizes are substituted) and opening are contactgen's API (contactgen.load);
the header's integer #defines are available as lib.macros and as attributes
(lib.NQ, lib.OK, lib.DOMAIN, ...).
"""

import hashlib
import os
import tempfile
from pathlib import Path

import numpy as np

from contactgen.api import api  # the one loader: compile (cached), declare from the headers, dlopen

ROOT = Path(__file__).resolve().parent.parent
GENERATED = Path(os.environ.get("CONTACTGEN_GENERATED", ROOT / "generated"))  # override: test a copy
BUILD = ROOT / "build" / "tests"

_CACHE = {}

CompileError = api.CompileError


def source_file(out_dir, stem, text):
    """C source text as a file named by its content under out_dir (written atomically, so that
    concurrent test workers never compile a partial file); returns its path."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    f = out_dir / f"{stem}-{hashlib.sha1(text.encode()).hexdigest()[:12]}.c"
    if not f.exists():
        fd, tmp = tempfile.mkstemp(suffix=".c", dir=out_dir)
        os.close(fd)
        with open(tmp, "w") as fh:
            fh.write(text)
        os.replace(tmp, f)
    return f


def sources(scene):
    d = GENERATED / scene
    return d / f"{scene}.c", d / f"{scene}.h"


def available(scene):
    c, h = sources(scene)
    return c.is_file() and h.is_file()


def compile_scene(scene):
    """The shared library of generated/<scene> (with the runtime), built by contactgen's API."""
    return load(scene).so


def load(scene):
    """The compiled scene (cached per process)."""
    if scene not in _CACHE:
        _CACHE[scene] = CScene(scene)
    return _CACHE[scene]


MODES = {"paper": 0, "consistent": 1}


class CScene:
    """One point per call, status first: the tests' view of contactgen.Scene (self.api),
    which owns the library; its vectorized calls are self.api.bounds(...) etc."""

    def __init__(self, scene):
        self.name = scene
        if not available(scene):
            raise FileNotFoundError(f"no generated code for scene {scene!r}: run `make generate`")
        self.api = api.load(GENERATED / scene, cache_dir=BUILD)
        self.so, self.ffi, self.lib, self.macros = self.api.so, self.api.ffi, self.api.lib, self.api.macros
        self.prefix = scene + "_"
        for k, v in self.api.sizes.items():
            setattr(self, k, v)
        self.modes = {"paper": self.MODE_PAPER, "consistent": self.MODE_CONSISTENT}
        self.param_names = list(self.api.param_names)
        self.real = self.api.real  # double, or float (_f32)

    def fn(self, name):
        return getattr(self.lib, self.prefix + name)

    # -- parameters ---------------------------------------------------------
    def default_params(self):
        p = self.ffi.new(f"{self.name}_params *")
        st = self.fn("default_params")(p)
        if st != self.OK:
            raise RuntimeError(f"{self.name}_default_params returned {st}")
        return p

    def params(self, **overrides):
        p = self.default_params()
        for k, v in overrides.items():
            if k not in self.param_names:
                raise KeyError(f"{self.name}_params has no field {k!r}")
            setattr(p, k, float(v))
        return p

    def params_from(self, values):
        """A params struct with exactly these values (a dict of every field; the
        margin_* fields the generator adds default to 0 when values leaves them out)."""
        p = self.default_params()
        for k in self.param_names:
            setattr(p, k, float(values[k] if k in values or not k.startswith("margin_") else 0.0))
        return p

    def param_dict(self, p):
        return {k: float(getattr(p, k)) for k in self.param_names}

    def check_params(self, p):
        return self.fn("check_params")(p)

    def case(self, i):
        p = self.ffi.new(f"{self.name}_params *")
        st_ = self.ffi.new(f"{self.real}[2]")
        go = self.ffi.new(f"{self.real}[2]")
        st = self.fn("case")(i, p, st_, go)
        return st, p, (st_[0], st_[1]), (go[0], go[1])

    # -- path ---------------------------------------------------------------
    def range(self, p):
        a, b = self.ffi.new(f"{self.real} *"), self.ffi.new(f"{self.real} *")
        st = self.fn("range")(p, a, b)
        return st, a[0], b[0]

    def _arr(self, n):
        return self.ffi.new(f"{self.real}[{max(n, 1)}]")

    def _np(self, a, n):
        return np.array([a[i] for i in range(n)], dtype=float)

    def path(self, p, s):
        n = self.NQ
        q, dq, ddq = self._arr(n), self._arr(n), self._arr(n)
        st = self.fn("path")(p, float(s), q, dq, ddq)
        return st, self._np(q, n), self._np(dq, n), self._np(ddq, n)

    def phase(self, p, s):
        n = self.NC
        u1, u2, u3 = self._arr(n), self._arr(n), self._arr(n)
        st = self.fn("phase")(p, float(s), u1, u2, u3)
        return st, self._np(u1, n), self._np(u2, n), self._np(u3, n)

    def phase_alt(self, p, s):
        n = self.NC
        u1, u2 = self._arr(n), self._arr(n)
        st = self.fn("phase_alt")(p, float(s), u1, u2)
        return st, self._np(u1, n), self._np(u2, n)

    def slip(self, p, s):
        n = self.NSLIDE
        a = self._arr(n) if n else self.ffi.NULL
        st = self.fn("slip")(p, float(s), a)
        return st, (self._np(a, n) if n else np.zeros(0))

    def cone(self, p, s, direction):
        F = self.ffi.new(f"{self.real}[{self.FA_MAX_ROWS}][{self.NC}]")
        nr, ne = self.ffi.new("int *"), self.ffi.new("int *")
        st = self.fn("cone")(p, float(s), int(direction), F, nr, ne)
        rows = max(0, min(nr[0], self.FA_MAX_ROWS))
        FA = np.array([[F[i][j] for j in range(self.NC)] for i in range(rows)], dtype=float).reshape(rows, self.NC)
        return st, FA, ne[0]

    def bounds(self, p, mode, s, sd):
        m = self.modes[mode] if isinstance(mode, str) else int(mode)
        out = self.ffi.new(f"{self.name}_interval[{self.MAX_INTERVALS}]")
        n = self.ffi.new("int *")
        n[0] = -1
        st = self.fn("bounds")(p, m, float(s), float(sd), out, n)
        k = n[0]
        ivs = [(out[i].lo, out[i].hi) for i in range(max(0, min(k, self.MAX_INTERVALS)))]
        return st, ivs

    def bounds_raw(self, p, mode, s, sd):
        """(status, intervals, n_out) with n_out as written by the C (for contract checks)."""
        m = self.modes[mode] if isinstance(mode, str) else int(mode)
        out = self.ffi.new(f"{self.name}_interval[{self.MAX_INTERVALS}]")
        n = self.ffi.new("int *")
        n[0] = -1
        st = self.fn("bounds")(p, m, float(s), float(sd), out, n)
        return st, [(out[i].lo, out[i].hi) for i in range(self.MAX_INTERVALS)], n[0]

    def controls(self, p, s, sd, sdd):
        n = self.NQ_R
        a, b, c = self._arr(n), self._arr(n), self._arr(n)
        st = self.fn("controls")(p, float(s), float(sd), float(sdd), a, b, c)
        return st, self._np(a, n), self._np(b, n), self._np(c, n)

    # -- helpers for the reference --------------------------------------------
    def qfun(self, p):
        """s -> q(s) from the C path; raises ValueError on a status other than OK."""

        def q(s):
            st, qq, _, _ = self.path(p, s)
            if st != self.OK:
                raise ValueError(f"{self.name}_path(s={s!r}) returned status {st}")
            return qq

        return q


SCENES_DIR = ROOT / "scenes"


def scenes():
    """[(scene name, path to its TOML)] for every scenes/*.toml, sorted by file name."""
    import tomllib

    out = []
    for f in sorted(SCENES_DIR.glob("*.toml")):
        try:
            data = tomllib.loads(f.read_text())
            out.append((data["scene"]["name"], f))
        except Exception:  # a broken scene file is the generator's tests' business
            continue
    return out


def scene_data(name):
    import tomllib

    for n, f in scenes():
        if n == name:
            return tomllib.loads(f.read_text())
    raise KeyError(name)


def require(scene):
    """The compiled scene, or pytest.skip when `make generate` has not produced it yet."""
    import pytest

    if not available(scene):
        pytest.skip(f"no generated code for scene {scene!r} (generated/{scene}/{scene}.c): run `make generate`")
    return load(scene)
