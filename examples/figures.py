"""Figures of the paper's example from the generated C (paper_pr) and the
phase-plane integrator (runtime/cc_phase.c), drawn headless into docs/figures/:

  fig3_phase.png  phase portrait of Fig 3 (h = 0.3 l, 0.7 -> pi/2 at rest)
  fig4_phase.png  phase portrait of Fig 4 (h = l, pi/3 -> pi/2 at rest)
  fig4_strip.png  snapshots of block, step and PR arm along the Fig 4 plan
                  (like the paper's Fig 1(iv))

Phase portraits: at each grid point (theta, theta_dot) the two extreme
admissible tangents (theta_dot, theta''_min) and (theta_dot, theta''_max) of
the C bounds (paper mode; normalised in the plot's axes), a grey cross where
the admissible set is empty; the planned trajectory (cc_plan, both modes),
its switch points, and theta_crit = asin(d / (h + 2 w tan alpha)).

The C is loaded through cffi exactly as the tests do (tests/integrator_harness.py).
Run:  .venv/bin/python examples/figures.py [outdir]
"""

import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "tests"))
from integrator_harness import get_lib, SW_ACC_TO_DEC, SW_MVC_POINT, SW_MVC_TOUCH, SW_REST, SW_RETREAT_BRAKE  # noqa: E402

MODES = {"paper": 0, "consistent": 1}
SW_NAMES = {
    SW_ACC_TO_DEC: "forward -> goal curve",
    SW_MVC_TOUCH: "MVC touch",
    SW_MVC_POINT: "MVC switch point",
    SW_RETREAT_BRAKE: "backward -> braking",
    SW_REST: "rest -> forward",
}
SW_MARK = {SW_ACC_TO_DEC: "o", SW_MVC_TOUCH: "^", SW_MVC_POINT: "v", SW_RETREAT_BRAKE: "s", SW_REST: "D"}


def theta_crit(p):
    x = p.d / (p.h + 2 * p.w * math.tan(p.alpha))
    return math.asin(x) if 0 < x < 1 else None


def plan(L, case, mode, dt=1e-3):
    c = L.paper_case(case, MODES[mode])
    cfg = L.config(c["s_min"], c["s_max"], dt)
    st, arr, res, traj = L.plan(
        cfg,
        L.lib.pp_bounds,
        c["ctx"],
        c["start"][0],
        c["start"][1],
        c["goal"][0],
        c["goal"][1],
        cap=100000,
        wcap=400000,
    )
    if st != 0:
        raise RuntimeError("case %d %s: %s" % (case, mode, L.ffi.string(L.lib.cc_status_str(st))))
    return c, arr, res, traj


def phase_portrait(L, case, title, path, s_rng, sd_rng, n_s=34, n_sd=26):
    c, arr_p, res_p, _ = plan(L, case, "paper")
    _, arr_c, res_c, _ = plan(L, case, "consistent")
    fig, ax = plt.subplots(figsize=(13, 6.2), dpi=110)
    S = np.linspace(*s_rng, n_s)
    SD = np.linspace(*sd_rng, n_sd)
    # tangent arrows: unit length in axes fractions (so that they show slopes
    # as seen in the plot), A of the axes long
    xs, ys = (s_rng[1] - s_rng[0]), (sd_rng[1] - sd_rng[0])
    A = 0.75 * min(1.0 / n_s, 1.0 / n_sd)
    seg_lo, seg_hi, bad = [], [], []
    for s in S:
        for sd in SD:
            sd_q = sd if sd != 0 else 1e-9
            st, iv = L.paper_bounds(c, s, sd_q)
            if st != 0 or not iv:
                bad.append((s, sd))
                continue
            for sdd, out in ((iv[0][0], seg_lo), (iv[-1][1], seg_hi)):
                vx, vy = sd / xs, sdd / ys
                nrm = math.hypot(vx, vy) or 1.0
                out.append((s, sd, vx / nrm * A * xs, vy / nrm * A * ys))
    for segs, col, lab in (
        (seg_hi, "tab:red", "tangent (theta_dot, greatest theta'')"),
        (seg_lo, "tab:blue", "tangent (theta_dot, least theta'')"),
    ):
        a = np.array(segs)
        if len(a):
            ax.quiver(
                a[:, 0],
                a[:, 1],
                a[:, 2],
                a[:, 3],
                angles="xy",
                scale_units="xy",
                scale=1.0,
                color=col,
                width=0.0022,
                headwidth=3,
                headlength=3.5,
                headaxislength=3,
                alpha=0.7,
                label=lab,
            )
    if bad:
        b = np.array(bad)
        ax.plot(
            b[:, 0], b[:, 1], "x", color="0.65", ms=4, label="no admissible theta'' (set empty or outside the path)"
        )
    ax.plot(arr_p[:, 1], arr_p[:, 2], "k-", lw=2.2, label="plan, paper mode (T = %.4f s)" % res_p.duration)
    ax.plot(
        arr_c[:, 1],
        arr_c[:, 2],
        "-",
        color="tab:green",
        lw=1.6,
        dashes=(5, 2),
        label="plan, consistent mode (T = %.4f s)" % res_c.duration,
    )
    seen = set()
    for res, col in ((res_p, "k"), (res_c, "tab:green")):
        for i in range(res.n_switch):
            k = res.sw[i].kind
            lab = ("switch: " + SW_NAMES[k]) if (k, col) not in seen and col == "k" else None
            seen.add((k, col))
            ax.plot(res.sw[i].s, res.sw[i].sd, SW_MARK[k], ms=9, mfc="yellow", mec=col, mew=1.5, label=lab, zorder=5)
    ax.plot([c["start"][0]], [0], "*", ms=14, color="tab:purple", label="start", zorder=6)
    ax.plot([c["goal"][0]], [0], "P", ms=12, color="tab:purple", label="goal", zorder=6)
    tc = theta_crit(c["p"])
    if tc is not None and s_rng[0] < tc < s_rng[1]:
        ax.axvline(tc, color="tab:orange", lw=1.8, label="theta_crit = %.4f rad" % tc)
        title += "   (theta_crit = %.4f)" % tc
    else:
        title += "   (no theta_crit for h = %.2f l)" % (c["p"].h / c["p"].l)
    ax.axhline(0, color="0.3", lw=0.6)
    ax.set_xlim(*s_rng)
    ax.set_ylim(*sd_rng)
    ax.set_xlabel("theta (rad)")
    ax.set_ylabel("theta_dot (rad/s)")
    ax.set_title(title)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, framealpha=0.9)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def block_corners(x, y, th, l, w):
    u = np.array([math.cos(th), math.sin(th)])
    v = np.array([-math.sin(th), math.cos(th)])
    c = np.array([x, y])
    return np.array([c - l * u - w * v, c + l * u - w * v, c + l * u + w * v, c - l * u + w * v])


def strip(L, path, n_snap=7):
    c, arr, res, traj = plan(L, 1, "paper")
    p = c["p"]
    ffi = L.ffi
    q = ffi.new("double[5]")
    dq = ffi.new("double[5]")
    ddq = ffi.new("double[5]")
    out = ffi.new("cc_knot *")
    T = res.duration
    times = np.linspace(0, T, n_snap)
    fig, axes = plt.subplots(1, n_snap, figsize=(2.3 * n_snap, 3.9), dpi=110)
    pts = []
    sw_t = [(res.sw[i].t, SW_NAMES[res.sw[i].kind]) for i in range(res.n_switch)]
    for ax, t in zip(axes, times):
        assert L.lib.cc_eval(traj, res.n_knots, t, out) == 0
        st = L.lib.paper_pr_path(p, out.s, q, dq, ddq)
        assert st == 0, st
        x, y, th, q1, q2 = (q[i] for i in range(5))
        # floor and step (the step occupies x >= 0, y <= d)
        ax.fill([-1, 0, 0, 1, 1, -1], [0, 0, p.d, p.d, -0.05, -0.05], color="0.8", zorder=0)
        ax.plot([-1, 0, 0, 1], [0, 0, p.d, p.d], color="0.3", lw=1.2)
        bc = block_corners(x, y, th, p.l, p.w)
        ax.fill(bc[:, 0], bc[:, 1], color="tab:blue", alpha=0.35, zorder=2)
        ax.plot(np.r_[bc[:, 0], bc[0, 0]], np.r_[bc[:, 1], bc[0, 1]], color="tab:blue", lw=1.3, zorder=2)
        # PR arm: rail y = by, carriage at (bx + q1, by), link lr at angle q2
        cx, cy = p.bx + q1, p.by
        fx, fy = cx + p.lr * math.cos(q2), cy + p.lr * math.sin(q2)
        ax.axhline(p.by, color="tab:brown", lw=0.8, ls=":", zorder=1)
        ax.plot([cx - 0.03, cx + 0.03], [cy, cy], color="tab:brown", lw=5, zorder=3)
        ax.plot([cx, fx], [cy, fy], color="tab:red", lw=2.2, zorder=3)
        ax.plot([fx], [fy], "o", color="tab:red", ms=4, zorder=4)
        pts += [tuple(v) for v in bc] + [(cx, cy), (fx, fy), (0.0, p.d)]
        phase = "backward" if out.sd < -1e-9 else ("forward" if out.sd > 1e-9 else "at rest")
        ax.set_title("t = %.3f s\ntheta = %.3f, theta_dot = %+.2f\n(%s)" % (t, out.s, out.sd, phase), fontsize=8)
        ax.set_aspect("equal")
        ax.set_xticks([])
        ax.set_yticks([])
    # common limits that hold every snapshot
    P = np.array(pts)
    lo_x, hi_x = P[:, 0].min() - 0.05, P[:, 0].max() + 0.05
    lo_y, hi_y = -0.05, P[:, 1].max() + 0.05
    for ax in axes:
        ax.set_xlim(lo_x, hi_x)
        ax.set_ylim(lo_y, hi_y)
    fig.suptitle(
        "Fig 4 plan (h = l, paper mode, T = %.4f s): block (blue), step and floor (grey), "
        "PR arm (rail dotted, carriage brown, link red); switches at %s"
        % (T, ", ".join("%.3f s (%s)" % x for x in sw_t)),
        fontsize=9,
    )
    fig.tight_layout(rect=(0, 0, 1, 0.9))
    fig.savefig(path)
    plt.close(fig)
    return path


def main(outdir=None):
    outdir = outdir or os.path.join(ROOT, "docs", "figures")
    os.makedirs(outdir, exist_ok=True)
    L = get_lib()
    files = [
        phase_portrait(
            L,
            0,
            "Fig 3: h = 0.3 l, from rest at 0.7 to pi/2 at rest (admissible tangents: paper mode)",
            os.path.join(outdir, "fig3_phase.png"),
            (0.6, 1.65),
            (-1.0, 3.2),
        ),
        phase_portrait(
            L,
            1,
            "Fig 4: h = l, from rest at pi/3 to pi/2 at rest (admissible tangents: paper mode)",
            os.path.join(outdir, "fig4_phase.png"),
            (0.6, 1.65),
            (-3.0, 3.2),
        ),
        strip(L, os.path.join(outdir, "fig4_strip.png")),
    ]
    for f in files:
        print(f)
    return files


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else None)
