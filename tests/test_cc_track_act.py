"""runtime/cc_track_act.c, the tracker's response policy (cc_track.h, "When to act"):

1. through cffi (the host double build, as the other cc_track tests) against a reference written
   here from the header's text alone (a run of consecutive violating ticks; acting at `ticks`
   with the run's bits; a new run after), on random status/flag sequences (Hypothesis);
2. bad arguments give CC_BAD_ARG and leave the counters;
3. in the loop: fig3 tracked in a world whose block stops early goes OFF_PLAN (its clock at
   rate_min cannot wait for ever) and
   the policy fires once per `ticks` off-plan ticks; on the plan itself (the world is the plan)
   it never fires;
4. compiled and run as a firmware would (gcc -std=c99 -Wall -Wextra -pedantic -Werror, the
   header and the one .c, no scene): the same answers as the reference.
"""

import subprocess
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import contactgen
from contactgen.api import track as api_track
import test_cc_track as tct
import track_ref as tr

ROOT = Path(__file__).resolve().parent.parent
F = dict(tr.FLAGS, TABLE_CLIP=512, UNCTRL=1024, MEAS_OUT=2048, ACT=4096)  # cc_track.h, by hand
BAD_ARG = 6


@pytest.fixture(scope="module")
def sc64():
    return tr.load("paper_pr", ROOT)


def reference(seq, mask, ticks):
    """(act bits per tick, fired): the header's rule, independently"""
    out, run, seen, fired = [], 0, 0, 0
    for status, flags in seq:
        bits = F["HOLD"] if status != 0 else flags & mask
        if not bits:
            run, seen = 0, 0
            out.append(0)
            continue
        run, seen = run + 1, seen | bits
        if run >= ticks:
            out.append(4096 | seen)
            fired, run, seen = fired + 1, 0, 0
        else:
            out.append(0)
    return out, fired


def test_act_flag_is_after_the_ticks():
    assert api_track.FLAGS == F  # the API reads the header: the same bits
    assert F["ACT"] == 4096 and all(b < F["ACT"] for n, b in F.items() if n != "ACT")


def test_defaults(sc64):
    a = sc64.ffi.new("cc_track_act *")
    assert sc64.lib.cc_track_act_default(a) == 0
    assert (a.mask, a.ticks, a.run, a.seen, a.fired) == (F["OFF_PLAN"] | F["MVC"] | F["UNCTRL"], 20, 0, 0, 0)
    assert sc64.lib.cc_track_act_default(sc64.ffi.NULL) == BAD_ARG


flag_bits = st.sampled_from(
    [
        0,
        F["OFF_PLAN"],
        F["MVC"],
        F["UNCTRL"],
        F["RATE_SAT"],
        F["DONE"] | F["OFF_PLAN"],
        F["CLIPPED"] | F["MVC"],
        F["NO_MEAS"],
    ]
)


@settings(max_examples=60, deadline=None)
@given(
    seq=st.lists(st.tuples(st.sampled_from([0, 0, 0, 0, 3, 6]), flag_bits), max_size=120),
    ticks=st.integers(1, 7),
    mask=st.sampled_from([F["OFF_PLAN"] | F["MVC"] | F["UNCTRL"], F["OFF_PLAN"], F["MVC"] | F["RATE_SAT"]]),
)
def test_matches_reference(sc64, seq, ticks, mask):
    pol = contactgen.ActPolicy(sc64, ticks=ticks, mask=api_track.flag_names(mask))
    got = []
    for status, flags in seq:
        names = pol.update(status=status, flags=flags)
        got.append(sum(F[n] for n in names))
    want, fired = reference(seq, mask, ticks)
    assert got == want and pol.fired == fired


def test_bad_arguments(sc64):
    ffi, lib = sc64.ffi, sc64.lib
    a, o, act = ffi.new("cc_track_act *"), ffi.new("cc_track_out *"), ffi.new("int *")
    lib.cc_track_act_default(a)
    o.flags = F["OFF_PLAN"]
    assert lib.cc_track_act_update(a, 0, o, act) == 0 and a.run == 1
    for field, v in (("ticks", 0), ("mask", 0), ("mask", F["ACT"]), ("mask", 1 << 20), ("run", -1)):
        old = getattr(a, field)
        setattr(a, field, v)
        act[0] = 99
        assert lib.cc_track_act_update(a, 0, o, act) == BAD_ARG and act[0] == 0, field
        setattr(a, field, old)
        assert a.run == 1 and a.fired == 0
    assert lib.cc_track_act_update(ffi.NULL, 0, o, act) == BAD_ARG
    assert lib.cc_track_act_update(a, 0, ffi.NULL, act) == BAD_ARG
    assert lib.cc_track_act_update(a, 0, o, ffi.NULL) == BAD_ARG
    with pytest.raises(ValueError, match="'ACT' is not a tick flag"):
        contactgen.ActPolicy(sc64, mask=["ACT"])
    with pytest.raises(ValueError, match="act ticks = 0"):
        contactgen.ActPolicy(sc64, ticks=0)


@pytest.mark.parametrize("fires", [False, True])
def test_in_the_loop(sc64, fires):
    """the world is the plan, or the block stops early (s held at the plan's s at a fifth of its time)"""
    K, pl = tr.plan_fig(sc64, 0)
    s_stall = tr.plan_eval(K, 0.2 * K[-1, 0], np.float64)[0] if fires else None
    assert K[-1, 1] > K[0, 1]  # fig3 moves forward: a stalled block lags
    c = sc64.case(0)
    tk = contactgen.Tracker(sc64, K, params=c.params, config=dict(clip=False))
    pol = contactgen.ActPolicy(sc64, ticks=20, mask=["OFF_PLAN"])
    n_off, fired_at = 0, []
    for k in range(int(1.6 * K[-1, 0] / 1e-3)):
        now = k * 1e-3
        s = tct.world_s(K, now, 1.0)
        r = tk.tick(s if s_stall is None else min(s, s_stall), now, now)
        n_off += r.has("OFF_PLAN")
        if pol.update(r):
            fired_at.append(k)
    if not fires:
        assert n_off == 0 and fired_at == [] and pol.fired == 0
    else:
        assert n_off >= 20 and pol.fired == len(fired_at) >= 1
        assert all(b - a >= 20 for a, b in zip([-1] + fired_at, fired_at))


FIRMWARE = r"""
#include <stdio.h>
#include "cc_track.h"
int main(void)
{
    static const int seq[][2] = {{0, 16}, {0, 16}, {0, 0}, {0, 4}, {3, 0}, {0, 1040}, {0, 64}, {0, 16}};
    cc_track_act a; cc_track_out o; int i, act;
    if (cc_track_act_default(&a) != CC_OK) return 1;
    a.ticks = 3;
    for (i = 0; i < (int)(sizeof seq / sizeof seq[0]); ++i) {
        o.flags = seq[i][1];
        if (cc_track_act_update(&a, seq[i][0], &o, &act) != CC_OK) return 2;
        printf("%d\n", act);
    }
    printf("fired %ld\n", a.fired);
    return 0;
}
"""


def test_compiled_as_a_firmware(tmp_path):
    (tmp_path / "fw.c").write_text(FIRMWARE)
    exe = tmp_path / "fw"
    cmd = [
        "gcc",
        "-std=c99",
        "-O2",
        "-Wall",
        "-Wextra",
        "-pedantic",
        "-Werror",
        "-I",
        str(ROOT / "runtime"),
        str(tmp_path / "fw.c"),
        str(ROOT / "runtime" / "cc_track_act.c"),
        "-o",
        str(exe),
    ]
    r = subprocess.run(cmd, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    out = subprocess.run([str(exe)], capture_output=True, text=True, check=True).stdout.split("\n")
    seq = [(0, 16), (0, 16), (0, 0), (0, 4), (3, 0), (0, 1040), (0, 64), (0, 16)]
    want, fired = reference(seq, F["OFF_PLAN"] | F["MVC"] | F["UNCTRL"], 3)
    assert [int(x) for x in out[: len(seq)]] == want and out[len(seq)] == f"fired {fired}"
    assert want.count(0) == len(seq) - 1  # the run 4, HOLD, 1040 fires once: MVC | HOLD | OFF_PLAN | UNCTRL


def test_take_filter(sc64):
    """cc_track_take_filter: the new plan's tracker continues the old one's filter; its first tick
    predicts from the kept state as the old tracker's next tick would (the same filter input),
    at the new plan's start (tau = t_0) with rate 1; bad arguments are refused."""
    K, pl = tr.plan_fig(sc64, 0)
    c = sc64.case(0)
    old = contactgen.Tracker(sc64, K, params=c.params)
    for k in range(300):
        old.tick(tct.world_s(K, k * 1e-3, 0.9), k * 1e-3, k * 1e-3)
    ts = old._ts
    s, sd = float(ts.x), float(ts.v)
    new_plan = pl.replan(s, sd)
    new = contactgen.Tracker(sc64, new_plan, params=c.params)
    twin = contactgen.Tracker(sc64, K, params=c.params)  # the same ticks as old: a reference
    for k in range(300):
        twin.tick(tct.world_s(K, k * 1e-3, 0.9), k * 1e-3, k * 1e-3)
    new.take_filter(old)
    for f in ("started", "ticks", "now", "t_meas", "x", "v", "a_cmd"):
        assert getattr(new._ts, f) == getattr(ts, f), f
    assert (new._ts.tau, new._ts.rate) == (new.knots[0, 0], 1.0)
    now = 0.3
    m = tct.world_s(K, now, 0.9)
    a, b = new.tick(m, now, now), twin.tick(m, now, now)
    assert a.ok and a.s_hat == b.s_hat and a.sd_hat == b.sd_hat  # the same filter, the same prediction
    assert a.tau == pytest.approx(1e-3) and a.s == pytest.approx(new_plan.at(1e-3)[0], abs=1e-9)
    fresh = contactgen.Tracker(sc64, K, params=c.params, config=dict(period=2e-3))
    with pytest.raises(contactgen.StatusError, match="cc_track_take_filter returned BAD_ARG"):
        fresh.take_filter(old)
    lib, ffi = sc64.lib, sc64.ffi
    blank = ffi.new("cc_track_state *")
    assert lib.cc_track_take_filter(blank, old._ts) == BAD_ARG
    assert lib.cc_track_take_filter(old._ts, blank) == BAD_ARG
    assert lib.cc_track_take_filter(ffi.NULL, old._ts) == BAD_ARG
    assert lib.cc_track_take_filter(old._ts, old._ts) == 0
