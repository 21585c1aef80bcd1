"""The planner's cost (issue 23): cold plans of fig3 and fig4 (both modes)
and, when the runtime has cc_replan, warm-started replans from states
perturbed along fig4's plans, counted in instructions on the Cortex-M4F in
float under QEMU (-icount, SysTick calibrated on a loop of known length) and
in bounds calls on the host (float and double), with where the calls go
(the planner's profile hook, -DCC_PHASE_PROF).

    .venv/bin/python bench/bench_plan.py [--before REV] [--no-prof]

--before REV also builds the runtime of git revision REV (default main) and
prints both.  Run from the repository root; needs arm-none-eabi-gcc,
picolibc and qemu-system-arm (the host figures need only gcc).
"""

import os
import struct
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
OUT = os.path.join(ROOT, "build", "bench_plan")
sys.path.insert(0, os.path.join(ROOT, "embedded"))
from targets import M4F_LINK, M4F_MCU, qemu_cmd  # noqa: E402

WARN = "-std=c99 -O2 -Wall -Wextra -pedantic -Wdouble-promotion -Wfloat-conversion -Werror".split()
PARTS = {
    1: "ends",
    2: "goal curve",
    3: "forward curves",
    4: "MVC scan",
    5: "MVC refine",
    6: "MVC backward",
    7: "retreat curve",
    8: "retreat candidates",
    9: "brake",
    10: "crossings",
    11: "knot check",
    12: "jumps",
    13: "rest landing",
    14: "kinks",
}
TOPS = {1: "direct", 2: "probes", 3: "between probes", 4: "Brent", 5: "rebuild", 6: "polish"}
NAMES = {(0, 0): "fig3 paper", (0, 1): "fig3 consistent", (1, 0): "fig4 paper", (1, 1): "fig4 consistent"}


def hexd(h):
    return struct.unpack(">d", bytes.fromhex(h))[0]


def runtime_dir(rev):
    """runtime/ of the work tree (rev None) or of git revision rev"""
    if rev is None:
        return os.path.join(ROOT, "runtime")
    d = os.path.join(OUT, "rt_" + rev.replace("/", "_"))
    os.makedirs(d, exist_ok=True)
    names = subprocess.run(
        ["git", "ls-tree", "--name-only", rev, "runtime/"], cwd=ROOT, check=True, capture_output=True, text=True
    ).stdout.split()
    for n in names:
        data = subprocess.run(["git", "show", "%s:%s" % (rev, n)], cwd=ROOT, check=True, capture_output=True).stdout
        with open(os.path.join(d, os.path.basename(n)), "wb") as f:
            f.write(data)
    return d


def has_replan(rt):
    return "cc_replan" in open(os.path.join(rt, "cc_phase.h")).read()


def build(rt, tag, f32, host, prof=False, prepared=False, trig=False):
    exe = os.path.join(
        OUT,
        "%s_%s_%s%s%s%s"
        % (
            tag,
            "f32" if f32 else "f64",
            "host" if host else "m4f",
            "_prof" if prof else "",
            "_prep" if prepared else "",
            "_trig" if trig else "",
        ),
    )
    scene = "generated/paper_pr_f32/paper_pr_f32.c" if f32 else "generated/paper_pr/paper_pr.c"
    rts = sorted(os.path.join(rt, f) for f in os.listdir(rt) if f.startswith("cc_") and f.endswith(".c"))
    defs = (["-DBP_F32", "-DCC_SINGLE"] if f32 else []) + (["-DBP_REPLAN"] if has_replan(rt) else [])
    defs += ["-DBP_HOST"] if host else []
    defs += ["-DCC_PHASE_PROF"] if prof else []
    defs += ["-DBP_PREPARED"] if prepared else []
    defs += ["-DCC_COMPACT_TRIG=1"] if trig else []  # the firmware profiles' sin and cos (cc_trig.h)
    cc = ["gcc"] if host else ["arm-none-eabi-gcc"] + M4F_MCU
    cmd = (
        cc
        + WARN
        + ["-I" + rt, "-Igenerated/paper_pr", "-Igenerated/paper_pr_f32"]
        + defs
        + ([] if host else M4F_LINK)
        + ["-o", exe, "bench/bench_plan.c", scene]
        + rts
        + ["-lm"]
    )
    subprocess.run(cmd, cwd=ROOT, check=True)
    return exe


def run(exe, host):
    cmd = [exe] if host else qemu_cmd("m4f_f32", exe, timeout=600)
    r = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit("bench_plan: %s failed (status %d): %s" % (exe, r.returncode, r.stderr.strip()[-300:]))
    return r.stdout.splitlines()


def parse(lines):
    calib, plans, warm, prof, cur = 1.0, {}, [], {}, None
    for ln in lines:
        f = ln.split()
        if f[0] == "C" and f[1] == "calib":
            calib = hexd(f[2]) / float(f[3])
        elif f[0] == "P":
            cur = (int(f[1]), int(f[2]))
            plans[cur] = dict(st=int(f[3]), calls=int(f[4]), ticks=hexd(f[5]), T=hexd(f[6]))
        elif f[0] == "F":
            prof.setdefault(cur, {})[(int(f[2]), int(f[1]))] = int(f[3])
        elif f[0] == "W":
            warm.append(
                dict(
                    case=int(f[1]),
                    mode=int(f[2]),
                    k=int(f[3]),
                    s=hexd(f[4]),
                    sd=hexd(f[5]),
                    stc=int(f[6]),
                    stw=int(f[7]),
                    cc=int(f[8]),
                    cw=int(f[9]),
                    tc=hexd(f[10]),
                    tw=hexd(f[11]),
                    Tc=hexd(f[12]),
                    Tw=hexd(f[13]),
                )
            )
    for p in plans.values():
        p["instr"] = p["ticks"] / calib
    for w in warm:
        w["ic"], w["iw"] = w["tc"] / calib, w["tw"] / calib
    return plans, warm, prof


def show_prof(prof):
    for key, d in sorted(prof.items()):
        tot = sum(d.values())
        print("  %s: %d bounds calls" % (NAMES[key], tot))
        for (top, part), n in sorted(d.items(), key=lambda kv: -kv[1]):
            print("    %-16s %-20s %7d  %5.1f %%" % (TOPS.get(top, top), PARTS.get(part, part), n, 100.0 * n / tot))


def show_warm(warm, label):
    import statistics

    for mode in (0, 1):
        ws = [w for w in warm if w["mode"] == mode]
        if not ws:
            continue
        same = sum(w["stc"] == w["stw"] for w in ws)
        rel = [abs(w["Tw"] - w["Tc"]) / w["Tc"] for w in ws if w["stc"] == 0 and w["stw"] == 0]
        line = "  %s fig4 %s: %d states, same status %d" % (
            label,
            "paper" if mode == 0 else "consistent",
            len(ws),
            same,
        )
        if rel:
            line += ", worst |T_warm - T_cold| / T_cold %.2e" % max(rel)
        if rel:
            line += ", above 1e-4: %d" % sum(r > 1e-4 for r in rel)
        ok = [w for w in ws if w["stc"] == 0 and w["stw"] == 0]
        for k in ("c", "w"):
            calls = [w["c" + k] for w in ws]
            line += "\n    %s: bounds calls median %d worst %d (worst of the %d planned: %d)" % (
                "cold  " if k == "c" else "replan",
                statistics.median(calls),
                max(calls),
                len(ok),
                max([w["c" + k] for w in ok] or [0]),
            )
            if ws[0]["i" + k] > 0:
                ins = [w["i" + k] for w in ws]
                line += ", instructions median %.3g worst %.3g (planned: %.3g)" % (
                    statistics.median(ins),
                    max(ins),
                    max([w["i" + k] for w in ok] or [0]),
                )
        print(line)


def main():
    args = sys.argv[1:]
    before = None
    if "--before" in args:
        i = args.index("--before")
        before = args[i + 1] if i + 1 < len(args) and not args[i + 1].startswith("--") else "main"
    os.makedirs(OUT, exist_ok=True)
    trees = ([("before_" + before, runtime_dir(before))] if before else []) + [("now", runtime_dir(None))]
    for tag, rt in trees:
        print("== %s (%s)" % (tag, os.path.relpath(rt, ROOT)))
        m4f = parse(run(build(rt, tag, True, False), False))
        m4p = parse(run(build(rt, tag, True, False, prepared=True), False))
        trig = os.path.exists(os.path.join(rt, "cc_trig.h"))
        m4t = parse(run(build(rt, tag, True, False, prepared=True, trig=True), False)) if trig else None
        for f32 in (True, False):
            plans, warm, prof = parse(run(build(rt, tag, f32, True, prof="--no-prof" not in args), True))
            for key in sorted(plans):
                p = plans[key]
                extra = ""
                if f32 and key in m4f[0]:
                    extra = ", M4F float %.3g instructions (%d calls; %.3g with NAME_bounds_prepared" % (
                        m4f[0][key]["instr"],
                        m4f[0][key]["calls"],
                        m4p[0][key]["instr"],
                    )
                    if m4t:
                        extra += ", %.3g with it and CC_COMPACT_TRIG (%d calls)" % (
                            m4t[0][key]["instr"],
                            m4t[0][key]["calls"],
                        )
                    extra += ")"
                print(
                    "  %-16s %s status %d, %6d bounds calls, duration %.12g%s"
                    % (NAMES[key], "f32" if f32 else "f64", p["st"], p["calls"], p["T"], extra)
                )
            if prof:
                show_prof(prof)
            if warm:
                show_warm(warm, "host %s" % ("f32" if f32 else "f64"))
        if m4f[1]:
            show_warm(m4f[1], "M4F f32")
        if m4p[1]:
            show_warm(m4p[1], "M4F f32, NAME_bounds_prepared")
        if m4t and m4t[1]:
            show_warm(m4t[1], "M4F f32, NAME_bounds_prepared, CC_COMPACT_TRIG")


if __name__ == "__main__":
    main()
