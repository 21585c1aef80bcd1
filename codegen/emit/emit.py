"""Derivation -> plain data for the templates -> C files (byte-identical for the same input)."""

import re
from pathlib import Path

import jinja2
import sympy as sp

from .. import __version__, resources
from . import limits_emit, numik_c
from ..derive import numik
from ..scene import rounding, waypoints
from .blocks import (
    REACH_WHY,
    Block,
    CaseView,
    ContactView,
    MarginView,
    ParamView,
    ReachView,
    TemplateModel,
    _expr,
    _rows,
)
from .printer import CPrinter
from ..scene.scene import S

TEMPLATES = resources.templates_dir()


def environment():
    return jinja2.Environment(
        loader=jinja2.FileSystemLoader(str(TEMPLATES)),
        undefined=jinja2.StrictUndefined,
        trim_blocks=True,
        lstrip_blocks=True,
        keep_trailing_newline=True,
        autoescape=False,
    )


GRAM_ENTRIES = ((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2))


def _gram_lines(printer, gct, m, ctype):
    """The numbers of the library's singularity test: det(G_c G_c^T) and the
    product of its diagonal (Hadamard: their ratio is in [0, 1]), from the
    kernel's G_c^T outputs as written (k->GcT[r][c]) with its constant entries
    folded, so the products with its zeros and ones are not in the C. Its own
    block after the kernel's, so the kernel's CSE (and so its outputs, bit for
    bit) is that of a kernel without it; the determinant in cofactor form over
    the Gram entries (GRAM_ENTRIES), as cc_cone_gram computes it."""
    cells = sp.Matrix(m, 3, lambda r, c: gct[3 * r + c] if gct[3 * r + c].is_Number else sp.Symbol(f"_GcT_{r}_{c}"))
    for r in range(m):
        for c in range(3):
            if not cells[r, c].is_Number:
                printer.names[cells[r, c]] = f"k->GcT[{r}][{c}]"
    gram = cells.T * cells
    g = {ab: sp.Symbol(f"_g{ab[0]}{ab[1]}") for ab in GRAM_ENTRIES}
    lines = []
    for (a, b), x in g.items():
        printer.names[x] = f"g{a}{b}"
        lines.append(f"const {ctype} g{a}{b} = {printer.doprint(sp.expand(gram[a, b]))};")
    det = (
        g[0, 0] * (g[1, 1] * g[2, 2] - g[1, 2] * g[1, 2])
        + g[0, 1] * (g[0, 2] * g[1, 2] - g[0, 1] * g[2, 2])
        + g[0, 2] * (g[0, 1] * g[1, 2] - g[0, 2] * g[1, 1])
    )
    lines.append(f"k->gram[0] = {printer.doprint(det)};")
    lines.append(f"k->gram[1] = {printer.doprint(g[0, 0] * g[1, 1] * g[2, 2])};")
    for x in list(cells) + list(g.values()):
        printer.names.pop(x, None)
    return lines


def _balanced_sum(terms):
    """terms summed as a balanced tree (independent additions), parenthesised."""
    while len(terms) > 1:
        terms = [f"({terms[i]} + {terms[i + 1]})" if i + 1 < len(terms) else terms[i] for i in range(0, len(terms), 2)]
    return terms[0]


def _reach_conds(reach_kinds, lit):
    """C conditions, true where reach_i is out of its closed form's reach (NaN too):
    a square root's argument below 0, an asin/acos argument outside [-1, 1], a log's
    at most 0 (the reach kernel's and the kinematics kernel's tests)."""
    zero = lit(0)
    tests = {
        "nonneg": "!(reach_{i} >= %s)" % zero,
        "unit": "!(reach_{i} >= %s && reach_{i} <= %s)" % (lit(-1), lit(1)),
        "pos": "!(reach_{i} > %s)" % zero,
    }
    return [tests[k].format(i=i) for i, k in enumerate(reach_kinds)]


def _voids(lines, names):
    """`(void)x;` for each of the kernel's arguments `names` its lines do not use."""
    text = "\n".join(lines)
    return " ".join(f"(void){n};" for n in names if not re.search(rf"\b{n}\b", text))


def _kin_tests(outputs, ntau, reach_kinds, params, lit, ctype):
    """The kinematics kernel's last lines: DOMAIN where a closed form is out of
    its reach or a contact is off its edge (tau_j outside [0, 1]), SINGULAR where
    an output is not finite (one sum of the outputs that are not a number or a
    parameter, which the parameter checks keep finite: non-finite if any term
    is, or, harmlessly, where finite terms near the largest real overflow it),
    else OK."""
    zero, one = lit(0), lit(1)
    conds = _reach_conds(reach_kinds, lit) + [f"!(tau_{j} >= {zero} && tau_{j} <= {one})" for j in range(ntau)]
    lines = []
    terms = [lv for lv, e in outputs if not (e.is_Number or e in params)]
    total = _balanced_sum(terms) if terms else zero
    rows, cur = [], ""
    for piece in total.split(" + "):  # wrapped at the additions
        if cur and len(cur) + len(piece) > 150:
            rows.append(cur + " +")
            cur = piece
        else:
            cur = f"{cur} + {piece}" if cur else piece
    rows.append(cur)
    lines.append(f"const {ctype} sum = " + "\n        ".join(rows) + ";")
    status = "isfinite(sum) ? CC_CONE_OK : CC_CONE_SINGULAR"
    if conds:
        status = "(" + " || ".join(conds) + ")\n        ? CC_SCENE_DOMAIN : " + status
    lines.append(f"return {status};")
    return lines


def _check_scales(printer, ph, subst, reach, m, n_arith, lit, ctype):
    """The kinematics kernel's lines for a user-given path: k->ubar[0 .. 2m - 1], the magnitudes
    of the robot-side rows of u1 and u2, and k->ubar[2m], rho, the bound on the relative error
    of the path's derivatives (codegen/scene/rounding.py). Their own CSE block (prefix ub), so that
    the kernel's other outputs are, bit for bit, those of a kernel without them."""
    outs = [(f"k->ubar[{r}]", _expr(e).xreplace(subst)) for r, e in enumerate(rounding.robot_side_magnitudes(ph))]
    outs += [(f"const {ctype} rd_{i}", e) for i, e in enumerate(rounding.reach_scales(reach))]
    lines = Block(printer, outs, ctype, "ub").lines
    return lines + [rounding.rho_line(reach, n_arith, lit, f"k->ubar[{2 * m}]")]


def _reach_block(printer, reach, n_arith, lit, ctype):
    """The reach kernel: reach_i, the closed forms' arguments at s; with rho (not NULL), the bound on
    the relative error of the path's derivatives from their margins (codegen/scene/rounding.py: what
    NAME_path and NAME_controls compare with CC_CONE_TOL_PATH); OK, or DOMAIN out of reach."""
    outs = [(f"const {ctype} reach_{i}", e) for i, (e, _, _) in enumerate(reach)]
    outs += [(f"const {ctype} rd_{i}", e) for i, e in enumerate(rounding.reach_scales(reach))]
    b = Block(printer, outs, ctype, "rc", guard=len(reach))  # rd_i (and what only they need) under rho
    if not reach:
        return b
    rho = b.guarded + [rounding.rho_line(reach, n_arith, lit, "*rho")]
    b.lines += [x for x in [_voids(b.lines + rho, ["p", "s"])] if x]
    b.lines += ["if (rho) {"] + ["    " + ln for ln in rho] + ["}"]
    b.lines += [
        "return " + " || ".join(_reach_conds([k for _, k, _ in reach], lit)) + " ? CC_SCENE_DOMAIN : CC_CONE_OK;"
    ]
    return b


def _printer(sc, ph, bake):
    """The printer of the scene's C: parameters as p->NAME (their literals when baked), the
    configuration as q[i], dq[i], ddq[i]."""
    names = {S: "s"}
    printer = CPrinter(names, neutral=True)
    for p in sc.params:
        names[sc.symbols[p.name]] = printer._lit(p.default) if bake else f"p->{p.name}"
    for i, v in enumerate(ph.q):
        names[v] = f"q[{i}]"
        names[ph.dq[i]] = f"dq[{i}]"
        names[ph.ddq[i]] = f"ddq[{i}]"
    return printer


def _path_blocks(d, printer, ctype, m, taus):
    """The range, path, tau, phase and reach blocks (in the order of the text)."""
    sc, ph = d.scene, d.phase
    lit = printer._lit
    blocks = {}
    blocks["range"] = Block(printer, [("range[0]", sc.s_range[0]), ("range[1]", sc.s_range[1])], ctype, "rg")
    reach = d.path.reach
    blocks["reach"] = None  # after the phase block (its rho counts the path's and the phase's operations)
    outs = [(f"q[{i}]", e) for i, e in enumerate(d.path.q)]
    outs += [(f"dq[{i}]", e) for i, e in enumerate(d.dq)]
    outs += [(f"ddq[{i}]", e) for i, e in enumerate(d.ddq)]
    outs = [(lv, e) for lv, e in outs if not numik.is_ik(e)] if d.path.ik else outs  # numeric joints: ik_path
    blocks["path"] = Block(printer, outs, ctype, "pa")
    blocks["tau"] = Block(printer, [(f"tau[{j}]", e) for j, (_, e) in enumerate(taus)], ctype, "ta")
    # robot-side u1, u2, u3 of Eqn 15 in the configuration (after the path block)
    outs = [(f"u{i + 1}[{r}]", u[r]) for i, u in enumerate((ph.u1, ph.u2, ph.u3)) for r in range(m)]
    blocks["phase"] = Block(printer, outs, ctype, "ph")
    blocks["reach"] = _reach_block(printer, reach, blocks["path"].ops + blocks["phase"].ops, lit, ctype)
    return blocks


def _kin_outputs(d, ctype, m, taus):
    """What the bounds need at s, with the path substituted before CSE (so sin(asin(x)) and
    repeated trigonometry fold away): G_c^T, the object-side terms v of Eqn 15 (u_i = G_c^T v_i:
    v1 = q_o', v2 = q_o'', v3 = -M^-1 n_o; accurate where the robot-side form cancels, near a
    reach limit), the cone generators M^-1 w_k, the slip, and where the contacts are on their
    edges. Returns (outputs, the substitution, how many outputs the library reads)."""
    kin, ph, cone = d.kin, d.phase, d.cone
    subst = {}
    for i, v in enumerate(ph.q):
        subst[v] = d.path.q[i]
        subst[ph.dq[i]] = d.dq[i]
        subst[ph.ddq[i]] = d.ddq[i]
    v3 = -cone.Minv_no
    outs = [(f"k->GcT[{r}][{c}]", kin.GcT[r, c]) for r in range(m) for c in range(3)]
    outs += [(f"k->v[0][{c}]", d.dq[c]) for c in range(3)]
    outs += [(f"k->v[1][{c}]", d.ddq[c]) for c in range(3)]
    outs += [(f"k->v[2][{c}]", v3[c]) for c in range(3)]
    outs += [(f"k->b[{j}][{c}]", b[c]) for j, b in enumerate(cone.b) for c in range(3)]
    outs += [(f"k->slip[{j}]", e) for j, (_, e) in enumerate(ph.slip)]
    nk = len(outs)  # the outputs the library reads; tau and the reach are tested here
    outs += [(f"const {ctype} tau_{j}", e) for j, (_, e) in enumerate(taus)]
    outs += [(f"const {ctype} reach_{i}", e) for i, (e, _, _) in enumerate(d.path.reach)]
    return outs, subst, nk


def _kin_block(d, printer, blocks, ctype, m, taus, prefix):
    """The kinematics kernel (blocks["kin"]) and its tail of tests; returns (kin_tail, the
    numeric IK's template fields)."""
    sc, kin, ph, reach, lit = d.scene, d.kin, d.phase, d.path.reach, printer._lit
    check_path = any(v in ("given", "waypoints") for v in d.path.solved.values())
    outs, subst, nk = _kin_outputs(d, ctype, m, taus)
    ik = _ik_fields(d, printer, prefix or sc.name, ctype, len(taus), subst, ph)  # numeric joints: C arrays
    nres = len(outs)  # and with waypoints, the contacts' position residuals (tested in kin_tail: waypoints.py)
    outs += waypoints.residual_outputs(kin, subst, ctype) if sc.waypoints else []
    if any(getattr(x, "npose", 0) for x in d.path.ik):  # a numeric pose (numpose.py): tau after its solve
        ik["ik_path"], blocks["tau"].lines = ik["ik_path"] + blocks["tau"].lines, []
    fused = [(lv, _expr(e).xreplace(subst)) for lv, e in outs]
    params = [sc.symbols[p.name] for p in sc.params]
    blocks["kin"] = Block(printer, fused, ctype, "k", invariant=params)
    blocks["kin"].lines[:0] = ik.pop("kin_head", [])
    blocks["kin"].lines += _gram_lines(printer, [e for _, e in fused[: 3 * m]], m, ctype)
    kin_tail = _kin_tests(fused[:nk], len(taus), [k for _, k, _ in reach], set(params), lit, ctype)
    if check_path:  # the Theorem 2 check's rounding scales (codegen/scene/rounding.py), before the return
        kin_tail[-1:-1] = _check_scales(
            printer, ph, subst, reach, m, blocks["path"].ops + blocks["phase"].ops, lit, ctype
        )
    if sc.waypoints:  # the contacts' position residuals along the runtime spline (waypoints.py)
        kin_tail[-1:-1] = waypoints.residual_tests(printer, (len(outs) - nres) // 2)
    v = _voids(blocks["kin"].lines + kin_tail, ["p", "s", "c"])  # the hoisted lines are the prep kernel's
    kin_tail[-1:-1] = [v] if v else []
    return kin_tail, ik


def _check_blocks(sc, kin, printer, blocks, ctype):
    """The contacts, theta and parameter-check blocks; returns (the checks, how many are positive)."""
    outs = [(f"pos[{i}][{j}]", ck.p[j]) for i, ck in enumerate(kin.contacts) for j in range(2)]
    outs += [(f"normal[{i}][{j}]", ck.n[j]) for i, ck in enumerate(kin.contacts) for j in range(2)]
    blocks["contacts"] = Block(printer, outs, ctype, "ct")
    checks = [("mass", sc.mass), ("inertia", sc.inertia), ("bound", sc.sdd_bound)]
    # parameters declared positive (the derivation assumed it: |l| became l) are checked like the mass
    checks += [
        (f"positive parameter {p.name}", sc.symbols[p.name]) for p in sc.params if sc.symbols[p.name].is_positive
    ]
    checks += sc.waypoints.checks(sc.symbols) if sc.waypoints else []  # count and knots (waypoints.py)
    npos = len(checks)
    checks += [(f"friction of contact {c.name}", c.friction) for c in sc.contacts]
    blocks["theta"] = Block(printer, [(f"const {ctype} theta", sc.sdd_bound)], ctype, "th")
    blocks["pchk"] = Block(printer, [(f"v[{i}]", e) for i, (_, e) in enumerate(checks)], ctype, "pc")
    return checks, npos


def _case_views(sc, printer, ctype):
    cases = []
    for c in sc.cases:
        over = [(f"p->{k}", v) for k, v in c.parameters.items()]
        # case values may use other parameters: evaluate them from the defaults first
        cb = Block(
            printer,
            [(lv, e) for lv, e in over]
            + [("start[0]", c.start[0]), ("start[1]", c.start[1]), ("goal[0]", c.goal[0]), ("goal[1]", c.goal[1])],
            ctype,
            "cs",
        )
        cases.append(CaseView(c.name, c.doc, _rows(cb.lines, width=100, sep="")))
    return cases


def _contact_views(sc, kin, slide):
    contacts = []
    for i, (c, ck) in enumerate(zip(sc.contacts, kin.contacts)):
        contacts.append(
            ContactView(
                c.name,
                c.mode,
                list(ck.rows),
                slide.index(i) if i in slide else -1,
                f"{c.point_body}.{c.point} on {c.edge_body}.{c.edge}",
            )
        )
    return contacts


def _field_views(sc, blocks, checks, lit, pfx, real):
    """NAME_params: its fields, defaults and names, the checks kernel's lines and each check's field.
    Margins (docs/c-interface.md, "Margins"): a friction margin for every contact and one per
    contact, a minimum normal force at every contact (at a sliding one along its friction edge:
    cc_cone_slide_fmin)."""
    slide = [i for i, c in enumerate(sc.contacts) if c.mode == "sliding"]
    margins = [MarginView(f"margin_fmin_{c.name}", i, c.name, i in slide) for i, c in enumerate(sc.contacts)]
    by_contact = {g.contact: g.field for g in margins}
    fmin_init = [f"p->{by_contact[i]}" if i in by_contact else lit(0) for i in range(len(sc.contacts))]
    # margin_delta, then one friction margin per contact right after it (the runtime reads
    # margin_delta_<contact c> at all[idelta + 1 + c]: cc_scene.c, prep_set), then the f_min fields
    delta_fields = [f"margin_delta_{c.name}" for c in sc.contacts]
    all_fields = [p.name for p in sc.params] + ["margin_delta"] + delta_fields + [g.field for g in margins]
    check_lines = [f"all[{i}] = p->{f};" for i, f in enumerate(all_fields)] + blocks["pchk"].lines
    check_lines += [f"fmin[{i}] = {v};" for i, v in enumerate(fmin_init)]
    # margin_fmax (the force cap, cc_lp.h) last and outside `all`: +inf is allowed (no cap)
    defaults = [lit(p.default) for p in sc.params] + [lit(0)] * (2 + len(delta_fields) + len(margins))
    field_rows = _rows(all_fields + ["margin_fmax"])
    param_fields = [f"{real} {field_rows[0]}"] + [f"    {r}" for r in field_rows[1:]]
    param_fields[-1] += ";"
    # the same fields as a macro of the type, where a float twin shares them; its parameter is
    # PFX_REAL, which no field can be (codegen/scene/names.py: the scene's prefix), not a bare R
    real_arg = f"{pfx.upper()}_REAL"
    param_macro = [f"    {r} \\" for r in [f"{real_arg} " + field_rows[0]] + [f"    {r}" for r in field_rows[1:]]]
    param_macro[-1] = param_macro[-1][:-2] + ";"
    # the field of each check (cc_scene_check_params_field): the parameter itself, or the first in the
    # struct's order of an expression's parameters (an inertia m (l^2 + w^2) / 3: w, first of the three), or -1
    params = [sc.symbols[p.name] for p in sc.params]
    check_field = [min((params.index(x) for x in _expr(e).free_symbols if x in params), default=-1) for _, e in checks]
    names_rows = _rows([f'"{f}"' for f in all_fields + ["margin_fmax"]])
    param_names = [f"    {r} \\" for r in names_rows[:-1]] + [f"    {names_rows[-1]} }}"]
    fields_ = dict(param_fields=param_fields, param_macro=param_macro, param_names=param_names)
    fields_.update(nfields=len(all_fields) + 1, check_field=check_field, margins=margins)
    fields_.update(default_rows=_rows(defaults), check_rows=_rows(check_lines, sep=""))
    return fields_, len(delta_fields) + len(margins)


def _sizes(d, m, K, ntaus, npos, nchecks, nmargin):
    """cc_scene_desc's sizes, in its order, and CC_SCENE_NW's arguments."""
    sc = d.scene
    nq, nslide, ncont = len(d.phase.q), sum(c.mode == "sliding" for c in sc.contacts), len(sc.contacts)
    check_path = int(any(v in ("given", "waypoints") for v in d.path.solved.values()))
    nparams, nall = len(sc.params), len(sc.params) + 1 + nmargin
    ntau = ntaus + (1 if d.path.ik else 0)  # numeric IK: its status's slot
    desc = [nq, m, ncont, nslide, K, ntau, len(d.path.reach), nall, nparams, npos, nchecks, check_path]
    return desc, [nq, m, K, nslide, ntau, nall, nchecks, ncont, check_path]


def _voids_of(blocks, cases):
    """Per kernel, the (void) of the arguments its lines do not use; the cases kernel's template
    tests i and every case sets start and goal."""
    return {
        "cases": _voids([ln for c in cases for ln in c.block], ["p"])
        if cases
        else "(void)i; (void)p; (void)start; (void)goal;",
        "prep": _voids(blocks["kin"].hoisted + blocks["theta"].lines, ["p"]),
        "path": _voids(blocks["path"].lines + blocks["tau"].lines, ["p", "s", "tau"]),
        "phase": _voids(blocks["phase"].lines, ["p", "q", "dq", "ddq"]),
        "contacts": _voids(blocks["contacts"].lines, ["p", "q"]),
    }


def model(d, bake=False, source="scene.toml", prefix=None, twin=None):
    """The derivation as the templates' TemplateModel. The header's type is the precision's; the .c
    is one text for both (cc_real, CC_R(x), CC_SIN: runtime/cc_real.h), so a float build is this
    double text compiled in float (render_scene)."""
    sc, kin, ph, cone = d.scene, d.kin, d.phase, d.cone
    real, ctype = "double", "cc_real"
    printer = _printer(sc, ph, bake)
    nq, nr, m, K = len(ph.q), len(kin.q_r), kin.GcT.shape[0], len(cone.b)
    slide = [i for i, c in enumerate(sc.contacts) if c.mode == "sliding"]
    check_path = any(v in ("given", "waypoints") for v in d.path.solved.values())
    lit, pfx = printer._lit, prefix or sc.name
    taus = [(i, ck.tau) for i, ck in enumerate(kin.contacts) if ck.tau is not None]
    blocks = _path_blocks(d, printer, ctype, m, taus)
    kin_tail, ik = _kin_block(d, printer, blocks, ctype, m, taus, prefix)
    checks, npos = _check_blocks(sc, kin, printer, blocks, ctype)
    cases, contacts = _case_views(sc, printer, ctype), _contact_views(sc, kin, slide)
    fields_, nmargin = _field_views(sc, blocks, checks, lit, pfx, real)
    desc_sizes, nw_args = _sizes(d, m, K, len(taus), npos, len(checks), nmargin)
    counts = dict(nq=nq, nr=nr, nc=m, ncontact=len(sc.contacts), nslide=len(slide), ngen=K)
    counts.update(fa_rows=K * (K - 1) // 2 + K + 6 + 2 * max(0, m - 3), ntau=len(taus), ncases=len(cases))
    spline = waypoints.view(sc, printer, len(blocks["kin"].hoisted), pfx) if sc.waypoints else None
    return TemplateModel(
        version=__version__,
        source=source,
        title=sc.title,
        pfx=pfx,
        PFX=pfx.upper(),
        real=real,
        twin=twin or "",
        bake=bake,
        lit=lit,
        params=[ParamView(p.name, lit(p.default), p.doc) for p in sc.params],
        coords=list(d.path.names),
        **fields_,
        **counts,
        desc_sizes=desc_sizes,
        nw_args=nw_args,
        contacts=contacts,
        reach=[ReachView(f"{REACH_WHY[k]} in {n}") for _, k, n in d.path.reach],
        cases=cases,
        checks=[name for name, _ in checks],
        nhoist=len(blocks["kin"].hoisted),
        hoisted=blocks["kin"].hoisted,
        kin_tail=kin_tail,
        blocks={k: b.lines for k, b in blocks.items()},
        voids=_voids_of(blocks, cases),
        ops={k: b.ops for k, b in blocks.items()},
        check_path=check_path,
        internal_moving=bool(d.internal["moving"]),
        internal_rest=bool(d.internal["rest"]),
        **_with_spline(ik, spline),
        spline=spline,
        limits=limits_emit.view(d, printer, ctype),
    )


def _with_spline(ik, spline):
    """The ik fields with the runtime spline's evaluation in the kernels that read it (numik_c.SPLINE_MARK)."""
    return {**ik, "ik_funcs": numik_c.with_spline(ik["ik_funcs"], spline)} if ik and spline else ik


def _ik_fields(d, printer, pfx, ctype, ntau, subst, ph):
    """Numeric inverse kinematics (codegen/emit/numik_c.py): the template's fields, and the kinematics
    kernel's first lines (kin_head): the path solved into ik_q, ik_dq, ik_ddq (its status: the bounds
    are DOMAIN or SINGULAR where the arm is), which subst's numeric joints become."""
    if not d.path.ik:
        return {}
    index = {n: i for i, n in enumerate(d.path.names)}
    funcs, lines = numik_c.c_model(d, printer, pfx, ctype, index)
    nq = len(d.path.names)
    for i, e in enumerate(d.path.q):
        if numik.is_ik(e):
            for arr, v in (("ik_q", ph.q[i]), ("ik_dq", ph.dq[i]), ("ik_ddq", ph.ddq[i])):
                subst[v] = sp.Symbol(f"_{arr}_{i}")
                printer.names[subst[v]] = f"{arr}[{i}]"
            for arr, v in (("ik_q", e), ("ik_dq", d.dq[i]), ("ik_ddq", d.ddq[i])):  # v = q_o', q_o'' (a numeric pose)
                subst.setdefault(v, sp.Symbol(f"_{arr}_{i}"))
    head = [
        f"{ctype} ik_q[{nq}], ik_dq[{nq}], ik_ddq[{nq}], ik_tau[{ntau + 1}];",
        f"const int ik_st = {pfx}_path_ik(vpp, s, 0, ik_q, ik_dq, ik_ddq, ik_tau);",
        "if (ik_st != CC_CONE_OK) {",
        "    return ik_st;",
        "}",
    ]
    return {"ik_funcs": funcs, "ik_path": lines, "ntau_ik": ntau, "kin_head": head}


def render(d, outdir, bake=False, source="scene.toml", prefix=None, twin=None):
    """The scene's C text, {outdir}/{prefix}.h and .c (double; `twin`: the prefix of the float
    build that compiles it, for the text's few lines for it). Returns ({path: text}, model)."""
    env = environment()
    mdl = model(d, bake=bake, source=source, prefix=prefix, twin=twin)
    files = {
        Path(outdir) / f"{mdl.pfx}{ext}": env.get_template(tpl).render(template=tpl, **mdl.context())
        for tpl, ext in (("scene.h.j2", ".h"), ("scene.c.j2", ".c"))
    }
    return files, mdl


def render_scene(d, out_root, name, single=False, bake=False, source="scene.toml"):
    """A scene's files: out_root/NAME[_baked]/ holds its C text (double) and, with
    `single`, out_root/NAME_f32[_baked]/ the float build of that same text: a header of
    aliases over the double one (its #define'd names) and a .c that includes the double .c.
    One model (one CSE of the derivation) serves both. Returns ({path: text}, the model)."""
    suffix = "_baked" if bake else ""
    dname, fname = name + suffix, name + "_f32" + suffix
    files, mdl = render(
        d, Path(out_root) / dname, bake=bake, source=source, prefix=dname, twin=fname if single else None
    )
    if single:
        dh = files[Path(out_root) / dname / f"{dname}.h"]
        ctx = dict(
            mdl.context(),
            pfx=fname,
            PFX=fname.upper(),
            dpfx=dname,
            DPFX=dname.upper(),
            constants=re.findall(rf"^#define {dname.upper()}_(\w+) ", dh, re.M),
        )
        env = environment()
        for tpl, ext in (("twin.h.j2", ".h"), ("twin.c.j2", ".c")):
            files[Path(out_root) / fname / f"{fname}{ext}"] = env.get_template(tpl).render(template=tpl, **ctx)
    return files, mdl
