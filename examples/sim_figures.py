"""MuJoCo rollouts of the plans: figures and the measured map of margins
(docs/simulation.md).

    MPLBACKEND=Agg .venv/bin/python examples/sim_figures.py          # figures
    .venv/bin/python examples/sim_figures.py --map                   # + the map

Figures (docs/figures/): sim_fig3.png and sim_fig4.png (and sim_fig4_tracking.png with
sim_fig4.gif: fig4 under sim.tracking_controller), s(t) of the plan and
of the rollout with each contact's state, with and without margins;
sim_fig3.gif, an animation of block, step and arm from the fig3 rollout with
its margin.  --controller-map and --force-bounded: the maps of docs/simulation.md,
"Why fig4 fails".  The map (docs/figures/sim_map.md): every plan (scene, case,
mode, margins) against the neighbourhood of settings of
codegen.simulate.neighbourhood(), pass count and the first reason of each
failure, and the negative controls.
"""

import argparse
import math
import os
import sys
from pathlib import Path

import matplotlib

matplotlib.use(os.environ.get("MPLBACKEND", "Agg"))
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
sys.path[:0] = [str(ROOT), str(ROOT / "tests")]
import sim_plans  # noqa: E402
from codegen.scene import scene as scene_mod  # noqa: E402
from codegen import simulate as sim  # noqa: E402

FIG = ROOT / "docs" / "figures"
# the base servo gains per scene: the RR arm's 1.2 m links need 4x the PR arm's
# revolute gain for the same stiffness at the fingertip
BASE = {"paper_pr": sim.Settings(), "paper_rr": sim.Settings(kp_revolute=4e4)}
MARGIN_THETA = 1.0  # the plan's |s''| bound, chosen by the map below


def load(name):
    return sim_plans.planner(name), scene_mod.load(ROOT / "scenes" / (name + ".toml"))


def states(r):
    """Per contact: 0 touching, 1 separated (gap > 1 mm), 2 slipping (fixed
    contacts: the planner's point slides faster than 1 cm/s)."""
    out = {}
    for c in r.contact_names:
        s = (r.gap[c] > 1e-3).astype(int)
        if c in r.slip:
            v = np.gradient(r.slip[c], r.t)
            s = np.where((s == 0) & (np.abs(v) > 0.01), 2, s)
        out[c] = s
    return out


def plot_rollouts(rows, path, title):
    """rows: (label, plan, rollout)."""
    fig, axes = plt.subplots(len(rows), 1, figsize=(8, 3.2 * len(rows)), squeeze=False)
    colors = {0: "#4a8", 1: "#d44", 2: "#e90"}
    for ax, (lab, plan, r) in zip(axes[:, 0], rows):
        ax.plot(plan.t, plan.s, "k--", lw=1.2, label="plan")
        ax.plot(r.t, r.s, "b", lw=1.5, label="MuJoCo rollout")
        ax.axhline(math.pi / 2, color="grey", lw=0.6)
        ax.axvline(r.t_plan_end, color="grey", lw=0.6, ls=":")
        lo = min(np.min(r.s), np.min(plan.s)) - 0.05
        hi = min(max(np.max(r.s), math.pi / 2) + 0.05, 3.3)
        st = states(r)
        band = (hi - lo) * 0.06
        for k, c in enumerate(r.contact_names):
            y0 = lo - (k + 1) * band * 1.3
            for val, col in colors.items():
                m = st[c] == val
                if m.any():
                    ax.fill_between(r.t, y0, y0 + band, where=m, color=col, step="mid", lw=0)
            ax.text(r.t[-1] * 1.01, y0 + band / 2, c, va="center", fontsize=8)
        ax.set_ylim(lo - (len(r.contact_names) + 0.5) * band * 1.3, hi)
        ax.set_ylabel("theta (rad)")
        ax.set_title(f"{lab}: {'PASS' if r.passed else 'FAIL'}", fontsize=10)
        ax.legend(loc="upper left", fontsize=8)
    axes[-1, 0].set_xlabel("t (s)   [contact bands: green touching, red gap > 1 mm, orange slipping]")
    fig.suptitle(title, fontsize=11)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    print("wrote", path.relative_to(ROOT))


def gif(sc, P, r, info, path, fps=25):
    from matplotlib.animation import FuncAnimation, PillowWriter

    G = sim.Geometry(sc, info["scene_params"])
    d = G.values["d"]
    P_obj = np.array([G.obj_points[k] for k in ("B", "T", "U", "V")])
    fig, ax = plt.subplots(figsize=(6, 4.5))
    ax.set_aspect("equal")
    ax.set_xlim(-1.2, 1.0)
    ax.set_ylim(-0.1, 2.1)
    ax.axhline(0, color="k", lw=1)
    ax.add_patch(plt.Polygon([[0, 0], [0, d], [0.6, d], [0.6, 0]], closed=True, color="#bbb"))
    a0 = G.arms[0]
    if a0["joints"][0]["type"] == "prismatic":
        b, phi = a0["base"][:2], a0["base"][2]
        ax_dir = np.array([[math.cos(phi), -math.sin(phi)], [math.sin(phi), math.cos(phi)]]) @ a0["joints"][0]["axis"]
        ax.plot(*np.array([b - 3 * ax_dir, b + 3 * ax_dir]).T, color="#888", lw=1, ls="-.")
    (blk,) = ax.fill([], [], color="#36c", alpha=0.8)
    (arm,) = ax.plot([], [], "-o", color="#e80", lw=3, ms=4)
    (plan_ln,) = ax.plot([], [], "k--", lw=1)
    txt = ax.text(-1.15, 1.95, "", fontsize=9)
    idx = np.searchsorted(r.t, np.arange(0, r.t[-1], 1.0 / fps))

    def pose_poly(q):
        R = np.array([[math.cos(q[2]), -math.sin(q[2])], [math.sin(q[2]), math.cos(q[2])]])
        return (R @ P_obj.T).T + q[:2]

    def frame(i):
        k = idx[i]
        q = r.q[k]
        blk.set_xy(pose_poly(q))
        joints, (o, phi) = G.arm_frames(0, q[3:])
        pts = [j[0] for j in joints]
        if G.arms[0]["joints"][0]["type"] == "prismatic":
            pts = pts[1:]  # the carriage onwards; the rail is drawn once
        tip = o + np.array([[math.cos(phi), -math.sin(phi)], [math.sin(phi), math.cos(phi)]]) @ next(
            iter(G.arm_points[G.arms[0]["name"]].values())
        )
        pts.append(tip)
        pts = np.array(pts)
        arm.set_data(pts[:, 0], pts[:, 1])
        qp = G.q(np.interp(r.t[k], r.t, r.s_plan))
        pp = pose_poly(qp)
        plan_ln.set_data(np.append(pp[:, 0], pp[0, 0]), np.append(pp[:, 1], pp[0, 1]))
        txt.set_text(f"t = {r.t[k]:.2f} s   theta = {r.s[k]:.3f} (plan {r.s_plan[k]:.3f}, dashed)")
        return blk, arm, plan_ln, txt

    anim = FuncAnimation(fig, frame, frames=len(idx), blit=True)
    anim.save(path, writer=PillowWriter(fps=fps))
    plt.close(fig)
    print("wrote", path.relative_to(ROOT))


def figures():
    FIG.mkdir(parents=True, exist_ok=True)
    P, sc = load("paper_pr")
    st = BASE["paper_pr"]
    z3, i3 = P.plan(0, mode="paper")
    m3, mi3 = P.plan(0, mode="paper", overrides=dict(Theta=MARGIN_THETA))
    r_z3 = sim.rollout(sc, z3, i3["scene_params"], st)
    r_m3 = sim.rollout(sc, m3, mi3["scene_params"], st)
    plot_rollouts(
        [
            ("fig3, zero margin (Theta = 20)", z3, r_z3),
            (f"fig3, acceleration margin (plan with Theta = {MARGIN_THETA:g})", m3, r_m3),
        ],
        FIG / "sim_fig3.png",
        "paper_pr fig3 (h = 0.3 l), paper mode, MuJoCo at " + sim.label(st),
    )
    rows = []
    for mode, delta, th in (("paper", 0.0, 20.0), ("consistent", 0.0, 20.0), ("consistent", 0.1, 10.0)):
        pl, inf = P.plan(1, mode=mode, delta=delta, overrides=dict(Theta=th))
        r = sim.rollout(sc, pl, inf["scene_params"], st)
        rows.append((f"fig4, {mode} mode, delta = {delta:g}, Theta = {th:g}", pl, r))
    pl, inf = P.plan(1, mode="consistent", plan_overrides=dict(margin_fmin_C=2.0))
    r = sim.rollout(sc, pl, inf["scene_params"], st, controller=sim.Controller(feedforward=True))
    rows.append(("fig4, consistent mode, f_min = 2 N, open loop + feed-forward", pl, r))
    plot_rollouts(rows, FIG / "sim_fig4.png", "paper_pr fig4 (h = l), MuJoCo at " + sim.label(st))
    fig4_margins_figure(sc)
    fig4_tracking_figure(sc)
    gif(sc, P, r_m3, mi3, FIG / "sim_fig3.gif")


def fig4_margins_figure(sc):
    """fig4 (consistent mode, 100 N cap) with and without the margins at single contacts
    (docs/simulation.md, "Margins at single contacts"), open loop with the feed-forward
    (within the margins where they are set), at a setting where the margin plan passes
    and at one where it fails: docs/figures/sim_fig4_margins.png"""
    gen = ROOT / "generated" / "paper_pr"
    f = ROOT / "scenes" / "paper_pr.toml"
    cap, ci = sim.plan_case(f, "fig4", mode="consistent", f_max=100.0, generated=gen)
    mar, mi = sim.plan_case(
        f, "fig4", mode="consistent", f_max=100.0, delta={"C": 0.05}, f_min={"A": 3.0}, generated=gen
    )
    ffm = sim.Controller(feedforward=True, ff_margins={"f_min": {"A": 3.0}, "delta": {"C": 0.05}})
    rows = []
    for i in (2, 5):
        st = sim.neighbourhood(BASE["paper_pr"])[i]
        rows.append(
            (
                f"cap 100 N alone, {sim.label(st)}",
                cap,
                sim.rollout(sc, cap, ci["scene_params"], st, controller=sim.Controller(feedforward=True)),
            )
        )
        rows.append(
            (
                f"cap 100 N, delta 0.05 at C, f_min 3 N at A, {sim.label(st)}",
                mar,
                sim.rollout(sc, mar, mi["scene_params"], st, controller=ffm),
            )
        )
    plot_rollouts(
        rows,
        FIG / "sim_fig4_margins.png",
        "paper_pr fig4, consistent mode, open loop + feed-forward (within the margins), MuJoCo",
    )


def fig4_tracking_figure(sc):
    """fig4 with its margins (consistent mode, 100 N cap, 0.05 at C, 3 N at A; commands at
    2 kHz) under sim.tracking_controller, open loop, and the zero-margin plan under the same
    controller, at the hardest setting (dt 1 ms, the soft contact, the stiff servo)
    (docs/simulation.md, "The tracking controller"): docs/figures/sim_fig4_tracking.png, and
    the passing rollout's animation docs/figures/sim_fig4.gif"""
    gen = ROOT / "generated" / "paper_pr"
    f = ROOT / "scenes" / "paper_pr.toml"
    ff = {"f_min": {"A": 3.0}, "delta": {"C": 0.05}}
    mar, mi = sim.plan_case(
        f, "fig4", mode="consistent", f_max=100.0, delta={"C": 0.05}, f_min={"A": 3.0}, generated=gen, period=5e-4
    )
    zero, zi = sim.plan_case(f, "fig4", mode="consistent", generated=gen, period=5e-4)
    st = sim.neighbourhood(BASE["paper_pr"])[1]
    r_t = sim.rollout(sc, mar, mi["scene_params"], st, controller=sim.tracking_controller(ff))
    rows = [
        ("margins, sim.tracking_controller", mar, r_t),
        (
            "margins, open loop + feed-forward within them",
            mar,
            sim.rollout(sc, mar, mi["scene_params"], st, controller=sim.Controller(feedforward=True, ff_margins=ff)),
        ),
        (
            "zero margin, sim.tracking_controller",
            zero,
            sim.rollout(sc, zero, zi["scene_params"], st, controller=sim.tracking_controller()),
        ),
    ]
    plot_rollouts(
        rows,
        FIG / "sim_fig4_tracking.png",
        "paper_pr fig4, consistent mode, commands at 2 kHz, MuJoCo at " + sim.label(st),
    )
    gif(sc, None, r_t, mi, FIG / "sim_fig4.gif")


# ------------------------------------------------------------------------ map
def plans_of_the_map():
    """(scene, label, plan-maker) of every plan the map measures."""
    out = []
    for name in ("paper_pr", "paper_rr"):
        P, _ = load(name)
        thetas = (20.0, 5.0, 2.0, 1.0) if name == "paper_pr" else (20.0, 1.0)
        for th in thetas:
            for delta in (0.0, 0.005) if name == "paper_pr" else (0.0,):
                out.append(
                    (
                        name,
                        f"fig3 paper Theta={th:g} delta={delta:g}",
                        lambda P=P, th=th, delta=delta: P.plan(0, mode="paper", delta=delta, overrides=dict(Theta=th)),
                    )
                )
        for mode in ("paper", "consistent"):
            for th in (20.0, 10.0):
                for delta in (0.0, 0.05, 0.1, 0.2) if name == "paper_pr" else (0.0, 0.1):
                    out.append(
                        (
                            name,
                            f"fig4 {mode} Theta={th:g} delta={delta:g}",
                            lambda P=P, mode=mode, th=th, delta=delta: P.plan(
                                1, mode=mode, delta=delta, overrides=dict(Theta=th)
                            ),
                        )
                    )
    return out


def fmin_plans():
    """(scene, label, plan-maker) of the plans with a least fingertip force f_min at C
    (the generated bounds' margin_fmin_C; the simulator keeps the scene's parameters)."""
    out = []
    for name in ("paper_pr", "paper_rr"):
        P, _ = load(name)
        for th in (20.0, 1.0):
            for fm in (0.2, 0.5, 0.7):
                out.append(
                    (
                        name,
                        f"fig3 paper Theta={th:g} f_min={fm:g}",
                        lambda P=P, th=th, fm=fm: P.plan(
                            0, mode="paper", overrides=dict(Theta=th), plan_overrides=dict(margin_fmin_C=fm)
                        ),
                    )
                )
        if name != "paper_pr":
            continue
        for mode in ("paper", "consistent"):
            for th, fm in ((20.0, 0.5), (20.0, 2.0), (20.0, 5.0), (10.0, 2.0)):
                out.append(
                    (
                        name,
                        f"fig4 {mode} Theta={th:g} f_min={fm:g}",
                        lambda P=P, mode=mode, th=th, fm=fm: P.plan(
                            1, mode=mode, overrides=dict(Theta=th), plan_overrides=dict(margin_fmin_C=fm)
                        ),
                    )
                )
    return out


def negative_controls(P):
    m3, mi3 = P.plan(0, mode="paper", overrides=dict(Theta=MARGIN_THETA))
    f4, fi4 = P.plan(1, mode="paper")
    return [
        ("fig3 margin plan compressed x1.5", P.compressed(0, m3, 1.5, params=P.case(0)[0]), mi3),
        (f"fig4 pushed forward directly (quintic, {f4.duration:.3f} s)", P.direct(1, f4.duration), fi4),
        (f"fig4 pushed forward directly (quintic, {3 * f4.duration:.3f} s)", P.direct(1, 3 * f4.duration), fi4),
    ]


def run_map(out_path, plans=None, controls=True):
    lines = ["| scene | plan | duration (s) | passes | settings that fail: first reason |", "|---|---|---|---|---|"]

    def row(name, lab, plan, info, sc):
        if plan is None:
            lines.append(f"| {name} | {lab} | no plan (status {info['status']}) | - | - |")
            print(lines[-1], flush=True)
            return
        fails, n = [], 0
        for st in sim.neighbourhood(BASE[name]):
            st.record_every = 2
            r = sim.rollout(sc, plan, info["scene_params"], st)
            n += 1
            if not r.passed:
                fails.append(f"{sim.label(st, BASE[name])}: {r.reasons[0]}")
        passes = n - len(fails)
        detail = "; ".join(fails[:2]) + (f"; ... ({len(fails)} in all)" if len(fails) > 2 else "")
        lines.append(f"| {name} | {lab} | {plan.duration:.3f} | {passes}/{n} | {detail} |")
        print(lines[-1], flush=True)

    for name, lab, mk in plans_of_the_map() + fmin_plans() if plans is None else plans:
        P, sc = load(name)
        plan, info = mk()
        row(name, lab, plan, info, sc)
    P, sc = load("paper_pr")
    for lab, plan, info in negative_controls(P) if controls else []:
        row("paper_pr", "negative control: " + lab, plan, info, sc)
    text = (
        "<!-- written by examples/sim_figures.py --map; do not edit -->\n"
        "Settings: codegen.simulate.neighbourhood(): timestep 1 and 0.5 ms x contact (solref "
        "time constant, solimp width) (10 ms, 2 mm) and (5 ms, 1 mm) x servo gains 0.5 and 2 "
        "times the base (PR: 2e4 N/m, 1e4 N m/rad; RR: 4e4 N m/rad).  Criteria: "
        "codegen.simulate.Criteria() (goal within 0.05 rad at the end and through the 0.5 s hold, "
        "|s_dot| < 0.05 at the end, |gap| and slip < 5 mm at every contact).\n\n" + "\n".join(lines) + "\n"
    )
    out_path.write_text(text)
    print("wrote", out_path.relative_to(ROOT))


CONTROLLERS = (
    ("open loop", sim.Controller()),
    ("open loop + feed-forward", sim.Controller(feedforward=True)),
    ("phase (T = 20 ms) + feed-forward", sim.Controller("phase", time_constant=0.02, feedforward=True)),
)


def controller_map(out_path):
    """Every controller of CONTROLLERS against the neighbourhood, for the margin and
    zero-margin plans of fig3, fig4 in both modes (zero margin and f_min = 2 N) and the
    negative controls (docs/simulation.md, "The controller")."""
    P, sc = load("paper_pr")
    m3, mi3 = P.plan(0, mode="paper", overrides=dict(Theta=MARGIN_THETA))
    plans = [
        ("fig3 paper Theta=20 (zero margin)",) + P.plan(0, mode="paper"),
        (f"fig3 paper Theta={MARGIN_THETA:g}", m3, mi3),
        ("fig4 consistent zero margin",) + P.plan(1, mode="consistent"),
        ("fig4 consistent f_min=2",) + P.plan(1, mode="consistent", plan_overrides=dict(margin_fmin_C=2.0)),
        ("fig4 paper zero margin",) + P.plan(1, mode="paper"),
    ]
    f4, fi4 = P.plan(1, mode="paper")
    plans += [
        ("negative: fig3 Theta=1 compressed x1.5", P.compressed(0, m3, 1.5, params=P.case(0)[0]), mi3),
        (f"negative: fig4 direct (quintic, {f4.duration:.3f} s)", P.direct(1, f4.duration), fi4),
    ]
    lines = [
        "| plan | duration (s) | " + " | ".join(c for c, _ in CONTROLLERS) + " |",
        "|---|---|" + "---|" * len(CONTROLLERS),
    ]
    for lab, plan, info in plans:
        cells = []
        for _, ctl in CONTROLLERS:
            n, ends = 0, []
            for st in sim.neighbourhood(BASE["paper_pr"]):
                st.record_every = 2
                r = sim.rollout(sc, plan, info["scene_params"], st, controller=ctl)
                n += r.passed
                ends.append(r.final["s"])
            cells.append(f"{n}/8 (s_end {min(ends):.2f} ... {max(ends):.2f})")
        lines.append(f"| {lab} | {plan.duration:.3f} | " + " | ".join(cells) + " |")
        print(lines[-1], flush=True)
    text = (
        "<!-- written by examples/sim_figures.py --controller-map; do not edit -->\n"
        "paper_pr, the 8 settings of codegen.simulate.neighbourhood(), codegen.simulate.Criteria(); "
        "passes out of 8 and the range of the final s.\n\n" + "\n".join(lines) + "\n"
    )
    out_path.write_text(text)
    print("wrote", out_path.relative_to(ROOT))


FORCE_BOUNDED = (  # (f_max N, margin rad/s^2, f_min at C N, delta rad) of the force-bounded sketch planner
    (50.0, 0.0, 0.0, 0.0),
    (200.0, 0.0, 0.0, 0.0),
    (200.0, 0.5, 2.0, 0.05),
)


def force_bounded_map(out_path):
    """fig4 planned by tests/sim_plans.force_bounded_plan (the rigid model's bounds
    with every contact force capped: what the planner would need) and played with
    the open loop plus feed-forward across the neighbourhood."""
    P, sc = load("paper_pr")
    lines = [
        "| f_max (N) | margin | f_min C (N) | delta | rest at | duration (s) | "
        + " | ".join(c for c, _ in CONTROLLERS[1:])
        + " |",
        "|---|---|---|---|---|---|" + "---|" * 2,
    ]
    for fmax, margin, fmin, delta in FORCE_BOUNDED:
        plan, info = sim_plans.force_bounded_plan(
            ROOT / "scenes" / "paper_pr.toml",
            ROOT / "generated" / "paper_pr",
            1,
            fmax,
            dt=2e-3,
            s_step=0.05,
            margin=margin,
            f_min={"C": fmin} if fmin else None,
            delta=delta,
        )
        head = f"| {fmax:g} | {margin:g} | {fmin:g} | {delta:g} |"
        if plan is None:
            lines.append(
                head + f" no plan (rest tried down to {info['tried'][-1][0] if info['tried'] else '-'}) | - | - | - |"
            )
            print(lines[-1], flush=True)
            continue
        cells = []
        for _, ctl in CONTROLLERS[1:]:
            cells.append(_map_cell(sc, plan, info, ctl))
        lines.append(head + f" {info['s_rest']:.3f} | {plan.duration:.3f} | " + " | ".join(cells) + " |")
        print(lines[-1], flush=True)
    text = (
        "<!-- written by examples/sim_figures.py --force-bounded; do not edit -->\n"
        "paper_pr fig4 planned by tests/sim_plans.py:force_bounded_plan (the rigid model's s'' bounds with "
        "every contact force <= f_max, planner step 2 ms, rest points tried every 0.05 rad below the start), "
        "the 8 settings of codegen.simulate.neighbourhood(); passes out of 8, the range of the final s and "
        "the first failure's first reason.\n\n" + "\n".join(lines) + "\n"
    )
    out_path.write_text(text)
    print("wrote", out_path.relative_to(ROOT))


FMAX_PLANS = (  # (mode, f_max N, Theta rad/s^2, f_min at C N, delta rad, cc_config.sdd_margin rad/s^2):
    # fig4 through cc_plan with margin_fmax
    ("consistent", 100.0, 20.0, 0.0, 0.0, 0.0),
    ("consistent", 150.0, 20.0, 0.0, 0.0, 0.0),
    ("consistent", 200.0, 20.0, 0.0, 0.0, 0.0),
    ("consistent", 200.0, 20.0, 2.0, 0.05, 0.0),
    ("consistent", 100.0, 20.0, 0.0, 0.0, 0.25),
    ("consistent", 100.0, 20.0, 0.0, 0.0, 0.5),
    ("paper", 200.0, 20.0, 0.0, 0.0, 0.0),
)
FMAX_CONTROLLERS = (("open loop", sim.Controller()), ("open loop + feed-forward", sim.Controller(feedforward=True)))


def fmax_map(out_path):
    """fig4 planned through the real pipeline with the force cap (codegen.simulate.plan_case
    with f_max: margin_fmax of the generated bounds, cc_plan) and played across the
    neighbourhood with the controllers of FMAX_CONTROLLERS."""
    P, sc = load("paper_pr")
    lines = [
        "| mode | f_max (N) | Theta | f_min C (N) | delta | sdd_margin | duration (s) | rest at | "
        + " | ".join(c for c, _ in FMAX_CONTROLLERS)
        + " |",
        "|---|---|---|---|---|---|---|---|" + "---|" * 2,
    ]
    for mode, fmax, theta, fmin, delta, margin in FMAX_PLANS:
        head = f"| {mode} | {fmax:g} | {theta:g} | {fmin:g} | {delta:g} | {margin:g} |"
        try:
            plan, info = sim.plan_case(
                ROOT / "scenes" / "paper_pr.toml",
                "fig4",
                mode=mode,
                f_max=fmax,
                f_min=fmin,
                delta=delta,
                plan_params={"Theta": theta},
                sdd_margin=margin,
                generated=ROOT / "generated" / "paper_pr",
            )
        except Exception as exc:  # noqa: BLE001 (api.StatusError: no plan)
            lines.append(head + f" no plan ({exc}) | - | - | - |")
            print(lines[-1], flush=True)
            continue
        rest = [s for k, _, s, _ in info["switches"] if k == "REST"]
        cells = []
        for _, ctl in FMAX_CONTROLLERS:
            cells.append(_map_cell(sc, plan, info, ctl))
        lines.append(
            head + f" {plan.duration:.3f} | {rest[0] if rest else float('nan'):.3f} | " + " | ".join(cells) + " |"
        )
        print(lines[-1], flush=True)
    text = (
        "<!-- written by examples/sim_figures.py --fmax-map; do not edit -->\n"
        "paper_pr fig4 planned by cc_plan through the Python API with the force cap margin_fmax "
        "(every contact's normal force <= f_max in the generated bounds; codegen.simulate.plan_case(..., "
        "f_max=...)), planner step 1 ms, the 8 settings of codegen.simulate.neighbourhood(), "
        "codegen.simulate.Criteria(); passes out of 8, the range of the final s and the first failure's "
        "first reason.\n\n" + "\n".join(lines) + "\n"
    )
    out_path.write_text(text)
    print("wrote", out_path.relative_to(ROOT))


# fig4 with margins at single contacts (margin_delta_<c>, margin_fmin_<c> of the environment's
# contacts): (f_max N, {contact: delta rad}, {contact: f_min N}), consistent mode, Theta 20
CONTACT_PLANS = (
    (100.0, {}, {}),
    (100.0, {"C": 0.05}, {}),
    (100.0, {}, {"A": 3.0, "B": 3.0}),
    (100.0, {"C": 0.05}, {"A": 3.0}),
    (100.0, {"C": 0.05}, {"A": 3.0, "B": 3.0}),
)


def contact_map(out_path):
    """fig4 (consistent mode) planned by cc_plan with the force cap and margins at
    single contacts, across the neighbourhood: open loop with the feed-forward of the
    scene's cones, and the same with the feed-forward's forces inside the plan's margins
    (Controller.ff_margins)."""
    P, sc = load("paper_pr")
    heads = ("open loop + feed-forward", "open loop + feed-forward within the margins")
    lines = [
        "| f_max (N) | delta at | f_min at (N) | duration (s) | rest at | " + " | ".join(heads) + " |",
        "|---|---|---|---|---|" + "---|" * len(heads),
    ]
    for fmax, dc, fm in CONTACT_PLANS:
        head = (
            f"| {fmax:g} | {', '.join(f'{k} {v:g}' for k, v in dc.items()) or '-'} | "
            f"{', '.join(f'{k} {v:g}' for k, v in fm.items()) or '-'} |"
        )
        try:
            plan, info = sim.plan_case(
                ROOT / "scenes" / "paper_pr.toml",
                "fig4",
                mode="consistent",
                f_max=fmax,
                delta=dc or 0.0,
                f_min=fm or 0.0,
                generated=ROOT / "generated" / "paper_pr",
            )
        except Exception as exc:  # noqa: BLE001 (api.StatusError: no plan)
            lines.append(head + f" no plan ({exc}) |" + " - |" * (1 + len(heads)))
            print(lines[-1], flush=True)
            continue
        rest = [(t, s) for k, t, s, _ in info["switches"] if k == "REST"]
        margins = {"f_min": fm or None, "delta": dc or 0.0}
        ctls = (sim.Controller(feedforward=True), sim.Controller(feedforward=True, ff_margins=margins))
        cells = [_map_cell(sc, plan, info, ctl) for ctl in ctls]
        lines.append(
            head + f" {plan.duration:.3f} | {rest[0][1] if rest else float('nan'):.3f} | " + " | ".join(cells) + " |"
        )
        print(lines[-1], flush=True)
    text = (
        "<!-- written by examples/sim_figures.py --contact-map; do not edit -->\n"
        "paper_pr fig4, consistent mode, planned by cc_plan through the Python API with the force cap "
        "margin_fmax and margins at single contacts (margin_delta_<contact>, margin_fmin_<contact>, the "
        "environment's too: codegen.simulate.plan_case(..., delta={...}, f_min={...})), planner step 1 ms, "
        "Theta 20, the 8 settings of codegen.simulate.neighbourhood(), codegen.simulate.Criteria(); passes "
        "out of 8, the range of the final s and the first failure's first reason.\n\n" + "\n".join(lines) + "\n"
    )
    out_path.write_text(text)
    print("wrote", out_path.relative_to(ROOT))


def _map_cell(sc, plan, info, ctl):
    """one cell of a map: the plan under controller ctl in the 8 settings of
    the neighbourhood: passes, the range of the final s, the first failure's
    first reason"""
    n, ends, first = 0, [], ""
    for st in sim.neighbourhood(BASE["paper_pr"]):
        st.record_every = 2
        r = sim.rollout(sc, plan, info["scene_params"], st, controller=ctl)
        n += r.passed
        ends.append(r.final["s"])
        first = first or (r.reasons[0].replace("|", "\\|") if r.reasons else "")
    return f"{n}/8 (s_end {min(ends):.2f} ... {max(ends):.2f}; {first})"


def chatter():
    """The contact onset: a quasi-static push of fig3 (3 s quintic) with the
    impedance starting at 0 (the default) and at 0.95 (a hard onset): how often
    each contact's normal force switches between zero and non-zero in
    t = 0.5..2.5 s, and its peak."""
    P, sc = load("paper_pr")
    p, _, _ = P.case(0)
    for d0 in (0.0, 0.95):
        r = sim.rollout(sc, P.direct(0, 3.0), P.params_dict(p), sim.Settings(solimp_d0=d0))
        w = (r.t > 0.5) & (r.t < 2.5)
        sw = {c: int(np.sum(np.abs(np.diff((r.normal_force[c][w] > 0).astype(int))))) for c in r.contact_names}
        pk = {c: round(float(r.normal_force[c][w].max()), 1) for c in r.contact_names}
        print(f"solimp d0 = {d0:g}: on/off switches {sw}, peak normal force (N) {pk}, {'PASS' if r.passed else 'FAIL'}")


def fig4_trace():
    """Where fig4 fails (default settings): s, the plan, the fingertip's gap,
    slip and |f_t|/f_n at C, the normal forces at A and C."""
    P, sc = load("paper_pr")
    for mode in ("paper", "consistent"):
        pl, info = P.plan(1, mode=mode)
        r = sim.rollout(sc, pl, info["scene_params"])
        sw = [(k, round(t, 3), round(s, 4)) for k, t, s, _ in info["switches"]]
        print(f"fig4 {mode} mode: switches (kind, t, s) {sw}")
        for tq in (0.1, 0.2, 0.3, 0.5, 0.55, 0.6, 0.65, 0.7, 0.8, 1.0):
            k = int(np.searchsorted(r.t, tq))
            ratio = r.tangent_force["C"][k] / r.normal_force["C"][k] if r.normal_force["C"][k] > 1 else float("nan")
            print(
                f"  t = {r.t[k]:.3f}: s = {r.s[k]:.4f} plan {r.s_plan[k]:.4f}; C gap {1e3 * r.gap['C'][k]:+.1f} mm, "
                f"slip {1e3 * r.slip['C'][k]:+.1f} mm, |f_t|/f_n {ratio:.3f}; normal force A "
                f"{r.normal_force['A'][k]:.1f} N, C {r.normal_force['C'][k]:.1f} N"
            )


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--map", action="store_true", help="also measure the map (several minutes)")
    ap.add_argument("--no-figures", action="store_true")
    ap.add_argument(
        "--fmin-map", action="store_true", help="the map of the f_min plans alone (docs/figures/sim_map_fmin.md)"
    )
    ap.add_argument("--chatter", action="store_true", help="the contact-onset comparison")
    ap.add_argument("--fig4-trace", action="store_true", help="where fig4 fails")
    ap.add_argument(
        "--controller-map",
        action="store_true",
        help="the controllers against the neighbourhood (docs/figures/sim_map_controllers.md)",
    )
    ap.add_argument(
        "--force-bounded",
        action="store_true",
        help="fig4 with the force-bounded sketch planner (docs/figures/sim_map_force.md)",
    )
    ap.add_argument(
        "--fmax-map",
        action="store_true",
        help="fig4 planned with the force cap margin_fmax (docs/figures/sim_map_fmax.md)",
    )
    ap.add_argument(
        "--contact-map",
        action="store_true",
        help="fig4 with margins at single contacts (docs/figures/sim_map_contact.md)",
    )
    ap.add_argument(
        "--fig4-margins", action="store_true", help="only the figure of fig4 with the margins at single contacts"
    )
    ap.add_argument(
        "--fig4-tracking",
        action="store_true",
        help="only the figure and animation of fig4 under the tracking controller",
    )
    a = ap.parse_args()
    if a.fig4_tracking:
        P, sc = load("paper_pr")
        fig4_tracking_figure(sc)
        return
    if a.fig4_margins:
        P, sc = load("paper_pr")
        fig4_margins_figure(sc)
        return
    if a.contact_map:
        contact_map(FIG / "sim_map_contact.md")
    if a.fmax_map:
        fmax_map(FIG / "sim_map_fmax.md")
    if a.force_bounded:
        force_bounded_map(FIG / "sim_map_force.md")
    if a.controller_map:
        controller_map(FIG / "sim_map_controllers.md")
    if a.chatter:
        chatter()
    if a.fig4_trace:
        fig4_trace()
    if not a.no_figures:
        figures()
    if a.map:
        run_map(FIG / "sim_map.md")
    if a.fmin_map:
        run_map(FIG / "sim_map_fmin.md", plans=fmin_plans(), controls=False)


if __name__ == "__main__":
    main()
