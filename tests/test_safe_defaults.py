"""Safe by default (issue 21, items 5 and 6): the physically consistent mode is the default of
the Python API and the command line, a paper-mode plan that moves backward over a sliding
contact is flagged and warned about, enumerated arguments and options are refused by name, and
build() validates the whole scene before it uses any field.

The backward-sliding scene (tests/user_scenes/wedge_ramp.toml) is a block lowered down a ramp
by a fingertip below it, its friction angle above the ramp's angle: the block stays put unless
something pulls it, and a fingertip can only push. Paper mode keeps the friction edges of
forward motion (friction down the ramp) and plans a descent; the independent LP of
tests/reference.py (the object's Newton-Euler equations with the friction that opposes the real
motion) says that no s'' < 0 is admissible anywhere with s_dot <= 0, so no plan exists.
"""

import subprocess
import sys
import tomllib
import warnings
from pathlib import Path

import numpy as np
import pytest

import contactgen
import reference as R
from contactgen.api import api
from contactgen import simulate

ROOT = Path(__file__).resolve().parent.parent
WEDGE = ROOT / "tests" / "user_scenes" / "wedge_ramp.toml"
CAP = 3.0  # N: the force cap at every contact (margin_fmax)


@pytest.fixture(scope="module")
def wedge(tmp_path_factory):
    return contactgen.build(WEDGE, cache_dir=tmp_path_factory.mktemp("cache"))


@pytest.fixture(scope="module")
def paper_pr():
    import cload

    return cload.require("paper_pr").api


def test_the_consistent_mode_is_the_default_of_the_api(paper_pr):
    s = np.linspace(0.8, 1.4, 13)
    for sd in (-1.0, 0.0, 1.0):
        d, c = paper_pr.bounds(s, sd), paper_pr.bounds(s, sd, mode="consistent")
        assert np.array_equal(d.n, c.n) and np.array_equal(d.lo, c.lo, equal_nan=True)
    # at rest the two modes differ at fig4's start (README: [-20, -10.83] against [-2.35, 0])
    assert not np.array_equal(paper_pr.bounds(1.0472, 0.0).lo, paper_pr.bounds(1.0472, 0.0, mode="paper").lo)
    c = paper_pr.case(1)
    pl = paper_pr.plan(c.start, c.goal, params=c.params)
    assert (
        pl.mode == "consistent"
        and pl.duration == paper_pr.plan(c.start, c.goal, params=c.params, mode="consistent").duration
    )


def test_the_consistent_mode_is_the_default_of_simulate():
    import inspect

    assert inspect.signature(simulate.plan_case).parameters["mode"].default == "consistent"
    out = subprocess.run([sys.executable, "-m", "contactgen", "simulate", "--help"], capture_output=True, text=True)
    assert out.returncode == 0 and "default consistent" in " ".join(out.stdout.split()), out.stdout


@pytest.mark.parametrize("mode", ["consistant", "Paper", "", None, 2, True, 0.5])
def test_an_unknown_mode_is_a_value_error_listing_the_choices(paper_pr, mode):
    with pytest.raises(ValueError, match=r"'consistent', 'paper'"):
        paper_pr.bounds(1.0, 0.0, mode=mode)
    with pytest.raises(ValueError, match=r"'consistent', 'paper'"):
        paper_pr.plan(0.7, 1.5, mode=mode)


def test_modes_by_c_value_still_work(paper_pr):
    assert np.array_equal(
        paper_pr.bounds(1.0, 0.0, mode=paper_pr.modes["paper"]).lo,
        paper_pr.bounds(1.0, 0.0, mode="paper").lo,
        equal_nan=True,
    )


@pytest.mark.parametrize("direction", [2, -2, 0.5, "forward", True])
def test_an_unknown_cone_direction_is_a_value_error(paper_pr, direction):
    with pytest.raises(ValueError, match="one of"):
        paper_pr.cone(1.0, direction=direction)


def _lp_model(cap):
    data = tomllib.loads(WEDGE.read_text())
    values = R.default_values(data)
    values["margin_fmax"] = cap
    return R.Model(data, values)


def test_a_paper_mode_plan_moving_backward_over_sliding_contacts_is_flagged(wedge):
    c = wedge.case(0)
    p = wedge.params(margin_fmax=CAP)
    with pytest.warns(api.PaperModeWarning, match=r"moves backward .* sliding contact"):
        pl = wedge.plan(c.start, c.goal, mode="paper", params=p)
    assert pl.ok and pl.backward_sliding is not None
    lo, hi = pl.backward_sliding
    assert lo < 0.01 and hi > 0.49, pl.backward_sliding  # the whole descent
    # the consistent mode (the default) finds no plan
    assert not wedge.plan(c.start, c.goal, params=p, check=False).ok
    # the LP with the friction of the real motion: the paper plan's descent (s_dot < 0, s'' < 0) is
    # infeasible; its braking (s'' > 0) is not
    model = _lp_model(CAP)
    a, b = wedge.range()
    qfun = lambda x: wedge.path(x).q  # noqa: E731
    checked = 0
    for i in np.linspace(5, pl.n_knots - 5, 40).astype(int):
        s, sd, sdd = float(pl.s[i]), float(pl.s_dot[i]), float(pl.s_ddot[i])
        if sd >= -1e-3 or sdd >= 0:
            continue
        ref = R.bounds(R.path_point(model, qfun, s, a, b), sd, "consistent")
        assert not any(lo_ - 1e-6 <= sdd <= hi_ + 1e-6 for lo_, hi_ in ref.intervals), (s, sd, sdd, ref.intervals)
        checked += 1
    assert checked >= 8


@pytest.mark.parametrize("cap", [0.0, CAP])
def test_the_lp_says_no_descent_exists(wedge, cap):
    """Sampled proof that no plan exists: at every (s, s_dot <= 0) of a grid the least admissible
    s'' of the LP is >= 0, so s_dot cannot leave 0 downward from rest; the C agrees."""
    model = _lp_model(cap)
    a, b = wedge.range()
    qfun = lambda x: wedge.path(x).q  # noqa: E731
    p = wedge.params(margin_fmax=cap)
    for s in np.linspace(a + 0.01, b - 0.01, 7):
        pp = R.path_point(model, qfun, float(s), a, b)
        for sd in (0.0, -0.2, -1.0):
            ref = R.bounds(pp, sd, "consistent")
            assert ref.intervals and min(lo for lo, _ in ref.intervals) >= -1e-7, (s, sd, ref.intervals)
            got = wedge.bounds(s, sd, params=p)
            assert got.n > 0 and got.lower >= -1e-7, (s, sd, got)


def test_a_paper_mode_plan_that_never_moves_backward_is_not_flagged(paper_pr):
    c = paper_pr.case(0)  # fig3: pushed forward from rest
    with warnings.catch_warnings():
        warnings.simplefilter("error", api.PaperModeWarning)
        pl = paper_pr.plan(c.start, c.goal, mode="paper", params=c.params)
    assert pl.ok and pl.backward_sliding is None
    c = paper_pr.case(1)  # fig4: moves backward first, over the sliding contacts A and B
    with pytest.warns(api.PaperModeWarning):
        pl = paper_pr.plan(c.start, c.goal, mode="paper", params=c.params)
    assert pl.backward_sliding is not None and pl.backward_sliding[0] < 0.75


# ---------------------------------------------------------------- build() names the cause


def test_build_of_a_missing_file_or_a_directory_is_a_scene_error(tmp_path):
    with pytest.raises(contactgen.SceneError, match="cannot read the file"):
        contactgen.build(tmp_path / "nope.toml", cache_dir=tmp_path / "c")
    with pytest.raises(contactgen.SceneError, match="is a directory"):
        contactgen.build(tmp_path, cache_dir=tmp_path / "c")


def test_build_validates_the_name_before_using_it(tmp_path):
    """An absolute [scene] name that points at existing C: refused as a name, no C loaded."""
    src = ROOT / "generated" / "paper_pr"
    text = (ROOT / "scenes" / "paper_pr.toml").read_text().replace('name = "paper_pr"', f'name = "{src}"', 1)
    assert str(src) in text
    f = tmp_path / "abs.toml"
    f.write_text(text)
    with pytest.raises(contactgen.SceneError, match=r"scene\.name"):
        contactgen.build(f, cache_dir=tmp_path / "c")
    assert not (tmp_path / "c" / "lib").exists() or not any((tmp_path / "c" / "lib").iterdir())


def test_build_reports_a_scene_mistake_with_its_key(tmp_path):
    text = (ROOT / "scenes" / "paper_pr.toml").read_text()
    f = tmp_path / "bad.toml"
    f.write_text(text.replace("[path]", "[path]\nbogus = 1", 1))
    with pytest.raises(contactgen.SceneError, match=r"bad\.toml: path"):
        contactgen.build(f, cache_dir=tmp_path / "c")


# ---------------------------------------------------------------- simulate's options by name


@pytest.mark.parametrize(
    "option,value,words",
    [
        ("--delta", "nan", "finite"),
        ("--f-min", "-1", ">= 0"),
        ("--dt", "0", "> 0"),
        ("--dt", "1e9", "<= 0.1"),
        ("--period", "-1e-3", "> 0"),
        ("--f-max", "inf", "finite"),
        ("--timestep", "0", "> 0"),
        ("--record-every", "0", ">= 1"),
        ("--record-every", "1.5", "integer"),
        ("--time-constant", "0", "> 0"),
        ("--rate-min", "2", "<= 1"),
        ("--sdd-margin", "x", "not a number"),
    ],
)
def test_simulate_refuses_a_bad_option_by_name(option, value, words):
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "contactgen",
            "simulate",
            str(ROOT / "scenes" / "paper_pr.toml"),
            "--case",
            "fig3",
            f"{option}={value}",
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    last = r.stderr.strip().splitlines()[-1]
    assert r.returncode == 2 and f"argument {option}" in last and words in last, r.stderr


@pytest.mark.parametrize(
    "flag,value,words",
    [
        ("--delta-contact", "C=nan", "finite"),
        ("--f-min-contact", "A=-2", "non-negative"),
        ("--param", "h=abc", "not a number"),
    ],
)
def test_simulate_refuses_a_bad_pair_by_name(flag, value, words):
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "contactgen",
            "simulate",
            str(ROOT / "scenes" / "paper_pr.toml"),
            "--case",
            "fig3",
            f"{flag}={value}",
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    last = r.stderr.strip().splitlines()[-1]
    assert r.returncode == 2 and flag in last and words in last, r.stderr


@pytest.mark.parametrize(
    "field,value",
    [
        ("policy", "maximum"),
        ("policy", 7),
        ("allow_retreat", "sometimes"),
        ("allow_retreat", 3),
        ("allow_retreat", True),
    ],
)
def test_an_unknown_config_choice_is_a_value_error_listing_the_choices(paper_pr, field, value):
    with pytest.raises(ValueError, match=rf"{field} .*: one of "):
        paper_pr.config(0.0, 1.0, 1e-3, **{field: value})


def test_config_choices_by_name_equal_their_c_values(paper_pr):
    c = paper_pr.case(1)
    by_name = paper_pr.plan(c.start, c.goal, params=c.params, allow_retreat="never", check=False)
    by_value = paper_pr.plan(c.start, c.goal, params=c.params, allow_retreat=0, check=False)
    assert by_name.status == by_value.status and by_name.direct_status == by_value.direct_status
    assert paper_pr.config(0.0, 1.0, 1e-3, policy="min").policy == 1
