"""The rollout's response to the C tracker's flags (CTrack.on_violation: report / stop / replan;
codegen/simulate/ctrack.py, docs/simulation.md "When the controller acts"), on fig3 (paper mode,
1 kHz, 2 ms latency, 1 mrad noise): report is the rollout as it was; stop holds the last command
at rest from the tick the policy fires (checked against the recorded ticks: the act_ticks-th
consecutive OFF_PLAN tick) and says so in the verdict; replan continues on cc_replan's plans
from the predicted state, the plan clock continuing; bad options are named."""

import os

import numpy as np
import pytest

import contactgen
from contactgen import simulate as sim
from contactgen.simulate import cli

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCENE = os.path.join(ROOT, "scenes", "paper_pr.toml")
GEN = os.path.join(ROOT, "generated", "paper_pr")
OFF_PLAN = 16


@pytest.fixture(scope="module")
def fig3():
    lib = contactgen.load(GEN)
    plan, info = sim.plan_case(SCENE, "fig3", mode="paper", generated=GEN, period=1e-3)
    return lib, plan, info


def _roll(fig3, world, **c):
    lib, plan, info = fig3
    cfg = {"latency": 2e-3} | c.pop("config", {})
    ct = sim.CTrack(lib, info["params"], "paper", config=cfg, plan=info["api_plan"], **c)
    st = sim.Settings()
    st.hold = 0.2
    w = sim.World(latency=2e-3, noise_s=1e-3, seed=3, **world)
    return sim.rollout(
        SCENE, plan, info["scene_params"], st, controller=sim.Controller("c", rate_min=0.5, c=ct), world=w
    )


def test_report_is_the_rollout_as_before(fig3):
    a = _roll(fig3, dict(friction=0.7))
    b = _roll(fig3, dict(friction=0.7), on_violation="report", act_ticks=3)
    assert a.actions == b.actions == [] and a.replans == 0 and a.stopped is None
    assert np.array_equal(a.s, b.s) and np.array_equal(a.commands["q"], b.commands["q"])
    assert not a.passed and not any(r.startswith("stopped") for r in a.reasons)
    assert sum(bool(f & OFF_PLAN) for _, _, f, _, _ in a.track) > 20  # the flags were there, unheeded


def test_stop_is_the_safe_hold(fig3):
    r = _roll(fig3, dict(friction=0.7), on_violation="stop", act_ticks=10)
    assert not r.passed and r.reasons[0].startswith("stopped: OFF_PLAN at t = ")
    (a,) = r.actions
    assert a["action"] == "stop" and a["flags"] == ["OFF_PLAN"]
    # the reference: the 10th consecutive OFF_PLAN tick of the recorded ticks
    run, t_fire = 0, None
    for t, status, flags, _, _ in r.track:
        run = run + 1 if (flags & OFF_PLAN or status != 0) else 0
        if run == 10:
            t_fire = t
            break
    assert a["t"] == t_fire
    assert r.track[-1][0] == t_fire  # no tick after the stop: the C is not called again
    n0 = len(r.track) - 1  # the commands, one per control tick: from the firing tick on, the hold
    q = r.commands["q"][n0:]
    assert len(q) > 100 and (q == q[0]).all() and np.isnan(r.commands["qd"][n0:]).all()
    assert np.array_equal(q[0], r.commands["q"][n0 - 1])  # the last command, held
    assert r.t[-1] == pytest.approx(t_fire + 0.2, abs=2e-3)  # the rollout ends a hold after the stop


def test_replan_goes_on_from_the_predicted_state(fig3):
    r = _roll(fig3, dict(mass=1.3), on_violation="replan", act_ticks=5, config={"track_tol": 0.003})
    reps = [a for a in r.actions if a["action"] == "replan"]
    assert r.replans == len(reps) >= 2
    for a in reps:
        assert a["duration"] > 0 and a["flags"] == ["OFF_PLAN"]
    ts = [a["t"] for a in r.actions]
    assert all(b - a >= 5e-3 - 1e-9 for a, b in zip(ts, ts[1:]))  # a new run of 5 ticks each time
    pt = r.commands["plan_time"]
    assert (np.diff(pt) >= -1e-12).all()  # the plan clock goes on across the replans
    # the plan the records compare with starts each new plan at the state it was planned from
    for a in reps:
        i = int(np.searchsorted(r.t, a["t"] + 2e-3))
        assert abs(r.s_plan[i] - a["s_hat"]) < 0.02, (a, r.s_plan[i])
    if r.stopped is not None:  # a later replan may fail: it stops, and says why
        assert r.reasons[0].startswith("stopped: ") and "replan failed" in r.stopped["why"]
    assert r.summary().count("-> replan") == len(reps)


def test_bad_options_are_named(fig3):
    lib, plan, info = fig3
    with pytest.raises(ValueError, match="on_violation 'halt': one of report, stop, replan"):
        _roll(fig3, {}, on_violation="halt")
    with pytest.raises(ValueError, match="act_ticks 0"):
        _roll(fig3, {}, on_violation="stop", act_ticks=0)
    ct = sim.CTrack(lib, info["params"], "paper", on_violation="replan")
    with pytest.raises(ValueError, match="needs CTrack.plan"):
        sim.rollout(SCENE, plan, info["scene_params"], controller=sim.Controller("c", c=ct))


@pytest.mark.parametrize(
    "argv, msg",
    [
        (["--case", "fig3", "--on-violation", "stop"], "--on-violation stop: with --controller c only"),
        (["--plan", "x.npz", "--controller", "c"], "--controller c: needs --case"),
    ],
)
def test_cli_options_are_checked(capsys, argv, msg):
    assert cli.main([SCENE] + argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("contactgen simulate: ") and msg in err and len(err.strip().splitlines()) == 1
