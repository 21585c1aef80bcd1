"""The public API is type-hinted and mypy accepts it (pyproject.toml's [tool.mypy]); ruff lint finds nothing."""

import inspect
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
# the modules whose public functions, classes and methods are the Python API (contactgen.__init__)
PUBLIC = ("api.api", "api.native", "api.results", "api.planfile", "api.track")


def _public_callables(mod):
    for name, obj in vars(mod).items():
        if name.startswith("_") or getattr(obj, "__module__", None) != mod.__name__:
            continue
        if inspect.isfunction(obj):
            yield name, obj
        elif inspect.isclass(obj) and not issubclass(obj, tuple):
            for m, f in vars(obj).items():
                f = f.fget if isinstance(f, property) else getattr(f, "__func__", f)
                if inspect.isfunction(f) and (not m.startswith("_") or m == "__init__"):
                    yield f"{name}.{m}", f


@pytest.mark.parametrize("module", PUBLIC)
def test_every_public_function_is_fully_annotated(module):
    import importlib

    mod = importlib.import_module(f"contactgen.{module}")
    missing = []
    for name, f in _public_callables(mod):
        sig = inspect.signature(f)
        params = [p for p in sig.parameters.values() if p.name not in ("self", "cls")]
        if sig.return_annotation is inspect.Signature.empty or any(
            p.annotation is inspect.Parameter.empty for p in params
        ):
            missing.append(name)
    assert not missing, f"contactgen.{module}: not fully annotated: {missing}"


def test_mypy_accepts_the_public_api():
    r = subprocess.run([sys.executable, "-m", "mypy"], cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stdout + r.stderr


def test_ruff_finds_nothing():
    """Lint: pyflakes, pycodestyle and bugbear (pyproject.toml's [tool.ruff])."""
    r = subprocess.run(
        [sys.executable, "-m", "ruff", "check", "codegen", "tests", "bench", "examples", "embedded"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert r.returncode == 0, r.stdout + r.stderr


def test_ruff_format_leaves_the_code_as_it_is():
    """Formatting: `ruff format --check` (pyproject.toml's [tool.ruff], line length 120)."""
    r = subprocess.run(
        [sys.executable, "-m", "ruff", "format", "--check", "codegen", "tests", "bench", "examples", "embedded"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert r.returncode == 0, r.stdout + r.stderr
