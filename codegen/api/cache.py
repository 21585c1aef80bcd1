"""The cache of contactgen.build / load: private directories and libraries verified before loading.

Every directory contactgen creates in the cache is created 0700 (each level it creates). A
cache directory or file that another user owns, or that group or others may write, is refused
(CacheError, one line naming the path and the fix): whoever can write there could put code
in the process that loads it.

A compiled library is recorded when it is compiled: STEM-KEY.sha256 holds its SHA-256 and its
file name STEM-KEY-HASH16.so (one line in sha256sum's format, written atomically), so each
record names a file by its content. Before a library is returned for loading its bytes are
hashed and compared with the record; a missing or different record, a file that is not a
regular file, or a hash that differs means it is compiled again, never loaded.
"""

import hashlib
import os
import re
import shutil
import stat
import tempfile
from pathlib import Path

from ..errors import ContactgenError
from ..emit import output
from ..emit.output import file_bytes


class CacheError(ContactgenError):
    """A cache directory or file that others could change, or a library that cannot be verified."""


FIX = "set CONTACTGEN_CACHE (or cache_dir=) to a directory of your own"


def check(path, what="cache directory"):
    """Refuse (CacheError) a path another user owns or that group or others may write."""
    if not hasattr(os, "getuid"):
        return path
    try:
        st = os.stat(path)
    except OSError as e:
        raise CacheError(f"{path}: the {what} cannot be read ({e.strerror}); {FIX}") from None
    if st.st_uid != os.getuid():
        raise CacheError(f"{path}: the {what} is owned by another user (uid {st.st_uid}); {FIX}")
    if st.st_mode & 0o022:
        who = "group and others" if st.st_mode & 0o022 == 0o022 else "group" if st.st_mode & 0o020 else "others"
        raise CacheError(
            f"{path}: the {what} is writable by {who} (mode {stat.S_IMODE(st.st_mode):04o}); "
            f"fix: chmod go-w {path}, or {FIX}"
        )
    return path


def private_dir(path):
    """Directory path, each level that does not exist created 0700; path itself checked."""
    path = Path(path)
    missing = []
    p = path
    while not p.exists() and p != p.parent:
        missing.append(p)
        p = p.parent
    for d in reversed(missing):
        try:
            os.mkdir(d, 0o700)
            os.chmod(d, 0o700)  # whatever the umask
        except FileExistsError:
            pass
        except OSError as e:
            raise CacheError(f"{d}: cannot create the cache directory ({e.strerror}); {FIX}") from None
    if not path.is_dir():
        raise CacheError(f"{path}: the cache directory is not a directory; {FIX}")
    return check(path)


def check_tree(root, top):
    """Check top and every directory and file under it (top inside root, root checked too)."""
    check(root)
    top = Path(top)
    check(top)
    for dirpath, dirnames, filenames in os.walk(top):
        for n in dirnames:
            check(Path(dirpath) / n)
        for n in filenames:
            check(Path(dirpath) / n, "cache file")


def record_path(out_dir, stem, key):
    return Path(out_dir) / f"{stem}-{key}.sha256"


def verified(out_dir, stem, key):
    """The recorded library of STEM-KEY when its bytes have the recorded hash, else None."""
    rec = record_path(out_dir, stem, key)
    data = file_bytes(rec)
    if data is None:
        return None
    check(rec, "cache file")
    m = re.fullmatch(rf"([0-9a-f]{{64}})  ({re.escape(stem)}-{key}-([0-9a-f]{{16}})\.so)\n", data.decode("latin-1"))
    if not m or m.group(1)[:16] != m.group(3):
        return None
    so = Path(out_dir) / m.group(2)
    lib = file_bytes(so)
    if lib is None:
        return None
    check(so, "cache file")
    return so if hashlib.sha256(lib).hexdigest() == m.group(1) else None


def install(tmp, out_dir, stem, key):
    """Put the library compiled as tmp in the cache under its content's name and record it
    (both atomically); returns its path."""
    os.chmod(tmp, 0o700)
    digest = hashlib.sha256(file_bytes(tmp) or b"").hexdigest()
    so = Path(out_dir) / f"{stem}-{key}-{digest[:16]}.so"
    try:
        os.replace(tmp, so)
    except OSError as e:
        raise CacheError(
            f"{so}: a library in the cache that does not match its record cannot be replaced ({e.strerror}); remove it"
        ) from None
    fd, rtmp = tempfile.mkstemp(prefix=f".{stem}-{key}.", suffix=".sha256", dir=out_dir)
    with os.fdopen(fd, "w", encoding="ascii") as fh:
        fh.write(f"{digest}  {so.name}\n")
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(rtmp, record_path(out_dir, stem, key))
    return so


def make_private(top):
    """Directories 0700 and files 0600 under top (a fresh entry before it enters the cache)."""
    os.chmod(top, 0o700)
    for dirpath, dirnames, filenames in os.walk(top):
        for n in dirnames:
            os.chmod(Path(dirpath) / n, 0o700)
        for n in filenames:
            os.chmod(Path(dirpath) / n, 0o600)


def valid_entry(root, entry, prefix):
    """Whether a cache entry holds the generated C of prefix as contactgen wrote it: every
    directory in it with its manifest and nothing else (codegen/emit/output.py), all private."""
    gen = entry / prefix
    if not (entry.is_dir() and (gen / f"{prefix}.c").is_file() and (gen / f"{prefix}.h").is_file()):
        return False
    check_tree(root, entry)
    return all(d.is_dir() and not d.is_symlink() and output.foreign(d) is None for d in entry.iterdir())


def replace_entry(tmp, entry, prefix):
    """Move a fresh entry into place: over nothing, or over one that is not as generated."""
    try:
        os.replace(tmp, entry)
        return
    except OSError:
        if valid_entry(entry.parent.parent, entry, prefix):  # another process built it first: use theirs
            return
    bad = Path(tempfile.mkdtemp(prefix=f".{entry.name}.bad-", dir=entry.parent))
    try:
        os.replace(entry, bad / "entry")  # our own private cache: what does not match is discarded
    except FileNotFoundError:
        pass
    shutil.rmtree(bad, ignore_errors=True)
    try:
        os.replace(tmp, entry)
    except OSError:
        if not valid_entry(entry.parent.parent, entry, prefix):
            raise
