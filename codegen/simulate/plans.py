"""Planning a scene's case through the Python API for a rollout (plan_case), resampling knots,
and the generated bounds' violation of a plan."""

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..scene import scene as scene_mod
from .retime import soft_brake, ramped_push


# ----------------------------------------------------------- planning a case
@dataclass
class PlanArrays:
    """A resampled plan: t, s, sd, sdd (m,) and q_r, q_r_dot, q_r_ddot (m, nq_r)."""

    t: np.ndarray
    s: np.ndarray
    sd: np.ndarray
    sdd: np.ndarray
    q_r: np.ndarray
    q_r_dot: np.ndarray
    q_r_ddot: np.ndarray

    @property
    def duration(self):
        return float(self.t[-1])


def plan_case(
    scene_file,
    case,
    mode="consistent",
    f_min=0.0,
    delta=0.0,
    sdd_margin=0.0,
    plan_params=None,
    dt=1e-3,
    period=1e-3,
    generated=None,
    f_max=0.0,
    brake_ramp=0.0,
    brake_sdd=math.inf,
    push_f0=0.0,
    push_ramp=0.05,
    robust=None,
    goal=None,
    speed=1.0,
):
    """Plan a case of the scene file (its name or index) through the Python API
    (codegen.api.api.build: generated and compiled once, cached; or api.load of the
    already generated directory `generated`) with the margins: f_min (N) on the
    margin_fmin_<contact> fields (a float: every contact with a robot; a dict contact
    -> N: those contacts, the environment's too, e.g. {"A": 3, "B": 3}), delta (rad) on
    margin_delta (a float: every contact's friction angle alpha_c - delta) or on
    margin_delta_<contact> (a dict contact -> rad, e.g. {"C": 0.05}: those contacts
    alone; the global margin_delta then stays 0 unless plan_params sets it),
    f_max (N) on margin_fmax (every contact's normal force at most
    f_max; 0 or inf: no cap), sdd_margin on cc_config.sdd_margin; plan_params change the
    planner's parameters only (e.g. {"Theta": 1}).  Resampled at period with the
    robot's commands.  Returns (PlanArrays, info): info has status, duration,
    switches, the planner's params and the physical params of the case (what
    rollout takes), and api_plan, the contactgen.Plan.  A plan that fails raises api.StatusError.

    Re-timing around the plan's rest, inside the generated bounds (docs/simulation.md,
    "The push's start"): brake_ramp (s) > 0, the retreat's brake with s'' rising over that
    time (and at most brake_sdd) to the same rest (soft_brake); push_f0 (N) > 0, the force
    cap ramped from push_f0 at the rest to f_max over push_ramp (rad) (ramped_push); both:
    the brake, then the ramped cap.  info then also has retime (the re-timing's t0, t1 and
    numbers), plan_duration, knots and the samples' bounds_violation (whole plan) and
    bounds_violation_retimed (on [t0, t1]).

    robust: an uncertainty box (Scene.robust's, docs/robust.md): the plan keeps the robust bounds
    of the box around the planner's parameters (margins included); goal: the goal's s instead of
    the case's (at rest); speed > 0: the resampled plan played that many times faster (t / speed,
    s_dot x speed, s'' x speed^2; a negative control: it leaves the bounds)."""
    scene_file = Path(scene_file)
    sc, names, index = _which_case(scene_file, case)
    lib = _library(scene_file, generated)
    c, physical = lib.case(index), lib.param_dict(lib.case(index).params)
    p = _planner_params(lib, sc, scene_file, index, f_min, delta, f_max, plan_params)
    goal = c.goal if goal is None else float(goal)
    rb = None if robust is None else lib.robust(robust, params=p, mode=mode, scene_file=scene_file)
    pl = lib.plan(c.start, goal, dt=dt, mode=mode, params=p, sdd_margin=float(sdd_margin), robust=rb)
    info = _info(pl, names[index], mode, lib.param_dict(p), physical)
    if brake_ramp or push_f0:  # re-timed around the rest (docs/simulation.md, "The push's start")
        return _retimed(lib, p, mode, pl, goal, info, dt, period, brake_ramp, brake_sdd, push_f0, push_ramp)
    return faster(_arrays(pl.resample(period)), info, speed)


def _arrays(r):
    return PlanArrays(r.t, r.s, r.s_dot, r.s_ddot, r.q_r, r.q_r_dot, r.q_r_ddot)


def _library(scene_file, generated):
    """The compiled scene (api.build: cached), or api.load of the already generated directory."""
    from ..api import api

    return api.load(generated) if generated else api.build(scene_file)


def _which_case(scene_file, case):
    """The scene, its cases' names and the index of `case` (a name or an index)."""
    sc = scene_mod.load(scene_file)
    names = [c.name for c in sc.cases]
    return sc, names, _case_index(scene_file, names, case)


def _info(pl, case, mode, params, physical):
    """What rollout takes of a plan: its status, duration, switches and parameters."""
    info = dict(status=pl.status, duration=pl.duration, case=case, mode=mode)
    info.update(switches=[(w.name, w.t, w.s, w.s_dot) for w in pl.switches], params=params)
    info.update(scene_params=physical)
    info["api_plan"] = pl  # the contactgen.Plan itself (a replan warm-starts on it)
    return info


def _planner_params(lib, sc, scene_file, index, f_min, delta, f_max, plan_params):
    """The planner's parameters of case `index`: its own, with the margins and plan_params set."""
    p = lib.case(index).params
    _set_force_margins(lib, sc, scene_file, p, f_min)
    _set_friction_margins(lib, scene_file, p, delta)
    if f_max:
        setattr(p, scene_mod.MARGIN_PREFIX + "fmax", float(f_max))
    for k, v in (plan_params or {}).items():
        if k not in lib.param_names:
            raise ValueError(f"{scene_file.name}: no parameter {k!r}")
        setattr(p, k, float(v))
    return p


def faster(plan, info, speed):
    """plan played speed times faster (the same path; speed 1: plan itself); info's duration too"""
    speed = float(speed)
    if not (math.isfinite(speed) and speed > 0):
        raise ValueError(f"speed {speed!r}: a finite number > 0 is needed")
    if speed == 1.0:
        return plan, info
    k, k2 = speed, speed * speed
    info["duration"] = info["duration"] / k
    info["speed"] = speed
    return PlanArrays(
        plan.t / k, plan.s, plan.sd * k, plan.sdd * k2, plan.q_r, plan.q_r_dot * k, plan.q_r_ddot * k2
    ), info


def _case_index(scene_file, names, case):
    """the index of a case given by its name or index (a ValueError naming the scene file)"""
    if isinstance(case, str) and not case.isdigit():
        if case not in names:
            raise ValueError(f"{scene_file.name}: no case {case!r} (cases: {', '.join(names) or 'none'})")
        return names.index(case)
    index = int(case)
    if not 0 <= index < len(names):
        raise ValueError(f"{scene_file.name}: no case {index} ({len(names)} cases)")
    return index


def _set_force_margins(lib, sc, scene_file, p, f_min):
    """margin_fmin_<contact>: a float at every contact with a robot (the fingertip); a dict at
    any contact (e.g. {"A": 3, "B": 3})"""
    fm_fields = [k for k in lib.param_names if k.startswith(scene_mod.MARGIN_PREFIX + "fmin_")]
    arm_names = {a.name for a in sc.arms}
    robot = [c.name for c in sc.contacts if c.point_body in arm_names or c.edge_body in arm_names]
    fm = f_min if isinstance(f_min, dict) else {name: f_min for name in robot}
    for name, v in fm.items():
        field_name = scene_mod.MARGIN_PREFIX + "fmin_" + name
        if field_name not in fm_fields:
            raise ValueError(
                f"{scene_file.name}: no robot contact {name!r} with a force margin "
                f"(fields: {', '.join(fm_fields) or 'none'})"
            )
        setattr(p, field_name, float(v))


def _set_friction_margins(lib, scene_file, p, delta):
    """margin_delta (a float) or margin_delta_<contact> (a dict contact -> rad)"""
    if isinstance(delta, dict):
        dc_prefix = scene_mod.MARGIN_PREFIX + "delta_"
        dc_fields = [k for k in lib.param_names if k.startswith(dc_prefix)]
        for name, v in delta.items():
            if dc_prefix + name not in dc_fields:
                raise ValueError(
                    f"{scene_file.name}: no contact {name!r} with a friction margin "
                    f"(fields: {', '.join(dc_fields) or 'none'})"
                )
            setattr(p, dc_prefix + name, float(v))
    elif delta:
        setattr(p, scene_mod.MARGIN_PREFIX + "delta", float(delta))


def _retimed(lib, p, mode, pl, goal, info, dt, period, brake_ramp, brake_sdd, push_f0, push_ramp):
    """plan_case's plan re-timed around its rest (soft_brake, then ramped_push), resampled"""
    rest = [(w.t, w.s) for w in pl.switches if w.name == "REST"]
    if not rest:
        raise ValueError("re-timing the push's start: the plan has no rest")
    knots = np.stack([pl.t, pl.s, pl.s_dot, pl.s_ddot], axis=1)
    ri = {}
    if brake_ramp:
        knots, ri = soft_brake(lib, p, mode, pl, float(brake_ramp), goal, dt=dt, sdd_cap=float(brake_sdd))
        rest = [(ri["rest_t"], ri["rest_s"])]
    if push_f0:
        knots, pi = ramped_push(lib, p, mode, knots, rest[0], float(push_f0), float(push_ramp), goal, dt=dt)
        ri = dict(pi, t0=ri.get("t0", pi["t0"]), brake=ri or None)
    out = resample_knots(lib, p, knots, period)
    viol = bounds_violation(lib, p, mode, out.s, out.sd, out.sdd)
    seg = (out.t >= ri["t0"]) & (out.t <= ri["t1"])
    info.update(
        retime=ri,
        duration=ri["duration"],
        plan_duration=pl.duration,
        knots=knots,
        bounds_violation=float(viol.max()),
        bounds_violation_retimed=float(viol[seg].max()),
    )
    return out, info


def resample_knots(lib, params, knots, period):
    """cc_resample of a knot array (t, s, sd, sdd) with the robot's commands: PlanArrays"""
    from ..api.api import _resample

    ffi, params = lib.ffi, lib._p(params)
    n = len(knots)
    traj = ffi.new("cc_knot[]", n)
    for i, (t, s, sd, sdd) in enumerate(knots):
        traj[i].t, traj[i].s, traj[i].sd, traj[i].sdd = float(t), float(s), float(sd), float(sdd)
    ctx = ffi.new(f"{lib.name}_cc_ctx *")
    ctx.p = params
    r = _resample(lib, traj, n, float(knots[-1, 0] - knots[0, 0]), period, ctx)
    return PlanArrays(r.t - r.t[0], r.s, r.s_dot, r.s_ddot, r.q_r, r.q_r_dot, r.q_r_ddot)


def bounds_violation(lib, p, mode, s, sd, sdd):
    """Per sample: how far s'' lies outside the generated bounds' admissible set at (s, s_dot)
    (0 inside; inf where the set is empty)"""
    b = lib.bounds(np.asarray(s, float), np.asarray(sd, float), mode=mode, params=p, check=False)
    K = b.lo.shape[-1]
    v = np.full(len(s), np.inf)
    for j in range(K):
        ok = b.n > j
        d = np.maximum(b.lo[:, j] - sdd, sdd - b.hi[:, j])
        v = np.where(ok, np.minimum(v, np.maximum(d, 0.0)), v)
    return v
