"""Controller kind "c": the rollout's clock is the C tracking controller (runtime/cc_track.c,
called through contactgen.Tracker), the code a firmware runs.

Each control tick the measurement (the noisy, delayed s and its timestamp) goes to cc_track_tick,
which filters it, predicts across the latency, advances the plan clock tau by its rate law,
clips s'' into the admissible set (and into the controllable-set table where one is given) and
gives the robot's command q_r, q_r_dot from the scene's C controls. What is added here is plan
data a firmware would store with its plan, indexed by the C's tau: the deflection-aware
correction of the references and the feed-forward joint forces (Controller.deflection,
.feedforward). A failing tick, or the C's safe hold, holds the last position."""

from dataclasses import dataclass

import numpy as np

from .controller import Command, ControlLaw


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


class CLaw(ControlLaw):
    """Measurement in, Command out, through cc_track_tick."""

    ends_on_hold = True

    def __init__(self, ref, plain_q, tracker, stretch, feedforward=None):
        super().__init__(ref, feedforward)
        self.plain_q, self.tracker, self.stretch = plain_q, tracker, stretch
        self.results = []  # (time, status, flags, tau, rate) per tick

    def command(self, m):
        r = self.tracker.tick(m.s, m.t_s, m.t)
        self.results.append((m.t, r.status, r.flags, r.tau, r.rate))
        if not r.ok or r.has("HOLD") or r.has("DONE"):
            return self.hold(m)
        tau, ref = float(r.tau), self.ref
        offset = ref.rows(ref.q_r, tau) - ref.rows(self.plain_q, tau)  # the deflection's, 0 without it
        tau_ff = self.feedforward(m.q_r, tau) if self.feedforward is not None else None
        return Command(np.asarray(r.q_r, float) + offset, np.asarray(r.q_r_dot, float), 1.0, tau_ff, tau)


def make_c_law(ctl, plan, ref, plain_q, dt_ctrl, feedforward):
    """The C law of Controller ctl (kind "c", ctl.c a CTrack) for plan's knots."""
    from ..api.track import Tracker, TrackConfig

    c = ctl.c
    if not isinstance(c, CTrack):
        raise ValueError("controller kind 'c' needs Controller.c = CTrack(scene, params, ...)")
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
    knots = np.column_stack(
        [np.asarray(plan.t, float), np.asarray(plan.s, float), np.asarray(plan.sd, float), np.asarray(plan.sdd, float)]
    )
    tracker = Tracker(c.scene, knots, params=dict(c.params), mode=c.mode, config=TrackConfig(**fields))
    return CLaw(ref, plain_q, tracker, ctl.max_stretch, feedforward)
