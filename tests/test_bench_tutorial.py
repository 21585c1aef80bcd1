"""bench/bench_tutorial.py follows the tutorial's own commands (docs/tutorial.md), read from the
page, not copies of them: if the tutorial's own-scene sections change, the measurement changes
with them, and if they lose a step the measurement needs, this fails. The measurement itself
(clone, make venv, check, plan, plot: about 95 s) is run by hand: `python bench/bench_tutorial.py`."""

import importlib.util
import os
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def _bench():
    spec = importlib.util.spec_from_file_location("bench_tutorial", ROOT / "bench" / "bench_tutorial.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_the_steps_are_the_tutorials_scene_check_plan_and_plot(tmp_path):
    bench = _bench()
    steps = bench.tutorial_steps(ROOT, tmp_path, dict(os.environ))
    names = [n for n, _ in steps]
    assert names[0] == "write push.toml (section 3)"
    assert any(n.startswith("contactgen check push.toml") for n in names), names
    plot = [n for n in names if "contactgen plot" in n]
    assert plot and "contactgen plan push.toml" in plot[0], names
    steps[0][1]()  # writes the tutorial's scene: the block of section 3, as it is on the page
    text = (tmp_path / "push.toml").read_text()
    assert 'name = "push"' in text and text in (ROOT / "docs" / "tutorial.md").read_text()


def test_a_step_whose_output_differs_from_the_tutorial_fails(tmp_path):
    """The bench compares each command's output with the tutorial's: a wrong output is an error,
    not a time (a command that exits 0 with other output, here `echo`, in place of contactgen)."""
    import pytest

    bench = _bench()
    fake = tmp_path / "bin"
    fake.mkdir()
    (fake / "contactgen").write_text("#!/bin/sh\necho not what the tutorial shows\n")
    (fake / "contactgen").chmod(0o755)
    steps = bench.tutorial_steps(ROOT, tmp_path, dict(os.environ, PATH=f"{fake}{os.pathsep}{os.environ['PATH']}"))
    check = next(fn for n, fn in steps if n.startswith("contactgen check"))
    with pytest.raises(AssertionError, match="tutorial.md"):
        check()
