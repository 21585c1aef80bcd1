"""A free arm: a scene with no [[contact]] and no [object] is an arm moving
along a path its joints give in [path.given] (docs/scene-format.md, "A free arm"). Its s''
bounds are the arm's own limits (codegen/scene/limits.py: vmax, amax, tmax with its links' dynamics
and payload) within |s''| <= Theta.

The derivation and the runtime work on an object with contacts; a free arm is lowered onto them
before the scene is parsed: an object that stays at the origin (x = y = theta = 0, mass and
inertia 1) held against gravity by two frictionless fixed contacts `hold1`, `hold2` at the
points g -+ perp(g) (relative to the object's centre; perp a quarter turn) of an environment line
`hold` with the normal -g (two contacts: the runtime wants G_c^T of rank 3, the object's motion
fixed by its contacts). Their forces are then m |g| / 2 each along -g whatever s, s_dot and s''
are: the object adds no constraint on s'' (its dynamics rows hold for every s''), and its forces
are not on the arm (no term in the joints' torques). The generated C shows these contacts
(NAME_contacts).

With a zero gravity written as numbers the line is horizontal (the force is then 0); a gravity
of parameters that are zero at run time gives a zero normal: the bounds are SINGULAR there.
"""

HOLD = "hold"  # the environment's edge
HOLDS = ("hold1", "hold2")  # the object's points, the environment's points and the contacts
OBJECT_COORDS = ("x", "y", "theta")


def is_free(data):
    """A free arm: neither [[contact]] nor [object] in the TOML data."""
    return "contact" not in data and "object" not in data


def _fail(r, key, msg):
    r.fail(key, msg)


def _gravity(data):
    env = data.get("environment")
    g = env.get("gravity", [0, -9.81]) if isinstance(env, dict) else [0, -9.81]
    return g if isinstance(g, list) and len(g) == 2 else [0, -9.81]  # (scene.py refuses a bad one)


def _hold_geometry(g):
    """(the two points, normal) of the hold: g -+ perp(g), the normal -g (TOML values: numbers or
    expression strings)."""
    if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in g):
        gx, gy = (0, -1) if g[0] == 0 and g[1] == 0 else g
        return [[gx + gy, gy - gx], [gx - gy, gy + gx]], [-gx, -gy]
    gx, gy = (f"({v})" for v in g)
    pts = [[f"{gx} + {gy}", f"{gy} - {gx}"], [f"{gx} - {gy}", f"{gy} + {gx}"]]
    return pts, [f"-{gx}", f"-{gy}"]


def _check_path(r, data):
    pa = data.get("path")
    if not isinstance(pa, dict):
        return
    why = "a free arm (no [[contact]], no [object]) has no object"
    if "s" in pa:
        _fail(r, "path.s", f"{why}: omit path.s and give every joint in path.given as an expression in s")
    for k in ("waypoints", "pose"):
        if k in pa:
            _fail(r, f"path.{k}", f"{why}: the waypoints and the pose are the object's; give the joints in path.given")
    given = pa.get("given")
    if isinstance(given, dict):
        for c in OBJECT_COORDS:
            if c in given:
                _fail(r, f"path.given.{c}", f"{why}: path.given names the arm's joints")
    branch = pa.get("branch")
    if isinstance(branch, dict) and "object" in branch:
        _fail(r, "path.branch.object", f"{why} to choose a branch of")
    given = given if isinstance(given, dict) else {}
    for j in _joint_names(data):
        if j not in given:
            _fail(r, f"path.given.{j}", "missing: a free arm's path gives every joint as an expression in s")


def _joint_names(data):
    """The joints' names of well-formed [[arm]] tables (scene.py refuses the others)."""
    arms = data.get("arm")
    for a in arms if isinstance(arms, list) else []:
        joints = a.get("joints") if isinstance(a, dict) else None
        for j in joints if isinstance(joints, list) else []:
            if isinstance(j, dict) and isinstance(j.get("name"), str):
                yield j["name"]


def _check_env(r, env):
    for k, names in (("points", HOLDS), ("edges", (HOLD,))):
        tbl = env.get(k)
        for n in names:
            if isinstance(tbl, dict) and n in tbl:
                _fail(
                    r,
                    f"environment.{k}.{n}",
                    f"a free arm's environment keeps the name {n!r} for the support of its (unused) object",
                )


def lower(r, data):
    """(data, free): the TOML data of a free arm lowered onto a held object (module doc), else the
    data unchanged. r is scene._Reader (its fail names the file and the key)."""
    if "contact" in data and "object" not in data:
        return data, False  # scene.py: object missing
    if "object" in data and "contact" not in data:
        _fail(
            r,
            "contact",
            "missing: expected an array of tables [[contact]]; a free arm (an arm with no contacts) "
            "has no [object] either: remove it (a held object is the arm's payload)",
        )
    if not is_free(data):
        return data, False
    if not data.get("arm"):
        _fail(r, "arm", "missing: a scene without [[contact]] and [object] is a free arm: give its [[arm]]")
    _check_path(r, data)
    env = data.get("environment", {})
    if not isinstance(env, dict) or any(not isinstance(env.get(k, {}), dict) for k in ("points", "edges")):
        return data, False  # scene.py refuses it
    _check_env(r, env)
    points, normal = _hold_geometry(_gravity(data))
    out = dict(data)
    env = dict(env)
    env["points"] = {**env.get("points", {}), **dict(zip(HOLDS, points))}
    env["edges"] = {**env.get("edges", {}), HOLD: {"point": points[0], "normal": normal}}
    out["environment"] = env
    out["object"] = {"mass": 1, "inertia": 1, "points": dict(zip(HOLDS, points))}
    out["contact"] = [
        {"name": n, "point": f"object.{n}", "edge": f"environment.{HOLD}", "mode": "fixed", "at": f"environment.{n}"}
        | {"friction": 0}
        for n in HOLDS
    ]
    pa = dict(data.get("path", {})) if isinstance(data.get("path"), dict) else data.get("path")
    if isinstance(pa, dict):
        given = pa.get("given", {})
        pa["given"] = {**given, **{c: 0 for c in OBJECT_COORDS}} if isinstance(given, dict) else given
        out["path"] = pa
    return out, True
