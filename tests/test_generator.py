"""The generator as a tool: golden files, determinism, clean compiles, errors for users' mistakes."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import sympy as sp

from codegen.cli import cli
from codegen.errors import SceneError

ROOT = Path(__file__).resolve().parent.parent
SCENES = sorted((ROOT / "scenes").glob("*.toml"))
PY = sys.executable
WARN = ["-std=c99", "-O2", "-Wall", "-Wextra", "-pedantic", "-Werror"]


# As `make generate` writes them: paper_pr in both precisions from one
# derivation (`--both`), the other scenes in double; and paper_pr's float C
# once more from a derivation of its own (`--single`), which must give the
# same files, so rendering the double first does not change the derivation.
PAPER = ROOT / "scenes" / "paper_pr.toml"
BUILDS = [(s, [False, True] if s == PAPER else [False]) for s in SCENES] + [(PAPER, [True])]


@pytest.mark.parametrize(
    "scene_file,precisions",
    BUILDS,
    ids=[s.stem + ("_both" if len(p) == 2 else "_f32" if p[0] else "") for s, p in BUILDS],
)
def test_checked_in_generated_code_is_not_stale(scene_file, precisions):
    files, _, _ = cli.generate_scene(
        scene_file, ROOT / "generated", precisions=precisions, source=scene_file.relative_to(ROOT).as_posix()
    )
    stem = scene_file.stem
    # the C text and its report always; the float build (compiling that text) with float
    expect = {f"{stem}.c", f"{stem}.h", f"{stem}_report.md"} | (
        {f"{stem}_f32.c", f"{stem}_f32.h"} if True in precisions else set()
    )
    assert {p.name for p in files} == expect
    for path, text in files.items():
        assert path.exists(), f"{path} is missing: run `make generate`"
        assert path.read_text() == text, f"{path} is stale: run `make generate` and commit generated/"


@pytest.mark.slow
def test_generation_is_byte_identical_across_hash_seeds(tmp_path):
    outs = []
    for seed in ("0", "12345"):
        out = tmp_path / seed
        env = dict(os.environ, PYTHONHASHSEED=seed)
        subprocess.run(
            [PY, "-m", "codegen", "generate", "--quiet", "--out", str(out)] + [str(s) for s in SCENES],
            cwd=ROOT,
            env=env,
            check=True,
        )
        outs.append({p.relative_to(out): p.read_bytes() for p in sorted(out.rglob("*")) if p.is_file()})
    assert outs[0].keys() == outs[1].keys()
    for k in outs[0]:
        assert outs[0][k] == outs[1][k], f"{k} differs between PYTHONHASHSEED=0 and 12345"


COMPILERS = [
    ("gcc", []),
    ("clang", []),
    ("arm-none-eabi-gcc", ["-mcpu=cortex-m4", "-mthumb", "-mfloat-abi=hard", "-mfpu=fpv4-sp-d16"]),
]


@pytest.mark.parametrize("cc,flags", COMPILERS, ids=[c for c, _ in COMPILERS])
@pytest.mark.parametrize("scene_file", SCENES, ids=lambda p: p.stem)
def test_generated_c_compiles_without_warnings(cc, flags, scene_file, tmp_path):
    if shutil.which(cc) is None:
        pytest.skip(f"{cc} not installed (apt-get install {'gcc-arm-none-eabi' if 'arm' in cc else cc})")
    name = scene_file.stem
    src = ROOT / "generated" / name / f"{name}.c"
    r = subprocess.run(
        [cc] + WARN + flags + ["-I", str(ROOT / "runtime"), "-c", str(src), "-o", str(tmp_path / "x.o")],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, f"{cc} on {src.name}:\n{r.stderr}"


def test_float_build_has_no_double_anywhere(tmp_path):
    src = ROOT / "generated" / "paper_pr_f32" / "paper_pr_f32.c"
    r = subprocess.run(
        ["gcc"]
        + WARN
        + [
            "-Wdouble-promotion",
            "-Wfloat-conversion",
            "-Wconversion",
            "-I",
            str(ROOT / "runtime"),
            "-c",
            str(src),
            "-o",
            str(tmp_path / "f.o"),
        ],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stderr
    # the float build compiles the double's text (one text for both precisions), which
    # spells no type but cc_real: `double` only in its #error for a float compile
    text = (ROOT / "generated" / "paper_pr" / "paper_pr.c").read_text()
    assert [ln for ln in text.splitlines() if "double" in ln and not ln.startswith("#error")] == []
    if shutil.which("arm-none-eabi-gcc") and shutil.which("arm-none-eabi-nm"):
        # on the Cortex-M4F (single-precision FPU) any double would call the soft-float library
        obj = tmp_path / "m4f.o"
        r = subprocess.run(
            ["arm-none-eabi-gcc"]
            + WARN
            + COMPILERS[2][1]
            + ["-I", str(ROOT / "runtime"), "-c", str(src), "-o", str(obj)],
            capture_output=True,
            text=True,
        )
        assert r.returncode == 0, r.stderr
        syms = subprocess.run(["arm-none-eabi-nm", "-u", str(obj)], capture_output=True, text=True).stdout.split()
        assert "sinf" in syms and not [
            x
            for x in syms
            if x.startswith(("__aeabi_d", "__aeabi_f2d")) or x in ("sin", "cos", "sqrt", "asin", "atan2")
        ], syms


@pytest.mark.parametrize("scene_file", SCENES, ids=lambda p: p.stem)
def test_baked_scenes_in_both_precisions_compile_without_warnings(scene_file, tmp_path):
    """--bake prints the parameters as literals: a negative one negated is -(-2.2), not
    --2.2 (paper_rr's bx = -2.2 made C that did not compile until the literals were
    parenthesised)."""
    subprocess.run(
        [
            sys.executable,
            "-m",
            "codegen",
            "generate",
            "--bake",
            "--both",
            "-q",
            "--out",
            str(tmp_path),
            str(scene_file),
        ],
        check=True,
    )
    for cc in [c for c in ("gcc", "clang") if shutil.which(c)]:
        for src in sorted(tmp_path.glob("*/*.c")):
            r = subprocess.run(
                [cc] + WARN + ["-I", str(ROOT / "runtime"), "-c", str(src), "-o", str(tmp_path / "x.o")],
                capture_output=True,
                text=True,
            )
            assert r.returncode == 0, f"{cc} on {src.name}:\n{r.stderr}"


def test_generated_c_uses_no_heap_no_pow_no_globals():
    for name in [s.stem for s in SCENES]:
        text = (ROOT / "generated" / name / f"{name}.c").read_text()
        for bad in ("malloc", "calloc", "realloc", "free(", "pow(", "M_PI"):
            assert bad not in text, f"{name}.c contains {bad!r}"
        # the only file-scope object is a const table
        for line in text.splitlines():
            if line.startswith("static ") and "(" not in line:
                assert line.startswith("static const"), f"{name}.c: mutable file-scope object: {line}"


def test_report_names_internal_forces_for_the_squeeze():
    text = (ROOT / "generated" / "squeeze" / "squeeze_report.md").read_text()
    assert "internal forces exist at 41 of 41" in text
    assert "necessary but not sufficient" in text
    assert "#define SQUEEZE_INTERNAL_FORCES_MOVING 1" in (ROOT / "generated/squeeze/squeeze.h").read_text()


# -- users' mistakes ---------------------------------------------------------------

PAPER = (ROOT / "scenes" / "paper_pr.toml").read_text()


def _write(tmp_path, text, name="bad.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


@pytest.mark.parametrize(
    "edit,key,words",
    [
        (lambda t: t.replace('at = "object.C"', 'at = "object.Q"'), "contact[2].at", "no point 'Q'"),
        (lambda t: t.replace('mode = "fixed"', 'mode = "stuck"'), "contact[2].mode", 'expected "fixed" or "sliding"'),
        (lambda t: t.replace('mass = "m"', 'mass = "mm"'), "object.mass", "unknown name 'mm'"),
        (
            lambda t: t.replace('lower = ["B", "T"]', 'lower = ["T", "B"]'),
            "object.edges.lower",
            "points towards the centre of mass",
        ),
        (
            lambda t: t.replace('edge = "object.lower"', 'edge = "object.side"'),
            "contact[0].edge",
            "no edge object.side",
        ),
        (lambda t: t.replace('sdd_bound = "Theta"', ""), "path.sdd_bound", "missing"),
        (lambda t: t.replace("[scene]", '[scene]\ncolour = "red"'), "scene.colour", "unknown key"),
        (lambda t: t.replace("w = { value = 0.1,", 'w = { value = "wide",'), "parameters.w.value", "expected a number"),
        (lambda t: t.replace("branch = { arm = { q2 = 0.0 } }", ""), "path.branch.arm", "branches"),
        (lambda t: t.replace('type = "revolute"', 'type = "spherical"'), "arm[0].joints[1].type", "prismatic"),
        (lambda t: t + '\n[[contact]]\nname = "A"\n', "contact[3].name", "unique"),
        (lambda t: t.replace("[path]", '[path]\ngiven = { x = "s" }'), ("contact A", "contact B"), "violates"),
        (lambda t: t.replace("lr = { value = 0.6,", "lr = { value = 0.01,"), "path.branch.arm", "cannot reach"),
        (lambda t: t.replace("[parameters]", "[parameters\n"), "", "not valid TOML"),
    ],
)
def test_a_mistake_in_a_scene_file_gets_an_error_naming_file_and_key(tmp_path, edit, key, words):
    p = _write(tmp_path, edit(PAPER))
    with pytest.raises(SceneError) as ei:
        cli.generate_scene(p, tmp_path / "out")
    e = ei.value
    assert e.file == str(p)
    assert e.key in (key if isinstance(key, tuple) else (key,)), f"key {e.key!r}, message: {e}"
    assert words in e.message, f"expected {words!r} in: {e}"


def test_the_command_line_prints_the_error_not_a_traceback(tmp_path):
    p = _write(tmp_path, PAPER.replace('at = "object.C"', 'at = "object.Q"'))
    r = subprocess.run(
        [PY, "-m", "codegen", "generate", str(p), "--out", str(tmp_path / "o")],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    assert r.returncode == 2
    assert "Traceback" not in r.stderr
    assert f"{p}: contact[2].at: no point 'Q' on object" in r.stderr


def test_a_given_path_that_breaks_a_contact_is_refused_naming_the_contact(tmp_path):
    # the block's height given as a constant: B leaves the floor as theta changes
    text = PAPER.replace("[path]", '[path]\ngiven = { y = "0.3" }')
    p = _write(tmp_path, text)
    with pytest.raises(SceneError) as ei:
        cli.generate_scene(p, tmp_path / "out")
    assert ei.value.key in ("contact A", "contact B")
    assert "violates" in ei.value.message


def test_check_mode_reports_stale_files_and_the_command_that_updates_them(tmp_path):
    out = tmp_path / "gen"
    subprocess.run(
        [PY, "-m", "codegen", "generate", "--quiet", "--out", str(out), str(SCENES[0])], cwd=ROOT, check=True
    )
    c = next(out.rglob("*.c"))
    c.write_text(c.read_text() + "/* edited */\n")
    r = subprocess.run(
        [PY, "-m", "codegen", "generate", "--check", "--out", str(out), str(SCENES[0])],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    assert r.returncode == 1
    assert "make generate" in r.stderr and c.name in r.stderr


@pytest.mark.parametrize(
    "make",
    [
        lambda x: sp.DiracDelta(x),
        lambda x: sp.Heaviside(x),
        lambda x: sp.besselj(0, x),
        lambda x: sp.GoldenRatio * x,
        lambda x: sp.I * x,
        lambda x: sp.oo * x,
        lambda x: sp.zoo + x,
        lambda x: sp.EulerGamma * x,
    ],
)
def test_the_printer_refuses_what_c_cannot_spell(make):
    """Scene text cannot name these (the whitelist parser refuses them); should a derivation produce
    one, the printer refuses it instead of writing C that does not compile or means something else."""
    from codegen.errors import UnprintableError
    from codegen.emit.printer import CPrinter

    x = sp.Symbol("x", real=True)
    with pytest.raises(UnprintableError):
        CPrinter({x: "x"}).doprint(make(x))
    assert CPrinter({x: "x"}).doprint(sp.pi * x + sp.E) == "3.1415926535897931*x + 2.7182818284590451"
