"""The package's layout (issue 25 item 4): the import directions each subpackage's docstring
declares hold, no module of codegen/ is over 600 lines and no function over 60 (measured with ast).

The rules are read from the docstrings themselves (the "May import:" sentence of each
codegen/<pkg>/__init__.py, the "Leaves:" sentence of codegen/__init__.py), so a docstring and the
code cannot drift apart; every import is checked, the lazy ones inside functions too."""

import ast
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
CODEGEN = ROOT / "codegen"
MAX_MODULE_LINES = 600
MAX_FUNCTION_LINES = 60


# ---------------------------------------------------------------- the rules, from the docstrings


def _docstring(init):
    return ast.get_docstring(ast.parse(init.read_text())) or ""


def _units(text):
    """The contactgen.X named in a sentence (X: a subpackage or a leaf module)."""
    return set(re.findall(r"contactgen\.(\w+)", text))


def declared_rules(codegen):
    """({subpackage: the units it may import, or None for everything}, the leaves)."""
    top = " ".join(_docstring(codegen / "__init__.py").split())
    m = re.search(r"Leaves: (.*?) may be imported by every subpackage", top)
    assert m, "codegen/__init__.py: no 'Leaves: ... may be imported by every subpackage' sentence"
    leaves = _units(m.group(1))
    rules = {}
    for init in sorted(codegen.glob("*/__init__.py")):
        doc = " ".join(_docstring(init).split())
        m = re.search(r"May import: (.*?)(;|$)", doc)
        assert m, f"{init.relative_to(codegen.parent)}: its docstring has no 'May import:' sentence"
        rules[init.parent.name] = None if "everything of contactgen" in m.group(1) else _units(m.group(1))
    return rules, leaves


# ---------------------------------------------------------------- the imports, with ast


def _module_name(path, codegen):
    parts = ["contactgen"] + list(path.relative_to(codegen).with_suffix("").parts)
    is_pkg = parts[-1] == "__init__"
    if is_pkg:
        parts = parts[:-1]
    return ".".join(parts), (".".join(parts) if is_pkg else ".".join(parts[:-1]))


def _top_names(codegen):
    """What contactgen/__init__.py defines itself (__version__, ...): a leaf like errors."""
    tree = ast.parse((codegen / "__init__.py").read_text())
    out = set()
    for n in tree.body:
        if isinstance(n, ast.Assign):
            out |= {t.id for t in n.targets if isinstance(t, ast.Name)}
        elif isinstance(n, (ast.FunctionDef, ast.ClassDef)):
            out.add(n.name)
    return out


def imports(path, codegen):
    """(line, the unit imported) of every import of contactgen in a module: the unit is the first
    name under contactgen (a subpackage, a leaf module), "contactgen" for the package's own names;
    a name the package forwards lazily (contactgen.build: its __getattr__) counts as the API."""
    _, pkg = _module_name(path, codegen)
    own, found = _top_names(codegen), []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            for a in node.names:
                parts = a.name.split(".")
                if parts[0] in ("contactgen", "codegen"):
                    found.append((node.lineno, parts[1] if len(parts) > 1 else "api"))
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = pkg.split(".")[: len(pkg.split(".")) - (node.level - 1)]
                target = base + (node.module.split(".") if node.module else [])
            elif (node.module or "").split(".")[0] in ("contactgen", "codegen"):
                target = ["contactgen"] + node.module.split(".")[1:]
            else:
                continue
            if len(target) > 1:
                found.append((node.lineno, target[1]))
                continue
            for a in node.names:  # from contactgen import X / from .. import X
                sub = (codegen / a.name).is_dir() or (codegen / f"{a.name}.py").is_file()
                found.append((node.lineno, a.name if sub else ("contactgen" if a.name in own else "api")))
    return found


def violations(codegen):
    """Every import that breaks a declared direction, as 'file:line: unit imports unit (allowed: ...)'."""
    rules, leaves = declared_rules(codegen)
    out = []
    for path in sorted(codegen.rglob("*.py")):
        if "__pycache__" in path.parts:
            continue
        rel = path.relative_to(codegen)
        if rel.parts == ("__init__.py",) or rel.parts == ("__main__.py",):
            continue  # the package itself: the public names, forwarded lazily, and python -m contactgen
        unit = rel.parts[0] if len(rel.parts) > 1 else rel.stem
        if unit in rules:
            allowed = rules[unit]
            if allowed is None:
                continue
            allowed = allowed | leaves | {unit, "contactgen"}
        elif unit in leaves:
            allowed = leaves | {"contactgen"}
        else:
            out.append(f"codegen/{rel}: neither in a subpackage nor a declared leaf")
            continue
        for line, target in imports(path, codegen):
            if target not in allowed:
                out.append(f"codegen/{rel}:{line}: {unit} imports {target} (allowed: {', '.join(sorted(allowed))})")
    return out


def test_every_subpackage_declares_what_it_owns_and_may_import():
    rules, leaves = declared_rules(CODEGEN)
    assert {"scene", "derive", "emit", "api", "simulate", "cli"} <= set(rules), sorted(rules)
    assert leaves == {"errors", "resources", "budget"}, leaves
    for pkg, allowed in rules.items():
        assert allowed is None or not (allowed - set(rules) - leaves), f"{pkg} names an unknown unit: {allowed}"
    # the order the docstrings declare: each stage may import only what comes before it
    assert rules["scene"] == leaves
    assert rules["derive"] - leaves == {"scene"}
    assert rules["emit"] - leaves == {"scene", "derive"}
    assert rules["api"] - leaves == {"scene", "derive", "emit"}
    assert rules["simulate"] - leaves == {"scene", "derive", "api"}
    assert rules["cli"] is None


def test_imports_follow_the_declared_directions():
    bad = violations(CODEGEN)
    assert not bad, "imports against the layout (codegen/*/__init__.py):\n" + "\n".join(bad)


def test_nothing_but_the_entry_points_imports_the_command_line():
    users = [
        f"codegen/{p.relative_to(CODEGEN)}:{line}"
        for p in sorted(CODEGEN.rglob("*.py"))
        if "__pycache__" not in p.parts and p.relative_to(CODEGEN).parts[0] not in ("cli", "__main__.py")
        for line, target in imports(p, CODEGEN)
        if target == "cli"
    ]
    assert not users, users


def _write(root, rel, text):
    p = root / rel
    p.parent.mkdir(parents=True, exist_ok=True)
    p.write_text(text)


def test_the_check_finds_an_import_against_the_layout(tmp_path):
    """The checker itself: a scene module importing the API (lazily, inside a function), an
    emission module importing the simulator through `from .. import`, and a leaf importing a
    subpackage are each reported; the allowed imports are not."""
    cg = tmp_path / "codegen"
    _write(cg, "__init__.py", '"""x\n\nLeaves: contactgen.errors may be imported by every subpackage."""\n')
    _write(cg, "errors.py", "from .scene import data\n")
    _write(cg, "scene/__init__.py", '"""Owns the scene.\n\nMay import: contactgen.errors; nothing else."""\n')
    _write(cg, "scene/data.py", "from ..errors import E\nfrom . import other\n\ndef f():\n    from ..api import api\n")
    _write(cg, "scene/other.py", "")
    _write(cg, "emit/__init__.py", '"""Owns C.\n\nMay import: contactgen.scene, contactgen.errors."""\n')
    _write(cg, "emit/emit.py", "from ..scene import data\nfrom .. import simulate\nimport contactgen.errors\n")
    _write(cg, "api/__init__.py", '"""Owns the API.\n\nMay import: everything of contactgen."""\n')
    _write(cg, "api/api.py", "from ..emit import emit\n")
    _write(cg, "simulate/__init__.py", '"""Rollouts.\n\nMay import: contactgen.api."""\n')
    bad = violations(cg)
    assert len(bad) == 3, bad
    assert any("scene/data.py:5: scene imports api" in b for b in bad), bad
    assert any("emit/emit.py:2: emit imports simulate" in b for b in bad), bad
    assert any("errors.py:1: errors imports scene" in b for b in bad), bad


# ---------------------------------------------------------------- sizes


def module_lines(path):
    return len(path.read_text().splitlines())


def long_functions(path, limit=MAX_FUNCTION_LINES):
    """(name, lines) of every function or method (nested ones too) longer than limit lines, from its
    `def` to its last line (the docstring counts; decorators do not)."""
    out = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            n = node.end_lineno - node.lineno + 1
            if n > limit:
                out.append((f"{node.name} (line {node.lineno})", n))
    return out


def _sources():
    return [p for p in sorted(CODEGEN.rglob("*.py")) if "__pycache__" not in p.parts]


def test_no_module_is_over_600_lines():
    big = {str(p.relative_to(ROOT)): module_lines(p) for p in _sources() if module_lines(p) > MAX_MODULE_LINES}
    assert not big, f"modules over {MAX_MODULE_LINES} lines (split them by job): {big}"


def test_no_function_is_over_60_lines():
    big = {str(p.relative_to(ROOT)): long_functions(p) for p in _sources() if long_functions(p)}
    assert not big, f"functions over {MAX_FUNCTION_LINES} lines (split them by job): {big}"


@pytest.mark.parametrize("body_lines, flagged", [(58, False), (59, True)])
def test_the_function_measure_counts_from_def_to_the_last_line(tmp_path, body_lines, flagged):
    """def + docstring + body_lines: 60 lines pass, 61 fail; a nested function is measured too."""
    f = tmp_path / "m.py"
    inner = "    def inner():\n" + "".join(f"        x{i} = {i}\n" for i in range(body_lines)) + "        return 0\n"
    f.write_text('def outer():\n    """doc"""\n' + inner + "    return inner\n")
    # outer: def, doc, inner's def, body_lines, inner's return, return = body_lines + 5
    names = [n for n, _ in long_functions(f)]
    assert any(n.startswith("outer") for n in names) == (body_lines + 5 > 60)
    assert any(n.startswith("inner") for n in names) == flagged  # def + body_lines + return
    assert module_lines(f) == body_lines + 5


def test_the_public_names_resolve_where_the_docs_show_them():
    """`from contactgen import ...` (every name contactgen forwards lazily), contactgen.simulate and
    the modules the docs name keep working after the move into subpackages."""
    import importlib

    import contactgen

    public = list(contactgen._API) + list(contactgen._TRACK) + ["SceneError", "PlanFileError"]
    missing = [n for n in public if not hasattr(contactgen, n)]
    assert not missing, f"contactgen has no {missing}"
    assert issubclass(contactgen.StatusError, contactgen.ContactgenError)
    for mod in ("contactgen.simulate", "contactgen.api.sweep", "contactgen.api.robust", "contactgen.cli.cli"):
        importlib.import_module(mod)
    from contactgen.api.robust import BoxError

    assert issubclass(BoxError, contactgen.ContactgenError)
