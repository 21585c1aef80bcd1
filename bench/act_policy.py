"""Issue 22, "degrades gracefully": the C tracker's response policy (cc_track_act_update) in the
rollout, on_violation report / stop / replan (docs/simulation.md, "When the controller acts"),
on fig4 (and fig3) in a handful of stretch-box worlds, engine setting 1. Results appended to
bench/results/act.jsonl (resumable: a job already there is not run again), the table printed.

    .venv/bin/python bench/act_policy.py                       # fig4_nominal and fig4_robust
    .venv/bin/python bench/act_policy.py --plans fig3_nominal
    .venv/bin/python bench/act_policy.py --summary             # the table only

The worlds: the acceptance's sensing (1 mrad noise, 2 ms latency told to the controller, 1 kHz)
alone, and with friction x0.7 or x1.3 at every contact, a 15 ms latency (the controller still
told 2 ms) or 5 mrad noise. The policy: act_ticks (default 20) consecutive ticks with OFF_PLAN,
MVC or UNCTRL (track_tol the C's default 0.05 rad unless --track-tol)."""

import argparse
import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "bench"))
import acceptance as A  # noqa: E402

OUT = ROOT / "bench" / "results" / "act.jsonl"
BASE = {"noise_s": 1e-3, "latency": 2e-3, "period": 1e-3, "seed": 7000}
WORLDS = {
    "sensing": {},
    "friction0.7": {"friction": 0.7},
    "friction1.3": {"friction": 1.3},
    "latency15ms": {"latency": 0.015},
    "noise5mrad": {"noise_s": 5e-3},
}
POLICIES = ("report", "stop", "replan")


def jobs(plans, ticks, tol):
    out = []
    for p in plans:
        case, desc, ff = A.PLANS[p]
        for w, dw in WORLDS.items():
            for pol in POLICIES:
                track = {"latency": A.LATENCY} | ({"track_tol": tol} if tol else {})
                out.append(
                    dict(
                        scene=A.SCENE,
                        case=case,
                        plan=dict(desc, period=A.PERIOD),
                        ff_margins=ff,
                        setting=1,
                        world=dict(BASE, **dw),
                        controller="c",
                        track=track,
                        record_every=8,
                        on_violation=pol,
                        act_ticks=ticks,
                        tag={"plan": p, "world": w},
                    )
                )
    return out


def key(job):
    return json.dumps({k: v for k, v in job.items() if k != "scene"}, sort_keys=True)


def run(todo):
    from contactgen.simulate.sweepjob import rollout_job

    done = {r["key"] for r in _records()}
    for job in todo:
        if key(job) in done:
            continue
        t0 = time.perf_counter()
        res = rollout_job(job)
        rec = {"key": key(job), "job": job, "result": res, "wall": time.perf_counter() - t0}
        with OUT.open("a") as f:
            f.write(json.dumps(rec) + "\n")
        print(_row(rec), flush=True)


def _records():
    return [json.loads(x) for x in OUT.read_text().splitlines()] if OUT.exists() else []


def _row(rec):
    j, r = rec["job"], rec["result"]
    verdict = "PASS" if r["passed"] else ("stopped: " + r["stopped"][1] if r["stopped"] else "FAIL")
    acts = (f"{len(r['replans'])} at " + ", ".join(f"{t:.3f}" for t in r["replans"])) if r["replans"] else "-"
    stop = f"{r['stopped'][0]:.3f}" if r["stopped"] else "-"
    return (
        f"| {j['tag']['plan']} | {j['tag']['world']} | {j['on_violation']} | {verdict} | {r['goal_error']:.3f} | "
        f"{r['slip_mm']:.1f} | {r['gap_mm']:.1f} | {acts} | {stop} | {r['replan_wall']:.1f} |"
    )


def summary(plans=None):
    print(
        "| plan | world | on_violation | verdict | goal error (rad) | slip (mm) | gap (mm) | replans (t, s) | "
        "stop (t, s) | replan wall (s) |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|")
    order = {w: i for i, w in enumerate(WORLDS)} | {p: i for i, p in enumerate(POLICIES)}
    recs = [r for r in _records() if plans is None or r["job"]["tag"]["plan"] in plans]
    recs.sort(key=lambda r: (r["job"]["tag"]["plan"], order[r["job"]["tag"]["world"]], order[r["job"]["on_violation"]]))
    for rec in recs:
        print(_row(rec))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--plans", nargs="+", default=["fig4_nominal", "fig4_robust"], choices=sorted(A.PLANS))
    ap.add_argument("--act-ticks", type=int, default=20)
    ap.add_argument("--track-tol", type=float, default=None)
    ap.add_argument("--summary", action="store_true")
    a = ap.parse_args()
    if not a.summary:
        run(jobs(a.plans, a.act_ticks, a.track_tol))
    summary(a.plans)


if __name__ == "__main__":
    main()
