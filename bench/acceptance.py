"""Issue 22 item 5, the acceptance map: robust plans of fig3 and fig4 played by the C tracking
controller (runtime/cc_track.c) at a 1 kHz command rate in MuJoCo worlds across the uncertainty
box, the 8 engine settings of sim.neighbourhood(), every corner of the box and random interior
worlds with their own noise seeds; negative controls: the nominal plans and the robust plan
played 1.5 times faster. docs/acceptance.md explains it; results go to bench/results/.

    .venv/bin/python bench/acceptance.py --dry-run                  # jobs and the full map's cost
    nice -n 10 .venv/bin/python bench/acceptance.py                 # the FULL map (all plans)
    .venv/bin/python bench/acceptance.py --plans fig4_robust --settings 1 --corners 16 --interior 4
    .venv/bin/python bench/acceptance.py --address tcp://host:8786  # on a Dask cluster
    .venv/bin/python bench/acceptance.py --summary                  # the table and the figure only

Runs through contactgen.sweep (resumable JSON lines: run it again to go on), on a LocalCluster of
--workers processes (default 2; 0: serially in this process). The worlds are the same for every
plan and setting (a corner's or an interior world's own seed gives its noise), so a verdict is
comparable across plans."""

import argparse
import itertools
import os
import random
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SCENE = str(ROOT / "scenes" / "paper_pr.toml")
OUT = ROOT / "bench" / "results" / "acceptance.jsonl"

PERIOD = 1e-3  # s: the C controller's command period (1 kHz) and the plan's resampling
NOISE = 1e-3  # rad: Gaussian noise on the measured angle
LATENCY = 2e-3  # s: sensing latency (the controller is told it: cc_track_config.latency)

# the plans' box (docs/robust.md): friction x[0.8, 1.2] at each contact, mass x[0.9, 1.1], the
# block's dimensions w, l, the step's height d and the fingertip's position h on the face +-1 mm
BOX = {
    "friction_A": "x[0.8, 1.2]",
    "friction_B": "x[0.8, 1.2]",
    "friction_C": "x[0.8, 1.2]",
    "m": "x[0.9, 1.1]",
    "w": "+-0.001",
    "l": "+-0.001",
    "h": "+-0.001",
    "d": "+-0.001",
}
# the worlds' box: the axes as the world realizes them (World: friction per contact, mass, the
# object's dimensions; the fingertip's registration +-1 mm stands for h, the contact's position).
# The step's height d is in the plans' box but not in the worlds' (World.dims: the object's only)
AXES = [
    ("friction_at.A", 0.8, 1.2),
    ("friction_at.B", 0.8, 1.2),
    ("friction_at.C", 0.8, 1.2),
    ("mass", 0.9, 1.1),
    ("dims.w", -1e-3, 1e-3),
    ("dims.l", -1e-3, 1e-3),
    ("registration", -1e-3, 1e-3),
]

FIG4_M = {"mode": "consistent", "delta": {"C": 0.05}, "f_min": {"A": 3.0}}
FIG4_FF = {"f_min": {"A": 3.0}, "delta": {"C": 0.05}}
FIG3_GOAL = 1.55  # fig3 has no robust plan to rest at pi/2 in this box (docs/robust.md)
PLANS = {  # name: (case, plan description, feed-forward margins)
    "fig4_robust": ("fig4", dict(FIG4_M, robust=BOX), FIG4_FF),
    "fig4_nominal": ("fig4", dict(FIG4_M), FIG4_FF),
    "fig4_robust_x1.5": ("fig4", dict(FIG4_M, robust=BOX, speed=1.5), FIG4_FF),
    "fig3_robust": ("fig3", {"mode": "paper", "robust": BOX, "goal": FIG3_GOAL}, None),
    "fig3_nominal": ("fig3", {"mode": "paper", "goal": FIG3_GOAL}, None),
    "fig3_robust_x1.5": ("fig3", {"mode": "paper", "robust": BOX, "goal": FIG3_GOAL, "speed": 1.5}, None),
}
SETTINGS = list(range(8))


def _set(world, dotted, value):
    head, _, tail = dotted.partition(".")
    if tail:
        world.setdefault(head, {})[tail] = value
    else:
        world[head] = value


def worlds(n_interior=20, seed=22):
    """The box's 2^7 corners, then n_interior uniform interior worlds: (name, World fields), each
    with the sensing (noise, latency, the 1 kHz period) and its own noise seed."""
    out = []
    for i, corner in enumerate(itertools.product(*[(lo, hi) for _, lo, hi in AXES])):
        out.append((f"corner{i:03d}", corner, 1000 + i))
    rng = random.Random(seed)
    for i in range(n_interior):
        out.append((f"interior{i:02d}", tuple(rng.uniform(lo, hi) for _, lo, hi in AXES), 5000 + i))
    res = []
    for name, values, s in out:
        w = {"noise_s": NOISE, "latency": LATENCY, "period": PERIOD, "seed": s}
        for (key, _, _), v in zip(AXES, values):
            _set(w, key, round(v, 12))
        res.append((name, w))
    return res


def stretch_worlds():
    """The stretch box (reported, not certified): friction x[0.7, 1.3] at every contact, mass
    x[0.7, 1.3], latency 10 to 20 ms (10 ms and a uniform jitter of 10 ms; the controller is told
    2 ms), noise 5 mrad on the angle and 0.5 mm on the joints: each axis alone at its ends, then the
    four friction x mass corners with the latency and the noise."""
    base = {"noise_s": NOISE, "latency": LATENCY, "period": PERIOD, "seed": 7000}
    sense = {"latency": 0.010, "jitter": 0.010, "noise_s": 5e-3, "noise_q": 5e-4}
    alone = [
        ("friction0.7", {"friction": 0.7}),
        ("friction1.3", {"friction": 1.3}),
        ("mass0.7", {"mass": 0.7}),
        ("mass1.3", {"mass": 1.3}),
        ("latency10-20ms", {"latency": 0.010, "jitter": 0.010}),
        ("noise5mrad", {"noise_s": 5e-3, "noise_q": 5e-4}),
    ]
    both = [(f"f{f}_m{m}_sensing", dict(sense, friction=f, mass=m)) for f in (0.7, 1.3) for m in (0.7, 1.3)]
    return [(f"stretch_{n}", dict(base, seed=7000 + i, **w)) for i, (n, w) in enumerate(alone + both)]


def jobs(plans=None, settings=None, corners=None, interior=20, seed=22, stretch=False):
    """Every (plan, setting, world) job; corners: the first that many of a seeded shuffle of the
    2^7 corners (None: all); stretch: the stretch box's worlds instead."""
    ws = worlds(interior, seed)
    cs, ins = [w for w in ws if w[0].startswith("corner")], [w for w in ws if w[0].startswith("interior")]
    if corners is not None:
        random.Random(seed).shuffle(cs)
        cs = sorted(cs[:corners])
    if stretch:
        cs, ins = stretch_worlds(), []
    out = []
    for p in plans or PLANS:
        case, desc, ff = PLANS[p]
        for st in SETTINGS if settings is None else settings:
            for name, w in cs + ins:
                out.append(
                    {
                        "scene": SCENE,
                        "case": case,
                        "plan": dict(desc, period=PERIOD),
                        "ff_margins": ff,
                        "setting": st,
                        "world": w,
                        "controller": "c",
                        "track": {"latency": LATENCY},
                        "record_every": 8,
                        "tag": {"plan": p, "world": name},
                    }
                )
    return out


def summary(recs):
    """{plan: {"passed", "n", "errors", "durations", "fails": [(setting, world, reasons)]}}"""
    table = {}
    for r in recs:
        t, res = r["job"]["tag"], r["result"]
        row = table.setdefault(t["plan"], {"passed": 0, "n": 0, "errors": 0, "durations": set(), "fails": []})
        row["n"] += 1
        if "error" in res:
            row["errors"] += 1
            row["fails"].append((r["job"]["setting"], t["world"], [res["error"]], ""))
            continue
        row["durations"].add(round(res["duration"], 4))
        if res["passed"]:
            row["passed"] += 1
        else:
            row["fails"].append((r["job"]["setting"], t["world"], res["reasons"], _flags(res)))
    return table


def _flags(res):
    """the C controller's warning flags of a rollout (ticks, first time), as one short string"""
    fl = res.get("track_flags") or {}
    keep = [n for n in ("BOUNDS", "MVC", "OFF_PLAN", "HOLD", "status") if n in fl]
    return ", ".join(f"{n} x{fl[n][0]} from {fl[n][1]:.3f} s" for n in keep)


def figure(recs, path):
    """One panel per plan: worlds (columns) x settings (rows), green passed, red failed, grey error."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    plans = [p for p in PLANS if any(r["job"]["tag"]["plan"] == p for r in recs)]
    fig, axs = plt.subplots(len(plans), 1, figsize=(11, 1.1 + 1.0 * len(plans)), squeeze=False)
    for ax, p in zip(axs[:, 0], plans):
        rs = [r for r in recs if r["job"]["tag"]["plan"] == p]
        wn = sorted({r["job"]["tag"]["world"] for r in rs})
        sn = sorted({r["job"]["setting"] for r in rs})
        img = np.full((len(sn), len(wn)), np.nan)
        for r in rs:
            v = 0.5 if "error" in r["result"] else float(bool(r["result"]["passed"]))
            img[sn.index(r["job"]["setting"]), wn.index(r["job"]["tag"]["world"])] = v
        ax.imshow(img, cmap="RdYlGn", vmin=0, vmax=1, aspect="auto", interpolation="nearest")
        ok = int(np.nansum(img == 1.0))
        ax.set_title(f"{p}: {ok}/{len(rs)} passed", fontsize=9)
        ax.set_yticks(range(len(sn)), [str(s) for s in sn], fontsize=7)
        ax.set_xticks([])
        ax.set_ylabel("setting", fontsize=7)
    axs[-1, 0].set_xlabel("worlds: corners (sampled), then interior worlds", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=70)
    plt.close(fig)
    return path


def _args(argv):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--plans", default=",".join(PLANS), help="comma-separated (default: all): " + ", ".join(PLANS))
    ap.add_argument("--settings", default=None, help="comma-separated engine settings (default: 0..7)")
    ap.add_argument("--corners", type=int, default=None, help="a seeded sample of this many corners (default: all 128)")
    ap.add_argument("--interior", type=int, default=20, help="random interior worlds (default 20)")
    ap.add_argument("--seed", type=int, default=22)
    ap.add_argument("--stretch", action="store_true", help="the stretch box's worlds (default out: stretch.jsonl)")
    ap.add_argument("--out", default=None, help=f"results (default {OUT.relative_to(ROOT)})")
    ap.add_argument("--workers", type=int, default=2, help="LocalCluster workers (0: serially here)")
    ap.add_argument("--address", default=None, help="a Dask scheduler instead of a LocalCluster")
    ap.add_argument("--seconds", type=float, default=12.0, help="--dry-run: one rollout's wall time (s)")
    ap.add_argument("--dry-run", action="store_true", help="count the jobs and their cost; run nothing")
    ap.add_argument("--summary", action="store_true", help="summarize --out and draw its figure; run nothing")
    return ap.parse_args(argv)


def main(argv=None, stdout=sys.stdout):
    a = _args(argv)
    from contactgen.api import sweep
    from contactgen.simulate import rollout_job

    plans = [p.strip() for p in a.plans.split(",") if p.strip()]
    bad = [p for p in plans if p not in PLANS]
    if bad:
        print(f"--plans: no plan {bad[0]!r} (plans: {', '.join(PLANS)})", file=sys.stderr)
        return 2
    settings = None if a.settings is None else [int(s) for s in a.settings.split(",")]
    js = jobs(plans, settings, a.corners, a.interior, a.seed, a.stretch)
    a.out = a.out or str(OUT.with_name("stretch.jsonl") if a.stretch else OUT)
    if a.dry_run:
        cores = max(a.workers, 1)
        print(
            f"{len(js)} rollouts; at {a.seconds:g} s each {len(js) * a.seconds / 3600:.1f} core-hours, "
            f"{len(js) * a.seconds / 3600 / cores:.1f} h on {cores} workers",
            file=stdout,
        )
        return 0
    recs = (
        sweep.load(a.out).values()
        if a.summary
        else sweep.run(js, rollout_job, out=a.out, address=a.address, workers=a.workers)
    )
    recs = [r for r in recs if "tag" in r["job"]]
    report(recs, stdout)
    if recs:
        print(f"wrote {figure(recs, Path(a.out).with_suffix('.png'))}", file=stdout)
    return 0


def report(recs, stdout):
    for p, row in summary(recs).items():
        print(
            f"{p}: {row['passed']}/{row['n']} passed, {row['errors']} errors, duration "
            f"{', '.join(f'{d:.4f}' for d in sorted(row['durations']))} s",
            file=stdout,
        )
        for st, w, why, fl in row["fails"][:12]:
            print(f"  setting {st} {w}: {'; '.join(why)}" + (f" [C flags: {fl}]" if fl else ""), file=stdout)
        if len(row["fails"]) > 12:
            print(f"  ... {len(row['fails']) - 12} more", file=stdout)


if __name__ == "__main__":
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    sys.exit(main())
