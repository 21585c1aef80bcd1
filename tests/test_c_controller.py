"""Issue 22 item 3: the rollout's controller is the C controller (runtime/cc_track.c through
contactgen.Tracker, controller kind "c"), the code a firmware runs, in worlds that differ
from the model."""

import os

import numpy as np
import pytest

import contactgen
from contactgen import simulate as sim
from contactgen.api.track import Tracker, TrackConfig

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCENE = os.path.join(ROOT, "scenes", "paper_pr.toml")
GEN = os.path.join(ROOT, "generated", "paper_pr")
FIG4_MARGINS = dict(mode="consistent", f_max=100.0, delta={"C": 0.05}, f_min={"A": 3.0})
FIG4_FF = {"f_min": {"A": 3.0}, "delta": {"C": 0.05}}


@pytest.fixture(scope="module")
def lib():
    return contactgen.load(GEN)


def test_the_rollouts_commands_are_the_c_controllers(lib):
    """fig3 (paper mode) at 1 kHz with 2 ms latency and seeded noise: the commands the rollout
    sent are, tick for tick, those of a Tracker fed the rollout's recorded measurements alone
    (no deflection, no feed-forward: the command is the C's own)."""
    plan, info = sim.plan_case(SCENE, "fig3", mode="paper", generated=GEN, period=1e-3)
    c = sim.CTrack(lib, info["params"], "paper", config={"latency": 2e-3})
    ctl = sim.Controller("c", rate_min=0.5, c=c)
    world = sim.World(latency=2e-3, noise_s=1e-3, seed=3)
    st = sim.Settings()
    st.hold = 0.1
    r = sim.rollout(SCENE, plan, info["scene_params"], st, controller=ctl, world=world)
    m, cmd = r.measurements, r.commands
    assert len(m["t"]) == len(cmd["q"]) > 100
    knots = np.column_stack([plan.t, plan.s, plan.sd, plan.sdd])
    tk = Tracker(
        lib,
        knots,
        params=info["params"],
        mode="paper",
        config=TrackConfig(
            period=1e-3, time_constant=0.05, rate_min=0.5, rate_max=2.0, speed_floor=0.05, clip=False, latency=2e-3
        ),
    )
    n_live = 0
    for k in range(len(m["t"])):
        res = tk.tick(m["s"][k], m["t_s"][k], m["t"][k])
        if res.ok and not res.has("DONE") and not res.has("HOLD"):
            n_live += 1
            assert np.array_equal(cmd["q"][k], res.q_r) and np.array_equal(cmd["qd"][k], res.q_r_dot), k
            assert cmd["plan_time"][k] == res.tau
    assert n_live > 0.5 * len(m["t"])
    # the world is not the controller's: the measurements are noisy (seeded) and late
    assert np.std(m["s"] - m["s_true"]) == pytest.approx(1e-3, rel=0.2)
    late = m["t"] >= 2e-3  # before the latency has passed, the first sample is the measurement
    assert np.allclose((m["t"] - m["t_s"])[late], 2e-3, atol=1e-9)


def test_an_unknown_kind_and_a_missing_ctrack_are_named():
    plan, info = sim.plan_case(SCENE, "fig3", mode="paper", generated=GEN, period=1e-3)
    with pytest.raises(ValueError, match=r"unknown controller kind 'cc' \(open, phase, c\)"):
        sim.rollout(SCENE, plan, info["scene_params"], controller=sim.Controller("cc"))
    with pytest.raises(ValueError, match="needs Controller.c = CTrack"):
        sim.rollout(SCENE, plan, info["scene_params"], controller=sim.Controller("c"))


def _fig4(lib, world, indices):
    plan, info = sim.plan_case(SCENE, "fig4", generated=GEN, period=5e-4, **FIG4_MARGINS)
    ctl = sim.tracking_controller(FIG4_FF, c=sim.CTrack(lib, info["params"], "consistent"))
    S = sim.neighbourhood()
    out = []
    for i in indices:
        S[i].record_every = 4
        r = sim.rollout(SCENE, plan, info["scene_params"], S[i], controller=ctl, world=world)
        out.append((sim.label(S[i]), r, plan.duration))
    return out


@pytest.mark.slow
def test_fig4_with_margins_passes_with_the_c_controller(lib):
    """The acceptance of docs/simulation.md ("The tracking controller") with the C clock:
    settings 1, 2, 5 of the neighbourhood, the nominal world, 2 kHz."""
    for label, r, duration in _fig4(lib, sim.World(), (1, 2, 5)):
        assert r.passed, (label, r.reasons)
        assert np.abs(r.slip["C"]).max() < 4.5e-3, label
        assert r.t_plan_end < 1.05 * duration, (label, r.t_plan_end)


@pytest.mark.slow
def test_fig4_with_ten_percent_more_friction_fails_with_the_c_controller_too(lib):
    """The world's friction x1.1 at every contact (issue 22's table: the Python controller fails
    3/3 with 18 mm of slip at C): the nominal plan's C controller does not rescue it either."""
    res = _fig4(lib, sim.World(friction=1.1), (1,))
    assert not any(r.passed for _, r, _ in res), [(lab, r.reasons) for lab, r, _ in res]
