"""A corpus of malformed scene files (tests/bad_scenes/): each gets an error naming the file,
the key and the problem, never a traceback. Each file's first line says what to expect:
`# expect: KEY | WORDS` (KEY may list alternatives separated by ' or ')."""

import subprocess
import sys
from pathlib import Path

import pytest

from codegen import cli
from codegen.errors import SceneError

ROOT = Path(__file__).resolve().parent.parent
CORPUS = sorted((ROOT / "tests" / "bad_scenes").glob("*.toml"))


def expectation(path):
    first = path.read_text().splitlines()[0]
    assert first.startswith("# expect:"), f"{path.name}: first line must be '# expect: KEY | WORDS'"
    key, words = first[len("# expect:"):].split("|", 1)
    return [k.strip() for k in key.split(" or ")], words.strip()


def test_the_corpus_has_at_least_25_files():
    assert len(CORPUS) >= 25


@pytest.mark.parametrize("path", CORPUS, ids=lambda p: p.stem)
def test_bad_scene_gets_an_error_naming_file_key_and_problem(path, tmp_path):
    keys, words = expectation(path)
    with pytest.raises(SceneError) as ei:
        cli.generate_scene(path, tmp_path)
    e = ei.value
    assert e.file == str(path)
    assert e.key in keys, f"{path.name}: key {e.key!r}, expected {keys}; message: {e.message}"
    assert words in e.message, f"{path.name}: expected {words!r} in: {e.message}"
    assert not list(tmp_path.rglob("*")), f"{path.name}: files were written despite the error"


@pytest.mark.slow
def test_the_command_line_never_shows_a_traceback_for_the_corpus(tmp_path):
    r = subprocess.run([sys.executable, "-c", """
import sys
from codegen import cli
bad = []
for f in sys.argv[1:]:
    rc = cli.main(["generate", f, "--out", sys.argv[0] if False else "%s"])
    if rc != 2:
        bad.append((f, rc))
print(bad)
sys.exit(1 if bad else 0)
""" % tmp_path] + [str(p) for p in CORPUS], cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "Traceback" not in r.stderr
    assert r.stderr.count("error: ") == len(CORPUS)
