"""The generated bounds against those of an older commit's generated C (issue 12 item 5).

    .venv/bin/python bench/compare_old.py [--rev 8502d36] [--points 4000] [--tol 1e-12] [--worst N]
                                          [--param margin_delta=0.05 ...]

A --rev after the cone library (issue 12) is compiled with that commit's
runtime/cc_cone* (e.g. --rev 16b540e --tol 0 --tol-f32 0: the bounds with zero
margins, issue 13, are bitwise those of the code before the margins).

For every shipped scene (and paper_pr's float build) the old generated/NAME/NAME.c
is read from git, compiled into a library of its own and called at the same phase
points as today's code (every parameter set of the scene: the defaults and each
case; both modes; s over the range and a little beyond, s_dot in [-3, 3] with a
fifth at rest). Prints, per scene, the statuses that differ, the largest relative
difference of the bounds |new - old| / max(1, |old|) and of F_A (cone, all three
directions). Exit status 1 when a status differs or a difference exceeds --tol.
tests/test_cc_cone.py runs it on fewer points; it skips when git or the commit is
missing.
"""

import argparse
import hashlib
import re
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))

import cload  # noqa: E402
from contactgen.api import api  # noqa: E402

REV = "8502d36"
SCENES = ["paper_pr", "paper_pr_f32", "paper_rr", "squeeze"]


def git_file(rev, path):
    r = subprocess.run(["git", "show", f"{rev}:{path}"], cwd=ROOT, capture_output=True)
    if r.returncode != 0:
        return None
    return r.stdout


def runtime_files(rev):
    """The runtime files a generated scene of rev compiles with: cc_cone*, cc_scene*, cc_lp* (the force
    cap's LP, where rev has it) and every runtime header (cc_real.h, cc_bounds_cache.h, ...)."""
    r = subprocess.run(["git", "ls-tree", "--name-only", rev, "runtime/"], cwd=ROOT, capture_output=True, text=True)
    names = [Path(f).name for f in r.stdout.split()] if r.returncode == 0 else []
    return sorted(
        f for f in names if f.startswith(("cc_cone", "cc_scene", "cc_lp")) or (f.startswith("cc_") and f.endswith(".h"))
    )


def old_scene(rev, name, tmp):
    """A cload.CScene-like object for the old generated C of one scene (None if git lacks it)."""
    c = git_file(rev, f"generated/{name}/{name}.c")
    h = git_file(rev, f"generated/{name}/{name}.h")
    if c is None or h is None:
        return None
    d = Path(tmp) / f"old_{name}" / name
    d.mkdir(parents=True, exist_ok=True)
    (d / f"{name}.c").write_bytes(c)
    (d / f"{name}.h").write_bytes(h)
    text = c
    for inc in re.findall(rb'#include "\.\./(\w+/\w+\.[ch])"', c + h):
        # a float build that renders from its double's files (#include "../paper_pr/paper_pr.c")
        other = git_file(rev, f"generated/{inc.decode()}")
        if other is not None:
            (d.parent / inc.decode()).parent.mkdir(parents=True, exist_ok=True)
            (d.parent / inc.decode()).write_bytes(other)
            text += other
    sources = [d / f"{name}.c"]
    if b'#include "cc_cone.h"' in text or b'#include "cc_scene.h"' in text:
        # C after the cone library (issue 12): that commit's scene and cone libraries (and the
        # cc_real.h they include, where it has one), compiled in
        for f in runtime_files(rev):
            (d / f).write_bytes(git_file(rev, f"runtime/{f}"))
            if f.endswith(".c"):
                sources.append(d / f)
    so = api.compile_shared(sources, [d], out_dir=d, stem=f"lib{name}_old")
    obj = cload.CScene.__new__(cload.CScene)
    L = api.Library(so, api.header_cdef([d / f"{name}.h"]))
    obj.name = name
    obj.so = so
    obj.macros = api.header_macros(d / f"{name}.h")
    obj.ffi, obj.lib = L.ffi, L.lib
    obj.prefix = name + "_"
    P = name.upper() + "_"
    for k, v in obj.macros.items():
        if k.startswith(P):
            setattr(obj, k[len(P) :], v)
    obj.modes = {"paper": obj.MODE_PAPER, "consistent": obj.MODE_CONSISTENT}
    obj.param_names = [n for n, _ in obj.ffi.typeof(f"{name}_params").fields]
    obj.real = obj.ffi.typeof(f"{name}_params").fields[0][1].type.cname
    return obj


def param_sets(lib):
    sets = [("defaults", lib.param_dict(lib.default_params()))]
    for i in range(lib.NCASES):
        st, p, _, _ = lib.case(i)
        if st == lib.OK:
            sets.append((f"case {i}", lib.param_dict(p)))
    return sets


def points(lib, p, n, seed):
    st, s0, s1 = lib.range(p)
    if st != lib.OK:
        return []
    rng = np.random.default_rng(seed)
    w = s1 - s0
    s = np.concatenate([np.linspace(s0, s1, n // 2), rng.uniform(s0 - 0.02 * w, s1 + 0.02 * w, n - n // 2)])
    sd = rng.uniform(-3.0, 3.0, n)
    sd[::5] = 0.0
    return list(zip(s, sd))


def rel(a, b):
    return abs(a - b) / max(1.0, abs(b))


def compare(name, rev=REV, npts=4000, tmp=None, nworst=0, over=None):
    """Over every parameter set with the fields of `over` set (where the scene has them; the
    old C ignores fields it does not have): {'status': [mismatches], 'bounds': max rel diff, 'cone': max abs diff, 'n': calls, 'worst': the nworst
    largest differences as (rel, parameter set, mode, s, s_dot, new (lo, hi), old (lo, hi))} or None (no old C)."""
    own = tempfile.TemporaryDirectory() if tmp is None else None
    tmp = tmp or own.name
    old = old_scene(rev, name, tmp)
    if old is None:
        return None
    new = cload.load(name)
    out = {"status": [], "bounds": 0.0, "cone": 0.0, "n": 0, "worst": []}
    for label, values in param_sets(new):
        values = {**values, **{k: v for k, v in (over or {}).items() if k in values}}
        pn, po = new.params_from(values), old.params_from(values)
        for i, (s, sd) in enumerate(points(new, pn, npts, seed=int(hashlib.sha1(label.encode()).hexdigest()[:6], 16))):
            for mode in ("paper", "consistent"):
                a, b = new.bounds(pn, mode, s, sd), old.bounds(po, mode, s, sd)
                out["n"] += 1
                if a[0] != b[0] or len(a[1]) != len(b[1]):
                    out["status"].append(f"{name} {label} {mode} s={s!r} sd={sd!r}: new {a}, old {b}")
                    continue
                for (lo, hi), (lo0, hi0) in zip(a[1], b[1]):
                    out["bounds"] = max(out["bounds"], rel(lo, lo0), rel(hi, hi0))
                    out["worst"].append(
                        (max(rel(lo, lo0), rel(hi, hi0)), label, mode, float(s), float(sd), (lo, hi), (lo0, hi0))
                    )
                out["worst"] = sorted(out["worst"], reverse=True)[:nworst]
            if i % 20 == 0:
                for direction in (-1, 0, 1):
                    a, b = new.cone(pn, s, direction), old.cone(po, s, direction)
                    if a[0] != b[0] or a[1].shape != b[1].shape or a[2] != b[2]:
                        out["status"].append(
                            f"{name} {label} cone({direction}) s={s!r}: new status {a[0]} "
                            f"rows {a[1].shape} eq {a[2]}, old {b[0]} {b[1].shape} {b[2]}"
                        )
                    elif a[1].size:
                        out["cone"] = max(out["cone"], float(np.max(np.abs(a[1] - b[1]))))
    if own:
        own.cleanup()
    return out


def exact_candidates(name, values, s, sd, digits=40):
    """The s'' bound of every pair facet of the scene's cone at (s, sd), with digits of precision
    (SymPy evalf of the derivation, independent of either C): -(n . (v2 sd^2 + v3)) / (n . v1) for
    n = b_i x b_j over every pair of generators (any facet an interval ends at in these scenes)."""
    import mpmath
    import sympy as sp

    from contactgen.derive import pipeline as generate
    from contactgen.scene import scene as scene_mod
    from contactgen.scene.scene import S

    key = name
    if key not in _DERIVED:
        sc = scene_mod.load(ROOT / "scenes" / f"{name}.toml")
        _DERIVED[key] = (sc, generate.derive(sc))
    sc, d = _DERIVED[key]
    mpmath.mp.dps = digits
    subs = {S: sp.Float(mpmath.mpf(s), digits)}
    for p in sc.params:
        subs[sc.symbols[p.name]] = sp.Float(mpmath.mpf(values[p.name]), digits)
    ph = d.phase
    path_subs = {}
    for i, q in enumerate(ph.q):
        path_subs[q] = d.path.q[i]
        path_subs[ph.dq[i]] = d.dq[i]
        path_subs[ph.ddq[i]] = d.ddq[i]

    def ev(e):
        return sp.Float(sp.sympify(e).xreplace(path_subs).xreplace(subs).evalf(digits), digits)

    v1 = [ev(d.dq[c]) for c in range(3)]
    v2 = [ev(d.ddq[c]) for c in range(3)]
    v3 = [ev(-d.cone.Minv_no[c]) for c in range(3)]
    b = [[ev(g[c]) for c in range(3)] for g in d.cone.b]
    sd2 = sp.Float(mpmath.mpf(sd), digits) ** 2
    w = [v2[c] * sd2 + v3[c] for c in range(3)]
    out = []
    for i in range(len(b)):
        for j in range(i + 1, len(b)):
            n = sp.Matrix(b[i]).cross(sp.Matrix(b[j]))
            a = sum(n[c] * v1[c] for c in range(3))
            if a != 0:
                out.append(float(-sum(n[c] * w[c] for c in range(3)) / a))
    return out


_DERIVED = {}


def exact_check(name, worst):
    """For each of the worst points: the exact value of each finite bound (the pair facet closest to
    both C results, evaluated to 40 digits) and the relative error of the new and the old C."""
    rows = []
    lib = cload.load(name)
    sets = dict(param_sets(lib))
    for _, label, mode, s, sd, ab, ab0 in worst:
        cands = exact_candidates(name, sets[label], s, sd)
        for x, x0 in zip(ab, ab0):
            if x == x0:
                continue
            exact = min(cands, key=lambda c: abs(c - x))
            rows.append((label, mode, s, sd, exact, rel(x, exact), rel(x0, exact), abs(x - x0) / max(1.0, abs(x0))))
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--rev", default=REV)
    ap.add_argument("--points", type=int, default=4000, help="phase points per parameter set")
    ap.add_argument("--tol", type=float, default=1e-12, help="largest relative difference allowed (double)")
    ap.add_argument("--tol-f32", type=float, default=1e-4, help="the same for the float build")
    ap.add_argument(
        "--param",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="set this field in every parameter set of both C (where the scene has it), e.g. "
        "margin_delta=0.05 margin_fmax=100; repeatable",
    )
    ap.add_argument("--worst", type=int, default=0, help="print the points of the N largest differences")
    ap.add_argument(
        "--exact",
        action="store_true",
        help="with --worst: each of those bounds against a 40-digit evaluation of the derivation",
    )
    a = ap.parse_args()
    over = {}
    for kv in a.param:
        k, eq, v = kv.partition("=")
        if not eq:
            ap.error(f"--param {kv!r}: NAME=VALUE expected")
        over[k] = float(v)
    bad = False
    print(
        f"bounds against the generated C of {a.rev} ({a.points} points per parameter set, both modes"
        + (", " + ", ".join(f"{k} = {v:g}" for k, v in over.items()) if over else "")
        + ")"
    )
    for name in SCENES:
        if not cload.available(name):
            continue
        r = compare(name, a.rev, a.points, nworst=a.worst, over=over)
        if r is None:
            print(f"  {name:<13} no generated C at {a.rev}")
            continue
        tol = a.tol_f32 if name.endswith("_f32") else a.tol
        ok = not r["status"] and r["bounds"] <= tol and r["cone"] <= (1e-5 if name.endswith("_f32") else tol)
        bad |= not ok
        print(
            f"  {name:<13} {r['n']:6d} calls: {len(r['status'])} statuses differ; bounds max rel diff "
            f"{r['bounds']:.2e}; F_A max diff {r['cone']:.2e}  {'ok' if ok else 'FAIL'}"
        )
        for m in r["status"][:5]:
            print("     ", m)
        for d, label, mode, s, sd, ab, ab0 in r["worst"]:
            print(f"      {d:.2e} {label} {mode} s={s!r} sd={sd!r}: new {ab!r} old {ab0!r}")
        if a.exact and r["worst"] and not name.endswith("_f32") and r["bounds"] > 0:
            for label, mode, s, sd, exact, e_new, e_old, _ in exact_check(name, r["worst"]):
                print(
                    f"      exact {label} {mode} s={s!r} sd={sd!r}: {exact!r}; rel error new {e_new:.1e}, "
                    f"old {e_old:.1e}"
                )
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
