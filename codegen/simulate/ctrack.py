"""Controller kind "c": the rollout's clock is the C tracking controller (runtime/cc_track.c,
called through contactgen.Tracker), the code a firmware runs.

Each control tick the measurement (the noisy, delayed s and its timestamp) goes to cc_track_tick,
which filters it, predicts across the latency, advances the plan clock tau by its rate law,
clips s'' into the admissible set (and into the controllable-set table where one is given) and
gives the robot's command q_r, q_r_dot from the scene's C controls. What is added here is plan
data a firmware would store with its plan, indexed by the C's tau: the deflection-aware
correction of the references and the feed-forward joint forces (Controller.deflection,
.feedforward). A failing tick, or the C's safe hold, holds the last position.

The response to the C's flags (CTrack.on_violation; docs/simulation.md, "When the controller
acts"): "report" (default) records them and acts on nothing; "stop" and "replan" feed every tick
to the C response policy (cc_track_act_update: CTrack.act_ticks consecutive ticks with
OFF_PLAN, MVC or UNCTRL, or a failed tick) and, when it fires, either stop (the safe hold: the
last command held at rest; the verdict then says "stopped: <flags>") or replan with cc_replan
(Plan.replan) from the C's predicted state (s_hat, sd_hat) to the same goal, and continue on the
new plan: its references prepared as the first's, a new C tracker on it that keeps the filter
(cc_track_take_filter). A replan that fails, or one more than CTrack.max_replans, stops."""

import time
from dataclasses import dataclass

import numpy as np

from .controller import Command, ControlLaw
from .plans import PlanArrays

ON_VIOLATION = ("report", "stop", "replan")


@dataclass
class CTrack:
    """What the C controller is given: the compiled scene (a contactgen.Scene), the nominal
    parameters it assumes (a dict: the plan's), its sliding-direction mode, and cc_track_config
    fields over their defaults (contactgen.api.track.TrackConfig's names; the period is the
    rollout's control period)."""

    scene: object
    params: dict
    mode: str = "consistent"
    config: dict = None
    # the response to the C's flags: "report", "stop" or "replan" (module docstring)
    on_violation: str = "report"
    act_ticks: int = 20  # cc_track_act.ticks: consecutive violating ticks before acting
    max_replans: int = 5
    plan: object = None  # the contactgen.Plan the rollout's plan came from (replan warm-starts on it)

    def check(self):
        if self.on_violation not in ON_VIOLATION:
            raise ValueError(f"on_violation {self.on_violation!r}: one of {', '.join(ON_VIOLATION)}")
        if self.on_violation == "replan" and self.plan is None:
            raise ValueError("on_violation 'replan' needs CTrack.plan (the contactgen.Plan to replan from)")
        if isinstance(self.act_ticks, bool) or not isinstance(self.act_ticks, int) or self.act_ticks < 1:
            raise ValueError(f"act_ticks {self.act_ticks!r}: an integer >= 1")


class CLaw(ControlLaw):
    """Measurement in, Command out, through cc_track_tick (and the response policy)."""

    ends_on_hold = True

    def __init__(self, ref, plain_q, tracker, stretch, feedforward=None, respond=None):
        super().__init__(ref, feedforward)
        self.plain_q, self.tracker, self.stretch = plain_q, tracker, stretch
        self.results = []  # (time, status, flags, tau, rate) per tick
        self.respond = respond  # a _Response, or None (report)
        self.tau0 = 0.0  # the current plan's start on the rollout's plan clock (replans move it)
        self.last, self.stopped = None, None

    @property
    def actions(self):
        return [] if self.respond is None else self.respond.actions

    @property
    def plan_track(self):
        """(t, s) of the plans tracked over the rollout's plan clock (the first, cut where the
        next begins, ...): what the records' plan time indexes"""
        if self.respond is not None and self.respond.track is not None:
            return self.respond.track
        return self.ref.t, self.ref.s

    def command(self, m):
        if self.stopped is not None:
            return self.stopped
        r = self.tracker.tick(m.s, m.t_s, m.t)
        self.results.append((m.t, r.status, r.flags, self.tau0 + r.tau, r.rate))
        cmd = self._command(m, r)
        fired = self.respond.policy.update(r) if self.respond is not None else ()
        if fired:
            cmd = self.respond.act(self, m, r, fired, cmd)
        if not cmd.holding:
            self.last = cmd  # what was sent: a stop holds it
        return cmd

    def _command(self, m, r):
        if not r.ok or r.has("HOLD") or r.has("DONE"):
            return self.hold(m)
        tau, ref = float(r.tau), self.ref
        offset = ref.rows(ref.q_r, tau) - ref.rows(self.plain_q, tau)  # the deflection's, 0 without it
        tau_ff = self.feedforward(m.q_r, tau) if self.feedforward is not None else None
        q, qd = np.asarray(r.q_r, float) + offset, np.asarray(r.q_r_dot, float)
        return Command(q, qd, 1.0, tau_ff, self.tau0 + tau)

    def hold(self, m):
        cmd = super().hold(m)
        cmd.plan_time = self.tau0 + cmd.plan_time
        return cmd

    def stop(self, m):
        """the safe hold: the last command's position at rest (its feed-forward kept), for good"""
        last = self.last or super().hold(m)
        self.stopped = Command(last.q, None, 1.0, last.tau_ff, last.plan_time, holding=True)
        return self.stopped


class _Response:
    """What CLaw does when the C response policy fires: stop, or replan and swap plans."""

    def __init__(self, c, prepare, fields, period):
        from ..api.act import ActPolicy

        self.c, self.prepare, self.fields, self.period = c, prepare, fields, period
        self.policy = ActPolicy(c.scene, ticks=c.act_ticks)
        self.plans = [c.plan]  # the contactgen.Plans tracked, the first's first
        self.actions = []  # one dict per time the policy fired
        self.track = None  # the plan the rollout's records compare with: (t, s) over the plan clock

    def act(self, law, m, r, fired, cmd):
        names = tuple(n for n in fired if n != "ACT")
        a = dict(
            t=float(m.t), flags=list(names), s_hat=float(r.s_hat), sd_hat=float(r.sd_hat), tau=float(law.tau0 + r.tau)
        )
        self.actions.append(a)
        if self.c.on_violation == "replan" and len(self.plans) <= self.c.max_replans:
            t0 = time.perf_counter()
            new, why = self._replan(r)
            a["replan_wall"] = time.perf_counter() - t0  # s: what cc_replan cost (on the host)
            if new is not None:
                a.update(action="replan", duration=float(new.duration), replan=len(self.plans))
                self._swap(law, new, r)
                return cmd
            a.update(action="stop", why=why)
        else:
            a.update(action="stop", why="on_violation stop" if self.c.on_violation == "stop" else "too many replans")
        return law.stop(m)

    def _replan(self, r):
        """(the new contactgen.Plan, None) or (None, why not): warm on the last plan, else the first"""
        why = None
        for prev in dict.fromkeys([self.plans[-1], self.plans[0]]):
            try:
                new = prev.replan(float(r.s_hat), float(r.sd_hat), check=False)
            except ValueError as e:
                return None, str(e)
            if new.ok:
                return new, None
            why = f"replan failed: {new.message}"
        return None, why

    def _swap(self, law, new, r):
        """continue on plan new: its references, a tracker on it keeping the filter, the clock moved"""
        from ..api.track import Tracker

        smp = new.resample(self.period)
        arrays = PlanArrays(smp.t, smp.s, smp.s_dot, smp.s_ddot, smp.q_r, smp.q_r_dot, smp.q_r_ddot)
        ref, plain_q, ff = self.prepare(arrays)
        old = law.tracker
        tr = Tracker(self.c.scene, _knots(arrays), params=dict(self.c.params), mode=self.c.mode, config=old.config)
        tr.take_filter(old)
        t_old, s_old = self.track if self.track is not None else (law.ref.t, law.ref.s)
        tau0 = law.tau0 + float(r.tau)
        keep = t_old <= tau0
        self.track = (np.r_[t_old[keep], tau0 + ref.t], np.r_[s_old[keep], ref.s])
        law.ref, law.plain_q, law.feedforward, law.tracker, law.tau0 = ref, plain_q, ff, tr, tau0
        self.plans.append(new)


def _knots(plan):
    return np.column_stack(
        [np.asarray(plan.t, float), np.asarray(plan.s, float), np.asarray(plan.sd, float), np.asarray(plan.sdd, float)]
    )


def make_c_law(ctl, plan, ref, plain_q, dt_ctrl, feedforward, prepare=None):
    """The C law of Controller ctl (kind "c", ctl.c a CTrack) for plan's knots; prepare(plan
    arrays) gives the references of a replanned plan (controller.prepare_references)."""
    from ..api.track import Tracker, TrackConfig

    c = ctl.c
    if not isinstance(c, CTrack):
        raise ValueError("controller kind 'c' needs Controller.c = CTrack(scene, params, ...)")
    c.check()
    # the clip of s'' into the admissible set off by default: on a plan that rides its upper bound
    # it holds the clock back (up to 5 %) where the object runs ahead, and fig4 with margins then
    # fails setting 1 (8.0 mm of slip at C after the plan's end; clip off passes settings 1, 2, 5).
    # Its stall braking to the goal is fixed (docs/tracking.md, "Checks")
    fields = dict(
        time_constant=ctl.time_constant,
        rate_min=ctl.rate_min,
        rate_max=ctl.rate_max,
        speed_floor=ctl.speed_floor,
        clip=False,
    )
    fields.update(c.config or {})
    fields["period"] = dt_ctrl
    tracker = Tracker(c.scene, _knots(plan), params=dict(c.params), mode=c.mode, config=TrackConfig(**fields))
    period = float(ref.period)
    respond = None if c.on_violation == "report" else _Response(c, prepare, fields, period)
    return CLaw(ref, plain_q, tracker, ctl.max_stretch, feedforward, respond)
