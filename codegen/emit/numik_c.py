"""The C of numeric inverse kinematics (codegen/derive/numik.py): per arm, F and J = dF/dx, -F_s and
-R2 (the implicit function theorem's right-hand sides) as CSE'd blocks; once, the damped Newton
solve (Levenberg-Marquardt), the continuation from the start of the range and the small linear
solves (Gaussian elimination with partial pivoting). C99: fixed sizes, no heap, no recursion,
the arms' tables static const."""

from ..derive import numik, numpose

SOLVER = r"""
/* Numeric inverse kinematics (codegen/numik.py): an arm's joints x solve F(x, s) = 0 (its fixed
 * contacts; a redundant arm also n(x, s) . (x - centre) = 0) by damped Newton; x' and x'' by the
 * implicit function theorem, J x' = -F_s, J x'' = -R2. Statuses: SINGULAR where J's condition
 * estimate (min |pivot| / max |pivot|) is below {P}_IK_RCOND, DOMAIN where the solve does not
 * converge in {P}_IK_MAXIT iterations, lands farther than {P}_IK_JUMP from its seed or where det J has
 * another sign than at the generation's seed (a lost branch). */
#define {P}_IK_N {N}
#define {P}_IK_MAXIT {MAXIT}
#define {P}_IK_STEPS {STEPS}
#define {P}_IK_JUMP CC_R({JUMP})
#define {P}_IK_RCOND CC_R({RCOND})
typedef struct {{
    int n;
    void (*fj)(const {pfx}_params *p, cc_real s, const cc_real *x, cc_real *F, cc_real (*J)[{P}_IK_N]);
    void (*fs)(const {pfx}_params *p, cc_real s, const cc_real *x, cc_real *b);
    void (*r2)(const {pfx}_params *p, cc_real s, const cc_real *x, const cc_real *dx, cc_real *b);
    const cc_real *seed; /* the solution at the start of the range with the default parameters */
    cc_real sign;        /* the sign of det J there: the branch (a solution with the other sign is another) */
}} {pfx}_ik_arm;

static cc_real {pfx}_ik_max(const cc_real *v, int n)
{{
    cc_real m = CC_R(0.0);
    int i;
    for (i = 0; i < n; ++i) {{
        m = isnan(v[i]) || fabs(v[i]) > m ? fabs(v[i]) : m;
    }}
    return m;
}}

/* y = A^-1 b (A, b overwritten): elimination with partial pivoting; returns min |pivot| / max |pivot|
 * (0 for a zero pivot: y not written) */
static cc_real {pfx}_ik_lin(int n, cc_real (*A)[{P}_IK_N], cc_real *b, cc_real *y)
{{
    cc_real lo = CC_R(0.0), hi = CC_R(0.0);
    int i, j, k;
    for (k = 0; k < n; ++k) {{
        int r = k;
        for (i = k + 1; i < n; ++i) {{
            r = fabs(A[i][k]) > fabs(A[r][k]) ? i : r;
        }}
        for (j = 0; j < n; ++j) {{
            const cc_real t = A[k][j];
            A[k][j] = A[r][j];
            A[r][j] = t;
        }}
        {{
            const cc_real t = b[k];
            b[k] = b[r];
            b[r] = t;
        }}
        if (!(fabs(A[k][k]) > CC_R(0.0))) {{
            return CC_R(0.0);
        }}
        lo = k == 0 || fabs(A[k][k]) < lo ? fabs(A[k][k]) : lo;
        hi = fabs(A[k][k]) > hi ? fabs(A[k][k]) : hi;
        for (i = k + 1; i < n; ++i) {{
            const cc_real f = A[i][k] / A[k][k];
            for (j = k; j < n; ++j) {{
                A[i][j] -= f * A[k][j];
            }}
            b[i] -= f * b[k];
        }}
    }}
    for (k = n - 1; k >= 0; --k) {{
        cc_real t = b[k];
        for (j = k + 1; j < n; ++j) {{
            t -= A[k][j] * y[j];
        }}
        y[k] = t / A[k][k];
    }}
    return lo / hi;
}}

/* The sign of det J (elimination with partial pivoting on a copy; 0: singular) */
static cc_real {pfx}_ik_sign(int n, cc_real (*J)[{P}_IK_N])
{{
    cc_real A[{P}_IK_N][{P}_IK_N], sign = CC_R(1.0);
    int i, j, k;
    for (i = 0; i < n; ++i) {{
        for (j = 0; j < n; ++j) {{
            A[i][j] = J[i][j];
        }}
    }}
    for (k = 0; k < n; ++k) {{
        int r = k;
        for (i = k + 1; i < n; ++i) {{
            r = fabs(A[i][k]) > fabs(A[r][k]) ? i : r;
        }}
        if (r != k) {{
            sign = -sign;
            for (j = 0; j < n; ++j) {{
                const cc_real t = A[k][j];
                A[k][j] = A[r][j];
                A[r][j] = t;
            }}
        }}
        if (!(fabs(A[k][k]) > CC_R(0.0))) {{
            return CC_R(0.0);
        }}
        sign = A[k][k] < CC_R(0.0) ? -sign : sign;
        for (i = k + 1; i < n; ++i) {{
            const cc_real f = A[i][k] / A[k][k];
            for (j = k; j < n; ++j) {{
                A[i][j] -= f * A[k][j];
            }}
        }}
    }}
    return sign;
}}

/* x solving F(x, s) = 0 from x0: (J^T J + lam diag(J^T J)) dx = -J^T F, lam / 10 on a step that lowers
 * max |F|, lam * 10 (the step refused) else; J at x. OK, or DOMAIN (not converged) */
static int {pfx}_ik_newton(const {pfx}_ik_arm *a, const {pfx}_params *p, cc_real s, const cc_real *x0,
    cc_real *x, cc_real (*J)[{P}_IK_N])
{{
    cc_real F[{P}_IK_N], F2[{P}_IK_N], J2[{P}_IK_N][{P}_IK_N], A[{P}_IK_N][{P}_IK_N], g[{P}_IK_N];
    cc_real dx[{P}_IK_N], xt[{P}_IK_N], lam = CC_R(1e-3);
    const int n = a->n;
    int i, j, k, it;
    for (i = 0; i < n; ++i) {{
        x[i] = x0[i];
    }}
    a->fj(p, s, x, F, J);
    for (it = 0; it < {P}_IK_MAXIT; ++it) {{
        const cc_real nf = {pfx}_ik_max(F, n);
        if (nf <= CC_R({TOLEPS}) * CC_EPS * (CC_R(1.0) + {pfx}_ik_max(x, n))) {{
            return CC_CONE_OK;
        }}
        if (!(nf == nf) || !({pfx}_ik_max(x, n) < CC_R(1e30))) {{
            return CC_SCENE_DOMAIN;
        }}
        for (i = 0; i < n; ++i) {{
            g[i] = CC_R(0.0);
            for (k = 0; k < n; ++k) {{
                g[i] -= J[k][i] * F[k];
            }}
            for (j = 0; j < n; ++j) {{
                A[i][j] = CC_R(0.0);
                for (k = 0; k < n; ++k) {{
                    A[i][j] += J[k][i] * J[k][j];
                }}
            }}
        }}
        for (i = 0; i < n; ++i) {{
            A[i][i] += lam * A[i][i];
        }}
        if (!({pfx}_ik_lin(n, A, g, dx) > CC_R(0.0))) {{
            lam *= CC_R(10.0);
            continue;
        }}
        for (i = 0; i < n; ++i) {{
            xt[i] = x[i] + dx[i];
        }}
        a->fj(p, s, xt, F2, J2);
        if ({pfx}_ik_max(F2, n) < nf) {{
            for (i = 0; i < n; ++i) {{
                x[i] = xt[i];
                F[i] = F2[i];
                for (j = 0; j < n; ++j) {{
                    J[i][j] = J2[i][j];
                }}
            }}
            lam = lam / CC_R(10.0) > CC_R(1e-12) ? lam / CC_R(10.0) : CC_R(1e-12);
        }} else {{
            lam *= CC_R(10.0);
        }}
    }}
    return CC_SCENE_DOMAIN;
}}

/* b overwritten by J^-1 b, J kept; the condition estimate */
static cc_real {pfx}_ik_apply(int n, cc_real (*J)[{P}_IK_N], cc_real *b, cc_real *y)
{{
    cc_real A[{P}_IK_N][{P}_IK_N];
    int i, j;
    for (i = 0; i < n; ++i) {{
        for (j = 0; j < n; ++j) {{
            A[i][j] = J[i][j];
        }}
    }}
    return {pfx}_ik_lin(n, A, b, y);
}}

/* x, x', x'' of an arm at s: with seed, one solve from it; without, the continuation from the start
 * of the range s0 (span: the range's length) in at most {P}_IK_STEPS steps of x' ds from a->seed */
static int {pfx}_ik_solve(const {pfx}_ik_arm *a, const {pfx}_params *p, cc_real s, cc_real s0, cc_real span,
    const cc_real *seed, cc_real *x, cc_real *d1, cc_real *d2)
{{
    cc_real J[{P}_IK_N][{P}_IK_N], b[{P}_IK_N], pred[{P}_IK_N] = {{ CC_R(0.0) }};
    const int n = a->n;
    int i, k, steps = 0, st;
    st = {pfx}_ik_newton(a, p, seed ? s : s0, seed ? seed : a->seed, x, J);
    if (st == CC_CONE_OK && seed) {{
        for (i = 0; i < n; ++i) {{
            pred[i] = seed[i];
        }}
    }} else if (st == CC_CONE_OK && s != s0) {{
        const cc_real r = (cc_real){P}_IK_STEPS * fabs(s - s0) / span;
        steps = !(r < (cc_real){P}_IK_STEPS) ? {P}_IK_STEPS : (int)ceil(r);
    }}
    for (k = 1; st == CC_CONE_OK && k <= steps; ++k) {{
        const cc_real h = (s - s0) / (cc_real)steps;
        a->fs(p, s0 + (s - s0) * (cc_real)k / (cc_real)steps - h, x, b);
        if (!({pfx}_ik_apply(n, J, b, d1) > CC_R(0.0))) {{
            return CC_CONE_SINGULAR;
        }}
        for (i = 0; i < n; ++i) {{
            pred[i] = x[i] + d1[i] * h;
        }}
        st = {pfx}_ik_newton(a, p, s0 + (s - s0) * (cc_real)k / (cc_real)steps, pred, x, J);
        st = st == CC_CONE_OK && {pfx}_ik_sign(n, J) != a->sign ? CC_SCENE_DOMAIN : st;
    }}
    st = st == CC_CONE_OK && {pfx}_ik_sign(n, J) != a->sign ? CC_SCENE_DOMAIN : st; /* another branch */
    for (i = 0; st == CC_CONE_OK && (seed || steps > 0) && i < n; ++i) {{
        st = fabs(x[i] - pred[i]) <= {P}_IK_JUMP ? CC_CONE_OK : CC_SCENE_DOMAIN;
    }}
    if (st != CC_CONE_OK) {{
        return st;
    }}
    a->fs(p, s, x, b);
    if (!({pfx}_ik_apply(n, J, b, d1) >= {P}_IK_RCOND)) {{
        return CC_CONE_SINGULAR;
    }}
    a->r2(p, s, x, d1, b);
    (void){pfx}_ik_apply(n, J, b, d2);
    return CC_CONE_OK;
}}
"""


def _kernel(printer, ctype, head, outs, syms, lines_void):
    from .emit import Block, _voids

    saved = {k: printer.names.get(k) for k in syms}
    printer.names.update(syms)
    b = Block(printer, outs, ctype, "ik")
    for k, v in saved.items():
        if v is None:
            printer.names.pop(k, None)
        else:
            printer.names[k] = v
    body = ["    " + ln for ln in b.lines]
    v = _voids(b.lines, lines_void)
    return [head, "{"] + body + (["    " + v] if v else []) + ["}"]


def c_model(d, printer, pfx, ctype, joint_index):
    """The template's ik fields: {"ik_funcs": lines before the path kernel, "ik_path": its lines after
    the path block (status in ik_st), "ntau_ik": the extra scratch slot's index}."""
    iks = d.path.ik
    N = max(len(ik.unknown) for ik in iks)
    P = pfx.upper()
    lit = printer._lit
    out = SOLVER.format(
        P=P,
        pfx=pfx,
        N=N,
        MAXIT=numik.IK_MAXIT,
        STEPS=numik.IK_STEPS,
        JUMP=repr(numik.IK_JUMP),
        RCOND=repr(numik.IK_RCOND),
        TOLEPS=repr(numik.IK_TOL_EPS),
    ).split("\n")[1:-1]
    sig = f"(const {pfx}_params *p, {ctype} s, const {ctype} *x"
    for ik in iks:
        a = f"{pfx}_ik_{ik.arm.name}"
        xs = {u: f"x[{k}]" for k, u in enumerate(ik.unknown)}
        dxs = {u: f"dx[{k}]" for k, u in enumerate(ik.dx)}
        n = len(ik.unknown)
        outs = [(f"F[{i}]", ik.F[i]) for i in range(n)] + [
            (f"J[{i}][{j}]", ik.J[i, j]) for i in range(n) for j in range(n)
        ]
        out += [""] + _kernel(
            printer, ctype, f"static void {a}_fj{sig}, {ctype} *F, {ctype} (*J)[{P}_IK_N])", outs, xs, ["p", "s", "x"]
        )
        out += [""] + _kernel(
            printer,
            ctype,
            f"static void {a}_fs{sig}, {ctype} *b)",
            [(f"b[{i}]", -ik.Fs[i]) for i in range(n)],
            xs,
            ["p", "s", "x"],
        )
        out += [""] + _kernel(
            printer,
            ctype,
            f"static void {a}_r2{sig}, const {ctype} *dx, {ctype} *b)",
            [(f"b[{i}]", -ik.R2[i]) for i in range(n)],
            {**xs, **dxs},
            ["p", "s", "x", "dx"],
        )
        out += [
            "",
            f"static const {ctype} {a}_seed[{n}] = {{ {', '.join(lit(v) for v in ik.seed)} }};",
            f"static const {pfx}_ik_arm {a}_arm = {{ {n}, {a}_fj, {a}_fs, {a}_r2, {a}_seed, {lit(ik.sign)} }};",
        ]
    return out, _path_lines(iks, pfx, ctype, joint_index)


def _path_lines(iks, pfx, ctype, joint_index):
    """The path kernel's lines after its block: each arm solved (from seed, its joints' entries of
    NQ_R, or the continuation), q, q', q'' filled, ik_st its status."""
    lines = [f"const {pfx}_prepared *ik_pp = (const {pfx}_prepared *)vpp;", "int ik_st = CC_CONE_OK;"]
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
            f"    ik_st = {pfx}_ik_solve(&{a}_arm, p, s, ik_pp->s_min, ik_pp->s_max - ik_pp->s_min, "
            f"seed ? x0 : 0, x, d1, d2);"
        ]
        for k, i in enumerate(idx):
            lines += [f"    q[{i}] = x[{k}];", f"    dq[{i}] = d1[{k}];", f"    ddq[{i}] = d2[{k}];"]
        lines += ["}"]
    # the first solve needs no test of ik_st, which is OK there (cppcheck: a condition always true)
    if len(lines) > 2 and lines[2] == "if (ik_st == CC_CONE_OK) {":
        lines[2] = "{"
    return lines
