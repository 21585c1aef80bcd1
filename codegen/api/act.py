"""The tracker's response policy (runtime/cc_track.h, cc_track_act; docs/tracking.md, "When to
act") from Python: the C a firmware calls after each tick to know when to stop or replan.

    pol = contactgen.ActPolicy(sc, ticks=20)            # mask: OFF_PLAN, MVC, UNCTRL
    r = tracker.tick(s_meas, t_meas, now)
    fired = pol.update(r)                                # () or ("MVC", ..., "ACT")

A tick whose status is not OK, or whose flags hold a bit of the mask, continues a run of
violating ticks; any other tick ends it. When a run reaches `ticks`, update returns the names of
the bits seen over the run with "ACT" (HOLD for a failed tick), and a new run starts."""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

from .native import StatusError
from .track import FLAGS, flag_names

DEFAULT_MASK = ("OFF_PLAN", "MVC", "UNCTRL")


def _mask(names: Iterable[str]) -> int:
    bits = 0
    for n in names:
        if n not in FLAGS or n == "ACT":
            raise ValueError(f"act mask: {n!r} is not a tick flag ({', '.join(k for k in FLAGS if k != 'ACT')})")
        bits |= FLAGS[n]
    if not bits:
        raise ValueError("act mask: empty (name at least one tick flag)")
    return bits


class ActPolicy:
    """cc_track_act on scene's library: mask (flag names; default OFF_PLAN, MVC, UNCTRL) and ticks
    (>= 1; default the C's, 20). .run, .seen, .fired: the C's counters."""

    def __init__(self, scene: Any, ticks: int | None = None, mask: Iterable[str] | None = None) -> None:
        self.scene, ffi = scene, scene.ffi
        self._a = ffi.new("cc_track_act *")
        scene.lib.cc_track_act_default(self._a)
        if ticks is not None:
            if isinstance(ticks, bool) or not isinstance(ticks, int) or ticks < 1:
                raise ValueError(f"act ticks = {ticks!r}: an integer >= 1")
            self._a.ticks = ticks
        if mask is not None:
            self._a.mask = _mask(mask)
        self._out, self._act = ffi.new("cc_track_out *"), ffi.new("int *")

    @property
    def ticks(self) -> int:
        return int(self._a.ticks)

    @property
    def mask(self) -> tuple[str, ...]:
        return flag_names(int(self._a.mask))

    @property
    def fired(self) -> int:
        return int(self._a.fired)

    @property
    def run(self) -> int:
        return int(self._a.run)

    def update(self, result: Any = None, status: int | None = None, flags: int | None = None) -> tuple[str, ...]:
        """After a tick (a TrackResult, or its status and flags): () or the names of the run's
        bits with "ACT" when the policy fires."""
        st = int(result.status if status is None else status)
        self._out.flags = int(result.flags if flags is None else flags)
        r = self.scene.lib.cc_track_act_update(self._a, st, self._out, self._act)
        if r != 0:
            raise StatusError("cc_track_act_update", r)
        return flag_names(int(self._act[0])) if self._act[0] else ()

    def reset(self) -> None:
        """A new run from nothing (the counters' run and seen at 0; fired kept)."""
        self._a.run, self._a.seen = 0, 0


__all__ = ["ActPolicy", "DEFAULT_MASK"]
