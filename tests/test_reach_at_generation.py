"""Reach at generation (codegen/derive/reach.py): the unreachable intervals the generator reports against
the arm's geometry computed here with numpy from the scene's numbers, narrow gaps between two
samples, scenes reachable to within tiny margins of the limit, and the landed scenes.

The geometry (physics.md section 3): the block's bottom corner B is on the floor, so its centre is
at height l sin(theta) + w cos(theta), and C, at h from the bottom end of the upper face, is at height
C_y = h sin(theta) + 2 w cos(theta). The PR arm's rail is at height by and its revolute link has
length lr: it reaches C iff |C_y - by| <= lr. An RR arm with links l1, l2 reaches a point at distance
D from its shoulder iff |l1 - l2| <= D <= l1 + l2.
"""

import math
import re
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from codegen.cli import cli
from codegen.derive import kinematics, path, reach
from codegen.scene import scene as scene_mod
from codegen.errors import SceneError

ROOT = Path(__file__).resolve().parent.parent
PAPER = (ROOT / "scenes" / "paper_pr.toml").read_text()
W, L, D, H = 0.1, 1.0, 0.844, 0.3  # the paper scene's defaults (scenes/paper_pr.toml)
THETA0, THETA1 = math.asin(D / (2 * L)), math.pi / 2


def _set(text, name, value):
    out, n = re.subn(rf"^{name} = {{ value = [^,]+,", f"{name} = {{ value = {value!r},", text, flags=re.M)
    assert n == 1, name
    return out


def _only_fig3(text):
    return text[: text.index('[[case]]\nname = "fig4"')]


def _findings(tmp_path, text, name="scene.toml"):
    f = tmp_path / name
    f.write_text(text)
    sc = scene_mod.load(f)
    kin = kinematics.build(sc)
    return sc, reach.findings(sc, kin, path.solve(sc, kin)), f


def _pr_text(by, lr):
    return _only_fig3(_set(_set(PAPER, "by", by), "lr", lr))


def _cy(theta, h=H):
    """C's height from the block's geometry (numpy, independent of the derivation)."""
    return h * np.sin(theta) + 2 * W * np.cos(theta)


def _geometric_gaps(margin, lo, hi, n=2_000_001):
    """The intervals of [lo, hi] where margin < 0 on a fine grid, their ends linearly interpolated."""
    s = np.linspace(lo, hi, n)
    m = margin(s)
    bad = m < 0
    out = []
    i = 0
    while i < n:
        if not bad[i]:
            i += 1
            continue
        j = i
        while j + 1 < n and bad[j + 1]:
            j += 1
        a = lo if i == 0 else s[i - 1] + (s[i] - s[i - 1]) * m[i - 1] / (m[i - 1] - m[i])
        b = hi if j == n - 1 else s[j] + (s[j + 1] - s[j]) * m[j] / (m[j] - m[j + 1])
        out.append((float(a), float(b)))
        i = j + 1
    return out


def test_pr_arm_range_interval_is_the_geometric_one(tmp_path):
    by, lr = 0.05, 0.3
    sc, found, f = _findings(tmp_path, _pr_text(by, lr))

    def margin(th):
        return lr - np.abs(_cy(th) - by)

    gaps = _geometric_gaps(margin, THETA0, THETA1)
    assert len(gaps) == 1 and 0.7 < gaps[0][0] < gaps[0][1] < 1.3  # inside the range, not at its ends
    rng = [x for x in found if x.case is None]
    assert rng, found
    for x in rng:
        assert x.label == "default parameters" and x.margin.kind == "arm"
        assert abs(x.lo - gaps[0][0]) < 1e-6 and abs(x.hi - gaps[0][1]) < 1e-6, (x, gaps)
        # refined: at the reported ends the geometric margin is zero to within the tolerance
        assert abs(margin(np.array(x.lo))) < 1e-8 and abs(margin(np.array(x.hi))) < 1e-8
        assert x.lo <= x.s_worst <= x.hi
    with pytest.raises(SceneError) as ei:
        cli.generate_scene(f, tmp_path / "out")
    assert ei.value.key == "path.range"
    a, b = (float(v) for v in re.search(r"for s in \[([^,]+), ([^\]]+)\]", ei.value.message).groups())
    assert abs(a - gaps[0][0]) < 1e-6 and abs(b - gaps[0][1]) < 1e-6


RR = """
[scene]
name = "rr_gap"
title = "An RR arm holding a block carried along a line past its shoulder"

[parameters]
a = {{ value = 0.1, doc = "half-length of the block (m)" }}
b = {{ value = 0.05, doc = "half-width of the block (m)" }}
m = {{ value = 0.5, doc = "mass (kg)" }}
g = {{ value = 9.81, doc = "gravity (m/s^2)" }}
alpha = {{ value = 0.4, doc = "friction angle (rad)" }}
l1 = {{ value = {l1!r}, doc = "upper arm (m)", positive = true }}
l2 = {{ value = {l2!r}, doc = "forearm (m)", positive = true }}
y0 = {{ value = {y0!r}, doc = "height of the line the held point moves on (m)" }}
sf = {{ value = {sf!r}, doc = "s where the held point passes over the shoulder (m)" }}
Theta = {{ value = 5.0, doc = "bound on |x''| (m/s^2)" }}

[object]
mass = "m"
box = {{ half_length = "a", half_width = "b" }}

[object.points]
TL = ["-a", "b"]
BL = ["-a", "-b"]
L = ["-a", 0]

[object.edges]
left = ["TL", "BL"]

[environment]
gravity = [0, "-g"]

[[arm]]
name = "arm"
base = ["sf - a", 0, 0]
joints = [
  {{ name = "q1", type = "revolute" }},
  {{ name = "q2", type = "revolute", offset = ["l1", 0] }},
]
points = {{ tip = ["l2", 0] }}

[[contact]]
name = "hold"
point = "arm.tip"
edge = "object.left"
mode = "fixed"
at = "object.L"
friction = "alpha"

[path]
s = "x"
range = [0, 1]
sdd_bound = "Theta"
branch = {{ arm = {{ q2 = 2.0 }} }}

[path.given]
y = "y0"
theta = "0"

[[case]]
name = "carry"
doc = "from rest at 0 to rest at 1"
start = [0, 0]
goal = [1, 0]
"""
L1, L2 = 0.6, 0.4
R_IN = abs(L1 - L2)  # the RR arm reaches no point nearer its shoulder than |l1 - l2|


def _rr_margin(y0, sf):
    """Distance from the shoulder (sf - a, 0) to the held point L = (s - a, y0), minus |l1 - l2|."""
    return lambda s: np.hypot(s - sf, y0) - R_IN


@pytest.mark.parametrize("depth", [1e-5, 1e-8])
def test_rr_arm_gap_narrower_than_the_sampling_is_found(tmp_path, depth):
    """The held point passes within |l1 - l2| of the shoulder only on a sub-interval between two
    samples (its width is 2 sqrt(r^2 - y0^2): 4e-3 and 1.3e-4 against the spacing 5e-3)."""
    y0, sf = R_IN - depth, 0.5025
    sc, found, f = _findings(tmp_path, RR.format(l1=L1, l2=L2, y0=y0, sf=sf))
    gaps = _geometric_gaps(_rr_margin(y0, sf), 0.0, 1.0)
    assert len(gaps) == 1
    a, b = gaps[0]
    grid = reach.grid(0.0, 1.0)
    assert not any(a <= s <= b for s in grid), "the gap must lie between two samples"
    assert b - a < grid[1] - grid[0]
    assert found, "the gap between two samples was not found"
    for x in found:
        assert x.case is None and x.margin.kind == "arm"
        # the tolerance moves the ends by REACH_TOL over the slope of the acos argument, (s - sf) / (l1 l2)
        shift = 2 * reach.REACH_TOL * L1 * L2 / abs(a - sf) + 1e-12
        assert abs(x.lo - a) < shift and abs(x.hi - b) < shift, (x, gaps, shift)
        assert a - 1e-12 <= x.lo < x.s_worst < x.hi <= b + 1e-12
        # the acos argument (D^2 - l1^2 - l2^2) / (2 l1 l2) is -1 at the reported ends, within the tolerance
        for s in (x.lo, x.hi):
            c = ((s - sf) ** 2 + y0**2 - L1**2 - L2**2) / (2 * L1 * L2)
            assert abs(1 + c) < 3 * reach.REACH_TOL, (s, 1 + c)
    with pytest.raises(SceneError) as ei:
        cli.generate_scene(f, tmp_path / "out")
    assert ei.value.key == "path.range" and "the arm cannot reach the path for s in [" in ei.value.message


def test_rr_arm_reachable_within_a_tiny_margin_is_accepted(tmp_path):
    """1e-7 above the inner limit (the acos argument 8e-8 from -1 at the closest point, which lies
    between two samples) the scene generates."""
    y0, sf = R_IN + 1e-7, 0.5025
    closest = (y0**2 - L1**2 - L2**2) / (2 * L1 * L2)
    assert 0 < 1 + closest < 1e-6
    sc, found, f = _findings(tmp_path, RR.format(l1=L1, l2=L2, y0=y0, sf=sf))
    assert found == []
    assert _geometric_gaps(_rr_margin(y0, sf), 0.0, 1.0) == []
    files, _, _ = cli.generate_scene(f, tmp_path / "out")  # writes nothing; returns the files' texts
    assert tmp_path / "out" / "rr_gap" / "rr_gap.c" in files


@pytest.mark.parametrize("excess", [1e-8, -1e-8])
def test_pr_arm_at_its_outer_limit(tmp_path, excess):
    """C's height peaks at sqrt(h^2 + 4 w^2) (theta = atan(h / 2w)); by + lr that much above it is
    accepted, that much below refused with the geometric interval around the peak."""
    by = 0.05
    peak = math.hypot(H, 2 * W)
    lr = peak - by + excess
    sc, found, f = _findings(tmp_path, _pr_text(by, lr))
    if excess > 0:
        assert found == []
        return
    half = math.acos((by + lr) / peak)  # C_y = peak cos(theta - theta*) > by + lr within half of theta*
    star = math.atan2(H, 2 * W)
    assert found and all(x.case is None for x in found)
    for x in found:
        # inside the geometric interval, and at its ends the arm is at its limit to within the tolerance
        assert star - half - 1e-12 <= x.lo < x.s_worst < x.hi <= star + half + 1e-12, (x, star, half)
        assert x.hi - x.lo > 0.9 * 2 * half
        for s in (x.lo, x.hi):
            assert abs(1 - abs(_cy(s) - by) / lr) < 2 * reach.REACH_TOL, s


@settings(max_examples=300, deadline=None)
@given(c=st.floats(0.0, 1.0), w=st.floats(1e-7, 0.3), k=st.floats(-3.0, 3.0))
def test_scan_finds_a_dip_and_its_ends(c, w, k):
    """g(s) = ((s - c)^2 - w^2) e^(k s) is negative exactly on (c - w, c + w): found however narrow
    (a sampled local minimum surrounds it), its ends to 1e-9."""

    def g(s):
        return ((s - c) ** 2 - w**2) * math.exp(k * s)

    r = reach.scan(g, 0.0, 1.0)
    lo, hi = max(c - w, 0.0), min(c + w, 1.0)
    assert r is not None, (c, w, k)
    a, b, s, v = r
    assert abs(a - lo) < 1e-9 and abs(b - hi) < 1e-9, (r, lo, hi)
    assert v < 0 and a <= s <= b


@settings(max_examples=200, deadline=None)
@given(c=st.floats(0.0, 1.0), w=st.floats(0.0051, 0.3), k=st.floats(-3.0, 3.0))
def test_scan_always_finds_a_gap_wider_than_the_spacing(c, w, k):
    """The promise that holds for any margin, smooth or not: a gap wider than the sample spacing
    (5e-3) holds a sample. Here the margin is monotone outside the gap (no sampled local minimum
    marks it) and jumps to -1 inside it; bisection still finds its ends."""

    def h(s):
        return -1.0 if c - w < s < c + w else 2.0 + k * (s - 0.5)

    r = reach.scan(h, 0.0, 1.0)
    lo, hi = max(c - w, 0.0), min(c + w, 1.0)
    assert r is not None, (c, w, k)
    assert abs(r[0] - lo) < 1e-9 and abs(r[1] - hi) < 1e-9, (r, lo, hi)


@pytest.mark.parametrize("name", ["paper_pr", "paper_rr", "squeeze"])
def test_landed_scenes_reach_everywhere(tmp_path, name):
    f = ROOT / "scenes" / f"{name}.toml"
    sc = scene_mod.load(f)
    kin = kinematics.build(sc)
    pth = path.solve(sc, kin)
    mg = reach.Margins(sc, kin, pth)
    assert mg.items  # the check has something to check
    assert reach.findings(sc, kin, pth) == []


def test_paper_range_starts_where_the_apex_leaves_the_face():
    """The paper's range starts at asin(d / (2l)), where tau of contact A is 1 exactly: accepted
    (within the tolerance), and the margin there is 0 to rounding, not comfortably positive."""
    sc = scene_mod.load(ROOT / "scenes" / "paper_pr.toml")
    kin = kinematics.build(sc)
    mg = reach.Margins(sc, kin, path.solve(sc, kin))
    vals = reach.param_sets(sc)[0][2]
    k = [i for i, m in enumerate(mg.items) if m.who == "contact A" and "past the end" in m.what]
    assert len(k) == 1
    assert abs(mg.raw(THETA0, vals)[k[0]]) < 1e-12
    assert mg.raw(THETA0 + 0.1, vals)[k[0]] > 0.1
