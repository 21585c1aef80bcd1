"""Sweeps on Dask distributed (codegen/api/sweep.py): the same verdicts serially and on a LocalCluster,
results appended as they come and resumed after a kill, errors as results, a map figure."""

import cmath
import json

import pytest

import sweep_jobs
from contactgen.api import sweep


def _jobs(n=12):
    return [
        {"stiffness": k, "damping": c, "noise": 0.5, "tol": 0.05, "seed": s}
        for k in (20.0, 80.0)
        for c in (0.5, 4.0, 12.0)
        for s in range(n // 6)
    ]


def _expected(job):
    """The oscillator's end point in closed form (no noise): x(2 s) of x'' + c x' + k x = 0 with
    x(0) = 1, x'(0) = 0 (w imaginary where overdamped); the verdict is then checked against it."""
    k, c = job["stiffness"], job["damping"]
    a = c / 2
    w = cmath.sqrt(k - a * a)
    return (cmath.exp(-a * 2.0) * (cmath.cos(w * 2.0) + a / w * cmath.sin(w * 2.0))).real


def test_serial_and_local_cluster_give_the_same_verdicts(tmp_path):
    jobs = _jobs()
    serial = sweep.run(jobs, sweep_jobs.oscillator, workers=0, progress=None)
    dist = sweep.run(jobs, sweep_jobs.oscillator, out=tmp_path / "map.jsonl", workers=2, progress=None)
    assert [r["key"] for r in serial] == [r["key"] for r in dist] == [sweep.job_key(j) for j in jobs]
    assert [r["result"]["passed"] for r in serial] == [r["result"]["passed"] for r in dist]
    assert [r["result"]["x_end"] for r in serial] == [r["result"]["x_end"] for r in dist]
    assert len({r["result"]["pid"] for r in dist}) == 2, "both workers ran jobs"
    # the physics is right (not a self-comparison): with small noise the end is near the closed form
    for r in serial:
        assert abs(r["result"]["x_end"] - _expected(r["job"])) < 0.05
    # and not vacuous: some pass, some fail
    verdicts = {r["result"]["passed"] for r in serial}
    assert verdicts == {True, False}
    lines = (tmp_path / "map.jsonl").read_text().splitlines()
    assert len(lines) == len(jobs) and all(json.loads(x)["key"] for x in lines)


def test_a_killed_sweep_resumes_without_running_done_jobs_again(tmp_path):
    jobs, out = _jobs(), tmp_path / "map.jsonl"
    first = sweep.run(jobs[:7], sweep_jobs.oscillator, out=out, workers=0, progress=None)
    with open(out, "a") as fh:
        fh.write('{"key": "torn')  # a kill in the middle of a record
    sweep_jobs.CALLS.clear()
    again = sweep.run(jobs, sweep_jobs.oscillator, out=out, workers=0, progress=None)
    assert sweep_jobs.CALLS == jobs[7:], "only the jobs not in the file ran"
    assert [r["result"] for r in again[:7]] == [r["result"] for r in first]
    assert len(sweep.load(out)) == len(jobs)


def test_the_same_job_twice_runs_once():
    job = _jobs()[0]
    sweep_jobs.CALLS.clear()
    recs = sweep.run([job, dict(job)], sweep_jobs.oscillator, workers=0, progress=None)
    assert len(sweep_jobs.CALLS) == 1 and len(recs) == 2 and recs[0] == recs[1]


@pytest.mark.parametrize("workers", [0, 2])
def test_an_exception_is_that_jobs_result(workers):
    recs = sweep.run([{"i": i} for i in range(4)], sweep_jobs.failing, workers=workers, progress=None)
    errors = [r["result"].get("error", "") for r in recs]
    assert errors[0] == errors[2] == ""
    assert errors[1].startswith("ValueError: world 1 cannot be built at sweep_jobs.py:")
    assert errors[3].startswith("ValueError: world 3 cannot be built")


@pytest.mark.parametrize(
    "jobs, why",
    [
        ({"a": 1}, "jobs must be a list"),
        ([1, 2], "a job is not a dict"),
        ([{"x": float("nan")}], "not plain JSON data"),
        ([{"x": object()}], "not plain JSON data"),
    ],
)
def test_bad_jobs_are_named(jobs, why):
    with pytest.raises(sweep.SweepError, match=why):
        sweep.run(jobs, sweep_jobs.oscillator, workers=0, progress=None)


def test_a_corrupt_results_file_is_named(tmp_path):
    out = tmp_path / "map.jsonl"
    out.write_text('not json\n{"key": "k", "job": {}, "result": {}}\n')
    with pytest.raises(sweep.SweepError, match=r"map.jsonl:1: not a sweep record"):
        sweep.run(_jobs(), sweep_jobs.oscillator, out=out, workers=0, progress=None)


def test_no_scheduler_is_named():
    with pytest.raises(sweep.SweepError, match="no Dask scheduler at tcp://127.0.0.1:9"):
        sweep.run(_jobs(), sweep_jobs.oscillator, address="tcp://127.0.0.1:9", progress=None, timeout=2)


def test_progress_and_the_map_figure(tmp_path, capsys):
    import io

    stream = io.StringIO()
    recs = sweep.run(_jobs(), sweep_jobs.oscillator, workers=0, progress=stream, every=0.0)
    text = stream.getvalue().splitlines()
    assert text[0].startswith("sweep: 1/12 done") and text[-1].startswith("sweep: 12/12 done")
    png = sweep.plot_map(recs, "stiffness", "damping", tmp_path / "map.png")
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
