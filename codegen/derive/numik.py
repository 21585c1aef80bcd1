"""Numeric inverse kinematics: an arm's joints where SymPy finds no closed form
(or `[path] ik = "numeric"` forces it), solved at run time by damped Newton.

The constraints F(x, s) = 0 are the arm's fixed contacts (fingertip at the object's point, the
object's pose and any given joint substituted as expressions in s), in the unknown joints x. A
redundant arm (one joint more than constraints) adds the centring equation n(x, s) . (x - c) = 0,
n the null vector of dF/dx (its signed minors): the stationarity of |x - c|^2 / 2 on F = 0.

Run time (the generated C): Levenberg-Marquardt, (J^T J + lambda I) dx = -J^T F, at most IK_MAXIT
iterations from a seed; a continuation from the start of the range (the generation's seed, a
solution near path.branch with the default parameters) in at most IK_STEPS steps, each step's seed
the previous solution moved by x' ds. q' and q'' by the implicit function theorem:
J x' = -F_s, J x'' = -(d/ds (J x' + F_s) at fixed x'), from SymPy's derivatives, solved in C.
Statuses: SINGULAR where J's condition estimate (min |pivot| / max |pivot| of its elimination
with partial pivoting) is below IK_RCOND; DOMAIN where it does not converge, the solution is
farther than IK_JUMP (in each coordinate) from its seed, or det J has another sign than at the
generation's seed (a lost branch: an RR arm's elbow flipped).
"""

import math

import numpy as np
import sympy as sp

from ..errors import SceneError
from ..scene.numeric import as_expr
from ..scene.scene import S

# the solver's constants: runtime/cc_ik.h's CC_IK_* (tests/test_cc_ik.py checks they agree)
IK_MAX = 8  # the most unknowns of one system
IK_MAXIT = 40
IK_STEPS = 16
IK_JUMP = 0.5
IK_RCOND = 1e-9
IK_TOL_EPS = 64.0  # convergence: max |F| <= IK_TOL_EPS * eps * (1 + max |x|)
SEED_GRID = 8


class IkArm:
    """One arm's numeric inverse kinematics: the unknown joints, F, and its derivatives."""

    def __init__(self, scene, arm, unknown, eqs, centre):
        self.arm, self.unknown, self.scene = arm, list(unknown), scene
        self.params = [scene.symbols[p.name] for p in scene.params]
        n = len(unknown)
        # tan and cot differentiate into large cancelling terms near their poles (as generate._derivatives)
        eqs = [
            as_expr(e).replace(sp.tan, lambda a: sp.sin(a) / sp.cos(a)).replace(sp.cot, lambda a: sp.cos(a) / sp.sin(a))
            for e in eqs
        ]
        if len(eqs) == n - 1 and centre is not None:
            J0 = sp.Matrix(eqs).jacobian(sp.Matrix(unknown))
            null = [(-1) ** k * J0[:, [c for c in range(n) if c != k]].det() for k in range(n)]
            eqs.append(sum(nk * (u - centre[str(u)]) for nk, u in zip(null, unknown)))
        elif len(eqs) != n:
            raise SceneError(
                scene.file,
                f"path.branch.{arm.name}",
                f"numeric inverse kinematics needs as many "
                f"constraints as unknown joints ({', '.join(map(str, unknown))}): the fixed "
                f"contacts give {len(eqs)}; give joints in path.given or a centre in "
                f"path.ik_centre.{arm.name}",
            )
        if len(eqs) > IK_MAX:
            raise SceneError(
                scene.file,
                f"path.branch.{arm.name}",
                f"numeric inverse kinematics solves at most {IK_MAX} unknowns at once (runtime/cc_ik.h "
                f"CC_IK_MAX), {arm.name} has {len(eqs)}: give joints in path.given",
            )
        self.F = sp.Matrix(eqs)
        self.J = self.F.jacobian(sp.Matrix(unknown))
        self.Fs = self.F.diff(S)
        self.dx = [sp.Symbol(f"_ikd_{u}", real=True) for u in unknown]
        h = self.J * sp.Matrix(self.dx) + self.Fs
        self.R2 = h.jacobian(sp.Matrix(unknown)) * sp.Matrix(self.dx) + h.diff(S)
        args = [S] + list(unknown) + self.params
        self._fj = sp.lambdify(args, [list(self.F), self.J.tolist()], "math", docstring_limit=0)
        self._fs = sp.lambdify(args, list(self.Fs), "math", docstring_limit=0)
        self._r2 = sp.lambdify(args + self.dx, list(self.R2), "math", docstring_limit=0)
        self._range = sp.lambdify(self.params, list(scene.s_range), "math", docstring_limit=0)
        self.seed = None  # at the start of the range with the defaults (solve_arm)
        self.sign = 0.0  # the sign of det J there: the branch
        self._cache = {}
        self.funcs = [_ik_function(self, i, k) for k in range(3) for i in range(n)]

    def expr(self, i, k=0):
        """The joint i (k = 0), its first or second derivative in s, as a function of s and the parameters."""
        return self.funcs[k * len(self.unknown) + i](S, *self.params)

    # -- the algorithm of the generated C, in Python (generation's checks) -----------------------
    def newton(self, s, x0, pv):
        x = np.array(x0, dtype=float)
        lam = 1e-3
        f, J = self._eval(s, x, pv)
        for _ in range(IK_MAXIT):
            if np.max(np.abs(f)) <= IK_TOL_EPS * 2.2e-16 * (1 + np.max(np.abs(x))):
                break
            A = J.T @ J
            dx = np.linalg.solve(A + lam * np.diag(np.diag(A) + 1e-300), -J.T @ f)
            f2, J2 = self._eval(s, x + dx, pv)
            if np.max(np.abs(f2)) < np.max(np.abs(f)):
                x, f, J, lam = x + dx, f2, J2, max(lam / 10, 1e-12)
            else:
                lam *= 10
        else:
            raise ValueError("numeric inverse kinematics did not converge")
        return x, J

    def _eval(self, s, x, pv):
        f, J = self._fj(s, *x, *pv)
        return np.array(f, dtype=float), np.array(J, dtype=float)

    def derivs(self, s, x, J, pv):
        d1 = np.linalg.solve(J, -np.array(self._fs(s, *x, *pv), dtype=float))
        d2 = np.linalg.solve(J, -np.array(self._r2(s, *x, *pv, *d1), dtype=float))
        return d1, d2

    def solve_at(self, s, pv, s0):
        """(x, x', x'') at s by continuation (the C's algorithm: steps of at most span / IK_STEPS,
        each seeded by x' ds, refused beyond IK_JUMP) from s0, or from the nearest s already solved
        with these parameters (the generation's many checks); ValueError where it fails."""
        key = (s, tuple(pv))
        if key in self._cache:
            return self._cache[key]
        done = self._cache.setdefault(tuple(pv), {})
        if not done:
            x, J = self.newton(s0, self.seed, pv)
            if np.sign(np.linalg.det(J)) != self.sign:
                raise ValueError("numeric inverse kinematics lost its branch")
            done[s0] = (x, J)
        near = min(done, key=lambda t: abs(t - s))
        x, J = done[near]
        h_max = max(self._span(pv), 1e-300) / IK_STEPS
        steps = int(math.ceil(abs(s - near) / h_max)) if s != near else 0
        for k in range(1, steps + 1):
            sk = near + (s - near) * k / steps
            d1, _ = self.derivs(sk - (s - near) / steps, x, J, pv)
            pred = x + d1 * (s - near) / steps
            x, J = self.newton(sk, pred, pv)
            if np.max(np.abs(x - pred)) > IK_JUMP or np.sign(np.linalg.det(J)) != self.sign:
                raise ValueError("numeric inverse kinematics lost its branch")
        rc = _rcond(J)
        if not rc >= IK_RCOND:
            raise ValueError("singular constraint Jacobian")
        d1, d2 = self.derivs(s, x, J, pv)
        out = (x, d1, d2)
        if len(self._cache) > 4096:
            self._cache.clear()
        self._cache[key] = out
        self._cache.setdefault(tuple(pv), {})[s] = (x, J)
        return out

    def _span(self, pv):
        a, b = self._range(*pv)
        return float(b) - float(a)

    def start(self, pv):
        return float(self._range(*pv)[0])


def _rcond(J):
    """min |pivot| / max |pivot| of Gaussian elimination with partial pivoting (the C's estimate)."""
    A = np.array(J, dtype=float).copy()
    n = A.shape[0]
    piv = []
    for c in range(n):
        r = c + int(np.argmax(np.abs(A[c:, c])))
        A[[c, r]] = A[[r, c]]
        piv.append(abs(A[c, c]))
        if A[c, c] == 0:
            return 0.0
        for rr in range(c + 1, n):
            A[rr, c:] -= A[rr, c] / A[c, c] * A[c, c:]
    return min(piv) / max(piv)


def _ik_function(ik, i, k):
    """A SymPy function of (s, parameters...) whose value is joint i's k-th derivative in s (lambdify
    calls _imp_), and whose derivative in s is the next one."""
    name = f"ik_{ik.arm.name}_{ik.unknown[i]}" + ("", "_d1", "_d2")[k]

    def imp(s, *pv):
        return float(ik.solve_at(float(s), [float(v) for v in pv], ik.start(pv))[k][i])

    def fdiff(self, argindex=1):
        if argindex != 1 or k == 2:
            raise sp.ArgumentIndexError(self, argindex)
        return ik.funcs[(k + 1) * len(ik.unknown) + i](*self.args)

    return type(
        name, (sp.Function,), {"_imp_": staticmethod(imp), "fdiff": fdiff, "nargs": 1 + len(ik.params), "is_real": True}
    )


def is_ik(e):
    """True where an expression holds a numeric joint (then it has no C spelling of its own)."""
    return any(hasattr(type(f), "_imp_") and type(f).__name__.startswith("ik_") for f in as_expr(e).atoms(sp.Function))


def solve_arm(scene, kin, arm, unknown, known, how, subs0, s0):
    """Numeric inverse kinematics for `unknown` (arm's joints): known gets their functions of s.
    The seed: the solution nearest path.branch of those found from a grid of starts. Returns the IkArm."""
    f = scene.file
    mine = [(c, ck) for c, ck in zip(scene.contacts, kin.contacts) if arm.name in (c.point_body, c.edge_body)]
    sliding = [c.name for c, _ in mine if c.mode != "fixed" or c.edge_body == arm.name]
    if sliding:
        raise SceneError(
            f,
            f"contact {sliding[0]}",
            f"numeric inverse kinematics of arm {arm.name} handles "
            "fixed contacts of its points only: give the joints in path.given",
        )
    eqs = [e.subs(known) for _, ck in mine for e in ck.position]
    eqs = [sp.expand(e) for e in eqs if e.free_symbols & set(unknown)]
    ik = IkArm(scene, arm, unknown, eqs, getattr(scene, "ik_centre", {}).get(arm.name))
    pv = [subs0[p] for p in ik.params]
    start = _seed(ik, scene.branches.get(arm.name, {}), pv, s0)
    x, J = ik.newton(s0, start, pv)
    ik.seed, ik.sign = list(x), float(np.sign(np.linalg.det(J)))
    _check_range(scene, ik)
    for i, u in enumerate(unknown):
        known[u] = ik.expr(i)
        how[str(u)] = "numeric inverse kinematics at contact " + ", ".join(c.name for c, _ in mine)
    return ik


def _seed(ik, hint, pv, s0):
    """The solution at s0 nearest the hint (joint = value) of those from a grid of starts; refused
    when several are found and there is no hint (as for closed forms' branches)."""
    import itertools

    f, who = ik.scene.file, ik.arm.name
    grid = [-math.pi + 2 * math.pi * (k + 0.5) / SEED_GRID for k in range(SEED_GRID)]
    found = []
    for start in itertools.product(*[[hint[str(u)]] if str(u) in hint else grid for u in ik.unknown]):
        try:
            x, J = ik.newton(s0, start, pv)
        except (ValueError, np.linalg.LinAlgError, ZeroDivisionError, OverflowError):
            continue
        if not np.all(np.isfinite(x)) or not _rcond(J) >= IK_RCOND:
            continue
        x = np.array([math.remainder(v, 2 * math.pi) if r else v for v, r in zip(x, _revolute(ik))])
        if not any(np.max(np.abs(x - y)) < 1e-6 for y in found):
            found.append(x)
    if not found:
        raise SceneError(
            f,
            f"path.branch.{who}",
            f"numeric inverse kinematics found no solution for "
            f"{', '.join(map(str, ik.unknown))} at the start of the range (s = {s0:g}) with the "
            f"default parameters: the {who} cannot reach",
        )
    if len(found) > 1 and not hint:
        listing = "; ".join(", ".join(f"{u} = {v:.4g}" for u, v in zip(ik.unknown, x)) for x in found[:4])
        raise SceneError(
            f,
            f"path.branch.{who}",
            f"{len(found)} branches ({listing}) at s = {s0:g}: choose one "
            f"with path.branch.{who} = {{ joint = value near the start }}",
        )
    return min(found, key=lambda x: sum((x[i] - hint[str(u)]) ** 2 for i, u in enumerate(ik.unknown) if str(u) in hint))


def _revolute(ik):
    """Per unknown: a revolute joint (its angle is taken mod 2 pi among the seeds)."""
    kind = {j.name: j.type for j in ik.arm.joints}
    return [kind[str(u)] == "revolute" for u in ik.unknown]


def _check_range(scene, ik, n=41):
    """The run-time algorithm succeeds over the range (n points) with the defaults and every case's
    parameters, and at every case's start and goal with its parameters."""
    from ..scene import numeric

    sets = [("default parameters", [p.default for p in scene.params])]  # (label, values[, case's ends])
    base = {scene.symbols[p.name]: p.default for p in scene.params}
    for c in scene.cases:
        sub = dict(base)
        for k, v in c.parameters.items():
            sub[scene.symbols[k]] = numeric.real(v, base, 15)
        ends = [numeric.real(e, sub, 15) for e in (c.start[0], c.goal[0])]
        sets.append((f"parameters of case {c.name}", [sub[p] for p in ik.params], ends))
    for label, pv, *ends in sets:
        s0 = ik.start(pv)
        span = ik._span(pv)
        for s in [s0 + span * k / (n - 1) for k in range(n)] + (ends[0] if ends else []):
            try:
                ik.solve_at(s, pv, s0)
            except (ValueError, np.linalg.LinAlgError, ZeroDivisionError, OverflowError) as exc:
                raise SceneError(
                    scene.file,
                    f"path.branch.{ik.arm.name}",
                    f"numeric inverse kinematics of arm {ik.arm.name} fails at s = {s:.6g} with the {label}: {exc}",
                ) from None
