"""contactgen plan and contactgen check (issue 25 item 1): on every scene in scenes/ and on a scene
written here, against the API, a hand calculation and the LP on the object's Newton-Euler equations."""

import json
import math
import re
import textwrap

import numpy as np
import pytest

import contactgen
import reference as R
from contactgen.cli import cli

from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SCENES = sorted((ROOT / "scenes").glob("*.toml"))

# a box pushed along the floor by an (x, y) fingertip (the tutorial's own scene, numbers changed)
PUSH = textwrap.dedent("""
    [scene]
    name = "cli_push"
    [parameters]
    a = { value = 0.1 }
    b = { value = 0.05 }
    m = { value = 0.5 }
    g = { value = 9.81 }
    mu = { value = 0.25 }
    nu = { value = 0.5 }
    Theta = { value = 8.0 }
    [object]
    mass = "m"
    box = { half_length = "a", half_width = "b" }
    [object.points]
    BL = ["-a", "-b"]
    BR = ["a", "-b"]
    TL = ["-a", "b"]
    P = ["-a", 0]
    [object.edges]
    left = ["TL", "BL"]
    [environment.edges]
    floor = { point = [0, 0], normal = [0, 1] }
    [[arm]]
    name = "finger"
    base = [-0.5, 0, 0]
    joints = [{ name = "q1", type = "prismatic", axis = [1, 0] }, { name = "q2", type = "prismatic", axis = [0, 1] }]
    points = { tip = [0, 0] }
    [[contact]]
    name = "left_corner"
    point = "object.BL"
    edge = "environment.floor"
    mode = "sliding"
    friction = "mu"
    [[contact]]
    name = "right_corner"
    point = "object.BR"
    edge = "environment.floor"
    mode = "sliding"
    friction = "mu"
    [[contact]]
    name = "finger"
    point = "finger.tip"
    edge = "object.left"
    mode = "fixed"
    at = "object.P"
    friction = "nu"
    [path]
    s = "x"
    range = [0, 0.6]
    sdd_bound = "Theta"
    [path.given]
    y = "b"
    theta = "0"
    [[case]]
    name = "slide"
    start = [0, 0]
    goal = [0.4, 0]
    """)


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    return str(tmp_path_factory.mktemp("cache"))


@pytest.fixture(scope="module")
def push(tmp_path_factory):
    f = tmp_path_factory.mktemp("scene") / "cli_push.toml"
    f.write_text(PUSH)
    return f


def _run(capsys, *argv):
    try:
        rc = cli.main([str(a) for a in argv])
    except SystemExit as e:  # argparse's own errors
        rc = e.code
    out, err = capsys.readouterr()
    return rc, out, err


@pytest.mark.parametrize("scene", SCENES, ids=[s.stem for s in SCENES])
def test_plan_every_scene_matches_the_api(scene, tmp_path, cache, capsys):
    out = tmp_path / "plan.json"
    rc, text, err = _run(capsys, "plan", scene, "-o", out, "--cache-dir", cache)
    assert rc == 0, text + err
    sc = contactgen.build(scene, cache_dir=cache)
    c = sc.case(0)
    ref = sc.plan(c.start, c.goal, params=c.params)
    plan = contactgen.Plan.load(out, sc)
    assert plan.duration == ref.duration and np.array_equal(plan.s, ref.s)
    assert f"OK: duration {ref.duration:.6g} s, {ref.n_knots} knots" in text
    assert f"case {sc.case_names[0]}:" in text and f"wrote {out}" in text


def test_plan_a_users_scene_is_the_hand_calculation(push, tmp_path, cache, capsys):
    """Push at Theta, brake by floor friction alone at g tan(mu): bang-bang over 0.4 m."""
    out = tmp_path / "push.json"
    rc, text, err = _run(capsys, "plan", push, "--case", "slide", "-o", out, "--cache-dir", cache, "--dt", "5e-4")
    assert rc == 0, text + err
    T, brake = 8.0, 9.81 * math.tan(0.25)
    x_sw = 0.4 * brake / (T + brake)
    v = math.sqrt(2 * T * x_sw)
    d = json.loads(out.read_text())
    assert abs(d["duration"] - (v / T + v / brake)) < 2e-3
    assert max(d["knots"]["s_dot"]) == pytest.approx(v, rel=2e-3)
    # --param changes the plan: a stronger Theta makes it faster, as the closed form says
    rc, text, _ = _run(capsys, "plan", push, "--param", "Theta=16", "--cache-dir", cache, "--dt", "5e-4")
    x_sw = 0.4 * brake / (16 + brake)
    v = math.sqrt(2 * 16 * x_sw)
    dur = float(re.search(r"OK: duration ([\d.]+) s", text).group(1))
    assert rc == 0 and abs(dur - (v / 16 + v / brake)) < 2e-3


def test_plan_from_a_start_and_goal_and_a_failed_plan(push, cache, capsys):
    rc, text, _ = _run(capsys, "plan", push, "--start", "0.1,0.5", "--goal", "0.5", "--cache-dir", cache)
    assert rc == 0 and "from (s, s_dot) = (0.1, 0.5) to (0.5, 0)" in text
    # a start moving too fast to stop before the goal (the brake is g tan(mu) = 2.5 m/s^2)
    rc, text, _ = _run(capsys, "plan", push, "--start", "0.3,3", "--goal", "0.35", "--cache-dir", cache)
    assert rc == 1 and text.splitlines()[-1].startswith("no plan: ")


@pytest.mark.parametrize(
    "argv, why",
    [
        (["--case", "fig9"], "--case: cli_push has no case 'fig9' (cases: slide)"),
        (["--param", "mu"], "--param: expected NAME=VALUE"),
        (["--param", "k=1"], "--param k: not a parameter of cli_push (parameters: a, b,"),
        (["--param", "mu=x"], "--param mu: 'x' is not a number"),
        (["--param", "m=-1"], "parameter m = -1"),
        (["--start", "1,2,3"], "--start: expected s or s,s_dot"),
        (["--goal", "nan"], "--goal: 'nan' is not finite"),
    ],
)
def test_plan_mistakes_are_one_line(push, cache, capsys, argv, why):
    rc, out, err = _run(capsys, "plan", push, "--cache-dir", cache, *argv)
    assert rc == 2 and len(err.strip().splitlines()) == 1 and why in err, err


def test_plan_never_overwrites_a_users_file(push, tmp_path, cache, capsys):
    mine = tmp_path / "notes.json"
    mine.write_text('{"my": "notes"}')
    rc, _, err = _run(capsys, "plan", push, "-o", mine, "--cache-dir", cache)
    assert rc == 2 and "exists and is not a contactgen plan" in err and mine.read_text() == '{"my": "notes"}'
    rc, _, _ = _run(capsys, "plan", push, "-o", mine, "--cache-dir", cache, "--force")
    assert rc == 0 and json.loads(mine.read_text())["format"] == "contactgen-plan"
    rc, _, _ = _run(capsys, "plan", push, "-o", mine, "--cache-dir", cache)  # a plan file is replaced
    assert rc == 0
    for bad in (["--dt", "0"], ["--dt", "inf"], ["--mode", "consistant"]):
        rc, _, err = _run(capsys, "plan", push, *bad)
        assert rc == 2 and err.strip().splitlines()[-1].startswith("contactgen plan: error: argument"), err


@pytest.mark.parametrize("scene", SCENES, ids=[s.stem for s in SCENES])
def test_check_every_scene(scene, cache, capsys):
    rc, text, err = _run(capsys, "check", scene, "--cache-dir", cache, "--points", "21")
    assert rc == 0, text + err
    sc = contactgen.build(scene, cache_dir=cache)
    for name in sc.case_names:
        assert re.search(rf"case {name}: start .* admissible, goal .* admissible", text)
    assert "reach: the path answers at 21/21 points" in text


def test_check_a_users_scene_against_the_lp(push, cache, capsys):
    """The max-velocity curve check reports where the LP on the object's Newton-Euler equations
    (tests/reference.py) says the admissible set closes: on this path (friction brakes the box at
    any speed, the finger pushes at any speed) there is no speed limit, and at rest both the brake
    and the push are admissible."""
    rc, text, _ = _run(capsys, "check", push, "--cache-dir", cache, "--points", "11")
    assert rc == 0 and "unbounded somewhere" in text and "admissible at rest at 11/11 points" in text
    import tomllib

    data = tomllib.loads(PUSH)
    model = R.Model(data, R.default_values(data))
    for s in (0.1, 0.3):
        pp = R.path_point(model, lambda x: [x, 0.05, 0.0, x + 0.4, 0.05], s, 0.0, 0.6)
        for sd in (0.0, 30.0):
            assert R.bounds(pp, sd, "consistent").feasible


def test_check_takes_params_and_names_a_bad_one(push, tmp_path, cache, capsys):
    rc, text, _ = _run(capsys, "check", push, "--cache-dir", cache, "--points", "11", "--param", "mu=0")
    # without floor friction nothing brakes the box: still admissible at rest (s'' = 0 needs no force)
    assert rc == 0
    rc, _, err = _run(capsys, "check", push, "--cache-dir", cache, "--param", "m=-1")
    assert rc == 2 and "parameter m = -1" in err and len(err.strip().splitlines()) == 1
