"""The package as a new user gets it, and the README's sample outputs.

* the wheel holds the templates, the runtime C, the CMake package and vec.c as
  package data;
* installed into a fresh virtual environment in a temporary directory (the
  dependencies come from this environment through a .pth file, so that no
  network is needed; contactgen itself only from the wheel), `contactgen` and
  `python -m contactgen` work with the current directory outside the repository;
* the tutorial's own scene (docs/tutorial.md, sections 3 and 4) run there, block by block (tests/docblocks.py:
  its files written, its commands run, its sample outputs compared with the real ones; with this
  environment's package it runs in tests/test_docs.py); its numbers against the closed-form
  bang-bang plan;
* the `make demo` output block of the README against examples/paper_demo.c and
  paper_plan.c compiled from the checked-in C;
* `make demo` derives a scene only when its generated C is older than its inputs.
"""

import os
import re
import shutil
import site
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

import docblocks

ROOT = Path(__file__).resolve().parent.parent
README = ROOT / "README.md"
TUTORIAL = ROOT / "docs" / "tutorial.md"
OWN = "## 3. A scene of your own"
NO_CODE = "## 4. Check, plan and plot it without writing code"
CC = os.environ.get("CC") or "cc"


# ---------------------------------------------------------------- the README's section


def own_scene_blocks():
    """The tutorial's own scene: its C and Python, then the command line's check, plan and plot."""
    return docblocks.section_blocks(TUTORIAL, OWN) + docblocks.section_blocks(TUTORIAL, NO_CODE)


def run_own_scene(py, env, work):
    """The section's blocks (tests/docblocks.py) with this python and environment, in new directories
    under work (the section starts in an empty one)."""
    work.mkdir(exist_ok=True)
    docblocks.run_blocks(own_scene_blocks(), ROOT, work, env, python=py, base=work)


def section(title=OWN):
    text = TUTORIAL.read_text()
    assert title in text, f"docs/tutorial.md has no section {title!r}"
    return text.split(title, 1)[1].split("\n## ", 1)[0]


# ---------------------------------------------------------------- the wheel


@pytest.fixture(scope="module")
def wheel(tmp_path_factory):
    d = tmp_path_factory.mktemp("wheel")
    # built from a copy of the package's sources: setuptools writes build/ and *.egg-info beside the
    # sources, and two test workers building from the repository at once would collide there
    src = d / "src"
    src.mkdir()
    for f in ("pyproject.toml", "README.md"):
        shutil.copy(ROOT / f, src / f)
    for sub in ("codegen", "templates", "runtime", "cmake"):
        shutil.copytree(ROOT / sub, src / sub, ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
    r = subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "--no-build-isolation", "-w", str(d), str(src)],
        capture_output=True,
        text=True,
        cwd=d,
    )
    assert r.returncode == 0, f"building the wheel failed:\n{r.stdout}\n{r.stderr}"
    (w,) = d.glob("contactgen-*.whl")
    return w


@pytest.fixture(scope="module")
def fresh(wheel, tmp_path_factory):
    """A fresh venv with only the wheel installed (dependencies through a .pth); its env."""
    return fresh_venv(wheel, tmp_path_factory.mktemp("fresh"))


def fresh_venv(wheel, d):
    """Install `wheel` alone into a new venv under d: (its python, its environment, a work directory)."""
    venv = d / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True)
    py = venv / "bin" / "python"
    r = subprocess.run(
        [sys.executable, "-m", "pip", "--python", str(py), "install", "-q", "--no-deps", "--no-index", str(wheel)],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, f"installing the wheel failed:\n{r.stdout}\n{r.stderr}"
    sp = subprocess.run(
        [py, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
        capture_output=True,
        text=True,
        check=True,
    ).stdout.strip()
    deps = [p for p in site.getsitepackages() if Path(p).is_dir()]
    (Path(sp) / "zz_test_dependencies.pth").write_text("\n".join(deps) + "\n")
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    env.update(
        PATH=f"{venv / 'bin'}{os.pathsep}{env.get('PATH', '')}",
        VIRTUAL_ENV=str(venv),
        CONTACTGEN_CACHE=str(d / "cache"),
        HOME=str(d),
    )
    work = d / "work"
    work.mkdir()
    return py, env, work


def test_the_wheel_holds_the_package_data(wheel):
    names = set(zipfile.ZipFile(wheel).namelist())
    need = {
        "contactgen/templates/scene.c.j2",
        "contactgen/templates/scene.h.j2",
        "contactgen/templates/macros.j2",
        "contactgen/runtime/cc_phase.h",
        "contactgen/cmake/contactgen.cmake",
        "contactgen/cmake/contactgenConfig.cmake",
        "contactgen/cmake/arm-none-eabi-cortex-m4f.cmake",
        "contactgen/vec.c",
        "contactgen/api/api.py",
        "contactgen/cli/cli.py",
        "contactgen/scene/reserved_names.txt",
    }
    # every subpackage (codegen/*/__init__.py), so that a new one missing from pyproject's packages fails here
    need |= {f"contactgen/{p.parent.name}/__init__.py" for p in (ROOT / "codegen").glob("*/__init__.py")}
    need |= {f"contactgen/runtime/{p.name}" for p in (ROOT / "runtime").glob("cc_*.[ch]")}
    assert not need - names, f"missing from the wheel: {sorted(need - names)}"
    assert not any(n.startswith("codegen/") for n in names), "the wheel installs a top-level `codegen`"
    ep = zipfile.ZipFile(wheel).read(next(n for n in names if n.endswith("entry_points.txt"))).decode()
    assert re.search(r"^contactgen = contactgen\.cli\.cli:run$", ep, re.M), ep


def test_the_installed_wheel_generates_outside_the_repository(fresh):
    py, env, work = fresh
    r = subprocess.run(
        [
            py,
            "-c",
            "import contactgen, contactgen.resources as r; print(contactgen.__file__); "
            "print(r.templates_dir()); print(r.runtime_dir())",
        ],
        cwd=work,
        env=env,
        capture_output=True,
        text=True,
        check=True,
    )
    for line in r.stdout.split():
        assert not Path(line).is_relative_to(ROOT), f"{line} is in the repository, not the fresh venv"
    shutil.copy(ROOT / "scenes" / "squeeze.toml", work / "squeeze.toml")
    for cmd in (["contactgen"], [str(py), "-m", "contactgen"]):
        out = work / ("o1" if cmd == ["contactgen"] else "o2")
        r = subprocess.run(
            cmd + ["generate", "squeeze.toml", "--out", str(out)], cwd=work, env=env, capture_output=True, text=True
        )
        assert r.returncode == 0, f"{cmd} generate failed:\n{r.stdout}\n{r.stderr}"
        c = out / "squeeze" / "squeeze.c"
        assert c.is_file(), f"{cmd} wrote no {c}:\n{r.stdout}"
    assert (work / "o1" / "squeeze" / "squeeze.c").read_text() == (work / "o2" / "squeeze" / "squeeze.c").read_text()


def _cli_has_runtime(py, env, cwd):
    r = subprocess.run([py, "-m", "contactgen", "runtime", "--help"], cwd=cwd, env=env, capture_output=True, text=True)
    return r.returncode == 0


def test_the_readme_own_scene_section_from_the_wheel(fresh):
    py, env, work = fresh
    assert _cli_has_runtime(py, env, work), "the installed wheel has no `contactgen runtime`"
    run_own_scene(py, env, work / "own")


def test_the_readme_own_scene_numbers_are_the_hand_calculation():
    """Its sample output against the closed form: push at Theta, friction alone brakes at g tan(mu)."""
    import math

    sec = section()
    toml = next(b.body for b in own_scene_blocks() if b.opts.get("file", "").endswith(".toml"))
    vals = {k: float(v) for k, v in re.findall(r"^(\w+) = \{ value = ([\d.]+)", toml, re.M)}
    T, brake = vals["Theta"], vals["g"] * math.tan(vals["mu"])
    x_sw = 0.5 * brake / (T + brake)
    v = math.sqrt(2 * T * x_sw)
    dur = v / T + v / brake
    m = re.search(r"in ([\d.]+) s .*\nswitch at t = ([\d.]+) s: x = ([\d.]+) m, x' = ([\d.]+) m/s", sec)
    assert m, "docs/tutorial.md: no plan output in the own-scene section"
    got = [float(x) for x in m.groups()]
    for g, want in zip(got, [dur, v / T, x_sw, v]):
        assert abs(g - want) < 2e-3 * max(1.0, want), (got, [dur, v / T, x_sw, v])
    assert f"x'' = -{brake:.4f}" in sec and f"[-{brake:.4f}, +{T:.4f}]" in sec


# ---------------------------------------------------------------- make dist


@pytest.mark.slow
def test_make_dist_builds_an_sdist_whose_wheel_works_alone(tmp_path):
    """`make dist` in a copy of the sources: the sdist unpacks to a wheel that, installed alone in a fresh
    venv, generates, compiles and plans the tutorial's own scene; both carry the one version."""
    src = tmp_path / "src"
    src.mkdir()
    for f in ("pyproject.toml", "README.md", "Makefile"):
        shutil.copy(ROOT / f, src / f)
    for sub in ("codegen", "templates", "runtime", "cmake"):
        shutil.copytree(ROOT / sub, src / sub, ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
    (src / ".venv").mkdir()
    for stamp in (".base", ".done"):  # this environment stands in for the venv: make builds no new one
        (src / ".venv" / stamp).touch()
    r = subprocess.run(
        ["make", "-s", "dist", f"PY={sys.executable}"], cwd=src, capture_output=True, text=True, timeout=600
    )
    assert r.returncode == 0, f"make dist failed:\n{r.stdout}\n{r.stderr}"
    from contactgen import __version__

    (sdist,) = (src / "dist").glob("contactgen-*.tar.gz")
    (whl,) = (src / "dist").glob("contactgen-*.whl")
    assert sdist.name == f"contactgen-{__version__}.tar.gz" and whl.name.startswith(f"contactgen-{__version__}-")
    py, env, work = fresh_venv(whl, tmp_path / "fresh")
    v = subprocess.run(["contactgen", "--version"], cwd=work, env=env, capture_output=True, text=True)
    assert v.stdout.strip() == f"contactgen {__version__}", v.stdout + v.stderr
    run_own_scene(py, env, work)


# ---------------------------------------------------------------- make demo


def demo_block():
    """The README's `make demo` output: the indented block after the paragraph on paper_plan.c."""
    text = README.read_text().split("## Set-up", 1)[1].split("\n## ", 1)[0]
    lines, out, started = text.splitlines(), [], False
    for i, ln in enumerate(lines):
        if not started:
            started = (
                ln.startswith("    ")
                and "make demo" not in ln
                and "make test" not in ln
                and i > 0
                and any("paper_plan.c" in x for x in lines[max(0, i - 8) : i])
            )
        if started:
            if ln.strip() and not ln.startswith("    "):
                break
            out.append(ln[4:] if ln.startswith("    ") else "")
    assert out, "README: no indented `make demo` output block after the paper_plan.c paragraph"
    return "\n".join(out).strip("\n")


def demo_pattern(block):
    """The block as a regex: `...` stands for anything (also across lines), trailing blanks ignored."""
    parts = [re.escape(p) for p in block.split("...")]
    return re.compile("(?:.|\n)*?".join(parts))


def test_readme_demo_output_is_the_programs_output(tmp_path):
    gen = ROOT / "generated" / "paper_pr"
    if not (gen / "paper_pr.c").is_file():
        pytest.skip("no generated/paper_pr: make generate")
    flags = ["-std=c99", "-O2", "-Wall", "-Wextra", "-pedantic", "-Werror"]
    rt = sorted(str(p) for p in (ROOT / "runtime").glob("cc_*.c"))
    exe = {}
    for name, extra in (("paper_demo", rt), ("paper_plan", rt)):  # every scene links the runtime
        exe[name] = tmp_path / name
        subprocess.run(
            [CC]
            + flags
            + [
                "-I",
                str(ROOT / "runtime"),
                "-I",
                str(gen),
                str(ROOT / "examples" / f"{name}.c"),
                str(gen / "paper_pr.c"),
            ]
            + extra
            + ["-lm", "-o", str(exe[name])],
            check=True,
        )
    out = "\n".join(
        subprocess.run([str(exe[n])], capture_output=True, text=True, check=True).stdout
        for n in ("paper_demo", "paper_plan")
    )
    out = "\n".join(ln.rstrip() for ln in out.splitlines())
    block = demo_block()
    if not demo_pattern(block).search(out):
        # name the first README line that the output does not have
        for ln in block.splitlines():
            for frag in (f.strip() for f in ln.split("...")):
                if frag and frag not in out:
                    pytest.fail(
                        f"README's `make demo` output is stale: {frag!r} is not in the programs' output:\n{out}"
                    )
        pytest.fail(f"README's `make demo` output is out of order against the programs' output:\n{out}")


def _demo_tree(tmp_path):
    """A copy of what `make demo` reads, to dry-run make on without touching the repository."""
    d = tmp_path / "repo"
    for sub in ("codegen", "templates", "scenes", "examples", "runtime"):
        shutil.copytree(ROOT / sub, d / sub)
    shutil.copytree(ROOT / "generated" / "paper_pr", d / "generated" / "paper_pr")
    shutil.copy(ROOT / "Makefile", d / "Makefile")
    shutil.copy(ROOT / "pyproject.toml", d / "pyproject.toml")
    (d / ".venv").mkdir()
    return d


def test_make_demo_derives_only_a_stale_scene(tmp_path):
    if not shutil.which("make"):
        pytest.skip("make missing")
    d = _demo_tree(tmp_path)
    gen = [d / "generated" / "paper_pr" / f for f in ("paper_pr.c", "paper_pr.h")]
    inputs = [p for p in d.rglob("*") if p.is_file() and p not in gen]
    t = max(p.stat().st_mtime for p in inputs)
    for p in inputs:
        os.utime(p, (t - 10, t - 10))
    for p in gen:
        os.utime(p, (t, t))
    (d / ".venv" / ".base").touch()

    def dry():
        r = subprocess.run(["make", "-n", "demo"], cwd=d, capture_output=True, text=True)
        assert r.returncode == 0, r.stderr
        return r.stdout

    out = dry()
    assert " generate " not in out and "pip install" not in out, f"make demo would derive or install:\n{out}"
    assert "paper_plan" in out
    os.utime(d / "scenes" / "paper_pr.toml", (t + 10, t + 10))  # the scene changed
    assert "contactgen generate --force scenes/paper_pr.toml" in dry()
    os.utime(d / "scenes" / "paper_pr.toml", (t - 10, t - 10))
    os.utime(d / "templates" / "scene.c.j2", (t + 10, t + 10))  # the generator changed
    assert "contactgen generate --force scenes/paper_pr.toml" in dry()


def test_make_demo_does_not_derive_in_a_fresh_clone(tmp_path):
    """In a clone every file time is the checkout's: the committed C of the committed scene is current."""
    if not (shutil.which("git") and shutil.which("make")):
        pytest.skip("git or make missing")
    r = subprocess.run(["git", "clone", "-q", str(ROOT), str(tmp_path / "c")], capture_output=True, text=True)
    if r.returncode != 0:
        pytest.skip(f"cannot clone the repository: {r.stderr.strip()}")
    c = tmp_path / "c"
    os.utime(c / "scenes" / "paper_pr.toml")  # newer than its C, whatever the checkout order was
    # PY stands in for the generator: a derivation would print WOULD-DERIVE and write nothing
    target = ["make", "-o", ".venv/.base", "PY=echo WOULD-DERIVE", "generated/paper_pr/paper_pr.c"]
    r = subprocess.run(target, cwd=c, capture_output=True, text=True)
    assert r.returncode == 0 and "up to date" in r.stdout and "WOULD-DERIVE" not in r.stdout, r.stdout + r.stderr
    with open(c / "scenes" / "paper_pr.toml", "a") as f:  # an edit: derived again
        f.write("\n# edited\n")
    t = (c / "generated" / "paper_pr" / "paper_pr.c").stat().st_mtime + 5  # newer, whatever the clock's tick
    os.utime(c / "scenes" / "paper_pr.toml", (t, t))
    r = subprocess.run(target, cwd=c, capture_output=True, text=True)
    assert r.returncode == 0 and "WOULD-DERIVE -m contactgen generate --force scenes/paper_pr.toml" in r.stdout, (
        r.stdout + r.stderr
    )


def test_make_demo_installs_no_test_extras():
    r = subprocess.run(["make", "-n", "-B", "demo"], cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    installs = [ln for ln in r.stdout.splitlines() if "pip install" in ln and "--upgrade pip" not in ln]
    assert installs and all("[test]" not in ln for ln in installs), installs
