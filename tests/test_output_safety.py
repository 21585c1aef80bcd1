"""Output never removes what contactgen did not write (codegen/emit/output.py): a directory is
replaced only while its .contactgen-manifest lists every file in it with its SHA-256; else
the write is refused with one line and exit status 2 unless --force. A file that appears
between the check and the swap is kept, never deleted. The same for `contactgen runtime -o`.
Manifests are checked here with hashlib and with coreutils' sha256sum, not with output.py."""

import hashlib
import shutil
import subprocess
import sys
import threading
from pathlib import Path

import pytest

from codegen.emit import output
import test_cli as cli_tests

ROOT = Path(__file__).resolve().parent.parent
PY = sys.executable
SQUEEZE = ROOT / "scenes" / "squeeze.toml"  # the cheapest scene to derive
MANIFEST = ".contactgen-manifest"
one_error_line = cli_tests.one_error_line


def run(args, cwd, timeout=180):
    """tests/test_cli.py's run, with more time (a scene is derived)."""
    return cli_tests.run(args, cwd, timeout)


def tree(d):
    """Every file and directory under d with its bytes (None for a directory)."""
    return {str(p.relative_to(d)): (None if p.is_dir() else p.read_bytes()) for p in sorted(Path(d).rglob("*"))}


def manifest_holds(d):
    """The manifest lists exactly the other files of d with their SHA-256 (hashlib and sha256sum -c)."""
    lines = [ln for ln in (d / MANIFEST).read_text().splitlines() if not ln.startswith("#")]
    listed = {ln[66:]: ln[:64] for ln in lines}
    assert all(ln[64:66] == "  " for ln in lines), lines
    files = {p.name for p in d.iterdir()} - {MANIFEST}
    assert set(listed) == files, (sorted(listed), sorted(files))
    for name, h in listed.items():
        assert hashlib.sha256((d / name).read_bytes()).hexdigest() == h, name
    if shutil.which("sha256sum"):
        r = subprocess.run(["sha256sum", "-c", "--strict", MANIFEST], cwd=d, capture_output=True, text=True)
        assert r.returncode == 0, r.stdout + r.stderr
    return True


@pytest.fixture
def scene_named_src(tmp_path):
    """squeeze.toml under the name of a folder a user's project has: src."""
    text = SQUEEZE.read_text()
    assert text.count('name = "squeeze"') == 1
    f = tmp_path / "src.toml"
    f.write_text(text.replace('name = "squeeze"', 'name = "src"'))
    return f


def test_a_user_folder_named_like_the_scene_is_refused_and_left_intact(tmp_path, scene_named_src):
    proj = tmp_path / "proj"
    (proj / "src" / "lib").mkdir(parents=True)
    (proj / "src" / "main.c").write_text("int main(void) { return 0; }\n")
    (proj / "src" / "lib" / "util.h").write_text("/* mine */\n")
    before = tree(proj)
    r = run(["generate", "-o", ".", scene_named_src], proj)
    assert r.returncode == 2, (r.returncode, r.stdout, r.stderr)
    line = one_error_line(r)
    assert "src" in line and "--force" in line and "-o" in line and "nothing was changed" in line, line
    assert tree(proj) == before, "the user's folder was changed"


def test_a_refusal_comes_before_the_derivation_and_before_any_directory_is_written(tmp_path):
    (tmp_path / "o" / "paper_pr_f32").mkdir(parents=True)
    (tmp_path / "o" / "paper_pr_f32" / "mine.c").write_text("/* mine */\n")
    r = run(["generate", "-v", "--both", "-o", "o", ROOT / "scenes" / "paper_pr.toml"], tmp_path)
    assert r.returncode == 2 and "paper_pr_f32" in one_error_line(r)  # -v: no stage was derived
    assert tree(tmp_path / "o") == {"paper_pr_f32": None, "paper_pr_f32/mine.c": b"/* mine */\n"}


def test_a_modified_generated_file_is_refused(tmp_path):
    assert run(["generate", "-q", "-o", "o", SQUEEZE], tmp_path).returncode == 0
    d = tmp_path / "o" / "squeeze"
    assert manifest_holds(d)
    with open(d / "squeeze.c", "a") as fh:
        fh.write("/* my fix */\n")
    before = tree(tmp_path)
    r = run(["generate", "-q", "-o", "o", SQUEEZE], tmp_path)
    assert r.returncode == 2
    line = one_error_line(r)
    assert "squeeze.c" in line and "changed" in line and "--force" in line, line
    assert tree(tmp_path) == before


def test_an_extra_user_file_is_refused_and_force_replaces(tmp_path):
    assert run(["generate", "-q", "-o", "o", SQUEEZE], tmp_path).returncode == 0
    d = tmp_path / "o" / "squeeze"
    fresh = tree(d)
    (d / "notes.txt").write_text("keep me\n")
    before = tree(tmp_path)
    r = run(["generate", "-q", "-o", "o", SQUEEZE], tmp_path)
    assert r.returncode == 2 and "notes.txt" in one_error_line(r)
    assert tree(tmp_path) == before
    # --force: the directory is replaced by a fresh set, whatever it held
    r = run(["generate", "-q", "--force", "-o", "o", SQUEEZE], tmp_path)
    assert r.returncode == 0, r.stderr
    assert tree(d) == fresh and manifest_holds(d)
    assert sorted(p.name for p in (tmp_path / "o").iterdir()) == ["squeeze"]


def test_force_replaces_a_directory_without_manifest(tmp_path):
    (tmp_path / "o" / "squeeze").mkdir(parents=True)
    (tmp_path / "o" / "squeeze" / "old.c").write_text("x")
    assert run(["generate", "-q", "-o", "o", SQUEEZE], tmp_path).returncode == 2
    r = run(["generate", "-q", "--force", "-o", "o", SQUEEZE], tmp_path)
    assert r.returncode == 0, r.stderr
    d = tmp_path / "o" / "squeeze"
    assert not (d / "old.c").exists() and manifest_holds(d)


def test_regeneration_over_our_own_output_works_and_a_missing_file_is_replaced(tmp_path):
    assert run(["generate", "-q", "--both", "-o", "o", ROOT / "scenes" / "paper_pr.toml"], tmp_path).returncode == 0
    first = tree(tmp_path / "o")
    for d in ("paper_pr", "paper_pr_f32"):
        assert manifest_holds(tmp_path / "o" / d)
    (tmp_path / "o" / "paper_pr" / "paper_pr.h").unlink()  # a listed file missing: fine to replace
    r = run(["generate", "-q", "--both", "-o", "o", ROOT / "scenes" / "paper_pr.toml"], tmp_path)
    assert r.returncode == 0 and r.stderr == "", r.stderr
    assert tree(tmp_path / "o") == first, "not the same set again"


def test_manifest_is_deterministic_and_sorted_without_paths():
    a = output.manifest_text({"b.c": "x", "a.h": "y"})
    assert a == output.manifest_text({"a.h": "y", "b.c": "x"})
    body = [ln for ln in a.splitlines() if not ln.startswith("#")]
    assert body == [hashlib.sha256(b"y").hexdigest() + "  a.h", hashlib.sha256(b"x").hexdigest() + "  b.c"]


def test_checked_in_generated_directories_carry_their_manifests():
    dirs = [p for p in sorted((ROOT / "generated").iterdir()) if p.is_dir()]
    assert len(dirs) >= 4
    for d in dirs:
        assert manifest_holds(d), d
        text = (d / MANIFEST).read_text()
        assert "/" not in text.replace("sha256sum", "") and str(ROOT) not in text


def test_check_covers_the_manifest(tmp_path):
    out = tmp_path / "o"
    shutil.copytree(ROOT / "generated" / "squeeze", out / "squeeze")
    scene = SQUEEZE.relative_to(ROOT)  # named in the C as make check-generated names it
    r = run(["generate", "--check", "-q", "-o", out, scene], ROOT)
    assert r.returncode == 0, r.stderr
    m = out / "squeeze" / MANIFEST
    m.write_text("\n".join(m.read_text().splitlines()[:-1]) + "\n")  # one file unlisted
    r = run(["generate", "--check", "-q", "-o", out, scene], ROOT)
    assert r.returncode == 1 and MANIFEST in r.stderr, r.stderr


# -- the race: a file that appears between the check and the swap -------------------------------


def _drop_in(monkeypatch, name, text):
    def hook(target):
        (Path(target) / name).write_text(text)

    monkeypatch.setattr(output, "before_swap", hook)


def test_a_file_dropped_between_check_and_swap_is_kept(tmp_path, monkeypatch):
    d = tmp_path / "scene"
    output.write_atomically(d, {"a.h": "old a", "b.c": "old b"})
    warnings = []
    _drop_in(monkeypatch, "user.txt", "mine")
    output.write_atomically(d, {"a.h": "new a", "b.c": "new b"}, warn=warnings.append)
    assert (d / "a.h").read_text() == "new a" and manifest_holds(d)
    kept = tmp_path / "scene.kept"
    assert (kept / "user.txt").read_text() == "mine", sorted(tmp_path.rglob("*"))
    assert sorted(p.name for p in kept.iterdir()) == ["user.txt"]  # ours was removed
    assert len(warnings) == 1 and "user.txt" in warnings[0] and str(kept) in warnings[0]
    # again: the next place is scene.kept-2, the first is not touched
    output.write_atomically(d, {"a.h": "newer a"}, warn=warnings.append)
    assert (tmp_path / "scene.kept-2" / "user.txt").read_text() == "mine"
    assert (kept / "user.txt").read_text() == "mine"


def test_a_file_edited_between_check_and_swap_is_kept(tmp_path, monkeypatch):
    d = tmp_path / "scene"
    output.write_atomically(d, {"a.h": "old a", "b.c": "old b"})
    _drop_in(monkeypatch, "b.c", "old b, edited by hand")
    output.write_atomically(d, {"a.h": "new a", "b.c": "new b"}, warn=lambda m: None)
    assert (d / "b.c").read_text() == "new b"
    assert (tmp_path / "scene.kept" / "b.c").read_text() == "old b, edited by hand"


def test_a_directory_that_appears_before_the_first_write_is_not_replaced(tmp_path, monkeypatch):
    d = tmp_path / "scene"

    def hook(target):
        Path(target).mkdir()
        (Path(target) / "user.txt").write_text("mine")

    monkeypatch.setattr(output, "before_swap", hook)
    with pytest.raises(output.OutputError, match="scene: contactgen did not write it.*--force"):
        output.write_atomically(d, {"a.h": "new a"})
    assert tree(tmp_path) == {"scene": None, "scene/user.txt": b"mine"}


def test_a_dead_writers_temporary_keeps_what_is_not_ours(tmp_path):
    """A writer killed after its swap leaves the old set in its temporary: the next writer
    removes what is ours there and keeps the rest."""
    d = tmp_path / "scene"
    output.write_atomically(d, {"a.h": "a"})
    p = subprocess.Popen([PY, "-c", "pass"])
    p.wait()
    stale = tmp_path / f".scene.tmp-{p.pid}-abc123"
    stale.mkdir()
    (stale / "a.h").write_text("old a")
    (stale / MANIFEST).write_text(output.manifest_text({"a.h": "old a"}))
    (stale / "user.txt").write_text("mine")
    warnings = []
    output.write_atomically(d, {"a.h": "b"}, warn=warnings.append)
    assert not stale.exists()
    assert tree(tmp_path / "scene.kept") == {"user.txt": b"mine"}
    assert len(warnings) == 1
    # a temporary of ours only (killed before its swap, a file half written) goes entirely
    stale.mkdir()
    (stale / MANIFEST).write_text(output.manifest_text({"a.h": "c"}))
    (stale / ".a.h.part").write_text("c, half")
    output.write_atomically(d, {"a.h": "c"}, warn=warnings.append)
    assert not stale.exists() and len(warnings) == 1


def test_concurrent_writers_of_the_same_set_all_succeed(tmp_path):
    d = tmp_path / "scene"
    files = {"a.h": "a" * 5000, "b.c": "b" * 5000}
    errors, warnings = [], []

    def writer():
        try:
            for _ in range(25):
                output.write_atomically(d, files, warn=warnings.append)
        except Exception as e:  # noqa: BLE001 (reported below)
            errors.append(repr(e))

    threads = [threading.Thread(target=writer) for _ in range(6)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors and not warnings, (errors, warnings)
    assert manifest_holds(d) and [p.name for p in tmp_path.iterdir()] == ["scene"]


def test_two_processes_generating_the_same_scene_both_succeed(tmp_path):
    procs = [
        subprocess.Popen(
            [PY, "-m", "contactgen", "generate", "-q", "-o", "o", str(SQUEEZE)],
            cwd=tmp_path,
            stderr=subprocess.PIPE,
            text=True,
        )
        for _ in range(2)
    ]
    for p in procs:
        _, err = p.communicate(timeout=180)
        assert p.returncode == 0 and err == "", err
    assert manifest_holds(tmp_path / "o" / "squeeze")
    assert [p.name for p in (tmp_path / "o").iterdir()] == ["squeeze"]


def test_api_generate_refuses_a_user_directory(tmp_path):
    from contactgen.api import api

    (tmp_path / "squeeze").mkdir()
    (tmp_path / "squeeze" / "squeeze.c").write_text("/* mine */\n")
    with pytest.raises(api.OutputError, match="force=True"):
        api.generate(SQUEEZE, tmp_path)
    assert (tmp_path / "squeeze" / "squeeze.c").read_text() == "/* mine */\n"
    assert api.generate(SQUEEZE, tmp_path / "fresh") == tmp_path / "fresh" / "squeeze"
    assert api.generate(SQUEEZE, tmp_path / "fresh") == tmp_path / "fresh" / "squeeze"  # again: ours


# -- contactgen runtime -o DIR ------------------------------------------------------------------


def test_runtime_never_overwrites_a_user_file(tmp_path):
    fw = tmp_path / "fw"
    fw.mkdir()
    (fw / "cc_phase.h").write_text("/* the user's own header */\n")
    (fw / "main.c").write_text("int main(void) { return 0; }\n")
    before = tree(fw)
    r = run(["runtime", "-o", "fw"], tmp_path)
    assert r.returncode == 2
    line = one_error_line(r)
    assert "fw" in line and "cc_phase.h" in line and "--force" in line, line
    assert tree(fw) == before
    r = run(["runtime", "-q", "--force", "-o", "fw"], tmp_path)
    assert r.returncode == 0, r.stderr
    assert (fw / "cc_phase.h").read_bytes() == (ROOT / "runtime" / "cc_phase.h").read_bytes()
    assert (fw / "main.c").read_text() == "int main(void) { return 0; }\n"


def test_runtime_overwrites_its_own_unchanged_files_only(tmp_path):
    assert run(["runtime", "-q", "-o", "fw"], tmp_path).returncode == 0
    fw = tmp_path / "fw"
    (fw / "main.c").write_text("/* mine */\n")
    listed = {
        ln[66:]: ln[:64]
        for ln in (fw / ".contactgen-runtime-manifest").read_text().splitlines()
        if not ln.startswith("#")
    }
    assert sorted(listed) == sorted(p.name for p in (ROOT / "runtime").glob("cc_*.[ch]"))
    for name, h in listed.items():
        assert hashlib.sha256((fw / name).read_bytes()).hexdigest() == h
    assert run(["runtime", "-q", "-o", "fw"], tmp_path).returncode == 0  # ours, unchanged: again
    with open(fw / "cc_scene.c", "a") as fh:
        fh.write("/* patched */\n")
    before = tree(fw)
    r = run(["runtime", "-q", "-o", "fw"], tmp_path)
    assert r.returncode == 2 and "cc_scene.c" in one_error_line(r)
    assert tree(fw) == before


def test_runtime_keeps_a_file_that_appears_between_check_and_swap(tmp_path, monkeypatch):
    fw = tmp_path / "fw"
    output.copy_into(fw, {"cc_x.h": b"ours 1", "cc_y.c": b"ours 1"})

    def hook(dst):
        if dst.name == "cc_y.c":
            dst.write_text("edited meanwhile")

    monkeypatch.setattr(output, "before_swap", hook)
    warnings = []
    output.copy_into(fw, {"cc_x.h": b"ours 2", "cc_y.c": b"ours 2"}, warn=warnings.append)
    assert (fw / "cc_y.c").read_bytes() == b"ours 2"
    assert (fw / "cc_y.c.kept").read_text() == "edited meanwhile"
    assert len(warnings) == 1 and "cc_y.c.kept" in warnings[0]
    assert not [p.name for p in fw.iterdir() if ".tmp-" in p.name]
