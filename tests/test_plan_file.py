"""Saved plans (issue 25 item 2): Plan.save / Plan.load round-trip a plan exactly, the loaded plan
evaluates and resamples like the planned one, and every mistake in a file is named."""

import json
import math

import numpy as np
import pytest

import cload
import contactgen
from contactgen.api import planfile


@pytest.fixture(scope="module", params=["paper_pr", "paper_pr_f32"])
def planned(request):
    sc = cload.require(request.param).api
    c = sc.case("fig3")
    return sc, sc.plan(c.start, c.goal, dt=2e-3, params=c.params)


def test_a_saved_plan_loads_bit_for_bit(planned, tmp_path):
    sc, plan = planned
    f = plan.save(tmp_path / "fig3.json")
    back = contactgen.Plan.load(f, sc)
    for k in ("t", "s", "s_dot", "s_ddot"):
        assert np.array_equal(getattr(back, k), getattr(plan, k)), k
    assert (back.status_name, back.duration, back.mode, back.start, back.goal) == (
        plan.status_name,
        plan.duration,
        plan.mode,
        plan.start,
        plan.goal,
    )
    assert back.switches == plan.switches and back.n_knots == plan.n_knots
    # the loaded plan is a working plan: cc_eval and cc_resample (with the robot's commands) agree
    t = np.linspace(0, plan.duration, 37)
    assert all(np.array_equal(a, b) for a, b in zip(back.at(t), plan.at(t)))
    r0, r1 = plan.resample(5e-3), back.resample(5e-3)
    assert all(np.array_equal(a, b) for a, b in zip(r0, r1))
    # the file is the documented schema with the API's names
    d = json.loads(f.read_text())
    assert d["format"] == "contactgen-plan" and d["version"] == 1 and set(d["knots"]) == {"t", "s", "s_dot", "s_ddot"}
    assert d["params"]["h"] == pytest.approx(0.3) and d["scene"]["name"] == sc.name


def test_the_saved_duration_is_the_knots_last_time(planned, tmp_path):
    _, plan = planned
    d = json.loads(plan.save(tmp_path / "p.json").read_text())
    assert d["duration"] == pytest.approx(d["knots"]["t"][-1], rel=1e-6)
    # and an independent check of the knots: s integrates s_dot (trapezoid) within the step's error
    t, s, sd = (np.array(d["knots"][k]) for k in ("t", "s", "s_dot"))
    assert abs(s[-1] - s[0] - np.trapezoid(sd, t)) < 1e-3


def _edit(plan, tmp_path, fn):
    f = plan.save(tmp_path / "p.json")
    d = json.loads(f.read_text())
    fn(d)
    f.write_text(json.dumps(d))
    return f


BAD = [
    (lambda d: d.update(format="npz"), "format: expected 'contactgen-plan'"),
    (lambda d: d.update(version=2), "version: 2 is not a version"),
    (lambda d: d.update(version=True), "version: expected an integer"),
    (lambda d: d["scene"].update(name="paper_rr"), "scene.name: the plan is for 'paper_rr'"),
    (lambda d: d["scene"].update(sha256="0" * 64), "scene.sha256: the plan was made with other generated C"),
    (lambda d: d["params"].update(mu=0.5), "params.mu: not a parameter of"),
    (lambda d: d["params"].pop("h"), "params.h: missing"),
    (lambda d: d["params"].update(h="0.3"), "params.h: expected a finite number"),
    (lambda d: d.update(mode="consistant"), "mode: 'consistant' is not a mode"),
    (lambda d: d.update(start=[0.7]), "start: expected [s, s_dot]"),
    (lambda d: d["knots"]["s"].pop(), "knots: the arrays have different lengths"),
    (lambda d: d["knots"]["t"].reverse(), "knots.t: expected times from 0, never decreasing"),
    (lambda d: d["knots"]["s"].__setitem__(3, None), "knots.s[3]: expected a finite number"),
    (lambda d: d.update(status="FINE"), "status: 'FINE' is not a planner status"),
    (
        lambda d: d.update(switches=[{"kind": "jump", "t": 0, "s": 0, "s_dot": 0}]),
        "switches[0].kind: 'jump' is not a switch kind",
    ),
    (lambda d: d.pop("dt"), "dt: missing"),
]


@pytest.mark.parametrize("edit, why", BAD)
def test_a_bad_plan_file_is_named(planned, tmp_path, edit, why):
    sc, plan = planned
    if "scene.name" in why and sc.name != "paper_pr":
        pytest.skip("one precision is enough")
    f = _edit(plan, tmp_path, edit)
    with pytest.raises(contactgen.PlanFileError, match=f"p.json: {_re(why)}"):
        contactgen.Plan.load(f, sc)


def _re(text):
    import re

    return re.escape(text)


@pytest.mark.parametrize(
    "text, why",
    [
        ("{", "not JSON"),
        ("[1, 2]", "format: expected"),
        ('{"format": "contactgen-plan", "version": NaN}', "version: expected an integer"),
    ],
)
def test_not_a_plan_file(tmp_path, text, why):
    sc = cload.require("paper_pr").api
    f = tmp_path / "p.json"
    f.write_text(text)
    with pytest.raises(contactgen.PlanFileError, match=why):
        contactgen.Plan.load(f, sc)
    with pytest.raises(contactgen.PlanFileError, match="cannot read it"):
        contactgen.Plan.load(tmp_path / "missing.json", sc)


def test_the_other_precision_is_refused(tmp_path):
    dbl, f32 = cload.require("paper_pr").api, cload.require("paper_pr_f32").api
    c = dbl.case("fig3")
    f = dbl.plan(c.start, c.goal, dt=2e-3, params=c.params).save(tmp_path / "p.json")
    with pytest.raises(contactgen.PlanFileError, match="scene.name: the plan is for 'paper_pr'"):
        contactgen.Plan.load(f, f32)
    assert math.isfinite(planfile.read(f).data["duration"])
