"""Reach at generation: the path's closed forms exist over the whole range and at every case's
start and goal, with the defaults and with every case's parameters, or the scene is refused.

The generated C returns DOMAIN where a closed form of q(s) is out of its reach (a square root's
argument below 0, an asin/acos argument outside [-1, 1], a log's at most 0: Path.reach and
emit._reach_conds) or a contact is off its edge (tau outside [0, 1]: physics.md section 3, the apex
touches the face only while 0 < d / sin(theta) < 2l). Each of these is a margin, >= 0 where the C
answers: the argument itself, 1 - |c|, tau and 1 - tau. Margins are evaluated in float64
(lambdify to `math`), never at arbitrary precision.

Along the range: REACH_POINTS evenly spaced samples; where a margin's sign changes between two
samples the boundary is refined by bisection (to ~1e-12 relative). An unreachable interval wider
than the spacing h = (end - start) / (REACH_POINTS - 1) always holds a sample, so it is always found;
a narrower one is found where it sits at a local minimum of the sampled margin (a golden-section
minimisation over the two intervals around each of the MAX_DIPS lowest sampled local minima).
A margin is accepted down to -REACH_TOL (relative to the size of the argument's terms for a square
root or log; absolute for the dimensionless 1 - |c| and tau): a range that ends exactly where a
closed form ends (the paper's asin(d/(2l))) rounds either way and is accepted.
"""

import math
from dataclasses import dataclass

import sympy as sp

from ..errors import SceneError
from .kinematics import Q_O
from ..scene.scene import S

REACH_POINTS = 201
REACH_TOL = 1e-9
MAX_DIPS = 8
BISECT_STEPS = 80
DIP_STEPS = 80
WHY = {
    "nonneg": "a square root's argument below 0",
    "unit": "an asin/acos argument outside [-1, 1]",
    "pos": "a log's argument at most 0",
}


@dataclass
class Margin:
    """One condition of the C's DOMAIN test: >= 0 where the C answers."""

    who: str  # "arm NAME", "the object's pose" or "contact NAME"
    what: str  # the cause, for the message
    kind: str  # "arm", "object" or "contact"


@dataclass
class Finding:
    """Where a margin is below -REACH_TOL: s in [lo, hi], the worst value found at s_worst."""

    margin: Margin
    label: str  # "default parameters" or "parameters of case NAME"
    case: int | None
    lo: float
    hi: float
    s_worst: float
    worst: float
    state: str | None = None  # "start" or "goal" of the case; None: the range


def _lambdify(args, exprs):
    return sp.lambdify(args, exprs, "math", docstring_limit=0)


def _floats(f, *a):
    """f(*a) as floats; None where the math module refuses (a square root of a negative number...)."""
    try:
        return [float(v) for v in f(*a)]
    except (ValueError, ZeroDivisionError, OverflowError, TypeError):
        return None


def _owner(scene, coord):
    for arm in scene.arms:
        if any(j.name == coord for j in arm.joints):
            return f"arm {arm.name}", "arm"
    return "the object's pose", "object"


class Margins:
    """The margins of the path's closed forms (Path.reach) and of the contacts on segment edges,
    evaluated together at s: `slack(s, vals)` is each margin plus its tolerance (< 0 where the C says
    DOMAIN, NaN where the value is not a finite number), `raw(s, vals)` the margins themselves."""

    def __init__(self, scene, kin, pth):
        params = [scene.symbols[p.name] for p in scene.params]
        self.items, self._kinds, args, terms = [], [], [], []
        for e, kind, coord in pth.reach:
            who, cls = _owner(scene, coord)
            self.items.append(Margin(who, f"{WHY[kind]} in {coord}", cls))
            self._kinds.append(kind)
            args.append(e)
            # the size the tolerance is relative to: the largest of the argument's constant part and
            # the rest (the terms themselves would print the argument twice)
            terms.append(
                sp.Add(*[x for x in e.args if S not in x.free_symbols]) if isinstance(e, sp.Add) else sp.Integer(0)
            )
        self._args = args + terms
        self._reach = _lambdify([S] + params, self._args) if args else None
        self._one = {}  # index -> its own function, made where the joint one fails
        qsyms = list(Q_O) + list(kin.q_r)
        taus = []
        for c, ck in zip(scene.contacts, kin.contacts):
            if ck.tau is not None:
                edge = f"{c.edge_body}.{c.edge}"
                self.items.append(
                    Margin(f"contact {c.name}", f"before the start of its edge {edge} (tau < 0)", "contact")
                )
                self.items.append(Margin(f"contact {c.name}", f"past the end of its edge {edge} (tau > 1)", "contact"))
                taus.append(ck.tau)
        self._qf = _lambdify([S] + params, pth.q) if taus else None
        self._tauf = _lambdify(qsyms + params, taus) if taus else None
        self._params = params

    def _reach_values(self, s, vals):
        if self._reach is None:
            return []
        v = _floats(self._reach, s, *vals)
        if v is not None:
            return v
        out = []
        for i, e in enumerate(self._args):
            if i not in self._one:
                self._one[i] = _lambdify([S] + self._params, [e])
            x = _floats(self._one[i], s, *vals)
            out.append(math.nan if x is None else x[0])
        return out

    def _both(self, s, vals):
        v = self._reach_values(s, vals)
        n = len(self._kinds)
        raw, slack = [], []
        for i, kind in enumerate(self._kinds):
            if kind == "unit":
                m, scale = 1.0 - abs(v[i]), 1.0
            else:
                m, scale = v[i], max(abs(v[i]), abs(v[n + i]), abs(v[i] - v[n + i]))
            raw.append(m)
            slack.append(m + REACH_TOL * (scale if math.isfinite(scale) else 1.0))
        if self._tauf is not None:
            q = _floats(self._qf, s, *vals)
            tau = _floats(self._tauf, *q, *vals) if q is not None else None
            for x in tau if tau is not None else [math.nan] * ((len(self.items) - n) // 2):
                raw += [x, 1.0 - x]
                slack += [x + REACH_TOL, 1.0 - x + REACH_TOL]
        return raw, slack

    def slack(self, s, vals):
        return self._both(s, vals)[1]

    def raw(self, s, vals):
        return self._both(s, vals)[0]


def _bisect(g, good, bad):
    """The boundary between s = good (g >= 0) and s = bad (g < 0); NaN counts as bad."""
    for _ in range(BISECT_STEPS):
        mid = 0.5 * (good + bad)
        if mid in (good, bad) or abs(bad - good) <= 1e-13 * max(1.0, abs(mid)):
            break
        v = g(mid)
        if v >= 0:
            good = mid
        else:
            bad = mid
    return good


def _dip(g, lo, hi):
    """Golden-section minimisation of g on [lo, hi] (NaN counts as +inf): (s, g(s)) at the lowest
    point it evaluated."""

    def h(s):
        v = g(s)
        return v if math.isfinite(v) else math.inf

    r = (math.sqrt(5.0) - 1.0) / 2.0
    a, b = lo, hi
    c, d = b - r * (b - a), a + r * (b - a)
    fc, fd = h(c), h(d)
    best = min((fc, c), (fd, d))
    for _ in range(DIP_STEPS):
        if b - a <= 1e-13 * max(1.0, abs(a), abs(b)):
            break
        if fc <= fd:
            b, d, fd = d, c, fc
            c = b - r * (b - a)
            fc = h(c)
            best = min(best, (fc, c))
        else:
            a, c, fc = c, d, fd
            d = a + r * (b - a)
            fd = h(d)
            best = min(best, (fd, d))
    return best[1], best[0]


def grid(lo, hi, n=REACH_POINTS):
    ss = [lo + (hi - lo) * i / (n - 1) for i in range(n)]
    ss[-1] = hi
    return ss


def scan(g, lo, hi, n=REACH_POINTS, vs=None):
    """An interval [a, b] of [lo, hi] where g < 0, with (s, g(s)) at its worst point, or None: the
    first run of negative samples, its ends bisected; with none, a dip between samples around the
    lowest sampled local minima. vs: g at grid(lo, hi, n) if already known."""
    ss = grid(lo, hi, n)
    vs = [g(s) for s in ss] if vs is None else vs
    bad = [i for i, v in enumerate(vs) if v < 0]
    if not bad:
        return _scan_dips(g, ss, vs)
    i = bad[0]
    j = i
    while j + 1 < n and vs[j + 1] < 0:
        j += 1
    a = lo if i == 0 else _left_end(g, ss, vs, i)
    b = hi if j == n - 1 else _right_end(g, ss, vs, j)
    k = min(range(i, j + 1), key=lambda t: vs[t])
    return a, b, ss[k], vs[k]


def _left_end(g, ss, vs, i):
    return ss[i] if not math.isfinite(vs[i - 1]) else _bisect(g, ss[i - 1], ss[i])


def _right_end(g, ss, vs, j):
    return ss[j] if not math.isfinite(vs[j + 1]) else _bisect(g, ss[j + 1], ss[j])


def _scan_dips(g, ss, vs):
    """No sample is bad: look between the samples around the lowest sampled local minima."""
    n = len(ss)
    mins = []
    for i in range(n):
        left = vs[i - 1] if i > 0 else math.inf
        right = vs[i + 1] if i + 1 < n else math.inf
        if not (math.isfinite(vs[i]) and vs[i] <= left and vs[i] <= right):
            continue
        rise = [v for v in (left, right) if math.isfinite(v)]
        if rise and max(rise) - vs[i] > 1e-12 * max(1.0, abs(vs[i])):  # not a flat stretch's rounding
            mins.append(i)
    for i in sorted(mins, key=lambda t: (vs[t], t))[:MAX_DIPS]:
        lo, hi = ss[max(i - 1, 0)], ss[min(i + 1, n - 1)]
        s, v = _dip(g, lo, hi)
        if v < 0:
            return _bisect(g, lo, s), _bisect(g, hi, s), s, v
    return None


def param_sets(scene):
    """(label, case index or None, parameter values in the scene's order, the range's ends and each
    case's start and goal s at them): the defaults and each case (its overrides evaluated with the
    defaults, as scene.py checks them). One lambdify, evaluated in float64."""
    params = [scene.symbols[p.name] for p in scene.params]
    names = [p.name for p in scene.params]
    ends = [scene.s_range[0], scene.s_range[1]] + [st[0] for c in scene.cases for st in (c.start, c.goal)]
    over = [(i, names.index(k), v) for i, c in enumerate(scene.cases) for k, v in c.parameters.items()]
    f = _lambdify(params, ends + [v for _, _, v in over])
    base = [float(p.default) for p in scene.params]
    at_base = _nan_safe(f, base, len(ends) + len(over))
    sets = [("default parameters", None, base, at_base[: len(ends)])]
    for i, c in enumerate(scene.cases):
        vals = list(base)
        for (ci, k, _), v in zip(over, at_base[len(ends) :]):
            if ci == i:
                vals[k] = v
        sets.append((f"parameters of case {c.name}", i, vals, _nan_safe(f, vals, len(ends) + len(over))[: len(ends)]))
    return sets


def _nan_safe(f, vals, n):
    v = _floats(f, *vals)
    return [math.nan] * n if v is None else v


def findings(scene, kin, pth):
    """What the check refuses, in the order it reports it: every case's start and goal with its
    parameters (a Finding with lo = hi = that s), then the range with the defaults and with each
    case's parameters (the first unreachable interval of each margin). Empty when all is reachable."""
    mg = Margins(scene, kin, pth)
    out = []
    if not mg.items:
        return out
    sets = param_sets(scene)
    for label, ci, vals, at in sets[1:]:
        for what, s in (("start", at[2 + 2 * ci]), ("goal", at[3 + 2 * ci])):
            raw = mg.raw(s, vals)
            for m, g, v in zip(mg.items, mg.slack(s, vals), raw):
                if g < 0:
                    out.append(Finding(m, label, ci, s, s, s, v, what))
    seen = []
    for label, ci, vals, (lo, hi, *_) in sets:
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi) or vals in seen:
            continue  # scene.py refuses it, or the parameters are an earlier set's (a case without overrides)
        seen.append(vals)
        cols = list(zip(*[mg.slack(s, vals) for s in grid(lo, hi)]))
        for i, m in enumerate(mg.items):
            r = scan(lambda s, i=i, vals=vals: mg.slack(s, vals)[i], lo, hi, vs=list(cols[i]))
            if r is not None:
                a, b, sw, _ = r
                out.append(Finding(m, label, ci, a, b, sw, mg.raw(sw, vals)[i]))
    return out


def _cause(f):
    m = f.margin
    if m.kind == "contact":
        return f"{m.who} is {m.what}"
    if m.kind == "arm":
        return f"{m.who}: {m.what}"
    return f"{m.what}"


def message(scene, f):
    """(key, one line) for a Finding."""
    m = f.margin
    if f.state is not None:
        c, what = scene.cases[f.case], f.state
        beyond = {
            "arm": "beyond the arm's reach",
            "object": "where the path (the object's pose) is not defined",
            "contact": "where a contact is off its edge",
        }[m.kind]
        return (
            f"case[{f.case}].{what}",
            f"case {c.name}: its {what} s = {f.lo:.9g} is {beyond} "
            f"(reach margin {f.worst:.3g} at s = {f.s_worst:.9g} with its parameters: {_cause(f)})",
        )
    key = "path.range" if f.case is None else f"case[{f.case}].parameters"
    head = {
        "arm": "the arm cannot reach the path",
        "object": "the path (the object's pose) is not defined",
        "contact": f"{m.who} is off its edge",
    }[m.kind]
    fix = {
        "arm": "move the arm or shorten the range",
        "object": "shorten the range",
        "contact": "shorten the range to where the contact holds",
    }[m.kind]
    return (
        key,
        f"{head} for s in [{f.lo:.9g}, {f.hi:.9g}] with the {f.label} (reach margin {f.worst:.3g} "
        f"at s = {f.s_worst:.9g}: {_cause(f)}): {fix}",
    )


def check(scene, kin, pth):
    """Refuse the scene, in one line naming the case or the range, where the C would say DOMAIN."""
    found = findings(scene, kin, pth)
    if found:
        key, text = message(scene, found[0])
        raise SceneError(scene.file, key, text)
