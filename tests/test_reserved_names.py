"""Names compile everywhere (issue 21, item 3): the reserved set of codegen/scene/names.py is measured.

* The checked-in codegen/scene/reserved_names.txt holds every macro name measured on this machine
  (codegen/scene/reserved.py: gcc and clang in their default mode, c99, gnu99 and c11, each with no
  feature macro, _GNU_SOURCE, _XOPEN_SOURCE=700, _DEFAULT_SOURCE; arm-none-eabi-gcc with
  picolibc, newlib and newlib-nano; riscv64-unknown-elf-gcc with picolibc; other targets'
  predefined macros; contactgen's own headers and codegen/vec.c). A compiler that is not
  installed is skipped, with a warning naming it.
* A probe compiles every candidate name the validator accepts (the measured set, every
  identifier of one or two characters, common words, the names of scenes/*.toml, random
  identifiers) as a struct field (one by one, and in the comma list of a macro of the real
  type as scene.h.j2 writes NAME_PARAM_FIELDS), a function parameter and a local variable,
  after every header, in every configuration under -Wall -Wextra -pedantic -Werror, and
  through cffi's parser (the Python API's build).
* Every candidate refused as a macro (or reserved identifier) is refused by the scene
  loader with a SceneError naming its key, in one line; by `contactgen generate` too.
* A scene whose parameters are names that used to trip the C (R, the macro parameter of
  NAME_PARAM_FIELDS; typedef names) is generated and its C compiled in every configuration.
"""

import random
import re
import string
import subprocess
import tomllib
import warnings
from pathlib import Path

import cffi
import pytest

from codegen.cli import cli
from codegen.scene import names, reserved, scene
from codegen.errors import SceneError

ROOT = Path(__file__).resolve().parent.parent
UPDATE = ".venv/bin/python -m contactgen.scene.reserved --write"
CFLAGS = ["-Wall", "-Wextra", "-pedantic", "-Werror"]
WORDS = """mass mu alpha beta gamma delta eps epsilon friction length width height radius gravity time
    index count size min max abs pow exp2 log10 sinh cosh tanh floor ceil round trunc fmod hypot cbrt
    major minor errno assert linux unix i386 mips sun sparc vax NULL EOF BUFSIZ stdin stdout stderr
    complex imaginary HUGE PI DOMAIN SING OVERFLOW UNDERFLOW TLOSS PLOSS EDOM ERANGE CHAR_BIT INTERVAL
    FILE size_t ptrdiff_t int8_t uint32_t float_t double_t time_t clock_t div_t fpos_t va_list printf
    malloc free exit main signgam quad physadr BIG_ENDIAN LITTLE_ENDIAN interval params prepared knot
    result status lo hi n k p q w l d h m g T L N R V M F K Kp Kd dt tau phi psi omega rho nu lambda
    in out not and or xor new delete class this unix_time linux_x M_PI M_E M_PIl M_total FLT_EPSILON
    CC_R CC_OK CG_P CG_REAL cg_real CCP_MIN_CAP a__b x__ q1 q2 q3 mass_2 Theta theta_max"""


def scene_names():
    out = set()
    for f in sorted((ROOT / "scenes").glob("*.toml")):
        data = tomllib.loads(f.read_text())
        out |= set(data.get("parameters", {}))
        out |= {j["name"] for a in data.get("arm", []) for j in a.get("joints", [])}
    return out


def candidates():
    short = set(string.ascii_letters) | {
        a + b for a in string.ascii_letters for b in string.ascii_letters + string.digits + "_"
    }
    rng = random.Random(21)
    rand = {
        rng.choice(string.ascii_letters)
        + "".join(rng.choice(string.ascii_letters + string.digits + "_") for _ in range(rng.randint(0, 12)))
        for _ in range(400)
    }
    return sorted(set(reserved.names()) | short | set(WORDS.split()) | scene_names() | rand)


def verdict(name):
    """None if the loader accepts `name` as a parameter of paper_pr, else why not."""
    if scene.NAME_RE.fullmatch(name) is None or len(name) > scene.MAX_NAME:
        return "not a name"
    return names.reserved_why(name, "paper_pr")


CANDIDATES = candidates()
ACCEPTED = [n for n in CANDIDATES if verdict(n) is None]
AS_MACROS = [n for n in CANDIDATES if verdict(n) is not None and names.macro_why(n) is not None]


def test_the_candidates_cover_what_they_should():
    """A test that cannot fail is a defect: the lists hold both kinds and the names of the issue."""
    assert len(ACCEPTED) > 3000 and len(AS_MACROS) > 1000
    for n in ("linux", "unix", "i386", "M_PIl", "CG_FN", "CC_OK", "errno", "NAN", "a__b", "cc_cone_select"):
        assert n in AS_MACROS, n
    for n in ("R", "L", "mu", "alpha", "q1", "Theta", "INTERVAL", "mass", "printf"):
        assert n in ACCEPTED, n
    assert "FILE" in AS_MACROS and "size_t" not in ACCEPTED
    assert scene_names() <= set(ACCEPTED), "a checked-in scene uses a refused name"


# -- the measured set -------------------------------------------------------------------


def test_the_checked_in_set_holds_every_name_measured_here():
    where, per, skipped = reserved.measure()
    for label, why in skipped:
        warnings.warn(f"reserved names: {label} skipped: {why}", stacklevel=2)
    if not per:
        pytest.skip("no C compiler installed: nothing to measure")
    assert {"linux", "unix", "NAN", "CG_FN", "CC_OK"} <= set(where)  # the measurement itself works
    missing = sorted(set(where) - reserved.names())
    assert not missing, (
        f"{len(missing)} measured macro names are not in codegen/scene/reserved_names.txt "
        f"(e.g. {', '.join(missing[:12])}): run `{UPDATE}` and commit the file"
    )


def test_the_data_file_ships_with_the_package():
    text = (ROOT / "pyproject.toml").read_text()
    assert re.search(r'^"contactgen\.scene" = \[[^\]]*"\*\.txt"', text, re.M), "reserved_names.txt is not package data"
    assert (ROOT / "codegen" / "scene" / reserved.DATA).is_file() and len(reserved.names()) > 1000


# -- the probe --------------------------------------------------------------------------


def probe_source(cands):
    """A translation unit declaring every name in cands three ways after every header; returns
    (text, {line: name})."""
    lines = reserved.header_text().splitlines()
    lines.append("#define PROBE_PARAM_FIELDS(PROBE_REAL) PROBE_REAL probe_first, \\")
    at = {len(lines) + 1 + i: n for i, n in enumerate(cands)}
    lines += [f"    {n}, \\" for n in cands] + ["    probe_last;"]
    lines.append("typedef struct { PROBE_PARAM_FIELDS(double) } probe_params;")
    for i, n in enumerate(cands):
        at[len(lines) + 1] = n
        lines.append(
            f"struct probe_s{i} {{ double {n}; }}; double probe_p{i}(double {n}); "
            f"double probe_p{i}(double {n}) {{ return {n}; }} "
            f"double probe_l{i}(void); double probe_l{i}(void) {{ double {n} = 1.0; return {n}; }}"
        )
    return "\n".join(lines) + "\n", at


CONFIGS, SKIPPED = reserved.configurations()


@pytest.mark.parametrize(
    "label,argv",
    CONFIGS + [(f"{s[0]} (skipped)", None) for s in SKIPPED],
    ids=[c[0] for c in CONFIGS] + [f"{s[0]} (skipped)" for s in SKIPPED],
)
def test_every_accepted_name_compiles(label, argv, tmp_path):
    if argv is None:
        pytest.skip(dict(SKIPPED)[label.replace(" (skipped)", "")])
    src = tmp_path / "probe.c"
    text, at = probe_source(ACCEPTED)
    src.write_text(text)
    api = ["-DCG_P=paper_pr", "-DCG_PU=PAPER_PR", "-DCG_REAL=double"]  # the API's -D's (codegen/api/api.py)
    cmd = argv + CFLAGS + api + [f"-I{d}" for d in reserved.include_dirs()]
    cmd += ["-c", "-o", str(tmp_path / "p.o"), str(src)]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        bad = sorted(
            {
                at.get(int(m.group(1)), f"line {m.group(1)}")
                for m in re.finditer(rf"{re.escape(str(src))}:(\d+):", r.stderr)
            }
        )
        pytest.fail(f"{label}: accepted names that do not compile: {', '.join(bad[:40])}\n{r.stderr[:3000]}")


def test_every_accepted_name_passes_cffi():
    """The Python API's build: cffi parses the preprocessed header's params struct (a comma list),
    then declarations that use every type it knows (a field named like one broke them: size_t)."""
    from cffi import commontypes

    uses = [f"{t} probe_use{i}({t} a);" for i, t in enumerate(sorted(commontypes.COMMON_TYPES))]
    ffi = cffi.FFI()
    ffi.cdef(
        "typedef double cc_real; typedef struct { double probe_first, "
        + ", ".join(ACCEPTED)
        + ", probe_last; } probe_params;\n"
        + "\n".join(uses)
    )
    fields = [f for f, _ in ffi.typeof("probe_params").fields]
    assert fields == ["probe_first"] + ACCEPTED + ["probe_last"]
    p = ffi.new("probe_params *")
    for i, n in enumerate(ACCEPTED):
        setattr(p, n, float(i))
    assert [getattr(p, n) for n in ACCEPTED] == [float(i) for i in range(len(ACCEPTED))]


# -- the refusals -----------------------------------------------------------------------


def paper_pr_with(pname):
    data = tomllib.loads((ROOT / "scenes" / "paper_pr.toml").read_text())
    data["parameters"] = {pname: 1.0, **data["parameters"]}
    return data


def test_every_name_refused_as_a_macro_is_refused_with_its_key_in_one_line():
    assert AS_MACROS
    for n in AS_MACROS:
        with pytest.raises(SceneError) as ei:
            scene.parse(paper_pr_with(n), "probe.toml")
        e = ei.value
        assert e.key == f"parameters.{n}", (n, e.key, e.message)
        assert "\n" not in str(e) and re.search(r"macro|reserve|keyword", e.message), (n, e.message)


def test_a_joint_and_a_scene_named_like_a_macro_are_refused():
    for n in ("linux", "M_PIl", "CG_FN", "cc_cone_select", "a__b"):
        data = tomllib.loads((ROOT / "scenes" / "paper_pr.toml").read_text())
        data["arm"][0]["joints"][0]["name"] = n
        with pytest.raises(SceneError) as ei:
            scene.parse(data, "probe.toml")
        assert ei.value.key == "arm[0].joints[0].name", (n, ei.value.key)
        assert "macro" in ei.value.message or "reserve" in ei.value.message, (n, ei.value.message)
    for n in ("linux", "unix", "i386", "errno", "assert", "cc", "cg", "m", "fp", "int8", "flt"):
        data = tomllib.loads((ROOT / "scenes" / "paper_pr.toml").read_text())
        data["scene"]["name"] = n
        with pytest.raises(SceneError) as ei:
            scene.parse(data, "probe.toml")
        assert ei.value.key == "scene.name", (n, ei.value.key, ei.value.message)


def test_contactgen_generate_refuses_them_in_one_line(tmp_path, capsys):
    """Through the command line's main: a sample of every kind of refusal."""
    sample = [
        "linux",
        "unix",
        "i386",
        "M_PIl",
        "CG_FN",
        "CG_REAL",
        "CC_OK",
        "errno",
        "NAN",
        "a__b",
        "EOF",
        "va_arg",
        "PRId64",
        "INT8_MAX",
        "FLT_EPSILON",
        "complex",
    ]
    sample += random.Random(3).sample(AS_MACROS, 10)
    text = (ROOT / "scenes" / "paper_pr.toml").read_text()
    for n in sample:
        f = tmp_path / f"{n}.toml"
        f.write_text(text.replace("[parameters]\n", f"[parameters]\n{n} = 1.0\n", 1))
        rc = cli.main(["generate", str(f), "-o", str(tmp_path / "out")])
        err = [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()]
        assert rc == 2 and len(err) == 1, (n, rc, err)
        assert err[0].startswith(f"error: {f}: parameters.{n}: "), err[0]
        assert not (tmp_path / "out").exists()


# -- a real scene -----------------------------------------------------------------------

TRICKY = {"a": "R", "b": "B", "e": "N", "xl": "INTERVAL", "xr": "printf", "lift": "L"}


@pytest.fixture(scope="module")
def tricky_scene(tmp_path_factory):
    """squeeze.toml with parameters renamed to names that used to break the C or look like they
    might (R: the old macro parameter of NAME_PARAM_FIELDS; a function's name), in double and
    float (--both: the fields through NAME_PARAM_FIELDS)."""
    tmp = tmp_path_factory.mktemp("tricky")
    text = (ROOT / "scenes" / "squeeze.toml").read_text()
    head, sep, tail = text.partition("[object.points]")  # rename in the parameters and expressions only
    for old, new in TRICKY.items():
        head = re.sub(rf'(?<![\w.]){old}(?= =|\b(?!"\s*:))', new, head)
        tail = re.sub(rf'(?<=[\["\s*/+(-]){old}(?=[\s"*/+)-])', new, tail)
    (tmp / "squeeze.toml").write_text(head + sep + tail)
    rc = cli.main(["generate", "--both", "-q", str(tmp / "squeeze.toml"), "-o", str(tmp / "gen")])
    assert rc == 0
    return tmp / "gen"


def test_a_scene_with_tricky_names_compiles_in_every_configuration(tricky_scene, tmp_path):
    h = (tricky_scene / "squeeze" / "squeeze.h").read_text()
    for new in TRICKY.values():
        assert re.search(rf"\b{new}\b", h.split("PARAM_FIELDS", 1)[1]), new  # the fields carry the names
    rt = ROOT / "runtime"
    bad = []
    for label, argv in CONFIGS:
        for d in ("squeeze", "squeeze_f32"):
            cmd = (
                argv
                + CFLAGS
                + [
                    f"-I{rt}",
                    f"-I{tricky_scene / d}",
                    "-c",
                    "-o",
                    str(tmp_path / "o.o"),
                    str(tricky_scene / d / f"{d}.c"),
                ]
            )
            r = subprocess.run(cmd, capture_output=True, text=True)
            if r.returncode != 0:
                bad.append(f"{label} {d}.c: {r.stderr[:400]}")
    assert not bad, "\n".join(bad)


def test_a_scene_with_tricky_names_builds_for_the_python_api(tricky_scene, tmp_path):
    """The API's build (cffi's cdef of the header, codegen/vec.c with its CG_* -D's) takes the names."""
    from codegen.api import api

    sc = api.Scene(tricky_scene / "squeeze", cache=tmp_path / "cache")
    assert set(TRICKY.values()) <= set(sc.param_names)
    d = sc.param_dict()
    assert (d["R"], d["B"], d["printf"]) == (0.1, 0.15, 1.0)  # squeeze.toml's a, b, xr
    sc.check_params()
