"""Plan.replan (codegen/api/replan.py): cc_replan through the Python API, warm-started on the
previous Plan, against a cold Scene.plan from the same state (cc_plan through the API, the
independent reference: it knows nothing of the previous plan). States perturbed from fig4's plan
(paper_pr case 1), both modes: the same status, the duration within 1e-4 relative (issue 23's
aim), and knots admissible in the scene's own bounds. Bad input is a named error."""

import math
import warnings

import numpy as np
import pytest

import contactgen
from contactgen.api.native import StatusError

REL = 1e-4
ROOT = __import__("pathlib").Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def sc():
    return contactgen.load(ROOT / "generated" / "paper_pr")


def _fig4(sc, mode):
    c = sc.case(1)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", contactgen.PaperModeWarning)
        return c, sc.plan(c.start, c.goal, params=c.params, mode=mode)


def _states(sc, c, plan, n=8):
    """n states at equal times along plan, s moved by +-2 % of the domain, s_dot by +-5 %"""
    lo, hi = sc.range(c.params)
    out = []
    for j in range(n):
        s, sd, _ = plan.at(plan.duration * (j + 0.5) / n)
        a, b = [(1, 1), (-1, -1), (1, -1), (-1, 1)][j % 4]
        out.append((min(max(float(s) + 0.02 * (hi - lo) * a, lo), hi), float(sd) * (1 + 0.05 * b)))
    return out


@pytest.mark.parametrize("mode", ["paper", "consistent"])
def test_replan_is_the_cold_plan(sc, mode):
    c, plan = _fig4(sc, mode)
    assert plan.switches[0].name == "RETREAT_BRAKE"  # fig4 retreats: the warm start's backward part is used
    n_ok = 0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", contactgen.PaperModeWarning)
        for j, (s, sd) in enumerate(_states(sc, c, plan)):
            w = plan.replan(s, sd, check=False)
            cold = sc.plan((s, sd), c.goal, params=c.params, mode=mode, check=False)
            assert w.status_name == cold.status_name, (s, sd, w.message, cold.message)
            if not cold.ok:
                continue
            n_ok += 1
            assert abs(w.duration - cold.duration) <= REL * cold.duration, (s, sd, w.duration, cold.duration)
            assert (w.start, w.goal, w.mode) == ((s, sd), plan.goal, mode)
            assert w.t[0] == 0 and w.s[0] == pytest.approx(s, abs=1e-12) and w.s[-1] == pytest.approx(c.goal[0])
            # the knots away from rest and from jumps inside the scene's own admissible set
            keep = (np.abs(w.s_dot) > 1e-3) & np.r_[np.diff(w.t) > 0, False] & np.r_[False, np.diff(w.t) > 0]
            b = sc.bounds(w.s[keep], w.s_dot[keep], mode=mode, params=c.params)
            assert (b.n > 0).all()
            tol = 1e-6 * (1 + np.abs(w.s_ddot[keep]))
            assert ((w.s_ddot[keep] >= b.lower - tol) & (w.s_ddot[keep] <= b.upper + tol)).all()
            if j < 4:
                _assert_chain(sc, c, mode, w)
    assert n_ok >= 5


def _assert_chain(sc, c, mode, w):
    """a replan of the replan (the moving start, twice) is again the cold plan"""
    s2, sd2, _ = w.at(0.5 * w.duration)
    w2 = w.replan(float(s2), float(sd2), check=False)
    cold2 = sc.plan((float(s2), float(sd2)), c.goal, params=c.params, mode=mode, check=False)
    assert w2.status_name == cold2.status_name, (float(s2), float(sd2), w2.message, cold2.message)
    if cold2.ok:
        assert abs(w2.duration - cold2.duration) <= REL * cold2.duration


def test_replan_of_a_replan_paper(sc):
    """was COARSE_DT: the warm plan's ACC_TO_DEC switch time and its knot pair's time one ulp apart
    (knots and switches moved in time by differently rounded sums), so warm_goal took the wrong pair"""
    c, plan = _fig4(sc, "paper")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", contactgen.PaperModeWarning)
        s, sd = _states(sc, c, plan)[0]
        w = plan.replan(s, sd)
        assert w.switches[0].name == "RETREAT_BRAKE"
        s2, sd2, _ = w.at(0.5 * w.duration)
        assert plan.replan(float(s2), float(sd2)).ok  # from the first plan: OK
        _assert_chain(sc, c, "paper", w)


@pytest.mark.parametrize(
    "s, sd, what",
    [
        (math.nan, 0.0, "s = nan is not finite"),
        (1.0, math.inf, "s_dot = inf is not finite"),
        (10.0, 0.0, "outside the plan's domain"),
        (-10.0, 0.0, "outside the plan's domain"),
        ("1.0", 0.0, "not a real number"),
    ],
)
def test_bad_start_is_a_named_error(sc, s, sd, what):
    _, plan = _fig4(sc, "consistent")
    with pytest.raises(ValueError, match="replan: .*" + what.replace("(", r"\(")):
        plan.replan(s, sd)


def test_start_above_the_mvc_is_start_infeasible(sc):
    c, plan = _fig4(sc, "consistent")
    s, sd = 0.9, -30.0  # moving backward faster than the bounds allow (consistent mode)
    b = sc.bounds(s, sd, params=c.params)
    assert int(b.n) == 0  # the reference: the scene's bounds are empty there
    with pytest.raises(StatusError, match=r"cc_replan returned START_INFEASIBLE .*the start \(s=0.9, s_dot=-30.0\)"):
        plan.replan(s, sd)
    r = plan.replan(s, sd, check=False)
    assert not r.ok and r.status_name == "START_INFEASIBLE" and r.n_knots == 0


def test_a_failed_plan_cannot_be_replanned(sc):
    c, plan = _fig4(sc, "consistent")
    bad = plan.replan(0.9, -30.0, check=False)
    with pytest.raises(ValueError, match="replan: the previous plan is not of use"):
        bad.replan(1.0, 0.0)
