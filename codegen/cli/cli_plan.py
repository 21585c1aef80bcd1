"""contactgen plan and contactgen check: a plan of one's own scene, and a scene's report, from the
command line (the scene is generated and compiled in the cache: nothing is written beside it).

    contactgen plan scenes/paper_pr.toml --case fig4 -o fig4.json
    contactgen plan my.toml --start 0.2 --goal 0.8,0 --param mu=0.4 --mode consistent -o my.json
    contactgen check my.toml

plan: exit 0 with an OK plan (written with -o), 1 when the planner finds none (its status and
where it failed printed), 2 for a mistake (one line). check: exit 0 when every case's start and
goal are admissible, 1 when one is not, 2 for a mistake.
"""

import math
import threading
import time
from pathlib import Path

from .cli import UsageError

PROGRESS_EVERY = 5.0  # seconds between "still planning" lines


def _number(text, what):
    try:
        v = float(text)
    except ValueError:
        raise UsageError(f"{what}: {text!r} is not a number") from None
    if not math.isfinite(v):
        raise UsageError(f"{what}: {text!r} is not finite")
    return v


def _state(text, what):
    """'s' (at rest) or 's,s_dot'."""
    parts = text.split(",")
    if len(parts) not in (1, 2):
        raise UsageError(f"{what}: expected s or s,s_dot, got {text!r}")
    vals = [_number(x, what) for x in parts]
    return (vals[0], vals[1] if len(vals) == 2 else 0.0)


def _params(scene, items):
    """--param k=v ... over the defaults; an unknown name is refused with the scene's names."""
    out = {}
    for it in items or []:
        k, sep, v = it.partition("=")
        if not sep or not k:
            raise UsageError(f"--param: expected NAME=VALUE, got {it!r}")
        if k not in scene.param_names:
            raise UsageError(
                f"--param {k}: not a parameter of {scene.name} (parameters: {', '.join(scene.param_names)})"
            )
        out[k] = _number(v, f"--param {k}")
    return out


def _positive(text):
    import argparse

    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not (math.isfinite(v) and v > 0):
        raise argparse.ArgumentTypeError(f"{text!r}: expected a finite number above 0")
    return v


def _points(text):
    import argparse

    if not text.isdigit() or not 3 <= int(text) <= 100000:
        raise argparse.ArgumentTypeError(f"{text!r}: expected an integer from 3 to 100000")
    return int(text)


def add_parsers(sub):
    add_plot_parser(sub)
    p = sub.add_parser("plan", help="plan a case (or a start and goal) of a scene; write the plan as JSON")
    p.add_argument("scene", metavar="SCENE.toml")
    p.add_argument("--case", help="a case of the scene file by name or index (default: the first)")
    p.add_argument("--start", help="s or s,s_dot (instead of the case's start)")
    p.add_argument("--goal", help="s or s,s_dot (instead of the case's goal)")
    p.add_argument("--param", action="append", metavar="NAME=VALUE", help="a parameter over the case's (repeatable)")
    p.add_argument(
        "--mode",
        choices=("consistent", "paper"),
        default="consistent",
        help="sliding-direction mode (default: consistent; paper keeps forward friction edges)",
    )
    p.add_argument("--dt", type=_positive, default=1e-3, help="integration step (s; 1e-3)")
    p.add_argument("--single", action="store_true", help="plan with the float build")
    p.add_argument("-o", "--out", help='write the plan here (JSON, docs/python-api.md "Plans")')
    p.add_argument("--force", action="store_true", help="overwrite a file at -o that is not a contactgen plan")
    p.add_argument("--cache-dir", help="contactgen's cache (default: ~/.cache/contactgen)")
    c = sub.add_parser("check", help="check a scene: reach, each case's start and goal, the max-velocity curve")
    c.add_argument("scene", metavar="SCENE.toml")
    c.add_argument("--param", action="append", metavar="NAME=VALUE", help="a parameter over the defaults")
    c.add_argument("--mode", choices=("consistent", "paper"), default="consistent")
    c.add_argument("--points", type=_points, default=101, help="points along the path (default 101)")
    c.add_argument("--single", action="store_true", help="check the float build")
    c.add_argument("--cache-dir", help="contactgen's cache (default: ~/.cache/contactgen)")


def add_plot_parser(sub):
    p = sub.add_parser("plot", help="draw a saved plan: phase plane with the MVC, commands, an animation")
    p.add_argument("plan", metavar="PLAN.json")
    p.add_argument("--scene", help="the scene file (default: the text the plan file keeps)")
    p.add_argument("-o", "--out", help="prefix of the files written (default: the plan file's, without .json)")
    p.add_argument("--animation", choices=("gif", "mp4", "none"), default="gif", help="the motion (default gif)")
    p.add_argument("--fps", type=_points, default=25, help="frames per second of plan time (default 25)")
    p.add_argument("--force", action="store_true", help="overwrite existing output files")
    p.add_argument("--cache-dir", help="contactgen's cache (default: ~/.cache/contactgen)")


def cmd_plot(args, stdout, stderr):
    from . import plot

    prefix = Path(args.out) if args.out else Path(args.plan).with_suffix("")
    outs = [Path(f"{prefix}_phase.png"), Path(f"{prefix}_controls.png")]
    if args.animation != "none":
        outs.append(Path(f"{prefix}.{args.animation}"))
    if not prefix.parent.is_dir():
        raise UsageError(f"-o {prefix}: no directory {prefix.parent}")
    for f in outs:
        if f.exists() and not args.force:
            raise UsageError(f"{f}: exists: choose another -o, or --force")
    try:
        sc, plan = plot.scene_for(args.plan, args.scene, cache_dir=args.cache_dir)
        plot.phase_figure(sc, plan, outs[0])
        plot.controls_figure(sc, plan, outs[1])
        if args.animation != "none":
            plot.animation(sc, plan, outs[2], fps=args.fps)
    except plot.PlotError as e:
        raise UsageError(str(e)) from None
    for f in outs:
        print(f"wrote {f}", file=stdout)
    return 0


def _build(args):
    from ..api import api

    return api.build(Path(args.scene), single=args.single, cache_dir=args.cache_dir)


def _problem(sc, args):
    """(case name or None, params struct, start, goal) from --case, --start, --goal, --param."""
    name = None
    if sc.ncases == 0 and (args.start is None or args.goal is None):
        raise UsageError(f"{args.scene}: the scene has no cases: give --start and --goal")
    if sc.ncases:
        key = args.case if args.case is not None else 0
        if isinstance(key, str) and key.isdigit() and key not in sc.case_names:
            key = int(key)
        try:
            c = sc.case(key)
        except KeyError as e:
            raise UsageError(f"--case: {e.args[0]}") from None
        name = key if isinstance(key, str) else sc.case_names[key]
        params, start, goal = c.params, c.start, c.goal
    else:
        params, start, goal = sc.params(), None, None
    for k, v in _params(sc, args.param).items():
        setattr(params, k, v)
    start = _state(args.start, "--start") if args.start is not None else start
    goal = _state(args.goal, "--goal") if args.goal is not None else goal
    return name, params, start, goal


def _writable(path, force):
    """Refuse to overwrite a file that is not a contactgen plan (unless force)."""
    from ..api import planfile

    path = Path(path)
    if path.is_dir():
        raise UsageError(f"-o {path}: a directory")
    if path.exists() and not force:
        try:
            planfile.read(path)
        except planfile.PlanFileError:
            raise UsageError(
                f"-o {path}: exists and is not a contactgen plan: choose another name, or --force"
            ) from None


def _plan_with_progress(sc, start, goal, args, params, stream):
    """Scene.plan in a thread, a line every PROGRESS_EVERY seconds while it runs."""
    box = {}

    def work():
        try:
            box["plan"] = sc.plan(start, goal, dt=args.dt, mode=args.mode, params=params, check=False)
        except BaseException as e:  # noqa: BLE001 - handed to the main thread
            box["error"] = e

    t0 = time.monotonic()
    th = threading.Thread(target=work, daemon=True)
    th.start()
    while th.is_alive():
        th.join(PROGRESS_EVERY)
        if th.is_alive():
            print(f"  still planning ({time.monotonic() - t0:.0f} s)", file=stream, flush=True)
    if "error" in box:
        raise box["error"]
    return box["plan"], time.monotonic() - t0


def run(args, stdout, stderr):
    """plan or check; a contactgen error (a status, the compiler, the cache, a plan file) is one line."""
    from ..api import api, planfile

    try:
        return {"plan": cmd_plan, "check": cmd_check, "plot": cmd_plot}[args.cmd](args, stdout, stderr)
    except (api.ContactgenError, planfile.PlanFileError) as e:
        raise UsageError(str(e).splitlines()[0] if str(e) else type(e).__name__) from None


def cmd_plan(args, stdout, stderr):
    if args.out:
        _writable(args.out, args.force)
    sc = _build(args)
    name, params, start, goal = _problem(sc, args)
    what = f"case {name}" if name and args.start is None and args.goal is None else "plan"
    print(
        f"{sc.name} ({sc.real}), {what}: from (s, s_dot) = {_fmt(start)} to {_fmt(goal)}, mode {args.mode}, "
        f"dt {args.dt:g}",
        file=stdout,
        flush=True,
    )
    plan, secs = _plan_with_progress(sc, start, goal, args, params, stderr)
    if not plan.ok:
        print(
            f"no plan: {plan.message} (planner phase {plan.phase_name}, at (s, s_dot) = "
            f"{_fmt((plan.fail_s, plan.fail_sd))}; {secs:.2f} s)",
            file=stdout,
        )
        return 1
    sw = ", ".join(f"{w.name} at t = {w.t:.4g}" for w in plan.switches) or "none"
    print(
        f"OK: duration {plan.duration:.6g} s, {plan.n_knots} knots, switches: {sw} (planned in {secs:.2f} s)",
        file=stdout,
    )
    if plan.backward_sliding:
        lo, hi = plan.backward_sliding
        print(f"warning: paper mode, backward over a sliding contact for s in [{lo:.6g}, {hi:.6g}]", file=stdout)
    if args.out:
        plan.save(args.out)
        print(f"wrote {args.out}", file=stdout)
    return 0


def _fmt(state):
    return f"({state[0]:.6g}, {state[1]:.6g})"


def _reach(sc, params, points):
    """s grid over the range and the path's status at each point."""
    import numpy as np

    s_min, s_max = sc.range(params)
    s = np.linspace(s_min, s_max, points)
    st = [sc.fn("path")(params, float(x), *(sc.ffi.new(f"{sc.real}[{sc.sizes['NQ']}]") for _ in range(3))) for x in s]
    return s, np.array(st)


def _spans(s, mask):
    """[(lo, hi)] of the runs of True in mask over the grid s."""
    out, start = [], None
    for i, m in enumerate(mask):
        if m and start is None:
            start = i
        if (not m or i == len(mask) - 1) and start is not None:
            end = i if m else i - 1
            out.append((float(s[start]), float(s[end])))
            start = None
    return out


def mvc(sc, params, mode, s, sd_max=1e3, iters=50):
    """The max-velocity curve at each s: the largest s_dot >= 0 with admissible s'' (bisection on
    the bounds' status; 0 where none is admissible at rest, sd_max where still admissible there),
    and whether s'' is admissible at rest."""
    import numpy as np

    lo, hi = np.zeros(len(s)), np.full(len(s), float(sd_max))
    rest = sc.bounds(s, 0.0 * s, mode=mode, params=params, check=False).status == 0
    top = sc.bounds(s, hi, mode=mode, params=params, check=False).status == 0
    for _ in range(iters):
        mid = 0.5 * (lo + hi)
        ok = sc.bounds(s, mid, mode=mode, params=params, check=False).status == 0
        lo, hi = np.where(ok, mid, lo), np.where(ok, hi, mid)
    return np.where(top, sd_max, np.where(rest, lo, 0.0)), rest


def cmd_check(args, stdout, stderr):
    sc = _build(args)
    params = sc.params(**_params(sc, args.param))
    try:
        sc.check_params(params)
    except Exception as e:  # noqa: BLE001 - StatusError: names the parameter at fault
        raise UsageError(f"{args.scene}: {e}") from None
    s, st = _reach(sc, params, args.points)
    ok = st == 0
    print(f"{sc.name} ({sc.real}): the scene derives and compiles; path s in [{s[0]:.6g}, {s[-1]:.6g}]", file=stdout)
    print(
        f"reach: the path answers at {ok.sum()}/{len(s)} points"
        + "".join(f"; not in [{a:.6g}, {b:.6g}]" for a, b in _spans(s, ~ok)),
        file=stdout,
    )
    curve, rest = mvc(sc, params, args.mode, s[ok])
    if ok.any():
        top = "unbounded somewhere" if curve.max() >= 1e3 else f"{curve.max():.6g}"
        print(
            f"max-velocity curve ({args.mode}): s_dot from {curve.min():.6g} to {top}; admissible at "
            f"rest at {rest.sum()}/{ok.sum()} points"
            + "".join(f"; none at rest in [{a:.6g}, {b:.6g}]" for a, b in _spans(s[ok], ~rest)),
            file=stdout,
        )
    bad = 0
    for i, name in enumerate(sc.case_names):
        c = sc.case(i)
        for k, v in _params(sc, args.param).items():
            setattr(c.params, k, v)
        res = [sc.bounds(x[0], x[1], mode=args.mode, params=c.params, check=False) for x in (c.start, c.goal)]
        verdict = ["admissible" if r.status == 0 else f"not admissible (status {int(r.status)})" for r in res]
        bad += sum(int(r.status) != 0 for r in res)
        print(f"case {name}: start {_fmt(c.start)} {verdict[0]}, goal {_fmt(c.goal)} {verdict[1]}", file=stdout)
    return 1 if bad else 0
