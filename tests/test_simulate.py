"""MuJoCo rollouts of the plans (codegen/simulate.py, docs/simulation.md).

References that do not reuse the simulator's own numbers: MuJoCo's collision
geometry (mj_geomDistance) for the touching pose, the generated C's
NAME_path for the start configuration, the generated bounds (through the
planner) for the block's free motion, the scene file for the friction.
"""

import math
import os

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco", reason="mujoco is not installed (pip install -e '.[sim]')")

import cload  # noqa: E402
import sim_plans  # noqa: E402
from codegen.scene import scene as scene_mod  # noqa: E402
from codegen import simulate as sim  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def scene_file(name):
    return os.path.join(ROOT, "scenes", name + ".toml")


@pytest.fixture(scope="module")
def pr():
    if not cload.available("paper_pr"):
        pytest.skip("generated/paper_pr is missing: run `make generate`")
    return sim_plans.planner("paper_pr"), scene_mod.load(scene_file("paper_pr"))


@pytest.fixture(scope="module")
def rr():
    if not cload.available("paper_rr"):
        pytest.skip("generated/paper_rr is missing: run `make generate`")
    return sim_plans.planner("paper_rr"), scene_mod.load(scene_file("paper_rr"))


def _mj_distance(mdl, q):
    """Signed distance of every contact pair by MuJoCo's collision code at configuration q."""
    m = mdl.model
    d = mujoco.MjData(m)
    d.qpos[:3] = q[:3]
    for k, j in enumerate(mdl.arm_joints):
        d.qpos[m.jnt_qposadr[j]] = q[3 + k]
    mujoco.mj_forward(m, d)
    return {c["name"]: mujoco.mj_geomDistance(m, d, c["g1"], c["g2"], 0.05, None) for c in mdl.contacts}


@pytest.mark.parametrize("name,case", [("paper_pr", 0), ("paper_pr", 1), ("paper_rr", 0), ("paper_rr", 1)])
def test_start_pose_is_the_touching_pose_by_mujocos_collision_geometry(name, case, request):
    P, sc = request.getfixturevalue("pr" if name == "paper_pr" else "rr")
    p, start, _ = P.case(case)
    mdl = sim.build_model(sc, P.params_dict(p), s0=start[0])
    dist = _mj_distance(mdl, mdl.q0)
    for c, v in dist.items():
        assert abs(v) < 1e-6, f"{name} case {case}: contact {c} is {v:.3e} m from touching at the start"
    # and it is a real constraint: 1 mm off the path opens or closes the gaps
    q = mdl.q0.copy()
    q[1] += 1e-3
    lifted = _mj_distance(mdl, q)
    assert lifted["B"] == pytest.approx(1e-3, abs=1e-6), lifted


def test_start_configuration_matches_the_generated_path(pr):
    P, sc = pr
    L = cload.load("paper_pr")
    for i, h in ((0, 0.3), (1, 1.0)):
        p, start, _ = P.case(i)
        G = sim.Geometry(sc, P.params_dict(p))
        for s in (start[0], 1.2, 1.5):
            st, q, dq, _ = L.path(L.params(h=h), s)
            assert st == 0
            np.testing.assert_allclose(G.q(s), q, atol=1e-12, err_msg=f"case {i}, s = {s}")
            np.testing.assert_allclose(G.dq(s), dq, atol=1e-9, err_msg=f"case {i}, s = {s}")


def test_friction_is_the_scenes_not_the_planners(pr):
    P, sc = pr
    plan, info = P.plan(1, mode="consistent", delta=0.1)
    assert info["params"]["alpha"] == pytest.approx(0.2)
    mdl = sim.build_model(sc, info["scene_params"], s0=plan.s[0], q_r0=plan.q_r[0])
    m = mdl.model
    assert m.npair == 3
    for k in range(m.npair):
        assert m.pair_friction[k, 0] == pytest.approx(math.tan(0.3), rel=1e-12)
        assert m.pair_friction[k, 1] == pytest.approx(math.tan(0.3), rel=1e-12)


def test_arm_is_a_servo_with_force_limits_not_a_kinematic_drive(pr):
    P, sc = pr
    p, start, _ = P.case(0)
    st = sim.Settings(kp_prismatic=3e4, kp_revolute=7e3, force_limit=111.0, torque_limit=22.0)
    mdl = sim.build_model(sc, P.params_dict(p), s0=start[0], settings=st)
    m = mdl.model
    assert m.nmocap == 0 and m.nu == 2
    assert list(m.actuator_gainprm[:, 0]) == [3e4, 7e3]
    assert list(m.actuator_forcerange[:, 1]) == [111.0, 22.0]
    assert np.all(m.actuator_biasprm[:, 2] < 0), "servo damping"
    # the held arm yields to a load: 10 N on the prismatic joint moves it by about 10 / kp
    d = mujoco.MjData(m)
    d.qpos[3:] = mdl.q0[3:]
    d.qpos[:3] = mdl.q0[:3] + np.array([5.0, 0, 0])  # the block far away
    d.ctrl[:] = mdl.q0[3:]
    d.qfrc_applied[3] = 10.0
    for _ in range(3000):
        mujoco.mj_step(m, d)
    assert d.qpos[3] - mdl.q0[3] == pytest.approx(10.0 / 3e4, rel=0.02)


def test_free_backward_motion_follows_the_generated_bounds(pr):
    """Consistent-mode fig4 starts by letting the block fall back with no force
    at the fingertip (the least s'' of the bounds).  MuJoCo's block, with the
    arm following the plan, does the same to within 5 mrad for 0.45 s."""
    P, sc = pr
    plan, info = P.plan(1, mode="consistent")
    r = sim.rollout(sc, plan, info["scene_params"])
    w = r.t < 0.45
    err = np.max(np.abs(r.s[w] - r.s_plan[w]))
    assert err < 5e-3, f"free backward motion off the plan by {err:.4f} rad"
    assert r.s_plan[w][-1] < plan.s[0] - 0.15, "the plan does fall back"
    assert np.max(r.normal_force["C"][w]) < 1.0, "no fingertip force while falling back"


def test_slow_direct_push_passes_and_the_same_push_fast_fails(pr):
    """A quasi-static push (5 s) of fig3 passes: the model can do the task.
    The same path in 0.4 s breaks contact."""
    P, sc = pr
    p, _, _ = P.case(0)
    slow = sim.rollout(sc, P.direct(0, 5.0), P.params_dict(p))
    assert slow.passed, slow.summary()
    fast = sim.rollout(sc, P.direct(0, 0.4), P.params_dict(p))
    assert not fast.passed, fast.summary()


def _margin_plan(P, theta_plan=1.0):
    plan, info = P.plan(0, mode="paper", overrides=dict(Theta=theta_plan))
    assert plan is not None, info
    return plan, info


def test_fig3_with_the_acceleration_margin_passes_at_the_default_settings(pr):
    P, sc = pr
    plan, info = _margin_plan(P)
    r = sim.rollout(sc, plan, info["scene_params"])
    assert r.passed, r.summary()
    assert abs(r.s[-1] - math.pi / 2) < 0.05
    # and the zero-margin plan does not
    plan0, info0 = P.plan(0, mode="paper")
    r0 = sim.rollout(sc, plan0, info0["scene_params"])
    assert not r0.passed, r0.summary()


@pytest.mark.slow
def test_fig3_margin_passes_and_negative_controls_fail_across_the_neighbourhood(pr):
    P, sc = pr
    plan, info = _margin_plan(P)
    params = info["scene_params"]
    zero, _ = P.plan(0, mode="paper")
    fast = P.compressed(0, plan, 1.5, params=P.case(0)[0])
    f4plan, f4info = P.plan(1, mode="paper")
    direct = P.direct(1, f4plan.duration)
    f4p = f4info["scene_params"]
    bad = []
    for st in sim.neighbourhood():
        r = sim.rollout(sc, plan, params, st)
        if not r.passed:
            bad.append(f"margin plan fails at {sim.label(st)}: {r.reasons}")
        for what, pl, pp in (
            ("zero margin", zero, params),
            ("compressed x1.5", fast, params),
            ("fig4 direct", direct, f4p),
        ):
            if sim.rollout(sc, pl, pp, st).passed:
                bad.append(f"{what} passes at {sim.label(st)}")
    assert not bad, "\n".join(bad)


def test_cli_plays_a_saved_plan(pr, tmp_path, capsys):
    P, sc = pr
    plan, info = _margin_plan(P)
    f = tmp_path / "plan.npz"
    np.savez(
        f, t=plan.t, s=plan.s, sd=plan.sd, sdd=plan.sdd, q_r=plan.q_r, q_r_dot=plan.q_r_dot, q_r_ddot=plan.q_r_ddot
    )
    assert (
        sim.main([scene_file("paper_pr"), "--plan", str(f), "--param", "h=0.3", "--save", str(tmp_path / "out.npz")])
        == 0
    )
    out = capsys.readouterr().out
    assert out.startswith("PASS")
    z = np.load(tmp_path / "out.npz")
    assert abs(z["s"][-1] - math.pi / 2) < 0.05
    # the physical h decides: the plan for h = 0.3 l played on h = l does not pass
    assert sim.main([scene_file("paper_pr"), "--plan", str(f), "--param", "h=1.0"]) in (1, 2)
    assert sim.main([scene_file("paper_pr"), "--plan", str(tmp_path / "missing.npz")]) == 2
    assert sim.main([scene_file("paper_pr"), "--plan", str(f), "--param", "nope=1"]) == 2


# ------------------------------------------------------ the rigid model, the controllers
def _lib(name="paper_pr"):
    from contactgen.api import api

    return api.load(os.path.join(ROOT, "generated", name))


@pytest.mark.parametrize("case", [0, 1])
def test_rigid_model_of_the_feedforward_matches_the_generated_bounds(pr, case):
    """codegen.simulate's own Newton-Euler LP (numpy and scipy on the scene's
    geometry, no generated code) gives the generated C's consistent-mode bounds
    at 40 phase points of each case, and its forces balance the object."""
    P, sc = pr
    lib = _lib()
    c = lib.case(case)
    G = sim.Geometry(sc, lib.param_dict(c.params))
    smin, smax = lib.range(c.params)
    rng = np.random.default_rng(13 + case)
    s = rng.uniform(smin + 0.02, smax - 0.02, 40)
    sd = rng.uniform(-2.5, 2.5, 40)
    b = lib.bounds(s, sd, mode="consistent", params=c.params)
    checked = 0
    for i in range(40):
        if b.status[i] != 0 or b.n[i] != 1 or abs(sd[i]) < 1e-3:
            continue
        iv = sim.rigid_sdd_interval(G, s[i], sd[i], 1 if sd[i] > 0 else -1, theta=float(c.params.Theta))
        assert iv is not None, (s[i], sd[i])
        np.testing.assert_allclose(iv, (b.lo[i, 0], b.hi[i, 0]), atol=1e-7, err_msg=f"s = {s[i]}, s_dot = {sd[i]}")
        mid = 0.5 * (iv[0] + iv[1])
        f, resid = sim.rigid_contact_forces(G, s[i], sd[i], mid)
        assert resid == 0.0
        # Newton-Euler by hand: the sum of the forces and the gravity is m a
        dq, ddq = G.dq(s[i]), G.ddq(s[i])
        acc = dq[:3] * mid + ddq[:3] * sd[i] ** 2
        np.testing.assert_allclose(sum(f.values()) + G.mass * G.gravity, G.mass * acc[:2], atol=1e-7)
        checked += 1
    assert checked >= 25


@pytest.mark.parametrize("case,f_max", [(0, 20.0), (1, 100.0), (1, 40.0)])
def test_rigid_model_with_a_normal_force_cap_matches_the_generated_capped_bounds(pr, case, f_max):
    """The simulator's Newton-Euler LP with every normal force <= f_max (cap="normal")
    against the generated bounds with margin_fmax = f_max (the LP of runtime/cc_lp.c),
    consistent mode, 40 random phase points; some of them empty in both."""
    P, sc = pr
    lib = _lib()
    c = lib.case(case)
    G = sim.Geometry(sc, lib.param_dict(c.params))
    d = lib.param_dict(c.params)
    d["margin_fmax"] = f_max
    p = lib.params(**d)
    smin, smax = lib.range(p)
    rng = np.random.default_rng(29 + case)
    s = rng.uniform(smin + 0.02, smax - 0.02, 40)
    sd = rng.uniform(-2.5, 2.5, 40)
    b = lib.bounds(s, sd, mode="consistent", params=p)
    checked = empty = 0
    for i in range(40):
        if abs(sd[i]) < 1e-3 or b.status[i] not in (0, 1):
            continue
        iv = sim.rigid_sdd_interval(
            G, s[i], sd[i], 1 if sd[i] > 0 else -1, f_max=f_max, theta=float(p.Theta), cap="normal"
        )
        if b.status[i] == 1:
            assert iv is None or iv[1] - iv[0] < 1e-7, (s[i], sd[i], iv)
            empty += 1
            continue
        assert iv is not None, (s[i], sd[i])
        np.testing.assert_allclose(iv, (b.lo[i, 0], b.hi[i, 0]), atol=1e-6, err_msg=f"s = {s[i]}, s_dot = {sd[i]}")
        checked += 1
    assert checked >= 15


def test_fig4_plans_need_wedge_forces_the_bounds_do_not_cap(pr):
    """Why fig4 fails (docs/simulation.md): its plan rides Theta through the
    self-locking wedge, where the rigid model needs kilonewtons at the fingertip;
    with every contact force capped at 50 N, the block cannot be pushed forward
    from rest at theta = 0.75 at all, nor accelerated forward at 0.95 at 1 rad/s."""
    P, sc = pr
    plan, info = P.plan(1, mode="consistent")
    G = sim.Geometry(sc, info["scene_params"])
    k = np.arange(0, len(plan.t), 4)
    fC = [np.linalg.norm(sim.rigid_contact_forces(G, plan.s[i], plan.sd[i], plan.sdd[i])[0]["C"]) for i in k]
    assert max(fC) > 1000.0, max(fC)
    assert sim.rigid_sdd_interval(G, 0.75, 0.0, +1, theta=20.0) == pytest.approx((-20.0, 20.0))
    assert sim.rigid_sdd_interval(G, 0.75, 0.0, +1, f_max=50.0, theta=20.0)[1] < 0
    assert sim.rigid_sdd_interval(G, 0.95, 1.0, +1, f_max=50.0, theta=20.0)[1] < -5


def test_phase_controller_indexes_the_commands_by_the_blocks_progress(pr):
    """The time-scaling feedback plays the fig3 margin plan to the goal at the
    default settings; its plan time runs behind the clock (the block lags the
    servo), and the default controller is still the open loop in time."""
    P, sc = pr
    plan, info = _margin_plan(P)
    r = sim.rollout(sc, plan, info["scene_params"], controller=sim.Controller("phase"))
    assert r.passed, r.summary()
    assert r.t_plan_end > plan.duration + 0.05
    r_open = sim.rollout(sc, plan, info["scene_params"])
    assert r_open.t_plan_end == pytest.approx(plan.duration)
    with pytest.raises(ValueError, match="controller kind"):
        sim.rollout(sc, plan, info["scene_params"], controller=sim.Controller("closed"))


def test_phase_controller_keeps_time_with_commands_faster_than_the_engine_step(pr):
    """With commands every 0.5 ms and the engine stepping 1 ms, the time-scaling feedback
    (updated once a step) advances its plan time by the step, not by the command period:
    the plan ends when it does with 1 ms commands (it ran at half speed, ending near twice
    the duration, before the fix)."""
    P, sc = pr
    f = scene_file("paper_pr")
    ends = []
    for period in (1e-3, 5e-4):
        plan, info = sim.plan_case(
            f,
            "fig3",
            mode="paper",
            plan_params={"Theta": 1.0},
            period=period,
            generated=os.path.join(ROOT, "generated", "paper_pr"),
        )
        r = sim.rollout(f, plan, info["scene_params"], sim.Settings(timestep=1e-3), controller=sim.Controller("phase"))
        ends.append(r.t_plan_end)
    assert ends[1] == pytest.approx(ends[0], rel=0.02), ends
    assert ends[0] < 1.2 * plan.duration, (ends, plan.duration)


@pytest.mark.slow
def test_fig4_fails_with_every_controller(pr):
    """fig4 (consistent mode, zero margin and f_min = 2 N) fails at the default
    settings open loop, with the rigid model's feed-forward, and with the
    time-scaling feedback and the feed-forward."""
    P, sc = pr
    for po in ({}, {"margin_fmin_C": 2.0}):
        plan, info = P.plan(1, mode="consistent", plan_overrides=po)
        for ctl in (
            sim.Controller(),
            sim.Controller(feedforward=True),
            sim.Controller("phase", time_constant=0.02, feedforward=True),
        ):
            r = sim.rollout(sc, plan, info["scene_params"], controller=ctl)
            assert not r.passed, (po, ctl)
            assert abs(r.s[-1] - math.pi / 2) > 0.3, (po, ctl, r.s[-1])


@pytest.mark.slow
def test_fig4_with_margins_at_single_contacts_passes_where_the_capped_plan_alone_fails(pr):
    """fig4 (consistent mode, every normal force <= 100 N) planned with a friction margin of
    0.05 at the fingertip C alone and 3 N of least normal force at the apex A
    (docs/simulation.md, "Margins at single contacts"), played open loop with the
    feed-forward's forces inside those margins: it passes in the four settings of the
    neighbourhood where it does (dt 1 ms and 0.5 ms with the stiff contact, dt 0.5 ms with
    the soft one, at gain 0.5; dt 1 ms stiff at gain 2) and the capped plan without the two
    margins fails in each of them (docs/figures/sim_map_contact.md: 4/8 against 0/8)."""
    gen = os.path.join(ROOT, "generated", "paper_pr")
    f = scene_file("paper_pr")
    plan, info = sim.plan_case(
        f, "fig4", mode="consistent", f_max=100.0, delta={"C": 0.05}, f_min={"A": 3.0}, generated=gen
    )
    assert info["params"]["margin_delta_C"] == 0.05 and info["params"]["margin_fmin_A"] == 3.0
    assert info["params"]["margin_fmin_C"] == 0.0 and info["params"]["margin_delta"] == 0.0
    plan0, info0 = sim.plan_case(f, "fig4", mode="consistent", f_max=100.0, generated=gen)
    ctl = sim.Controller(feedforward=True, ff_margins={"f_min": {"A": 3.0}, "delta": {"C": 0.05}})
    settings = sim.neighbourhood()
    for i in (2, 3, 4, 6):
        st = settings[i]
        st.record_every = 2
        r = sim.rollout(f, plan, info["scene_params"], st, controller=ctl)
        assert r.passed, (sim.label(st), r.reasons)
        r0 = sim.rollout(f, plan0, info0["scene_params"], st, controller=sim.Controller(feedforward=True))
        assert not r0.passed, sim.label(st)
    # commands at 2 kHz (the plan resampled at 0.5 ms): the stiff servo at dt 0.5 ms and the
    # soft contact passes too (5/8); with 1 kHz commands it fails there (C slips 27 mm)
    fast, finfo = sim.plan_case(
        f, "fig4", mode="consistent", f_max=100.0, delta={"C": 0.05}, f_min={"A": 3.0}, generated=gen, period=5e-4
    )
    st = settings[7]
    st.record_every = 2
    assert not sim.rollout(f, plan, info["scene_params"], st, controller=ctl).passed
    r = sim.rollout(f, fast, finfo["scene_params"], st, controller=ctl)
    assert r.passed, (sim.label(st), r.reasons)


def test_retimed_push_starts_stay_inside_the_generated_bounds(pr):
    """The two re-timings of fig4's push start (docs/simulation.md, "The push's start"): a
    jerk-limited brake before the rest (plan_case(brake_ramp=...)) and a force cap ramped up
    after it (push_f0, push_ramp).  Before the re-timed stretch the samples are the plan's
    own (resample_knots is cc_resample of the same knots); on it every knot is inside the
    generated bounds of the plan's margins to 1e-7 and every sample to 1e-5 (s'' linear
    between knots, the bounds curved), the ramped cap's samples also inside the bounds of
    their own lower cap; the replanned rest of the push is the planner's."""
    from codegen.api import api

    gen = os.path.join(ROOT, "generated", "paper_pr")
    f = scene_file("paper_pr")
    kw = dict(mode="consistent", f_max=100.0, delta={"C": 0.05}, f_min={"A": 3.0}, generated=gen)
    plan0, info0 = sim.plan_case(f, "fig4", **kw)
    lib = api.load(gen)
    v0 = sim.bounds_violation(lib, info0["params"], "consistent", plan0.s, plan0.sd, plan0.sdd)
    brake, bi = sim.plan_case(f, "fig4", brake_ramp=0.02, **kw)
    push, pi = sim.plan_case(f, "fig4", push_f0=50.0, push_ramp=0.01, **kw)
    rb, rp = bi["retime"], pi["retime"]
    # the brake: s'' rises over 20 ms (943 rad/s^3) from earlier on the coast to the same rest
    assert rb["t0"] < [t for k, t, _, _ in info0["switches"] if k == "RETREAT_BRAKE"][0] < rb["t1"]
    assert 0 <= rb["plan_rest_s"] - rb["rest_s"] <= 1e-6 and rb["jerk"] == pytest.approx(943, abs=1)
    assert bi["duration"] - info0["duration"] == pytest.approx(0.0014, abs=2e-4)
    # the ramped cap: from the rest (s 0.4472) to s + 0.01 at 50 ... 100 N, 104 ms slower
    assert rp["t0"] == pytest.approx([t for k, t, _, _ in info0["switches"] if k == "REST"][0])
    assert pi["duration"] - info0["duration"] == pytest.approx(0.104, abs=2e-3)
    for plan, info in ((brake, bi), (push, pi)):
        ri = info["retime"]
        before = plan.t < ri["t0"] - 1e-3
        n = int(before.sum())
        assert n > 1000 and np.array_equal(plan.t[:n], plan0.t[:n])
        for a, b in ((plan.s, plan0.s), (plan.sd, plan0.sd), (plan.sdd, plan0.sdd), (plan.q_r, plan0.q_r)):
            assert np.array_equal(a[:n], b[:n])
        v = sim.bounds_violation(lib, info["params"], "consistent", plan.s, plan.sd, plan.sdd)
        seg = (plan.t >= ri["t0"]) & (plan.t <= ri["t1"])
        assert seg.sum() > 20 and v[seg].max() <= 1e-5 and info["bounds_violation_retimed"] == v[seg].max()
        K = info["knots"]
        kseg = (K[:, 0] > ri["t0"]) & (K[:, 0] < ri["t1"])
        assert sim.bounds_violation(lib, info["params"], "consistent", *K[kseg, 1:].T).max() <= 1e-7
        assert v.max() <= v0.max()  # elsewhere: the planner's own samples (0.030 at the push's end)
    # below about 31 N the fingertip cannot start the wedged block forward (s'' <= 0 at the rest)
    with pytest.raises(api.ContactgenError, match="greatest s'' at the rest is -0.0491"):
        sim.plan_case(f, "fig4", push_f0=30.0, push_ramp=0.002, **kw)
    # the ramped cap's samples are inside the bounds of their own cap
    seg = (push.t > rp["t0"]) & (push.t <= rp["t1"])
    for s, sd, sdd in zip(push.s[seg], push.sd[seg], push.sdd[seg]):
        cap = 50.0 + 50.0 * min((s - rp["rest_s"]) / 0.01, 1.0)
        p = dict(pi["params"], margin_fmax=cap)
        # (between knots s'' is linear, the bound curved: 2e-7 at the first sample)
        assert sim.bounds_violation(lib, p, "consistent", [s], [sd], [sdd])[0] <= 1e-5, (s, cap)


def test_cli_plans_a_case_itself(pr, capsys):
    gen = os.path.join(ROOT, "generated", "paper_pr")
    f = scene_file("paper_pr")
    assert sim.main([f, "--case", "fig3", "--mode", "paper", "--plan-param", "Theta=1", "--generated", gen]) == 0
    out = capsys.readouterr().out
    assert out.startswith("plan: case fig3, paper mode") and "duration 2.42" in out and "\nPASS" in out
    # the margins reach the planner: f_min 0.5 N plans longer (2.684 s, docs/simulation.md)
    assert (
        sim.main([f, "--case", "0", "--mode", "paper", "--plan-param", "Theta=1", "--f-min", "0.5", "--generated", gen])
        == 0
    )
    assert "duration 2.68" in capsys.readouterr().out
    assert sim.main([f, "--case", "fig3", "--mode", "paper", "--generated", gen]) == 1  # zero margin
    assert "\nFAIL" in capsys.readouterr().out
    # the force cap reaches the planner: fig4 (consistent) with f_max 200 N plans longer than without
    # (1.176 s against 1.053 s: tests/test_fmax.py, docs/simulation.md) and fails in the rollout
    assert sim.main([f, "--case", "fig4", "--mode", "consistent", "--f-max", "200", "--generated", gen]) == 1
    out = capsys.readouterr().out
    assert "f_max 200 N" in out and "duration 1.17" in out and "\nFAIL" in out, out
    with pytest.raises(SystemExit) as e:  # argparse: a negative cap is refused by the option's name
        sim.main([f, "--case", "fig4", "--f-max=-1", "--generated", gen])
    assert e.value.code == 2 and "argument --f-max" in capsys.readouterr().err
    assert sim.main([f, "--case", "nope", "--generated", gen]) == 2
    assert sim.main([f, "--case", "fig3", "--mode", "paper", "--delta", "0.05", "--generated", gen]) == 2  # no plan
    with pytest.raises(SystemExit) as e:  # argparse: --plan and --case exclude each other
        sim.main([f, "--case", "fig3", "--plan", "x.npz"])
    assert e.value.code == 2
    capsys.readouterr()


def test_fig3_consistent_mode_plans_the_same_and_passes(pr):
    """fig3 goes forward only, so both friction senses give the same plan (the
    acceptance in paper mode holds in consistent mode with the same rollouts)."""
    P, sc = pr
    a, _ = _margin_plan(P)
    b, info = P.plan(0, mode="consistent", overrides=dict(Theta=1.0))
    np.testing.assert_allclose(b.s, a.s, atol=1e-9)
    np.testing.assert_allclose(b.q_r, a.q_r, atol=1e-9)
    r = sim.rollout(sc, b, info["scene_params"])
    assert r.passed, r.summary()


@pytest.mark.slow
def test_rr_arm_fig3_margin_passes_and_zero_margin_fails_across_the_neighbourhood(rr):
    P, sc = rr
    base = sim.Settings(kp_revolute=4e4)  # the RR arm's 1.2 m links: docs/simulation.md
    plan, info = P.plan(0, mode="paper", overrides=dict(Theta=1.0))
    zero, zinfo = P.plan(0, mode="paper")
    bad = []
    for st in sim.neighbourhood(base):
        r = sim.rollout(sc, plan, info["scene_params"], st)
        if not r.passed:
            bad.append(f"RR margin plan fails at {sim.label(st, base)}: {r.reasons}")
        if sim.rollout(sc, zero, zinfo["scene_params"], st).passed:
            bad.append(f"RR zero margin passes at {sim.label(st, base)}")
    assert not bad, "\n".join(bad)


def _pressed_capsule(st, load, push=0.0, settle=3000, slide_steps=0, fr=0.3093):
    """A 1 kg body with a capsule across the plane (the scene's rounded points) on a floor,
    MuJoCo's contact with the settings' solref/solimp, pressed down by `load` N (plus its
    weight) and pushed along the floor by `push` N for slide_steps after settling.  Returns
    (MjModel, MjData) at the end."""
    si = f"{st.solimp_d0:.17g} 0.95 {st.solimp_width:.17g} 0.5 2"
    xml = f"""<mujoco><option timestep="{st.timestep:.17g}" integrator="implicitfast" cone="elliptic"
    impratio="{st.impratio:.17g}"/><default><geom contype="0" conaffinity="0"/></default>
    <worldbody><geom name="floor" type="plane" size="0 0 1"/>
    <body name="b" pos="0 0 {st.radius:.17g}"><joint type="slide" axis="0 0 1"/><joint type="slide" axis="1 0 0"/>
    <joint type="hinge" axis="0 -1 0"/><inertial pos="0 0 0" mass="1" diaginertia="0.01 0.01 0.01"/>
    <geom name="g" type="capsule" size="{st.radius:.17g}" fromto="0 -0.1 0 0 0.1 0"/></body></worldbody>
    <contact><pair geom1="g" geom2="floor" condim="3" friction="{fr} {fr} 0.005 0.0001 0.0001"
    solref="{st.solref_timeconst:.17g} {st.solref_dampratio:.17g}" solimp="{si}"/></contact></mujoco>"""
    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    for k in range(settle + slide_steps):
        d.xfrc_applied[1, 2] = -load
        d.xfrc_applied[1, 0] = push if k >= settle else 0.0
        mujoco.mj_step(m, d)
    mujoco.mj_forward(m, d)
    return m, d


@pytest.mark.parametrize("setting", [0, 2])
def test_contact_depth_is_mujocos_measured_penetration(setting):
    """contact_depth (the soft-contact statics the deflection-aware commands use) against the
    penetration MuJoCo itself settles at: a body pressed onto the floor by known forces
    (sticking) and one sliding along it (the elliptic cone's middle zone, at the measured
    slip speed and acceleration), at the soft and the stiff contact of the neighbourhood."""
    st = sim.neighbourhood()[setting]
    for load in (0.0, 20.0, 60.0, 120.0):
        m, d = _pressed_capsule(st, load)
        assert d.ncon == 2 and abs(d.qvel[0]) < 1e-9
        a_hat = float(m.body_invweight0[1, 0])
        depth = -float(min(d.contact.dist[: d.ncon]))
        model = sim.contact_depth(load + 9.81, a_hat, st, points=d.ncon)
        assert depth > 0.3e-3 and abs(model - depth) < 1e-3 * depth, (load, depth, model)
    # sliding under 60 N (+ the weight) pushed by 30 N (beyond the friction of 0.3093): shallower
    b = 2.0 / (0.95 * st.solref_timeconst)
    for steps in (300, 600):
        m, d = _pressed_capsule(st, 60.0, push=30.0, slide_steps=steps)
        fn = sum(float(d.efc_force[3 * i]) for i in range(d.ncon))
        depth = -float(min(d.contact.dist[: d.ncon]))
        j_t = abs(float(d.qacc[1]) + b * float(d.qvel[1]))
        model = sim.contact_depth(fn, float(m.body_invweight0[1, 0]), st, points=d.ncon, slide=(j_t, 0.3093))
        static = sim.contact_depth(fn, float(m.body_invweight0[1, 0]), st, points=d.ncon)
        assert d.qvel[1] > 0.3 and depth < 0.8 * static, (steps, depth, static)
        assert abs(model - depth) < 0.02 * depth, (steps, d.qvel[1], depth, model)


def test_deflected_commands_put_the_fingertip_on_the_deflected_block(pr):
    """deflected_commands: without forces the plan's references; with them the fingertip at
    the block's point C on the pose whose A and B are pressed in by their depths (the angle
    the plan's), C's own depth further into the upper face; the option is off by default."""
    P, sc = pr
    assert sim.Controller().deflection is False
    G = sim.Geometry(sc, P.params_dict(P.case(1)[0]))  # fig4: C at the middle of the upper face
    s = np.array([0.45, 0.9])
    q_r = np.array([G.q(v)[3:] for v in s])
    st = sim.Settings()
    a_hat = {"A": 2 / 3, "B": 2 / 3, "C": 1.5}
    zero = [{c.name: np.zeros(2) for c in sc.contacts} for _ in s]
    q0, _ = sim.deflected_commands(G, s, q_r, zero, a_hat, st)
    assert np.allclose(q0, q_r, atol=1e-12)
    forces = [sim.rigid_contact_forces(G, v, 0.0, 2.0)[0] for v in s]
    q1, info = sim.deflected_commands(G, s, q_r, forces, a_hat, st)
    for i, v in enumerate(s):
        q = G.q(v)
        pose = info["pose"][i]
        assert pose[2] == q[2]
        for c in sc.contacts:
            if c.name in ("A", "B"):  # pressed in by its depth: the contact's distance is -depth
                n = sim._contact_normal(G, c, q)
                assert abs(float(n @ (pose[:2] - q[:2])) + info["depth"][c.name][i]) < 1e-12
                assert info["depth"][c.name][i] > 1e-4
        up = sim._rot(q[2]) @ np.array([0.0, 1.0])
        C = pose[:2] + sim._rot(pose[2]) @ G.obj_points["C"]
        tip = sim._arm_tip(G, 0, q1[i], "tip")
        assert np.linalg.norm(tip - (C - info["depth"]["C"][i] * up)) < 1e-10
        assert info["depth"]["C"][i] > 1e-4


@pytest.mark.slow
def test_fig4_deflection_aware_commands_pass_where_the_rigid_references_fail(pr):
    """fig4's best margin plan (consistent mode, 100 N cap, 0.05 at C, 3 N at A; the
    feed-forward within those margins) with commands at 2 kHz: the deflection-aware references
    (Controller(deflection=True)) pass at the soft contact where the rigid references fail --
    C opening 5.03 mm at dt 1 ms and gain 0.5, C slipping 10.6 mm at dt 0.5 ms and gain 2 --
    and at dt 0.5 ms, gain 0.5 (docs/simulation.md, "Deflection-aware commands": 7/8 against
    5/8); fig3's margin plan still passes with them and its zero-margin plan still fails."""
    gen = os.path.join(ROOT, "generated", "paper_pr")
    f = scene_file("paper_pr")
    plan, info = sim.plan_case(
        f, "fig4", mode="consistent", f_max=100.0, delta={"C": 0.05}, f_min={"A": 3.0}, generated=gen, period=5e-4
    )
    ff = {"f_min": {"A": 3.0}, "delta": {"C": 0.05}}
    settings = sim.neighbourhood()
    for i in (0, 4, 5):
        st = settings[i]
        st.record_every = 2
        r = sim.rollout(
            f,
            plan,
            info["scene_params"],
            st,
            controller=sim.Controller(feedforward=True, ff_margins=ff, deflection=True),
        )
        assert r.passed, (sim.label(st), r.reasons)
        assert np.abs(r.slip["C"]).max() < 4e-3 and max(np.abs(g).max() for g in r.gap.values()) < 4e-3
        if i != 4:
            r0 = sim.rollout(
                f, plan, info["scene_params"], st, controller=sim.Controller(feedforward=True, ff_margins=ff)
            )
            assert not r0.passed, sim.label(st)
    # fig3 (the acceleration margin, Theta 1) still passes with the option on, and its zero-margin
    # plan still fails (8/8 and 0/8 across the neighbourhood, docs/simulation.md)
    ctl = sim.Controller(deflection=True)
    p3, i3 = sim.plan_case(f, "fig3", mode="paper", plan_params={"Theta": 1.0}, generated=gen)
    z3, iz = sim.plan_case(f, "fig3", mode="paper", generated=gen)
    for i in (1, 5):
        st = settings[i]
        st.record_every = 2
        r = sim.rollout(f, p3, i3["scene_params"], st, controller=ctl)
        assert r.passed, (sim.label(st), r.reasons)
        assert not sim.rollout(f, z3, iz["scene_params"], st, controller=ctl).passed, sim.label(st)


FIG4_MARGINS = dict(mode="consistent", f_max=100.0, delta={"C": 0.05}, f_min={"A": 3.0})
FIG4_FF = {"f_min": {"A": 3.0}, "delta": {"C": 0.05}}


@pytest.mark.slow
def test_fig4_with_margins_passes_across_the_neighbourhood_with_the_tracking_controller():
    """Issue 13's acceptance for fig4 (docs/simulation.md, "The tracking controller"): the
    consistent-mode plan with a 100 N cap, a friction margin of 0.05 at C and 3 N of least
    normal force at A, commands at 2 kHz, played by sim.tracking_controller (the time-scaling
    feedback with its clock at least half speed, the deflection-aware references, the
    feed-forward within the margins) reaches pi/2, rests and holds with every gap and slip
    under 5 mm in all 8 settings (at most 3.8 mm of slip and 1.4 mm of gap measured)."""
    f = scene_file("paper_pr")
    plan, info = sim.plan_case(
        f, "fig4", generated=os.path.join(ROOT, "generated", "paper_pr"), period=5e-4, **FIG4_MARGINS
    )
    ctl = sim.tracking_controller(FIG4_FF)
    for st in sim.neighbourhood():
        st.record_every = 2
        r = sim.rollout(f, plan, info["scene_params"], st, controller=ctl)
        assert r.passed, (sim.label(st), r.reasons)
        assert np.abs(r.slip["C"]).max() < 4.5e-3 and max(np.abs(g).max() for g in r.gap.values()) < 2.5e-3, sim.label(
            st
        )
        assert r.t_plan_end < 1.05 * plan.duration, (sim.label(st), r.t_plan_end)  # the clock did not stall


@pytest.mark.slow
def test_the_tracking_controller_does_not_rescue_the_negative_controls():
    """The same controller (2 kHz commands) with fig4's zero-margin plan and with fig4 pushed
    forward directly (a quintic rest to rest in the time-optimal plan's 0.716 s) fails:
    measured 0/8 each; four settings here, the soft and the stiff contact at both timesteps."""
    f = scene_file("paper_pr")
    gen = os.path.join(ROOT, "generated", "paper_pr")
    zero, zi = sim.plan_case(f, "fig4", mode="consistent", generated=gen, period=5e-4)
    P = sim_plans.planner("paper_pr")
    fast, fi = P.plan(1, mode="paper", period=5e-4)
    direct = P.direct(1, fast.duration, period=5e-4)
    ctl = sim.tracking_controller()
    S = sim.neighbourhood()
    for i in (0, 3, 5, 6):
        for what, pl, pp in (("zero margin", zero, zi["scene_params"]), ("direct", direct, fi["scene_params"])):
            S[i].record_every = 4
            r = sim.rollout(f, pl, pp, S[i], controller=ctl)
            assert not r.passed, (what, sim.label(S[i]))
