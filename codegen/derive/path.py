"""The path q(s) (paper Sec. V-A): solved from the contact constraints where a
closed form exists, otherwise given by the user; then checked (Theorem 2, Eqn 14).
"""

import math
from dataclasses import dataclass, field

import sympy as sp

from .. import budget as budgets
from ..scene import numeric
from . import numik, numpose
from ..budget import StageTimeout
from ..errors import SceneError
from .kinematics import Q_O, arm_frames, rot
from ..scene.scene import S

SOLVE_SECONDS = 20  # one sympy.solve call (within the budget): then the next method is tried
ARM_SOLVE_SECONDS = 2  # an arm's sympy.solve, then numeric inverse kinematics (codegen/derive/numik.py)
POSE_SOLVE_SECONDS = 2  # the object's pose's sympy.solve, then its numeric solution (codegen/derive/numpose.py)


@dataclass
class Path:
    q: list[sp.Expr]  # expressions in s for (x, y, theta, q_r...)
    names: list[str]
    solved: dict[str, str]  # coordinate -> how it was obtained ("s", "given", "solved: ...")
    reach: list[tuple[sp.Expr, str, str]]  # (expr, kind, where): domain conditions from sqrt/asin/acos/log
    ik: list = field(default_factory=list)  # numik.IkArm of each arm solved at run time (numeric IK)


def defaults(scene):
    return {scene.symbols[p.name]: p.default for p in scene.params}


def _num(e, subs):
    v = numeric.value(e, subs)  # bounded precision (numeric.py), never SymPy's arbitrary precision
    if not (math.isfinite(v.real) and math.isfinite(v.imag)):
        return math.nan
    return v.real if abs(v.imag) < 1e-9 * max(1.0, abs(v.real)) else math.nan


def _ik_two_joints(scene, arm, point, target, qsyms, bud, seconds=SOLVE_SECONDS):
    """Closed-form inverse kinematics of a two-joint planar chain reaching a point.

    Returns a list of candidate solutions {joint symbol: expr}. RR chains use the
    law of cosines (sympy.solve does not finish on them); other pairs go to sympy.
    """
    j1, j2 = arm.joints
    tip = sp.Matrix(arm.points[point])
    if j1.type == "revolute" and j2.type == "revolute":
        a0 = arm.base[2]
        base = sp.Matrix(arm.base[:2])
        p1 = base + rot(a0) * sp.Matrix(j1.offset)  # joint 1 position (fixed)
        o2 = sp.Matrix(j2.offset)
        dvec = target - p1
        D2 = dvec.dot(dvec)
        # |o2 + R(q2) tip|^2 = D2  ->  A cos q2 + B sin q2 = k
        A = o2[0] * tip[0] + o2[1] * tip[1]
        B = o2[1] * tip[0] - o2[0] * tip[1]
        k = (D2 - o2.dot(o2) - tip.dot(tip)) / 2
        base_ang = sp.atan2(B, A)
        sols = []
        for sign in (1, -1):
            q2 = base_ang + sign * sp.acos(k / sp.sqrt(A**2 + B**2))
            v = o2 + rot(q2) * tip
            q1 = sp.atan2(dvec[1], dvec[0]) - sp.atan2(v[1], v[0]) - a0
            sols.append({qsyms[j1.name]: q1, qsyms[j2.name]: q2})
        return sols
    # solve for a symbolic target (fast), then substitute the target's path
    o, phi = arm_frames(arm, qsyms)
    p = o + rot(phi) * tip
    TX, TY = sp.symbols("target_x target_y", real=True)
    res = _timed(
        bud,
        f"solving arm {arm.name}'s inverse kinematics",
        seconds,
        lambda: sp.solve(list(p - sp.Matrix([TX, TY])), [qsyms[j1.name], qsyms[j2.name]], dict=True),
    )
    return [{k: v.subs({TX: target[0], TY: target[1]}) for k, v in r.items()} for r in res]


def given_key(scene):
    """The scene key of the user's path expressions, for a stage that works on all of them: the one
    given coordinate that is not a number, or "path.given" (then the stage's name lists them; with
    none given, "path")."""
    keys = [n for n, e in scene.given.items() if not e.is_number]
    return f"path.given.{keys[0]}" if len(keys) == 1 else ("path.given" if scene.given else "path")


def given_what(scene):
    """ " (of x, y, theta)": the given coordinates a stage named by given_key's "path.given" works on."""
    keys = [n for n, e in scene.given.items() if not e.is_number]
    return f" (of path.given {', '.join(keys)})" if len(keys) > 1 else ""


def solve(scene, kin, budget=None):
    """Build q(s): s itself, the user's expressions, then closed forms from the contacts."""
    f = scene.file
    bud = budgets.ensure(budget, f)
    sym = {"x": Q_O[0], "y": Q_O[1], "theta": Q_O[2]}
    qsyms = {n: s for n, s in zip(scene.joint_names, kin.q_r)}
    sym.update(qsyms)
    known, how, iks = {}, {}, []
    if scene.s_coord:
        known[sym[scene.s_coord]] = S
        how[scene.s_coord] = "s"
    for name, e in scene.given.items():
        known[sym[name]] = e
        how[name] = "given"
    if scene.waypoints is not None:  # [path.waypoints]: the runtime spline of the pose (waypoints.py)
        for name, e in scene.waypoints.pose(scene.symbols, S).items():
            known[sym[name]] = e
            how[name] = "waypoints"
    subs0 = defaults(scene)
    bud.at("path.range", "deriving the path")
    s0, s1 = (numeric.real(e, subs0, 15) for e in scene.s_range)
    if not (math.isfinite(s0) and math.isfinite(s1)) or s1 <= s0:
        raise SceneError(f, "path.range", f"expected start < end with the default parameters, got [{s0}, {s1}]")
    try:
        with bud.running("solving the object's pose", given_key(scene)):
            iks += [ik for ik in [_object_pose(scene, kin, sym, known, how, subs0, s0, bud)] if ik]
        for arm in scene.arms:
            with bud.running(f"solving arm {arm.name}'s inverse kinematics", f"path.branch.{arm.name}"):
                _arm_joints(scene, kin, arm, qsyms, known, how, subs0, s0, bud, iks)
    except SceneError as exc:  # no real branch: blame a given coordinate that is no number there
        _blame_given(scene, exc, subs0, s0)
        raise
    names = ["x", "y", "theta"] + list(scene.joint_names)
    q = []
    for n in names:
        if sym[n] not in known:
            raise SceneError(f, f"path.given.{n}", "not fixed by the contacts: give it as an expression in s")
        bud.at(f"path.given.{n}" if n in scene.given else given_key(scene), "composing the path")
        e = known[sym[n]]
        # substitute remaining dependencies (e.g. robot solutions depend on the pose)
        for _ in range(3):
            e = e.subs(known)
        q.append(e)
    return Path(q, names, how, _dedupe(_reach(names, q)), iks)


def _blame_given(scene, exc, subs0, s0):
    """Raise instead of exc (no real branch at the start) an error naming the given coordinate that
    is not a finite real number there (e.g. an exp that overflows a double), if there is one."""
    if not exc.key.startswith("path.branch.") or "no real solution" not in exc.message:
        return
    at = dict(subs0)
    at[S] = s0
    for n, e in scene.given.items():
        if not math.isfinite(numeric.real(e, at)):
            raise SceneError(
                scene.file,
                f"path.given.{n}",
                f"not a finite real number at the start of the "
                f"range (s = {s0:g}) with the default parameters (in double precision)",
            ) from None


def _object_pose(scene, kin, sym, known, how, subs0, s0, bud):
    """1. the object's pose from the environment contacts."""
    f = scene.file
    obj_unknown = [sym[c] for c in ("x", "y", "theta") if sym[c] not in known]
    env_eqs = []
    for c, ck in zip(scene.contacts, kin.contacts):
        if "environment" in (c.point_body, c.edge_body):
            env_eqs += [e.subs(known) for e in ck.position]
    if not obj_unknown:
        return
    env_eqs = [e for e in env_eqs if e.free_symbols & set(obj_unknown)]
    if len(env_eqs) < len(obj_unknown):
        raise SceneError(
            f,
            "path.given",
            "the environment contacts do not fix the object's "
            f"{', '.join(str(u) for u in obj_unknown)}: give them as expressions in s",
        )
    sols = None if getattr(scene, "pose", "closed") == "numeric" else _pose_closed(f, env_eqs, obj_unknown, bud)
    if sols is None:  # no closed form within POSE_SOLVE_SECONDS, or path.pose: at run time (codegen/derive/numpose.py)
        qsyms = {n: sym[n] for n in scene.joint_names}
        return numpose.solve_pose(scene, kin, obj_unknown, env_eqs, known, how, subs0, s0, qsyms)
    sol = _pick(f, sols, obj_unknown, scene.branches.get("object", {}), subs0, s0, "object")
    bud.stage = "simplifying the object's pose"
    for u in obj_unknown:
        known[u] = sp.simplify(sol[u])
        how[str(u)] = "solved from the environment contacts"


def _pose_closed(f, env_eqs, obj_unknown, bud):
    """The object's pose's closed forms, or None where SymPy finds none within POSE_SOLVE_SECONDS."""
    try:
        return numpose.cpu_limited(
            POSE_SOLVE_SECONDS, lambda seconds: _solve_eqs(f, env_eqs, obj_unknown, "the object's pose", bud, seconds)
        )
    except SceneError as exc:
        if "no closed form" not in exc.message:
            raise
        return None


def _arm_joints(scene, kin, arm, qsyms, known, how, subs0, s0, bud, iks=None):
    """2. an arm's joints by inverse kinematics at its contacts: closed forms, else (or with
    path.ik = "numeric") numeric inverse kinematics at run time (codegen/derive/numik.py)."""
    f = scene.file
    unknown = [qsyms[j.name] for j in arm.joints if qsyms[j.name] not in known]
    if not unknown:
        return
    mine = [(c, ck) for c, ck in zip(scene.contacts, kin.contacts) if arm.name in (c.point_body, c.edge_body)]
    sols = None
    if getattr(scene, "ik", "closed") == "numeric":  # path.ik: no SymPy solve for the arms
        iks.append(numik.solve_arm(scene, kin, arm, unknown, known, how, subs0, s0))
        return
    fixed = [(c, ck) for c, ck in mine if c.mode == "fixed"]
    if len(unknown) == 2 and len(arm.joints) == 2 and fixed:
        c, ck = fixed[0]
        target = sp.Matrix([e for e in _world_at(scene, c, known)])
        try:
            sols = _ik_two_joints(scene, arm, c.point, target, qsyms, bud, ARM_SOLVE_SECONDS)
        except StageTimeout:
            sols = None
    if sols is None:
        eqs = [e.subs(known) for c, ck in mine for e in ck.position]
        eqs = [e for e in eqs if e.free_symbols & set(unknown)]
        try:
            sols = _solve_eqs(f, eqs, unknown, f"arm {arm.name}'s joints", bud, ARM_SOLVE_SECONDS)
        except SceneError as exc:
            if "no closed form" not in exc.message or not all(c.mode == "fixed" for c, _ in mine):
                raise
            iks.append(numik.solve_arm(scene, kin, arm, unknown, known, how, subs0, s0))
            return
    sol = _pick(f, sols, unknown, scene.branches.get(arm.name, {}), subs0, s0, arm.name)
    for u in unknown:
        known[u] = sol[u]
        how[str(u)] = f"inverse kinematics at contact {', '.join(c.name for c, _ in mine)}"


def _reach(names, q):
    """Domain conditions of the closed forms: square roots, asin/acos, log."""
    reach = []
    for n, e in zip(names, q):
        for a in sorted(e.atoms(sp.sqrt, sp.asin, sp.acos, sp.log, sp.Pow), key=sp.default_sort_key):
            if isinstance(a, sp.Pow):
                if a.exp.is_Rational and a.exp.q == 2:
                    reach.append((a.base, "nonneg", n))
            elif isinstance(a, (sp.asin, sp.acos)):
                reach.append((a.args[0], "unit", n))
            elif isinstance(a, sp.log):
                reach.append((a.args[0], "pos", n))
    return reach


def _dedupe(reach):
    out, seen = [], set()
    for e, k, n in reach:
        key = (sp.srepr(e), k)
        if key not in seen:
            seen.add(key)
            out.append((e, k, n))
    return out


def _world_at(scene, c, known):
    """World position of a fixed contact's 'at' point, in s."""
    from .kinematics import X, Y, TH

    body = c.edge_body
    v = sp.Matrix(scene.points_of(body)[c.at])
    if body == "object":
        w = sp.Matrix([X, Y]) + rot(TH) * v
    else:
        w = v
    return [e.subs(known) for e in w]


def _solve_eqs(f, eqs, unknown, what, bud, seconds=SOLVE_SECONDS):
    """Closed forms of the unknowns. With more equations than unknowns (a given
    coordinate over-constrains the contacts), solve square subsets: the path
    check then names the contact that the solution violates."""
    import itertools

    subsets = [eqs] + ([list(c) for c in itertools.combinations(eqs, len(unknown))] if len(eqs) > len(unknown) else [])
    for sub in subsets:
        sols = _solve_once(f, sub, unknown, what, bud, seconds)
        if sols:
            return sols
    raise SceneError(
        f,
        "path.given",
        f"SymPy found no closed form for {what}: give {', '.join(map(str, unknown))} as expressions in s",
    )


def _solve_once(f, eqs, unknown, what, bud, seconds=SOLVE_SECONDS):
    try:
        sols = _timed(bud, f"solving {what}", seconds, lambda: sp.solve(eqs, unknown, dict=True))
    except StageTimeout:
        raise SceneError(
            f,
            "path.given",
            f"SymPy found no closed form for {what} within {seconds} s: "
            f"give {', '.join(map(str, unknown))} as expressions in s",
        ) from None
    except (NotImplementedError, ValueError, TypeError):
        sols = []
    return [s for s in sols if all(u in s for u in unknown)]


def _timed(bud, stage, seconds, solve):
    """solve() under `seconds`; a shorter limit than SOLVE_SECONDS (an arm's, ARM_SOLVE_SECONDS, then
    numeric inverse kinematics) counts this process's CPU time: a wall-clock timeout after less (a
    loaded machine) runs it again under SOLVE_SECONDS, so the generated C does not depend on the load."""
    import time

    t0 = time.process_time()
    try:
        with bud.running(stage, seconds=seconds):
            return solve()
    except StageTimeout:
        if seconds >= SOLVE_SECONDS or time.process_time() - t0 >= seconds:
            raise
    with bud.running(stage, seconds=SOLVE_SECONDS):
        return solve()


def _pick(f, sols, unknown, hint, subs0, s0, who):
    """Choose among closed-form branches: real at the start, nearest to the user's hint."""
    subs = dict(subs0)
    subs[S] = s0
    cands = []
    for sol in sols:
        vals = {str(u): _num(sol[u], subs) for u in unknown}
        if all(math.isfinite(v) for v in vals.values()):
            cands.append((sol, vals))
    if not cands:
        raise SceneError(
            f,
            f"path.branch.{who}",
            f"no real solution for {', '.join(map(str, unknown))} at the "
            f"start of the range (s = {s0:g}) with the default parameters: the {who} cannot reach",
        )
    if len(cands) == 1:
        return cands[0][0]
    if not hint:
        listing = "; ".join(", ".join(f"{k} = {v:.4g}" for k, v in vals.items()) for _, vals in cands)
        raise SceneError(
            f,
            f"path.branch.{who}",
            f"{len(cands)} branches ({listing}) at s = {s0:g}: choose one "
            f"with path.branch.{who} = {{ joint = value near the start }}",
        )

    def dist(vals):
        return sum((vals[k] - v) ** 2 for k, v in hint.items() if k in vals)

    cands.sort(key=lambda cv: dist(cv[1]))
    return cands[0][0]
