"""Hardening: the generated C fuzzed under AddressSanitizer and UndefinedBehaviorSanitizer
(libFuzzer, fuzz/fuzz_scene.c), valgrind memcheck on the host programs, cppcheck on
generated/ and runtime/. A short fuzz run is here; `make fuzz-long` runs the long one."""

import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
RUNTIME_SRC = [str(p.relative_to(ROOT)) for p in sorted((ROOT / "runtime").glob("cc_*.c"))]  # every scene links these
SCENES = sorted(p.name for p in (ROOT / "generated").iterdir() if (p / f"{p.name}.c").exists())
BUILD = ROOT / "build" / "fuzz"
# every runtime/cc_*.c, relative to ROOT (a new runtime file needs no edit here)
RUNTIME_SRC = sorted(str(p.relative_to(ROOT)) for p in (ROOT / "runtime").glob("cc_*.c"))


def _libfuzzer_ok(tmp_path):
    if shutil.which("clang") is None:
        return False
    src = tmp_path / "probe.c"
    src.write_text(
        "#include <stdint.h>\n#include <stddef.h>\n"
        "int LLVMFuzzerTestOneInput(const uint8_t *d, size_t n) { (void)d; (void)n; return 0; }\n"
    )
    r = subprocess.run(["clang", "-fsanitize=fuzzer", str(src), "-o", str(tmp_path / "probe")], capture_output=True)
    return r.returncode == 0


def build_fuzzer(scene):
    BUILD.mkdir(parents=True, exist_ok=True)
    exe = BUILD / f"fuzz_{scene}"
    r = subprocess.run(
        [
            "clang",
            "-g",
            "-O1",
            "-Wall",
            "-Wextra",
            "-Werror",
            "-fsanitize=fuzzer,address,undefined",
            "-fno-sanitize-recover=all",
            f"-DSCENE={scene}",
            f"-DSCENE_UPPER={scene.upper()}",
            f"-DSCENE_REAL={'float' if scene.endswith('_f32') else 'double'}",
            "-include",
            f"generated/{scene}/{scene}.h",
            "-Iruntime",
            "fuzz/fuzz_scene.c",
            f"generated/{scene}/{scene}.c",
        ]
        + RUNTIME_SRC
        + ["-lm", "-o", str(exe)],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stderr
    return exe


@pytest.mark.parametrize("scene", SCENES)
def test_fuzzing_the_generated_c_finds_no_crash_no_ub_no_silent_nan(scene, tmp_path):
    if not _libfuzzer_ok(tmp_path):
        pytest.skip("clang with libFuzzer not installed (apt-get install clang libclang-rt-14-dev)")
    exe = build_fuzzer(scene)
    r = subprocess.run(
        [str(exe), "-runs=40000", "-seed=12345", f"-artifact_prefix={tmp_path}/"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    tail = "\n".join(r.stderr.splitlines()[-15:])
    assert r.returncode == 0, f"{scene}: the fuzzer found a failing input:\n{tail}"
    assert "Done 40000 runs" in r.stderr, tail


@pytest.mark.parametrize("precision", ["f64", "f32"])
def test_fuzzing_the_integrator_finds_no_crash_no_ub_no_garbage(precision, tmp_path):
    """cc_plan / cc_integrate / cc_eval / cc_resample on the paper scene with fuzzed
    parameters, states and steps, and with a callback that returns malformed data;
    the double runtime with the double scene, and the float runtime (-DCC_SINGLE)
    with the float scene."""
    if not _libfuzzer_ok(tmp_path):
        pytest.skip("clang with libFuzzer not installed (apt-get install clang libclang-rt-14-dev)")
    BUILD.mkdir(parents=True, exist_ok=True)
    if precision == "f32":
        exe, scene, extra = BUILD / "fuzz_runtime_f32", "paper_pr_f32", ["-DFUZZ_F32", "-DCC_SINGLE"]
    else:
        exe, scene, extra = BUILD / "fuzz_runtime", "paper_pr", []
    r = subprocess.run(
        [
            "clang",
            "-g",
            "-O1",
            "-Wall",
            "-Wextra",
            "-Werror",
            "-fsanitize=fuzzer,address,undefined",
            "-fno-sanitize-recover=all",
        ]
        + extra
        + ["-Iruntime", f"-Igenerated/{scene}", "fuzz/fuzz_runtime.c"]
        + RUNTIME_SRC
        + [f"generated/{scene}/{scene}.c", "-lm", "-o", str(exe)],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stderr
    runs = 600 if precision == "f64" else 3000
    r = subprocess.run(
        [str(exe), f"-runs={runs}", "-seed=7", f"-artifact_prefix={tmp_path}/"],
        capture_output=True,
        text=True,
        timeout=600,
    )
    tail = "\n".join(r.stderr.splitlines()[-15:])
    assert r.returncode == 0, f"the fuzzer found a failing input:\n{tail}"
    assert f"Done {runs} runs" in r.stderr, tail


PLAN_DRIVER = r"""
#include <stdio.h>
#include "cc_phase.h"
#include "paper_pr.h"
typedef struct { const paper_pr_params *p; int mode; } ctx_t;
static int cb(const void *c, double s, double sd, double lohi[][2], int *n)
{
    const ctx_t *x = (const ctx_t *)c; paper_pr_interval iv[3]; int i, st = paper_pr_bounds(x->p, x->mode, s, sd, iv, n);
    for (i = 0; st == 0 && i < *n; ++i) { lohi[i][0] = iv[i].lo; lohi[i][1] = iv[i].hi; }
    return st;
}
static int ctl(const void *c, double s, double sd, double sdd, int nq_r, double *q, double *dq, double *ddq)
{
    if (nq_r != PAPER_PR_NQ_R) return 6;
    return paper_pr_controls(((const ctx_t *)c)->p, s, sd, sdd, q, dq, ddq);
}
static cc_knot traj[20000], work[40000], smp[4000];
static double q[8000], dq[8000], ddq[8000];
int main(void)
{
    paper_pr_params p; double a[2], b[2], s0, s1; cc_config cfg; cc_result res; ctx_t c; int ns = 0, st;
    paper_pr_case(1, &p, a, b); paper_pr_range(&p, &s0, &s1);
    cc_config_default(&cfg, s0, s1, 5e-3);
    c.p = &p; c.mode = 0;
    st = cc_plan(&cfg, cb, &c, a[0], a[1], b[0], b[1], traj, 20000, work, 40000, &res);
    if (st == 0) st = cc_resample(traj, res.n_knots, 1e-2, ctl, &c, PAPER_PR_NQ_R, smp, q, dq, ddq, 4000, &ns);
    printf("%d %d %d\n", st, res.n_knots, ns);
    return st;
}
"""


def test_valgrind_memcheck_is_clean_on_the_integrator(tmp_path):
    """Fig 4 (retreat, braking, forward, resampling with controls) under memcheck."""
    if shutil.which("valgrind") is None:
        pytest.skip("valgrind not installed (apt-get install valgrind)")
    (tmp_path / "plan.c").write_text(PLAN_DRIVER)
    exe = tmp_path / "plan"
    subprocess.run(
        ["gcc", "-std=c99", "-O1", "-g", "-Iruntime", "-Igenerated/paper_pr", str(tmp_path / "plan.c")]
        + RUNTIME_SRC
        + ["generated/paper_pr/paper_pr.c", "-lm", "-o", str(exe)],
        cwd=ROOT,
        check=True,
    )
    r = subprocess.run(
        ["valgrind", "--error-exitcode=99", "--leak-check=full", "-q", str(exe)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert r.returncode == 0, f"status/knots/samples {r.stdout}\n{r.stderr[-3000:]}"


@pytest.mark.parametrize(
    "build,args",
    [
        ("host_f32", ["0", "0"]),
        ("host_mix", ["0", "0"]),
        ("host_f64", ["0", "0"]),
        ("host_f64", ["0", "1"]),
        ("host_f32", ["0", "5"]),
    ],
    ids=["f32-bounds", "mix-bounds", "f64-bounds", "f64-fig3-plan", "f32-fig3-fig4-plans"],
)
def test_valgrind_memcheck_is_clean_on_the_embedded_host_test_programs(build, args):
    """The host builds of embedded/qemu_test.c: the 160 bound points (and a plan)."""
    if shutil.which("valgrind") is None:
        pytest.skip("valgrind not installed (apt-get install valgrind)")
    exe = ROOT / "build" / "embedded" / build / "test"
    r = subprocess.run(
        ["make", "-s", "-f", "embedded/embedded.mk", str(exe.relative_to(ROOT))],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stderr
    r = subprocess.run(
        ["valgrind", "--error-exitcode=99", "--leak-check=full", "-q", str(exe)] + args,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert r.returncode == 0, r.stderr[-3000:]


def test_cppcheck_is_clean_on_generated_and_runtime():
    if shutil.which("cppcheck") is None:
        pytest.skip("cppcheck not installed (apt-get install cppcheck)")
    for target, checks in (
        ("generated", "warning,style,portability,performance"),
        ("runtime", "warning,portability,performance"),
    ):
        r = subprocess.run(
            ["cppcheck", f"--enable={checks}", "--std=c99", "--error-exitcode=1", "-q", target],
            cwd=ROOT,
            capture_output=True,
            text=True,
        )
        assert r.returncode == 0, f"cppcheck on {target}/:\n{r.stderr}"


def test_valgrind_memcheck_is_clean_on_the_paper_demo(tmp_path):
    if shutil.which("valgrind") is None:
        pytest.skip("valgrind not installed (apt-get install valgrind)")
    exe = tmp_path / "paper_demo"
    subprocess.run(
        [
            "gcc",
            "-std=c99",
            "-O1",
            "-g",
            "-Iruntime",
            "-Igenerated/paper_pr",
            "examples/paper_demo.c",
            "generated/paper_pr/paper_pr.c",
        ]
        + RUNTIME_SRC
        + ["-lm", "-o", str(exe)],
        cwd=ROOT,
        check=True,
    )
    r = subprocess.run(
        ["valgrind", "--error-exitcode=1", "--leak-check=full", "-q", str(exe)], capture_output=True, text=True
    )
    assert r.returncode == 0, r.stderr
