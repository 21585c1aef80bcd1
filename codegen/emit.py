"""Derivation -> plain data for the templates -> C files (byte-identical for the same input)."""

import math
from pathlib import Path

import jinja2
import sympy as sp

from . import __version__, resources
from .printer import CPrinter
from .scene import S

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


class Block:
    """One CSE'd block of straight-line C: temporaries, then output assignments."""

    def __init__(self, printer, outputs, ctype, prefix="t"):
        # outputs: list of (C lvalue, sympy expr)
        exprs = [sp.sympify(e) for _, e in outputs]
        repl, reduced = sp.cse(exprs, symbols=sp.numbered_symbols(prefix), order="canonical")
        self.lines = []
        for t, e in repl:
            printer.names[t] = str(t)
            self.lines.append(f"const {ctype} {t} = {printer.doprint(e)};")
        for (lv, _), e in zip(outputs, reduced):
            self.lines.append(f"{lv} = {printer.doprint(e)};")
        for t, _ in repl:
            del printer.names[t]
        self.ops = sum(sp.count_ops(e) for _, e in repl) + sum(sp.count_ops(e) for e in reduced)


def model(d, single=False, bake=False, source="scene.toml", prefix=None):
    sc, kin, ph, cone = d.scene, d.kin, d.phase, d.cone
    ctype = "float" if single else "double"
    names = {S: "s"}
    printer = CPrinter(names, single=single)
    for p in sc.params:
        names[sc.symbols[p.name]] = printer._lit(p.default) if bake else f"p->{p.name}"
    for i, v in enumerate(ph.q):
        names[v] = f"q[{i}]"
        names[ph.dq[i]] = f"dq[{i}]"
        names[ph.ddq[i]] = f"ddq[{i}]"
    nq, nr, m, K = len(ph.q), len(kin.q_r), kin.GcT.shape[0], len(cone.b)
    slide = [i for i, c in enumerate(sc.contacts) if c.mode == "sliding"]

    blocks = {}
    blocks["range"] = Block(printer, [("*s_min", sc.s_range[0]), ("*s_max", sc.s_range[1])], ctype, "rg")
    reach = d.path.reach
    blocks["reach"] = Block(printer, [(f"r[{i}]", e) for i, (e, _, _) in enumerate(reach)], ctype, "rc")
    outs = [(f"q[{i}]", e) for i, e in enumerate(d.path.q)]
    outs += [(f"dq[{i}]", e) for i, e in enumerate(d.dq)]
    outs += [(f"ddq[{i}]", e) for i, e in enumerate(d.ddq)]
    blocks["path"] = Block(printer, outs, ctype, "pa")
    taus = [(i, ck.tau) for i, ck in enumerate(kin.contacts) if ck.tau is not None]
    blocks["tau"] = Block(printer, [(f"tau[{j}]", e) for j, (_, e) in enumerate(taus)], ctype, "ta")
    outs = [(f"k->GcT[{r}][{c}]", kin.GcT[r, c]) for r in range(m) for c in range(3)]
    outs += [(f"k->u1[{r}]", ph.u1[r]) for r in range(m)]
    outs += [(f"k->u2[{r}]", ph.u2[r]) for r in range(m)]
    outs += [(f"k->u3[{r}]", ph.u3[r]) for r in range(m)]
    outs += [(f"k->b[{j}][{c}]", b[c]) for j, b in enumerate(cone.b) for c in range(3)]
    outs += [(f"k->slip[{j}]", e) for j, (_, e) in enumerate(ph.slip)]
    # the kinematics with the path substituted, for prepare()
    subst = {}
    for i, v in enumerate(ph.q):
        subst[v] = d.path.q[i]
        subst[ph.dq[i]] = d.dq[i]
        subst[ph.ddq[i]] = d.ddq[i]
    fused = [(lv, sp.sympify(e).xreplace(subst)) for lv, e in outs]
    fused += [(f"tau[{j}]", sp.sympify(e).xreplace(subst)) for j, (_, e) in enumerate(taus)]
    blocks["fused"] = Block(printer, fused, ctype, "k")
    outs = [(f"pos[{i}][{j}]", ck.p[j]) for i, ck in enumerate(kin.contacts) for j in range(2)]
    outs += [(f"normal[{i}][{j}]", ck.n[j]) for i, ck in enumerate(kin.contacts) for j in range(2)]
    blocks["contacts"] = Block(printer, outs, ctype, "ct")
    checks = [("mass", sc.mass), ("inertia", sc.inertia), ("bound", sc.sdd_bound)]
    checks += [(f"friction of contact {c.name}", c.friction) for c in sc.contacts]
    blocks["theta"] = Block(printer, [("theta", sc.sdd_bound)], ctype, "th")
    blocks["pchk"] = Block(printer, [(f"v[{i}]", e) for i, (_, e) in enumerate(checks)], ctype, "pc")

    cases = []
    for c in sc.cases:
        over = [(f"p->{k}", v) for k, v in c.parameters.items()]
        # case values may use other parameters: evaluate them from the defaults first
        cb = Block(printer, [(lv, e) for lv, e in over] + [("start[0]", c.start[0]), ("start[1]", c.start[1]),
                                                         ("goal[0]", c.goal[0]), ("goal[1]", c.goal[1])], ctype, "cs")
        cases.append({"name": c.name, "doc": c.doc, "block": cb.lines})

    contacts = []
    for i, (c, ck) in enumerate(zip(sc.contacts, kin.contacts)):
        contacts.append({
            "name": c.name, "mode": c.mode, "fixed": c.mode == "fixed", "rows": ck.rows,
            "slide_index": slide.index(i) if i in slide else -1,
            "desc": f"{c.point_body}.{c.point} on {c.edge_body}.{c.edge}",
        })
    pfx = prefix or sc.name
    fa_rows = K * (K - 1) // 2 + K + 6 + 2 * max(0, m - 3)
    return {
        "version": __version__, "source": source, "title": sc.title,
        "pfx": pfx, "PFX": pfx.upper(), "real": ctype, "single": single, "bake": bake,
        "lit": printer._lit, "fn": (lambda n: n + "f") if single else (lambda n: n),
        "params": [{"name": p.name, "default": printer._lit(p.default), "doc": p.doc} for p in sc.params],
        "coords": d.path.names, "nq": nq, "nr": nr, "nc": m, "ncontact": len(sc.contacts),
        "nslide": len(slide), "ngen": K, "fa_rows": fa_rows, "contacts": contacts,
        "reach": [{"kind": k, "coord": n} for _, k, n in reach], "nreach": len(reach),
        "taus": [{"contact": sc.contacts[i].name} for i, _ in taus], "ntau": len(taus),
        "checks": [name for name, _ in checks], "nchecks": len(checks),
        "cases": cases, "ncases": len(cases),
        "blocks": {k: b.lines for k, b in blocks.items()},
        "ops": {k: b.ops for k, b in blocks.items()},
        "check_path": any(v == "given" for v in d.path.solved.values()),
        "internal_moving": bool(d.internal["moving"]), "internal_rest": bool(d.internal["rest"]),
    }


def render(d, outdir, single=False, bake=False, source="scene.toml", prefix=None):
    env = environment()
    mdl = model(d, single=single, bake=bake, source=source, prefix=prefix)
    outdir = Path(outdir)
    files = {}
    for tpl, ext in (("scene.h.j2", ".h"), ("scene.c.j2", ".c")):
        text = env.get_template(tpl).render(template=tpl, **mdl)
        files[outdir / f"{mdl['pfx']}{ext}"] = text
    return files, mdl
