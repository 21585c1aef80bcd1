"""The controllers of a rollout (docs/simulation.md, "The controller"): a control law takes a
Measurement (sensing.py) and returns a Command; it never sees MjData.  Its model of the world
is the nominal one (the plan's parameters): its own MuJoCo model for the arm's dynamics, the
nominal Geometry for the rigid model's forces and the contacts' deflection."""

from dataclasses import dataclass

import numpy as np

from .compliance import deflected_commands, _smooth
from .rigid import rigid_contact_forces
from .sensing import Measurement


@dataclass
class Controller:
    """The controller the rollout uses (docs/simulation.md, "The controller").

    kind "open": the plan's commands by time, q_ref(t), q_ref_dot(t), zero-order
    hold at the control period (open loop).

    kind "phase": time-scaling feedback.  The commands are indexed by a plan time
    tau that the controller advances from the object's measured s: every control
    period, the block's lead over the plan in time, e = (s - s_plan(tau)) /
    s_dot_plan(tau) (0 where |s_dot_plan| < speed_floor, e.g. at a turnaround),
    sets the rate dtau/dt = clip(1 + e / time_constant, rate_min, rate_max); the
    servo gets q_r(tau) and q_r_dot(tau) dtau/dt.  When the block lags, the
    arm's motion waits for it instead of running on; when it runs ahead, the arm
    catches up.  The rollout then ends when tau reaches the plan's end (or at
    max_stretch times its duration), and the hold follows.
    """

    kind: str = "open"
    time_constant: float = 0.05  # s
    rate_min: float = 0.0
    rate_max: float = 2.0
    speed_floor: float = 0.05  # rad/s (or m/s)
    max_stretch: float = 3.0
    # feed-forward joint forces from the rigid model (either kind): J^T f for the force f
    # on the object at each robot contact (rigid_contact_forces at the plan's s, s_dot, s''),
    # plus the arm's own M(q) q_r_ddot; added to the servo's output (MuJoCo qfrc_applied)
    feedforward: bool = False
    # the feed-forward's forces chosen within the plan's margins: {"f_min": {contact: N},
    # "delta": {contact: rad}} (rigid_contact_forces); where no force is (the state off the
    # plan's), without them.  None: the scene's cones
    ff_margins: dict = None
    # phase: the time-scaling acts from this plan time on (before it the plan's own clock)
    phase_from: float = 0.0
    # deflection-aware commands (docs/simulation.md, "Deflection-aware commands"): the arm's
    # position references put each fingertip on the object's material point of its contact on
    # the pose the compliant contacts give the object under the planned forces (those of the
    # feed-forward's LP, within ff_margins), pressed in by its own contact's depth
    # (deflected_commands; contact_depth: MuJoCo's soft-contact statics)
    deflection: bool = False
    # the deflection's correction of the references smoothed over this time (s; a zero-phase
    # first-order filter, forward and backward in plan time): the planned forces jump (the
    # brake, the rest), the contacts' depths cannot; its rate is added to the velocity reference
    deflection_smooth: float = 0.02
    deflection_rate: bool = True  # the correction's rate added to the velocity reference
    # kind "c": the C tracking controller (ctrack.CTrack: the compiled scene, its nominal
    # parameters, mode and cc_track_config fields); time_constant, rate_min, rate_max and
    # speed_floor above are its rate law's unless c.config sets them
    c: object = None


KINDS = ("open", "phase", "c")


def tracking_controller(ff_margins=None, time_constant=0.05, rate_min=0.5, c=None):
    """The controller that plays fig4 across the neighbourhood (docs/simulation.md, "The
    tracking controller"): the time-scaling feedback over the whole plan, its clock never
    slower than rate_min (so it cannot stop while the object lags), the deflection-aware
    references and the feed-forward, its forces within the plan's margins ff_margins. With c (a
    ctrack.CTrack), the clock is the C controller's (kind "c"), the code a firmware runs."""
    return Controller(
        "phase" if c is None else "c",
        time_constant=time_constant,
        rate_min=rate_min,
        feedforward=True,
        ff_margins=ff_margins,
        deflection=True,
        c=c,
    )


@dataclass
class Command:
    """What a control law sends the servos: the position reference q, the velocity reference
    qd * rate (qd None: the position alone), joint forces tau_ff added to the servos' (None:
    those in force stay), at the plan time plan_time; holding: past the plan's end."""

    q: np.ndarray
    qd: np.ndarray = None
    rate: float = 1.0
    tau_ff: np.ndarray = None
    plan_time: float = 0.0
    holding: bool = False


class _References:
    """The plan's commands as the controller plays them: q_r, q_r_dot (deflection-aware where
    the controller asks), q_r_ddot, s and s_dot at the plan's times, linear between samples."""

    def __init__(self, plan, period):
        self.t = np.asarray(plan.t, float)
        self.s = np.asarray(plan.s, float)
        self.sd = np.asarray(plan.sd, float)
        self.sdd = np.asarray(plan.sdd, float)
        self.q_r = np.atleast_2d(np.asarray(plan.q_r, float))
        self.qd_r = np.atleast_2d(np.asarray(plan.q_r_dot, float))
        self.qdd_r = np.atleast_2d(np.asarray(plan.q_r_ddot, float))
        self.period = period
        self.T_end = float(self.t[-1])

    def rows(self, A, x):
        """rows of A (samples x joints) at plan time x, linear between samples"""
        n = len(self.t)
        u = min(max(x / self.period, 0.0), n - 1.0)
        i = min(int(u), n - 2) if n > 1 else 0
        w = u - i
        return A[i] if n == 1 else (1 - w) * A[i] + w * A[i + 1]


def _planned_forces(ctl, G, ref):
    """per plan sample, the rigid model's forces on the object (within the controller's margins
    where they exist)"""
    fm = dict(ctl.ff_margins or {})

    def ff_forces(i):
        f, res = rigid_contact_forces(
            G, ref.s[i], ref.sd[i], ref.sdd[i], f_min=fm.get("f_min"), delta=fm.get("delta", 0.0)
        )
        if res > 0 and fm:
            f, res = rigid_contact_forces(G, ref.s[i], ref.sd[i], ref.sdd[i])
        return f

    return [ff_forces(i) for i in range(len(ref.t))]


def _deflect(ctl, model, st, ref, ffs):
    """the references for the contacts' deflection under the planned forces (positions; their
    smoothed correction's rate added to the velocity references where the controller asks)"""
    q_def, _ = deflected_commands(
        model.geometry,
        ref.s,
        ref.q_r,
        ffs,
        {c["name"]: c["a_hat"] for c in model.contacts},
        st,
        sd_pl=ref.sd,
        sdd_pl=ref.sdd,
    )
    corr = _smooth(q_def - ref.q_r, ref.period, ctl.deflection_smooth)
    ref.q_r = ref.q_r + corr
    if ctl.deflection_rate:
        ref.qd_r = ref.qd_r + np.gradient(corr, ref.period, axis=0)


class Feedforward:
    """Joint forces from the rigid model: J^T f at each robot contact (f: the planned force on
    the object) plus the arm's M_rr q_r_ddot, at the measured joint positions, from the
    controller's own MuJoCo data of the nominal model; clipped to the servos' limits."""

    def __init__(self, model, st, ref, ffs):
        import mujoco

        M, G = model.model, model.geometry
        self.M, self.ref = M, ref
        self.d = mujoco.MjData(M)
        self.qadr_r = [M.jnt_qposadr[j] for j in model.arm_joints]
        self.vadr_r = [M.jnt_dofadr[j] for j in model.arm_joints]
        robot_c = [c for c in model.contacts if c["point_body"] not in ("object", "environment")]
        self.ff = {c["name"]: np.array([f[c["name"]] for f in ffs]) for c in robot_c}
        hold_f = rigid_contact_forces(G, ref.s[-1], 0.0, 0.0)[0]
        self.ff_hold = {c["name"]: hold_f[c["name"]] for c in robot_c}
        self.jacp = np.zeros((3, M.nv))
        self.Mfull = np.zeros((M.nv, M.nv))
        self.lim = np.array(
            [
                st.force_limit if M.jnt_type[j] == mujoco.mjtJoint.mjJNT_SLIDE else st.torque_limit
                for j in model.arm_joints
            ]
        )
        self.tip = {
            c["name"]: (int(M.geom_bodyid[c["g1"]]), G.arm_points[c["point_body"]][c["point"]]) for c in robot_c
        }

    def __call__(self, q_r, x):
        """joint forces at the arm's joint positions q_r and plan time x (None: the hold at the
        goal, at rest, s'' = 0, sticking contacts)"""
        import mujoco

        M, d, ref = self.M, self.d, self.ref
        d.qpos[self.qadr_r] = q_r
        mujoco.mj_kinematics(M, d)
        mujoco.mj_comPos(M, d)
        mujoco.mj_makeM(M, d)
        mujoco.mj_fullM(M, d, self.Mfull)
        vadr_r = self.vadr_r
        tau_ff = self.Mfull[np.ix_(vadr_r, vadr_r)] @ (ref.rows(ref.qdd_r, x) if x is not None else 0 * ref.qdd_r[-1])
        for name, F in self.ff.items() if x is not None else self.ff_hold.items():
            bid, pl_local = self.tip[name]
            X = d.xmat[bid]
            ox, oy, co, si = float(d.xpos[bid, 0]), float(d.xpos[bid, 2]), float(X[0]), float(X[6])
            pw = np.array([ox + co * pl_local[0] - si * pl_local[1], 0.0, oy + si * pl_local[0] + co * pl_local[1]])
            mujoco.mj_jac(M, d, self.jacp, None, pw, bid)
            f = ref.rows(F, x) if x is not None else F
            tau_ff = tau_ff + self.jacp[0, vadr_r] * f[0] + self.jacp[2, vadr_r] * f[1]
        return np.clip(tau_ff, -self.lim, self.lim)


class ControlLaw:
    """Measurement in, Command out.  ends_on_hold: the rollout ends settings.hold after the
    first holding command (else at the plan's end plus the hold); stretch: the longest rollout
    in plan durations."""

    ends_on_hold = False
    stretch = 1.0

    def __init__(self, ref, feedforward=None):
        self.ref, self.feedforward = ref, feedforward

    def command(self, m: Measurement) -> Command:
        raise NotImplementedError

    def hold(self, m: Measurement) -> Command:
        """past the plan's end: its last position, the feed-forward of the hold"""
        ref = self.ref
        tau_ff = self.feedforward(m.q_r, None) if self.feedforward is not None else None
        return Command(ref.q_r[-1], None, 1.0, tau_ff, ref.T_end, holding=True)


class OpenLoop(ControlLaw):
    """the plan's commands by time, zero-order hold at the plan's period"""

    def command(self, m):
        ref = self.ref
        k = int(m.t / ref.period + 1e-9)
        if k >= len(ref.t) - 1:
            return self.hold(m)
        tau_ff = self.feedforward(m.q_r, ref.t[k]) if self.feedforward is not None else None
        return Command(ref.q_r[k], ref.qd_r[k], 1.0, tau_ff, ref.t[k])


class PhaseLaw(ControlLaw):
    """time-scaling feedback (Controller's kind "phase"): the plan's clock tau advanced from the
    measured s every tick of dt_ctrl"""

    ends_on_hold = True

    def __init__(self, ref, ctl, dt_ctrl, feedforward=None):
        super().__init__(ref, feedforward)
        self.ctl, self.dt_ctrl, self.tau = ctl, dt_ctrl, 0.0
        self.stretch = ctl.max_stretch

    def command(self, m):
        ref, ctl, tau = self.ref, self.ctl, self.tau
        if tau >= ref.T_end:
            return self.hold(m)
        s_ref, sd_ref = float(np.interp(tau, ref.t, ref.s)), float(np.interp(tau, ref.t, ref.sd))
        lead = (m.s - s_ref) / sd_ref if abs(sd_ref) >= ctl.speed_floor and tau >= ctl.phase_from else 0.0
        rate = min(max(1.0 + lead / ctl.time_constant, ctl.rate_min), ctl.rate_max)
        self.tau = min(tau + rate * self.dt_ctrl, ref.T_end)
        tau_ff = self.feedforward(m.q_r, tau) if self.feedforward is not None else None
        return Command(ref.rows(ref.q_r, tau), ref.rows(ref.qd_r, tau), rate, tau_ff, tau)


def prepare_references(ctl, plan, model, st, period):
    """(references, the plain q_r, the feed-forward or None) of plan for Controller ctl on the
    controller's (nominal) Model: the rigid model's planned forces, the deflection-aware
    references, the feed-forward as asked"""
    ref = _References(plan, period)
    plain_q = ref.q_r.copy()
    ffs = _planned_forces(ctl, model.geometry, ref) if ctl.feedforward or ctl.deflection else None
    if ctl.deflection:
        _deflect(ctl, model, st, ref, ffs)
    ff = Feedforward(model, st, ref, ffs) if ctl.feedforward else None
    return ref, plain_q, ff


def make_law(ctl, plan, model, st, period, dt_ctrl):
    """The control law of Controller ctl for plan, on the controller's (nominal) Model
    (prepare_references); kind "c" gets the same for the plans it replans."""
    if ctl.kind not in KINDS:
        raise ValueError(f"unknown controller kind {ctl.kind!r} ({', '.join(KINDS)})")
    ref, plain_q, ff = prepare_references(ctl, plan, model, st, period)
    if ctl.kind == "open":
        return OpenLoop(ref, ff)
    if ctl.kind == "c":
        from .ctrack import make_c_law

        return make_c_law(ctl, plan, ref, plain_q, dt_ctrl, ff, lambda p: prepare_references(ctl, p, model, st, period))
    return PhaseLaw(ref, ctl, dt_ctrl, ff)
