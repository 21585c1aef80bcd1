"""The C of numeric inverse kinematics (codegen/derive/numik.py): per arm, F and J = dF/dx, -F_s and
-R2 (the implicit function theorem's right-hand sides) as CSE'd blocks, in a static const
cc_ik_system; the damped Newton solve (Levenberg-Marquardt), the continuation from the start of
the range and the small linear solves are the runtime's (runtime/cc_ik.{h,c}, cc_ik_solve). The
kernels take the prepared set (its parameters, and with [path.waypoints] the runtime spline,
evaluated at the kernel's s)."""

import re

from ..derive import numpose

SPLINE_MARK = "/* the runtime spline at s */"  # replaced by the SplineView's eval lines (with_spline)


def _kernel(printer, ctype, head, outs, syms, lines_void, pfx):
    from .emit import Block, _voids

    saved = {k: printer.names.get(k) for k in syms}
    printer.names.update(syms)
    b = Block(printer, outs, ctype, "ik")
    for k, v in saved.items():
        if v is None:
            printer.names.pop(k, None)
        else:
            printer.names[k] = v
    text = "\n".join(b.lines)
    body = ["    " + ln for ln in b.lines]
    v = _voids(b.lines + (["s"] if "spl[" in text else []), lines_void)  # the spline is evaluated at s
    pre = [f"    const {pfx}_params *p = &((const {pfx}_prepared *)vpp)->p;"] if re.search(r"\bp\b", text) else []
    pre += ["    " + SPLINE_MARK] if "spl[" in text else []
    void = "(void)vpp; " if not pre else ""
    return [head, "{"] + pre + body + (["    " + void + v] if v or void else []) + ["}"]


def with_spline(lines, spline):
    """The kernels' lines with the runtime spline's evaluation (waypoints.SplineView.eval) at the mark."""
    out = []
    for ln in lines:
        out += ["    " + e for e in spline.eval] if ln.strip() == SPLINE_MARK else [ln]
    return out


def c_model(d, printer, pfx, ctype, joint_index):
    """The template's ik fields: {"ik_funcs": lines before the path kernel (each system's kernels and
    its const cc_ik_system; SPLINE_MARK where a kernel evaluates the waypoints' spline), "ik_path":
    its lines after the path block (status in ik_st)}."""
    iks = d.path.ik
    lit = printer._lit
    out = []
    sig = f"(const void *vpp, {ctype} s, const {ctype} *x"
    for ik in iks:
        a = f"{pfx}_ik_{ik.arm.name}"
        xs = {u: f"x[{k}]" for k, u in enumerate(ik.unknown)}
        dxs = {u: f"dx[{k}]" for k, u in enumerate(ik.dx)}
        n = len(ik.unknown)
        outs = [(f"F[{i}]", ik.F[i]) for i in range(n)] + [
            (f"J[{i}][{j}]", ik.J[i, j]) for i in range(n) for j in range(n)
        ]
        fj = f"static void {a}_fj{sig}, {ctype} *F, {ctype} (*J)[CC_IK_MAX])"
        out += [""] + _kernel(printer, ctype, fj, outs, xs, ["s", "x"], pfx)
        fs = [(f"b[{i}]", -ik.Fs[i]) for i in range(n)]
        out += [""] + _kernel(printer, ctype, f"static void {a}_fs{sig}, {ctype} *b)", fs, xs, ["s", "x"], pfx)
        r2 = [(f"b[{i}]", -ik.R2[i]) for i in range(n)]
        head = f"static void {a}_r2{sig}, const {ctype} *dx, {ctype} *b)"
        out += [""] + _kernel(printer, ctype, head, r2, {**xs, **dxs}, ["s", "x", "dx"], pfx)
        out += [
            "",
            f"static const {ctype} {a}_seed[{n}] = {{ {', '.join(lit(v) for v in ik.seed)} }};",
            f"static const cc_ik_system {a}_arm = {{ {n}, {a}_fj, {a}_fs, {a}_r2, {a}_seed, {lit(ik.sign)} }};",
        ]
    return out[1:], _path_lines(iks, pfx, ctype, joint_index)


def _path_lines(iks, pfx, ctype, joint_index):
    """The path kernel's lines after its block: each arm solved (from seed, its joints' entries of
    NQ_R, or the continuation), q, q', q'' filled, ik_st its status."""
    lines = [
        f"const {pfx}_prepared *ik_pp = (const {pfx}_prepared *)vpp;",
        "int ik_st = CC_CONE_OK;",
        "(void)p; /* (a baked build's path block reads no field) */",
    ]
    for ik in iks:
        if getattr(ik, "npose", 0):  # the object's pose and the arms (codegen/derive/numpose.py)
            lines += numpose.path_lines(ik, pfx, ctype, joint_index)
            continue
        a = f"{pfx}_ik_{ik.arm.name}"
        n = len(ik.unknown)
        idx = [joint_index[str(u)] for u in ik.unknown]
        zero = "CC_R(0.0)"
        lines += [
            "if (ik_st == CC_CONE_OK) {",
            f"    {ctype} x[{n}] = {{ {zero} }}, d1[{n}] = {{ {zero} }}, d2[{n}] = {{ {zero} }}, x0[{n}];",
        ]
        lines += [f"    x0[{k}] = seed ? seed[{i - 3}] : {zero};" for k, i in enumerate(idx)]
        lines += [
            f"    ik_st = cc_ik_solve(&{a}_arm, vpp, s, ik_pp->s_min, ik_pp->s_max - ik_pp->s_min, "
            f"seed ? x0 : 0, x, d1, d2);"
        ]
        for k, i in enumerate(idx):
            lines += [f"    q[{i}] = x[{k}];", f"    dq[{i}] = d1[{k}];", f"    ddq[{i}] = d2[{k}];"]
        lines += ["}"]
    # the first solve needs no test of ik_st, which is OK there (cppcheck: a condition always true)
    if len(lines) > 3 and lines[3] == "if (ik_st == CC_CONE_OK) {":
        lines[3] = "{"
    return lines
