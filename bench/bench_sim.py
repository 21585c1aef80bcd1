"""Benchmark of the MuJoCo rollouts (printed figures, not a timed test).

For each plan of the paper's scenes: its duration and what each margin costs
against the zero-margin plan of the same case and mode; the rollout's wall
time (median of --repeat runs, the whole codegen.simulate.rollout: servo
commands, mj_step, recording of gaps, slip and forces at every step) and the
real-time factor (simulated time, plan plus the 0.5 s hold, over wall time);
the wall time of mj_step alone on the same model for comparison.

Run: .venv/bin/python bench/bench_sim.py [--repeat 3]
"""

import argparse
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path[:0] = [str(ROOT), str(ROOT / "tests")]

import mujoco  # noqa: E402

import sim_plans  # noqa: E402
from codegen.scene import scene as scene_mod  # noqa: E402
from codegen import simulate as sim  # noqa: E402

PLANS = [  # (scene, label, case, mode, delta, Theta of the plan, planner-only params, cc_config fields)
    ("paper_pr", "fig3 zero margin", 0, "paper", 0.0, 20.0, {}, {}),
    ("paper_pr", "fig3 Theta 5", 0, "paper", 0.0, 5.0, {}, {}),
    ("paper_pr", "fig3 Theta 2", 0, "paper", 0.0, 2.0, {}, {}),
    ("paper_pr", "fig3 Theta 1", 0, "paper", 0.0, 1.0, {}, {}),
    ("paper_pr", "fig3 delta 0.005", 0, "paper", 0.005, 20.0, {}, {}),
    ("paper_pr", "fig3 f_min 0.5", 0, "paper", 0.0, 20.0, {"margin_fmin_C": 0.5}, {}),
    ("paper_pr", "fig3 Theta 1 f_min 0.5", 0, "paper", 0.0, 1.0, {"margin_fmin_C": 0.5}, {}),
    ("paper_pr", "fig3 sdd_margin 1", 0, "paper", 0.0, 20.0, {}, {"sdd_margin": 1.0}),
    ("paper_pr", "fig4 zero margin", 1, "consistent", 0.0, 20.0, {}, {}),
    ("paper_pr", "fig4 delta 0.1", 1, "consistent", 0.1, 20.0, {}, {}),
    ("paper_pr", "fig4 delta 0.1 Theta 10", 1, "consistent", 0.1, 10.0, {}, {}),
    ("paper_pr", "fig4 f_min 2", 1, "consistent", 0.0, 20.0, {"margin_fmin_C": 2.0}, {}),
    ("paper_pr", "fig4 sdd_margin 1", 1, "consistent", 0.0, 20.0, {}, {"sdd_margin": 1.0}),
    ("paper_pr", "fig4 cap 100", 1, "consistent", 0.0, 20.0, {"margin_fmax": 100.0}, {}),
    (
        "paper_pr",
        "fig4 cap 100 dC .05 fA 3",
        1,
        "consistent",
        0.0,
        20.0,
        {"margin_fmax": 100.0, "margin_delta_C": 0.05, "margin_fmin_A": 3.0},
        {},
    ),
    ("paper_rr", "fig3 zero margin", 0, "paper", 0.0, 20.0, {}, {}),
    ("paper_rr", "fig3 Theta 1", 0, "paper", 0.0, 1.0, {}, {}),
]
CONTROLLED = [  # (scene, plan label, controller label, controller): wall time of the other controllers
    ("paper_pr", "fig3 Theta 1", "phase", sim.Controller("phase")),
    ("paper_pr", "fig3 Theta 1", "open + feed-forward", sim.Controller(feedforward=True)),
    ("paper_pr", "fig4 zero margin", "open + feed-forward", sim.Controller(feedforward=True)),
    (
        "paper_pr",
        "fig4 cap 100 dC .05 fA 3",
        "open + ff in margins",
        sim.Controller(feedforward=True, ff_margins={"f_min": {"A": 3.0}, "delta": {"C": 0.05}}),
    ),
    (
        "paper_pr",
        "fig4 cap 100 dC .05 fA 3",
        "tracking",  # its 8/8 is at 2 kHz commands; here the 1 kHz plan
        sim.tracking_controller({"f_min": {"A": 3.0}, "delta": {"C": 0.05}}),
    ),
]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args()
    base = {"paper_pr": sim.Settings(), "paper_rr": sim.Settings(kp_revolute=4e4)}
    zero = {}
    print(
        f"MuJoCo {mujoco.__version__}; settings: {sim.label(sim.Settings())} (base gains of each scene), "
        f"hold 0.5 s, median of {a.repeat}"
    )
    print(
        f"{'scene':9s} {'plan':26s} {'duration':>9s} {'cost':>8s} {'verdict':>7s} {'wall':>8s} "
        f"{'RTF':>6s} {'mj_step only':>13s}"
    )
    plans = {}
    for name, lab, case, mode, delta, th, po, cfg in PLANS:
        P = sim_plans.planner(name)
        sc = scene_mod.load(ROOT / "scenes" / (name + ".toml"))
        plan, info = P.plan(case, mode=mode, delta=delta, overrides=dict(Theta=th), plan_overrides=po, config=cfg)
        key = (name, case, mode)
        if plan is None:
            print(f"{name:9s} {lab:26s} no plan (status {info['status']})")
            continue
        plans[(name, lab)] = (sc, plan, info)
        if delta == 0.0 and th == 20.0 and not po and not cfg:
            zero[key] = plan.duration
        cost = f"{plan.duration - zero[key]:+.3f}" if key in zero else "-"
        st = base[name]
        mdl = sim.build_model(sc, info["scene_params"], s0=plan.s[0], q_r0=plan.q_r[0], settings=st)
        walls, r = [], None
        for _ in range(a.repeat):
            r = sim.rollout(sc, plan, info["scene_params"], st, model=mdl)
            walls.append(r.wall_time)
        wall = statistics.median(walls)
        n = int(round(r.t[-1] / st.timestep))
        d = mujoco.MjData(mdl.model)
        d.qpos[:3] = mdl.q0[:3]
        for k, j in enumerate(mdl.arm_joints):
            d.qpos[mdl.model.jnt_qposadr[j]] = mdl.q0[3 + k]
        d.ctrl[:] = mdl.q0[3:]
        t0 = time.perf_counter()
        for _ in range(n):
            mujoco.mj_step(mdl.model, d)
        step_only = time.perf_counter() - t0
        print(
            f"{name:9s} {lab:26s} {plan.duration:8.3f}s {cost:>8s} {'PASS' if r.passed else 'fail':>7s} "
            f"{wall:7.3f}s {r.t[-1] / wall:6.1f} {step_only:12.3f}s"
        )
    print(
        "cost: the plan's duration minus the zero-margin plan's (same scene, case and mode); "
        "RTF: simulated / wall time of the whole rollout"
    )
    print()
    print(f"{'scene':9s} {'plan':26s} {'controller':22s} {'verdict':>7s} {'wall':>8s} {'RTF':>6s}")
    for name, lab, clab, ctl in CONTROLLED:
        if (name, lab) not in plans:
            continue
        sc, plan, info = plans[(name, lab)]
        st = base[name]
        walls = []
        for _ in range(a.repeat):
            r = sim.rollout(sc, plan, info["scene_params"], st, controller=ctl)
            walls.append(r.wall_time)
        wall = statistics.median(walls)
        print(f"{name:9s} {lab:26s} {clab:22s} {'PASS' if r.passed else 'fail':>7s} {wall:7.3f}s {r.t[-1] / wall:6.1f}")
    print("feed-forward: the wall time includes the rigid model's LP at every plan sample (scipy HiGHS)")


if __name__ == "__main__":
    main()
