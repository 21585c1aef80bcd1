"""Embedded target: the paper's scene (bounds + integrator + embedded/qemu_test.c)
cross-compiled for Cortex-M4F (mps2-an386), Cortex-M33 (mps2-an505) and, when
its tools are installed, RISC-V rv32imafc (QEMU's virt machine), run under QEMU
with semihosting, and compared with the host's double run.

Builds (embedded/embedded.mk):  f32 = float scene + float runtime (-DCC_SINGLE),
mix = float scene + double runtime, f64 = double scene + double runtime
(software double on the M4F).

Tolerances (float32 error analysis, see docs/embedded.md):
  * bounds: first-order rounding analysis.  A float program with n_ops
    operations, each rounding by at most u = 2^-24 relative, has the error
    |y_f - y| <= sum_k |dy/dv_k v_k| u <= n_ops u A, where A is the size of
    |dy/dv_k v_k|.  A is measured on the host for every phase point, by
    perturbing every parameter and s, s_dot by a relative 1e-7 with random
    signs (16 draws) in the double build.  The effective n_ops is calibrated
    on the host (host float build vs host double build at the same inputs),
    must stay below the a-priori bound (instructions per bounds call,
    measured under QEMU), and the tolerance is 4 * n_eff * u * A (n_eff >= 8).
    Points whose structure (status, number of intervals) changes under a
    relative 1e-5 perturbation are "degenerate": there only the status must
    be one of the two seen.
  * plans: the bounds' relative error bound E (max tol/|y| above) is fed back
    into the host double planner (every bound times 1 +- E): the change of
    each result (duration, switch times and states) under +-E, plus the float
    integrator's own rounding (n_steps * u * |value|), times 4.
Tests skip when the cross tools or QEMU are missing.
"""

import fcntl
import glob
import json
import os
import shutil
import struct
import subprocess

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
OUT = os.path.join(ROOT, "build", "embedded")
# the runtime's sources and their objects (embedded/embedded.mk links every runtime/cc_*.c)
RT_SRCS = tuple(sorted(os.path.relpath(p, ROOT) for p in glob.glob(os.path.join(ROOT, "runtime", "cc_*.c"))))
RT_OBJS = tuple(os.path.basename(p)[:-2] + ".o" for p in RT_SRCS)
MK = ["make", "-s", "-f", "embedded/embedded.mk"]
U32 = 2.0**-24
U64 = 2.0**-53
import sys  # noqa: E402 (embedded/ on the path before its modules are imported)

sys.path.insert(0, os.path.join(ROOT, "embedded"))
from targets import arm_missing, qemu_cmd as _qemu_cmd, rv_ok, tool  # noqa: E402  (QEMU machines, binutils per target)

TARGETS = {  # build -> (precision of the bounds, of the integrator)
    "m4f_f32": (U32, U32),
    "m4f_mix": (U32, U64),
    "m4f_f64": (U64, U64),
    "m33_f32": (U32, U32),
    "m33_f64": (U64, U64),
}
# RISC-V rv32imafc (a third target) when its tools are installed
RV_OK = rv_ok()
if RV_OK:
    TARGETS["rv32_f32"] = (U32, U32)
rv32 = pytest.mark.skipif(
    not RV_OK,
    reason="RISC-V tools missing: apt-get install gcc-riscv64-unknown-elf "
    "picolibc-riscv64-unknown-elf qemu-system-misc",
)
HOST_PLANS = {"host_f64": 15, "host_f32": 15, "host_mix": 12}  # plan masks (bit 2 case + mode)
# Plans whose switch points are a minimiser: fig4 retreats, and brakes at the
# brake time that minimises the plan's duration T(t_brake) (golden-section
# search, docs/integrator.md).  T is flat there (T'' ~ 450 s^-1), so rounding
# noise e in T moves the minimiser by about sqrt(2 e / T''), far more than
# the linear error model of the bounds' perturbation predicts, and the
# switch points with it (measured: 9e-5 rad at the goal switch in the mixed
# build, 3.8e-3 relative in the goal switch's theta_dot in the all-float
# build, consistent mode).  The duration stays well conditioned: it is
# compared under the error model; the switch points to OPT_REL.  (Before the
# search, fig4 consistent took the first working brake knot of a scan, a
# discrete choice compared to 2 % in duration and brake time.)
OPTIMISED = {(1, 0), (1, 1)}
OPT_REL = 1e-2


MISSING = arm_missing(("qemu-system-arm", "make", "gcc"))
pytestmark = pytest.mark.skipif(
    bool(MISSING),
    reason="cross tools missing (%s): apt-get install gcc-arm-none-eabi "
    "picolibc-arm-none-eabi qemu-system-arm" % ", ".join(MISSING),
)


def hexd(h):
    return struct.unpack(">d", bytes.fromhex(h))[0]


def parse(text):
    """Records of a qemu_test run: P/R/C/S lines and END."""
    out = dict(P={}, R={}, C={}, S={}, I={}, END=None)
    for line in text.splitlines():
        f = line.split()
        if not f:
            continue
        if f[0] == "P":
            c, m, k, st, n = map(int, f[1:6])
            v = [hexd(x) for x in f[6:]]
            out["P"][(c, m, k)] = dict(st=st, n=n, s=v[0], sd=v[1], iv=[(v[2 + 2 * i], v[3 + 2 * i]) for i in range(n)])
        elif f[0] == "R":
            c, m, st, ph, cb, nk, nsw, calls, over = map(int, f[1:10])
            v = f[10:]
            sw = []
            rest = v[5:]
            for i in range(nsw):
                kind, t, s, sd = rest[4 * i : 4 * i + 4]
                sw.append((int(kind), hexd(t), hexd(s), hexd(sd)))
            out["R"][(c, m)] = dict(
                st=st,
                phase=ph,
                cb=cb,
                n_knots=nk,
                n_switch=nsw,
                calls=calls,
                over=over,
                duration=hexd(v[0]),
                fail_s=hexd(v[1]),
                fail_sd=hexd(v[2]),
                last_s=hexd(v[3]),
                last_sd=hexd(v[4]),
                sw=sw,
            )
        elif f[0] == "C":
            out["C"][f[1]] = [hexd(f[2])] + [int(x) for x in f[3:]]
        elif f[0] == "S":
            out["S"][f[1]] = int(f[2])
        elif f[0] == "I":
            out["I"][f[1]] = f[2]
        elif f[0] == "END":
            out["END"] = int(f[1])
    return out


def qemu_cmd(build):
    return _qemu_cmd(build, os.path.join(OUT, build, "test.elf"))


def _run_all():
    procs = {
        b: subprocess.Popen(qemu_cmd(b), cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        for b in TARGETS
    }
    for h, mask in HOST_PLANS.items():
        procs[h] = subprocess.Popen(
            [os.path.join(OUT, h, "test"), "0", str(mask)],
            cwd=ROOT,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
    res = {}
    for b, p in procs.items():
        so, se = p.communicate(timeout=300)
        res[b] = dict(rc=p.returncode, out=so, err=se)
    return res


@pytest.fixture(scope="session")
def runs():
    """Build (make cross) and run every target once; with pytest-xdist the
    workers share the outputs through a lock and a cache file keyed by the
    binaries' modification times."""
    os.makedirs(OUT, exist_ok=True)
    with open(os.path.join(OUT, ".pytest.lock"), "w") as lk:
        fcntl.flock(lk, fcntl.LOCK_EX)
        r = subprocess.run(MK + ["-j4", "cross"], cwd=ROOT, capture_output=True, text=True, timeout=600)
        assert r.returncode == 0, r.stdout + r.stderr
        bins = [os.path.join(OUT, b, "test.elf") for b in TARGETS] + [os.path.join(OUT, h, "test") for h in HOST_PLANS]
        key = [os.stat(b).st_mtime_ns for b in bins] + sorted(HOST_PLANS.items())
        cache = os.path.join(OUT, "pytest_runs.json")
        res = None
        if os.path.exists(cache):
            c = json.load(open(cache))
            if c.get("key") == json.loads(json.dumps(key)):
                res = c["res"]
        if res is None:
            res = _run_all()
            json.dump(dict(key=key, res=res), open(cache, "w"))
    for v in res.values():
        v["rec"] = parse(v["out"])
    return res


def eval_double(points):
    """Double bounds and their perturbation sensitivities at the given inputs."""
    lines = "".join(
        "%d %d %s %s\n" % (c, m, struct.pack(">d", s).hex(), struct.pack(">d", sd).hex()) for (c, m, s, sd) in points
    )
    r = subprocess.run(
        [os.path.join(OUT, "host_f64", "test"), "eval"],
        input=lines,
        capture_output=True,
        text=True,
        timeout=120,
        cwd=ROOT,
    )
    assert r.returncode == 0, r.stderr
    res, cur = [], None
    for line in r.stdout.splitlines():
        f = line.split()
        if f[0] == "V":
            st, n = int(f[3]), int(f[4])
            v = [hexd(x) for x in f[5:]]
            cur = dict(st=st, n=n, iv=[(v[2 + 2 * i], v[3 + 2 * i]) for i in range(n)], A=None, degenerate=False)
            res.append(cur)
        elif f[0] == "E":
            eps, changed = hexd(f[1]), int(f[2])
            d = [hexd(x) for x in f[3:]]
            if eps < 1e-6:
                cur["A"] = [(d[2 * i] / eps, d[2 * i + 1] / eps) for i in range(cur["n"])]
                cur["degenerate"] |= bool(changed)
            else:
                cur["degenerate"] |= bool(changed)
    return res


def bound_errors(rec):
    """For each phase point of a run: (point, double reference, [(err, A, |y|)])."""
    keys = sorted(rec["P"])
    pts = [(k[0], k[1], rec["P"][k]["s"], rec["P"][k]["sd"]) for k in keys]
    ref = eval_double(pts)
    out = []
    for k, r in zip(keys, ref):
        x = rec["P"][k]
        errs = []
        if not r["degenerate"] and x["st"] == r["st"] and x["n"] == r["n"]:
            for (lo, hi), (rlo, rhi), (alo, ahi) in zip(x["iv"], r["iv"], r["A"]):
                errs.append((abs(lo - rlo), alo, abs(rlo)))
                errs.append((abs(hi - rhi), ahi, abs(rhi)))
        out.append((k, x, r, errs))
    return out


def n_eff_of(errs_all, u):
    """Effective operation count: max err / (u A) over the values."""
    n = 0.0
    for _, _, _, errs in errs_all:
        for e, A, y in errs:
            scale = max(A, y, 1e-30)
            n = max(n, e / (u * scale))
    return n


@pytest.fixture(scope="session")
def calib(runs):
    """n_eff from the host float build against the host double build, and the
    a-priori bound (instructions per bounds call on the M4F)."""
    h = runs["host_f32"]
    assert h["rc"] == 0, h["err"]
    errs = bound_errors(h["rec"])
    n_cal = n_eff_of(errs, U32)
    n_eff = max(8.0, n_cal)
    C = runs["m4f_f32"]["rec"]["C"]
    ratio = C["calib"][1] / C["calib"][0]  # instructions per tick
    n_apriori = max(C["bounds_0"][0], C["bounds_1"][0]) * ratio / C["bounds_0"][1]
    # the bounds' relative error bound E for the plans
    E = 0.0
    for _, _, _, e in errs:
        for err, A, y in e:
            if y > 1e-3:
                E = max(E, 4 * n_eff * U32 * max(A, y) / y)
    return dict(n_cal=n_cal, n_eff=n_eff, n_apriori=n_apriori, E=E, errs=errs)


def test_runs_exit_zero(runs):
    for b, r in runs.items():
        assert r["rc"] == 0, "%s exited %s\n%s" % (b, r["rc"], r["err"][-2000:])
        assert r["rec"]["END"] == 0, b
        assert len(r["rec"]["P"]) == 160, b


def test_calibration_within_a_priori_bound(calib):
    """The float-vs-double error on the host is explained by rounding: the
    effective operation count is below the number of instructions executed."""
    print(
        "n_eff calibrated on the host %.1f, a-priori bound (instructions per call) %.0f, E = %.2e"
        % (calib["n_cal"], calib["n_apriori"], calib["E"])
    )
    assert 0 < calib["n_cal"] <= calib["n_apriori"]
    assert calib["E"] < 1e-3


def _check_bounds(rec, ref_errs_fn, u, n_eff, label):
    worst, ncmp, ndeg = 0.0, 0, 0
    for k, x, r, errs in ref_errs_fn(rec):
        if r["degenerate"]:
            ndeg += 1
            continue
        assert x["st"] == r["st"] and x["n"] == r["n"], (label, k, x, r)
        for e, A, y in errs:
            tol = 4 * n_eff * u * max(A, y) + 1e-300
            worst = max(worst, e / tol)
            ncmp += 1
            assert e <= tol, (label, k, e, tol, x, r)
    print("%s: %d values, %d degenerate points, worst error / tolerance = %.3f" % (label, ncmp, ndeg, worst))
    return worst


@pytest.mark.parametrize("build", ["m4f_f32", "m4f_mix", "m33_f32", pytest.param("rv32_f32", marks=rv32), "host_f32"])
def test_float_bounds_vs_host_double(runs, calib, build):
    _check_bounds(runs[build]["rec"], bound_errors, U32, calib["n_eff"], build)


@pytest.mark.parametrize("build", ["m4f_f64", "m33_f64"])
def test_double_bounds_vs_host_double(runs, calib, build):
    rec, ref = runs[build]["rec"], runs["host_f64"]["rec"]
    same = 0
    for k, x in rec["P"].items():
        y = ref["P"][k]
        assert x["s"] == y["s"] and x["sd"] == y["sd"]
        same += x == y
    print("%s: %d of %d points bit-identical with the host" % (build, same, len(rec["P"])))
    _check_bounds(rec, bound_errors, U64, calib["n_eff"], build)


def _plan_fields(r):
    f = {"duration": r["duration"]}
    for i, (kind, t, s, sd) in enumerate(r["sw"]):
        f["sw%d_t" % i], f["sw%d_s" % i], f["sw%d_sd" % i] = t, s, sd
    return f


@pytest.fixture(scope="session")
def perturbed(runs, calib):
    """Host double plans with every bound times (1 +- E)."""
    out = {}
    for sign in (1, -1):
        e = sign * calib["E"]
        r = subprocess.run(
            [os.path.join(OUT, "host_f64", "test"), repr(e), str(HOST_PLANS["host_f64"])],
            capture_output=True,
            text=True,
            timeout=120,
            cwd=ROOT,
        )
        assert r.returncode == 0
        out[sign] = parse(r.stdout)["R"]
    return out


@pytest.mark.parametrize(
    "build", ["m4f_f32", "m4f_mix", "m4f_f64", "m33_f32", pytest.param("rv32_f32", marks=rv32), "host_f32", "host_mix"]
)
def test_plans_vs_host_double(runs, calib, perturbed, build):
    rec = runs[build]["rec"]
    ref = runs["host_f64"]["rec"]["R"]
    u_b = TARGETS[build][0] if build in TARGETS else (U32)
    u_i = TARGETS[build][1] if build in TARGETS else (U32 if build == "host_f32" else U64)
    scale_E = u_b / U32
    compared, over = [], []
    for key, r in sorted(rec["R"].items()):
        if r["over"]:
            over.append(key)
            continue
        d = ref[key]
        assert r["st"] == d["st"], (build, key, r, d)
        assert r["n_switch"] == d["n_switch"] and [s[0] for s in r["sw"]] == [s[0] for s in d["sw"]]
        if r["st"] != 0:
            continue
        assert r["last_s"] == pytest.approx(d["last_s"], rel=2 * u_b) and r["last_sd"] == d["last_sd"]
        assert abs(r["n_knots"] - d["n_knots"]) <= max(5, 0.02 * d["n_knots"])
        fr, fd = _plan_fields(r), _plan_fields(d)
        fp = [_plan_fields(perturbed[s][key]) for s in (1, -1)]
        N = d["n_knots"]
        worst = 0.0
        for name, v0 in fd.items():
            dE = max(abs(p.get(name, v0) - v0) for p in fp) * scale_E
            tol = 4 * dE + 4 * N * u_i * (abs(v0) + 1e-3) + 1e-12
            if key in OPTIMISED and name != "duration":
                tol = max(tol, OPT_REL * (abs(v0) + 1e-3))
            worst = max(worst, abs(fr[name] - v0) / tol)
            assert abs(fr[name] - v0) <= tol, (build, key, name, fr[name], v0, tol)
        compared.append((key, worst))
    print("%s: plans compared %s, over the call budget (not compared) %s" % (build, compared, over))
    if not compared:
        pytest.skip("%s: every plan over the call budget %s" % (build, over))


def test_fig3_and_fig4_reach_the_goal_on_m4f(runs):
    """Both of the paper's cases, in both modes, are run to the goal on the
    M4F by the all-float build (float bounds and float integrator), within
    the call budget, as the double reference does."""
    ref = runs["host_f64"]["rec"]["R"]
    keys = ((0, 0), (0, 1), (1, 0), (1, 1))
    for key in keys:
        assert ref[key]["st"] == 0, key
    got = runs["m4f_f32"]["rec"]["R"]
    for key in keys:
        assert key in got and not got[key]["over"] and got[key]["st"] == 0, (key, got.get(key))
    # and with no more bounds calls than twice the double run's
    for key in keys:
        assert got[key]["calls"] <= 2 * ref[key]["calls"], (key, got[key]["calls"], ref[key]["calls"])


def test_no_heap():
    r = subprocess.run(MK + ["nomalloc-check"], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stdout + r.stderr
    for b in TARGETS:
        for o in ("scene.o", "qemu_test.o") + RT_OBJS:
            nm = subprocess.run(
                [tool(b, "nm"), "-u", os.path.join(OUT, b, o)], capture_output=True, text=True
            ).stdout.split()
            assert not {"malloc", "calloc", "realloc", "free"} & set(nm), (b, o, nm)


def test_stack_measured_under_1k_for_the_bounds(runs):
    for b in ("m4f_f32", "m33_f32", "rv32_f32"):
        if b in TARGETS:
            assert 0 < runs[b]["rec"]["S"]["bounds"] < 1024, b


def test_float_build_clean_under_strict_warnings():
    """The float scene (and the float runtime) compile without a warning under
    -Wdouble-promotion -Wfloat-conversion -pedantic, for the host, the M4F and
    (when installed) RISC-V."""
    flags = [
        "-std=c99",
        "-O2",
        "-Wall",
        "-Wextra",
        "-pedantic",
        "-Wdouble-promotion",
        "-Wfloat-conversion",
        "-Werror",
        "-Iruntime",
        "-Igenerated/paper_pr_f32",
        "-DCC_SINGLE",
        "-c",
    ]
    ccs = [
        ("gcc", []),
        (
            "arm-none-eabi-gcc",
            ["-mcpu=cortex-m4", "-mthumb", "-mfloat-abi=hard", "-mfpu=fpv4-sp-d16", "--specs=picolibc.specs"],
        ),
    ]
    if RV_OK:
        ccs.append(("riscv64-unknown-elf-gcc", ["-march=rv32imafc", "-mabi=ilp32f", "--specs=picolibc.specs"]))
    for cc, extra in ccs:
        for src in ("generated/paper_pr_f32/paper_pr_f32.c", "embedded/fw_example.c") + RT_SRCS:
            r = subprocess.run([cc] + extra + flags + [src, "-o", os.devnull], cwd=ROOT, capture_output=True, text=True)
            assert r.returncode == 0 and not r.stderr, (cc, src, r.stderr)


def test_firmware_example_runs_on_m4f(runs):
    """embedded/fw_example.c (plan once, then the 1 kHz control loop) exits 0."""
    for o in ("O2", "Os"):
        cmd = qemu_cmd("m4f_f32")
        cmd[-1] = os.path.join(OUT, "fw_" + o, "fw.elf")
        r = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=200)
        assert r.returncode == 0, (o, r.returncode, r.stderr[-500:])


# ---- firmware profiles (docs/embedded.md, "Firmware profiles"; runtime/cc_profile.h) ----------------
import profiles  # noqa: E402  (embedded/profiles.py: the profiles' sizes, stacks and records)

PROF_OUTS = ("qemu.out", "host_gcc.out", "host_clang.out")


@pytest.fixture(scope="session")
def profile_runs():
    """make profiles: each profile's test program (embedded/profile_test.c) built for the M4F
    (run under QEMU) and the host (gcc, clang), all under -Werror; their outputs"""
    os.makedirs(OUT, exist_ok=True)
    with open(os.path.join(OUT, ".pytest.lock"), "w") as lk:
        fcntl.flock(lk, fcntl.LOCK_EX)
        r = subprocess.run(MK + ["-j2", "profiles"], cwd=ROOT, capture_output=True, text=True, timeout=900)
        assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
        # read under the lock: another test process's `make profiles` runs the programs again
        outs = PROF_OUTS + ("host_gcc_libm.out",)
        return {(p, o): open(os.path.join(OUT, "prof_" + p, o)).read() for p in profiles.PROFILES for o in outs}


def test_profiles_give_the_full_builds_numbers(profile_runs):
    """Every record of the tracking and planning profiles (bounds at 80 points, cc_eval,
    cc_resample, 80 of 2000 cc_track ticks, and for the plan profile cc_plan's duration,
    knots and end state for fig3 and fig4) is the full build's, on the M4F and on the host
    with gcc and clang: every status, count and flag to the bit and every real within 1e-5
    relative (the profiles' compact sin and cos, CC_COMPACT_TRIG, round differently from
    libm's: measured 5.6e-7 at most); built with libm's (-DCC_COMPACT_TRIG=0) every record is
    the full build's to the bit.  The track profile's consistent mode says BAD_ARG."""
    for o in PROF_OUTS:
        full = profile_runs[("full", o)]
        rec = profiles.records(full)
        assert full.rstrip().endswith("END 0"), o
        # the comparison has something to compare: plans that reach the goal, ticks, feasible bounds
        assert sum(k[0] == "R" and v.split()[2] == "0" for k, v in rec.items()) == 2, o
        assert sum(k[0] == "T" for k in rec) >= 80 and sum(k[0] == "M" for k in rec) >= 20, o
        assert sum(k[:2] == ("P", "1") and v.split()[3] == "0" for k, v in rec.items()) >= 20, o
        assert rec[("W", "1")].split()[2] == "0", o  # cc_replan from a state off fig4's plan plans
        for p in ("track", "plan"):
            text = profile_runs[(p, o)]
            assert "I profile %s" % p in text and text.rstrip().endswith("END 0"), (p, o)
            assert profiles.mismatches(full, text, p, rtol=1e-5) == [], (p, o)
            # the compact trig is what differs: the comparison sees it, and it stays small
            assert 0 < profiles.worst_rtol(full, text) <= 1e-5, (p, o)
            if o == "host_gcc.out":
                libm = profile_runs[(p, "host_gcc_libm.out")]
                assert profiles.mismatches(full, libm, p) == [], (p, "libm")


def test_profile_budgets(profile_runs):
    """The budgets of issue 23 item 2 (measured here from the builds): tracking firmware at
    most 16 KiB of flash with libm and 1 KiB of painted stack (a tick, a resample, the
    bounds), planning firmware at most 32 KiB and cc_plan's painted stack at most 2 KiB."""
    for p in ("full", "track", "plan"):
        # the map's figures against the image: the flash sections the map lists add up to the
        # image's flash (arm-none-eabi-size) to within the alignment padding
        s = subprocess.run(
            [tool("m4f", "size"), "-A", os.path.join(OUT, "prof_" + p, "test.elf")], capture_output=True, text=True
        ).stdout.split()
        image = sum(int(s[i + 1]) for i, w in enumerate(s) if w in (".init", ".text", ".data"))
        fl = profiles.flash(p)
        assert 0.3 * image < fl < image, (p, fl, image)
    assert profiles.flash("track") <= 16 * 1024
    assert profiles.flash("full") > 32 * 1024  # what the profiles leave out is there in the full build
    st, sp, sf = (profiles.stacks_in(profile_runs[(p, "qemu.out")]) for p in ("track", "plan", "full"))
    assert set(st) == {"bounds", "resample", "track_tick"} and 0 < max(st.values()) <= 1024, st
    assert 0 < max(sp["plan_0"], sp["plan_1"]) <= 2560, sp
    assert max(sf["plan_0"], sf["plan_1"]) > 2048, sf  # the painting sees the full build's deeper chain


def test_profiles_leave_the_table_out_of_the_tick(profile_runs, tmp_path):
    """Both profiles build the tick without the controllable-set table (CC_NO_TRACK_TABLE, 1 in
    each: runtime/cc_profile.h): none of the projection's functions (table_clip, table_meas,
    table_ahead) is in their images; cc_track.c compiled -fno-inline has all of them with
    -DCC_NO_TRACK_TABLE=0 and none under the plan profile's default."""
    names = {"table_clip", "table_meas", "table_ahead"}

    def syms(path):
        out = subprocess.run([tool("m4f", "nm"), path], capture_output=True, text=True).stdout
        return {ln.split()[-1].split(".")[0] for ln in out.splitlines() if ln.strip()}

    for p in ("track", "plan"):
        assert not names & syms(os.path.join(OUT, "prof_" + p, "test.elf")), p
    cc = [tool("m4f", "gcc"), "-mcpu=cortex-m4", "-mthumb", "-mfloat-abi=hard", "-mfpu=fpv4-sp-d16"]
    cc += [
        "-std=c99",
        "-Os",
        "-fno-inline",
        "-Iruntime",
        "-DCC_SINGLE",
        "-DCC_PROFILE_PLAN",
        "-c",
        "runtime/cc_track.c",
    ]
    for extra, want in (([], set()), (["-DCC_NO_TRACK_TABLE=0"], names)):
        o = str(tmp_path / "t.o")
        subprocess.run(cc + extra + ["-o", o], cwd=ROOT, check=True, capture_output=True)
        assert syms(o) & names == want, extra


def test_planning_profile_stack_budget(profile_runs):
    """The planning firmware: cc_plan's painted stack at most 2 KiB for fig3 and fig4 (issue 23
    item 2; fig4's deepest chain locates a jump of the bounds under the retreat search's coarse
    pass: its first bisection runs under cut_at_jump's frame, not under a second one)."""
    sp = profiles.stacks_in(profile_runs[("plan", "qemu.out")])
    assert 0 < min(sp["plan_0"], sp["plan_1"]) and max(sp["plan_0"], sp["plan_1"]) <= 2048, sp
    # cc_replan (fig4, from a state a third of the way along its plan) is painted too: its warm
    # chain runs deeper than cc_plan's (measured 2,116 bytes), within 2.5 KiB
    assert max(sp["plan_0"], sp["plan_1"]) < sp["replan_1"] <= 2560, sp


@pytest.mark.xfail(
    strict=True,
    reason="issue 23 item 2 not met: the planning profile with cc_replan linked has 36,754 bytes of "
    "flash (budget 32,768; 31,626 without cc_replan); bench/results.md, 'Firmware profiles'",
)
def test_planning_profile_flash_budget(profile_runs):
    """The planning firmware with replanning (the test program calls cc_plan and cc_replan):
    flash of scene + runtime + libm at most 32 KiB (issue 23 item 2): missed, measured."""
    assert profiles.flash("plan") <= 32 * 1024, profiles.flash("plan")


def test_planning_profile_flash_without_replanning(profile_runs):
    """The planning firmware that plans but does not replan (the same program without its call
    of cc_replan) is within 32 KiB: the compact sin and cos (CC_COMPACT_TRIG) leave libm's
    reduction of huge arguments out; the call of cc_replan is what adds the rest."""
    without, with_replan = profiles.flash("plan", replan=False), profiles.flash("plan")
    assert without <= 32 * 1024, without
    assert with_replan - without > 2000, (with_replan, without)  # cc_replan's code is linked in the other
    s = profiles.sizes("plan", replan=False)
    assert 300 < sum(s["libm"].values()) < 1000, s  # asinf and floorf, no sinf, cosf, __kernel_rem_pio2f


def _host_prog(tmp_path, src, defs, files):
    c = tmp_path / "prog.c"
    c.write_text(src)
    return subprocess.run(
        [
            "gcc",
            "-std=c99",
            "-O1",
            "-Wall",
            "-Wextra",
            "-pedantic",
            "-Werror",
            "-Iruntime",
            "-Igenerated/paper_pr",
            "-Igenerated/paper_pr_f32",
            "-DCC_SINGLE",
        ]
        + defs
        + ["-o", str(tmp_path / "prog"), str(c)]
        + files
        + ["-lm"],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )


TRACK_FILES = ["generated/paper_pr_f32/paper_pr_f32.c"] + [
    f for f in RT_SRCS if not f.startswith("runtime/cc_phase_plan") and f != "runtime/cc_phase_size.c"
]
CALLS_PLAN = """#include "cc_phase.h"
#include "paper_pr_f32.h"
static cc_knot traj[8], work[8];
int main(void) { cc_config cfg; cc_result res; paper_pr_f32_params p; paper_pr_f32_cc_ctx c;
    float st[2], go[2]; int s = paper_pr_f32_case(0, &p, st, go); c.p = &p; c.mode = 0;
    s = s ? s : cc_config_default(&cfg, 0.5f, 1.5f, 1e-3f);
    return s ? s : cc_plan(&cfg, paper_pr_f32_cc_bounds, &c, st[0], st[1], go[0], go[1], traj, 8, work, 8, &res); }
"""


def test_track_profile_leaves_the_planner_out(tmp_path):
    """A tracking firmware (the track profile's files) that calls cc_plan fails to link, and the
    error names the option; the same program links in the full build."""
    r = _host_prog(tmp_path, CALLS_PLAN, ["-DCC_PROFILE_TRACK"], TRACK_FILES)
    assert r.returncode != 0 and "cc_plan_left_out_by_CC_NO_PLANNER" in r.stderr, r.stderr[-800:]
    assert "cc_config_default_left_out_by_CC_NO_PLANNER" in r.stderr
    r = _host_prog(tmp_path, CALLS_PLAN, [], ["generated/paper_pr_f32/paper_pr_f32.c"] + list(RT_SRCS))
    assert r.returncode == 0, r.stderr[-800:]


CAPPED = """#include <math.h>
#include <stdio.h>
#include "cc_phase.h"
#include "paper_pr_f32.h"
int main(void) { paper_pr_f32_params p; paper_pr_f32_prepared pp; paper_pr_f32_interval iv[3];
    float st[2], go[2]; int n = -1, s0, s1, s2;
    (void)paper_pr_f32_case(0, &p, st, go);
    p.margin_fmax = %s;
    s0 = paper_pr_f32_prepare(&p, &pp);
    s1 = paper_pr_f32_bounds_prepared(&pp, 0, 1.0f, 0.5f, iv, &n);
    s2 = paper_pr_f32_bounds_prepared(&pp, 1, 1.0f, 0.0f, iv, &n);
    printf("%%d %%d %%d %%d\\n", s0, s1, s2, n); return 0; }
"""


@pytest.mark.parametrize(
    "defs,cap,expect",
    [
        ([], "50.0f", "0 0 0 1"),  # the full build solves the LP
        (["-DCC_PROFILE_PLAN"], "50.0f", "0 5 5 0"),  # no LP: NAME_BAD_PARAM, no interval
        (["-DCC_PROFILE_PLAN"], "INFINITY", "0 0 0 1"),  # no cap: the bounds as ever
        (["-DCC_PROFILE_TRACK"], "INFINITY", "0 0 6 0"),  # no consistent mode: NAME_BAD_ARG
        (["-DCC_PROFILE_TRACK", "-DCC_NO_CONSISTENT=0"], "INFINITY", "0 0 0 1"),
    ],
)
def test_profile_statuses_of_what_is_left_out(tmp_path, defs, cap, expect):
    """The named statuses of docs/embedded.md's table: a force cap without the LP is
    NAME_BAD_PARAM at every bounds call, the consistent mode without it NAME_BAD_ARG."""
    files = TRACK_FILES if "-DCC_PROFILE_TRACK" in defs else ["generated/paper_pr_f32/paper_pr_f32.c"] + list(RT_SRCS)
    r = _host_prog(tmp_path, CAPPED % cap, defs, files)
    assert r.returncode == 0, r.stderr[-800:]
    out = subprocess.run([str(tmp_path / "prog")], capture_output=True, text=True).stdout.strip()
    assert out == expect, (defs, cap, out)


@pytest.mark.slow
def test_profiles_build_clean_in_double_and_every_compiler():
    """The guarded files and the double scene compile without a warning under each profile's
    macros with gcc, clang and arm-none-eabi-gcc, in double (the float builds: make profiles)."""
    flags = ["-std=c99", "-O2", "-Wall", "-Wextra", "-pedantic", "-Werror", "-Iruntime", "-Igenerated/paper_pr", "-c"]
    arm = ["-mcpu=cortex-m4", "-mthumb", "-mfloat-abi=hard", "-mfpu=fpv4-sp-d16", "--specs=picolibc.specs"]
    srcs = ["generated/paper_pr/paper_pr.c"] + [
        f
        for f in RT_SRCS
        if os.path.basename(f)
        in (
            "cc_lp.c",
            "cc_cone.c",
            "cc_phase_step.c",
            "cc_phase_size.c",
            "cc_scene.c",
            "cc_phase_sample.c",
            "cc_track.c",
        )
    ]
    for cc, extra in (("gcc", []), ("clang", []), ("arm-none-eabi-gcc", arm)):
        if not shutil.which(cc):
            continue
        for d in ("-DCC_PROFILE_TRACK", "-DCC_PROFILE_PLAN"):
            for src in srcs:
                r = subprocess.run(
                    [cc] + extra + flags + [d, src, "-o", os.devnull], cwd=ROOT, capture_output=True, text=True
                )
                assert r.returncode == 0 and not r.stderr, (cc, d, src, r.stderr)
    r = subprocess.run(
        ["gcc"] + flags + ["-DCC_PROFILE_TRACK", "-DCC_PROFILE_PLAN", "runtime/cc_lp.c", "-o", os.devnull],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    assert r.returncode != 0 and "choose one firmware profile" in r.stderr
