"""Command line: python -m codegen generate SCENE.toml [...]"""

import argparse
import difflib
import sys
import time
from pathlib import Path

from . import __version__
from .errors import SceneError

ROOT = Path(__file__).resolve().parent.parent


def _relative(path):
    p = Path(path).resolve()
    try:
        return p.relative_to(ROOT).as_posix()
    except ValueError:
        return p.name


def generate_scene(scene_file, out_root, single=False, bake=False, precisions=None):
    """Derive one scene once and render it in each precision of `precisions`
    (default: float if `single`, else double); returns {path: text}, the
    derivation and the template model of the last rendering."""
    from . import emit, generate, report, scene
    sc = scene.load(scene_file)
    d = generate.derive(sc)
    files, mdl = {}, None
    for single in (precisions if precisions is not None else [single]):
        suffix = ("_f32" if single else "") + ("_baked" if bake else "")
        outdir = Path(out_root) / (sc.name + suffix)
        f, mdl = emit.render(d, outdir, single=single, bake=bake, source=_relative(scene_file),
                             prefix=sc.name + suffix)
        files.update(f)
        if not single and not bake:
            files[outdir / f"{sc.name}_report.md"] = report.render(d, mdl, _relative(scene_file))
    return files, d, mdl


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m codegen", description=f"contactgen {__version__}")
    sub = ap.add_subparsers(dest="cmd", required=True)
    g = sub.add_parser("generate", help="derive a scene and write its C under generated/")
    g.add_argument("scenes", nargs="+", help="scene files (TOML)")
    g.add_argument("--out", default=str(ROOT / "generated"), help="output root (default: generated/)")
    g.add_argument("--single", action="store_true", help="single-precision (float) C")
    g.add_argument("--both", action="store_true",
                   help="double and single precision from one derivation (NAME/ and NAME_f32/)")
    g.add_argument("--bake", action="store_true", help="bake the default parameters in as constants")
    g.add_argument("--check", action="store_true", help="do not write: fail if the files on disk differ")
    g.add_argument("--quiet", action="store_true")
    args = ap.parse_args(argv)

    stale = []
    for sf in args.scenes:
        t0 = time.perf_counter()
        try:
            files, d, mdl = generate_scene(sf, args.out, single=args.single, bake=args.bake,
                                           precisions=[False, True] if args.both else None)
        except SceneError as e:
            print(f"error: {e}", file=sys.stderr)
            return 2
        for path, text in files.items():
            if args.check:
                old = path.read_text() if path.exists() else ""
                if old != text:
                    stale.append(path)
                    diff = difflib.unified_diff(old.splitlines(True), text.splitlines(True),
                                                str(path), "regenerated", n=1)
                    sys.stderr.writelines(list(diff)[:40])
            else:
                path.parent.mkdir(parents=True, exist_ok=True)
                path.write_text(text)
        if not args.quiet:
            dt = time.perf_counter() - t0
            what = "checked" if args.check else "wrote"
            print(f"{sf}: {what} {', '.join(_relative(p) for p in files)} ({dt:.1f} s)")
    if stale:
        print("error: generated files are stale: " + ", ".join(_relative(p) for p in stale)
              + "\nrun `make generate` to update them", file=sys.stderr)
        return 1
    return 0
