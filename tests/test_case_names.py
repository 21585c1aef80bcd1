"""Cases by name (issue 25 item 2): NAME_case_name in the C, Scene.case_names and Scene.case(name)."""

import re
import tomllib
from pathlib import Path

import pytest

import cload
import contactgen

ROOT = Path(__file__).resolve().parent.parent


@pytest.mark.parametrize(
    "name, toml",
    [("paper_pr", "paper_pr"), ("paper_pr_f32", "paper_pr"), ("paper_rr", "paper_rr"), ("squeeze", "squeeze")],
)
def test_case_names_are_the_scene_files(name, toml):
    lib = cload.require(name)
    sc = lib.api
    names = [c["name"] for c in tomllib.loads((ROOT / "scenes" / f"{toml}.toml").read_text())["case"]]
    assert sc.case_names == names
    out = sc.ffi.new("const char **")
    for bad in (-1, len(names), 1 << 30):
        assert sc.fn("case_name")(bad, out) == lib.BAD_ARG
    assert sc.fn("case_name")(0, sc.ffi.NULL) == lib.BAD_ARG
    for i, n in enumerate(names):  # by name and by index: the same parameters, start and goal
        a, b = sc.case(n), sc.case(i)
        assert (a.start, a.goal) == (b.start, b.goal)
        assert sc.param_dict(a.params) == sc.param_dict(b.params)


def test_the_paper_cases_by_name_are_the_papers():
    sc = cload.require("paper_pr").api
    fig3, fig4 = sc.case("fig3"), sc.case("fig4")
    assert fig3.start == pytest.approx((0.7, 0.0)) and fig4.start == pytest.approx((1.0471975511965976, 0.0))
    assert fig3.params.h == pytest.approx(0.3) and fig4.params.h == pytest.approx(1.0)  # h = 0.3 l, h = l


@pytest.mark.parametrize(
    "bad, why",
    [
        ("fig5", "has no case 'fig5' (cases: fig3, fig4)"),
        (2, "has no case 2 (2 cases: index 0 to 1, or a name)"),
        (-1, "has no case -1"),
        (True, "has no case True"),
        (1.0, "has no case 1.0"),
    ],
)
def test_an_unknown_case_is_named(bad, why):
    sc = cload.require("paper_pr").api
    with pytest.raises(KeyError, match=re.escape(why)):
        sc.case(bad)


def test_a_scene_built_from_a_user_file_has_its_case_names(tmp_path):
    sc = contactgen.build(ROOT / "tests" / "user_scenes" / "wedge_ramp.toml", cache_dir=tmp_path)
    data = tomllib.loads((ROOT / "tests" / "user_scenes" / "wedge_ramp.toml").read_text())
    assert sc.case_names == [c["name"] for c in data["case"]]
