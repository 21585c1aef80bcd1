"""The command line as a user (or an adversary) meets it: conventions, one-line errors with exit
status 2, atomic output that survives a kill, --check that writes nothing."""

import os
import random
import signal
import stat
import subprocess
import sys
import time
from pathlib import Path

import pytest

from codegen import __version__
from codegen.cli import cli
from codegen.emit import output

ROOT = Path(__file__).resolve().parent.parent
PY = sys.executable
SQUEEZE = ROOT / "scenes" / "squeeze.toml"  # the cheapest scene to derive
PAPER = ROOT / "scenes" / "paper_pr.toml"


def run(args, cwd, timeout=120):
    return subprocess.run(
        [PY, "-m", "contactgen"] + [str(a) for a in args], cwd=cwd, capture_output=True, text=True, timeout=timeout
    )


def one_error_line(r):
    assert "Traceback" not in r.stderr, r.stderr
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: "), r.stderr
    return lines[0]


def test_version():
    r = run(["--version"], ROOT)
    assert r.returncode == 0 and r.stdout.strip() == f"contactgen {__version__}"


def test_generate_writes_under_the_current_directory_and_prints_paths_as_given(tmp_path):
    r = run(["generate", SQUEEZE], tmp_path)
    assert r.returncode == 0, r.stderr
    d = tmp_path / "generated" / "squeeze"
    assert sorted(p.name for p in d.iterdir()) == [output.MANIFEST, "squeeze.c", "squeeze.h", "squeeze_report.md"]
    assert "generated/squeeze/squeeze.h" in r.stdout and str(tmp_path) not in r.stdout
    r = run(["generate", "-q", "-o", "out/x", SQUEEZE], tmp_path)
    assert r.returncode == 0 and r.stdout == ""
    assert (tmp_path / "out" / "x" / "squeeze" / "squeeze.c").is_file()
    # the scene is named in the generated files without an absolute path
    assert str(ROOT) not in (d / "squeeze.h").read_text()


def test_verbose_shows_each_stage_with_its_time_as_it_happens(tmp_path):
    r = run(["generate", "-v", SQUEEZE], tmp_path)
    assert r.returncode == 0, r.stderr
    for stage in ("kinematics", "path", "friction cones", "phase terms", "checks", "printing"):
        assert stage in r.stderr, stage
    assert r.stderr.count(" s)") >= 6


def test_runtime_copies_the_runtime_c(tmp_path):
    r = run(["runtime", "-o", "fw/lib"], tmp_path)
    assert r.returncode == 0, r.stderr
    names = sorted(p.name for p in (tmp_path / "fw" / "lib").iterdir() if p.name != output.RUNTIME_MANIFEST)
    assert all(n.startswith("cc_") for n in names)
    assert names == sorted(p.name for p in (ROOT / "runtime").glob("cc_*.[ch]")), names
    assert "cc_phase.h" in names


@pytest.mark.parametrize("what", ["directory", "dev_zero", "missing", "fifo"])
def test_a_scene_that_is_not_a_file_gets_one_line(tmp_path, what):
    target = {
        "directory": tmp_path,
        "dev_zero": Path("/dev/zero"),
        "missing": tmp_path / "nope.toml",
        "fifo": tmp_path / "pipe.toml",
    }[what]
    if what == "fifo":
        os.mkfifo(target)
    r = run(["generate", target, "-o", tmp_path / "o"], tmp_path, timeout=20)
    assert r.returncode == 2
    line = one_error_line(r)
    assert str(target) in line
    assert not (tmp_path / "o").exists()


def test_out_pointing_at_a_file_or_an_unwritable_place_gets_one_line(tmp_path):
    f = tmp_path / "afile"
    f.write_text("x")
    r = run(["generate", SQUEEZE, "-o", f], tmp_path)
    assert r.returncode == 2 and "not a directory" in one_error_line(r)
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(stat.S_IRUSR | stat.S_IXUSR)
    try:
        if os.access(ro, os.W_OK):
            pytest.skip("running as a user who can write anywhere (root): the permission case is not testable")
        r = run(["generate", SQUEEZE, "-o", ro / "sub"], tmp_path)
        assert r.returncode == 2 and "cannot write" in one_error_line(r)
    finally:
        ro.chmod(stat.S_IRWXU)


def test_out_under_a_read_only_file_system_place_gets_one_line(tmp_path):
    r = run(["generate", SQUEEZE, "-o", "/proc/contactgen"], tmp_path)
    assert r.returncode == 2
    one_error_line(r)


def test_two_scenes_with_the_same_name_in_one_call_are_an_error(tmp_path):
    twin = tmp_path / "twin.toml"
    twin.write_text(SQUEEZE.read_text())
    r = run(["generate", SQUEEZE, twin, "-o", tmp_path / "o"], tmp_path)
    assert r.returncode == 2
    assert "scene.name" in one_error_line(r)
    assert not (tmp_path / "o").exists()


def _interrupt_after(tmp_path, delay, i):
    p = subprocess.Popen(
        [PY, "-m", "contactgen", "generate", str(PAPER), "-o", str(tmp_path / f"o{i}")],
        cwd=tmp_path,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        # a terminal's Ctrl-C reaches a process whose SIGINT is the default; a test run started in the
        # background by a shell inherits SIGINT ignored (POSIX), and Python then keeps it ignored
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    time.sleep(delay)
    p.send_signal(signal.SIGINT)
    out, err = p.communicate(timeout=60)
    return p.returncode, err


def test_ctrl_c_exits_130_with_one_line(tmp_path):
    """Ctrl-C at many points of a run (imports done, SymPy, SciPy's exec-based lazy imports,
    writing): each handled interrupt is exit 130 and one line, never -SIGINT or a traceback."""
    interrupted = 0
    for i, delay in enumerate((0.4, 0.8, 1.2, 1.6, 2.0, 2.3, 2.6, 2.8, 3.0, 3.2, 3.5)):
        rc, err = _interrupt_after(tmp_path, delay, i)
        if rc == 0:  # finished before the signal: nothing to check
            assert not err.strip(), err
            continue
        assert rc == 130, (delay, rc, err)
        assert "Traceback" not in err and err.strip().splitlines() == ["error: interrupted"], (delay, err)
        if (tmp_path / f"o{i}").exists():  # interrupted after the swap: the output must be whole
            r = run(["generate", "--check", PAPER, "-o", tmp_path / f"o{i}"], tmp_path)
            assert r.returncode == 0, (delay, r.stderr[:3000])
        interrupted += 1
    assert interrupted >= 3


def test_check_writes_nothing(tmp_path):
    r = run(["generate", "--check", SQUEEZE, "-o", tmp_path / "o"], tmp_path)
    assert r.returncode == 1  # nothing on disk yet: stale
    assert not (tmp_path / "o").exists()
    assert not list(tmp_path.iterdir())


def _snapshot(d):
    return {p.name: p.read_bytes() for p in sorted(d.iterdir())} if d.is_dir() else None


def test_a_kill_at_any_moment_leaves_the_complete_old_or_the_complete_new_set(tmp_path):
    """SIGKILL the generator at random moments of a regeneration over an old set: the directory holds
    exactly the old files or exactly the new ones, never a mixture, a partial file or nothing."""
    out = tmp_path / "o"
    assert run(["generate", "-q", SQUEEZE, "-o", out], tmp_path).returncode == 0
    d = out / "squeeze"
    new = _snapshot(d)
    old = {k: v.replace(b"squeeze", b"SQUEEZE_OLD") + b"/* old */\n" for k, v in new.items() if k != output.MANIFEST}
    old[output.MANIFEST] = output.manifest_text(old).encode()  # an old set as contactgen wrote it
    rng = random.Random(7)
    seen = set()
    for trial in range(8):
        for name in list(d.iterdir()):
            name.unlink()
        for k, v in old.items():
            (d / k).write_bytes(v)
        p = subprocess.Popen([PY, "-m", "contactgen", "generate", "-q", str(SQUEEZE), "-o", str(out)], cwd=tmp_path)
        time.sleep(rng.uniform(0.3, 2.5))
        p.send_signal(signal.SIGKILL)
        p.wait()
        snap = _snapshot(d)
        assert snap in (old, new), f"trial {trial}: mixed or partial set: {sorted(snap or [])}"
        seen.add("old" if snap == old else "new")
        leftovers = [q.name for q in out.iterdir() if q.name != "squeeze"]
        # a killed writer may leave its temporary directory; the next run removes it
        assert all(n.startswith(".squeeze.tmp-") for n in leftovers), leftovers
    assert run(["generate", "-q", SQUEEZE, "-o", out], tmp_path).returncode == 0
    assert _snapshot(d) == new
    assert [q.name for q in out.iterdir()] == ["squeeze"], "stale temporaries were not removed"


def test_write_atomically_swaps_a_directory_in_one_step(tmp_path):
    d = tmp_path / "scene"
    cli.write_atomically(d, {"a.h": "old a", "b.c": "old b"})
    cli.write_atomically(d, {"a.h": "new a", "b.c": "new b"})
    assert _snapshot(d) == {
        "a.h": b"new a",
        "b.c": b"new b",
        output.MANIFEST: output.manifest_text({"a.h": "new a", "b.c": "new b"}).encode(),
    }
    assert [p.name for p in tmp_path.iterdir()] == ["scene"]


def test_source_names_in_generated_files_are_plain():
    assert cli.source_name("scenes/paper_pr.toml") == "scenes/paper_pr.toml"
    assert cli.source_name("/abs/elsewhere/x.toml") == "x.toml"
    assert cli.source_name("../up/x.toml") == "x.toml"
    assert cli.source_name("we*ird/x */y*.toml") == "a scene file"


def test_cmake_dir_prints_the_cmake_package(tmp_path):
    r = run(["cmake-dir"], tmp_path)
    assert r.returncode == 0, r.stderr
    assert (Path(r.stdout.strip()) / "contactgenConfig.cmake").is_file()
