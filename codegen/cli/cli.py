"""Command line: contactgen generate SCENE.toml [...] | runtime -o DIR | plan SCENE | check SCENE | simulate ...

Conventions: output goes under the current directory (./generated/NAME/) or
under -o/--out DIR, and the paths written are printed as given. Every failure is
one line on stderr and exit status 2 (130 on Ctrl-C), never a traceback. A
scene's files are written into a temporary directory beside the target and
swapped into place in one step, so a reader or a kill at any moment finds the
complete old set or the complete new set.

Output never removes what contactgen did not write (codegen/emit/output.py). Each
generated directory holds `.contactgen-manifest` (each file's SHA-256, in
sha256sum's format). `generate` over a directory without one, or holding files
it does not list, or listed files that were edited, is refused with one line
(exit 2, nothing changed): choose another -o, or pass --force, which replaces
the directory and removes what it held. Files that appear between that check
and the swap are not removed: they are kept in NAME.kept/ beside it (reported).
`runtime -o DIR` keeps `.contactgen-runtime-manifest` in DIR and overwrites only
the cc_* files it lists unchanged (--force overrides); other files are untouched.
"""

import _thread
import argparse
import difflib
import os
import re
import signal
import sys
import time
from pathlib import Path

from .. import __version__
from ..emit import output
from ..errors import SceneError, UnprintableError

ROOT = Path(__file__).resolve().parents[2]
EXIT_ERROR, EXIT_INTERRUPTED, EXIT_STALE = 2, 130, 1
_STARTED = None  # as a process (run()): when it started; the first scene's budget counts the start too


def _process_age():
    """Seconds since this process started (Linux /proc; 0 where unknown)."""
    try:
        with open("/proc/self/stat") as fh:
            start = int(fh.read().rsplit(")", 1)[1].split()[19]) / os.sysconf("SC_CLK_TCK")
        with open("/proc/uptime") as fh:
            return max(0.0, float(fh.read().split()[0]) - start)
    except (OSError, ValueError, IndexError):
        return 0.0


_SAFE_PATH = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.+-]*(/[A-Za-z0-9_][A-Za-z0-9_.+-]*)*")


class UsageError(Exception):
    """A mistake on the command line or in the file system around it (one line, exit 2)."""


def source_name(scene_file):
    """How a scene file is named inside the generated files: the relative path as given when it is
    plain, else its base name; never an absolute path (output is the same on every machine) and never
    anything that could end a C comment."""
    text = str(scene_file)
    if Path(text).is_absolute():
        try:
            text = Path(text).relative_to(Path.cwd()).as_posix()
        except ValueError:
            text = Path(text).name
    if _SAFE_PATH.fullmatch(text) and ".." not in text.split("/"):
        return text
    base = Path(text).name
    return base if _SAFE_PATH.fullmatch(base) else "a scene file"


def generate_scene(
    scene_file, out_root, single=False, bake=False, precisions=None, log=None, source=None, loaded=None, budget=None
):
    """Derive one scene once and render it: its C text in out_root/NAME/ (double, with its
    report) and, for float (`single`, or True in `precisions`), out_root/NAME_f32/, which
    compiles that same text in float. Writes nothing; returns ({path: text}, derivation,
    template model of the double rendering). `loaded`: the scene file's Scene when the
    caller has read it already. `budget` (a budget.Budget or seconds, default
    budget.DEFAULT_SECONDS) bounds every stage: reading, deriving, printing."""
    from .. import budget as budgets
    from ..emit import emit
    from ..derive import pipeline as generate, path
    from . import report
    from ..scene import scene

    log = log or (lambda stage, seconds: None)
    bud = budgets.ensure(budget, scene_file)
    t0 = time.perf_counter()
    sc = loaded if loaded is not None else scene.load(scene_file, bud)
    log("scene file", time.perf_counter() - t0)
    d = generate.derive(sc, log=log, budget=bud)
    src = source_name(scene_file if source is None else source)
    t0 = time.perf_counter()
    with bud.running("printing C (CSE of the kernels)" + path.given_what(sc), path.given_key(sc)):
        files, mdl = emit.render_scene(
            d, Path(out_root), sc.name, single=True in (precisions or [single]), bake=bake, source=src
        )
        if not bake:
            files[Path(out_root) / sc.name / f"{sc.name}_report.md"] = report.render(d, mdl, src)
    log("printing C", time.perf_counter() - t0)
    return files, d, mdl


# -- output (codegen/emit/output.py) ---------------------------------------------------------------


def write_atomically(target, files, force=False):
    """Write {name: text} and its manifest as the complete contents of directory `target`,
    swapped in at once; a target contactgen did not write is refused unless force."""
    output.write_atomically(target, files, force=force)


# -- the commands ----------------------------------------------------------------------------


def _check_out_dir(out):
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise UsageError(f"{out}: --out is not a directory")
    probe = out
    while not probe.exists():
        probe = probe.parent
    if not os.access(probe, os.W_OK | os.X_OK):
        raise UsageError(f"{out}: cannot write there (permission denied)")


def _seconds(text):
    """--budget's value: a positive finite number of seconds."""
    try:
        v = float(text)
    except ValueError:
        v = float("nan")
    if not (v > 0 and v != float("inf")):
        raise argparse.ArgumentTypeError(f"expected a positive number of seconds, got {text!r}")
    return v


def _load_all(args, out):
    """Every scene read (its reading counts against its budget), and two scenes that write the
    same directory refused before deriving either. Returns ({file: Scene}, {file: seconds spent})."""
    from .. import budget as budgets
    from ..scene import scene

    names, loaded, spent = {}, {}, {}
    for sf in args.scenes:
        t0 = _STARTED if _STARTED is not None and not loaded else time.monotonic()
        sc = loaded[sf] = scene.load(sf, budgets.Budget(args.budget, sf, spent=time.monotonic() - t0))
        if getattr(args, "ik", None) == "numeric":  # --ik numeric: as the scene's path.ik = "numeric"
            sc.ik = "numeric"
        spent[sf] = time.monotonic() - t0  # reading counts against the scene's budget
        for suffix in ["", "_f32"] if args.both or args.single else [""]:
            d = sc.name + suffix + ("_baked" if args.bake else "")
            if d in names:
                raise SceneError(sf, "scene.name", f"{sc.name!r}: {names[d]} writes {out / d} too in this call")
            names[d] = sf
            if not args.check:  # a directory that is not ours is refused before anything is derived
                output.check_target(out / d, args.force)
    return loaded, spent


def _derive_one(args, sf, out, loaded, spent, log):
    """One scene's files, every failure one line naming the file (never a traceback)."""
    from .. import budget as budgets

    try:
        files, _, _ = generate_scene(
            sf,
            out,
            single=args.single,
            bake=args.bake,
            precisions=[False, True] if args.both else None,
            log=log,
            loaded=loaded[sf],
            budget=budgets.Budget(args.budget, sf, spent=spent[sf]),
        )
    except (SceneError, KeyboardInterrupt):
        raise
    except UnprintableError as e:
        raise SceneError(
            sf,
            "",
            f"the derivation produced an expression C cannot spell ({e}); "
            "rewrite the scene's expressions with the documented functions",
        ) from None
    except RecursionError:
        raise SceneError(sf, "", "the scene is too deeply nested to derive") from None
    except MemoryError:
        raise SceneError(sf, "", "out of memory while deriving the scene") from None
    except Exception as e:  # the last line of defence: one line naming the file, never a traceback
        raise SceneError(
            sf,
            "",
            f"internal error while deriving ({type(e).__name__}: {str(e)[:160]}); please report it with the scene file",
        ) from None
    return files


def cmd_generate(args):
    verbose = args.verbose and not args.quiet
    out = Path(args.out)
    if not args.check:
        _check_out_dir(out)
    loaded, spent = _load_all(args, out)
    stale = []
    for sf in args.scenes:
        t0 = time.perf_counter()

        def log(stage, seconds, sf=sf):
            if verbose:
                print(f"{sf}: {stage} ({seconds:.2f} s)", file=sys.stderr, flush=True)

        files = _derive_one(args, sf, out, loaded, spent, log)
        by_dir = {}
        for path, text in files.items():
            by_dir.setdefault(path.parent, {})[path.name] = text
        for d, contents in by_dir.items():
            if args.check:
                stale += _compare(d, output.with_manifest(contents))
            else:
                write_atomically(d, contents, force=args.force)
        if not args.quiet:
            what = "checked" if args.check else "wrote"
            print(f"{sf}: {what} {', '.join(str(p) for p in files)} ({time.perf_counter() - t0:.1f} s)", flush=True)
    if stale:
        print(
            "error: generated files are stale: "
            + ", ".join(str(p) for p in stale)
            + "\nrun `make generate` to update them",
            file=sys.stderr,
        )
        return EXIT_STALE
    return 0


def _compare(d, contents):
    stale = []
    for name, text in contents.items():
        path = d / name
        try:
            old = path.read_text(encoding="utf-8") if path.is_file() else ""
        except (OSError, UnicodeDecodeError):
            old = ""
        if old != text:
            stale.append(path)
            diff = difflib.unified_diff(old.splitlines(True), text.splitlines(True), str(path), "regenerated", n=1)
            sys.stderr.writelines(list(diff)[:40])
    return stale


def runtime_sources():
    """The scene-independent C (runtime/*.c, *.h) that ships with the generator."""
    try:
        from .. import resources

        base = resources.runtime_dir()
    except ImportError:
        base = ROOT / "runtime"
    return sorted(p for p in Path(base).iterdir() if p.suffix in (".c", ".h") and p.name.startswith("cc_"))


def cmd_runtime(args):
    out = Path(args.out)
    _check_out_dir(out)
    files = {src.name: src.read_bytes() for src in runtime_sources()}
    written = output.copy_into(out, files, force=args.force)
    if not args.quiet:
        print(f"runtime: wrote {', '.join(str(p) for p in written)}")
    return 0


def cmd_simulate(argv):
    try:
        from .. import simulate
    except ImportError as exc:
        raise UsageError(f"simulate needs the simulation extra (pip install 'contactgen[sim]'): {exc}") from None
    return simulate.main(argv)


def parser():
    from ..budget import DEFAULT_SECONDS

    ap = argparse.ArgumentParser(
        prog="contactgen",
        description="Symbolic code generator for dynamic contact "
        "manipulation controllers: scene file -> SymPy -> allocation-free C.",
    )
    ap.add_argument("--version", action="version", version=f"contactgen {__version__}")
    sub = ap.add_subparsers(dest="cmd", required=True, metavar="COMMAND")
    g = sub.add_parser("generate", help="derive scenes and write their C under ./generated/ (or -o DIR)")
    g.add_argument("scenes", nargs="+", metavar="SCENE.toml", help="scene files (TOML)")
    g.add_argument("-o", "--out", default="generated", help="output root (default: ./generated)")
    g.add_argument("--single", action="store_true", help="single-precision (float) C, prefix NAME_f32")
    g.add_argument("--both", action="store_true", help="double and float C from one derivation (NAME/, NAME_f32/)")
    g.add_argument("--bake", action="store_true", help="bake the default parameters in as constants")
    g.add_argument(
        "--ik",
        choices=["numeric"],
        help='every arm by numeric inverse kinematics (as path.ik = "numeric" in each scene: docs/scene-format.md)',
    )
    g.add_argument("--check", action="store_true", help="write nothing: fail if the files on disk differ")
    g.add_argument(
        "--force",
        action="store_true",
        help="replace an output directory even if contactgen did not "
        "write it or its files were changed (its contents are removed)",
    )
    g.add_argument("-q", "--quiet", action="store_true", help="print nothing but errors")
    g.add_argument("-v", "--verbose", action="store_true", help="show each stage of the derivation with its time")
    g.add_argument(
        "--budget",
        type=_seconds,
        default=DEFAULT_SECONDS,
        metavar="SECONDS",
        help="wall time for each scene, every stage included: one that needs more is refused (default: 30)",
    )
    rt = sub.add_parser("runtime", help="copy the scene-independent runtime C (cc_*.c, cc_*.h) into a directory")
    rt.add_argument("-o", "--out", required=True, help="directory to copy into")
    rt.add_argument(
        "--force",
        action="store_true",
        help="overwrite cc_* files even if contactgen did not write them or they were changed",
    )
    rt.add_argument("-q", "--quiet", action="store_true")
    sub.add_parser("cmake-dir", help="print the directory of the CMake package (for -Dcontactgen_DIR=...)")
    sub.add_parser("simulate", help="play a scene's plan in MuJoCo (contactgen simulate --help)", add_help=False)
    from . import cli_plan, cli_sweep

    cli_plan.add_parsers(sub)
    cli_sweep.add_parser(sub)
    return ap


def run():
    """The console script and ``python -m contactgen``: main() as a process.

    A Ctrl-C that lands inside code run by exec() (SciPy's lazy imports do that) leaves
    CPython marked as killed by SIGINT even after main() has handled it, and the process
    would then end with -SIGINT instead of 130. Handled interrupts end with _exit(130)."""
    global _STARTED
    _STARTED = time.monotonic() - _process_age()
    default_hook = sys.unraisablehook

    def redeliver(u):  # a Ctrl-C that lands in a finalizer is "ignored" by CPython: deliver it again
        if u.exc_type is not None and issubclass(u.exc_type, KeyboardInterrupt):
            _thread.interrupt_main()
        else:
            default_hook(u)

    sys.unraisablehook = redeliver
    try:
        rc = main()
    except KeyboardInterrupt:  # landed after main()'s own handler had run
        print("error: interrupted", file=sys.stderr)
        rc = EXIT_INTERRUPTED
    try:  # the work is done: a late Ctrl-C must not turn its status into -SIGINT at shutdown
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    except (ValueError, OSError):
        pass
    if rc == EXIT_INTERRUPTED or rc == EXIT_ERROR:
        # a refused scene may leave huge SymPy expressions behind: freeing them at shutdown took
        # seconds past the budget (nothing is left to write or remove: the output is written atomically)
        for f in (sys.stdout, sys.stderr):
            try:
                f.flush()
            except (OSError, ValueError):
                pass
        os._exit(rc)
    return rc


def main(argv=None):
    argv = list(sys.argv[1:] if argv is None else argv)
    try:
        if argv[:1] == ["simulate"]:
            return cmd_simulate(argv[1:])
        args = parser().parse_args(argv)
        if args.cmd == "generate":
            if args.single and args.both:
                raise UsageError("--single and --both exclude each other")
            return cmd_generate(args)
        if args.cmd in ("plan", "check", "plot"):
            from . import cli_plan

            return cli_plan.run(args, sys.stdout, sys.stderr)
        if args.cmd == "sweep":
            from . import cli_sweep

            return cli_sweep.cmd_sweep(args, sys.stdout, sys.stderr)
        if args.cmd == "cmake-dir":
            from .. import resources

            print(resources.cmake_dir())
            return 0
        return cmd_runtime(args)
    except SceneError as e:
        print(f"error: {e}", file=sys.stderr)
    except (UsageError, output.OutputError) as e:
        print(f"error: {e}", file=sys.stderr)
    except KeyboardInterrupt:
        print("error: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except OSError as e:
        where = e.filename or ""
        print(f"error: {where}{': ' if where else ''}{e.strerror or e}", file=sys.stderr)
    except RecursionError:
        print("error: the scene is too deeply nested to derive", file=sys.stderr)
    except MemoryError:
        print("error: out of memory while deriving the scene", file=sys.stderr)
    except Exception as e:  # the last line of defence: one line, never a traceback
        print(
            f"error: internal error ({type(e).__name__}: {str(e)[:200]}); please report it with the scene file",
            file=sys.stderr,
        )
    return EXIT_ERROR
