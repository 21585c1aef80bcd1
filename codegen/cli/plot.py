"""contactgen plot PLAN.json: a saved plan drawn for any scene (matplotlib, headless).

    contactgen plot fig4.json                      # fig4_phase.png, fig4_controls.png, fig4.gif
    contactgen plot fig4.json -o out/fig4 --animation none
    contactgen plot my.json --scene my.toml       # a plan file without the scene's text

- PREFIX_phase.png: the phase plane, the plan's (s, s_dot) with its switch points over the
  max-velocity curve (the largest s_dot with an admissible s'', by bisection on the C bounds);
  below it s'' against time: the plan's and the admissible interval at each knot's (s, s_dot).
- PREFIX_controls.png: the robot's commands q_r, q_r_dot, q_r_ddot against time (cc_resample).
- PREFIX.gif (or .mp4 with ffmpeg): the object, the environment's edges and points and the
  arms along the plan, at --fps frames per second of plan time.

The scene comes from the plan file (Plan.save keeps the scene file's text) or --scene; it is
built (cached) and the plan loaded for it. Existing output files are not overwritten
without --force.
"""

import math
import shutil
import tempfile
from pathlib import Path

import numpy as np


class PlotError(Exception):
    """A plan that cannot be drawn (one line)."""


def _plt():
    """pyplot, headless (Agg) unless a backend was chosen before."""
    import matplotlib

    if "matplotlib.pyplot" not in __import__("sys").modules:
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def scene_for(plan_file, scene_file=None, single=None, cache_dir=None):
    """(Scene, Plan) of a plan file: its scene from --scene or from the text the file keeps."""
    from ..api import api, planfile

    r = planfile.read(plan_file)
    info = r.get(r.data, "scene", dict)
    single = info.get("precision") == "float" if single is None else single
    if scene_file is None:
        if not isinstance(info.get("toml"), str):
            raise PlotError(f"{plan_file}: the plan file does not hold its scene's text: give --scene SCENE.toml")
        tmp = Path(tempfile.mkdtemp(prefix="contactgen-plot-"))
        try:
            scene_file = tmp / Path(str(info.get("file") or "scene.toml")).name
            scene_file.write_text(info["toml"])
            sc = api.build(scene_file, single=single, cache_dir=cache_dir)
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
    else:
        sc = api.build(Path(scene_file), single=single, cache_dir=cache_dir)
    return sc, planfile.load(plan_file, sc, digest=False)


def _mvc_line(sc, plan, n=161):
    from .cli_plan import mvc

    s_min, s_max = sc.range(plan._keep[1])
    s = np.linspace(s_min, s_max, n)
    curve, _ = mvc(sc, plan._keep[1], plan.mode, s)
    return s, curve


def phase_figure(sc, plan, path):
    plt = _plt()
    p = plan._keep[1]
    s, curve = _mvc_line(sc, plan)
    fig, (ax, bx) = plt.subplots(2, 1, figsize=(9, 8))
    top = float(np.nanmax(np.abs(plan.s_dot))) * 1.6 + 1e-9
    ax.fill_between(s, np.minimum(curve, top * 2), top * 2, color="#eee", label="no admissible s'' (above the MVC)")
    ax.plot(s, np.minimum(curve, top * 2), color="#c33", lw=1.5, label="max-velocity curve")
    ax.plot(plan.s, plan.s_dot, color="k", lw=1.5, label=f"plan ({plan.mode}), {plan.duration:.4g} s")
    for w in plan.switches:
        ax.plot(w.s, w.s_dot, "o", ms=6, label=f"{w.name} (t = {w.t:.3g})")
    ax.set_ylim(min(0.0, float(np.min(plan.s_dot)) * 1.2), top)
    ax.set_xlabel("s")
    ax.set_ylabel("s_dot")
    ax.set_title(f"{sc.name}: phase plane")
    ax.legend(fontsize=8, loc="upper left")
    b = sc.bounds(plan.s, plan.s_dot, mode=plan.mode, params=p, check=False)
    lo = np.where(b.n > 0, b.lo[:, 0], np.nan)
    hi = np.where(b.n > 0, b.hi[np.arange(len(b.n)), np.maximum(b.n - 1, 0)], np.nan)
    bx.fill_between(plan.t, lo, hi, color="#9c9", alpha=0.5, label="admissible s'' at the plan's (s, s_dot)")
    bx.plot(plan.t, plan.s_ddot, color="k", lw=1, label="plan's s''")
    bx.set_xlabel("t (s)")
    bx.set_ylabel("s''")
    bx.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def controls_figure(sc, plan, path, period=1e-3):
    plt = _plt()
    r = plan.resample(period)
    fig, axes = plt.subplots(3, 1, figsize=(9, 8), sharex=True)
    for ax, arr, label in zip(axes, (r.q_r, r.q_r_dot, r.q_r_ddot), ("q_r", "q_r_dot", "q_r_ddot")):
        for j in range(arr.shape[1]):
            ax.plot(r.t, arr[:, j], lw=1.2, label=f"joint {j}")
        ax.set_ylabel(label)
        ax.legend(fontsize=8, loc="best")
    axes[0].set_title(f"{sc.name}: the robot's commands (cc_resample, period {period:g} s)")
    axes[-1].set_xlabel("t (s)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _draw_static(ax, G, span):
    """The environment: each edge as a line (a segment where it is one), each point as a dot."""
    for key, e in G.edges.items():
        if key[0] != "environment":
            continue
        if e["segment"]:
            ax.plot(*np.array([e["a"], e["b"]]).T, color="k", lw=1.5)
        else:
            d = np.array([e["normal"][1], -e["normal"][0]])
            ax.plot(*np.array([e["a"] - span * d, e["a"] + span * d]).T, color="k", lw=1.5)
    for pt in G.env_points.values():
        ax.plot(*pt, "k^", ms=7)


def _arm_points(G, i, q_r):
    frames, (o, phi) = G.arm_frames(i, q_r)
    pts = [G.arms[i]["base"][:2]] + [f[0] for f in frames] + [o]
    c, s = math.cos(phi), math.sin(phi)
    pts += [o + np.array([[c, -s], [s, c]]) @ v for v in G.arm_points[G.arms[i]["name"]].values()]
    return np.array(pts)


def animation(sc, plan, path, fps=25):
    """The object and the arms along the plan (GIF by Pillow, MP4 by ffmpeg)."""
    plt = _plt()
    from matplotlib.animation import FFMpegWriter, FuncAnimation, PillowWriter
    from ..scene import scene as scene_mod
    from ..simulate import Geometry

    if str(path).endswith(".mp4") and shutil.which("ffmpeg") is None:
        raise PlotError("an MP4 needs ffmpeg on PATH: install it or use --animation gif")
    G = Geometry(
        scene_mod.parse_bytes(sc.scene_text.encode(), Path(sc.scene_file or "scene.toml")),
        sc.param_dict(plan._keep[1]),
        path=False,
    )
    t = np.arange(0.0, plan.duration, 1.0 / fps)
    t = np.append(t, plan.duration)
    s, _, _ = plan.at(t)
    q = sc.path(s, params=plan._keep[1]).q
    nq_r = sc.sizes["NQ_R"]
    body = _outline(np.array(list(G.obj_points.values())))
    clouds = [(_rot2(qk[2]) @ body.T).T + qk[:2] for qk in q]
    starts = np.cumsum([3] + [len(a["joints"]) for a in G.arms])
    if starts[-1] != 3 + nq_r:
        raise PlotError(f"{sc.name}: the arms' joints ({starts[-1] - 3}) are not the path's {nq_r}")
    arms = [[_arm_points(G, i, qk[starts[i] : starts[i + 1]]) for i in range(len(G.arms))] for qk in q]
    allp = np.vstack([np.vstack(c) for c in clouds] + [np.vstack(a) for a in arms])
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    pad = 0.1 * max(hi - lo) + 1e-3
    fig, ax = plt.subplots(figsize=(6, 5))
    ax.set_aspect("equal")
    ax.set_xlim(lo[0] - pad, hi[0] + pad)
    ax.set_ylim(lo[1] - pad, hi[1] + pad)
    _draw_static(ax, G, 10 * max(hi - lo))
    (blk,) = ax.fill([], [], color="#36c", alpha=0.8)
    lines = [ax.plot([], [], "-o", color="#e80", lw=3, ms=4)[0] for _ in G.arms]
    txt = ax.text(0.02, 0.95, "", transform=ax.transAxes, fontsize=9)

    def frame(k):
        blk.set_xy(clouds[k])
        for ln, pts in zip(lines, arms[k]):
            ln.set_data(pts[:, 0], pts[:, 1])
        txt.set_text(f"t = {t[k]:.3f} s, s = {s[k]:.4f}")
        return [blk, txt] + lines

    anim = FuncAnimation(fig, frame, frames=len(t), blit=True)
    anim.save(str(path), writer=FFMpegWriter(fps=fps) if str(path).endswith(".mp4") else PillowWriter(fps=fps))
    plt.close(fig)
    return len(t)


def _outline(P):
    """The object as drawn: the convex hull of its points (counter-clockwise), a thin bar where they
    lie on one line (its thickness 4 % of their extent)."""
    c = P.mean(axis=0)
    ang = np.arctan2(P[:, 1] - c[1], P[:, 0] - c[0])
    H = P[np.argsort(ang)]
    area = 0.5 * abs(np.sum(H[:, 0] * np.roll(H[:, 1], -1) - np.roll(H[:, 0], -1) * H[:, 1]))
    ext = float(np.max(np.ptp(P, axis=0))) or 1.0
    if area > 1e-6 * ext**2 and len(P) >= 3:
        from scipy.spatial import ConvexHull

        return P[ConvexHull(P).vertices]
    u, v = P[np.argmin(P @ [1.0, 0.3])], P[np.argmax(P @ [1.0, 0.3])]
    d = (v - u) / (np.linalg.norm(v - u) or 1.0)
    nrm = 0.02 * ext * np.array([-d[1], d[0]])
    return np.array([u - nrm, v - nrm, v + nrm, u + nrm])


def _rot2(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s], [s, c]])
