"""The human-readable report of what was derived for a scene (deterministic: no timings)."""

import sympy as sp


def _m(expr):
    return f"`{sp.sstr(expr)}`"


def _runs(pts, samples):
    """Contiguous runs of sampled points."""
    inside = set(pts)
    runs, cur = [], None
    for s in samples:
        if s in inside:
            cur = [s, s] if cur is None else [cur[0], s]
        elif cur is not None:
            runs.append(cur)
            cur = None
    if cur is not None:
        runs.append(cur)
    return runs


def _path_lines(d):
    sc = d.scene
    L = [
        "## Configuration and path",
        "",
        f"q = ({', '.join(d.path.names)}); s is {sc.s_coord or 'a path parameter'} in "
        f"[{sp.sstr(sc.s_range[0])}, {sp.sstr(sc.s_range[1])}].",
        "",
    ]
    for n, e in zip(d.path.names, d.path.q):
        L.append(f"- {n}(s) = {_m(e)}  ({d.path.solved.get(n, '')})")
    if d.path.reach:
        L += ["", "Domain conditions of the closed forms (the C returns DOMAIN outside them):", ""]
        for e, kind, coord in d.path.reach:
            cond = {"nonneg": ">= 0", "unit": "in [-1, 1]", "pos": "> 0"}[kind]
            L.append(f"- {_m(e)} {cond}  (in {coord})")
    return L


def _contact_lines(d):
    sc, kin = d.scene, d.kin
    L = ["", "## Contacts", ""]
    if getattr(sc, "free_arm", False):
        L += [
            "A free arm (no contacts in the scene file): the object stays at the origin, held by the "
            "frictionless supports below; they bound nothing and push nothing on the arm "
            "(codegen/scene/free_arm.py).",
            "",
        ]
    L += [
        "| contact | point on edge | mode | rows of G_c^T | friction angle |",
        "|---|---|---|---|---|",
    ]
    for c, ck in zip(sc.contacts, kin.contacts):
        L.append(
            f"| {c.name} | {c.point_body}.{c.point} on {c.edge_body}.{c.edge} | {c.mode} | "
            f"{', '.join(map(str, ck.rows))} | {_m(c.friction)} |"
        )
    L += ["", "## Contact kinematics (Eqn 3)", "", "G_c^T (rows: contact space; columns: x, y, theta):", ""]
    for r in range(kin.GcT.shape[0]):
        L.append(f"- row {r}: {_m(list(kin.GcT[r, :]))}")
    L += ["", f"J_c (columns: {', '.join(map(str, kin.q_r))}):", ""]
    for r in range(kin.Jc.shape[0]):
        L.append(f"- row {r}: {_m(list(kin.Jc[r, :]))}")
    return L


def _cone_lines(d):
    L = [
        "",
        "## Friction cones (Eqn 4) and the acceleration cone (Theorem 1)",
        "",
        "Each contact has edges e+ = n cos(a) + t sin(a) and e- = n cos(a) - t sin(a) (n: normal force on the "
        "object, t: n rotated by +90 degrees). A = G_c^T M^-1 G(F); its face normals F_A (Eqn 16) are found "
        "at every call from the generators M^-1 w_k: a pair spans a facet when all other generators lie on one "
        "side; where A spans a subspace the C adds equality rows (the null space of G_c, and the plane of a "
        "rank-2 cone).",
        "",
    ]
    for name, sign, f in d.cone.edges:
        L.append(f"- {name} e{'+' if sign > 0 else '-'}: force {_m(list(f))}")
    L += [
        "",
        "## Sliding directions",
        "",
        "Slip velocity per unit s_dot (object minus other body, along t); a sliding contact's force is on the "
        "edge opposing it. Mode PAPER keeps the s_dot > 0 direction; mode CONSISTENT follows sign(s_dot), "
        "and sign(s_ddot) at rest.",
        "",
    ]
    for name, e in d.phase.slip:
        L.append(f"- {name}: {_m(e)}")
    return L


def _check_lines(d, mdl):
    L = [
        "",
        "## Checks made at generation (default parameters and every case)",
        "",
        f"Largest residual of the contact constraints and of Theorem 2 (Eqn 14) over {41} points of the path:",
        "",
    ]
    for k, v in d.checks.items():
        L.append(f"- {k}: {v:.2e}")
    L += ["", "## Internal forces (Sec. IV-B)", ""]
    for label, what in (("moving", "moving (s_dot > 0 sliding edges)"), ("rest", "at rest (all contacts sticking)")):
        pts = d.internal[label]
        if pts:
            runs = ", ".join(f"[{a:.4g}, {b:.4g}]" if a != b else f"{a:.4g}" for a, b in _runs(pts, d.samples))
            L.append(
                f"- {what}: internal forces exist at {len(pts)} of {len(d.samples)} sampled points "
                f"(s in {runs}): there the s_ddot bounds are necessary "
                "but not sufficient; the forces are not determined by the motion."
            )
        else:
            L.append(f"- {what}: none found at 21 sampled points.")
    L += ["", "## Generated code size (operations after CSE)", ""]
    for k, v in mdl.ops.items():
        L.append(f"- {k}: {v}")
    L.append("")
    return L


def render(d, mdl, source):
    L = [
        f"# {d.scene.title}",
        "",
        f"Derived by contactgen {mdl.version} from `{source}`. Do not edit: run `make generate`.",
        "",
    ]
    L += _path_lines(d) + _contact_lines(d) + _cone_lines(d) + _check_lines(d, mdl)
    return "\n".join(L)
