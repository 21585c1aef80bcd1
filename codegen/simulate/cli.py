"""contactgen simulate SCENE.toml --plan PLAN.npz | --case NAME [options] (docs/simulation.md)."""

import argparse
import math
import sys
from dataclasses import asdict

import numpy as np

from ..scene import scene as scene_mod
from ..errors import SceneError
from .controller import Controller
from .settings import Settings
from .world import World


# ----------------------------------------------------------------------- CLI
def _load_plan_file(path):
    """A plan saved by numpy: an .npz with t, s, sd, sdd, q_r, q_r_dot, q_r_ddot."""
    z = np.load(path)

    class P:
        pass

    p = P()
    for k in ("t", "s", "sd", "sdd", "q_r", "q_r_dot", "q_r_ddot"):
        if k not in z:
            raise ValueError(f"{path}: the plan has no array {k!r}")
        setattr(p, k, z[k])
    return p


def _number(lo=None, hi=None, lo_open=False, integer=False):
    """An argparse type: a finite number in [lo, hi] ((lo, hi] with lo_open); argparse names the
    option in its error ("argument --dt: ...")."""

    def conv(text):
        try:
            v = int(text) if integer else float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not {'an integer' if integer else 'a number'}") from None
        if not math.isfinite(v):
            raise argparse.ArgumentTypeError(f"{text!r}: a finite number is needed")
        if lo is not None and (v <= lo if lo_open else v < lo):
            raise argparse.ArgumentTypeError(f"{text!r}: must be {'>' if lo_open else '>='} {lo:g}")
        if hi is not None and v > hi:
            raise argparse.ArgumentTypeError(f"{text!r}: must be <= {hi:g}")
        return v

    return conv


# The admissible values of the engine and servo settings on the command line (lower bound, open, upper)
_SETTING_RANGES = {
    "timestep": (0, True, 0.1),
    "solref_timeconst": (0, True, None),
    "solref_dampratio": (0, True, None),
    "solimp_width": (0, True, None),
    "solimp_d0": (0, False, 0.9999),
    "impratio": (1, False, None),
    "kp_prismatic": (0, True, None),
    "kp_revolute": (0, True, None),
    "zeta": (0, False, None),
    "force_limit": (0, True, None),
    "torque_limit": (0, True, None),
    "link_mass": (0, False, None),
    "radius": (0, True, None),
    "depth": (0, True, None),
    "hold": (0, False, 60.0),
    "record_every": (1, False, None),
}


def _plan_options(ap):
    pg = ap.add_argument_group("planning a --case")
    pg.add_argument(
        "--mode",
        choices=("consistent", "paper"),
        default="consistent",
        help="sliding-direction mode (default consistent; paper reproduces the paper's numbers)",
    )
    pg.add_argument("--f-min", type=_number(0.0), default=0.0, help="least normal force at every robot contact (N)")
    pg.add_argument(
        "--f-min-contact",
        action="append",
        default=[],
        metavar="CONTACT=N",
        help="least normal force (N) at one contact, the environment's too (margin_fmin_<contact>), "
        "e.g. A=3; repeatable; replaces --f-min at that contact",
    )
    pg.add_argument(
        "--delta",
        type=_number(0.0, math.pi / 2),
        default=0.0,
        help="friction margin (rad) at every contact: the planner's alpha - delta (margin_delta)",
    )
    pg.add_argument(
        "--delta-contact",
        action="append",
        default=[],
        metavar="CONTACT=RAD",
        help="friction margin (rad) at one contact, added to --delta there (margin_delta_<contact>), "
        "e.g. C=0.05; repeatable",
    )
    pg.add_argument(
        "--f-max",
        type=_number(0.0),
        default=0.0,
        help="greatest normal force at every contact (N; 0: no cap): margin_fmax",
    )
    pg.add_argument("--sdd-margin", type=_number(0.0), default=0.0, help="cc_config.sdd_margin (rad/s^2)")
    pg.add_argument(
        "--plan-param",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="a parameter of the planner only (e.g. Theta=1); repeatable",
    )
    pg.add_argument("--dt", type=_number(0.0, 0.1, lo_open=True), default=1e-3, help="the planner's step (s)")
    pg.add_argument(
        "--period",
        type=_number(0.0, 1.0, lo_open=True),
        default=None,
        help="the control period of the commands (s; default 1e-3): with --case the plan is resampled "
        "at it; with --plan the controller runs at it (World.period; default: the plan's period)",
    )
    pg.add_argument("--generated", help="the scene's generated C directory (default: generate and cache)")


def _controller_options(ap):
    cg = ap.add_argument_group("the controller (docs/simulation.md)")
    cg.add_argument(
        "--controller",
        choices=("open", "phase", "c"),
        default="open",
        help="open: the plan's commands by time; phase: the time-scaling feedback; c: the same with the C "
        "tracking controller (runtime/cc_track.c; with --case)",
    )
    cg.add_argument(
        "--on-violation",
        choices=("report", "stop", "replan"),
        default="report",
        help="c: what the controller does when its response policy fires (--act-ticks consecutive ticks "
        "OFF_PLAN, MVC or UNCTRL): report (default: record the flags only), stop (the safe hold; the "
        "verdict says 'stopped: FLAG') or replan (cc_replan from the predicted state, go on)",
    )
    cg.add_argument(
        "--act-ticks",
        type=_number(1, integer=True),
        default=20,
        help="c: consecutive violating ticks before the controller acts (default 20)",
    )
    cg.add_argument(
        "--track-latency",
        type=_number(0.0, 1.0),
        default=0.0,
        help="c: the sensing latency the C tracker is told (s; cc_track_config.latency; the world's is --latency)",
    )
    cg.add_argument("--time-constant", type=_number(0.0, lo_open=True), default=Controller().time_constant)
    cg.add_argument(
        "--rate-min",
        type=_number(0.0, 1.0),
        default=Controller().rate_min,
        help="phase: the least rate of the plan's clock (0: it may stop while the object lags)",
    )
    cg.add_argument("--feedforward", action="store_true", help="joint forces from the rigid model")
    cg.add_argument(
        "--deflection",
        action="store_true",
        help="deflection-aware position references (the contacts' depths under the planned forces)",
    )
    cg.add_argument(
        "--ff-margins",
        action="store_true",
        help="the feed-forward's forces within the plan's margins (--delta, --delta-contact, "
        "--f-min-contact; with --case)",
    )


def _world_options(ap):
    wg = ap.add_argument_group(
        'a world that differs from the model (docs/simulation.md, "Worlds that differ '
        "from the model\"); the plan and the controller keep the scene's values"
    )
    _friction_options(wg)
    _body_options(wg)
    _contact_options(wg)
    _sensing_options(wg)


def _friction_options(wg):
    """The friction coefficients of the world."""
    wg.add_argument(
        "--friction",
        type=_number(0.0, lo_open=True),
        default=1.0,
        help="scale of the friction coefficient at every contact",
    )
    wg.add_argument(
        "--friction-at",
        action="append",
        default=[],
        metavar="CONTACT=SCALE",
        help="scale of the friction coefficient at one contact (replaces --friction there); repeatable",
    )
    wg.add_argument(
        "--friction-value", type=_number(0.0), default=None, help="the friction coefficient at every contact"
    )
    wg.add_argument(
        "--friction-value-at",
        action="append",
        default=[],
        metavar="CONTACT=MU",
        help="the friction coefficient at one contact; repeatable",
    )


def _body_options(wg):
    """The object's mass, inertia and dimensions, and the fingertips' registration."""
    wg.add_argument(
        "--mass",
        type=_number(0.0, lo_open=True),
        default=1.0,
        help="scale of the object's mass (and of its inertia unless --inertia)",
    )
    wg.add_argument("--inertia", type=_number(0.0, lo_open=True), default=None, help="scale of the object's inertia")
    wg.add_argument(
        "--dims",
        action="append",
        default=[],
        metavar="PARAM=M",
        help="offset (m) of a dimension of the object (a parameter its points use, e.g. w=-0.0005)",
    )
    wg.add_argument(
        "--dims-scale",
        action="append",
        default=[],
        metavar="PARAM=SCALE",
        help="scale of a dimension of the object (e.g. l=1.01)",
    )
    wg.add_argument(
        "--registration",
        type=_number(),
        default=0.0,
        help="fingertip registration offset (m) along the face at every robot contact",
    )
    wg.add_argument(
        "--registration-at",
        action="append",
        default=[],
        metavar="CONTACT=M",
        help="registration offset (m) at one robot contact; repeatable",
    )


def _contact_options(wg):
    """The world's contact softness (MuJoCo solref and solimp)."""
    wg.add_argument("--solref", default=None, metavar="TC,DR", help="the world's contact solref at every contact")
    wg.add_argument("--solref-at", action="append", default=[], metavar="CONTACT=TC,DR")
    wg.add_argument(
        "--solimp", default=None, metavar="D0,DMAX,WIDTH,MID,POWER", help="the world's contact solimp at every contact"
    )
    wg.add_argument("--solimp-at", action="append", default=[], metavar="CONTACT=D0,DMAX,WIDTH,MID,POWER")


def _sensing_options(wg):
    """Sensing noise, latency and jitter."""
    wg.add_argument(
        "--noise",
        type=_number(0.0),
        default=None,
        help="sensing noise: standard deviation on the measured s and on the joint positions (rad or m)",
    )
    wg.add_argument("--noise-s", type=_number(0.0), default=None, help="sensing noise on s alone (replaces --noise)")
    wg.add_argument(
        "--noise-q",
        type=_number(0.0),
        default=None,
        help="sensing noise on the joint positions alone (replaces --noise)",
    )
    wg.add_argument("--seed", type=_number(0, integer=True), default=0, help="seed of the sensing noise and jitter")
    wg.add_argument("--latency", type=_number(0.0, 1.0), default=0.0, help="sensing latency (s)")
    wg.add_argument(
        "--jitter",
        type=_number(0.0, 1.0),
        default=0.0,
        help="sensing latency jitter (s): uniform in [0, jitter) on top of --latency",
    )


_WORLD_OPTIONS = {
    "friction_at": "--friction-at",
    "friction_value_at": "--friction-value-at",
    "dims": "--dims",
    "dims_scale": "--dims-scale",
    "registration_at": "--registration-at",
    "solref": "--solref",
    "solref_at": "--solref-at",
    "solimp": "--solimp",
    "solimp_at": "--solimp-at",
    "period": "--period",
}


def _numbers(text, what):
    """a comma-separated list of numbers of an option (a ValueError naming it)"""
    try:
        v = tuple(float(x) for x in text.split(","))
    except ValueError:
        raise ValueError(f"{what} {text!r}: comma-separated numbers expected") from None
    return v


def _solver_pairs(items, what):
    out = {}
    for kv in items:
        k, eq, v = kv.partition("=")
        if not eq:
            raise ValueError(f"{what} {kv!r}: CONTACT=NUMBERS expected")
        out[k] = _numbers(v, f"{what} {k}=")
    return out


def _world(a, scene):
    """the World of the options (a ValueError naming the option of a bad value or name)"""
    noise = a.noise or 0.0
    w = World(
        friction=a.friction,
        friction_at=_pairs(a.friction_at, "--friction-at"),
        friction_value=a.friction_value,
        friction_value_at=_pairs(a.friction_value_at, "--friction-value-at"),
        mass=a.mass,
        inertia=a.inertia,
        dims=_pairs(a.dims, "--dims"),
        dims_scale=_pairs(a.dims_scale, "--dims-scale"),
        registration=a.registration,
        registration_at=_pairs(a.registration_at, "--registration-at"),
        solref=None if a.solref is None else _numbers(a.solref, "--solref"),
        solref_at=_solver_pairs(a.solref_at, "--solref-at"),
        solimp=None if a.solimp is None else _numbers(a.solimp, "--solimp"),
        solimp_at=_solver_pairs(a.solimp_at, "--solimp-at"),
        noise_s=noise if a.noise_s is None else a.noise_s,
        noise_q=noise if a.noise_q is None else a.noise_q,
        seed=int(a.seed),
        latency=a.latency,
        jitter=a.jitter,
        period=a.period if a.plan is not None else None,
    )
    w.check(
        scene,
        label=dict(
            {f: "--" + f.replace("_", "-") for f in ("friction", "mass", "inertia", "friction_value", "registration")},
            **_WORLD_OPTIONS,
        ),
    )
    return w


def _parser():
    ap = argparse.ArgumentParser(
        prog="contactgen simulate", description="Play a resampled plan on a MuJoCo model of the scene (headless)."
    )
    ap.add_argument("scene", help="the scene file (TOML)")
    src = ap.add_mutually_exclusive_group(required=True)
    src.add_argument("--plan", help=".npz with t, s, sd, sdd, q_r, q_r_dot, q_r_ddot (q_r arrays: samples x joints)")
    src.add_argument("--case", help="plan this case of the scene (its name or index) through the Python API")
    ap.add_argument(
        "--param",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="a physical parameter of the scene (e.g. h=0.3); repeatable (with --case: the "
        "case's own values by default)",
    )
    _plan_options(ap)
    _controller_options(ap)
    _world_options(ap)
    for f, v in asdict(Settings()).items():
        if isinstance(v, (int, float)) and not isinstance(v, bool):
            lo, lo_open, hi = _SETTING_RANGES.get(f, (None, False, None))
            ap.add_argument(
                "--" + f.replace("_", "-"), default=v, type=_number(lo, hi, lo_open=lo_open, integer=isinstance(v, int))
            )
    ap.add_argument("--save", help="write the rollout's arrays to this .npz")
    return ap


def _pairs(items, what, nonneg=False):
    """NAME=VALUE pairs of an option (a ValueError naming it)"""
    out = {}
    for kv in items:
        k, eq, v = kv.partition("=")
        if not eq:
            raise ValueError(f"{what} {kv!r}: NAME=VALUE expected")
        try:
            out[k] = float(v)
        except ValueError:
            raise ValueError(f"{what} {kv!r}: {v!r} is not a number") from None
        if not math.isfinite(out[k]) or (nonneg and out[k] < 0):
            raise ValueError(f"{what} {kv!r}: a finite{' non-negative' if nonneg else ''} number is needed")
    return out


def _force_margins(a, fc):
    """--f-min and --f-min-contact: a float (every robot contact) or a dict per contact"""
    if not fc:
        return a.f_min
    sc_ = scene_mod.load(a.scene)
    arm_names = {x.name for x in sc_.arms}
    fm = {c.name: a.f_min for c in sc_.contacts if c.point_body in arm_names or c.edge_body in arm_names}
    return {k: v for k, v in fm.items() if v} | fc


def _package():
    """the package (contactgen.simulate): main calls its plan_case and rollout, so that what
    replaces them there (a test's monkeypatch) is what runs"""
    return sys.modules[__package__]


def _plan_from_case(a, ctl, params):
    """--case: plan it (the controller's ff_margins set from the plan's with --ff-margins);
    returns (plan, the rollout's physical parameters)"""
    from ..api.api import ContactgenError

    dc = _pairs(a.delta_contact, "--delta-contact", nonneg=True)
    fc = _pairs(a.f_min_contact, "--f-min-contact", nonneg=True)
    fm = _force_margins(a, fc)
    pp = _pairs(a.plan_param, "--plan-param")
    if dc and a.delta:
        pp.setdefault(scene_mod.MARGIN_PREFIX + "delta", a.delta)  # the global margin with the per-contact
    if a.ff_margins:  # the plan's friction angle at c: alpha_c - (delta + delta_c)
        names = [c.name for c in scene_mod.load(a.scene).contacts]
        ctl.ff_margins = {
            "f_min": fm if isinstance(fm, dict) else None,
            "delta": {c: a.delta + dc.get(c, 0.0) for c in names},
        }
    try:
        plan, info = _package().plan_case(
            a.scene,
            a.case,
            mode=a.mode,
            f_min=fm,
            delta=dc or a.delta,
            sdd_margin=a.sdd_margin,
            plan_params=pp,
            dt=a.dt,
            period=a.period or 1e-3,
            generated=a.generated,
            f_max=a.f_max,
        )
    except ContactgenError as exc:
        raise ValueError(f"planning case {a.case}: {exc}") from exc
    print(
        f"plan: case {info['case']}, {a.mode} mode, f_min {a.f_min:g} N, delta {a.delta:g}, "
        + "".join(f"delta_{k} {v:g}, " for k, v in dc.items())
        + "".join(f"f_min_{k} {v:g} N, " for k, v in fc.items())
        + (f"f_max {a.f_max:g} N, " if a.f_max else "")
        + f"sdd_margin {a.sdd_margin:g}: duration {info['duration']:.4f} s, "
        f"switches {', '.join(f'{k} at t = {t:.3f}' for k, t, _, _ in info['switches']) or 'none'}"
    )
    if ctl.kind == "c":
        _c_controller(a, ctl, info)
    return plan, dict(info["scene_params"], **params)


def _c_controller(a, ctl, info):
    """--controller c: the C tracker on the plan's scene, parameters and mode (told --track-latency)"""
    from ..api import api
    from .ctrack import CTrack

    lib = api.load(a.generated) if a.generated else api.build(a.scene)
    track = {"latency": a.track_latency} if a.track_latency else None
    ctl.c = CTrack(
        lib,
        info["params"],
        info["mode"],
        track,
        on_violation=a.on_violation,
        act_ticks=int(a.act_ticks),
        plan=info.get("api_plan"),
    )


def _save(path, res):
    np.savez(
        path,
        t=res.t,
        s=res.s,
        s_plan=res.s_plan,
        q=res.q,
        **{f"gap_{k}": v for k, v in res.gap.items()},
        **{f"slip_{k}": v for k, v in res.slip.items()},
        **{f"fn_{k}": v for k, v in res.normal_force.items()},
    )


def main(argv=None) -> int:
    """contactgen simulate SCENE.toml --plan PLAN.npz [options]"""
    a = _parser().parse_args(argv)
    try:
        params = _pairs(a.param, "--param")
        st = Settings(
            **{
                f: getattr(a, f)
                for f, v in asdict(Settings()).items()
                if isinstance(v, (int, float)) and not isinstance(v, bool)
            }
        )
        if not (0.0 <= a.rate_min <= 1.0):
            raise ValueError(f"--rate-min {a.rate_min}: between 0 and 1")
        ctl = Controller(
            kind=a.controller,
            time_constant=a.time_constant,
            rate_min=a.rate_min,
            feedforward=a.feedforward,
            deflection=a.deflection,
        )
        world = _world(a, scene_mod.load(a.scene))
        if a.controller == "c" and a.case is None:
            raise ValueError("--controller c: needs --case (the C tracker plans the case itself)")
        if a.on_violation != "report" and a.controller != "c":
            raise ValueError(f"--on-violation {a.on_violation}: with --controller c only")
        if a.case is not None:
            plan, params = _plan_from_case(a, ctl, params)
        else:
            plan = _load_plan_file(a.plan)
        res = _package().rollout(a.scene, plan, params, st, controller=ctl, world=world)
    except (ValueError, OSError, SceneError) as exc:
        print(f"contactgen simulate: {exc}", file=sys.stderr)
        return 2
    print(res.summary())
    if a.save:
        _save(a.save, res)
    return 0 if res.passed else 1
