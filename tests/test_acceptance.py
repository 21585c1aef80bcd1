"""bench/acceptance.py, the acceptance map of issue 22 item 5 (docs/acceptance.md): its worlds
are the box's corners and seeded interior worlds, and a tiny map (2 worlds, one setting) run
through the script on a 2-worker LocalCluster gives the same verdicts as the serial run."""

import importlib.util
import io
import json
from pathlib import Path

import pytest

from contactgen.api import sweep

ROOT = Path(__file__).resolve().parent.parent
_spec = importlib.util.spec_from_file_location("acceptance", ROOT / "bench" / "acceptance.py")
A = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(A)


def test_the_worlds_are_the_corners_and_seeded_interior_points():
    ws = A.worlds(n_interior=20)
    assert len(ws) == 2 ** len(A.AXES) + 20
    corners = {tuple(sweep.get(w, k) for k, _, _ in A.AXES) for n, w in ws if n.startswith("corner")}
    assert len(corners) == 2 ** len(A.AXES)  # every corner once
    for n, w in ws:
        for k, lo, hi in A.AXES:
            v = sweep.get(w, k)
            assert lo - 1e-12 <= v <= hi + 1e-12, (n, k, v)
            if n.startswith("corner"):
                assert v in (round(lo, 12), round(hi, 12)), (n, k, v)
        assert (w["noise_s"], w["latency"], w["period"]) == (1e-3, 2e-3, 1e-3)
    assert len({w["seed"] for _, w in ws}) == len(ws)  # each world its own noise seed
    assert A.worlds(20) == ws and A.worlds(20, seed=23) != ws  # seeded
    js = A.jobs(["fig4_robust", "fig4_nominal"], [1, 5], corners=3, interior=2)
    assert len(js) == 2 * 2 * 5 and len({sweep.job_key(j) for j in js}) == 20
    assert js[0]["plan"]["robust"] == A.BOX and "robust" not in js[-1]["plan"]


def test_full_map_cost_is_stated():
    out = io.StringIO()
    assert A.main(["--dry-run", "--seconds", "10"], stdout=out) == 0
    n = len(A.PLANS) * 8 * (2 ** len(A.AXES) + 20)
    assert out.getvalue().startswith(f"{n} rollouts; at 10 s each {n * 10 / 3600:.1f} core-hours")


@pytest.mark.slow
def test_tiny_map_on_a_local_cluster_equals_the_serial_run(tmp_path):
    """fig3's robust plan, setting 1, 2 corners: 4 rollouts (measured 115 s on the shared machine)."""
    args = ["--plans", "fig3_robust", "--settings", "1", "--corners", "2", "--interior", "0"]
    runs = {}
    for name, workers in (("serial", "0"), ("dask", "2")):
        out = tmp_path / f"{name}.jsonl"
        assert A.main(args + ["--workers", workers, "--out", str(out)], stdout=io.StringIO()) == 0
        runs[name] = {r["key"]: r["result"] for r in map(json.loads, out.read_text().splitlines())}
        assert (tmp_path / f"{name}.png").read_bytes()[:4] == b"\x89PNG"
    assert len(runs["serial"]) == 2 and runs["serial"].keys() == runs["dask"].keys()
    for k, r in runs["serial"].items():
        assert "error" not in r, r
        d = runs["dask"][k]
        assert (r["passed"], r["reasons"], r["slip_mm"], r["gap_mm"]) == (
            d["passed"],
            d["reasons"],
            d["slip_mm"],
            d["gap_mm"],
        ), k
