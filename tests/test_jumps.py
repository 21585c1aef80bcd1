"""Two jumps of the bounds within one step (issue 11, item 4; docs/integrator.md,
"Jumps"), on the toy bounds of tests/integrator_harness.py (kind 4: the upper
bound a0 for s < s1, a1 on [s1, k), b from k on) against the exact solution
(piecewise constant s'', so piecewise parabolic s(t)).

Run:  .venv/bin/python -m pytest -q tests/test_jumps.py
"""

import math

import numpy as np
import pytest

from integrator_harness import POLICY_MAX, get_lib


@pytest.fixture(scope="module")
def L():
    return get_lib()


def _exact(levels, edges, s0, sd0, T):
    """s'' = levels[i] on [edges[i-1], edges[i]) (s increasing): the state at
    time T and the times the edges are reached"""
    t, s, sd, times = 0.0, s0, sd0, []
    for i, a in enumerate(levels):
        e = edges[i] if i < len(edges) else math.inf
        tau = math.inf if math.isinf(e) else (-sd + math.sqrt(sd * sd + 2.0 * a * (e - s))) / a
        if t + tau >= T:
            d = T - t
            return s + sd * d + 0.5 * a * d * d, sd + a * d, times
        t += tau
        s = e
        sd += a * tau
        times.append(t)
    raise AssertionError("unreachable")


DT, T_END, SD0 = 0.01, 0.5, 1.0


def _run(L, a0, a1, b, s1, s2):
    p = L.toy(4, a0=a0, a1=a1, b=b, s1=s1, k=s2, A=10.0)
    st, arr, _ = L.integrate(
        L.config(-2.0, 3.0, DT), L.lib.toy_bounds, p, 1, POLICY_MAX, 0.0, SD0, T_END, stop_at_rest=0
    )
    assert st == 0
    se, sde, times = _exact([a0, a1, b], [s1, s2], 0.0, SD0, T_END)
    pairs = [i for i in range(1, len(arr)) if arr[i, 0] == arr[i - 1, 0]]
    return arr, (se, sde), times, pairs


# (a0, a1, b): the later jump the larger, the earlier the larger, and the
# same sign twice; both jumps within 0.003 in s (0.0025 s at s_dot ~ 1.2,
# a quarter of the step), at 9 places relative to the step grid
@pytest.mark.parametrize("levels", [(1.0, 2.0, 3.0), (3.0, 1.0, 2.0), (2.0, 1.0, 0.5), (1.0, 1.5, 3.5)])
@pytest.mark.parametrize("s1", list(np.linspace(0.4, 0.412, 9)))
def test_two_jumps_in_one_step_are_two_knot_pairs(L, levels, s1):
    """each jump is a knot pair at its exact time (to 1e-8 s) with the exact
    left and right limits, and the end state is exact to 1e-8; before, the
    second jump of a step (or the first, when the later one was larger) was
    integrated through: errors of 1e-5 to 2e-3 in s_dot."""
    a0, a1, b = levels
    arr, (se, sde), times, pairs = _run(L, a0, a1, b, s1, s1 + 0.003)
    assert len(pairs) == 2, (pairs, times)
    for i, tj, (left, right) in zip(pairs, times, ((a0, a1), (a1, b))):
        assert arr[i, 0] == pytest.approx(tj, abs=1e-8)
        assert arr[i - 1, 3] == left and arr[i, 3] == right
    assert arr[-1, 1] == pytest.approx(se, abs=1e-8) and arr[-1, 2] == pytest.approx(sde, abs=1e-8), (
        arr[-1, 1] - se,
        arr[-1, 2] - sde,
    )


@pytest.mark.parametrize("s1", list(np.linspace(0.4, 0.416, 17)))
def test_a_window_longer_than_half_a_step_is_seen(L, s1):
    """bounds that jump up and back down (1 -> 3 -> 1) within one step cancel
    at its end; the step's middle (its third RK4 stage) sees the window when
    it lasts more than half a step (here 0.0075 in s, about 0.6 steps):
    always two knot pairs and the exact end state."""
    arr, (se, sde), times, pairs = _run(L, 1.0, 3.0, 1.0, s1, s1 + 0.0075)
    assert len(pairs) == 2, (pairs, times)
    assert arr[-1, 2] == pytest.approx(sde, abs=1e-8), arr[-1, 2] - sde


def test_a_shorter_window_is_seen_when_it_holds_a_stage(L):
    """a window of 0.003 in s (0.2 steps) is seen only when it holds a step's
    middle or end (measured: 18 of 41 places); where it is seen, the end state
    is exact; where not, the error is the window's whole effect (documented)."""
    seen = 0
    for s1 in np.linspace(0.4, 0.42, 41):
        arr, (se, sde), times, pairs = _run(L, 1.0, 3.0, 1.0, s1, s1 + 0.003)
        if pairs:
            seen += 1
            assert len(pairs) == 2 and arr[-1, 2] == pytest.approx(sde, abs=1e-8)
    assert 10 <= seen < 41, seen
