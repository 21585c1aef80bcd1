"""The pipeline: scene -> kinematics -> path -> cones -> phase terms -> checks -> model for the templates."""

import math
from dataclasses import dataclass, field

import sympy as sp

from .. import budget as budgets
from . import cones, kinematics, limits_check, path, phase, reach
from ..scene import limits, numeric
from ..errors import SceneError
from ..scene.scene import S, Scene

CHECK_POINTS = 41
CHECK_TOL = 1e-9


@dataclass
class Derivation:
    """What one scene's derivation hands to the emitter and the report."""

    scene: Scene
    kin: kinematics.Kin
    path: path.Path
    cone: cones.Cone
    phase: phase.Phase
    dq: list[sp.Expr]  # q'(s) expressions
    ddq: list[sp.Expr]  # q''(s)
    checks: dict[str, float]  # name -> max residual found (Theorem 2 and position constraints)
    internal: dict[str, list[float]]  # "moving"/"rest" -> s values (defaults) where the cone has internal forces
    samples: list[float] = field(default_factory=list)  # s values of the internal-force scan


def derive(scene, log=None, budget=None):
    """The whole derivation; `log(stage, seconds)` is told of each stage as it ends. Every stage runs
    under `budget` (a budget.Budget, or seconds; default budget.DEFAULT_SECONDS): one that runs out is
    a SceneError naming the stage and the key."""
    import time

    log = log or (lambda stage, seconds: None)
    bud = budgets.ensure(budget, scene.file)
    key, what = path.given_key(scene), path.given_what(scene)
    t0 = time.perf_counter()

    def done(stage):
        nonlocal t0
        log(stage, time.perf_counter() - t0)
        t0 = time.perf_counter()

    with bud.running("deriving the contact kinematics", "contact"):
        kin = kinematics.build(scene)
    done("kinematics (G_c^T, J_c)")
    pth = path.solve(scene, kin, bud)
    if pth.ik:  # numeric inverse kinematics: the bounds' terms in the object-side form (no arm joint)
        kin = kinematics.build(scene, object_side=True)
    with bud.running("checking the environment edges", "environment.edges"):
        _check_environment_edges(scene, pth)
    done("path q(s)")
    with bud.running("deriving the friction cones", "contact"):
        cone = cones.build(scene, kin)
    done("friction cones")
    with bud.running("deriving the phase terms", "contact"):
        ph = phase.build(scene, kin, cone)
    done("phase terms u1, u2, u3")
    with bud.running("differentiating the path", key):
        dq, ddq = _derivatives(scene, pth, bud)
    done("derivatives q', q''")
    d = Derivation(scene, kin, pth, cone, ph, dq, ddq, {}, {})
    with bud.running("checking the path at sample points" + what, key):
        _check_path(d)
    done("checks (contacts, Theorem 2)")
    with bud.running("checking the arm's reach over the range and the cases" + what, "path.range"):
        reach.check(scene, kin, pth)
    done("reach (range, cases)")
    if limits.has_limits(scene):  # the robot's limits (codegen/scene/limits.py): its joints' ranges
        with bud.running("checking the joints' position limits" + what, "path.range"):
            limits_check.check(scene, pth)
        done("joint position limits")
    with bud.running("looking for internal forces" + what, key):
        _internal_forces(d)
    done("internal forces")
    return d


def _derivatives(scene, pth, bud):
    """q'(s) and q''(s), each coordinate's under its key. tan and cot differentiate into large
    cancelling terms near their poles (x'' of the paper's block at theta = pi/2): sin/cos first."""
    dq, ddq = [], []
    for i, (n, e) in enumerate(zip(pth.names, pth.q)):
        bud.at(f"path.given.{n}" if n in scene.given else path.given_key(scene))
        pth.q[i] = e = e.replace(sp.tan, lambda a: sp.sin(a) / sp.cos(a)).replace(
            sp.cot, lambda a: sp.cos(a) / sp.sin(a)
        )
        dq.append(sp.diff(e, S))
        ddq.append(sp.diff(dq[-1], S))
    return dq, ddq


def _check_environment_edges(scene, pth):
    """An environment edge's outward normal must point at the object (its centre of mass) along the
    path: a reversed normal would turn the contact force into a pull."""
    subs = path.defaults(scene)
    args = list(subs)
    qf = sp.lambdify([S] + args, pth.q[:2], "math")
    used = {(c.edge_body, c.edge) for c in scene.contacts}
    for (body, name), e in scene.edges.items():
        if body != "environment" or (body, name) not in used:
            continue
        a = [numeric.real(v, subs) for v in e.a]
        n = [numeric.real(v, subs) for v in e.normal]
        for s in sample_points(scene, subs):
            try:
                x, y = (float(v) for v in qf(s, *[subs[k] for k in args]))
            except (ValueError, ZeroDivisionError, OverflowError, TypeError):
                continue
            if not (math.isfinite(x) and math.isfinite(y)):
                continue
            if (x - a[0]) * n[0] + (y - a[1]) * n[1] <= 0:
                how = "list its two points the other way round" if e.is_segment else "give the normal the other sign"
                raise SceneError(
                    scene.file,
                    f"environment.edges.{name}",
                    "its outward normal points away from "
                    f"the object (its centre of mass is behind the edge at s = {s:.6g} with the "
                    f"default parameters): {how}",
                )
            break


def _param_sets(scene):
    base = path.defaults(scene)
    sets = [("defaults", base)]
    for c in scene.cases:
        sub = dict(base)
        for k, v in c.parameters.items():
            sub[scene.symbols[k]] = numeric.real(v, base, 15)
        sets.append((f"case {c.name}", sub))
    return sets


def sample_points(scene, subs, n=CHECK_POINTS):
    s0, s1 = (numeric.real(e, subs, 15) for e in scene.s_range)
    return [s0 + (s1 - s0) * i / (n - 1) for i in range(n)]


def _check_path(d):
    """Refuse a path that violates a contact constraint (position level and Eqn 14), naming it."""
    sc, kin, ph = d.scene, d.kin, d.phase
    qsyms = list(ph.q)
    for label, subs in _param_sets(sc):
        args = list(subs)
        qf = sp.lambdify([S] + args, d.path.q, "math")
        dqf = sp.lambdify([S] + args, d.dq, "math")
        for ck, c in zip(kin.contacts, sc.contacts):
            pos = sp.lambdify(qsyms + args, ck.position, "math")
            rows = ck.rows
            eq14 = sp.lambdify(
                ph.dq + qsyms + args,
                [kin.GcT[r, :].dot(sp.Matrix(ph.dq[:3])) - kin.Jc[r, :].dot(sp.Matrix(ph.dq[3:])) for r in rows],
                "math",
            )
            worst = 0.0
            for s in sample_points(sc, subs):
                vals = [subs[a] for a in args]
                try:
                    q = [float(v) for v in qf(s, *vals)]
                    dq = [float(v) for v in dqf(s, *vals)]
                except (ValueError, ZeroDivisionError, OverflowError, TypeError):
                    continue  # outside the domain here; the C reports it at runtime
                if not all(math.isfinite(v) for v in q + dq):
                    continue
                scale = 1.0 + max(abs(v) for v in q)
                r1 = max(abs(v) for v in pos(*q, *vals)) / scale
                r2 = max(abs(v) for v in eq14(*dq, *q, *vals)) / (scale * (1.0 + max(abs(v) for v in dq)))
                worst = max(worst, r1, r2)
                if r1 > CHECK_TOL:
                    raise SceneError(
                        sc.file,
                        f"contact {c.name}",
                        f"the path violates this contact ({c.point_body}.{c.point} on "
                        f"{c.edge_body}.{c.edge}) at s = {s:.6g} with the {label}: position "
                        f"residual {r1:.3g}",
                    )
                if r2 > CHECK_TOL:
                    raise SceneError(
                        sc.file,
                        f"contact {c.name}",
                        f"the path violates Theorem 2 (Eqn 14) at this contact at s = {s:.6g} "
                        f"with the {label}: velocity residual {r2:.3g}",
                    )
            d.checks[f"{c.name} ({label})"] = worst


def _internal_forces(d):
    """Sec. IV-B: is there lambda >= 0, lambda != 0 with sum lambda_k w_k = 0?

    Checked with the default parameters along the path for the cone edges a
    moving system uses (sliding contacts on the edge opposing slip for s_dot > 0)
    and for a system at rest (every contact sticking: full cones).
    """
    import numpy as np
    from scipy.optimize import linprog

    sc, ph, cone = d.scene, d.phase, d.cone
    subs = path.defaults(sc)
    args = list(subs)
    qf = sp.lambdify([S] + args, d.path.q, "math")
    dqf = sp.lambdify([S] + args, d.dq, "math")
    bf = sp.lambdify(list(ph.q) + args, [list(b) for b in cone.b], "math")
    slipf = sp.lambdify(list(ph.dq) + list(ph.q) + args, [e for _, e in ph.slip], "math")
    sliding = [n for n, _ in ph.slip]
    d.internal = {"moving": [], "rest": []}
    d.samples = sample_points(sc, subs, 41)
    for s in d.samples:
        vals = [subs[a] for a in args]
        try:
            q, dq = qf(s, *vals), dqf(s, *vals)
            B = np.array(bf(*q, *vals), dtype=float).T  # 3 x K object accelerations
            slip = dict(zip(sliding, slipf(*dq, *q, *vals)))
        except (ValueError, ZeroDivisionError, OverflowError, TypeError):
            continue
        if not np.all(np.isfinite(B)):
            continue
        keep = [
            k
            for k, (cn, sign, _) in enumerate(cone.edges)
            if cn not in slip or slip[cn] == 0 or sign == (-1 if slip[cn] > 0 else 1)
        ]
        for label, cols in (("moving", keep), ("rest", list(range(B.shape[1])))):
            Bk = B[:, cols]
            K = Bk.shape[1]
            res = linprog(
                np.zeros(K),
                A_eq=np.vstack([Bk, np.ones((1, K))]),
                b_eq=np.r_[np.zeros(3), 1.0],
                bounds=[(0, None)] * K,
                method="highs",
            )
            if res.status == 0:
                d.internal[label].append(s)
