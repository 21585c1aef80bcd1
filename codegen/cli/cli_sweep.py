"""contactgen sweep SPEC.json -o MAP.jsonl: rollouts over many worlds (codegen/api/sweep.py) on Dask
distributed: a LocalCluster of this machine's cores by default, --address a user's scheduler,
--workers 0 serially in this process. Results are appended as they come (run it again to
resume); --map X,Y draws the pass/fail map of two dotted job keys.

A spec is a list of jobs (codegen/simulate/sweepjob.py) or {"base": job, "grid": {"world.friction":
[0.8, 1.0, 1.2], "setting": [1, 2, 5]}} or {"base": job, "samples": [{...}, ...]}."""

import json
from pathlib import Path

from .cli import UsageError


def add_parser(sub):
    p = sub.add_parser("sweep", help="rollouts of a plan over many worlds on Dask (a spec file of jobs)")
    p.add_argument("spec", metavar="SPEC.json", help="jobs: a list, or a base job with a grid or samples")
    p.add_argument("-o", "--out", required=True, help="results (JSON lines; appended, resumable)")
    p.add_argument(
        "--workers",
        type=_count,
        default=None,
        help="LocalCluster workers (default: the cores; 0: serially in this process)",
    )
    p.add_argument("--address", help="a Dask scheduler (tcp://host:8786) instead of a LocalCluster")
    p.add_argument("--map", metavar="X,Y", help="draw OUT's map of two dotted job keys (OUT with .png)")


def _count(text):
    import argparse

    if not text.isdigit() or int(text) > 4096:
        raise argparse.ArgumentTypeError(f"{text!r}: expected an integer from 0 to 4096")
    return int(text)


def cmd_sweep(args, stdout, stderr):
    from ..api import sweep

    try:
        spec = json.loads(Path(args.spec).read_text())
    except OSError as e:
        raise UsageError(f"{args.spec}: cannot read it: {e.strerror or e}") from None
    except ValueError as e:
        raise UsageError(f"{args.spec}: not JSON ({e})") from None
    if args.map and len(args.map.split(",")) != 2:
        raise UsageError(f"--map {args.map}: expected two dotted keys X,Y")
    try:
        jobs = sweep.expand(spec)
        from ..simulate import rollout_job

        recs = sweep.run(jobs, rollout_job, out=args.out, address=args.address, workers=args.workers, progress=stderr)
    except sweep.SweepError as e:
        raise UsageError(str(e)) from None
    passed = sum(bool(r["result"].get("passed")) for r in recs)
    errors = sum("error" in r["result"] for r in recs)
    print(
        f"{len(recs)} rollouts: {passed} passed, {len(recs) - passed - errors} failed, {errors} errors; "
        f"results in {args.out}",
        file=stdout,
    )
    if args.map:
        x, y = args.map.split(",")
        png = sweep.plot_map(recs, x, y, Path(args.out).with_suffix(".png"))
        print(f"wrote {png}", file=stdout)
    return 0
