"""The tracking controller of runtime/cc_track.h through cffi (CTrack), and an independent
NumPy reimplementation of its documented equations (RefTrack, docs/tracking.md), in either
precision: every operation in the dtype of the build and in the order the equations are
written, so that the float reference rounds as the float build does.

The reference evaluates the plan with its own cubic Hermite (cc_eval's documented rule:
cubic Hermite for s and s_dot between knots with the overshoot guard, linear s_ddot, the
right limit at a jump pair) and calls the scene's own bounds and controls functions
(NAME_bounds, NAME_controls), not the controller's adaptors.
"""

import numpy as np

from contactgen.api import api

FLAGS = dict(DONE=1, BOUNDS=2, MVC=4, BOUNDS_ERR=8, OFF_PLAN=16, HOLD=32, RATE_SAT=64, NO_MEAS=128, CLIPPED=256)
OK, INFEASIBLE, NONFINITE, BAD_ARG, CB_ERROR = 0, 1, 3, 6, 11
FIELDS = ("tau", "rate", "s", "sd", "sdd", "s_hat", "sd_hat", "lead", "track_err", "bounds_excess")


def load(name, root):
    return api.load(root / "generated" / name, cache_dir=root / "build" / "tests")


def plan_fig(sc64, case=0, mode="consistent"):
    c = sc64.case(case)
    pl = sc64.plan(c.start, c.goal, params=c.params, mode=mode)
    return np.stack([pl.t, pl.s, pl.s_dot, pl.s_ddot], axis=1), pl


def default_config(sc, period=1e-3):
    cfg = sc.ffi.new("cc_track_config *")
    st = sc.lib.cc_track_config_default(cfg, period)
    assert st == OK
    return {k: float(getattr(cfg, k)) for k, _ in sc.ffi.typeof("cc_track_config").fields}


class CTrack:
    """cc_track_init / cc_track_tick on knots K (n x 4: t, s, s_dot, s_ddot) with the scene's
    cc_bounds / cc_controls adaptors at params p and mode."""

    def __init__(self, sc, K, p, mode="consistent", nq_r=None, init=True, **cfg):
        self.sc, ffi = sc, sc.ffi
        self.K = np.ascontiguousarray(K, dtype=sc.dtype)
        self.knots = ffi.new("cc_knot[]", len(self.K))
        ffi.buffer(self.knots)[:] = self.K.tobytes()
        self.cfg = ffi.new("cc_track_config *")
        sc.lib.cc_track_config_default(self.cfg, 1e-3)
        for k, v in cfg.items():
            setattr(self.cfg, k, v)
        self.ctx = ffi.new(f"{sc.name}_cc_ctx *")
        self.ctx.p, self.ctx.mode, self.p = p, sc.modes[mode], p
        self.nq = sc.sizes["NQ_R"] if nq_r is None else nq_r
        self.ts, self.out, self.m = ffi.new("cc_track_state *"), ffi.new("cc_track_out *"), ffi.new("cc_track_meas *")
        self.init_status = self.init() if init else None

    def init(self, n=None):
        return self.sc.lib.cc_track_init(
            self.ts,
            self.cfg,
            self.knots,
            len(self.K) if n is None else n,
            self.sc.fn("cc_bounds"),
            self.ctx,
            self.sc.fn("cc_controls"),
            self.ctx,
            self.nq,
        )

    def set_table(self, table, t_begin=None):
        """Attach a CTable (None detaches); returns cc_track_set_table's status."""
        self.table = table  # keep it alive with the state
        tab = self.sc.ffi.NULL if table is None else table.tab
        t0 = (table.t_begin[0] if table is not None else 0.0) if t_begin is None else t_begin
        return self.sc.lib.cc_track_set_table(self.ts, tab, t0)

    def tick(self, s, t, now, sd=None):
        self.m.s, self.m.t = s, t
        self.m.sd, self.m.has_sd = (0.0, 0) if sd is None else (sd, 1)
        st = self.sc.lib.cc_track_tick(self.ts, self.m, now, self.out)
        o = self.out
        d = {k: float(getattr(o, k)) for k in FIELDS}
        d.update(
            flags=int(o.flags),
            bounds_status=int(o.bounds_status),
            table_excess=float(o.table_excess),
            meas_excess=float(o.meas_excess),
            table_j=int(o.table_j),
            q=np.array([o.qr[i] for i in range(self.nq)]),
            dq=np.array([o.dqr[i] for i in range(self.nq)]),
            ddq=np.array([o.ddqr[i] for i in range(self.nq)]),
        )
        return st, d


# ------------------------------------------------------------------ the reference
def herm(R, p0, m0, p1, m1, h, x):
    x2 = x * x
    x3 = x2 * x
    return (
        (R(2.0) * x3 - R(3.0) * x2 + R(1.0)) * p0
        + (x3 - R(2.0) * x2 + x) * h * m0
        + (-R(2.0) * x3 + R(3.0) * x2) * p1
        + (x3 - x2) * h * m1
    )


def plan_eval(K, t, R):
    """(s, s_dot, s_ddot) of knots K at time t: cubic Hermite between knots."""
    n = len(K)
    lo = int(np.searchsorted(K[: n - 1, 0], t, side="right")) - 1
    while lo > 0 and not K[lo + 1, 0] > K[lo, 0]:
        lo -= 1
    k0, k1 = K[lo], K[lo + 1]
    h = k1[0] - k0[0]
    if not h > 0:
        return k0[1], k0[2], k0[3]
    x = min(max((t - k0[0]) / h, R(0.0)), R(1.0))
    s = herm(R, k0[1], k0[2], k1[1], k1[2], h, x)
    sd = herm(R, k0[2], k0[3], k1[2], k1[3], h, x)
    a, b = min(k0[2], k1[2]), max(k0[2], k1[2])
    eps = R(np.finfo(R).eps)
    m = R(0.25) * (b - a) + R(4096.0) * eps * (R(1.0) + abs(b))
    if sd < a - m or sd > b + m:
        sd = k0[2] + x * (k1[2] - k0[2])
    sdd = k0[3] + x * (k1[3] - k0[3])
    if (k0[2] >= 0 and k1[2] >= 0) or (k0[2] <= 0 and k1[2] <= 0):
        s = min(max(s, min(k0[1], k1[1])), max(k0[1], k1[1]))
    return s, sd, sdd


class RefTrack:
    """The documented equations (docs/tracking.md), state in Python attributes."""

    def __init__(self, sc, K, p, mode, cfg):
        self.sc, self.R, self.p, self.mode = sc, sc.dtype, p, sc.modes[mode]
        R = self.R
        self.K = np.asarray(K, dtype=R)
        self.clip = int(cfg.get("clip", 1))
        self.c = {k: R(v) for k, v in cfg.items() if k != "clip"}
        self.nq = sc.sizes["NQ_R"]
        self.started = False
        self.tau, self.rate, self.rdot = self.K[0, 0], R(1.0), R(0.0)
        self.x, self.v, self.a, self.now, self.tm = self.K[0, 1], self.K[0, 2], R(0.0), R(0.0), R(0.0)

    def _scene_bounds(self, s, sd):
        sc = self.sc
        iv = sc.ffi.new(f"{sc.name}_interval[3]")
        n = sc.ffi.new("int *")
        st = sc.fn("bounds")(self.p, self.mode, float(s), float(sd), iv, n)
        return st, [(self.R(iv[i].lo), self.R(iv[i].hi)) for i in range(n[0] if st == 0 else 0)]

    def _scene_controls(self, s, sd, sdd):
        sc, n = self.sc, self.nq
        a, b, c = (sc.ffi.new(f"{sc.real}[{n}]") for _ in range(3))
        st = sc.fn("controls")(self.p, float(s), float(sd), float(sdd), a, b, c)
        assert st == OK, st
        return (
            np.array([a[i] for i in range(n)]),
            np.array([b[i] for i in range(n)]),
            np.array([c[i] for i in range(n)]),
        )

    def _times(self, t, now):
        c = self.c
        dt, dtm = c["period"], self.R(0.0)
        if self.started:
            dt, dtm = now - self.now, t - self.tm
            if not dt > 0 or dt > c["dt_max"] or dtm < 0 or (0 < dtm < c["period"] / self.R(16.0)):
                return None
        if t > now or (now - t) + c["latency"] > c["latency_max"]:
            return None
        return dt, dtm

    def _filter(self, s, sd, dtm):
        c, R, a = self.c, self.R, self.a
        if not self.started:
            return s, (sd if sd is not None else self.v), 0
        if not dtm > 0:
            return self.x, self.v, FLAGS["NO_MEAS"]
        xp = self.x + self.v * dtm + R(0.5) * a * dtm * dtm
        vp = self.v + a * dtm
        r = s - xp
        x, v = xp + c["alpha"] * r, vp + (c["beta"] / dtm) * r
        if sd is not None:
            v = v + c["gamma"] * (sd - v)
        return x, v, 0

    def _rate(self, ks, ksd, s_hat, rate):
        """The change of the rate towards clip(1 + e / T, rate_min, rate_max), slew-limited."""
        c, R, flags = self.c, self.R, 0
        e = (s_hat - ks) / ksd if abs(ksd) >= c["speed_floor"] and ksd != 0 else R(0.0)
        r = R(1.0) + e / c["time_constant"]
        if r < c["rate_min"] or r > c["rate_max"]:
            r, flags = min(max(r, c["rate_min"]), c["rate_max"]), FLAGS["RATE_SAT"]
        w = (r - rate) / c["period"]
        if abs(w) > c["rate_slew"]:
            w, flags = (c["rate_slew"] if w > 0 else -c["rate_slew"]), FLAGS["RATE_SAT"]
        return w, e, flags

    def _bounds_flags(self, o, k, rate, rdot):
        """Excess, flags and the rate change after the check (and the clip) of o's s''."""
        st, ivs = self._scene_bounds(o["s"], o["sd"])
        if st == INFEASIBLE:
            return np.inf, FLAGS["MVC"], None
        if st != OK:
            return 0.0, FLAGS["BOUNDS_ERR"], None
        sdd = o["sdd"]
        dist = [(lo - sdd, lo) if sdd < lo else ((sdd - hi, hi) if sdd > hi else (self.R(0.0), sdd)) for lo, hi in ivs]
        ex, u = min(dist, key=lambda d: d[0])  # the first of equal distances, as the C
        if ex > 0 and self.clip and k is not None and abs(k[1]) >= self.c["speed_floor"] and k[1] != 0:
            w = (u - k[2] * rate * rate) / k[1]
            if w < rdot and (u - sdd) * k[2] <= 0:  # only a slower clock, moving sdd_p rate^2 towards u
                o["sdd"] = u
                return self.R(0.0), FLAGS["CLIPPED"], w
        return ex, (FLAGS["BOUNDS"] if ex > self.c["bounds_tol"] else 0), None

    def tick(self, s, t, now, sd=None):
        R, c = self.R, self.c
        s, t, now = R(s), R(t), R(now)
        sd = None if sd is None else R(sd)
        tm = self._times(t, now)
        if tm is None:
            return BAD_ARG, None
        dt, dtm = tm
        x, v, flags = self._filter(s, sd, dtm)
        L = (now - t) + c["latency"]
        o = dict(s_hat=x + v * L + R(0.5) * self.a * L * L, sd_hat=v + self.a * L)
        rate, tau, rdot, e, k = self.rate, self.tau, R(0.0), R(0.0), None
        if self.started:  # the clock ran with the rate and its change chosen at the last tick
            rate = min(max(self.rate + self.rdot * dt, R(0.0)), c["rate_max"])
            tau = self.tau + R(0.5) * (self.rate + rate) * dt
        if tau >= self.K[-1, 0]:
            tau, rate, flags = self.K[-1, 0], R(0.0), flags | FLAGS["DONE"]
            o.update(s=self.K[-1, 1], sd=self.K[-1, 2], sdd=R(0.0))
        else:
            k = plan_eval(self.K, tau, R)
            rdot, e, f = self._rate(k[0], k[1], o["s_hat"], rate)
            flags |= f
            o.update(s=k[0], sd=k[1] * rate, sdd=k[2] * rate * rate + k[1] * rdot)
        o.update(tau=tau, rate=rate, lead=e, track_err=o["s_hat"] - o["s"])
        if abs(o["track_err"]) > c["track_tol"]:
            flags |= FLAGS["OFF_PLAN"]
        o["bounds_excess"], f, w = self._bounds_flags(o, k, rate, rdot)
        rdot = rdot if w is None else w
        o["q"], o["dq"], o["ddq"] = self._scene_controls(o["s"], o["sd"], o["sdd"])
        o["flags"] = flags | f
        if not self.started or dtm > 0:
            self.tm = t
        self.started, self.x, self.v, self.now, self.tau, self.rate, self.rdot = True, x, v, now, tau, rate, rdot
        self.a = o["sdd"]
        return OK, o


def default_config_fields():
    return (
        "period",
        "dt_max",
        "time_constant",
        "rate_min",
        "rate_max",
        "rate_slew",
        "speed_floor",
        "alpha",
        "beta",
        "gamma",
        "latency",
        "latency_max",
        "track_tol",
        "bounds_tol",
    )  # the reals (clip is an int)


# ------------------------------------------------------------------ the table (controllable sets)
TFLAGS = dict(TABLE_CLIP=512, UNCTRL=1024, MEAS_OUT=2048)
MAX_STEPS = 8


class CTable:
    """cc_track_table_grid + cc_track_table_build with the scene's cc_bounds adaptor (params p,
    mode) on knots K; the grid, the sets and the table kept alive here."""

    def __init__(self, sc, K, p, n_grid, mode="consistent", grid=None, goal=None, build=True, **cfg):
        self.sc, ffi = sc, sc.ffi
        self.knots = ffi.new("cc_knot[]", len(K))
        ffi.buffer(self.knots)[:] = np.ascontiguousarray(K, dtype=sc.dtype).tobytes()
        self.cfg = ffi.new("cc_track_table_config *")
        assert sc.lib.cc_track_table_config_default(self.cfg) == OK
        for k, v in cfg.items():
            setattr(self.cfg, k, v)
        self.ctx = ffi.new(f"{sc.name}_cc_ctx *")
        self.ctx.p, self.ctx.mode = p, sc.modes[mode]
        self.t_begin = ffi.new(f"{sc.real} *")
        self.grid_status = OK
        if grid is None:
            self.s = ffi.new(f"{sc.real}[]", max(n_grid, 1))
            self.grid_status = sc.lib.cc_track_table_grid(self.knots, len(K), n_grid, self.s, n_grid, self.t_begin)
        else:
            self.s = ffi.new(f"{sc.real}[]", list(grid) or [0.0])
        self.n = n_grid
        self.lo, self.hi = ffi.new(f"{sc.real}[]", max(n_grid, 1)), ffi.new(f"{sc.real}[]", max(n_grid, 1))
        self.tab = ffi.new("cc_track_table *")
        g = float(K[-1, 2]) ** 2
        self.goal = (g, g) if goal is None else goal
        self.status = self.build() if build else None

    def build(self, cap=None, n=None):
        return self.sc.lib.cc_track_table_build(
            self.tab,
            self.cfg,
            self.sc.fn("cc_bounds"),
            self.ctx,
            self.s,
            self.n if n is None else n,
            self.goal[0],
            self.goal[1],
            self.lo,
            self.hi,
            self.n if cap is None else cap,
        )

    def arrays(self):
        n = self.n
        return (
            np.array([self.s[i] for i in range(n)]),
            np.array([self.lo[i] for i in range(n)]),
            np.array([self.hi[i] for i in range(n)]),
        )
