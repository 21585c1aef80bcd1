"""Rollouts as sweep jobs (codegen/api/sweep.py): one JSON job is one rollout of a scene's case in
one world under one engine setting, its verdict a small dict.

    job = {"scene": "scenes/paper_pr.toml", "case": "fig4", "plan": {"mode": "consistent",
           "f_max": 100, "delta": {"C": 0.05}, "f_min": {"A": 3}, "period": 5e-4},
           "setting": 1, "world": {"friction": 1.1}, "controller": "c"}
    sweep.run(jobs, rollout_job, out="map.jsonl")

controller: "open" (the plan's commands by time), "phase" (the Python time-scaling feedback of
tracking_controller), "c" (the same with the C controller's clock, ctrack.CTrack; "on_violation":
"report" (default), "stop" or "replan", "act_ticks": the response policy's ticks, default 20). The plan is
made in the worker (cached there per plan description), from the scene's nominal parameters: the
world never reaches the plan or the controller."""

import json

from .controller import Controller, tracking_controller
from .ctrack import CTrack
from .plans import plan_case
from .rollout import rollout
from .settings import neighbourhood, label
from .world import World

_PLANS = {}  # (scene, case, plan description) -> (PlanArrays, info, compiled scene): per worker


def _plan(job):
    from ..api import api

    desc = dict(job.get("plan", {}))
    key = (job["scene"], job["case"], json.dumps(desc, sort_keys=True))
    if key not in _PLANS:
        period = desc.pop("period", 1e-3)
        plan, info = plan_case(job["scene"], job["case"], period=period, **desc)
        _PLANS[key] = (plan, info, api.build(job["scene"]))
    return _PLANS[key]


def _controller(job, info, lib):
    kind = job.get("controller", "c")
    ff = job.get("ff_margins")
    if kind == "open":
        return Controller("open")
    if kind == "phase":
        return tracking_controller(ff)
    if kind == "c":
        act = dict(on_violation=job.get("on_violation", "report"), act_ticks=int(job.get("act_ticks", 20)))
        return tracking_controller(
            ff, c=CTrack(lib, info["params"], info["mode"], job.get("track"), plan=info["api_plan"], **act)
        )
    raise ValueError(f"controller {kind!r}: open, phase or c")


def rollout_job(job):
    """One rollout of the job (module docstring): its verdict (passed, reasons, the largest slip
    and gap in mm, the plan clock's end against the plan's duration, the setting's label)."""
    import numpy as np

    plan, info, lib = _plan(job)
    st = neighbourhood()[int(job.get("setting", 1))]
    st.record_every = int(job.get("record_every", 4))
    world = World(**job.get("world", {}))
    r = rollout(job["scene"], plan, info["scene_params"], st, controller=_controller(job, info, lib), world=world)
    slip = max((float(np.abs(v).max()) for v in r.slip.values()), default=0.0)
    gap = max((float(np.abs(v).max()) for v in r.gap.values()), default=0.0)
    return {
        "passed": bool(r.passed),
        "reasons": [str(x) for x in r.reasons],
        "slip_mm": 1e3 * slip,
        "gap_mm": 1e3 * gap,
        "t_plan_end": float(r.t_plan_end),
        "duration": float(info["duration"]),
        "setting": label(st),
        "track_flags": track_flags(r.track),
        "goal_error": abs(float(r.final["s"]) - float(r.final["s_goal"])),
        "replans": [round(a["t"], 4) for a in r.actions if a["action"] == "replan"],
        "replan_wall": sum(a.get("replan_wall", 0.0) for a in r.actions),
        "stopped": None if r.stopped is None else [round(r.stopped["t"], 4), "/".join(r.stopped["flags"])],
    }


def track_flags(ticks):
    """What the C controller reported over a rollout's ticks ((time, status, flags, tau, rate) each):
    {flag name: [ticks that set it, the first one's time]}, and "status" for ticks not OK."""
    from ..api.track import FLAGS

    out = {}
    for t, status, flags, _, _ in ticks:
        names = [n for n, b in FLAGS.items() if flags & b] + (["status"] if status != 0 else [])
        for n in names:
            if n not in out:
                out[n] = [0, float(t)]
            out[n][0] += 1
    return out
