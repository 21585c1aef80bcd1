"""A new user's time from clone to the plot of their own scene's plan, following docs/tutorial.md only.

    python bench/bench_tutorial.py [--wheelhouse DIR] [--network] [--keep]

Steps, each timed (wall clock) and printed, then the total:

1. `git clone` of this repository's HEAD (the committed tree: uncommitted changes are not in it)
   into a new temporary directory;
2. the tutorial's install, section 1: `make venv` in the clone;
3. the tutorial's own scene, section 3: `push.toml` written from the tutorial's block, in an
   empty directory as the tutorial says;
4. section 4's blocks: `contactgen check push.toml`, then `contactgen plan ... && contactgen
   plot ...`, each output compared with the tutorial's shown output (tests/docblocks.py's
   rules), and the plot files checked to exist.

The commands are the tutorial's own: they are read from docs/tutorial.md of the clone, not
written here. HOME and CONTACTGEN_CACHE point into the temporary directory, so the build cache
is cold, as for a new user.

pip and the network: `make venv` installs the pinned dependencies. By default pip runs with
PIP_NO_INDEX=1 and PIP_FIND_LINKS=a wheelhouse, so the figure has no network in it. The
wheelhouse is made first, untimed, with `pip download` of the project's pinned dependencies
(through the machine's pip cache), unless --wheelhouse names one. --network times `make venv`
against the package index instead (warm cache or not, as the machine has it).
"""

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
OWN = "## 3. A scene of your own"
NO_CODE = "## 4. Check, plan and plot it without writing code"
PLOTS = ("push_plan_phase.png", "push_plan_controls.png", "push_plan.gif")


def run(argv, cwd, env, what):
    r = subprocess.run(argv, cwd=cwd, env=env, capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(f"bench_tutorial: {what} failed ({r.returncode}): {(r.stderr or r.stdout).strip()[-2000:]}")
    return r.stdout


def make_wheelhouse(d):
    """The project's pinned dependencies (and the test extras make venv installs) as wheels in d."""
    d.mkdir(parents=True, exist_ok=True)
    run(
        [sys.executable, "-m", "pip", "download", "-q", "-d", str(d), "pip", "setuptools>=68", f"{ROOT}[test]"],
        ROOT,
        dict(os.environ),
        "pip download of the wheelhouse",
    )
    for sdist in d.glob("contactgen-*"):  # the project itself comes from the clone
        sdist.unlink()
    return d


def environment(tmp, wheelhouse):
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    env.update(HOME=str(tmp / "home"), CONTACTGEN_CACHE=str(tmp / "cache"), MPLBACKEND="Agg")
    (tmp / "home").mkdir()
    if wheelhouse is not None:
        env.update(PIP_NO_INDEX="1", PIP_FIND_LINKS=str(wheelhouse))
    return env


def timed(steps, name, fn):
    t0 = time.perf_counter()
    out = fn()
    steps.append((name, time.perf_counter() - t0))
    print(f"{name:<58} {steps[-1][1]:7.1f} s", flush=True)
    return out


def tutorial_steps(clone, own, env):
    """The tutorial's own-scene blocks, run from the clone's docs/tutorial.md in `own` with `env`
    (whose PATH finds the `contactgen` to time): [(name, thunk)]."""
    sys.path.insert(0, str(clone / "tests"))
    import docblocks  # the clone's: the same rules as tests/test_docs.py

    tut = clone / "docs" / "tutorial.md"
    (toml,) = [b for b in docblocks.section_blocks(tut, OWN) if b.opts.get("file") == "push.toml"]
    blocks = docblocks.section_blocks(tut, NO_CODE)
    steps = [("write push.toml (section 3)", lambda: (own / "push.toml").write_text(toml.body))]
    for i, b in enumerate(blocks):
        if b.lang != "sh":
            continue
        want = blocks[i + 1] if i + 1 < len(blocks) and blocks[i + 1].lang == "text" else None

        def step(b=b, want=want):
            out = docblocks.run_sh(b, own, env)
            if want is not None:
                docblocks.match_output(want, out)

        steps.append((" && ".join(ln.split(" -o ")[0] for ln in b.body.strip().splitlines()), step))
    return steps


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--wheelhouse", type=Path, help="wheels of the dependencies (default: made first, untimed)")
    ap.add_argument("--network", action="store_true", help="make venv against the package index")
    ap.add_argument("--keep", action="store_true", help="keep the temporary directory")
    a = ap.parse_args(argv)
    tmp = Path(tempfile.mkdtemp(prefix="bench_tutorial_"))
    print("load average at the start: %.1f %.1f %.1f (the machine is shared)" % os.getloadavg())
    try:
        wh = None
        if not a.network:
            t0 = time.perf_counter()
            wh = a.wheelhouse or make_wheelhouse(tmp / "wheelhouse")
            print(f"wheelhouse: {wh} (PIP_NO_INDEX=1; ready in {time.perf_counter() - t0:.1f} s, not counted)")
        env = environment(tmp, wh)
        steps = []
        clone, own = tmp / "contactgen", tmp / "own"
        timed(steps, "git clone (HEAD)", lambda: run(["git", "clone", "-q", str(ROOT), str(clone)], tmp, env, "clone"))
        timed(steps, "make venv (section 1)", lambda: run(["make", "venv"], clone, env, "make venv"))
        own.mkdir()
        venv_env = dict(env, PATH=f"{clone / '.venv' / 'bin'}{os.pathsep}{env['PATH']}")
        for name, fn in tutorial_steps(clone, own, venv_env):
            timed(steps, name, fn)
        missing = [p for p in PLOTS if not (own / p).is_file()]
        if missing:
            sys.exit(f"bench_tutorial: the plot wrote no {', '.join(missing)}")
        total = sum(t for _, t in steps)
        print(f"{'total: clone to the plot of the own scene':<58} {total:7.1f} s")
        print(f"{'of which after the install':<58} {sum(t for _, t in steps[2:]):7.1f} s")
        print("load average at the end: %.1f %.1f %.1f" % os.getloadavg())
    finally:
        if a.keep:
            print(f"kept {tmp}")
        else:
            shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
