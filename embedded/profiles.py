"""Flash and stack of the firmware profiles (docs/embedded.md, "Firmware profiles").

Reads what `make -f embedded/embedded.mk profiles` leaves in build/embedded/prof_*/:
the linker map of each profile's test program (after --gc-sections) and its QEMU
output (the painted stacks, `S name bytes`).  Flash counts what the scene, the
runtime and libm put in the image (the library objects lib_*.o, or their LTO
partitions, and libc.a's libm_* members), per section (code, constants,
initialised data); not the test program, its printing, libc or crt0.

    .venv/bin/python embedded/profiles.py        # the table (also build/embedded/profiles.txt)

tests/test_embedded.py reads the same figures (sizes(), stacks()) for its budget test.
"""

import os
import re
import struct
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
OUT = os.path.join(ROOT, "build", "embedded")
PROFILES = ("full", "track", "plan")
# the budgets of the firmware profiles (docs/embedded.md): flash of scene + runtime + libm, painted stack (bytes)
FLASH_LIMIT = {"track": 16 * 1024, "plan": 32 * 1024}
STACK_LIMIT = {"track": ("track_tick", "resample", "bounds"), "plan": ("plan_0", "plan_1")}
STACK_BYTES = {"track": 1024, "plan": 2048}
KIND = {".text": "code", ".rodata": "const", ".data": "data", ".ARM.exidx": "code", ".ARM.extab": "code"}
FLASH_OUT = (".init", ".text", ".data", ".ARM.exidx", ".ARM.extab", ".rodata")


def _group(src):
    """'lib' (scene + runtime), 'libm', or None (the test program, libc, crt0, libgcc)"""
    base = os.path.basename(src)
    if base.startswith("lib_") and base.endswith(".o") or ".ltrans" in base:
        return "lib"
    m = re.match(r".*/libc\.a\((.*)\)$", src)
    if m and m.group(1).startswith("libm_"):
        return "libm"
    return None


def sizes(profile, out=OUT, replan=True):
    """{'lib': {'code': n, 'const': n, 'data': n}, 'libm': {...}} from prof_<profile>/test.elf.map
    (replan False: test_norp.elf.map, the same program without its call of cc_replan)"""
    return map_sizes(os.path.join(out, "prof_" + profile, "test.elf.map" if replan else "test_norp.elf.map"))


def map_sizes(path, lib=None):
    """sizes() of any linker map; lib(path of an input file) -> True for the scene's and the
    runtime's objects (default: lib_*.o and LTO partitions, as embedded.mk names them)"""
    txt = open(path).read()
    txt = txt[txt.index("Linker script and memory map") :]
    res = {"lib": {"code": 0, "const": 0, "data": 0}, "libm": {"code": 0, "const": 0, "data": 0}}
    out_sec, pend = None, None
    for line in txt.splitlines():
        m = re.match(r"^(\.\S+|/DISCARD/)", line)
        if m:
            out_sec, pend = m.group(1), None
            continue
        m = re.match(r"^ (\.\S+)\s*$", line)
        if m:
            pend = m.group(1)
            continue
        m = re.match(r"^ (\.\S+)?\s+0x([0-9a-f]+)\s+0x([0-9a-f]+)\s+(\S+)\s*$", line)
        sec = (m.group(1) or pend) if m else None
        pend = None
        if not m or sec is None or out_sec not in FLASH_OUT:
            continue
        g = _group(m.group(4)) if lib is None else ("lib" if lib(m.group(4)) else _group(m.group(4)))
        kind = next((v for k, v in KIND.items() if sec == k or sec.startswith(k + ".")), None)
        if g and kind:
            res[g][kind] += int(m.group(3), 16)
    return res


def flash(profile, out=OUT, replan=True):
    """bytes of flash of scene + runtime + libm (replan False: without cc_replan)"""
    s = sizes(profile, out, replan)
    return sum(s["lib"].values()) + sum(s["libm"].values())


def stacks(profile, out=OUT):
    """{name: painted bytes} from prof_<profile>/qemu.out"""
    with open(os.path.join(out, "prof_" + profile, "qemu.out")) as f:
        return stacks_in(f.read())


def stacks_in(text):
    """{name: painted bytes} of a profile_test run's output (its S records)"""
    res = {}
    for line in text.splitlines():
        f = line.split()
        if len(f) == 3 and f[0] == "S":
            res[f[1]] = int(f[2])
    return res


def records(text):
    """A profile_test run's records but I (which profile) and S (stack, which the build moves):
    {(kind, key...): line}, key = the record's integer fields before its first real"""
    res = {}
    for line in text.splitlines():
        f = line.split()
        if not f or f[0] in ("I", "S"):
            continue
        key = tuple(f[: {"P": 3, "E": 2, "M": 4, "T": 2, "R": 2, "W": 2}.get(f[0], 1)])
        res[key] = line
    return res


def _hexd(h):
    return struct.unpack(">d", bytes.fromhex(h))[0]


def _differ(a, b, rtol):
    """two records' lines differ: any field to the bit (rtol 0), or an integer field, or a real
    (16 hex digits) by more than rtol max(1, |value|)"""
    if a == b:
        return False
    if a is None or b is None or rtol == 0:
        return True
    fa, fb = a.split(), b.split()
    if len(fa) != len(fb):
        return True
    for x, y in zip(fa, fb):
        if x == y:
            continue
        if len(x) != 16 or len(y) != 16:
            return True
        u, v = _hexd(x), _hexd(y)
        if not abs(u - v) <= rtol * max(1.0, abs(u)):
            return True
    return False


def mismatches(full, prof, profile, rtol=0.0):
    """What a profile's run gives differently from the full build's (text of the two runs):
    [] when every record is the same (to the bit with rtol 0; with rtol, its statuses, counts
    and flags to the bit and its reals within rtol max(1, |full's value|)), except what the
    profile leaves out: the track profile has no plans (R) and its consistent-mode bounds
    (P 1 ...) are BAD_ARG (6) with no interval"""
    a, b = records(full), records(prof)
    bad = []
    for k in sorted(set(a) | set(b)):
        if profile == "track" and k[0] in ("R", "W"):
            if k in b:
                bad.append(("a plan in the track profile", b[k]))
            continue
        if profile == "track" and k[:2] == ("P", "1"):
            f = b.get(k, "").split()
            if len(f) < 5 or f[3:5] != ["6", "0"]:
                bad.append(("consistent mode not BAD_ARG", b.get(k)))
            continue
        if _differ(a.get(k), b.get(k), rtol):
            bad.append((a.get(k), b.get(k)))
    return bad


def worst_rtol(full, prof):
    """the largest |profile - full| / max(1, |full|) over the reals of the records both runs have"""
    a, b = records(full), records(prof)
    w = 0.0
    for k in set(a) & set(b):
        for x, y in zip(a[k].split(), b[k].split()):
            if x != y and len(x) == len(y) == 16:
                u = _hexd(x)
                w = max(w, abs(u - _hexd(y)) / max(1.0, abs(u)))
    return w


def report(out=OUT):
    lines = [
        "== Firmware profiles (M4F, float; embedded/profile_test.c; flash of scene + runtime + libm "
        "after --gc-sections, bytes; stack painted under QEMU, bytes)",
        "   %-6s %6s %6s %6s %6s %6s %7s %7s   %s"
        % ("", "code", "const", "data", "libm", "flash", "limit", "", "painted stack"),
    ]
    for p in PROFILES:
        s, st = sizes(p, out), stacks(p, out)
        fl = flash(p, out)
        lim = FLASH_LIMIT.get(p)
        slim = STACK_BYTES.get(p)
        worst = max((st[k] for k in STACK_LIMIT.get(p, ()) if k in st), default=None)
        lines.append(
            "   %-6s %6d %6d %6d %6d %6d %7s %7s   %s%s"
            % (
                p,
                s["lib"]["code"],
                s["lib"]["const"],
                s["lib"]["data"],
                sum(s["libm"].values()),
                fl,
                lim or "-",
                ("ok" if fl <= lim else "OVER") if lim else "",
                ", ".join("%s %d" % kv for kv in st.items()),
                ("  (limit %d: %s)" % (slim, "ok" if worst is not None and worst <= slim else "OVER")) if slim else "",
            )
        )
        if "replan_1" in st:
            fn = flash(p, out, replan=False)
            lines.append(
                "   %-6s without cc_replan: flash %d%s"
                % ("", fn, (" (limit %d: %s)" % (lim, "ok" if fn <= lim else "OVER")) if lim else "")
            )
    return lines


def main():
    try:
        lines = report()
    except (OSError, ValueError) as e:
        print("profiles.py: %s (run `make -f embedded/embedded.mk profiles` first)" % e)
        return 1
    print("\n".join(lines))
    with open(os.path.join(OUT, "profiles.txt"), "w") as f:
        f.write("\n".join(lines) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
