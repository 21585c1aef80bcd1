"""Issue 21 item 7: a non-finite value anywhere in a runtime function's inputs is
CC_NONFINITE, never OK with NaN outputs; a knot array out of time order is CC_BAD_ARG.

Knot arrays: cc_resample checks every knot once (O(n), against its evaluations);
cc_eval (per control tick, O(log n)) checks the knots it reads: the two ends and the
bracketing pair. The expected answers are written here by hand (a two-segment plan
s = t^2 / 2, whose knots integrate exactly), not taken from the C.
"""

import math

import pytest

import cload
from contactgen.api import api

NONFINITE, BAD_ARG, OK = 3, 6, 0
BADS = (math.nan, math.inf, -math.inf)


@pytest.fixture(scope="module")
def rt():
    sc = api.load(cload.GENERATED / "paper_pr")
    _SCENE.append(sc)
    return sc.ffi, sc.lib


_SCENE = []  # the one loaded scene (its ffi owns the types)


def _knots(ffi, rows):
    k = ffi.new("cc_knot[]", len(rows))
    for i, (t, s, sd, sdd) in enumerate(rows):
        k[i].t, k[i].s, k[i].sd, k[i].sdd = t, s, sd, sdd
    return k


# s = t^2 / 2, s_dot = t, s_ddot = 1 at t = 0, 0.5, 1, 1.5, 2
ROWS = [(t, 0.5 * t * t, t, 1.0) for t in (0.0, 0.5, 1.0, 1.5, 2.0)]


def test_eval_of_clean_knots_is_the_exact_cubic(rt):
    ffi, lib = rt
    k, out = _knots(ffi, ROWS), ffi.new("cc_knot *")
    assert lib.cc_eval(k, 5, 1.25, out) == OK
    assert abs(out.s - 0.5 * 1.25**2) < 1e-15 and abs(out.sd - 1.25) < 1e-15 and out.sdd == 1.0


@pytest.mark.parametrize("bad", BADS)
@pytest.mark.parametrize("field", ["t", "s", "sd", "sdd"])
def test_a_non_finite_knot_that_eval_reads_is_nonfinite(rt, field, bad):
    """The NaN knot times of the issue (cc_eval returned OK with NaN outputs), and every
    other field: at the ends always, inside where it brackets t."""
    ffi, lib = rt
    out = ffi.new("cc_knot *")
    for j, t in ((0, 1.25), (4, 1.25), (2, 1.25), (3, 1.25), (2, 0.75)):
        k = _knots(ffi, ROWS)
        setattr(k[j], field, bad)
        assert lib.cc_eval(k, 5, t, out) == NONFINITE, (j, t)


def test_eval_of_a_knot_it_does_not_read_is_the_clean_answer(rt):
    """O(log n): a NaN in a knot outside the bracket is not read, and the answer is the
    clean array's (not a wrong value)."""
    ffi, lib = rt
    k, out = _knots(ffi, ROWS), ffi.new("cc_knot *")
    k[1].sd = math.nan
    assert lib.cc_eval(k, 5, 1.75, out) == OK
    assert abs(out.s - 0.5 * 1.75**2) < 1e-15 and abs(out.sd - 1.75) < 1e-15


def test_eval_refuses_reversed_ends(rt):
    """An interior knot out of order is not seen by cc_eval's O(log n) (cc_resample sees it)."""
    ffi, lib = rt
    out = ffi.new("cc_knot *")
    assert lib.cc_eval(_knots(ffi, list(reversed(ROWS))), 5, 1.0, out) == BAD_ARG


@pytest.mark.parametrize("bad", BADS)
@pytest.mark.parametrize("j", range(5))
@pytest.mark.parametrize("field", ["t", "s", "sd", "sdd"])
def test_resample_checks_every_knot(rt, field, j, bad):
    ffi, lib = rt
    k = _knots(ffi, ROWS)
    setattr(k[j], field, bad)
    smp, ns = ffi.new("cc_knot[]", 100), ffi.new("int *")
    assert lib.cc_resample(k, 5, 0.1, ffi.NULL, ffi.NULL, 0, smp, ffi.NULL, ffi.NULL, ffi.NULL, 100, ns) == NONFINITE
    assert ns[0] == 0


def test_resample_refuses_times_out_of_order_and_samples_clean_knots(rt):
    ffi, lib = rt
    smp, ns = ffi.new("cc_knot[]", 100), ffi.new("int *")
    rows = list(ROWS)
    rows[1], rows[2] = rows[2], rows[1]
    args = (0.1, ffi.NULL, ffi.NULL, 0, smp, ffi.NULL, ffi.NULL, ffi.NULL, 100, ns)
    assert lib.cc_resample(_knots(ffi, rows), 5, *args) == BAD_ARG
    assert lib.cc_resample(_knots(ffi, ROWS), 5, *args) == OK and ns[0] == 21
    assert all(abs(smp[i].s - 0.5 * smp[i].t ** 2) < 1e-14 for i in range(21))


@pytest.mark.parametrize(
    "field",
    [
        "s_min",
        "s_max",
        "dt",
        "sdd_fixed",
        "mvc_ds",
        "sd_cap",
        "rest_eps",
        "retreat_tol",
        "sdd_margin",
        "sdd_margin_frac",
    ],
)
def test_every_real_config_field_is_checked_by_plan_and_integrate(rt, field):
    ffi, lib = rt
    cfg, res = ffi.new("cc_config *"), ffi.new("cc_result *")
    assert lib.cc_config_default(cfg, 0.0, 1.0, 1e-2) == OK
    setattr(cfg, field, math.nan)
    traj, work, n = ffi.new("cc_knot[]", 64), ffi.new("cc_knot[]", 64), ffi.new("int *")
    fn = ffi.cast("cc_bounds_fn", 0)
    # the configuration is checked before the callback is looked at: a NULL one is BAD_ARG first
    assert lib.cc_plan(cfg, fn, ffi.NULL, 0.1, 0.0, 0.9, 0.0, traj, 64, work, 64, res) == BAD_ARG
    sc = _SCENE[0]
    bf = sc.fn("cc_bounds")
    ctx = ffi.new("paper_pr_cc_ctx *")
    ctx.p, ctx.mode = sc.params(), 1
    assert lib.cc_plan(cfg, bf, ctx, 1.0, 0.0, 1.2, 0.0, traj, 64, work, 64, res) == NONFINITE
    assert lib.cc_integrate(cfg, bf, ctx, 1, 0, 0.0, 1.0, 0.0, 0.1, 1, traj, 64, n, res) == NONFINITE


@pytest.mark.parametrize("name", ["margin_fmax", "m", "alpha"])
@pytest.mark.parametrize("bad", BADS)
def test_a_non_finite_parameter_is_nonfinite_before_any_other_check(name, bad):
    """Every parameter (margin_fmax = +inf excepted: the documented 'no cap'), even with
    another parameter out of range (a negative mass: BAD_PARAM otherwise)."""
    lib = cload.require("paper_pr")
    if name == "margin_fmax" and bad == math.inf:
        assert lib.check_params(lib.params(margin_fmax=bad)) == OK
        return
    assert lib.check_params(lib.params(**{name: bad})) == NONFINITE
    other = "Theta" if name == "m" else "m"
    assert lib.check_params(lib.params(**{name: bad, other: -1.0})) == NONFINITE
