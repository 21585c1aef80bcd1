"""The embedded targets as the Python side (tests/test_embedded.py,
bench/bench_embedded.py) runs them: QEMU machine, QEMU binary and binutils
prefix per target.  embedded/embedded.mk holds the same machines (QM_*) for
its own qemu-run; keep the two in step."""

import os
import shutil
import subprocess

MACHINE = {
    "m4f": ["-M", "mps2-an386", "-cpu", "cortex-m4"],
    "m33": ["-M", "mps2-an505", "-cpu", "cortex-m33"],
    "rv32": ["-M", "virt", "-cpu", "rv32", "-bios", "none"],
}
QEMU = {"m4f": "qemu-system-arm", "m33": "qemu-system-arm", "rv32": "qemu-system-riscv32"}
TOOL_PREFIX = {"m4f": "arm-none-eabi-", "m33": "arm-none-eabi-", "rv32": "riscv64-unknown-elf-"}
SEMIHOST = [
    "-display",
    "none",
    "-monitor",
    "none",
    "-serial",
    "none",
    "-chardev",
    "stdio,id=sh0",
    "-semihosting-config",
    "enable=on,target=native,chardev=sh0",
]


# the Cortex-M4F build of a bench or test program: the core, and the link with picolibc's semihosting
# crt0 into QEMU's memory map; NO_HEAP turns any call of the allocator into a link error
M4F_MCU = ["-mcpu=cortex-m4", "-mthumb", "-mfloat-abi=hard", "-mfpu=fpv4-sp-d16"]
M4F_LINK = [
    "-ffunction-sections",
    "-fdata-sections",
    "--specs=picolibc.specs",
    "--oslib=semihost",
    "--crt0=semihost",
    "-Wl,--defsym=__flash=0x00000000",
    "-Wl,--defsym=__flash_size=0x400000",
    "-Wl,--defsym=__ram=0x20000000",
    "-Wl,--defsym=__ram_size=0x400000",
    "-Wl,--gc-sections",
]
NO_HEAP = ["-Wl,--wrap=malloc,--wrap=calloc,--wrap=realloc,--wrap=free"]


def target(build):
    """'m4f_f32' -> 'm4f'; the firmware builds (fw_O2, fw_Os) are M4F"""
    t = build.split("_")[0]
    return t if t in MACHINE else "m4f"


def tool(build, name):
    """binutils of the build's target: tool('rv32_f32', 'nm')"""
    return TOOL_PREFIX[target(build)] + name


def qemu_cmd(build, elf, timeout=120, icount=5):
    """The QEMU command that runs elf (semihosting, output on stdio, exit
    status = main's), with instruction counting (-icount shift)."""
    t = target(build)
    return (
        ["timeout", "-k", "2", str(timeout), QEMU[t]]
        + MACHINE[t]
        + SEMIHOST
        + ["-icount", "shift=%d" % icount, "-kernel", elf]
    )


def rv_ok():
    """compiler, picolibc and QEMU for RISC-V, as embedded/embedded.mk checks"""
    if not (shutil.which("riscv64-unknown-elf-gcc") and shutil.which("qemu-system-riscv32")):
        return False
    r = subprocess.run(
        [
            "riscv64-unknown-elf-gcc",
            "-march=rv32imafc",
            "-mabi=ilp32f",
            "--specs=picolibc.specs",
            "-x",
            "c",
            "-c",
            "-o",
            os.devnull,
            "-",
        ],
        input="int x;",
        capture_output=True,
        text=True,
    )
    return r.returncode == 0


def arm_missing(extra=()):
    """What the Cortex-M builds lack here: missing commands, and picolibc for arm-none-eabi."""
    miss = [t for t in ("arm-none-eabi-gcc",) + tuple(extra) if not shutil.which(t)]
    if "arm-none-eabi-gcc" not in miss:
        r = subprocess.run(
            ["arm-none-eabi-gcc", "--specs=picolibc.specs", "-print-file-name=picolibc.specs"],
            capture_output=True,
            text=True,
        )
        if r.returncode != 0:
            miss.append("picolibc-arm-none-eabi")
    return miss
