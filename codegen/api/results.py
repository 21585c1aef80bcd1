"""The Python API's results: Bounds, PathValues, Phase, Controls, Switch, Case, Samples and Plan
(a planned time-scaling, its resampling and evaluation)."""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple, Union

import numpy as np
from numpy.typing import ArrayLike, NDArray


from .native import PHASE_NAMES, SWITCH_NAMES, StatusError, status_name

if TYPE_CHECKING:
    from .api import Scene


# ---------------------------------------------------------------- results

#: parameters as every call takes them: None (the scene's defaults), a mapping of fields to
#: change (an unknown field is a KeyError naming it), or a struct from Scene.params()
Params = Union[None, Mapping[str, float], Any]
#: a start or goal: s (at rest) or (s, s_dot)
State = Union[float, Sequence[float]]


class Bounds(NamedTuple):
    """Admissible s'' per point: intervals [lo[..., k], hi[..., k]] for k < n (NaN beyond),
    status per point (OK, or INFEASIBLE with n = 0)."""

    lo: NDArray[Any]
    hi: NDArray[Any]
    n: NDArray[Any]
    status: NDArray[Any]

    @property
    def lower(self) -> NDArray[Any]:
        """least admissible s'' (NaN where empty)"""
        return _lower_upper(self)[0]

    @property
    def upper(self) -> NDArray[Any]:
        """greatest admissible s'' (NaN where empty)"""
        return _lower_upper(self)[1]


class PathValues(NamedTuple):
    """q(s), q'(s), q''(s), each of shape (..., NQ)."""

    q: NDArray[Any]
    dq: NDArray[Any]
    ddq: NDArray[Any]


class Phase(NamedTuple):
    """The phase terms u1, u2, u3 of Eqn 15, each of shape (..., NC)."""

    u1: NDArray[Any]
    u2: NDArray[Any]
    u3: NDArray[Any]


class Controls(NamedTuple):
    """The robot's joint commands, each of shape (..., NQ_R)."""

    q_r: NDArray[Any]
    q_r_dot: NDArray[Any]
    q_r_ddot: NDArray[Any]


class Switch(NamedTuple):
    """A switch point of a plan: its kind (the C value and its name), time and state."""

    kind: int
    name: str
    t: float
    s: float
    s_dot: float


class Case(NamedTuple):
    """A case of the scene file: its parameter struct, start and goal (s, s_dot)."""

    params: Any
    start: tuple[float, float]
    goal: tuple[float, float]


class Samples(NamedTuple):
    """A plan sampled at a fixed period; q_r and its derivatives of shape (samples, NQ_R), or None."""

    t: NDArray[Any]
    s: NDArray[Any]
    s_dot: NDArray[Any]
    s_ddot: NDArray[Any]
    q_r: NDArray[Any] | None
    q_r_dot: NDArray[Any] | None
    q_r_ddot: NDArray[Any] | None


def _lower_upper(b: Bounds) -> tuple[NDArray[Any], NDArray[Any]]:
    """The least and the greatest admissible s'' of a Bounds (NaN where empty)."""
    lo = b.lo[..., 0]
    k = np.clip(b.n - 1, 0, b.hi.shape[-1] - 1)
    hi = np.take_along_axis(b.hi, k[..., None], axis=-1)[..., 0]
    return lo, np.where(b.n > 0, hi, np.nan)


def _resample(sc, traj, n, duration, period, ctx):
    """cc_resample of the n knots traj (a cc_knot[] lasting duration), with the robot's
    commands through NAME_cc_controls on ctx (a NAME_cc_ctx *), or without them (ctx
    None): Samples (q_r, q_r_dot, q_r_ddot of shape (samples, NQ_R), or None)."""
    ffi, nr = sc.ffi, sc.sizes["NQ_R"]
    cap = int(np.floor(duration / float(period))) + 3 if period > 0 else 1
    smp = ffi.new("cc_knot[]", max(cap, 1))
    qr, dqr, ddqr = (ffi.new(f"{sc.real}[]", max(cap * nr, 1)) for _ in range(3))
    ns = ffi.new("int *")
    cf = sc.fn("cc_controls") if ctx is not None else ffi.NULL
    st = sc.lib.cc_resample(
        traj, n, period, cf, ctx if ctx is not None else ffi.NULL, nr, smp, qr, dqr, ddqr, max(cap, 1), ns
    )
    if st != 0:
        raise StatusError("cc_resample", st)
    m = ns[0]
    a = np.frombuffer(ffi.buffer(smp, m * ffi.sizeof("cc_knot")), dtype=sc.dtype).reshape(m, 4).copy()

    def arr(x):
        return np.frombuffer(ffi.buffer(x, m * nr * ffi.sizeof(sc.real)), dtype=sc.dtype).reshape(m, nr).copy()

    Q = (arr(qr), arr(dqr), arr(ddqr)) if ctx is not None else (None, None, None)
    return Samples(a[:, 0], a[:, 1], a[:, 2], a[:, 3], *Q)


class Plan:
    """A planned time-scaling: arrays t, s, s_dot, s_ddot (the knots), the switch
    points, and cc_result's fields (status, phase, duration, ...)."""

    def __init__(self, scene: Scene, traj: Any, n: int, res: Any, ctx_keep: Any) -> None:
        self._scene, self._traj, self._n, self._keep = scene, traj, n, ctx_keep
        self._res = res  # the cc_result (kept: cc_replan reads it as prev_res)
        ffi = scene.ffi
        a = np.frombuffer(ffi.buffer(traj, n * ffi.sizeof("cc_knot")), dtype=scene.dtype).reshape(n, 4).copy()
        self.t, self.s, self.s_dot, self.s_ddot = a[:, 0], a[:, 1], a[:, 2], a[:, 3]
        self.status, self.status_name = int(res.status), status_name(res.status)
        self.phase, self.phase_name = int(res.phase), PHASE_NAMES.get(int(res.phase), str(res.phase))
        self.cb_status = int(res.cb_status)
        self.fail_s, self.fail_sd = float(res.fail_s), float(res.fail_sd)
        self.duration = float(res.duration)
        self.n_knots = int(res.n_knots)
        self.direct_status = int(res.direct_status)
        self.retreat_candidates = int(res.retreat_candidates)
        self.retreat_last = int(res.retreat_last)
        self.mode: str | None = None  # the sliding-direction mode's name (set by Scene.plan)
        # (s, s_dot) planned from and to (set by Scene.plan)
        self.start: tuple[float, float] | None = None
        self.goal: tuple[float, float] | None = None
        # paper mode: (s_lo, s_hi) where it moves backward over a sliding contact
        self.backward_sliding: tuple[float, float] | None = None
        self.switches = [
            Switch(int(w.kind), SWITCH_NAMES.get(int(w.kind), str(w.kind)), float(w.t), float(w.s), float(w.sd))
            for w in (res.sw[i] for i in range(res.n_switch))
        ]

    @property
    def ok(self) -> bool:
        return self.status == 0

    @property
    def message(self) -> str:
        """One line: OK, or why the plan failed (an infeasible start or goal named as such)."""
        return "OK" if self.ok else f"{self.status_name}{_plan_detail(self)}"

    def __repr__(self) -> str:
        return (
            f"<Plan {self.status_name}: {self.n_knots} knots, duration {self.duration:.6g} s, "
            f"{len(self.switches)} switches>"
        )

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write the plan to a JSON file (codegen/api/planfile.py: format "contactgen-plan", version 1)."""
        from . import planfile

        return planfile.save(self, path)

    @staticmethod
    def load(path: str | os.PathLike[str], scene: Scene) -> Plan:
        """The plan saved at path, for scene (the Scene that planned it; PlanFileError otherwise)."""
        from . import planfile

        return planfile.load(path, scene)

    def resample(self, period: float, controls: bool = True) -> Samples:
        """Samples at t_k = k period up to the end (the last sample is the end point),
        with the robot's commands q_r, q_r_dot, q_r_ddot of shape (samples, NQ_R)."""
        if self.n_knots < 1:
            raise StatusError("cc_resample", 6, detail=": the plan has no knots")
        return _resample(self._scene, self._traj, self._n, self.duration, period, self._keep[0] if controls else None)

    def replan(self, s: float, s_dot: float = 0.0, check: bool = True) -> Plan:
        """A new plan from the measured state (s, s_dot) to this plan's goal, with its config,
        parameters, mode and bounds: cc_replan warm-started on this plan (codegen/api/replan.py).
        A non-finite s or s_dot or an s outside the domain is a ValueError naming it; a start above
        the max-velocity curve (or any failed plan) a StatusError naming the start."""
        from . import replan

        return replan.replan(self, s, s_dot, check)

    def at(self, t: ArrayLike) -> tuple[NDArray[Any], NDArray[Any], NDArray[Any]]:
        """(s, s_dot, s_ddot) at times t (cc_eval: cubic Hermite between knots)."""
        sc, ffi = self._scene, self._scene.ffi
        t = np.asarray(t, dtype=float)
        out = np.empty(t.shape + (3,), dtype=sc.dtype)
        k = ffi.new("cc_knot *")
        for i, ti in np.ndenumerate(t):
            st = sc.lib.cc_eval(self._traj, self._n, float(ti), k)
            if st != 0:
                raise StatusError("cc_eval", st, detail=f" at t = {ti!r}")
            out[i] = (k.s, k.sd, k.sdd)
        return out[..., 0], out[..., 1], out[..., 2]


def _plan_detail(plan):
    """What a failed plan's StatusError adds to the status: the empty set at an end named, else where it failed."""
    end = {"START_INFEASIBLE": "start", "GOAL_INFEASIBLE": "goal"}.get(plan.status_name)
    if end:
        return (
            f": the {end} (s={plan.fail_s!r}, s_dot={plan.fail_sd!r}) is infeasible: the admissible set of s'' is empty"
        )
    return (
        f" in phase {plan.phase_name} at s = {plan.fail_s!r}, s_dot = {plan.fail_sd!r} "
        f"(callback status {status_name(plan.cb_status)})"
    )


def _state(x: State) -> tuple[float, float]:
    """(s, s_dot) of a start or goal given as s (at rest) or (s, s_dot)."""
    if np.ndim(x) == 0:
        return float(x), 0.0  # type: ignore[arg-type]
    s, sd = x  # type: ignore[misc]
    return float(s), float(sd)
