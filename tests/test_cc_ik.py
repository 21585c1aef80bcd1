"""runtime/cc_ik.c called directly (the solver every numeric-IK scene calls): kernels written here
as cffi callbacks, for systems whose solutions are known in closed form, and its constants against
the generator's (codegen/derive/numik.py, whose Python copy of the algorithm checks scenes at generation).

* F(x, s) = (x0^2 - (1 + s), x1 - s x0): x0 = sqrt(1 + s), x1 = s sqrt(1 + s), with x', x''
  differentiated by hand;
* statuses: a seed on the other branch (x0 < 0: det J's sign) is DOMAIN, a seed farther than
  CC_IK_JUMP is DOMAIN, a singular J (x0 = 0 at s = -1) is SINGULAR, NULL pointers and n out of
  [1, CC_IK_MAX] are BAD_ARG.
"""

import math
import re

import cffi
import numpy as np
import pytest

import cload
from contactgen.derive import numik

CDEF = """
typedef void (*cc_ik_fj_fn)(const void *ctx, double s, const double *x, double *F, double (*J)[8]);
typedef void (*cc_ik_fs_fn)(const void *ctx, double s, const double *x, double *b);
typedef void (*cc_ik_r2_fn)(const void *ctx, double s, const double *x, const double *dx, double *b);
typedef struct { int n; cc_ik_fj_fn fj; cc_ik_fs_fn fs; cc_ik_r2_fn r2; const double *seed; double sign; } cc_ik_system;
int cc_ik_solve(const cc_ik_system *a, const void *ctx, double s, double s0, double span, const double *seed,
    double *x, double *d1, double *d2);
"""


def _header_macros():
    text = (cload.ROOT / "runtime" / "cc_ik.h").read_text()
    out = {}
    for name, val in re.findall(r"^#define (CC_IK_\w+) (?:CC_R\()?([-0-9.e]+)\)?", text, flags=re.M):
        out[name] = float(val)
    return out


def test_constants_agree_with_the_generator():
    m = _header_macros()
    assert m["CC_IK_MAX"] == numik.IK_MAX and m["CC_IK_MAXIT"] == numik.IK_MAXIT
    assert m["CC_IK_STEPS"] == numik.IK_STEPS and m["CC_IK_JUMP"] == numik.IK_JUMP
    assert m["CC_IK_RCOND"] == numik.IK_RCOND and m["CC_IK_TOL_EPS"] == numik.IK_TOL_EPS
    assert m["CC_IK_MAX"] == 8  # the cdef above


@pytest.fixture(scope="module")
def ik():
    lib = cload.require("block_3r")  # a numeric-IK scene: its library links runtime/cc_ik.c
    ffi = cffi.FFI()
    ffi.cdef(CDEF)
    C = ffi.dlopen(str(lib.so))

    @ffi.callback("void(const void *, double, const double *, double *, double (*)[8])")
    def fj(ctx, s, x, F, J):
        F[0], F[1] = x[0] * x[0] - (1 + s), x[1] - s * x[0]
        J[0][0], J[0][1], J[1][0], J[1][1] = 2 * x[0], 0.0, -s, 1.0

    @ffi.callback("void(const void *, double, const double *, double *)")
    def fs(ctx, s, x, b):  # -F_s
        b[0], b[1] = 1.0, x[0]

    @ffi.callback("void(const void *, double, const double *, const double *, double *)")
    def r2(ctx, s, x, dx, b):  # -(d/ds (J x' + F_s) at fixed x'): (2 x0'^2, -2 x0')
        b[0], b[1] = -2 * dx[0] * dx[0], 2 * dx[0]

    seed = ffi.new("double[2]", [1.0, 0.0])  # the solution at s0 = 0
    sysm = ffi.new("cc_ik_system *", [2, fj, fs, r2, seed, 1.0])  # det J = 2 x0 > 0
    return ffi, C, sysm, (fj, fs, r2, seed)


def _solve(ik, s, seed=None, sysm=None):
    ffi, C, a, _ = ik
    x, d1, d2 = (ffi.new("double[2]") for _ in range(3))
    sd = ffi.new("double[2]", list(seed)) if seed is not None else ffi.NULL
    st = C.cc_ik_solve(sysm if sysm is not None else a, ffi.NULL, s, 0.0, 3.0, sd, x, d1, d2)
    return st, list(x), list(d1), list(d2)


def _exact(s):
    r = math.sqrt(1 + s)
    return [r, s * r], [0.5 / r, r + 0.5 * s / r], [-0.25 / r**3, 1 / r - 0.25 * s / r**3]


@pytest.mark.parametrize("s", [0.0, 0.3, 1.7, 3.0, -0.6])
def test_continuation_is_the_closed_form(ik, s):
    st, x, d1, d2 = _solve(ik, s)
    assert st == 0
    ex = _exact(s)
    for got, want in zip((x, d1, d2), ex):
        assert np.max(np.abs(np.array(got) - want)) < 1e-12 * (1 + np.max(np.abs(want)))


def test_seeded_solve_and_its_statuses(ik):
    ex = _exact(1.2)
    st, x, _, _ = _solve(ik, 1.2, seed=[ex[0][0] + 0.1, ex[0][1] - 0.1])
    assert st == 0 and np.allclose(x, ex[0], atol=1e-13)
    assert _solve(ik, 1.2, seed=[-ex[0][0], -ex[0][1]])[0] == 2  # the other branch: DOMAIN
    assert _solve(ik, 1.2, seed=[ex[0][0] + 0.9, ex[0][1]])[0] == 2  # farther than CC_IK_JUMP
    assert _solve(ik, -1.0, seed=[1e-3, 0.0])[0] in (2, 4)  # x0 = 0: singular J, never OK


def test_bad_arguments(ik):
    ffi, C, a, (fj, fs, r2, seed) = ik
    x, d1, d2 = (ffi.new("double[2]") for _ in range(3))
    assert C.cc_ik_solve(ffi.NULL, ffi.NULL, 0.5, 0.0, 3.0, ffi.NULL, x, d1, d2) == 6
    assert C.cc_ik_solve(a, ffi.NULL, 0.5, 0.0, 3.0, ffi.NULL, ffi.NULL, d1, d2) == 6
    for n in (0, 9):
        bad = ffi.new("cc_ik_system *", [n, fj, fs, r2, seed, 1.0])
        assert C.cc_ik_solve(bad, ffi.NULL, 0.5, 0.0, 3.0, ffi.NULL, x, d1, d2) == 6


def test_more_unknowns_than_the_runtime_holds_is_refused_in_one_line():
    """A system of CC_IK_MAX + 1 unknowns: a SceneError naming the arm's branch key, at generation."""
    from types import SimpleNamespace

    import sympy as sp

    from contactgen.errors import SceneError

    xs = sp.symbols(f"x0:{numik.IK_MAX + 1}", real=True)
    scene = SimpleNamespace(params=[], symbols={}, file="big.toml", s_range=(0, 1))
    with pytest.raises(SceneError) as e:
        numik.IkArm(scene, SimpleNamespace(name="arm"), xs, [x - 1 for x in xs], None)
    assert e.value.key == "path.branch.arm" and "at most 8 unknowns" in str(e.value) and "\n" not in str(e.value)
