"""contactgen plot (issue 25 item 1): a saved plan drawn for every scene in scenes/ and a user's
scene, from the text the plan file keeps or --scene; outputs never overwrite a file unasked."""

import shutil

import numpy as np
import pytest
from PIL import Image

from contactgen.cli import plot

import test_cli_plan as T

from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def _plan(capsys, scene, out, cache, *extra):
    rc, text, err = T._run(capsys, "plan", scene, "-o", out, "--cache-dir", cache, "--dt", "2e-3", *extra)
    assert rc == 0, text + err


@pytest.mark.slow
@pytest.mark.parametrize("scene", T.SCENES, ids=[s.stem for s in T.SCENES])
def test_plot_every_scene(scene, tmp_path, capsys):
    cache = str(tmp_path / "cache")
    _plan(capsys, scene, tmp_path / "p.json", cache)
    rc, text, err = T._run(capsys, "plot", tmp_path / "p.json", "--cache-dir", cache, "--fps", "10")
    assert rc == 0, text + err
    for f in ("p_phase.png", "p_controls.png", "p.gif"):
        assert (tmp_path / f).stat().st_size > 1000 and f"wrote {tmp_path / f}" in text
    gif = Image.open(tmp_path / "p.gif")
    assert gif.n_frames >= 3


def test_plot_a_users_scene_and_its_frames_move(tmp_path, capsys):
    cache = str(tmp_path / "cache")
    scene = tmp_path / "cli_push.toml"
    scene.write_text(T.PUSH)
    _plan(capsys, scene, tmp_path / "push.json", cache)
    rc, text, err = T._run(
        capsys, "plot", tmp_path / "push.json", "--cache-dir", cache, "--fps", "10", "-o", tmp_path / "out" / "push"
    )
    assert rc == 2 and f"no directory {tmp_path / 'out'}" in err, err
    (tmp_path / "out").mkdir()
    rc, text, err = T._run(
        capsys, "plot", tmp_path / "push.json", "--cache-dir", cache, "--fps", "10", "-o", tmp_path / "out" / "push"
    )
    assert rc == 0, text + err
    gif = Image.open(tmp_path / "out" / "push.gif")
    first, last = np.asarray(gif.convert("RGB")), None
    gif.seek(gif.n_frames - 1)
    last = np.asarray(gif.convert("RGB"))
    assert np.mean(first != last) > 0.001, "the box and the finger move between the first and last frames"
    # the scene's C may be rebuilt from the kept text: the plan still loads (same name, precision)
    sc, plan = plot.scene_for(tmp_path / "push.json", cache_dir=str(tmp_path / "other-cache"))
    assert plan.duration > 0 and sc.name == "cli_push"


def test_plot_refuses_to_overwrite_and_names_a_missing_scene(tmp_path, capsys):
    cache = str(tmp_path / "cache")
    scene = tmp_path / "cli_push.toml"
    scene.write_text(T.PUSH)
    _plan(capsys, scene, tmp_path / "push.json", cache)
    (tmp_path / "push_phase.png").write_text("mine")
    rc, _, err = T._run(capsys, "plot", tmp_path / "push.json", "--cache-dir", cache, "--animation", "none")
    assert rc == 2 and "push_phase.png: exists" in err and (tmp_path / "push_phase.png").read_text() == "mine"
    rc, _, err = T._run(capsys, "plot", tmp_path / "push.json", "--cache-dir", cache, "--animation", "none", "--force")
    assert rc == 0 and (tmp_path / "push_phase.png").read_bytes()[:4] == b"\x89PNG"
    import json

    d = json.loads((tmp_path / "push.json").read_text())
    del d["scene"]["toml"]
    (tmp_path / "bare.json").write_text(json.dumps(d))
    rc, _, err = T._run(capsys, "plot", tmp_path / "bare.json", "--cache-dir", cache, "--animation", "none")
    assert rc == 2 and "does not hold its scene's text: give --scene" in err
    rc, _, err = T._run(
        capsys, "plot", tmp_path / "bare.json", "--cache-dir", cache, "--animation", "none", "--scene", scene
    )
    assert rc == 0, err
    if shutil.which("ffmpeg") is None:
        rc, _, err = T._run(
            capsys, "plot", tmp_path / "push.json", "--cache-dir", cache, "--animation", "mp4", "--force"
        )
        assert rc == 2 and "needs ffmpeg" in err
