"""The object's pose by numeric solution at run time: where SymPy finds no closed
form for the object's unknown pose coordinates within POSE_SOLVE_SECONDS of CPU (codegen/derive/path.py),
or `[path] ik = "numeric"` forces it.

One system F(x, s) = 0 (the machinery of codegen/derive/numik.py, IkArm, and its C, codegen/emit/numik_c.py):
x = the object's unknown pose coordinates, then every arm's unknown joints; F = the environment
contacts' position residuals (codegen/derive/kinematics.py ContactKin.position, the given coordinates and s
substituted), then the arms' fixed contacts. The arms go numeric with the pose (their closed forms
would be in the pose, which has no C spelling of its own). J is block lower-triangular (the
environment rows do not hold the joints), so the pose, x' and x'' are those of the environment
contacts alone, and the joints those of the arms' inverse kinematics at that pose. Statuses as for
the arms: SINGULAR (J's condition estimate), DOMAIN (no convergence, a jump, a lost branch: det J's
sign, the product of the pose's and the arms').

The seed (at the start of the range with the default parameters): the pose nearest path.branch.object
among those found from a grid of starts (numik._seed), then each arm's joints at that pose nearest
path.branch.ARM, then one Newton solve of the whole system from them.
"""

import signal
import threading
from types import SimpleNamespace

import numpy as np
import sympy as sp

from . import numik
from ..errors import SceneError


class _CpuOut(BaseException):
    """Raised into SymPy by the CPU timer (BaseException: `except Exception` in SymPy does not swallow it)."""


def cpu_limited(seconds, solve):
    """solve(wall_seconds) under `seconds` of this process's user CPU time (ITIMER_VIRTUAL: the
    result does not depend on the machine's load; the wall limit passed is path.SOLVE_SECONDS, the
    budget's usual one), or None where it runs out. Outside the main thread (no signals): solve(seconds),
    a wall-clock limit as the arms' (path._timed)."""
    from .path import SOLVE_SECONDS

    if threading.current_thread() is not threading.main_thread():
        return solve(seconds)

    def out(signum, frame):
        raise _CpuOut()

    old = signal.signal(signal.SIGVTALRM, out)
    try:
        signal.setitimer(signal.ITIMER_VIRTUAL, seconds, 0.25)
        return solve(SOLVE_SECONDS)
    except _CpuOut:
        return None
    finally:
        signal.setitimer(signal.ITIMER_VIRTUAL, 0)
        signal.signal(signal.SIGVTALRM, old)


KIND = {"x": "prismatic", "y": "prismatic", "theta": "revolute"}


def solve_pose(scene, kin, obj_unknown, env_eqs, known, how, subs0, s0, qsyms):
    """Numeric pose (and arms): known gets the pose's and the joints' functions of s. Returns the IkArm."""
    f = scene.file
    arms, eqs_arm, unknown_arm = [], [], []
    for arm in scene.arms:
        mine = [(c, ck) for c, ck in zip(scene.contacts, kin.contacts) if arm.name in (c.point_body, c.edge_body)]
        unk = [qsyms[j.name] for j in arm.joints if qsyms[j.name] not in known]
        if not unk:
            continue
        bad = [c.name for c, _ in mine if c.mode != "fixed" or c.edge_body == arm.name]
        if bad:
            raise SceneError(
                f,
                f"contact {bad[0]}",
                f"a numeric object pose solves arm {arm.name} numerically too, "
                "which handles fixed contacts of its points only: give the object's pose in path.given",
            )
        eqs = [sp.expand(e.subs(known)) for _, ck in mine for e in ck.position]
        eqs = _centred([e for e in eqs if e.free_symbols & set(unk)], unk, scene.ik_centre.get(arm.name))
        arms.append((arm, unk, eqs))
        eqs_arm += eqs
        unknown_arm += unk
    joints = [SimpleNamespace(name=str(u), type=KIND[str(u)]) for u in obj_unknown]
    body = SimpleNamespace(name="object", joints=joints)
    pose = numik.IkArm(scene, body, obj_unknown, env_eqs, None)
    pv = [subs0[p] for p in pose.params]
    seed = list(numik._seed(pose, scene.branches.get("object", {}), pv, s0))
    at = dict(zip(obj_unknown, seed))
    for arm, unk, eqs in arms:  # each arm at the seed's pose (s = s0 there: eqs are in s too)
        sub = numik.IkArm(scene, arm, unk, [e.subs(at) for e in eqs], None)
        seed += list(numik._seed(sub, scene.branches.get(arm.name, {}), pv, s0))
    body.joints = joints + [j for arm, unk, _ in arms for j in arm.joints if any(str(u) == j.name for u in unk)]
    ik = numik.IkArm(scene, body, list(obj_unknown) + unknown_arm, list(env_eqs) + eqs_arm, None)
    ik.npose = len(obj_unknown)
    x, J = ik.newton(s0, seed, pv)
    ik.seed, ik.sign = list(x), float(np.sign(np.linalg.det(J)))
    numik._check_range(scene, ik)
    for i, u in enumerate(ik.unknown):
        known[u] = ik.expr(i)
        how[str(u)] = (
            "solved numerically from the environment contacts"
            if i < ik.npose
            else "numeric inverse kinematics at the numeric object pose"
        )
    return ik


def _centred(eqs, unk, centre):
    """A redundant arm (one joint more than its constraints) with path.ik_centre: its centring
    equation n(x, s) . (x - c) = 0 appended (numik.IkArm's, n from the arm's own rows: the pose
    rows do not hold its joints, so the combined system's stationarity is the arm's)."""
    n = len(unk)
    if len(eqs) != n - 1 or not centre:
        return eqs
    J0 = sp.Matrix(eqs).jacobian(sp.Matrix(unk))
    null = [(-1) ** k * J0[:, [c for c in range(n) if c != k]].det() for k in range(n)]
    return eqs + [sum(nk * (u - centre[str(u)]) for nk, u in zip(null, unk))]


def path_lines(ik, pfx, ctype, joint_index):
    """The path kernel's lines for the pose system (numik_c._path_lines' for an arm): the continuation
    from the start of the range; with a caller's seed (NQ_R joints), one more solve from the pose found
    and the seed's joints (so the seed chooses the arms' branch, as for a numeric arm)."""
    a = f"{pfx}_ik_{ik.arm.name}"
    n = len(ik.unknown)
    idx = [joint_index[str(u)] for u in ik.unknown]
    zero = "CC_R(0.0)"
    lines = [
        "if (ik_st == CC_CONE_OK) {",
        f"    {ctype} x[{n}] = {{ {zero} }}, d1[{n}] = {{ {zero} }}, d2[{n}] = {{ {zero} }}, x0[{n}];",
        f"    ik_st = cc_ik_solve(&{a}_arm, vpp, s, ik_pp->s_min, ik_pp->s_max - ik_pp->s_min, 0, x, d1, d2);",
        "    if (ik_st == CC_CONE_OK && seed) {",
    ]
    lines += [f"        x0[{k}] = " + (f"x[{k}];" if k < ik.npose else f"seed[{i - 3}];") for k, i in enumerate(idx)]
    lines += [
        f"        ik_st = cc_ik_solve(&{a}_arm, vpp, s, ik_pp->s_min, ik_pp->s_max - ik_pp->s_min, x0, x, d1, d2);",
        "    }",
    ]
    for k, i in enumerate(idx):
        lines += [f"    q[{i}] = x[{k}];", f"    dq[{i}] = d1[{k}];", f"    ddq[{i}] = d2[{k}];"]
    return lines + ["}"]
