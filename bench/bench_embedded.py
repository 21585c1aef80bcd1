"""Figures of the embedded builds (run `make -f embedded/embedded.mk size`).

For the float (f32), mixed (float scene + double runtime) and double (f64)
builds on the Cortex-M4F, and the float builds on the Cortex-M33 and on
RISC-V rv32imafc (when its tools are installed):
  * flash / RAM per module: arm-none-eabi-size of each object, and what each
    module contributes to the linked image (from the linker map, after
    --gc-sections: only what the test program uses);
  * worst-case stack of each public function: -fstack-usage frames summed
    along the deepest chain of the -fcallgraph-info call graph; indirect calls
    resolved by hand (the scene library calls the scene's kernels through its
    cc_scene_desc: the deepest kernel counts; the cone library's facet
    enumeration hands rows to a list or contact-space sink; the integrator
    calls the bounds adaptor); library functions (libm, libgcc)
    from their prologues in the linked image, following their direct calls;
    beside it the stack measured in QEMU by painting;
  * no heap: the link uses --wrap=malloc,calloc,realloc,free, and a program
    that calls malloc must fail to link (nomalloc-check);
  * instructions per bounds call, per integrator step, per plan under QEMU
    (-icount shift=5: SysTick runs in step with the instructions; the scale is
    calibrated on a 2-instruction loop), and on the host with callgrind.
Prints a text report (also written to build/embedded/figures.txt).
"""

import os
import re
import shutil
import struct
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
OUT = os.path.join(ROOT, "build", "embedded")
sys.path.insert(0, os.path.join(ROOT, "embedded"))
from targets import qemu_cmd, rv_ok, tool  # noqa: E402  (QEMU machines, binutils per target)

BUILDS = ["m4f_f32", "m4f_mix", "m4f_f64", "m33_f32"] + (["rv32_f32"] if rv_ok() else [])
RUNTIME = tuple(
    os.path.basename(f)[:-2] + ".o" for f in sorted(__import__("glob").glob(os.path.join(ROOT, "runtime", "cc_*.c")))
)
CONE = tuple(o for o in RUNTIME if o.startswith("cc_cone"))  # the scene-independent part of the bounds
MODULES = ("scene.o",) + RUNTIME + ("qemu_test.o",)
LINES = []


def say(s=""):
    print(s)
    LINES.append(s)


def run(cmd, **kw):
    return subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, **kw)


def hexd(h):
    return struct.unpack(">d", bytes.fromhex(h))[0]


# ------------------------------------------------------------------ sizes
def obj_size(path, build="m4f"):
    r = run([tool(build, "size"), "-A", path]).stdout
    text = data = bss = 0
    for line in r.splitlines():
        f = line.split()
        if len(f) < 2 or not f[1].isdigit():
            continue
        name, n = f[0], int(f[1])
        if name.startswith((".text", ".rodata")):
            text += n
        elif name.startswith(".data"):
            data += n
        elif name.startswith(".bss") or name == "COMMON":
            bss += n
    return text, data, bss


def map_contrib(mapfile):
    """Per input file: [flash-only bytes (code, constants), data (flash and
    RAM), bss (RAM)] kept in the link, from the output section it went to."""
    txt = open(mapfile).read()
    txt = txt[txt.index("Linker script and memory map") :]
    contrib = {}
    out_sec = None
    for line in txt.splitlines():
        m = re.match(r"^(\.\S+|/DISCARD/)", line)
        if m:
            out_sec = m.group(1)
            continue
        m = re.match(r"^ (\.\S+|COMMON)\s*$", line)
        if m:
            continue
        m = re.match(r"^ (\.\S+|COMMON)?\s+0x([0-9a-f]+)\s+0x([0-9a-f]+)\s+(\S+\.(?:o|a\(.*\)|obj))\s*$", line)
        if not m:
            continue
        size = int(m.group(3), 16)
        if size == 0 or out_sec is None:
            continue
        kind = {
            ".init": 0,
            ".text": 0,
            ".rodata": 0,
            ".ARM.exidx": 0,
            ".ARM.extab": 0,
            ".fini": 0,
            ".data": 1,
            ".tdata": 1,
            ".bss": 2,
            ".tbss": 2,
            ".noinit": 2,
        }.get(out_sec)
        if kind is None:
            continue
        src = m.group(4)
        a = re.match(r".*/(lib[^/]*\.a)\((.*)\)", src)
        key = a.group(1) if a else os.path.basename(src)
        if a and key == "libc.a":
            mem = a.group(2)
            key = "libm" if mem.startswith("libm_") else "stdio (test only)" if "tinystdio" in mem else "libc"
        if "crt0" in key:
            key = "crt0"
        t = contrib.setdefault(key, [0, 0, 0])
        t[kind] += size
    return contrib


# ------------------------------------------------------------------ stack
def parse_ci(path):
    nodes, edges = {}, {}
    for line in open(path):
        m = re.match(r'node: \{ title: "([^"]+)" label: "([^"\\]+)\\n[^"]*?\\n(\d+) bytes \(([^)]*)\)', line)
        if m:
            nodes[m.group(1)] = (m.group(2), int(m.group(3)), m.group(4))
            continue
        m = re.match(r'node: \{ title: "([^"]+)" label: "([^"\\]+)', line)
        if m and m.group(1) not in nodes:
            nodes[m.group(1)] = (m.group(2), None, "external")
        m = re.match(r'edge: \{ sourcename: "([^"]+)" targetname: "([^"]+)"', line)
        if m:
            edges.setdefault(m.group(1), set()).add(m.group(2))
    return nodes, edges


def elf_frames(elf, build="m4f"):
    """Own frame (prologue push/vpush/sub sp on ARM, add sp,sp,-N on RISC-V)
    and direct callees of every function in the linked image (for library
    code without .su files)."""
    dis = run([tool(build, "objdump"), "-d", "--no-show-raw-insn", elf]).stdout
    rv = build.startswith("rv32")
    frames, calls, cur = {}, {}, None
    for line in dis.splitlines():
        m = re.match(r"^[0-9a-f]+ <([^>]+)>:$", line)
        if m:
            cur = m.group(1)
            frames[cur] = 0
            calls[cur] = set()
            continue
        if cur is None:
            continue
        if rv:
            m = re.search(r"\saddi?\s+sp,sp,-(\d+)", line)
            if m:
                frames[cur] += int(m.group(1))
            m = re.search(r"\s(?:jal|j|call|tail)\s+(?:\w+,)?[0-9a-f]+ <([^>+]+)>", line)
            if m and m.group(1) != cur:
                calls[cur].add(m.group(1))
            continue
        m = re.search(r"\s(push|stmdb)(?:\.w)?\s+(?:sp!,\s*)?\{([^}]*)\}", line)
        if m:
            frames[cur] += 4 * len(_reglist(m.group(2)))
        m = re.search(r"\svpush\s+\{([^}]*)\}", line)
        if m:
            regs = _reglist(m.group(1))
            frames[cur] += sum(8 if r.startswith("d") else 4 for r in regs)
        m = re.search(r"\ssub(?:\.w|w)?\s+sp,\s*(?:sp,\s*)?#(\d+)", line)
        if m:
            frames[cur] += int(m.group(1))
        m = re.search(r"\s(?:bl|b\.w|b)\s+[0-9a-f]+ <([^>+]+)>", line)
        if m and m.group(1) != cur:
            calls[cur].add(m.group(1))
    return frames, calls


def _reglist(s):
    regs = []
    for part in s.split(","):
        part = part.strip()
        m = re.match(r"([rsd])(\d+)-[rsd]?(\d+)", part)
        if m:
            regs += ["%s%d" % (m.group(1), i) for i in range(int(m.group(2)), int(m.group(3)) + 1)]
        elif part:
            regs.append(part)
    return regs


def stack_report(build, publics, cis=None, elf="test.elf", cb="emb_bounds"):
    d = os.path.join(OUT, build)
    nodes, edges = {}, {}
    for ci in cis or [o.replace(".o", ".ci") for o in MODULES]:
        n, e = parse_ci(os.path.join(d, ci))
        for k, v in n.items():
            if k not in nodes or nodes[k][1] is None:
                nodes[k] = v
        for k, v in e.items():
            edges.setdefault(k, set()).update(v)
    byname = {}
    for k, (name, sz, kind) in nodes.items():
        if sz is not None:
            byname.setdefault(name, k)
    # the generated scene's kernels (NAME_k_*): what the scene library (runtime/cc_scene.c) calls
    # through the descriptor's function pointers (cc_scene_desc)
    kernels = sorted(k for k, (name, sz, kind) in nodes.items() if sz is not None and re.search(r"_k_\w+$", name))
    frames, calls = elf_frames(os.path.join(d, elf), build)

    def indirect(caller):
        if "emit" in caller:  # the cone library's row sinks (runtime/cc_cone.c, ccc_emit)
            return [byname.get(f, f) for f in ("list", "store", "list_f32", "store_f32")]
        # the facets and cone bounds behind a function pointer (where an older runtime has one)
        if re.search(r"\binterval(_f32)?(\.\w+)?$", caller.split(":")[-1]):
            return [byname.get(f, f) for f in ("plain_facets", "plain_facets_f32") if f in byname]
        if re.search(r"\bbounds_at(_f32)?(\.\w+)?$", caller.split(":")[-1]):
            return [byname.get(f, f) for f in ("plain_cone", "plain_cone_f32") if f in byname] + kernels
        if "cc_scene" in caller:  # a cc_scene_desc kernel: the deepest of the scene's
            return kernels
        if caller.startswith("runtime/") or caller.startswith("cc_"):
            return [byname.get(cb, cb)]
        return []

    memo = {}

    def lib_depth(fn, seen=()):
        if fn in seen:
            return 0, [fn + "(recursion!)"]
        best, chain = 0, []
        for c in calls.get(fn, ()):
            v, ch = lib_depth(c, seen + (fn,))
            if v > best:
                best, chain = v, ch
        return frames.get(fn, 0) + best, [fn] + chain

    def depth(k, seen=()):
        if k in memo:
            return memo[k]
        if k in seen:
            return 0, [k + "(recursion!)"]
        name, sz, kind = nodes.get(k, (k, None, "external"))
        if sz is None and k != "__indirect_call":
            v, ch = lib_depth(name)
            return v, ["%s[lib %d]" % (c, frames.get(c, 0)) for c in ch]
        best, chain = 0, []
        for c in edges.get(k, ()):
            targets = indirect(k) if c == "__indirect_call" else [c]
            for t in targets:
                v, ch = depth(t, seen + (k,))
                if v > best:
                    best, chain = v, ch
        res = (sz or 0) + best, ["%s[%d]" % (name, sz or 0)] + chain
        memo[k] = res
        return res

    out = {}
    for p in publics:
        k = byname.get(p)
        if k is None:
            continue
        out[p] = depth(k)
    return out


# ------------------------------------------------------------------ cost
def qemu_run(build):
    r = run(qemu_cmd(build, os.path.join(OUT, build, "test.elf"), timeout=300))
    C, S, R = {}, {}, {}
    for line in r.stdout.splitlines():
        f = line.split()
        if f and f[0] == "C":
            C[f[1]] = [hexd(f[2])] + [int(x) for x in f[3:]]
        elif f and f[0] == "S":
            S[f[1]] = int(f[2])
        elif f and f[0] == "R":
            R[(int(f[1]), int(f[2]))] = dict(st=int(f[3]), calls=int(f[8]), over=int(f[9]))
    return r.returncode, C, S, R


def callgrind(build, fn, args):
    if not shutil.which("valgrind"):
        return None
    exe = os.path.join(OUT, build, "test")
    env = dict(os.environ, GLIBC_TUNABLES="glibc.cpu.hwcaps=-FMA,-AVX2")
    outf = os.path.join(OUT, "callgrind.%s.%s" % (build, fn))
    r = subprocess.run(
        ["valgrind", "--tool=callgrind", "--callgrind-out-file=" + outf, "--toggle-collect=" + fn, exe] + args,
        cwd=ROOT,
        capture_output=True,
        text=True,
        env=env,
    )
    m = re.search(r"Collected : (\d+)", r.stderr)
    return int(m.group(1)) if m else None


def main():
    if not shutil.which("arm-none-eabi-gcc") or not shutil.which("qemu-system-arm"):
        print(
            "bench_embedded: arm-none-eabi-gcc / qemu-system-arm missing "
            "(apt-get install gcc-arm-none-eabi picolibc-arm-none-eabi qemu-system-arm)"
        )
        return 0
    r = run(["make", "-s", "-f", "embedded/embedded.mk", "-j4", "cross"])
    if r.returncode:
        print(r.stdout + r.stderr)
        return 1
    # the RISC-V build exists only when embedded.mk found its tools (picolibc too)
    global BUILDS
    BUILDS = [b for b in BUILDS if os.path.exists(os.path.join(OUT, b, "test.elf"))]

    say("== Flash / RAM per module (bytes; -O2; Thumb-2 on the Cortex-M, RV32IMAFC with compressed instructions)")
    say("   object files (every function of the module):")
    say("   %-8s %-12s %8s %6s %6s" % ("build", "module", "text+ro", "data", "bss"))
    for b in BUILDS:
        for o in ("scene.o",) + RUNTIME:
            t, dd, bs = obj_size(os.path.join(OUT, b, o), b)
            say("   %-8s %-12s %8d %6d %6d" % (b, o, t, dd, bs))
    say("   linked test program after --gc-sections (flash = text+ro+data, RAM = data+bss):")
    for b in BUILDS:
        c = map_contrib(os.path.join(OUT, b, "test.elf.map"))
        say("   %s:" % b)
        tot = [0, 0, 0]
        for k in sorted(c, key=lambda k: -c[k][0]):
            t = c[k]
            tot = [x + y for x, y in zip(tot, t)]
            if t[0] + t[1] + t[2] >= 16:
                say("     %-22s flash %6d  RAM %7d" % (k, t[0] + t[1], t[1] + t[2]))
        core = [c.get(k, [0, 0, 0]) for k in ("scene.o",) + RUNTIME + ("libm",)]
        fl = sum(x[0] + x[1] for x in core)
        say(
            "     %-22s flash %6d  (+ libgcc %d: soft double, and the test's printing)"
            % ("scene+runtime+libm", fl, sum(c.get("libgcc.a", [0, 0])[:2]))
        )
        say(
            "     %-22s flash %6d  RAM %7d (RAM: static knot buffers of the test)"
            % ("total", tot[0] + tot[1], tot[1] + tot[2])
        )

    say("   firmware example embedded/fw_example.c (float scene + float runtime, no stdio; M4F):")
    for o in ("O2", "Os"):
        c = map_contrib(os.path.join(OUT, "fw_" + o, "fw.elf.map"))
        core = sum(c.get(k, [0, 0, 0])[0] + c.get(k, [0, 0, 0])[1] for k in ("scene.o",) + RUNTIME + ("libm",))
        tot = sum(v[0] + v[1] for v in c.values())
        say(
            "     -%s: scene %d + cone library %d + integrator %d + libm %d = %d bytes of flash for bounds + "
            "integrator (aim < 16384: %s); whole image %d (libgcc %d, crt0/libc %d)"
            % (
                o,
                sum(c.get("scene.o", [0, 0])[:2]),
                sum(sum(c.get(k, [0, 0])[:2]) for k in CONE),
                sum(sum(c.get(k, [0, 0])[:2]) for k in RUNTIME if k not in CONE),
                sum(c.get("libm", [0, 0])[:2]),
                core,
                "ok" if core < 16384 else "over",
                tot,
                sum(c.get("libgcc.a", [0, 0])[:2]),
                sum(c.get("libc", [0, 0])[:2]) + sum(c.get("crt0", [0, 0])[:2]),
            )
        )
    say("")
    say("== Worst-case stack per public function (bytes; static call graph, deepest chain)")
    pubs_f32 = [
        "paper_pr_f32_bounds",
        "paper_pr_f32_controls",
        "paper_pr_f32_path",
        "paper_pr_f32_case",
        "paper_pr_f32_range",
        "cc_plan",
        "cc_integrate",
        "cc_config_default",
    ]
    for b in BUILDS:
        pubs = pubs_f32 if ("f32" in b or "mix" in b) else [p.replace("paper_pr_f32", "paper_pr") for p in pubs_f32]
        rep = stack_report(b, pubs)
        qrc, C, S, R = qemu_run(b)
        say("   %s:" % b)
        for p, (v, ch) in rep.items():
            say("     %-24s %5d   %s" % (p, v, " > ".join(ch[:8]) + (" ..." if len(ch) > 8 else "")))
        if S:
            say(
                "     measured in QEMU (painted): bounds %d, cc_plan (incl. callback) %s"
                % (S.get("bounds", -1), ", ".join("%s %d" % (k, v) for k, v in S.items() if k != "bounds"))
            )
        globals().setdefault("QEMU", {})[b] = (qrc, C, S, R)
    for o in ("O2", "Os"):
        rep = stack_report(
            "fw_" + o,
            ["main", "paper_pr_f32_bounds_cached", "cc_plan", "cc_eval", "paper_pr_f32_controls"],
            cis=["fw_example.ci", "scene.ci"] + [o.replace(".o", ".ci") for o in RUNTIME],
            elf="fw.elf",
            cb="fw_bounds",
        )
        say("   firmware example -%s:" % o)
        for p, (v, ch) in rep.items():
            say("     %-24s %5d   %s" % (p, v, " > ".join(ch[:6]) + (" ..." if len(ch) > 6 else "")))

    say("")
    say("== Heap")
    r = run(["make", "-s", "-f", "embedded/embedded.mk", "nomalloc-check"])
    say("   " + (r.stdout.strip() or r.stderr.strip()))
    bad = []
    for b in BUILDS:
        for o in MODULES:
            u = run([tool(b, "nm"), "-u", os.path.join(OUT, b, o)]).stdout.split()
            bad += [(b, o, s) for s in u if s in ("malloc", "calloc", "realloc", "free")]
    say(
        "   every test program links with --wrap=malloc,calloc,realloc,free; allocator references "
        "in the modules: %s" % (bad or "none")
    )

    say("")
    say("== Instructions (QEMU -icount: SysTick on the Cortex-M, minstret on RISC-V; calibration in parentheses)")
    for b in BUILDS:
        qrc, C, S, R = globals()["QEMU"][b]
        ipt = C["calib"][1] / C["calib"][0]
        say("   %s (exit %d; %.4f instructions per tick):" % (b, qrc, ipt))
        for m in (0, 1):
            t, n = C["bounds_%d" % m][0], C["bounds_%d" % m][1]
            say("     bounds, mode %d: %8.0f instructions per call (mean of %d)" % (m, t * ipt / n, n))
        for m in (0, 1):
            if "bounds_prepared_%d" % m in C:
                tp, n = C["bounds_prepared_%d" % m]
                tc = C["bounds_cached_%d" % m][0]
                say(
                    "     bounds_prepared, mode %d: %8.0f; bounds_cached: %8.0f instructions per call (mean of %d)"
                    % (m, tp * ipt / n, tc * ipt / n, n)
                )
        t, steps, calls, st = C["integrate"]
        per_call = C["bounds_0"][0] * ipt / C["bounds_0"][1]
        say(
            "     integrator step (RK4, policy max, fig3): %8.0f instructions per step incl. %.1f bounds "
            "calls; %.0f without them" % (t * ipt / steps, calls / steps, (t * ipt - calls * per_call) / steps)
        )
        for k, v in C.items():
            if k.startswith("plan_"):
                rr = R.get(tuple(int(x) for x in k.split("_")[1:]), {})
                say(
                    "     cc_plan %s: %.3g instructions, %d bounds calls, status %s%s"
                    % (k[5:], v[0] * ipt, v[1], rr.get("st"), " (over the call budget)" if rr.get("over") else "")
                )

    say("")
    say("== Host (x86-64, callgrind Ir, GLIBC_TUNABLES=glibc.cpu.hwcaps=-FMA,-AVX2)")
    for hb in ("host_f64", "host_f32"):
        n = 2000
        ir = callgrind(hb, "paper_pr_f32_bounds" if hb == "host_f32" else "paper_pr_bounds", ["bench", str(n)])
        irs = callgrind(hb, "cc_integrate", ["bench_step", "200"])
        if ir is None:
            say("   valgrind missing")
            break
        say(
            "   %s: bounds %.0f Ir per call; integrator step %.0f Ir per step (incl. 5 bounds calls)"
            % (hb, ir / n, (irs or 0) / 200)
        )
    os.makedirs(OUT, exist_ok=True)
    open(os.path.join(OUT, "figures.txt"), "w").write("\n".join(LINES) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
