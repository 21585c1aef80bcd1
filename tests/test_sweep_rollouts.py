"""contactgen sweep: MuJoCo rollouts as sweep jobs (codegen/simulate/sweepjob.py), the same
verdicts serially and on a 2-worker LocalCluster, resumable, and a map."""

import json
import os

import pytest

from contactgen.cli import cli
from contactgen.api import sweep

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BASE = {
    "scene": os.path.join(ROOT, "scenes", "paper_pr.toml"),
    "case": "fig3",
    "plan": {"mode": "paper"},
    "setting": 1,
    "controller": "c",
    "record_every": 8,
}


def test_grid_expansion_and_dotted_keys():
    jobs = sweep.expand({"base": BASE, "grid": {"world.friction": [0.8, 1.2], "setting": [1, 5]}})
    assert [(j["world"]["friction"], j["setting"]) for j in jobs] == [(0.8, 1), (0.8, 5), (1.2, 1), (1.2, 5)]
    assert sweep.get(jobs[0], "world.friction") == 0.8 and sweep.get(jobs[0], "world.mass") is None
    assert BASE.get("world") is None, "the base job is not changed"
    s = sweep.expand({"base": BASE, "samples": [{"world.mass": 0.9}, {"world.latency": 0.002}]})
    assert [j["world"] for j in s] == [{"mass": 0.9}, {"latency": 0.002}]
    for bad in (
        {"grid": {}},
        {"base": BASE, "grid": {"world.friction": []}},
        {"base": BASE, "samples": [1]},
        {"base": BASE, "grid": {"case.x": [1]}},
    ):
        with pytest.raises(sweep.SweepError):
            sweep.expand(bad)


def _run(capsys, *argv):
    try:
        rc = cli.main([str(a) for a in argv])
    except SystemExit as e:
        rc = e.code
    out, err = capsys.readouterr()
    return rc, out, err


def test_a_bad_spec_is_one_line(tmp_path, capsys):
    spec = tmp_path / "spec.json"
    spec.write_text("{")
    rc, _, err = _run(capsys, "sweep", spec, "-o", tmp_path / "m.jsonl")
    assert rc == 2 and "not JSON" in err
    spec.write_text(json.dumps({"base": BASE, "grid": {"world.friction": "x"}}))
    rc, _, err = _run(capsys, "sweep", spec, "-o", tmp_path / "m.jsonl")
    assert rc == 2 and "grid: each dotted key takes a non-empty list" in err
    spec.write_text(json.dumps([dict(BASE, controller="pid")]))
    rc, out, _ = _run(capsys, "sweep", spec, "-o", tmp_path / "m.jsonl", "--workers", "0")
    assert rc == 0 and "1 errors" in out
    rec = json.loads((tmp_path / "m.jsonl").read_text().splitlines()[0])
    assert rec["result"]["error"].startswith("ValueError: controller 'pid': open, phase or c")


@pytest.mark.slow
def test_rollouts_on_a_local_cluster_equal_the_serial_run(tmp_path, capsys):
    spec = tmp_path / "spec.json"
    spec.write_text(json.dumps({"base": BASE, "grid": {"world.friction": [0.8, 1.0], "world.latency": [0.0, 0.004]}}))
    rc, out, err = _run(
        capsys, "sweep", spec, "-o", tmp_path / "dask.jsonl", "--workers", "2", "--map", "world.friction,world.latency"
    )
    assert rc == 0, out + err
    assert "4 rollouts" in out and (tmp_path / "dask.png").read_bytes()[:4] == b"\x89PNG"
    rc, out, err = _run(capsys, "sweep", spec, "-o", tmp_path / "serial.jsonl", "--workers", "0")
    assert rc == 0, out + err
    a, b = sweep.load(tmp_path / "dask.jsonl"), sweep.load(tmp_path / "serial.jsonl")
    assert a.keys() == b.keys() and len(a) == 4
    for k in a:
        assert a[k]["result"] == b[k]["result"], a[k]["job"]
    # verdicts that mean something: the world's friction and latency change the rollout
    assert len({json.dumps(r["result"]["slip_mm"]) for r in a.values()}) == 4
    # resumed: nothing runs again, the file keeps its four records
    rc, out, _ = _run(capsys, "sweep", spec, "-o", tmp_path / "serial.jsonl", "--workers", "0")
    assert rc == 0 and len((tmp_path / "serial.jsonl").read_text().splitlines()) == 4
