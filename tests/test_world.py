"""A simulated world apart from the plan (codegen/simulate/world.py, docs/simulation.md, "Worlds
that differ from the model").

References that are not the world's own arithmetic: MuJoCo's compiled model (pair_friction,
body_mass, body_inertia, geom_size, pair_solref, pair_solimp), MuJoCo's collision distance and
the object's box frame for the start pose and the fingertip's offset, the rollout's own record of
the true state for the measurements' latency, numbers recorded on main before the package split
for World(), and the statistics of the recorded measurement errors."""

import inspect
import math
import os
import subprocess
import sys

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco", reason="mujoco is not installed (pip install -e '.[sim]')")

import cload  # noqa: E402
import sim_plans  # noqa: E402
from codegen.scene import scene as scene_mod  # noqa: E402
from codegen import simulate as sim  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PR = os.path.join(ROOT, "scenes", "paper_pr.toml")
FIG4_MARGINS = dict(mode="consistent", f_max=100.0, delta={"C": 0.05}, f_min={"A": 3.0})
FIG4_FF = {"f_min": {"A": 3.0}, "delta": {"C": 0.05}}


@pytest.fixture(scope="module")
def fig3():
    """fig3's acceleration-margin plan (Theta 1, paper mode; tests/test_simulate.py's _margin_plan)"""
    if not cload.available("paper_pr"):
        pytest.skip("generated/paper_pr is missing: run `make generate`")
    plan, info = sim_plans.planner("paper_pr").plan(0, mode="paper", overrides=dict(Theta=1.0))
    assert plan is not None, info
    return plan, info["scene_params"]


def _head(plan, T):
    """the plan's samples up to time T (a shorter rollout where the whole motion is not needed)"""
    k = int(np.searchsorted(plan.t, T)) + 1
    return sim.PlanArrays(
        *(np.asarray(getattr(plan, a))[:k] for a in ("t", "s", "sd", "sdd", "q_r", "q_r_dot", "q_r_ddot"))
    )


def _models(world, plan=None):
    q_r0 = None if plan is None else plan.q_r[0]
    s0 = None if plan is None else plan.s[0]
    return sim.build_model(PR, s0=s0, q_r0=q_r0), sim.build_model(PR, s0=s0, q_r0=q_r0, world=world)


def _pair(m, name):
    return mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_PAIR, name)


def _body(m, name):
    return mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, name)


def _geom(m, name):
    return mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, name)


def _start_data(mdl):
    d = mujoco.MjData(mdl.model)
    d.qpos[:3] = mdl.q0[:3]
    for k, j in enumerate(mdl.arm_joints):
        d.qpos[mdl.model.jnt_qposadr[j]] = mdl.q0[3 + k]
    mujoco.mj_forward(mdl.model, d)
    return d


# --------------------------------------------------------------- World() is today's world
def test_the_default_world_is_the_behaviour_before_the_split(fig3):
    """World() rolls out fig3's margin plan (open loop, default settings) to the numbers main
    gave before codegen/simulate.py became a package (recorded there: bit for bit)."""
    plan, params = fig3
    assert not sim.World().changes_model()
    r = sim.rollout(PR, plan, params, world=sim.World())
    assert r.passed and len(r.t) == 2924
    assert float(r.s[-1]) == 1.5705542310748053
    assert float(np.sum(r.gap["C"])) == -3.027103570755063
    assert float(np.sum(r.normal_force["C"])) == 41057.06439086001
    assert float(np.sum(r.q)) == 1846.4938181652494


def test_a_world_of_identity_values_builds_the_nominal_model():
    """scales of 1 and offsets of 0 take the world's own path (a model built from the world)
    and give the nominal MJCF character for character"""
    w = sim.World(
        friction_at={"C": 1.0},
        mass=1.0,
        inertia=1.0,
        dims={"w": 0.0},
        dims_scale={"l": 1.0},
        registration_at={"C": 0.0},
    )
    assert w.changes_model()
    m0, m1 = _models(w)
    assert m0.xml == m1.xml


# ------------------------------------------------------------- what MuJoCo simulates
def test_friction_scales_and_values_per_contact_and_for_all():
    m0, m1 = _models(sim.World(friction=1.1, friction_at={"C": 1.2}))
    mu = math.tan(0.3)  # the scene's alpha at A, B and C
    for c, k in (("A", 1.1), ("B", 1.1), ("C", 1.2)):
        assert m0.model.pair_friction[_pair(m0.model, c), 0] == pytest.approx(mu, rel=1e-15)
        assert m1.model.pair_friction[_pair(m1.model, c), :2] == pytest.approx([k * mu] * 2, rel=1e-12)
    _, m2 = _models(sim.World(friction_value=0.5, friction_value_at={"B": 0.2}, friction_at={"A": 2.0}))
    got = {c: m2.model.pair_friction[_pair(m2.model, c), 0] for c in "ABC"}
    assert got == pytest.approx({"A": 1.0, "B": 0.2, "C": 0.5}, rel=1e-12)


def test_mass_and_inertia_scale_the_objects_body_only():
    m0, m1 = _models(sim.World(mass=1.1))
    ob0, ob1 = _body(m0.model, "object"), _body(m1.model, "object")
    assert m1.model.body_mass[ob1] == pytest.approx(1.1 * m0.model.body_mass[ob0], rel=1e-12)
    assert m1.model.body_inertia[ob1] == pytest.approx(1.1 * m0.model.body_inertia[ob0], rel=1e-12)
    arm = [b for b in range(m0.model.nbody) if b != ob0]
    assert np.array_equal(m0.model.body_mass[arm], m1.model.body_mass[arm])
    _, m2 = _models(sim.World(mass=0.9, inertia=1.3))
    assert m2.model.body_mass[ob1] == pytest.approx(0.9 * m0.model.body_mass[ob0], rel=1e-12)
    assert m2.model.body_inertia[ob1] == pytest.approx(1.3 * m0.model.body_inertia[ob0], rel=1e-12)


def test_dimensions_change_the_box_and_the_start_pose_touches_the_environment(fig3):
    plan, _ = fig3
    m0, m1 = _models(sim.World(dims={"w": -0.0005}, dims_scale={"l": 1.01}), plan)
    g0, g1 = _geom(m0.model, "object_box"), _geom(m1.model, "object_box")
    assert m1.model.geom_size[g1, 0] == pytest.approx(1.01 * m0.model.geom_size[g0, 0], rel=1e-12)
    assert m1.model.geom_size[g1, 2] == pytest.approx(m0.model.geom_size[g0, 2] - 0.0005, rel=1e-12)
    assert m1.model.geom_size[g1, 1] == m0.model.geom_size[g0, 1]  # the depth across the plane
    # MuJoCo's collision distance at the world's start pose: the block rests on the apex (A) and
    # the floor (B); the fingertip stays at the plan's joints, off the thinner block's face
    d1 = _start_data(m1)
    dist = {c["name"]: mujoco.mj_geomDistance(m1.model, d1, c["g1"], c["g2"], 0.05, None) for c in m1.contacts}
    assert abs(dist["A"]) < 1e-9 and abs(dist["B"]) < 1e-9, dist
    assert dist["C"] > 1e-4, dist
    assert np.array_equal(m1.q0[3:], plan.q_r[0])


def test_registration_puts_the_fingertip_off_its_planned_point_along_the_face(fig3):
    plan, params = fig3
    m0, m1 = _models(sim.World(registration=0.001), plan)
    d0, d1 = _start_data(m0), _start_data(m1)
    tip0, tip1 = d0.geom_xpos[_geom(m0.model, "arm_tip_C")], d1.geom_xpos[_geom(m1.model, "arm_tip_C")]
    # the upper face runs from U to V: the box's -x axis (MuJoCo's frame of the object's geom)
    x_box = d0.geom_xmat[_geom(m0.model, "object_box")].reshape(3, 3)[:, 0]
    assert tip1 - tip0 == pytest.approx(-0.001 * x_box, abs=1e-12)
    assert np.array_equal(m1.q0, m0.q0)  # the object and the joints start where the plan says
    dist = mujoco.mj_geomDistance(m1.model, d1, m1.contacts[2]["g1"], m1.contacts[2]["g2"], 0.05, None)
    assert abs(dist) < 1e-9  # still on the face
    st = sim.Settings(hold=0.0)
    r = sim.rollout(PR, _head(plan, 0.05), params, st, world=sim.World(registration=-0.002))
    assert np.array_equal(r.q[0, 3:], plan.q_r[0]) and np.array_equal(r.measurements["q_r_true"][0], plan.q_r[0])
    assert abs(r.slip["C"][0]) < 1e-9  # the slip counts from where the fingertip starts


def test_solref_and_solimp_per_contact_and_for_all():
    si = (0.1, 0.9, 0.003, 0.4, 3.0)
    m0, m1 = _models(sim.World(solref=(0.02, 0.8), solimp_at={"C": si}, solref_at={"A": (0.004, 1.5)}))
    p = {c: _pair(m1.model, c) for c in "ABC"}
    assert m1.model.pair_solref[p["A"]] == pytest.approx([0.004, 1.5])
    assert m1.model.pair_solref[p["B"]] == pytest.approx([0.02, 0.8])
    assert m1.model.pair_solref[p["C"]] == pytest.approx([0.02, 0.8])
    assert m1.model.pair_solimp[p["C"]] == pytest.approx(si)
    assert np.array_equal(m1.model.pair_solimp[p["A"]], m0.model.pair_solimp[p["A"]])


def test_bad_worlds_are_refused_by_field():
    sc = scene_mod.load(PR)
    for w, msg in (
        (sim.World(friction=0.0), "World.friction"),
        (sim.World(friction_at={"Q": 1.1}), "no contact 'Q'"),
        (sim.World(mass=math.nan), "World.mass"),
        (sim.World(dims={"d": 0.1}), "'d' is not a parameter"),
        (sim.World(registration_at={"A": 0.001}), "'A' is not a robot contact"),
        (sim.World(noise_s=-1.0), "World.noise_s"),
        (sim.World(latency=-0.1), "World.latency"),
        (sim.World(period=0.0), "World.period"),
        (sim.World(seed=-1), "World.seed"),
        (sim.World(solref=(0.01,)), "World.solref"),
        (sim.World(solimp_at={"C": (0.5, 0.4, 0.002, 0.5, 2)}), "World.solimp_at: C"),
    ):
        with pytest.raises(ValueError, match=msg):
            w.check(sc)


# ------------------------------------------------------- the controller sees measurements only
def _replay(r, plan, model, ctl, st):
    """the commands a fresh law of ctl on model gives for the rollout's recorded measurements"""
    period = float(plan.t[1] - plan.t[0])
    steps = max(1, int(round(period / st.timestep)))
    law = sim.make_law(ctl, plan, model, st, period, steps * st.timestep)
    m = r.measurements
    out = []
    for k in range(len(m["t"])):
        c = law.command(
            sim.Measurement(float(m["t"][k]), float(m["s"][k]), float(m["t_s"][k]), m["q_r"][k], float(m["t_q"][k]))
        )
        out.append(np.concatenate([c.q, [c.plan_time, c.rate], c.tau_ff]))
    return np.array(out)


def test_the_controller_sees_the_world_only_through_measurements(fig3):
    """The control law's interface is Measurement in, Command out; replaying a rollout's recorded
    measurements through a fresh law on the nominal model gives its commands exactly, in a world
    of other friction, mass and dimensions with noisy, late sensing; a law on the world's own
    model gives other commands (the deflection and the feed-forward use the object's mass)."""
    assert list(inspect.signature(sim.ControlLaw.command).parameters) == ["self", "m"]
    assert inspect.signature(sim.ControlLaw.command).parameters["m"].annotation is sim.Measurement
    plan, params = fig3
    plan = _head(plan, 0.6)
    st = sim.Settings(hold=0.05)
    ctl = sim.Controller("phase", time_constant=0.05, rate_min=0.5, feedforward=True, deflection=True)
    w = sim.World(friction=1.1, mass=1.3, dims={"w": 0.0003}, noise_s=1e-3, noise_q=1e-4, latency=2e-3, seed=3)
    r = sim.rollout(PR, plan, params, st, controller=ctl, world=w)
    got = np.column_stack([r.commands["q"], r.commands["plan_time"], r.commands["rate"], r.commands["tau_ff"]])
    nominal = sim.build_model(PR, params, s0=plan.s[0], q_r0=plan.q_r[0], settings=st)
    assert np.array_equal(_replay(r, plan, nominal, ctl, st), got)
    true = sim.build_model(PR, params, s0=plan.s[0], q_r0=plan.q_r[0], settings=st, world=w)
    assert not np.array_equal(_replay(r, plan, true, ctl, st), got)


def test_an_open_loop_rollout_does_not_depend_on_what_is_measured(fig3):
    """open loop without the feed-forward: the noise and the latency change the measurements, not
    the motion (the world's physics are the nominal ones)"""
    plan, params = fig3
    plan = _head(plan, 0.6)
    st = sim.Settings(hold=0.05)
    r0 = sim.rollout(PR, plan, params, st)
    r1 = sim.rollout(PR, plan, params, st, world=sim.World(noise_s=0.01, noise_q=0.01, latency=0.005, seed=1))
    assert np.array_equal(r0.q, r1.q) and np.array_equal(r0.gap["C"], r1.gap["C"])
    assert not np.array_equal(r0.measurements["s"], r1.measurements["s"])


# ----------------------------------------------------------------- noise, latency, period
def test_noise_is_gaussian_with_the_stated_deviation_and_reproducible_by_seed(fig3):
    plan, params = fig3
    plan = _head(plan, 1.0)
    st = sim.Settings(timestep=5e-4, hold=0.1)  # open loop: a measurement every engine step
    w = sim.World(noise_s=1e-3, noise_q=2e-3, seed=11)
    r = sim.rollout(PR, plan, params, st, world=w)
    m = r.measurements
    es, eq = m["s"] - m["s_true"], (m["q_r"] - m["q_r_true"]).ravel()
    n = len(es)
    assert n > 2000
    # the sample deviation of n Gaussian draws is within 10 % (about 7 standard errors,
    # 1 / sqrt(2 n)) and the mean within 4 standard errors of 0
    assert np.std(es) == pytest.approx(1e-3, rel=0.1) and abs(np.mean(es)) < 4e-3 / math.sqrt(n)
    assert np.std(eq) == pytest.approx(2e-3, rel=0.1) and abs(np.mean(eq)) < 8e-3 / math.sqrt(len(eq))
    # normal, not uniform: about 68 % within one deviation, 95 % within two
    assert np.mean(np.abs(es) < 1e-3) == pytest.approx(0.683, abs=0.03)
    assert np.mean(np.abs(es) < 2e-3) == pytest.approx(0.954, abs=0.015)
    again = sim.rollout(PR, plan, params, st, world=w)
    assert np.array_equal(again.measurements["s"], m["s"]) and np.array_equal(again.measurements["q_r"], m["q_r"])
    other = sim.rollout(PR, plan, params, st, world=sim.World(noise_s=1e-3, noise_q=2e-3, seed=12))
    assert not np.array_equal(other.measurements["s"], m["s"])


def test_latency_delays_every_measurement_by_the_stated_time(fig3):
    """with the engine at 0.5 ms and 2 ms of latency, every measurement after the first 2 ms is
    the rollout's own record of s taken 2 ms (at most one engine step more) before it arrives;
    with 1 ms of jitter the delays spread over [2, 3.5) ms"""
    plan, params = fig3
    plan = _head(plan, 0.5)
    st = sim.Settings(timestep=5e-4, hold=0.05)
    r = sim.rollout(PR, plan, params, st, world=sim.World(latency=2e-3))
    m = r.measurements
    late = m["t"] >= 2e-3
    delay = m["t"][late] - m["t_s"][late]
    assert np.all(delay >= 2e-3 - 1e-9) and np.all(delay < 2e-3 + 5e-4 - 1e-9), (delay.min(), delay.max())
    rec = {round(t, 9): s for t, s in zip(r.t, r.s)}
    assert all(rec[round(ts, 9)] == s for ts, s in zip(m["t_s"][late], m["s"][late]))
    assert np.any(m["s"][late] != np.interp(m["t"][late], r.t, r.s))  # late is not now: the block moves
    rj = sim.rollout(PR, plan, params, st, world=sim.World(latency=2e-3, jitter=1e-3, seed=5))
    mj = rj.measurements
    dj = (mj["t"] - mj["t_s"])[mj["t"] >= 3.5e-3]
    assert np.all(dj >= 2e-3 - 1e-9) and np.all(dj < 3.5e-3 - 1e-9) and dj.max() - dj.min() > 5e-4


def test_the_command_period_sets_the_controllers_ticks(fig3):
    """World(period=2 ms) with the plan at 1 ms: the controller measures and commands every 2 ms
    (4 engine steps of 0.5 ms), and the servo reference in the records changes only then"""
    plan, params = fig3
    plan = _head(plan, 0.5)
    st = sim.Settings(timestep=5e-4, hold=0.05)
    r = sim.rollout(PR, plan, params, st, world=sim.World(period=2e-3))
    assert np.diff(r.measurements["t"]) == pytest.approx(np.full(len(r.measurements["t"]) - 1, 2e-3), abs=1e-9)
    # a record follows its engine step: a command of the tick at t shows first at t + 0.5 ms
    ticks = r.t[1:][np.any(np.diff(r.q_ref, axis=0) != 0, axis=1)] - 5e-4
    assert len(ticks) > 100 and np.allclose(ticks / 2e-3, np.round(ticks / 2e-3), atol=1e-6)
    r0 = sim.rollout(PR, plan, params, st)
    assert len(r0.measurements["t"]) > 3.5 * len(r.measurements["t"])


# ---------------------------------------------------------------------- the command line
def test_the_command_line_takes_every_world_axis(fig3, tmp_path, capsys):
    plan, _ = fig3
    f = tmp_path / "plan.npz"
    np.savez(
        f, t=plan.t, s=plan.s, sd=plan.sd, sdd=plan.sdd, q_r=plan.q_r, q_r_dot=plan.q_r_dot, q_r_ddot=plan.q_r_ddot
    )
    seen = {}
    real = sim.rollout

    def spy(*a, **kw):
        seen["world"] = kw["world"]
        return real(*a, **kw)

    args = [PR, "--plan", str(f), "--param", "h=0.3", "--hold", "0.1"]
    world = [
        "--friction",
        "1.1",
        "--friction-at",
        "C=1.2",
        "--mass",
        "0.9",
        "--dims",
        "w=-0.0005",
        "--registration",
        "0.001",
        "--noise",
        "0.001",
        "--noise-q",
        "0.0005",
        "--latency",
        "0.002",
        "--jitter",
        "0.001",
        "--seed",
        "4",
        "--period",
        "0.002",
        "--solref",
        "0.02,1",
        "--solimp-at",
        "C=0,0.9,0.002,0.5,2",
    ]
    mp = pytest.MonkeyPatch()
    mp.setattr(sim, "rollout", spy)
    try:
        assert sim.main(args + world) in (0, 1)
    finally:
        mp.undo()
    assert capsys.readouterr().out.startswith(("PASS", "FAIL"))
    assert seen["world"] == sim.World(
        friction=1.1,
        friction_at={"C": 1.2},
        mass=0.9,
        dims={"w": -0.0005},
        registration=0.001,
        noise_s=0.001,
        noise_q=0.0005,
        latency=0.002,
        jitter=0.001,
        seed=4,
        period=0.002,
        solref=(0.02, 1.0),
        solimp_at={"C": (0.0, 0.9, 0.002, 0.5, 2.0)},
    )


@pytest.mark.parametrize(
    "option, value",
    [
        ("--friction", "0"),
        ("--friction-at", "C=x"),
        ("--friction-at", "Q=1.2"),
        ("--friction-value-at", "C=-1"),
        ("--mass", "-1"),
        ("--inertia", "nan"),
        ("--dims", "d=0.001"),
        ("--dims-scale", "w=0"),
        ("--registration", "inf"),
        ("--registration-at", "A=0.001"),
        ("--noise", "-1"),
        ("--latency", "nan"),
        ("--jitter", "2"),
        ("--seed", "1.5"),
        ("--period", "0"),
        ("--solref", "0.01"),
        ("--solimp-at", "C=0,0.95"),
    ],
)
def test_the_command_line_refuses_a_bad_world_value_by_name(option, value, capsys):
    """one line naming the option, exit status 2, before anything runs (the plan file is missing)"""
    try:
        status = sim.main([PR, "--plan", "/nonexistent.npz", option, value])
    except SystemExit as exc:  # argparse's own refusal
        status = exc.code
    assert status == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert option in err[-1] and "nonexistent" not in err[-1] and "Traceback" not in "\n".join(err), err


def test_python_m_contactgen_simulate_runs_the_command_line():
    p = subprocess.run(
        [sys.executable, "-m", "contactgen.simulate", PR, "--plan", "/nonexistent.npz", "--friction", "0"],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=300,
    )
    assert p.returncode == 2 and "argument --friction" in p.stderr.strip().splitlines()[-1], p.stderr


# ------------------------------------------------ issue 22's table: fig4 under the tracking controller
def _fig4():
    gen = os.path.join(ROOT, "generated", "paper_pr")
    plan, info = sim.plan_case(PR, "fig4", generated=gen, period=5e-4, **FIG4_MARGINS)
    return plan, info["scene_params"], sim.tracking_controller(FIG4_FF)


@pytest.mark.slow
def test_fig4_fails_with_ten_percent_more_friction_at_every_contact():
    """Issue 22's measured row: fig4's margin plan (consistent mode, 100 N cap, 0.05 at C, 3 N at
    A, commands at 2 kHz) under the tracking controller, which passes settings 1, 2 and 5 of the
    neighbourhood in the nominal world, fails all three with every friction coefficient x1.1
    (0/3), C slipping 18 mm (docs/simulation.md, "Worlds that differ from the model")."""
    plan, params, ctl = _fig4()
    for i in (1, 2, 5):
        st = sim.neighbourhood()[i]
        st.record_every = 2
        r = sim.rollout(PR, plan, params, st, controller=ctl, world=sim.World(friction=1.1))
        assert not r.passed, sim.label(st)
        # the slip at C, 18 mm (measured 18.2-18.3 mm, at t = 1.41 s; nominal: 2.4-3.8 mm)
        assert 15e-3 < np.abs(r.slip["C"]).max() < 21e-3, (sim.label(st), r.reasons)


@pytest.mark.slow
def test_fig4_passes_with_ten_percent_more_mass():
    """The same plan and controller in a world with the block's mass (and inertia) x1.1: 3/3."""
    plan, params, ctl = _fig4()
    for i in (1, 2, 5):
        st = sim.neighbourhood()[i]
        st.record_every = 2
        r = sim.rollout(PR, plan, params, st, controller=ctl, world=sim.World(mass=1.1))
        assert r.passed, (sim.label(st), r.reasons)
