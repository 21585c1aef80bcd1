"""Playing a plan on the MuJoCo model (rollout): the simulated world, the sensor, the control
law at its ticks, the servos, the records and the verdict."""

import math
import time
from dataclasses import dataclass, field, asdict
from pathlib import Path

import numpy as np

from ..scene import scene as scene_mod
from .controller import KINDS, Controller, make_law
from .judge import Criteria, judge
from .model import build_model
from .record import Recorder
from .sensing import Sensor
from .settings import Settings, neighbourhood
from .world import World


# ------------------------------------------------------------------- rollout
@dataclass
class Rollout:
    t: np.ndarray  # recorded times (s)
    s: np.ndarray  # the rollout's s(t)
    s_dot: np.ndarray
    s_plan: np.ndarray  # the plan's s at the same times (held at the goal after the end)
    q: np.ndarray  # (n, 3 + nq_r): object pose and arm joints
    q_ref: np.ndarray  # (n, nq_r) the servo's position reference
    gap: dict  # contact -> (n,) signed gap (m; > 0 separated, < 0 penetrating)
    slip: dict  # fixed contact -> (n,) tangential slip of the point along the edge (m)
    normal_force: dict  # contact -> (n,) normal force (N)
    tangent_force: dict  # contact -> (n,) |tangential force| (N)
    t_plan_end: float
    final: dict
    passed: bool
    reasons: list
    wall_time: float
    settings: dict
    criteria: dict
    contact_names: list = field(default_factory=list)
    # what the controller measured, per control tick (sensing.Sensor.records: t, t_s, s, s_true, t_q,
    # q_r, q_r_true) and what it commanded then (q, qd, rate, tau_ff, plan_time)
    measurements: dict = field(default_factory=dict)
    commands: dict = field(default_factory=dict)
    world: dict = field(default_factory=dict)
    # the C controller's ticks (kind "c": (time, status, flags, tau, rate) each; else empty)
    track: list = field(default_factory=list)
    # kind "c" with on_violation stop or replan: each time the response policy fired (t, flags,
    # s_hat, sd_hat, tau, action "stop" or "replan", and the new plan's duration or why it stopped)
    actions: list = field(default_factory=list)

    @property
    def replans(self):
        return sum(a["action"] == "replan" for a in self.actions)

    @property
    def stopped(self):
        return next((a for a in self.actions if a["action"] == "stop"), None)

    @property
    def real_time_factor(self):
        return float(self.t[-1]) / self.wall_time if self.wall_time > 0 else math.inf

    def summary(self):
        f = self.final
        lines = [
            f"{'PASS' if self.passed else 'FAIL'}: s_end = {f['s']:.4f} (goal {f['s_goal']:.4f}), "
            f"|s_dot| = {abs(f['s_dot']):.4f}, max |s - plan| = {f['max_track']:.4f}"
        ]
        for c in self.contact_names:
            g = self.gap[c]
            line = (
                f"  {c}: gap max {1e3 * g.max():+.2f} mm min {1e3 * g.min():+.2f} mm, "
                f"normal force max {self.normal_force[c].max():.2f} N"
            )
            if c in self.slip:
                line += f", slip max {1e3 * np.abs(self.slip[c]).max():.2f} mm"
            lines.append(line)
        for a in self.actions:
            what = f"replan {a['replan']}: {a['duration']:.4f} s" if a["action"] == "replan" else f"stop ({a['why']})"
            lines.append(
                f"  t = {a['t']:.3f} s: {'/'.join(a['flags'])} -> {what} from s_hat {a['s_hat']:.4f}, "
                f"sd_hat {a['sd_hat']:.4f}"
            )
        lines += ["  " + r for r in self.reasons]
        lines.append(
            f"  wall {self.wall_time:.3f} s for {self.t[-1]:.3f} s simulated "
            f"(real-time factor {self.real_time_factor:.1f})"
        )
        return "\n".join(lines)


def _as_scene(scene):
    if isinstance(scene, (str, Path)):
        return scene_mod.load(scene)
    return scene


class _Sim:
    """The simulated world: the true Model's MjData, the object's and the arm's addresses, the
    servos (a position servo with a velocity reference: ctrl = q + kv/kp * qd * rate)."""

    def __init__(self, model, plan, q_r0, qd_r0):
        import mujoco

        M, G = model.model, model.geometry
        self.M, self.d = M, mujoco.MjData(M)
        d = self.d
        s_pl = np.asarray(plan.s, float)
        dq0 = G.dq(s_pl[0]) * float(plan.sd[0])
        obj_j = [mujoco.mj_name2id(M, mujoco.mjtObj.mjOBJ_JOINT, n) for n in ("obj_x", "obj_y", "obj_theta")]
        self.qadr_o = [M.jnt_qposadr[j] for j in obj_j]
        self.vadr_o = [M.jnt_dofadr[j] for j in obj_j]
        self.qadr_r = [M.jnt_qposadr[j] for j in model.arm_joints]
        self.vadr_r = [M.jnt_dofadr[j] for j in model.arm_joints]
        d.qpos[self.qadr_o] = model.q0[:3]
        d.qvel[self.vadr_o] = dq0[:3]
        d.qpos[self.qadr_r] = q_r0
        d.qvel[self.vadr_r] = qd_r0
        self.ratio = model.arm_kv / model.arm_kp

    def apply(self, cmd):
        d = self.d
        if cmd.qd is None:
            d.ctrl[:] = cmd.q
        else:
            d.ctrl[:] = cmd.q + self.ratio * cmd.qd * cmd.rate
        if cmd.tau_ff is not None:
            d.qfrc_applied[self.vadr_r] = cmd.tau_ff


def _run(sim, law, sensor, rec, st, n_steps, tick_every, q_r0):
    """the physics steps with the control law at its ticks; returns when the hold began (None:
    the rollout ended before) and the commands"""
    import mujoco

    M, d = sim.M, sim.d
    q_ref, plan_time, t_done = q_r0.copy(), 0.0, None
    log = []
    mujoco.mj_forward(M, d)
    rec.record(q_ref, plan_time)
    for step in range(n_steps):
        sensor.sample(d)
        if step % tick_every == 0:
            cmd = law.command(sensor.measure(d.time))
            sim.apply(cmd)
            log.append(cmd)
            q_ref, plan_time = cmd.q, cmd.plan_time
            if cmd.holding and t_done is None:
                t_done = d.time
        if law.ends_on_hold and t_done is not None and d.time >= t_done + st.hold - 1e-9:
            break
        mujoco.mj_step(M, d)
        if (step + 1) % st.record_every == 0 or step == n_steps - 1:
            rec.record(q_ref, plan_time)
    return t_done, log


def _n_steps(law, st, T_end):
    """the most engine steps: the plan and the hold (a law that may stretch the plan's clock:
    its stretch times the plan)"""
    if law.ends_on_hold:
        return int(math.ceil((law.stretch * T_end + st.hold) / st.timestep - 1e-9))
    return int(math.ceil((T_end + st.hold) / st.timestep - 1e-9))


def _command_records(log, nq):
    """the commands as arrays (qd: nan where none; tau_ff: nan where the servos' stayed)"""
    nan = np.full(nq, np.nan)
    return dict(
        q=np.array([c.q for c in log]),
        qd=np.array([nan if c.qd is None else c.qd for c in log]),
        rate=np.array([c.rate for c in log]),
        plan_time=np.array([c.plan_time for c in log]),
        tau_ff=np.array([nan if c.tau_ff is None else c.tau_ff for c in log]),
    )


def _result(rec, sim, model, law, t_done, T_end, s_goal, st, cr, wall):
    """the Rollout of the records, judged"""
    G = model.geometry
    t = np.array(rec.t)
    Q = np.array(rec.q)
    V = np.array(rec.v)
    si = G.s_index
    s = Q[:, si]
    sdot = V[:, si]
    ref = law.ref
    # the plan at the same times: by time (open loop) or at the controller's plan time tau
    ref_t, ref_s = law.plan_track if hasattr(law, "plan_track") else (ref.t, ref.s)
    s_plan = np.interp(np.array(rec.tau) if law.ends_on_hold else t, ref_t, ref_s)
    if t_done is None:
        t_done = sim.d.time
    T_end = float(t_done) if law.ends_on_hold else T_end
    gap = {n: np.array(v) for n, v in rec.gaps.items()}
    slip = {n: np.array(v) for n, v in rec.slips.items()}
    fnd = {n: np.array(v) for n, v in rec.fn.items()}
    ftd = {n: np.array(v) for n, v in rec.ft.items()}
    final, reasons = judge(t, s, sdot, s_plan, Q, gap, slip, T_end, s_goal, cr)
    return Rollout(
        t,
        s,
        sdot,
        s_plan,
        Q,
        np.array(rec.ref),
        gap,
        slip,
        fnd,
        ftd,
        T_end,
        final,
        not reasons,
        reasons,
        wall,
        asdict(st),
        asdict(cr),
        rec.names,
    )


def rollout(
    scene, plan, params=None, settings=None, criteria=None, s_goal=None, model=None, controller=None, world=None
):
    """Play plan (attributes t, s, sd, sdd, q_r, q_r_dot, q_r_ddot: numpy arrays
    at a control period) on the MuJoCo model of scene with the physical
    parameter values params through the controller (Controller(), open loop in
    time, by default), hold the end for settings.hold, and judge it.

    world (a World; World() by default): how the simulated world differs from the model: the
    MuJoCo model is built from the world's values, the controller keeps the nominal model
    (model, or the one of params) and receives only measurements (sensing.Measurement)."""
    st = settings or Settings()
    ctl = controller or Controller()
    if ctl.kind not in KINDS:
        raise ValueError(f"unknown controller kind {ctl.kind!r} ({', '.join(KINDS)})")
    cr = criteria or Criteria()
    world = world or World()
    scene = _as_scene(scene)
    world.check(scene)
    t_pl = np.asarray(plan.t, float)
    q_r = np.atleast_2d(np.asarray(plan.q_r, float))
    qd_r = np.atleast_2d(np.asarray(plan.q_r_dot, float))
    s_pl = np.asarray(plan.s, float)
    if model is None:
        model = build_model(scene, params, s0=s_pl[0], q_r0=q_r[0], settings=st)
    true = (
        build_model(scene, model.geometry.values, s0=s_pl[0], q_r0=q_r[0], settings=st, world=world)
        if world.changes_model()
        else model
    )
    sim = _Sim(true, plan, q_r[0], qd_r[0])
    period = float(t_pl[1] - t_pl[0]) if len(t_pl) > 1 else st.timestep
    T_end = float(t_pl[-1])
    s_goal = float(s_pl[-1]) if s_goal is None else float(s_goal)
    rec = Recorder(true, sim.d, sim.qadr_o, sim.vadr_o, sim.qadr_r, sim.vadr_r)
    sensor = Sensor(
        sim.qadr_o[true.geometry.s_index],
        sim.qadr_r,
        latency=world.latency,
        jitter=world.jitter,
        noise_s=world.noise_s,
        noise_q=world.noise_q,
        seed=world.seed,
    )
    wall0 = time.perf_counter()  # the wall time includes the feed-forward's LPs
    ctl_period = period if world.period is None else float(world.period)
    steps_per_ctrl = max(1, int(round(ctl_period / st.timestep)))
    law = make_law(ctl, plan, model, st, period, steps_per_ctrl * st.timestep)
    n_steps = _n_steps(law, st, T_end)
    tick_every = steps_per_ctrl if ctl.kind in ("phase", "c") or world.period is not None else 1
    t_done, log = _run(sim, law, sensor, rec, st, n_steps, tick_every, q_r[0])
    wall = time.perf_counter() - wall0
    r = _result(rec, sim, true, law, t_done, T_end, s_goal, st, cr, wall)
    r.measurements, r.commands, r.world = sensor.records(), _command_records(log, q_r.shape[1]), asdict(world)
    r.track = list(getattr(law, "results", ()))
    _stopped_verdict(r, getattr(law, "actions", []))
    return r


def _stopped_verdict(r, actions):
    """the response policy's actions into the Rollout; a stop fails it, said first"""
    r.actions = list(actions)
    stop = r.stopped
    if stop is not None:
        r.reasons.insert(
            0, f"stopped: {'/'.join(stop['flags'])} at t = {stop['t']:.3f} s ({stop['why']}; the safe hold)"
        )
        r.passed = False


def sweep(scene, plan, params, controller=None, indices=None, base=None, record_every=2):
    """Rollouts of plan over the settings neighbourhood(base)[i], i in indices (all 8 by
    default), recording every record_every steps: yields (i, settings, Rollout, wall s)."""
    S = neighbourhood(base)
    for i in range(len(S)) if indices is None else indices:
        st = S[i]
        st.record_every = record_every
        t0 = time.perf_counter()
        r = rollout(scene, plan, params, st, controller=controller)
        yield i, st, r, time.perf_counter() - t0
