"""Saved plans: Plan.save(path) and Plan.load(path, scene) in one versioned JSON schema.

A plan file (format "contactgen-plan", version 1) holds what the plan is and where it came from:

    {"format": "contactgen-plan", "version": 1,
     "scene": {"name": "paper_pr", "precision": "double", "sha256": "<the generated .c and .h>",
               "file": "scenes/paper_pr.toml", "toml": "<the scene file's text>"},
     "mode": "consistent", "params": {"w": 0.1, ...}, "start": [s, s_dot], "goal": [s, s_dot],
     "dt": 0.001, "status": "OK", "phase": "NONE", "duration": 1.23, "fail": [s, s_dot],
     "switches": [{"kind": "...", "t": ..., "s": ..., "s_dot": ...}],
     "knots": {"t": [...], "s": [...], "s_dot": [...], "s_ddot": [...]}}

The names are the API's (s_dot, s_ddot). Numbers are written as repr (a double reads back
bit for bit; a float build's knots are float32 values, exact in a double). Loading checks
everything before it is used: the format and version, the scene it was planned for (its name,
precision and generated C's SHA-256: a plan is only valid for the C that planned it), every
parameter by name (unknown and missing names refused), finite numbers, equal knot counts, knot
times that start at 0 and never decrease. Each mistake is a PlanFileError naming the file and the key.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from .api import Plan, Scene

FORMAT, VERSION = "contactgen-plan", 1
MAX_BYTES = 1 << 28  # a plan file larger than this is refused before it is read
RESULT_INTS = ("cb_status", "direct_status", "retreat_candidates", "retreat_last")


class PlanFileError(ValueError):
    """A plan file that cannot be read or does not fit the scene (names the file and the key)."""


def scene_digest(scene: Scene) -> str:
    """SHA-256 of the scene's generated C (NAME.c then NAME.h)."""
    h = hashlib.sha256()
    for f in (scene.directory / f"{scene.name}.c", scene.directory / f"{scene.name}.h"):
        h.update(f.read_bytes())
    return h.hexdigest()


def to_dict(plan: Plan) -> dict[str, Any]:
    """The plan as the schema's dict."""
    sc = plan._scene
    ctx, p, cfg = plan._keep[:3]
    return {
        "format": FORMAT,
        "version": VERSION,
        "scene": {
            "name": sc.name,
            "precision": sc.real,
            "sha256": scene_digest(sc),
            **({"file": sc.scene_file, "toml": sc.scene_text} if sc.scene_text is not None else {}),
        },
        "mode": plan.mode,
        "params": sc.param_dict(p),
        "start": list(plan.start or ()),
        "goal": list(plan.goal or ()),
        "dt": float(cfg.dt),
        "robust": len(plan._keep) > 3 and plan._keep[3] is not None,  # planned on robust bounds (Scene.robust)
        "status": plan.status_name,
        "phase": plan.phase_name,
        "duration": plan.duration,
        "fail": [plan.fail_s, plan.fail_sd],
        "result": {k: getattr(plan, k) for k in RESULT_INTS},
        "switches": [{"kind": w.name, "t": w.t, "s": w.s, "s_dot": w.s_dot} for w in plan.switches],
        "knots": {k: [float(x) for x in getattr(plan, k)] for k in ("t", "s", "s_dot", "s_ddot")},
    }


def save(plan: Plan, path: str | os.PathLike[str]) -> Path:
    """Write the plan to path (JSON; replaced atomically)."""
    path = Path(path)
    text = json.dumps(to_dict(plan), indent=1, allow_nan=False) + "\n"
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(text)
    tmp.replace(path)
    return path


class _Reader:
    """Typed access to the file's dict, each mistake a PlanFileError naming the file and key."""

    def __init__(self, path, data):
        self.path, self.data = path, data

    def fail(self, key, why):
        raise PlanFileError(f"{self.path}: {key}: {why}")

    def get(self, obj, key, kind, name=None):
        name = name or key
        if not isinstance(obj, dict) or key not in obj:
            self.fail(name, "missing")
        v = obj[key]
        if kind is float:
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                self.fail(name, f"expected a finite number, got {v!r:.60}")
            return float(v)
        if kind is int and (isinstance(v, bool) or not isinstance(v, int)):
            self.fail(name, f"expected an integer, got {v!r:.60}")
        if kind not in (float, int) and not isinstance(v, kind):
            self.fail(name, f"expected {kind.__name__}, got {type(v).__name__}")
        return v

    def pair(self, obj, key):
        v = self.get(obj, key, list)
        if len(v) != 2:
            self.fail(key, f"expected [s, s_dot], got {len(v)} numbers")
        return tuple(self.get({key: x}, key, float, f"{key}[{i}]") for i, x in enumerate(v))

    def numbers(self, obj, key, name):
        v = self.get(obj, key, list, name)
        a = np.array([self.get({"x": x}, "x", float, f"{name}[{i}]") for i, x in enumerate(v)], dtype=float)
        return a


def read(path: str | os.PathLike[str]) -> _Reader:
    """The file as a checked reader of its dict (format and version checked)."""
    path = Path(path)
    try:
        if path.stat().st_size > MAX_BYTES:
            raise PlanFileError(f"{path}: larger than {MAX_BYTES} bytes: not a plan file")
        data = json.loads(path.read_text(), parse_constant=lambda c: None)
    except OSError as e:
        raise PlanFileError(f"{path}: cannot read it: {e.strerror or e}") from None
    except (ValueError, UnicodeDecodeError) as e:
        raise PlanFileError(f"{path}: not JSON ({e})") from None
    r = _Reader(path, data)
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        r.fail("format", f"expected {FORMAT!r}: not a contactgen plan file")
    if r.get(data, "version", int) != VERSION:
        r.fail("version", f"{data['version']} is not a version this contactgen reads ({VERSION})")
    return r


def _check_scene(r, scene, digest=True):
    d = r.get(r.data, "scene", dict)
    want = {"name": scene.name, "precision": scene.real}
    for k, v in want.items():
        if r.get(d, k, str, f"scene.{k}") != v:
            r.fail(f"scene.{k}", f"the plan is for {d[k]!r}, the scene given is {v!r}")
    if r.get(d, "sha256", str, "scene.sha256") != scene_digest(scene) and digest:
        r.fail("scene.sha256", f"the plan was made with other generated C than {scene.directory}: plan again")


def _params(r, scene):
    given = r.get(r.data, "params", dict)
    unknown = sorted(set(given) - set(scene.param_names))
    missing = [k for k in scene.param_names if k not in given]
    if unknown:
        r.fail(f"params.{unknown[0]}", f"not a parameter of {scene.name}")
    if missing:
        r.fail(f"params.{missing[0]}", "missing")
    return {k: r.get(given, k, float, f"params.{k}") for k in scene.param_names}


def _knots(r):
    kn = r.get(r.data, "knots", dict)
    arrs = [r.numbers(kn, k, f"knots.{k}") for k in ("t", "s", "s_dot", "s_ddot")]
    if len({len(a) for a in arrs}) != 1:
        r.fail("knots", f"the arrays have different lengths {[len(a) for a in arrs]}")
    t = arrs[0]
    if len(t) and (t[0] != 0.0 or np.any(np.diff(t) < 0)):  # a switch repeats its time (s'' jumps)
        r.fail("knots.t", "expected times from 0, never decreasing")
    return np.stack(arrs, axis=1) if len(t) else np.zeros((0, 4))


def load(path: str | os.PathLike[str], scene: Scene, digest: bool = True) -> Plan:
    """The Plan saved at path, for scene (a contactgen Scene: the one it was planned with; with
    digest=False, one of the same name and precision whose C may differ, e.g. to draw the plan)."""
    from . import api

    r = read(path)
    _check_scene(r, scene, digest)
    params = scene.params(**_params(r, scene))
    mode = r.get(r.data, "mode", str)
    if mode not in scene.modes:
        r.fail("mode", f"{mode!r} is not a mode ({', '.join(scene.modes)})")
    start, goal = r.pair(r.data, "start"), r.pair(r.data, "goal")
    dt = r.get(r.data, "dt", float)
    knots = _knots(r)
    res = _result(r, scene, knots)
    ffi = scene.ffi
    traj = ffi.new("cc_knot[]", max(len(knots), 1))
    for i, (t, s, sd, sdd) in enumerate(knots):
        traj[i].t, traj[i].s, traj[i].sd, traj[i].sdd = t, s, sd, sdd
    ctx = ffi.new(f"{scene.name}_cc_ctx *")
    ctx.p, ctx.mode = params, scene.modes[mode]
    smin, smax = scene.range(params)
    cfg = scene.config(smin, smax, dt)
    plan = api.Plan(scene, traj, len(knots), res, (ctx, params, cfg, None))
    plan.mode, plan.start, plan.goal = mode, start, goal
    return plan


def _result(r, scene, knots):
    """A cc_result of the file's status, duration, switches and counts."""
    res = scene.ffi.new("cc_result *")
    names = {v: k for k, v in _status_codes(scene).items()}
    status = r.get(r.data, "status", str)
    if status not in names:
        r.fail("status", f"{status!r} is not a planner status")
    res.status = names[status]
    res.duration = r.get(r.data, "duration", float)
    res.n_knots = len(knots)
    res.fail_s, res.fail_sd = r.pair(r.data, "fail")
    for k in RESULT_INTS:
        setattr(res, k, r.get(r.get(r.data, "result", dict), k, int, f"result.{k}"))
    sw = r.get(r.data, "switches", list)
    if len(sw) > len(res.sw):
        r.fail("switches", f"{len(sw)} switch points: at most {len(res.sw)}")
    kinds = {v: k for k, v in _switch_kinds().items()}
    for i, w in enumerate(sw):
        kind = r.get(w, "kind", str, f"switches[{i}].kind")
        if kind not in kinds:
            r.fail(f"switches[{i}].kind", f"{kind!r} is not a switch kind")
        res.sw[i].kind = kinds[kind]
        res.sw[i].t, res.sw[i].s = (r.get(w, k, float, f"switches[{i}].{k}") for k in ("t", "s"))
        res.sw[i].sd = r.get(w, "s_dot", float, f"switches[{i}].s_dot")
    res.n_switch = len(sw)
    phase = r.get(r.data, "phase", str)
    phases = {v: k for k, v in _phase_names().items()}
    if phase not in phases:
        r.fail("phase", f"{phase!r} is not a planner phase")
    res.phase = phases[phase]
    return res


def _status_codes(scene):
    from . import api

    return dict(api.STATUS_NAMES)


def _switch_kinds():
    from . import api

    return dict(api.SWITCH_NAMES)


def _phase_names():
    from . import api

    return dict(api.PHASE_NAMES)
