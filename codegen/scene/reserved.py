"""The names a scene's parameters, joints and scene name cannot take because they are
macros in some real build, measured rather than hand-listed.

The generator reads the measured set from the package's data file reserved_names.txt
(`names()`); it never runs a compiler. The rest of this module measures that set on a
machine with the compilers, and tests/test_reserved_names.py checks that the checked-in
file holds every name measured here:

    python -m contactgen.scene.reserved --write     # add the names measured here to codegen/scene/reserved_names.txt
    python -m contactgen.scene.reserved --write --exact   # only the names measured here

A measurement preprocesses one translation unit (`-dM -E`: every macro name) that
includes every system header the generated code, the runtime, the Python API's build
and the examples include, the runtime's headers and a generated scene's header, with
gcc and clang in their default mode and -std=c99, gnu99 and c11, each with no feature
macro, -D_GNU_SOURCE, -D_XOPEN_SOURCE=700 and -D_DEFAULT_SOURCE; with arm-none-eabi-gcc
and picolibc, newlib (nosys.specs) and newlib-nano (nano.specs); with
riscv64-unknown-elf-gcc and picolibc when installed; the predefined macros of clang for
other targets (OTHER_TARGETS: i386, mips, sparc, ...); and the macros of the API's
codegen/vec.c as the API compiles it, and the type names cffi's parser knows (the API's
cdef: a field named size_t or FILE breaks it). A compiler that is not installed is skipped.
"""

import functools
import re
import shutil
import subprocess
import sys
import tempfile
from importlib import resources as _ir
from pathlib import Path

DATA = "reserved_names.txt"
ROOT = Path(__file__).resolve().parents[2]  # the repository (measuring needs its tree)

# every system header of runtime/, templates/, codegen/vec.c, examples/, embedded/, fuzz/, bench/
SYSTEM_HEADERS = ("math.h", "float.h", "stddef.h", "stdint.h", "string.h", "stdio.h", "stdlib.h", "time.h")
# and the other C99 headers a controller's file is likely to include next to a scene's header
# (their macros: errno, EDOM, bool, complex, I, CHAR_BIT, PRId64, va_arg, ...)
OTHER_HEADERS = (
    "assert.h",
    "complex.h",
    "ctype.h",
    "errno.h",
    "fenv.h",
    "inttypes.h",
    "iso646.h",
    "limits.h",
    "stdarg.h",
    "stdbool.h",
)
STDS = ("", "-std=c99", "-std=gnu99", "-std=c11")
FEATURES = ("", "-D_GNU_SOURCE", "-D_XOPEN_SOURCE=700", "-D_DEFAULT_SOURCE")
M4F = ["-mcpu=cortex-m4", "-mthumb", "-mfloat-abi=hard", "-mfpu=fpv4-sp-d16"]
CROSS = (
    ("arm-none-eabi-gcc", M4F + ["--specs=picolibc.specs"], "picolibc"),
    ("arm-none-eabi-gcc", M4F + ["--specs=nosys.specs"], "newlib"),
    ("arm-none-eabi-gcc", M4F + ["--specs=nano.specs"], "newlib-nano"),
    ("riscv64-unknown-elf-gcc", ["-march=rv32imafc", "-mabi=ilp32f", "--specs=picolibc.specs"], "picolibc"),
)
# other targets' predefined macros (no headers: clang preprocesses for any target), e.g. i386, mips, sun
OTHER_TARGETS = (
    "i386-linux-gnu",
    "aarch64-linux-gnu",
    "arm-linux-gnueabihf",
    "riscv64-linux-gnu",
    "mips-linux-gnu",
    "powerpc64le-linux-gnu",
    "sparc-sun-solaris2.11",
    "x86_64-apple-darwin",
    "x86_64-w64-windows-gnu",
    "x86_64-pc-windows-msvc",
    "riscv32-unknown-elf",
    "avr",
    "msp430",
    "wasm32",
)
SCENE = "paper_pr"  # the generated scene whose header stands for every scene's (its own names: its prefix)
_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]*")


@functools.lru_cache(maxsize=1)
def table():
    """The checked-in measured names: {name: where it was first measured}."""
    text = (_ir.files(__package__) / DATA).read_text(encoding="utf-8")
    rows = (ln.split(" ", 1) for ln in text.splitlines() if ln.strip() and not ln.startswith("#"))
    return {r[0]: (r[1] if len(r) > 1 else "measured") for r in rows}


@functools.lru_cache(maxsize=1)
def names():
    """The checked-in measured set (a frozenset of identifiers)."""
    return frozenset(table())


# -- measuring (compilers needed) ------------------------------------------------------


def configurations():
    """[(label, argv prefix)] of every configuration measured, and [(label, why)] skipped."""
    confs, skipped = [], []
    for cc in ("gcc", "clang"):
        if shutil.which(cc) is None:
            skipped.append((cc, "not installed"))
            continue
        confs += [
            (" ".join(x for x in (cc, std, feat) if x), [cc] + [x for x in (std, feat) if x])
            for std in STDS
            for feat in FEATURES
        ]
    for cc, flags, libc in CROSS:
        label = f"{cc} {libc}"
        if shutil.which(cc) is None:
            skipped.append((label, f"{cc} not installed"))
            continue
        probe = subprocess.run(
            [cc] + flags + ["-x", "c", "-E", "-o", "/dev/null", "-"],
            input="#include <math.h>\n",
            capture_output=True,
            text=True,
        )
        if probe.returncode != 0:
            skipped.append((label, f"its C library is not installed ({probe.stderr.strip().splitlines()[-1:]})"))
            continue
        confs.append((label, [cc] + flags))
    return confs, skipped


def include_dirs(root=ROOT):
    gen = root / "generated"
    return [root / "runtime", gen / SCENE, gen / f"{SCENE}_f32"]


def header_text(project=True):
    """The translation unit's includes: the system headers, then the project's headers."""
    lines = [f"#include <{h}>" for h in SYSTEM_HEADERS + OTHER_HEADERS]
    if project:
        # the runtime's private headers (cc_*_int.h) are included by its own .c files only
        rt = sorted(p.name for p in (ROOT / "runtime").glob("cc_*.h") if not p.name.endswith("_int.h"))
        lines += [f'#include "{h}"' for h in rt] + [f'#include "{SCENE}.h"', f'#include "{SCENE}_f32.h"']
    return "\n".join(lines) + "\n"


def macros(argv, source, extra=()):
    """The macro names (-dM -E) of source compiled with argv (a list: compiler and flags)."""
    cmd = list(argv) + [f"-I{d}" for d in include_dirs()] + list(extra) + ["-dM", "-E", str(source)]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed:\n{r.stderr}")
    return {m.group(1) for m in re.finditer(r"^#define (\w+)", r.stdout, re.M)}


def vec_macros(argv):
    """codegen/vec.c's macros as the API compiles it (the scene's header forced in, its -D's)."""
    h = ROOT / "generated" / SCENE / f"{SCENE}.h"
    defs = [f"-DCG_P={SCENE}", f"-DCG_PU={SCENE.upper()}", "-DCG_REAL=double"]
    return macros(argv, ROOT / "codegen" / "vec.c", ["-include", str(h)] + defs)


def cffi_types():
    """The type names cffi's parser knows without a declaration (FILE, size_t, ...): a struct field
    of such a name makes pycparser refuse every later use of the type in the API's cdef."""
    from cffi import commontypes

    return {n for n in commontypes.COMMON_TYPES if _NAME.fullmatch(n)}


def keep(name):
    """A measured name the data file lists: an identifier NAME_RE accepts that no rule of
    codegen/scene/names.py already refuses by its form (a double underscore; the scene's prefix)."""
    return (
        _NAME.fullmatch(name) is not None
        and "__" not in name
        and not name.upper().startswith(SCENE.upper() + "_")
        and name.upper() != SCENE.upper()
    )


def measure():
    """({name: where it was first measured}, {configuration: its macro names}, [(label, why)] skipped).
    `where` reads after "it is a macro ...": "predefined by gcc -std=gnu99", "of the C library's
    headers with gcc -D_GNU_SOURCE", "of contactgen's headers", "of codegen/vec.c (the API's build)"."""
    confs, skipped = configurations()
    per, where = {}, {}

    def add(label, found, how):
        per[label] = found
        for n in sorted(found):
            if keep(n) and n not in where:
                where[n] = how

    with tempfile.TemporaryDirectory(prefix="contactgen-reserved-") as tmp:
        empty, system, tu = Path(tmp) / "empty.c", Path(tmp) / "system.c", Path(tmp) / "all_headers.c"
        empty.write_text("")
        system.write_text(header_text(project=False))
        tu.write_text(header_text())
        for label, argv in confs:
            add(label + " (predefined)", macros(argv, empty), f"predefined by {label}")
            add(label + " (C library)", macros(argv, system), f"of the C library's headers with {label}")
        for label, argv in confs:
            add(label, macros(argv, tu), "of contactgen's headers (runtime/cc_*.h, a generated header)")
            if label in ("gcc", "arm-none-eabi-gcc picolibc"):  # the float build's names too
                add(label + " -DCC_SINGLE", macros(argv, tu, ["-DCC_SINGLE"]), "of contactgen's float build")
        if shutil.which("clang"):
            for t in OTHER_TARGETS:
                add(f"clang --target={t}", macros(["clang", f"--target={t}"], empty), f"predefined by clang for {t}")
        add("cffi", cffi_types(), "of cffi's parser (a type name there: the Python API's build)")
        if confs:
            add("codegen/vec.c", vec_macros(confs[0][1] + ["-std=c99"]), "of codegen/vec.c (the Python API's build)")
    return where, per, skipped


def render(where):
    head = [
        "# Macro names measured by codegen/scene/reserved.py (python -m contactgen.scene.reserved --write),",
        "# each with where it was first measured: every macro of the system headers and of",
        "# contactgen's own C in every build measured. A parameter, joint or scene cannot take",
        "# one of these names (codegen/scene/names.py).",
    ]
    return "\n".join(head + [f"{n} {where[n]}" for n in sorted(where)]) + "\n"


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    where, per, skipped = measure()
    for label, why in skipped:
        print(f"skipped {label}: {why}", file=sys.stderr)
    print(f"{len(where)} names from {len(per)} configurations", file=sys.stderr)
    if "--write" in argv:  # adds what is new; --exact drops what this machine does not measure
        out = Path(__file__).parent / DATA
        old = {} if "--exact" in argv or not out.exists() else dict(table())
        out.write_text(render({**where, **old}))
        print(f"wrote {out}", file=sys.stderr)
    else:
        sys.stdout.write(render(where))
    return 0


if __name__ == "__main__":
    sys.exit(main())
