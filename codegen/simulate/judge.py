"""What a rollout must achieve (Criteria) and the verdict on its records."""

from dataclasses import dataclass

import numpy as np


@dataclass
class Criteria:
    goal_tol: float = 0.05  # rad (or m): |s - s_goal| at the end and throughout the hold
    rest_speed: float = 0.05  # |s_dot| at the end of the hold
    gap_tol: float = 0.005  # m: |gap| at every contact, from start to end of hold
    slip_tol: float = 0.005  # m: slip at fixed contacts


def _contact_reasons(t, gap, slip, cr):
    """the contacts that opened or slipped beyond the criteria, and when"""
    reasons = []
    for n in gap:
        gm = float(np.max(np.abs(gap[n])))
        if gm > cr.gap_tol:
            i = int(np.argmax(np.abs(gap[n])))
            reasons.append(f"contact {n}: |gap| = {1e3 * gm:.1f} mm > {1e3 * cr.gap_tol:.0f} mm at t = {t[i]:.3f} s")
    for n in slip:
        sm = float(np.max(np.abs(slip[n])))
        if sm > cr.slip_tol:
            i = int(np.argmax(np.abs(slip[n])))
            reasons.append(f"contact {n}: slip = {1e3 * sm:.1f} mm > {1e3 * cr.slip_tol:.0f} mm at t = {t[i]:.3f} s")
    return reasons


def judge(t, s, sdot, s_plan, Q, gap, slip, T_end, s_goal, cr):
    """(final, reasons) of a rollout's records against the criteria cr: the end and the hold
    (t >= T_end) at s_goal and at rest, every gap and slip within its tolerance"""
    hold = t >= T_end - 1e-9
    reasons = []
    final = dict(
        s=float(s[-1]),
        s_dot=float(sdot[-1]),
        s_goal=s_goal,
        q=Q[-1].tolist(),
        max_track=float(np.max(np.abs(s - s_plan))),
        max_hold_error=float(np.max(np.abs(s[hold] - s_goal))),
    )
    if abs(s[-1] - s_goal) > cr.goal_tol:
        reasons.append(f"end: |s - s_goal| = {abs(s[-1] - s_goal):.4f} > {cr.goal_tol}")
    if final["max_hold_error"] > cr.goal_tol:
        reasons.append(f"hold: max |s - s_goal| = {final['max_hold_error']:.4f} > {cr.goal_tol}")
    if abs(sdot[-1]) > cr.rest_speed:
        reasons.append(f"not at rest: |s_dot| = {abs(sdot[-1]):.4f} > {cr.rest_speed}")
    return final, reasons + _contact_reasons(t, gap, slip, cr)
