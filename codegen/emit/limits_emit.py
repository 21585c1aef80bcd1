"""The limits kernel of a scene with the robot's limits (runtime/cc_limits.h): per joint of q_r,
CC_LIMITS_STRIDE(ngen) reals at s: q_lo, q_hi, vmax, amax, tau_lo, tau_hi, then the torque's
a, b, c and its h per cone edge (codegen/derive/dynamics.py). None for a scene without limits, so that
every other scene's C is unchanged."""

from dataclasses import dataclass

import sympy as sp

from ..derive import dynamics
from ..scene import limits

INF = "(cc_real)HUGE_VAL"


@dataclass(frozen=True)
class LimitsView:
    lines: list  # the kernel's body
    voids: str  # (void) of the unused arguments
    nr: int
    coupled: int  # 1: a torque row has h (a contact on the arm)
    nw_args: list  # CC_LIMITS_NW's arguments: nq, nr, ngen, ntau
    doc: list  # per joint, what it limits (the comment)


def _joint_rows(j, tq, i, ngen):
    """(outputs as (offset, expr)), (offsets of +-inf as (offset, sign)), the doc of one joint."""
    lim = j.limits
    outs, infs, doc = [], [], []
    pos = lim.position if lim is not None else None
    for off, e, sign in ((0, pos and pos[0], -1), (1, pos and pos[1], 1)):
        (outs.append((off, e)) if e is not None else infs.append((off, sign)))
    for off, e, what in ((2, lim and lim.vmax, "vmax"), (3, lim and lim.amax, "amax")):
        (outs.append((off, e)) if e is not None else infs.append((off, 1)))
        doc += [what] if e is not None else []
    tr = lim.torque if lim is not None else None
    if tr is not None:
        outs += [(4, tr[0]), (5, tr[1])]
        doc.append("torque")
    else:
        infs += [(4, -1), (5, 1)]
    if pos is not None:
        doc.insert(0, "position")
    if tq is not None:
        outs += [(6, tq.a[i]), (7, tq.b[i]), (8, tq.c[i])] + [(9 + k, tq.h[i][k]) for k in range(ngen)]
    else:
        outs += [(k, sp.Integer(0)) for k in range(6, 9 + ngen)]
    return outs, infs, doc


def view(d, printer, ctype):
    """The LimitsView of the derivation d (its printer names q, dq, ddq and the parameters)."""
    sc = d.scene
    if not limits.has_limits(sc):
        return None
    from .emit import Block, _voids  # (emit imports this module)

    joints = [j for a in sc.arms for j in a.joints]
    ngen = len(d.cone.edges)
    stride = 9 + ngen
    tq = dynamics.torque(sc, d.kin, d.cone, d.phase) if limits.has_torque(sc) else None
    outs, inf_lines, docs = [], [], []
    for i, j in enumerate(joints):
        o, infs, doc = _joint_rows(j, tq, i, ngen)
        outs += [(f"lim[{i * stride + off}]", e) for off, e in o]
        inf_lines += [f"lim[{i * stride + off}] = {'-' if s < 0 else ''}{INF};" for off, s in infs]
        docs.append(f"{j.name}: {', '.join(doc) if doc else 'no limits'}")
    blk = Block(printer, outs, ctype, "lm")
    lines = blk.lines + inf_lines
    coupled = int(tq is not None and any(x != 0 for row in tq.h for x in row))
    nq, ntau = len(d.phase.q), sum(1 for ck in d.kin.contacts if ck.tau is not None)
    return LimitsView(
        lines, _voids(lines, ["p", "q", "dq", "ddq"]), len(joints), coupled, [nq, len(joints), ngen, ntau], docs
    )
