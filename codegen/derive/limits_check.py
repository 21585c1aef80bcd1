"""Joint position limits at generation: the path must keep every joint inside
its `limits = [lo, hi]` over the whole range, with the defaults and with every case's parameters.
A scene whose path leaves a joint's range is refused (not clipped), naming the joint and the s
interval; the generated C also returns DOMAIN there (cc_limits.h), for parameters set at run time.

The margin min(q - lo, hi - q) is sampled and refined as the reach check's margins are
(codegen/derive/reach.py: 201 points, bisection at a sign change, golden-section search around the
lowest sampled local minima).
"""

import math

import sympy as sp

from . import reach
from ..errors import SceneError
from ..scene.scene import S

TOL = 1e-9  # a margin down to -TOL (relative to the range's size) is accepted: a path that ends on a limit


def _joints(scene):
    """(arm index, joint index, joint, (lo, hi)) of every joint with position limits."""
    for i, a in enumerate(scene.arms):
        for k, j in enumerate(a.joints):
            if j.limits is not None and j.limits.position is not None:
                yield i, k, j, j.limits.position


def check(scene, pth):
    """Refuse the scene (SceneError, key arm[i].joints[k].limits or case[c].parameters) where the
    path leaves a joint's position limits."""
    joints = list(_joints(scene))
    if not joints:
        return
    params = [scene.symbols[p.name] for p in scene.params]
    exprs = []
    for _, _, j, (lo, hi) in joints:
        exprs += [pth.q[pth.names.index(j.name)], lo, hi]
    f = sp.lambdify([S] + params, exprs, "math", docstring_limit=0)
    seen = []
    for label, ci, vals, (s_lo, s_hi, *_) in reach.param_sets(scene):
        if not (math.isfinite(s_lo) and math.isfinite(s_hi) and s_lo < s_hi) or vals in seen:
            continue
        seen.append(vals)
        for n, (ai, k, j, _) in enumerate(joints):
            _check_joint(scene, f, vals, n, (ai, k, j), label, ci, s_lo, s_hi)


def _margin(f, vals, n):
    def g(s):
        try:
            v = [float(x) for x in f(s, *vals)[3 * n : 3 * n + 3]]
        except (ValueError, ZeroDivisionError, OverflowError, TypeError):
            return math.nan
        q, lo, hi = v
        scale = max(1.0, abs(lo), abs(hi))
        return min(q - lo, hi - q) / scale + TOL

    return g


def _check_joint(scene, f, vals, n, where, label, ci, s_lo, s_hi):
    ai, k, j = where
    g = _margin(f, vals, n)
    found = reach.scan(g, s_lo, s_hi)
    if found is None:
        return
    a, b, sw, _ = found
    q, lo, hi = (float(x) for x in f(sw, *vals)[3 * n : 3 * n + 3])
    key = f"arm[{ai}].joints[{k}].limits" if ci is None else f"case[{ci}].parameters"
    raise SceneError(
        scene.file,
        key,
        f"joint {j.name} leaves its limits [{lo:.6g}, {hi:.6g}] for s in "
        f"[{a:.9g}, {b:.9g}] with the {label} ({j.name} = {q:.6g} at s = {sw:.9g}): "
        f"shorten path.range or widen the limits",
    )
