"""Time-optimal durations with joint acceleration and velocity limits against toppra
(toppra==0.6.10, the test extras): the paper's block pushed by the PR arm (scenes/paper_pr.toml)
and by the RR arm (scenes/paper_rr.toml), each with `amax` (or `vmax`) on its joints, from rest to
rest forward along two paths (two positions h of the fingertip on the block), planned by cc_plan
(paper mode, dt 1e-3) and by toppra's TOPPRA with its own JointAccelerationConstraint (or
JointVelocityConstraint) and the contact cone as a toppra LinearConstraint (a = u1, b = u2, c = u3
of Eqn 15, F = F_A from NAME_cone, g = 0, |s''| <= Theta): the same constraints, an independent
time-optimal algorithm. The velocity limits bind over an interval of each path (cc_plan rides the
velocity-limit curve there: docs/scene-format.md, "The robot's limits"); those plans are also
compared with the dynamic program of tests/mintime_reference.py over the same generated bounds.

toppra's collocation converges to first order in its grid (measured: the differences halve with
the grid), so its duration is extrapolated from 2000 and 4000 segments (Richardson, 2 T_4000 -
T_2000); the two agree to 1e-3 relative. Not covered: torque limits (toppra cannot express the
contact force that couples them), an arm without contacts.
"""

import numpy as np
import pytest

import cload

toppra = pytest.importorskip("toppra")
from toppra import algorithm as algo  # noqa: E402
from toppra import constraint  # noqa: E402
from toppra.interpolator import AbstractGeometricPath  # noqa: E402

ROOT = cload.ROOT
ARMS = {
    "paper_pr": (
        '  { name = "q1", type = "prismatic" },\n  { name = "q2", type = "revolute" },',
        '  { name = "q1", type = "prismatic", amax = 3.0 },\n  { name = "q2", type = "revolute", amax = 4.0 },',
        [3.0, 4.0],
    ),
    "paper_rr": (
        '  { name = "q1", type = "revolute" },\n  { name = "q2", type = "revolute", offset = ["l1", 0] },',
        '  { name = "q1", type = "revolute", amax = 2.0 },\n'
        '  { name = "q2", type = "revolute", offset = ["l1", 0], amax = 3.0 },',
        [2.0, 3.0],
    ),
}
PATHS = [(0.3, 0.7), (0.5, 0.8)]  # (h in units of l, the start s); the goal is pi/2 at rest


class CPath(AbstractGeometricPath):
    """The arm's joints along s from the generated path (checked against the contacts elsewhere)."""

    def __init__(self, sc, p, a, b):
        self.sc, self.p, self.a, self.b = sc, p, a, b

    def __call__(self, ss, order=0):
        scalar = np.isscalar(ss)
        ss = np.clip(np.atleast_1d(np.asarray(ss, dtype=float)), self.a, self.b)
        r = self.sc.path(ss, params=self.p)
        out = [r.q, r.dq, r.ddq][order][:, 3:]
        return out[0] if scalar else out

    @property
    def dof(self):
        return 2

    @property
    def path_interval(self):
        return np.array([self.a, self.b])


class Cone(constraint.LinearConstraint):
    """u1 s'' + u2 s_dot^2 + u3 in A(s) = {y: F_A y <= 0} (forward edges), |s''| <= Theta."""

    def __init__(self, sc, p, theta):
        super().__init__()
        self.sc, self.p, self.theta = sc, p, theta
        self.identical = False
        self.discretization_type = constraint.DiscretizationType.Collocation

    def compute_constraint_params(self, path, gridpoints):
        ph = self.sc.phase(gridpoints, params=self.p)
        Fs = [self.sc.cone(s, 1, params=self.p)[0] for s in gridpoints]
        m, n = max(len(F) for F in Fs), ph.u1.shape[1]
        F, g = np.zeros((len(gridpoints), m, n)), np.zeros((len(gridpoints), m))
        for i, Fi in enumerate(Fs):
            F[i, : len(Fi)] = Fi
            g[i, len(Fi) :] = 1.0  # padding rows 0 <= 1
        ub = np.tile([-self.theta, self.theta], (len(gridpoints), 1))
        return ph.u1, ph.u2, ph.u3, F, g, ub, None


def toppra_duration(sc, p, a, b, amax, theta, n, vmax=None):
    """toppra's duration on n grid segments with the cone, amax (or None) and vmax (or None)."""
    grid = np.linspace(a, b, n + 1)
    cons = [Cone(sc, p, theta)]
    if amax is not None:
        cons.insert(0, constraint.JointAccelerationConstraint(np.array([[-x, x] for x in amax])))
    if vmax is not None:
        cons.insert(0, constraint.JointVelocityConstraint(np.array([[-x, x] for x in vmax])))
    inst = algo.TOPPRA(
        cons,
        CPath(sc, p, a, b),
        gridpoints=grid,
        solver_wrapper="seidel",
    )
    _, sd, _, _ = inst.compute_parameterization(0, 0, return_data=True)
    assert sd is not None and np.all(np.isfinite(sd))
    return float(np.sum(2 * np.diff(grid) / (sd[:-1] + sd[1:])))


@pytest.fixture(scope="module")
def limited(tmp_path_factory):
    import contactgen

    out, d = {}, tmp_path_factory.mktemp("toppra")
    for name, (old, new, amax) in ARMS.items():
        text = (ROOT / "scenes" / f"{name}.toml").read_text()
        assert old in text
        f = d / f"{name}_amax.toml"
        f.write_text(text.replace(old, new).replace(f'name = "{name}"', f'name = "{name}_amax"'))
        out[name] = (contactgen.build(f, cache_dir=d / "cache"), amax)
    return out


@pytest.mark.slow
@pytest.mark.parametrize("arm", sorted(ARMS))
@pytest.mark.parametrize("h, start", PATHS)
def test_acceleration_limited_duration_agrees_with_toppra(limited, arm, h, start):
    sc, amax = limited[arm]
    p = sc.params(h=h * float(sc.params().l))
    goal = float(np.pi / 2)
    plan = sc.plan((start, 0.0), (goal, 0.0), params=p, mode="paper", dt=1e-3)
    theta = float(p.Theta)
    t2, t4 = (toppra_duration(sc, p, start, goal, amax, theta, n) for n in (2000, 4000))
    t1 = toppra_duration(sc, p, start, goal, amax, theta, 1000)
    assert abs((t2 - t1) / (t4 - t2) - 2.0) < 0.3, (t1, t2, t4)  # first order: the extrapolation holds
    extrapolated = 2 * t4 - t2
    assert abs(plan.duration - extrapolated) <= 1e-3 * extrapolated, (plan.duration, extrapolated, t2, t4)
    base = cload.require(arm).api  # the same scene without limits: the limits bind
    free = base.plan((start, 0.0), (goal, 0.0), params=base.params(h=h * float(base.params().l)), mode="paper")
    assert plan.duration > 1.01 * free.duration, (plan.duration, free.duration)


# the velocity limits: q1's binds over the middle of both paths, q2's near the goal (PR) or over
# most of the path (RR); the limiting joint changes along the curve (a kink of sd_v). In "pr_q2"
# q2' changes sign mid-path, so its limit's curve 0.1 / |q2'| rises steeper than the greatest s''
# (the plan leaves it) and falls steeper than the least (the plan brakes to a switch point on it).
VEL_ARMS = {
    "pr": (
        "paper_pr",
        '  { name = "q1", type = "prismatic", vmax = 0.6 },\n  { name = "q2", type = "revolute", vmax = 0.25 },',
        [0.6, 0.25],
    ),
    "pr_q2": (
        "paper_pr",
        '  { name = "q1", type = "prismatic", vmax = 100 },\n  { name = "q2", type = "revolute", vmax = 0.1 },',
        [100.0, 0.1],
    ),
    "rr": (
        "paper_rr",
        '  { name = "q1", type = "revolute", vmax = 0.3 },\n'
        '  { name = "q2", type = "revolute", offset = ["l1", 0], vmax = 1.0 },',
        [0.3, 1.0],
    ),
}


@pytest.fixture(scope="module")
def vlimited(tmp_path_factory):
    import contactgen

    out, d = {}, tmp_path_factory.mktemp("toppra_v")
    for key, (name, new, vmax) in VEL_ARMS.items():
        text = (ROOT / "scenes" / f"{name}.toml").read_text()
        assert ARMS[name][0] in text
        f = d / f"vmax_{key}.toml"
        f.write_text(text.replace(ARMS[name][0], new).replace(f'name = "{name}"', f'name = "vmax_{key}"'))
        out[key] = (contactgen.build(f, cache_dir=d / "cache"), vmax, name)
    return out


@pytest.mark.slow
@pytest.mark.parametrize("arm", sorted(VEL_ARMS))
@pytest.mark.parametrize("h, start", PATHS)
def test_velocity_limited_duration_agrees_with_toppra(vlimited, arm, h, start):
    import mintime_reference as mr

    sc, vmax, name = vlimited[arm]
    p = sc.params(h=h * float(sc.params().l))
    goal = float(np.pi / 2)
    plan = sc.plan((start, 0.0), (goal, 0.0), params=p, mode="paper", dt=1e-3)
    theta = float(p.Theta)
    t1, t2, t4 = (toppra_duration(sc, p, start, goal, None, theta, n, vmax=vmax) for n in (1000, 2000, 4000))
    assert abs((t2 - t1) / (t4 - t2) - 2.0) < 0.3, (t1, t2, t4)
    extrapolated = 2 * t4 - t2
    assert abs(plan.duration - extrapolated) <= 1e-3 * extrapolated, (plan.duration, extrapolated, t2, t4)
    ref, err, _ = mr.converged(mr.api_bounds(sc, p, "paper"), start, goal, float(sc.range(p)[0]) + 1e-6, retreat=False)
    assert err < 2e-3 * ref and abs(plan.duration - ref) <= 1e-3 * ref, (plan.duration, ref, err)
    # the limits hold at every knot (q' from the generated path) and bind: the plan rides them
    dq = np.abs(np.asarray(sc.path(plan.s, params=p).dq, dtype=float)[:, 3:])
    use = dq * np.abs(plan.s_dot)[:, None] / np.asarray(vmax)
    assert use.max() <= 1 + 1e-9, use.max()
    assert np.mean(use.max(axis=1) > 1 - 1e-9) > 0.2
    base = cload.require(name).api
    free = base.plan((start, 0.0), (goal, 0.0), params=base.params(h=h * float(base.params().l)), mode="paper")
    assert plan.duration > 1.2 * free.duration, (plan.duration, free.duration)
