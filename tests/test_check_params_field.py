"""BAD_PARAM names the parameter (issue 21, item 6): NAME_check_params_field reports which field
of NAME_params is at fault, NAME_PARAM_NAMES / NAME_param_name name it, and the Python API's
StatusError says "parameter NAME = VALUE ...".

The oracle is independent of the C: the field order is read from the header's text (the struct's
declaration), the fields a scene's mass, friction and bound are come from its scene file, and each
case breaks ONE known field of a valid set (so the field to blame is the one broken).
"""

import math
import re
import subprocess
import tomllib

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import cload
from contactgen.api import api

SCENES = [s for s in ("paper_pr", "paper_rr", "squeeze", "paper_pr_f32") if cload.available(s)]
ROOT = cload.ROOT


def toml_of(scene):
    return tomllib.loads((ROOT / "scenes" / f"{scene.removesuffix('_f32')}.toml").read_text())


def header_fields(scene):
    """NAME_params's fields in order, from the double header's text (the struct or NAME_PARAM_FIELDS)."""
    base = scene.removesuffix("_f32")
    h = (cload.GENERATED / base / f"{base}.h").read_text()
    m = re.search(rf"#define {base.upper()}_PARAM_FIELDS\(\w+\)[^\n]*\\\n(.*?);", h, re.S) or re.search(
        r"typedef struct \{\n(.*?);\n\} " + base + "_params;", h, re.S
    )
    body = re.sub(r"\\\n", " ", m.group(1)).split(None, 1)[1]  # drop the type
    return [f.strip() for f in body.split(",")]


def names_macro(scene):
    base = scene.removesuffix("_f32")
    h = (cload.GENERATED / base / f"{base}.h").read_text()
    m = re.search(rf"#define {base.upper()}_PARAM_NAMES \{{(.*?)\}}", h, re.S)
    return re.findall(r'"(\w+)"', m.group(1))


def blame(lib, p):
    f = lib.ffi.new("int *")
    f[0] = 12345
    status = lib.fn("check_params_field")(p, f)
    return status, (lib.param_names[f[0]] if 0 <= f[0] < len(lib.param_names) else f[0])


@pytest.mark.parametrize("scene", SCENES)
def test_the_names_are_the_struct_fields_in_order(scene):
    lib = cload.load(scene)
    fields = header_fields(scene)
    assert fields[0] == list(toml_of(scene)["parameters"])[0] and fields[-1] == "margin_fmax"
    assert names_macro(scene) == fields == lib.param_names  # the header's macro, its text, cffi's layout
    assert lib.macros[f"{scene.upper()}_NFIELDS"] == len(fields)
    name = lib.ffi.new("const char **")
    for i, f in enumerate(fields):
        assert lib.fn("param_name")(i, name) == lib.OK and lib.ffi.string(name[0]).decode() == f
    for i in (-1, len(fields), 1 << 30):
        assert lib.fn("param_name")(i, name) == lib.BAD_ARG
    assert lib.fn("param_name")(0, lib.ffi.NULL) == lib.BAD_ARG


@pytest.mark.parametrize("scene", SCENES)
def test_a_valid_set_blames_nothing_and_null_is_bad_arg(scene):
    lib = cload.load(scene)
    assert blame(lib, lib.default_params()) == (lib.OK, -1)
    assert lib.fn("check_params_field")(lib.ffi.NULL, lib.ffi.new("int *")) == lib.BAD_ARG
    assert lib.fn("check_params_field")(lib.default_params(), lib.ffi.NULL) == lib.BAD_ARG


def breakages(scene):
    """(field, bad value, expected status) from the scene file: every field NaN (NONFINITE); the
    mass, the bound, the box's lengths not positive; the friction angles outside [0, pi/2); the
    margins negative or larger than the angle; the force cap below the least force."""
    t, names = toml_of(scene), cload.load(scene).param_names
    out = [(f, math.nan, 3) for f in names] + [(f, math.inf, 3) for f in names if f != "margin_fmax"]
    pos = [t["object"]["mass"], t["path"]["sdd_bound"]] + list(t["object"].get("box", {}).values())
    out += [(f, v, 5) for f in pos if f in names for v in (0.0, -1.0)]
    frictions = sorted({c["friction"] for c in t["contact"] if c["friction"] in names})
    assert frictions, scene
    out += [(f, v, 5) for f in frictions for v in (math.pi / 2, 2.0, -0.1)]
    contacts = [c["name"] for c in t["contact"]]
    out += [("margin_delta", -0.1, 5), ("margin_delta", 1.6, 5), ("margin_fmax", -1.0, 5)]
    out += [(f"margin_delta_{c}", v, 5) for c in contacts for v in (-0.1, 1.6)]
    out += [(f"margin_fmin_{c}", -1.0, 5) for c in contacts]
    return out


@pytest.mark.parametrize("scene", SCENES)
def test_each_broken_field_is_the_one_named(scene):
    lib = cload.load(scene)
    bad = []
    for field, value, status in breakages(scene):
        p = lib.params(**{field: value})
        got = blame(lib, p)
        if got != (status, field) or lib.check_params(p) != status:
            bad.append(f"{field} = {value}: {got}, check_params {lib.check_params(p)}; expected ({status}, {field})")
    assert not bad, "\n".join(bad)


@pytest.mark.parametrize("scene", SCENES)
def test_a_cap_below_the_least_force_names_the_cap(scene):
    lib = cload.load(scene)
    c = toml_of(scene)["contact"][0]["name"]
    p = lib.params(**{f"margin_fmin_{c}": 2.0, "margin_fmax": 1.0})
    assert blame(lib, p) == (lib.BAD_PARAM, "margin_fmax")


@pytest.mark.parametrize("scene", SCENES)
def test_finite_fields_whose_sum_overflows_name_the_largest(scene):
    """cc_cone_finite sums the fields: two huge finite ones are NONFINITE; the largest is named
    (found by the fuzzer: the field was -1 there)."""
    lib = cload.load(scene)
    big = 3e38 if scene.endswith("_f32") else 1.7e308
    a, b = [f for f in lib.param_names if not f.startswith("margin_")][-2:]
    assert blame(lib, lib.params(**{a: big / 2, b: big})) == (lib.NONFINITE, b)
    assert blame(lib, lib.params(**{a: -big, b: -big / 2})) == (lib.NONFINITE, a)


@settings(max_examples=150, deadline=None)
@given(data=st.data())
def test_one_broken_field_of_a_random_valid_set_is_named(data):
    """Random valid sets (each field scaled around its default), one field broken: it is named."""
    scene = data.draw(st.sampled_from(SCENES))
    lib = cload.load(scene)
    d = lib.param_dict(lib.default_params())
    base = {k: (v * data.draw(st.floats(0.9, 1.1)) if not k.startswith("margin_") else 0.0) for k, v in d.items()}
    p = lib.params(**base)
    if lib.check_params(p) != lib.OK:
        return  # scaled out of the path's range: not a valid set to break
    field, value, status = data.draw(st.sampled_from(breakages(scene)))
    setattr(p, field, value)
    assert blame(lib, p) == (status, field)


def test_a_c_program_prints_the_field(tmp_path):
    """The C user's view: NAME_PARAM_NAMES as an initializer, the index from check_params_field."""
    src = tmp_path / "name.c"
    src.write_text("""#include <stdio.h>
#include "paper_pr.h"
int main(void)
{
    static const char *const names[PAPER_PR_NFIELDS] = PAPER_PR_PARAM_NAMES;
    paper_pr_params p;
    const char *n = 0;
    int field = -2, st;
    if (paper_pr_default_params(&p) != PAPER_PR_OK) return 1;
    p.alpha = 2.0;
    st = paper_pr_check_params_field(&p, &field);
    if (st != PAPER_PR_BAD_PARAM || field < 0 || paper_pr_param_name(field, &n) != PAPER_PR_OK) return 2;
    printf("%d %s %s\\n", st, names[field], n);
    return 0;
}
""")
    rt = ROOT / "runtime"
    exe = tmp_path / "name"
    cmd = [
        "cc",
        "-std=c99",
        "-Wall",
        "-Wextra",
        "-pedantic",
        "-Werror",
        f"-I{rt}",
        f"-I{cload.GENERATED / 'paper_pr'}",
        str(src),
        str(cload.GENERATED / "paper_pr" / "paper_pr.c"),
    ]
    cmd += [str(f) for f in sorted(rt.glob("cc_*.c"))] + ["-lm", "-o", str(exe)]
    subprocess.run(cmd, check=True, capture_output=True)
    assert subprocess.run([exe], capture_output=True, text=True, check=True).stdout == "5 alpha alpha\n"


# -- the Python API -----------------------------------------------------------------------


@pytest.mark.parametrize(
    "kw,field,words",
    [
        ({"alpha": 2}, "alpha", "parameter alpha = 2 is outside [0, pi/2)"),
        ({"m": -1}, "m", "parameter m = -1 is negative"),
        ({"Theta": 0}, "Theta", "parameter Theta = 0 is not positive"),
        ({"l": float("nan")}, "l", "parameter l = nan is not finite"),
        ({"margin_delta": -0.1}, "margin_delta", "parameter margin_delta = -0.1 is not a valid margin"),
    ],
)
def test_the_python_api_names_the_parameter(kw, field, words):
    sc = cload.load("paper_pr").api
    calls = {
        "check_params": lambda: sc.check_params(kw),
        "range": lambda: sc.range(kw),
        "bounds": lambda: sc.bounds(0.8, 0.0, params=kw),
        "path": lambda: sc.path([0.8, 0.9], params=kw),
        "plan": lambda: sc.plan(0.7, 1.5, params=kw),
    }
    for name, call in calls.items():
        with pytest.raises(api.StatusError) as ei:
            call()
        assert words in str(ei.value) and ei.value.field == field, (name, str(ei.value))
        assert ei.value.status_name in ("BAD_PARAM", "NONFINITE")
    assert sc.bounds(0.8, 0.0, params=kw, check=False).status[()] in (3, 5)  # check=False: statuses only
