"""The tracking controller of runtime/cc_track.{h,c} from Python: the C that a firmware runs.

    import contactgen
    sc = contactgen.build("scenes/paper_pr.toml")
    c = sc.case(0)
    plan = sc.plan(c.start, c.goal, params=c.params)
    tr = contactgen.Tracker(sc, plan, params=c.params, config=contactgen.TrackConfig(latency=2e-3))
    r = tr.tick(s_meas, t_meas, now)       # -> TrackResult: r.q_r, r.q_r_dot, r.q_r_ddot, r.flag_names

The Tracker owns everything the C keeps a pointer to: its own copy of the plan's knots
(resampled at the command period by cc_resample, as a firmware gets them), its own copy of
the nominal parameters with their NAME_prepared, the two callback contexts, the state and
the output. The callbacks are the library's own C functions (NAME_cc_bounds_prepared and
NAME_cc_controls_prepared, the same values as NAME_cc_controls), passed as function pointers: no Python runs inside a tick. The only
inputs after construction are the measurements: a tracker cannot see a simulated world.

A refused or failed tick is an answer, not an exception: the C outputs the safe hold (the
last commanded q_r at rest, flag HOLD) and the TrackResult carries the status, its name and
`error`, one line naming the input at fault. tick(..., check=True) raises StatusError instead
(with .result). Bad configurations raise ValueError naming the field; bad knots or
parameters raise StatusError naming the knot or the parameter. docs/tracking.md, "From Python".
"""

from __future__ import annotations

import dataclasses
import math
import re
from collections.abc import Mapping
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import api
from .. import resources
from .api import StatusError, status_name


def _flag_bits():
    """The CC_TRACK_* flag bits from cc_track.h itself: {name: bit}, in the header's order."""
    text = (resources.runtime_dir() / "cc_track.h").read_text()
    block = text[text.index("cc_track_out.flags") : text.index("typedef")]
    return {n: int(v) for n, v in re.findall(r"^#define CC_TRACK_(\w+)\s+(\d+)", block, re.M)}


FLAGS = _flag_bits()
_NAMES_OF: dict[int, tuple[str, ...]] = {}


def flag_names(flags: int) -> tuple[str, ...]:
    """The names of the CC_TRACK_* bits set in flags, in the header's order ("DONE", "HOLD", ...)."""
    names = _NAMES_OF.get(flags)
    if names is None:
        names = _NAMES_OF[flags] = tuple(n for n, b in FLAGS.items() if flags & b)
    return names


# ---------------------------------------------------------------- the configuration

_RULES = {  # field: (the check on the value v (c: every field), what it must be): docs/tracking.md
    "period": (lambda v, c: v > 0, "> 0"),
    "dt_max": (lambda v, c: v >= c["period"], ">= period"),
    "time_constant": (lambda v, c: v > 0, "> 0"),
    "rate_min": (lambda v, c: 0 <= v <= 1, "in [0, 1]"),
    "rate_max": (lambda v, c: v >= 1, ">= 1"),
    "rate_slew": (lambda v, c: v > 0, "> 0"),
    "speed_floor": (lambda v, c: v >= 0, ">= 0"),
    "alpha": (lambda v, c: 0 < v <= 1, "in (0, 1]"),
    "beta": (lambda v, c: 0 <= v < type(v)(4) - type(v)(2) * c["alpha"], ">= 0 and < 4 - 2 alpha"),
    "gamma": (lambda v, c: 0 <= v <= 1, "in [0, 1]"),
    "latency": (lambda v, c: v >= 0, ">= 0"),
    "latency_max": (lambda v, c: v > c["latency"], "> latency"),
    "track_tol": (lambda v, c: v > 0, "> 0"),
    "bounds_tol": (lambda v, c: v >= 0, ">= 0"),
}


def _bad(name, v, why):
    return ValueError(f"track config {name} = {v!r}: {why}")


def _real_field(name, v):
    if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, float, np.integer, np.floating)):
        raise _bad(name, v, "not a real number")
    if not math.isfinite(v):
        raise _bad(name, v, "not finite")
    return float(v)


def _clip_field(v):
    if isinstance(v, (bool, np.bool_)) or (isinstance(v, (int, np.integer)) and int(v) in (0, 1)):
        return bool(v)
    raise _bad("clip", v, "not one of True, False, 1, 0")


@dataclasses.dataclass(frozen=True)
class TrackConfig:
    """cc_track_config (runtime/cc_track.h) field by field. None: the C's default for the
    period (cc_track_config_default: dt_max 10 periods, time_constant 0.05 s, ...)."""

    period: float = 1e-3
    dt_max: float | None = None
    time_constant: float | None = None
    rate_min: float | None = None
    rate_max: float | None = None
    rate_slew: float | None = None
    speed_floor: float | None = None
    alpha: float | None = None
    beta: float | None = None
    gamma: float | None = None
    latency: float | None = None
    latency_max: float | None = None
    track_tol: float | None = None
    bounds_tol: float | None = None
    clip: bool | None = None

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if v is not None or f.name == "period":
                object.__setattr__(self, f.name, _clip_field(v) if f.name == "clip" else _real_field(f.name, v))

    def resolve(self, scene: api.Scene) -> TrackConfig:
        """The complete configuration in scene's precision: the C's defaults where None, every field
        checked by its rule (ValueError naming the field), values as the C stores them."""
        dt = scene.dtype
        period = dt(self.period)
        if not (math.isfinite(period) and period > 0):
            raise _bad("period", self.period, "not > 0" if math.isfinite(period) else f"not finite in {scene.real}")
        c = scene.ffi.new("cc_track_config *")
        scene.lib.cc_track_config_default(c, float(period))
        vals = {f.name: getattr(c, f.name) for f in dataclasses.fields(self)}
        vals.update({k: v for k, v in dataclasses.asdict(self).items() if v is not None})
        with np.errstate(over="ignore"):  # a value beyond the precision's range: inf, named below
            typed = {k: (bool(v) if k == "clip" else dt(v)) for k, v in vals.items()}
        for k, (ok, want) in _RULES.items():
            if not math.isfinite(typed[k]):
                raise _bad(k, vals[k], f"not finite in {scene.real}")
            if not ok(typed[k], typed):
                raise _bad(k, vals[k], f"must be {want}" + _relative(k, typed))
        return TrackConfig(**{k: (v if k == "clip" else float(v)) for k, v in typed.items()})  # type: ignore[arg-type]


def _relative(k, c):
    """The other field a relational rule compares with, named with its value."""
    other = {"dt_max": "period", "latency_max": "latency", "beta": "alpha"}.get(k)
    return f" ({other} = {float(c[other])!r})" if other else ""


def _config(config):
    if config is None:
        return TrackConfig()
    if isinstance(config, TrackConfig):
        return config
    if isinstance(config, dict):
        names = [f.name for f in dataclasses.fields(TrackConfig)]
        for k in config:
            if k not in names:
                raise ValueError(f"track config: no field {k!r} (fields: {', '.join(names)})")
        return TrackConfig(**config)
    raise TypeError(f"config {config!r}: a contactgen.TrackConfig, a dict of its fields or None")


# ---------------------------------------------------------------- results

_SCALARS = (
    "flags",
    "tau",
    "rate",
    "s",
    "sd",
    "sdd",
    "s_hat",
    "sd_hat",
    "lead",
    "track_err",
    "bounds_status",
    "bounds_excess",
)


class TrackResult(NamedTuple):
    """One tick: the C status and its name, the CC_TRACK_* flags (bits and names), cc_track_out's
    fields (tau, rate, the commanded s, sd, sdd, the prediction s_hat, sd_hat, ...), the command
    q_r, q_r_dot, q_r_ddot (arrays of NQ_R) and error (None, or one line: why not OK)."""

    status: int
    status_name: str
    flag_names: tuple[str, ...]
    flags: int
    tau: float
    rate: float
    s: float
    sd: float
    sdd: float
    s_hat: float
    sd_hat: float
    lead: float
    track_err: float
    bounds_status: int
    bounds_excess: float
    q_r: NDArray[Any]
    q_r_dot: NDArray[Any]
    q_r_ddot: NDArray[Any]
    error: str | None

    @property
    def ok(self) -> bool:
        """Whether the tick's status is OK."""
        return self.status == 0

    def has(self, name: str) -> bool:
        """Whether flag `name` ("DONE", "HOLD", "OFF_PLAN", ...) is set."""
        return bool(self.flags & FLAGS[name])


class TrackRun(NamedTuple):
    """Tracker.run: one row per tick, arrays (q_r, q_r_dot, q_r_ddot of shape (ticks, NQ_R))."""

    status: NDArray[Any]
    flags: NDArray[Any]
    tau: NDArray[Any]
    rate: NDArray[Any]
    s: NDArray[Any]
    sd: NDArray[Any]
    sdd: NDArray[Any]
    s_hat: NDArray[Any]
    sd_hat: NDArray[Any]
    lead: NDArray[Any]
    track_err: NDArray[Any]
    bounds_status: NDArray[Any]
    bounds_excess: NDArray[Any]
    q_r: NDArray[Any]
    q_r_dot: NDArray[Any]
    q_r_ddot: NDArray[Any]


assert (
    TrackResult._fields[3 : 3 + len(_SCALARS)] == _SCALARS
    and TrackRun._fields[2 : 2 + len(_SCALARS) - 1] == _SCALARS[1:]
), "TrackResult/TrackRun fields out of step with _SCALARS"


def _scalar_dtype(ffi):
    """A NumPy record of cc_track_out's scalar fields at their C offsets: one .item() reads them all."""
    t = ffi.typeof("cc_track_out")
    fields = dict(t.fields)
    fmt = {"int": np.intc, "double": np.float64, "float": np.float32}
    return np.dtype(
        {
            "names": list(_SCALARS),
            "formats": [fmt[fields[n].type.cname] for n in _SCALARS],
            "offsets": [fields[n].offset for n in _SCALARS],
            "itemsize": ffi.sizeof(t),
        }
    )


# ---------------------------------------------------------------- the tracker


class Tracker:
    """runtime/cc_track on a plan, with the scene's prepared bounds and its controls as C callbacks.

    scene: a contactgen.Scene (double or float build). plan: a contactgen.Plan (of this scene, in
    either precision), resampled at config.period by cc_resample; or an (n, 4) array of knots
    (t, s, s_dot, s_ddot) used as given. params: the nominal parameters the controller assumes
    (None: the plan's own; a dict of overrides of the scene's defaults; a params struct),
    copied. mode: the sliding-direction mode (None: the plan's, else "consistent"). config: a
    TrackConfig, a dict of its fields, or None (the C's defaults at 1 ms)."""

    def __init__(
        self,
        scene: api.Scene,
        plan: api.Plan | ArrayLike,
        params: api.Params = None,
        mode: str | None = None,
        config: TrackConfig | Mapping[str, Any] | None = None,
    ) -> None:
        if not isinstance(scene, api.Scene):
            raise TypeError(f"scene {scene!r}: a contactgen.Scene (contactgen.build or contactgen.load)")
        self.scene = scene
        ffi, name = scene.ffi, scene.name
        self.config = _config(config).resolve(scene)
        self._cfg = ffi.new("cc_track_config *")
        for k, v in dataclasses.asdict(self.config).items():
            setattr(self._cfg, k, int(v) if k == "clip" else v)
        st = scene.lib.cc_track_config_check(self._cfg)
        if st != 0:  # the rules above are the C's (tests/test_track_api.py): this is a defect
            raise ValueError(
                f"track config: cc_track_config_check returned {status_name(st)} ({st}) "
                "though every field passed its rule"
            )
        K = _knots(scene, plan, self.config.period)
        self._n = len(K)
        self._knots = ffi.new("cc_knot[]", max(self._n, 1))
        ffi.buffer(self._knots, self._n * ffi.sizeof("cc_knot"))[:] = K.tobytes()
        self._p = _own_params(scene, plan, params)
        self._pp = ffi.new(f"{name}_prepared *")
        scene._call("prepare", self._p, self._pp)
        self.mode = _mode_name(scene, plan, mode)
        self._bctx, self._cctx = ffi.new(f"{name}_cc_pctx *"), ffi.new(f"{name}_cc_pctx *")
        self._bctx.pp, self._bctx.mode = self._pp, scene._mode(self.mode)
        self._cctx.pp, self._cctx.mode = self._pp, scene._mode(self.mode)
        self._bf = ffi.addressof(scene.lib, f"{name}_cc_bounds_prepared")
        self._cf = ffi.addressof(scene.lib, f"{name}_cc_controls_prepared")  # NAME_cc_controls' values, bitwise
        self.nq_r = scene.sizes["NQ_R"]
        self._ts, self._m, self._out = (
            ffi.new("cc_track_state *"),
            ffi.new("cc_track_meas *"),
            ffi.new("cc_track_out *"),
        )
        self._tick = scene.lib.cc_track_tick
        self._rec = np.frombuffer(ffi.buffer(self._out), dtype=_scalar_dtype(ffi), count=1)
        self._q = [
            np.frombuffer(ffi.buffer(getattr(self._out, f)), dtype=scene.dtype)[: self.nq_r]
            for f in ("qr", "dqr", "ddqr")
        ]
        self.reset()

    def __repr__(self):
        return (
            f"<contactgen.Tracker {self.scene.name} ({self.scene.real}): {self._n} knots over "
            f"{self.duration:.6g} s, period {self.config.period:g} s, mode {self.mode}>"
        )

    @property
    def knots(self) -> NDArray[Any]:
        """A copy of the knots the C tracks (its own memory): array (n, 4) of t, s, s_dot, s_ddot."""
        ffi = self.scene.ffi
        return (
            np.frombuffer(ffi.buffer(self._knots, self._n * ffi.sizeof("cc_knot")), dtype=self.scene.dtype)
            .reshape(self._n, 4)
            .copy()
        )

    @property
    def duration(self) -> float:
        """The plan's duration (its last knot's time less its first's)."""
        return float(self._knots[self._n - 1].t - self._knots[0].t) if self._n else 0.0

    @property
    def params(self) -> dict[str, float]:
        """The nominal parameters the tracker assumes, as a dict (a copy: its own struct is not given out)."""
        return {k: float(getattr(self._p, k)) for k in self.scene.param_names}

    def reset(self) -> None:
        """Start again at the plan's start (cc_track_init): the clock at t_0 with rate 1, no measurement yet."""
        st = self.scene.lib.cc_track_init(
            self._ts, self._cfg, self._knots, self._n, self._bf, self._bctx, self._cf, self._cctx, self.nq_r
        )
        if st != 0:
            raise StatusError("cc_track_init", st, *_init_detail(self.knots, st))

    def take_filter(self, other: Tracker) -> None:
        """After a replan: this tracker (on the new plan) continues other's filter and clock
        (cc_track_take_filter: its last tick's time, the filtered s, s_dot, the last s''); the
        next tick starts at the new plan's start with rate 1. Same scene and period."""
        if not isinstance(other, Tracker) or other.scene is not self.scene:
            raise ValueError("take_filter: a Tracker of the same scene")
        st = self.scene.lib.cc_track_take_filter(self._ts, other._ts)
        if st != 0:
            raise StatusError("cc_track_take_filter", st, detail=": the two trackers' periods differ")

    def tick(
        self, s_meas: float, t_meas: float, now: float, sd_meas: float | None = None, check: bool = False
    ) -> TrackResult:
        """One control tick at time `now` with the measurement s_meas taken at t_meas (and a measured
        s_dot, sd_meas). Returns a TrackResult; a status other than OK is the safe hold with
        .error saying why (check=True: StatusError with .result instead)."""
        m = self._m
        try:
            m.s, m.t = s_meas, t_meas
            if sd_meas is None:
                m.has_sd = 0
            else:
                m.sd, m.has_sd = sd_meas, 1
            st = self._tick(self._ts, m, now, self._out)
        except TypeError:
            raise TypeError(_type_error(s_meas=s_meas, t_meas=t_meas, now=now, sd_meas=sd_meas)) from None
        rec = self._rec[0].item()
        err = None if st == 0 else self._why(st, s_meas, t_meas, now, sd_meas)
        r = TrackResult(
            st,
            status_name(st),
            flag_names(rec[0]),
            *rec,
            self._q[0].copy(),  # type: ignore[call-arg]
            self._q[1].copy(),
            self._q[2].copy(),
            err,
        )
        if check and st != 0:
            e = StatusError("cc_track_tick", st, detail=f": {err}")
            e.result = r  # type: ignore[attr-defined]
            raise e
        return r

    def run(
        self,
        times: ArrayLike,
        s_meas: ArrayLike,
        t_meas: ArrayLike,
        sd_meas: ArrayLike | None = None,
        check: bool = False,
    ) -> TrackRun:
        """tick at each times[k] with (s_meas[k], t_meas[k]) (and sd_meas[k]), from the current state
        (reset() first for a fresh start): a TrackRun of arrays, one row per tick."""
        given = {"times": times, "s_meas": s_meas, "t_meas": t_meas}
        if sd_meas is not None:
            given["sd_meas"] = sd_meas
        cols = {k: np.asarray(v, dtype=float) for k, v in given.items()}
        n = cols["times"].shape[0] if cols["times"].ndim == 1 else -1
        for k, v in cols.items():
            if v.ndim != 1 or v.shape[0] != n:
                raise ValueError(
                    f"run: {k} has shape {v.shape}; every input is 1-D of the length of times ({cols['times'].shape})"
                )
        now, s, t = (cols[k].tolist() for k in ("times", "s_meas", "t_meas"))
        sd = cols["sd_meas"].tolist() if "sd_meas" in cols else [None] * n
        rows = [self.tick(s[k], t[k], now[k], sd[k], check) for k in range(n)]
        return _stack(rows, self.nq_r, self.scene.dtype)

    def _why(self, st, s, t, now, sd):
        """One line: why cc_track_tick returned st (the checks of docs/tracking.md, in the C's order)."""
        R, ts, c = self.scene.dtype, self._ts, self.config
        args = dict(now=now, t_meas=t, s_meas=s, sd_meas=sd)
        hold = "; the output is the safe hold"
        if st == 3:
            with np.errstate(over="ignore"):
                bad = [k for k, v in args.items() if v is not None and not math.isfinite(R(v))]
            if bad:
                return (
                    f"{bad[0]} = {args[bad[0]]!r} is not finite in {self.scene.real}"
                    + hold
                    + (" and the plan clock stops" if bad[0] in ("s_meas", "sd_meas") else "")
                )
        if st == 6:
            return _time_error(R, ts, c, R(t), R(now)) + hold
        return (
            f"the controls callback {self.scene.name}_cc_controls_prepared failed or gave a non-finite command"
            + hold
            + " and the plan clock stops"
        )


def _time_error(R, ts, c, t, now):
    """Which timing rule of cc_track_tick a refused tick broke (the state is as before the tick)."""
    if ts.started:
        last, tm = R(ts.now), R(ts.t_meas)
        dt, dtm = now - last, t - tm
        if not dt > 0:
            return f"now = {float(now)!r} is not after the last tick's {float(last)!r}"
        if dt > R(c.dt_max):
            return f"now - last tick = {float(dt)!r} s is above dt_max = {c.dt_max!r}"
        if dtm < 0:
            return f"t_meas = {float(t)!r} is before the last measurement's {float(tm)!r}"
        if 0 < dtm < R(c.period) / R(16):
            return f"t_meas - last measurement = {float(dtm)!r} s is less than period / 16 (a new one, too soon)"
    if t > now:
        return f"t_meas = {float(t)!r} is after now = {float(now)!r}"
    if (now - t) + R(c.latency) > R(c.latency_max):
        return (
            f"the measurement is too old: now - t_meas + latency = {float((now - t) + R(c.latency))!r} s "
            f"is above latency_max = {c.latency_max!r}"
        )
    return "the tick was refused (BAD_ARG)"


def _type_error(**args):
    for k, v in args.items():
        if v is None and k == "sd_meas":
            continue
        if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, float, np.integer, np.floating)):
            return f"{k} {v!r}: not a real number"
    return f"tick: an argument is not a real number ({', '.join(f'{k}={v!r}' for k, v in args.items())})"


def _stack(rows, nq, dtype):
    cols = dict(zip(TrackResult._fields, zip(*rows))) if rows else {f: () for f in TrackResult._fields}
    ints = ("status", "flags", "bounds_status")
    out = {f: np.array(cols[f], dtype=np.intc if f in ints else dtype) for f in TrackRun._fields}
    for f in ("q_r", "q_r_dot", "q_r_ddot"):
        out[f] = out[f].reshape(len(rows), nq)
    return TrackRun(**out)


# ---------------------------------------------------------------- construction


def _same_scene(a, b):
    return a.name.removesuffix("_f32") == b.name.removesuffix("_f32")


def _knots(scene, plan, period):
    """The knots to track, (n, 4) in scene's dtype: a Plan resampled at the period, or an array as given."""
    if isinstance(plan, api.Plan):
        if not _same_scene(plan._scene, scene):
            raise ValueError(f"plan: a plan of scene {plan._scene.name!r}, not of {scene.name!r}")
        if not plan.ok:
            raise ValueError(f"plan: {plan.message}: nothing to track")
        smp = plan.resample(period, controls=False)
        K = np.stack([smp.t, smp.s, smp.s_dot, smp.s_ddot], axis=1)
    else:
        try:
            K = np.asarray(plan, dtype=float)
        except (TypeError, ValueError):
            raise TypeError(f"plan {type(plan).__name__}: a contactgen.Plan or an (n, 4) array of knots") from None
        if K.ndim != 2 or K.shape[1] != 4:
            raise ValueError(f"plan: knots of shape {K.shape}, not (n, 4) (t, s, s_dot, s_ddot)")
    return np.ascontiguousarray(K, dtype=scene.dtype)


def _own_params(scene, plan, params):
    """A new params struct of scene's type, owned by the tracker: a copy of what it is given."""
    if params is None:
        params = plan._keep[1] if isinstance(plan, api.Plan) else {}
    if isinstance(params, dict):
        p = scene.params(**params)
    else:
        try:
            src = {k: float(getattr(params, k)) for k in scene.param_names}
        except (AttributeError, TypeError):
            raise TypeError(f"params {params!r}: None, a dict of fields or a {scene.name}_params struct") from None
        p = scene.params(**src)
    scene.check_params(p)
    return p


def _mode_name(scene, plan, mode):
    if mode is None:
        mode = plan.mode if isinstance(plan, api.Plan) and plan.mode else api.DEFAULT_MODE
    v = scene._mode(mode)
    return next(k for k in api.MODE_CHOICES if scene.modes[k] == v)


def _init_detail(K, st):
    """(index, detail) of a refused cc_track_init: the knot at fault, else the count or duration."""
    n = len(K)
    if n < 2:
        return None, f": {n} knots (at least 2)"
    bad = np.flatnonzero(~np.isfinite(K).all(axis=1))
    if st == 3 and bad.size:
        return int(bad[0]), f": knot {int(bad[0])} ({', '.join(map(repr, K[bad[0]].tolist()))}) is not finite"
    back = np.flatnonzero(np.diff(K[:, 0]) < 0)
    if back.size:
        i = int(back[0]) + 1
        return i, f": knot {i}'s time {K[i, 0]!r} is before knot {i - 1}'s {K[i - 1, 0]!r}"
    if not K[-1, 0] > K[0, 0]:
        return None, f": the last knot's time {K[-1, 0]!r} is not after the first's {K[0, 0]!r}"
    return None, " (the controls callback at the plan's start)"


__all__ = ["Tracker", "TrackConfig", "TrackResult", "TrackRun", "FLAGS", "flag_names"]
