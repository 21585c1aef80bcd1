"""Where the package's data lives: the Jinja templates, the runtime C and the CMake package.

Installed from a wheel, they are data subpackages of `contactgen`
(contactgen/templates, contactgen/runtime, contactgen/cmake; see pyproject.toml's
package-dir) and are found with importlib.resources. In the source tree (the
repository, or an editable install, whose package directory is codegen/) they
are the repository's top-level templates/, runtime/ and cmake/.

Every function returns a real directory (a wheel is always unpacked by pip;
a zipped import of the package is not supported: the C compiler needs files).
"""

from importlib import resources as _ir
from pathlib import Path

_SOURCE_ROOT = Path(__file__).resolve().parent.parent


def _data_dir(name):
    pkg = _ir.files(__package__)  # the package's own directory
    d = pkg / name
    if d.is_dir():
        return Path(str(d))
    src = _SOURCE_ROOT / name  # source tree: codegen/../<name>
    if src.is_dir():
        return src
    raise FileNotFoundError(
        f"contactgen's {name}/ is missing: neither {d} nor {src} exists (a broken installation: reinstall the package)"
    )


def templates_dir():
    """The Jinja2 templates of the generated C (scene.h.j2, scene.c.j2, macros.j2)."""
    return _data_dir("templates")


def runtime_dir():
    """The scene-independent runtime C (the phase-plane integrator and its helpers)."""
    return _data_dir("runtime")


def runtime_sources():
    """Every runtime/cc_*.c, sorted: link them all (the runtime may split into more files)."""
    return sorted(runtime_dir().glob("cc_*.c"))


def runtime_headers():
    """The public runtime/cc_*.h, sorted: the ones an API declares (private *_int.h headers, which the
    runtime's own files include, are left out)."""
    return sorted(h for h in runtime_dir().glob("cc_*.h") if not h.name.endswith("_int.h"))


def cmake_dir():
    """The CMake package (contactgenConfig.cmake): pass it to find_package as contactgen_DIR."""
    return _data_dir("cmake")


def vec_source():
    """The C loops of the Python API's vectorized calls (codegen/vec.c)."""
    f = Path(str(_ir.files(__package__) / "vec.c"))
    if not f.is_file():
        raise FileNotFoundError(f"contactgen's vec.c is missing ({f}): reinstall the package")
    return f
