"""runtime/cc_trig.c, the compact float sine and cosine of the firmware profiles
(CC_COMPACT_TRIG), against the host's double sin and cos (glibc, an independent
implementation): every float of [2^-12, 4] and of [-4, -2^-12], every 7th float up to
CC_TRIG_MAX, the values at and near the multiples of pi/2, and NaN for what they refuse."""

import os
import subprocess

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

DRIVER = r"""
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <stdint.h>
#include "cc_trig.h"

/* the spacing of floats at |y| (the unit in the last place of y as a float) */
static double ulpf(double y)
{
    float a = (float)fabs(y);
    if (a < 1.17549435e-38f) a = 1.17549435e-38f;
    return (double)(nextafterf(a, INFINITY) - a);
}

int main(int argc, char **argv)
{
    float lo, x;
    uint32_t u, hi_u;
    const uint32_t stride = (uint32_t)strtoul(argv[3], NULL, 10);
    double ws = 0.0, wc = 0.0;
    long n = 0;
    (void)argc;
    lo = strtof(argv[1], NULL);
    x = strtof(argv[2], NULL);
    memcpy(&u, &lo, 4);
    memcpy(&hi_u, &x, 4);
    for (; u <= hi_u; u += stride) {
        double es, ec;
        memcpy(&x, &u, 4);
        es = fabs((double)cc_sinf(x) - sin((double)x)) / ulpf(sin((double)x));
        ec = fabs((double)cc_cosf(x) - cos((double)x)) / ulpf(cos((double)x));
        /* symmetry: sin(-x) = -sin(x), cos(-x) = cos(x), bit for bit */
        if (cc_sinf(-x) != -cc_sinf(x) || cc_cosf(-x) != cc_cosf(x)) {
            printf("asymmetric %a\n", (double)x);
            return 1;
        }
        if (es > ws) ws = es;
        if (ec > wc) wc = ec;
        ++n;
        if (hi_u - u < stride) break;
    }
    printf("%ld %.6f %.6f\n", n, ws, wc);
    return 0;
}
"""

EDGES = r"""
#include <math.h>
#include <stdio.h>
#include "cc_trig.h"
int main(void)
{
    const float bad[] = {NAN, INFINITY, -INFINITY, 4096.001f, -4096.001f, 1e30f, -3.4e38f};
    const float ok[] = {0.0f, -0.0f, 1e-30f, 2.44140625e-4f, 4096.0f, -4096.0f, 1.5707964f,
                        3.1415927f, 4.712389f, 6.2831855f, 1e-45f};
    unsigned k;
    for (k = 0; k < sizeof bad / sizeof bad[0]; ++k)
        printf("bad %d %d\n", isnan(cc_sinf(bad[k])) != 0, isnan(cc_cosf(bad[k])) != 0);
    for (k = 0; k < sizeof ok / sizeof ok[0]; ++k)
        printf("ok %a %a %a %a %a\n", (double)ok[k], (double)cc_sinf(ok[k]), sin((double)ok[k]),
               (double)cc_cosf(ok[k]), cos((double)ok[k]));
    printf("signs %d %d\n", signbit(cc_sinf(-0.0f)) != 0, signbit(cc_sinf(0.0f)) != 0);
    return 0;
}
"""


def _build(tmp_path, name, src):
    c = tmp_path / (name + ".c")
    c.write_text(src)
    exe = str(tmp_path / name)
    flags = ["-std=c99", "-O2", "-Wall", "-Wextra", "-pedantic", "-Werror", "-Wdouble-promotion"]
    flags += ["-Wfloat-conversion", "-Iruntime"]
    subprocess.run(["gcc"] + flags + ["-o", exe, str(c), "runtime/cc_trig.c", "-lm"], cwd=ROOT, check=True)
    return exe


@pytest.fixture(scope="module")
def driver(tmp_path_factory):
    return _build(tmp_path_factory.mktemp("trig"), "drv", DRIVER)


@pytest.mark.parametrize(
    "lo, hi, stride, n_min",
    [
        ("2.44140625e-4", "4", 1, 117_000_000),  # every float of [2^-12, 4] (and its negative)
        ("4", "4096", 7, 11_900_000),  # every 7th float to CC_TRIG_MAX
        ("1e-30", "2.44140625e-4", 101, 7_000_000),  # the small arguments: sin x = x
    ],
)
def test_within_one_ulp_of_the_exact_values(driver, lo, hi, stride, n_min):
    out = subprocess.run([driver, lo, hi, str(stride)], capture_output=True, text=True, timeout=120).stdout.split()
    n, ws, wc = int(out[0]), float(out[1]), float(out[2])
    assert n >= n_min, out
    assert ws < 1.0 and wc < 1.0, (ws, wc)  # measured 0.79 at most


def test_nan_outside_the_range_and_exact_at_the_ends(tmp_path):
    lines = subprocess.run([_build(tmp_path, "edges", EDGES)], capture_output=True, text=True).stdout.splitlines()
    bad = [ln for ln in lines if ln.startswith("bad")]
    assert len(bad) == 7 and all(ln == "bad 1 1" for ln in bad), bad
    for ln in (ln for ln in lines if ln.startswith("ok")):
        _, x, s, s_ref, c, c_ref = ln.split()
        x, s, s_ref, c, c_ref = (float.fromhex(v) for v in (x, s, s_ref, c, c_ref))
        # within one float ulp of the double reference, relative to the value (or 2^-24 absolute)
        for v, ref in ((s, s_ref), (c, c_ref)):
            assert abs(v - ref) <= max(abs(ref), 2.0**-24) * 2.0**-23, (x, v, ref)
    assert "signs 1 0" in lines
