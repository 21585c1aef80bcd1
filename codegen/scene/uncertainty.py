"""A scene's [uncertainty] table: intervals around the defaults (docs/robust.md), and the
interval syntax ("x[a, b]", "+-e", [lo, hi]) that codegen/api/robust.py reads too."""

import math
import re

import sympy as sp


from ..errors import ContactgenError


_REL = re.compile(r"^\s*x\s*\[\s*([^,\]]+)\s*,\s*([^\]]+)\s*\]\s*$")
_PM = re.compile(r"^\s*\+-\s*(\S+)\s*$")


class BoxError(ContactgenError, ValueError):
    """A malformed uncertainty box: .key (the entry) and .why; the message names both."""

    def __init__(self, key, why):
        self.key, self.why = key, why
        super().__init__(f"uncertainty {key}: {why}")


def _show(v):
    """A value in one printable line (a scene's text is data)."""
    return ascii(v)[:60]


def _num(key, text):
    try:
        v = float(text)
    except (TypeError, ValueError):
        raise BoxError(key, f"{_show(text)} is not a number") from None
    if not math.isfinite(v):
        raise BoxError(key, f"{_show(text)} is not finite")
    return v


def interval(key, spec, nominal):
    """The absolute [lo, hi] of one box entry around its nominal value."""
    if isinstance(spec, str):
        m = _REL.match(spec)
        if m:
            a, b = _num(key, m.group(1)), _num(key, m.group(2))
            if not 0 < a <= b:
                raise BoxError(key, f"{_show(spec)} needs 0 < a <= b in x[a, b]")
            return min(a * nominal, b * nominal), max(a * nominal, b * nominal)
        m = _PM.match(spec)
        if m:
            e = _num(key, m.group(1))
            if e < 0:
                raise BoxError(key, f"{_show(spec)} needs e >= 0 in +-e")
            return nominal - e, nominal + e
        raise BoxError(key, f'{_show(spec)} is not "x[a, b]", "+-e" or [lo, hi]')
    if isinstance(spec, (list, tuple)) and len(spec) == 2 and not any(isinstance(v, (bool, str)) for v in spec):
        lo, hi = _num(key, spec[0]), _num(key, spec[1])
        if not lo <= nominal <= hi:
            raise BoxError(key, f"[{lo:g}, {hi:g}] does not hold the nominal value {nominal:g}")
        return lo, hi
    raise BoxError(key, f'{_show(spec)} is not "x[a, b]", "+-e" or [lo, hi]')


def _uncertain_nominal(r, sc, key, by_name):
    """The nominal value a box entry's interval is taken around (friction_<c>: mu = tan of its angle),
    and the range its ends must keep ((lo_min, hi_max), exclusive)."""
    if key.startswith("friction_") and key[len("friction_") :] in {c.name for c in sc.contacts}:
        c = next(c for c in sc.contacts if c.name == key[len("friction_") :])
        if not (isinstance(c.friction, sp.Symbol) and c.friction.name in by_name):
            r.fail(
                f"uncertainty.{key}",
                f"contact {c.name}'s friction is not one parameter: put the interval on its parameters",
            )
        return math.tan(by_name[c.friction.name].default), (0.0, math.inf)
    if key in by_name:
        p = by_name[key]
        if p.kind == "friction":
            return p.default, (-1e-300, math.pi / 2)
        return p.default, (
            (0.0, math.inf) if p.kind in ("mass", "inertia", "bound", "positive") else (-math.inf, math.inf)
        )
    r.fail(
        f"uncertainty.{key}",
        "unknown key; expected a parameter's name or friction_<contact> (contacts: "
        f"{', '.join(c.name for c in sc.contacts)})",
    )


def _parse_uncertainty(r, data, sc):
    """The [uncertainty] table: per parameter (or friction_<contact>) an interval, "x[a, b]"
    (relative), "+-e" or [lo, hi] (absolute), checked around the defaults."""
    tbl = r.table(data, "uncertainty", required=False)
    by_name = {p.name: p for p in sc.params}
    out = {}
    for key, spec in tbl.items():
        nominal, (lo_min, hi_max) = _uncertain_nominal(r, sc, key, by_name)
        try:
            lo, hi = interval(key, spec, nominal)
        except BoxError as e:
            r.fail(f"uncertainty.{key}", e.why)
        if not (lo > lo_min and hi < hi_max):
            r.fail(
                f"uncertainty.{key}",
                f"[{lo:g}, {hi:g}] leaves the parameter's range ({'positive' if lo_min == 0 else '[0, pi/2) rad'})",
            )
        out[key] = spec if isinstance(spec, str) else [float(spec[0]), float(spec[1])]
    return out
