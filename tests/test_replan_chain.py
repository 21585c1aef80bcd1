"""Chained replans (issue 23): cc_replan warm-started on a plan that is itself a replan, three
in a row along fig4's plans (paper_pr case 1), both modes. Each replan is compared with a cold
Scene.plan from the same state (cc_plan: it knows nothing of the previous plans): the same
status, the duration within 1e-4 relative. The chains go through the retreat's backward part
(the warm start's braking family taken from a warm plan, whose knots were moved in time) and its
forward part (the goal curve taken from a warm plan), the case where a replan of a replan
returned COARSE_DT (a switch time and its knots' time one ulp apart)."""

import warnings

import pytest

import contactgen

REL = 1e-4
ROOT = __import__("pathlib").Path(__file__).resolve().parents[1]
# each step: (where along the previous plan: "brake" = a fraction of its brake time, "T" = of its
# duration, the fraction); the state found there is perturbed by +-1 % of the domain in s, +-3 % in s_dot
CHAINS = [
    [("brake", 0.3), ("brake", 0.5), ("T", 0.5)],
    [("brake", 0.6), ("T", 0.5), ("T", 0.5)],
    [("T", 0.5), ("T", 0.3), ("T", 0.3)],
]


@pytest.fixture(scope="module")
def sc():
    return contactgen.load(ROOT / "generated" / "paper_pr")


def _state(sc, c, p, where, f, k):
    lo, hi = sc.range(c.params)
    sw = p.switches[0]
    t = f * (sw.t if where == "brake" and sw.name == "RETREAT_BRAKE" else p.duration)
    s, sd, _ = p.at(t)
    sg = (-1) ** k
    return min(max(float(s) + 0.01 * (hi - lo) * sg, lo), hi), float(sd) * (1 + 0.03 * sg)


@pytest.mark.parametrize("mode", ["paper", "consistent"])
@pytest.mark.parametrize("chain", range(len(CHAINS)))
def test_three_replans_in_a_row_are_the_cold_plans(sc, mode, chain):
    c = sc.case(1)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", contactgen.PaperModeWarning)
        p = sc.plan(c.start, c.goal, params=c.params, mode=mode)
        assert p.switches[0].name == "RETREAT_BRAKE"
        for k, (where, f) in enumerate(CHAINS[chain]):
            s, sd = _state(sc, c, p, where, f, k)
            w = p.replan(s, sd, check=False)
            cold = sc.plan((s, sd), c.goal, params=c.params, mode=mode, check=False)
            info = (k, s, sd, w.message, cold.message)
            assert w.status_name == cold.status_name, info
            assert cold.ok, info  # the chain is meant to go on: every state here has a plan
            assert abs(w.duration - cold.duration) <= REL * cold.duration, (info, w.duration, cold.duration)
            assert (w.start, w.goal, w.mode) == ((s, sd), p.goal, mode)
            p = w
