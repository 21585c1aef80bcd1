"""The cache of contactgen.build / load (codegen/api/cache.py): a library is loaded only when its
bytes have the SHA-256 recorded when it was compiled, the generated C only while its manifests
hold, and a cache that others may write is refused. The proof that nothing planted is loaded is
a library whose constructor creates a sentinel file: it does when loaded directly (the control),
and does not after contactgen has looked at the cache."""

import hashlib
import json
import os
import shutil
import stat
import subprocess
import sys
from pathlib import Path

import pytest

import contactgen
from contactgen.api import api
from contactgen.api import cache as cache_mod

ROOT = Path(__file__).resolve().parent.parent
PY = sys.executable
SQUEEZE_DIR = ROOT / "generated" / "squeeze"
SQUEEZE = ROOT / "scenes" / "squeeze.toml"


def in_child(code, **env):
    """Run Python code in a fresh process (a library dlopened there is not this process's)."""
    r = subprocess.run([PY, "-c", code], capture_output=True, text=True, timeout=300, env=dict(os.environ, **env))
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout.strip().splitlines()[-1])


LOAD = (
    "import json; from contactgen.api import api; sc = api.load({d!r}, cache_dir={c!r}); print(json.dumps(str(sc.so)))"
)


def load_in_child(cache):
    return Path(in_child(LOAD.format(d=str(SQUEEZE_DIR), c=str(cache))))


def planted_library(tmp_path, sentinel):
    """A shared library whose constructor creates the sentinel file when it is loaded."""
    src = tmp_path / "planted.c"
    src.write_text(
        "#include <stdio.h>\n__attribute__((constructor)) static void planted(void) {\n"
        f'  FILE *f = fopen("{sentinel}", "w"); if (f) fclose(f);\n}}\n'
    )
    so = tmp_path / "planted.so"
    subprocess.run(["cc", "-shared", "-fPIC", "-o", str(so), str(src)], check=True)
    return so


def record(so):
    rec = next(so.parent.glob(so.name.rsplit("-", 1)[0] + ".sha256"))
    digest, name = rec.read_text().split()
    return rec, digest, name


def test_the_planted_library_would_run_its_code_when_loaded(tmp_path):
    """The control: loaded directly, the planted library creates its sentinel."""
    sentinel = tmp_path / "ran"
    so = planted_library(tmp_path, sentinel)
    subprocess.run([PY, "-c", f"import ctypes; ctypes.CDLL({str(so)!r})"], check=True)
    assert sentinel.exists()


@pytest.mark.parametrize("with_record", [True, False], ids=["record_kept", "record_removed"])
def test_a_planted_library_at_the_cache_path_is_not_loaded(tmp_path, with_record):
    cache = tmp_path / "cache"
    so = load_in_child(cache)
    rec, digest, name = record(so)
    assert so.name == name and hashlib.sha256(so.read_bytes()).hexdigest() == digest
    sentinel = tmp_path / "ran"
    planted = planted_library(tmp_path, sentinel).read_bytes()
    so.write_bytes(planted)
    if not with_record:
        rec.unlink()
    again = load_in_child(cache)
    assert not sentinel.exists(), "the planted library was loaded"
    assert again == so and so.read_bytes() != planted, "the planted library was not replaced"
    assert hashlib.sha256(so.read_bytes()).hexdigest() == record(so)[1]


def test_a_tampered_library_is_detected_and_rebuilt(tmp_path):
    cache = tmp_path / "cache"
    sc = api.load(SQUEEZE_DIR, cache_dir=cache)
    so = sc.so
    stem, key = so.name.rsplit("-", 2)[0], so.name.rsplit("-", 2)[1]
    assert cache_mod.verified(so.parent, stem, key) == so
    with open(so, "ab") as fh:
        fh.write(b"\0tampered")
    assert cache_mod.verified(so.parent, stem, key) is None
    assert load_in_child(cache) == so
    assert cache_mod.verified(so.parent, stem, key) == so and not so.read_bytes().endswith(b"tampered")
    # a record that names another file (or is not one) is no record
    rec = so.parent / f"{stem}-{key}.sha256"
    rec.write_text(rec.read_text().replace(so.name, "elsewhere.so"))
    assert cache_mod.verified(so.parent, stem, key) is None


def test_tampered_generated_c_in_the_build_cache_is_generated_again(tmp_path):
    """build() compiles cached C only while its manifest holds: C edited in the cache (here with
    a constructor that would create a sentinel) is generated again, never compiled and loaded."""
    cache = tmp_path / "cache"
    code = (
        f"import json; from contactgen.api import api; sc = api.build({str(SQUEEZE)!r}, cache_dir={str(cache)!r}); "
        "print(json.dumps(str(sc.directory)))"
    )
    gen = Path(in_child(code))
    c = gen / "squeeze.c"
    original = c.read_bytes()
    sentinel = tmp_path / "ran"
    c.write_text(
        c.read_text() + "\n#include <stdio.h>\n__attribute__((constructor)) static void planted(void) "
        f'{{ FILE *f = fopen("{sentinel}", "w"); if (f) fclose(f); }}\n'
    )
    assert Path(in_child(code)) == gen
    assert not sentinel.exists(), "the tampered C was compiled and loaded"
    assert c.read_bytes() == original


@pytest.mark.parametrize("where", ["root", "lib", "library", "record"])
def test_a_cache_writable_by_others_is_refused(tmp_path, where):
    cache = tmp_path / "cache"
    so = api.load(SQUEEZE_DIR, cache_dir=cache).so
    path = {"root": cache, "lib": cache / "lib", "library": so, "record": record(so)[0]}[where]
    os.chmod(path, stat.S_IMODE(os.stat(path).st_mode) | 0o002)
    with pytest.raises(contactgen.CacheError) as e:
        api.load(SQUEEZE_DIR, cache_dir=cache)
    msg = str(e.value)
    assert "\n" not in msg and msg.startswith(f"{path}:") and "writable by others" in msg, msg
    assert f"chmod go-w {path}" in msg and "CONTACTGEN_CACHE" in msg, msg


def test_a_group_writable_cache_dir_is_refused_by_build(tmp_path):
    cache = tmp_path / "cache"
    cache.mkdir()
    os.chmod(cache, 0o770)
    with pytest.raises(contactgen.CacheError, match=r"cache: the cache directory is writable by group \(mode 0770\)"):
        api.build(SQUEEZE, cache_dir=cache)
    assert list(cache.iterdir()) == []


@pytest.mark.skipif(not hasattr(os, "geteuid") or os.geteuid() != 0, reason="needs root to chown")
def test_a_cache_dir_owned_by_another_user_is_refused(tmp_path):
    cache = tmp_path / "cache"
    cache.mkdir(mode=0o700)
    os.chown(cache, 65534, 65534)
    with pytest.raises(contactgen.CacheError, match="owned by another user"):
        api.load(SQUEEZE_DIR, cache_dir=cache)


def test_cache_directories_are_created_0700_at_every_level(tmp_path):
    cache = tmp_path / "a" / "b" / "cache"
    old = os.umask(0)  # the widest umask: the modes are contactgen's own
    try:
        sc = api.build(SQUEEZE, cache_dir=cache)
    finally:
        os.umask(old)
    dirs = [tmp_path / "a", tmp_path / "a" / "b"] + [cache] + [p for p in cache.rglob("*") if p.is_dir()]
    assert len(dirs) >= 7  # a, b, cache, lib, scenes, the entry, squeeze/
    for d in dirs:
        assert stat.S_IMODE(os.stat(d).st_mode) == 0o700, (d, oct(os.stat(d).st_mode))
    for f in (p for p in cache.rglob("*") if p.is_file()):
        assert stat.S_IMODE(os.stat(f).st_mode) & 0o077 == 0, (f, oct(os.stat(f).st_mode))
    assert sc.so.is_relative_to(cache)


def test_cache_error_is_exported_like_the_others():
    assert contactgen.CacheError is api.CacheError is cache_mod.CacheError
    assert issubclass(contactgen.CacheError, contactgen.ContactgenError)
    assert issubclass(contactgen.OutputError, contactgen.ContactgenError)


def test_a_second_load_reuses_the_verified_library(tmp_path):
    cache = tmp_path / "cache"
    first = load_in_child(cache)
    mtime = first.stat().st_mtime_ns
    assert load_in_child(cache) == first and first.stat().st_mtime_ns == mtime  # not compiled again
    shutil.rmtree(cache)
