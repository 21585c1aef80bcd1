"""The Python API's reference (docs/api-reference.md), written from the signatures and docstrings.

`python -m contactgen.cli.api_doc --write` rewrites the file; tests/test_docs.py fails when it is
stale, so a public function, method or field added or changed is in the reference.
"""

import inspect
import sys
from pathlib import Path

HEAD = """# Python API reference

Written from the code by `python -m contactgen.cli.api_doc --write` (do not edit; `tests/test_docs.py`
fails when it is stale). The guide with examples is [python-api.md](python-api.md).

Types in the signatures: `Params` is None (the scene's defaults), a mapping of parameter fields
to change (an unknown field is a KeyError naming it), or a struct from `Scene.params()`; `State`
is a start or goal, s (at rest) or (s, s_dot); `ArrayLike` and `NDArray` are NumPy's.

"""

# (what the user writes, the object) in the order of the page
FUNCTIONS = ("build", "load")
CLASSES = (
    "Scene",
    "Plan",
    "Bounds",
    "PathValues",
    "Phase",
    "Controls",
    "Case",
    "Switch",
    "Samples",
    "Tracker",
    "TrackConfig",
    "TrackResult",
    "TrackRun",
)
ERRORS = (
    "ContactgenError",
    "SceneError",
    "StatusError",
    "CompileError",
    "CacheError",
    "OutputError",
    "PlanFileError",
    "PaperModeWarning",
)


def _obj(name):
    import contactgen
    from ..api import api
    from .. import errors

    for where in (api, errors):
        if hasattr(where, name):
            return getattr(where, name)
    return getattr(contactgen, name)


def _doc(obj):
    return inspect.cleandoc(obj.__doc__) if obj.__doc__ else "(no docstring)"


def _ann(a):
    return a if isinstance(a, str) else inspect.formatannotation(a)


def _sig(name, f):
    """name(arg: type = default, ...) -> type, the annotations as written (postponed: strings)."""
    try:
        sig = inspect.signature(f)
    except (TypeError, ValueError):
        return f"{name}(...)"
    args = []
    for p in sig.parameters.values():
        if p.name in ("self", "cls"):
            continue
        a = ("**" if p.kind is p.VAR_KEYWORD else "*" if p.kind is p.VAR_POSITIONAL else "") + p.name
        if p.annotation is not p.empty:
            a += f": {_ann(p.annotation)}"
        if p.default is not p.empty:
            a += f" = {p.default!r}" if p.annotation is not p.empty else f"={p.default!r}"
        args.append(a)
    ret = "" if sig.return_annotation is sig.empty else f" -> {_ann(sig.return_annotation)}"
    return f"{name}({', '.join(args)}){ret}"


def _members(cls):
    """Public methods and properties defined by the class (its own, in source order)."""
    out = []
    for m, v in vars(cls).items():
        if m.startswith("_") and m != "__init__":
            continue
        if isinstance(v, property):
            out.append((m, "property", v.fget))
        elif isinstance(v, staticmethod):
            out.append((m, "staticmethod", v.__func__))
        elif inspect.isfunction(v):
            out.append((m, "method", v))
    return out


def _fields(cls):
    f = getattr(cls, "_fields", None) or [x.name for x in getattr(cls, "__dataclass_fields__", {}).values()]
    return list(f)


def _class(name, cls):
    parts = [f"## `contactgen.{name}`", "", _doc(cls), ""]
    fields = _fields(cls)
    if fields:
        parts += ["Fields: " + ", ".join(f"`{x}`" for x in fields) + ".", ""]
    for m, kind, f in _members(cls):
        if m == "__init__":
            if fields:
                continue
            parts += [f"- `{_sig(name, f)}`", ""]
            continue
        head = f"`{name.lower()}.{m}`" if kind == "property" else f"`{name.lower()}.{_sig(m, f)}`"
        if kind == "staticmethod":
            head = f"`{name}.{_sig(m, f)}`"
        doc = " ".join(_doc(f).split()) if f.__doc__ else ""
        parts += [f"- {head}" + (f": {doc}" if doc else ""), ""]
    return parts


def render():
    parts = [HEAD.rstrip("\n"), "", "## Functions", ""]
    for n in FUNCTIONS:
        f = _obj(n)
        parts += [f"### `contactgen.{_sig(n, f)}`", "", _doc(f), ""]
    for n in CLASSES:
        parts += _class(n, _obj(n))
    parts += ["## Errors and warnings", ""]
    for n in ERRORS:
        e = _obj(n)
        base = e.__mro__[1].__name__
        parts += [f"- `contactgen.{n}` ({base}): " + " ".join(_doc(e).split()), ""]
    return "\n".join(parts).rstrip("\n") + "\n"


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    text = render()
    if argv == ["--write"]:
        f = Path(__file__).resolve().parents[2] / "docs" / "api-reference.md"
        f.write_text(text)
        print(f"wrote {f}")
    else:
        sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
