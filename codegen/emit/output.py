"""Output that never removes what contactgen did not write.

Every directory contactgen generates (NAME/, NAME_f32/, NAME_baked/) holds a manifest,
`.contactgen-manifest`: one line `SHA-256  file name` per file it wrote there (the format of
`sha256sum`, so `sha256sum -c .contactgen-manifest` checks it), sorted by name, after two
comment lines; no time stamps, no paths, byte-identical for the same files.

A directory is ours when it holds a manifest, every file in it is listed there with the
same hash, and nothing else is in it (a listed file may be missing). Writing over a
directory that is not ours is refused (OutputError, one line naming the directory and how
to proceed) unless `force`. The new set is written into a temporary directory beside the
target and swapped in with one renameat2(RENAME_EXCHANGE) (a kill at any moment leaves the
complete old or the complete new set; concurrent writers of the same scene both succeed).
The set swapped out is checked again, file by file, before anything of it is removed: only
files that are ours are deleted, so a file that appeared between the check and the swap
is kept, in NAME.kept/ (or NAME.kept-2/, ...) beside the target, and reported.

`contactgen runtime -o DIR` shares DIR with the user's files: it keeps its own manifest,
`.contactgen-runtime-manifest`, and overwrites a file only when that manifest lists it with
its hash (each file exchanged in, the one swapped out checked again the same way).
"""

import ctypes
import ctypes.util
import errno
import hashlib
import os
import re
import shutil
import stat
import sys
import tempfile
from pathlib import Path

MANIFEST = ".contactgen-manifest"
RUNTIME_MANIFEST = ".contactgen-runtime-manifest"
_HEADER = (
    "# contactgen: the files it wrote in this directory and their SHA-256 (sha256sum -c checks them);\n"
    "# contactgen replaces this directory only while they are unchanged and nothing else is in it\n"
)
_LINE = re.compile(r"([0-9a-f]{64})  ([^/\0\n]+)")
_RENAME_NOREPLACE, _RENAME_EXCHANGE, _AT_FDCWD = 1, 2, -100


class OutputError(Exception):
    """Writing would replace files contactgen did not write (one line, exit 2 on the command line)."""


def sha256(data):
    return hashlib.sha256(data if isinstance(data, bytes) else data.encode("utf-8")).hexdigest()


def manifest_text(contents):
    """The manifest of {file name: text}: deterministic, no time stamps, no paths."""
    return _HEADER + "".join(f"{sha256(contents[n])}  {n}\n" for n in sorted(contents))


def with_manifest(contents, name=MANIFEST):
    """contents and its manifest, as {file name: text}."""
    out = dict(contents)
    out[name] = manifest_text(contents)
    return out


def read_manifest(path):
    """{file name: hash} of a manifest, or None when it is missing or not one of ours."""
    try:
        text = file_bytes(path)
        text = text.decode("utf-8") if text is not None else None
    except UnicodeDecodeError:
        return None
    if text is None or not text.startswith("# contactgen"):
        return None
    listed = {}
    for ln in text.splitlines():
        if ln.startswith("#"):
            continue
        m = _LINE.fullmatch(ln)
        if not m:
            return None
        listed[m.group(2)] = m.group(1)
    return listed


def file_bytes(path):
    """The bytes of a regular file (a symbolic link is not followed), or None."""
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_NONBLOCK", 0))
    except OSError:
        return None
    try:
        if not stat.S_ISREG(os.fstat(fd).st_mode):
            return None
        chunks = []
        while True:
            b = os.read(fd, 1 << 20)
            if not b:
                return b"".join(chunks)
            chunks.append(b)
    except OSError:
        return None
    finally:
        os.close(fd)


def file_hash(path):
    data = file_bytes(path)
    return None if data is None else sha256(data)


def _ours(path, listed, manifest=MANIFEST):
    """Whether a file in a directory of ours was written by contactgen (unchanged since)."""
    name = path.name
    if name == manifest:
        return path.is_file() and not path.is_symlink()
    return name in listed and file_hash(path) == listed[name]


def foreign(d, manifest=MANIFEST):
    """Why directory d is not ours (a short phrase), or None when it is."""
    listed = read_manifest(d / manifest)
    if listed is None:
        return f"contactgen did not write it (no {manifest} there)"
    try:
        entries = sorted(d.iterdir())
    except OSError as e:
        return f"cannot be read ({e.strerror})"
    extra = [p.name for p in entries if p.name != manifest and p.name not in listed]
    if extra:
        return f"holds files contactgen did not write ({', '.join(extra[:4])}{', ...' if len(extra) > 4 else ''})"
    edited = [p.name for p in entries if not _ours(p, listed, manifest)]
    if edited:
        return f"holds files changed since contactgen wrote them ({', '.join(edited[:4])})"
    return None


def refusal(d, reason, how="write elsewhere with another -o, or pass --force to replace it"):
    return f"{d}: {reason}; nothing was changed: {how}"


# -- renames ---------------------------------------------------------------------------------


def _renameat2(a, b, flags):
    """renameat2(2); False where the system or the file system does not have it."""
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
        fn = libc.renameat2
    except (OSError, AttributeError):
        return False
    fn.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_uint]
    if fn(_AT_FDCWD, os.fsencode(a), _AT_FDCWD, os.fsencode(b), flags) == 0:
        return True
    err = ctypes.get_errno()
    if err in (errno.EINVAL, errno.ENOSYS, errno.EOPNOTSUPP):
        return False
    raise OSError(err, os.strerror(err), str(b))


def exchange(a, b):
    """Swap two paths atomically (RENAME_EXCHANGE); False where unsupported."""
    return _renameat2(a, b, _RENAME_EXCHANGE)


def rename_noreplace(a, b):
    """Rename a to b unless b exists (FileExistsError then)."""
    if _renameat2(a, b, _RENAME_NOREPLACE):
        return
    if os.path.lexists(b):
        raise FileExistsError(errno.EEXIST, "exists", str(b))
    os.rename(a, b)


# -- removing only what is ours ----------------------------------------------------------------


def _warn(message):
    print(f"warning: {message}", file=sys.stderr, flush=True)


def keep_aside(d, target, warn=_warn):
    """Move directory d (what is left of an old set: files contactgen did not write) to
    TARGET.kept (or .kept-2, ...) beside target, and report where it went."""
    left = sorted(p.name for p in d.iterdir())
    for i in range(1, 1000):
        kept = target.with_name(f"{target.name}.kept" + (f"-{i}" if i > 1 else ""))
        try:
            rename_noreplace(d, kept)
        except (FileExistsError, IsADirectoryError, NotADirectoryError):
            continue
        except OSError as e:
            if e.errno in (errno.EEXIST, errno.ENOTEMPTY):
                continue
            raise
        warn(
            f"{target}: files contactgen did not write appeared while it wrote there "
            f"({', '.join(left[:4])}{', ...' if len(left) > 4 else ''}); they were kept in {kept}"
        )
        return kept
    warn(f"{target}: files contactgen did not write were kept in {d}")
    return d


def remove_ours(d, target, force=False, warn=_warn, manifest=MANIFEST):
    """Remove a swapped-out set d: its files that are ours (and our unfinished .part files),
    then d; whatever else it holds is kept aside (keep_aside). With force, all of it."""
    if force:
        shutil.rmtree(d, ignore_errors=True)
        return None
    listed = read_manifest(d / manifest) or {}
    parts = {f".{n}.part" for n in list(listed) + [manifest]}
    for p in sorted(d.iterdir()):
        mine = p.name in parts and p.is_file() and not p.is_symlink()
        if mine or (p.name != manifest and _ours(p, listed, manifest)):
            p.unlink()
    if (d / manifest).is_file() and not (d / manifest).is_symlink():
        (d / manifest).unlink()
    try:
        d.rmdir()
        return None
    except OSError:
        return keep_aside(d, target, warn)


# -- writing a directory -----------------------------------------------------------------------


def tmp_prefix(target):
    return f".{target.name}.tmp-"


def remove_stale_temporaries(target, warn=_warn):
    """Temporaries of writers that died (their pid is gone) are removed: what is ours in them."""
    parent = target.parent
    if not parent.is_dir():
        return
    for p in parent.glob(tmp_prefix(target) + "*"):
        m = re.fullmatch(re.escape(tmp_prefix(target)) + r"(\d+)-\w+(-old)?", p.name)
        if not m or not p.is_dir() or p.is_symlink():
            continue
        pid = int(m.group(1))
        if pid == os.getpid():  # this process's (its threads'), or a dead one's of the same pid: left
            continue
        try:
            os.kill(pid, 0)
            alive = True
        except ProcessLookupError:
            alive = False
        except PermissionError:
            alive = True
        if not alive:
            remove_ours(p, target, warn=warn)


def _write_file(path, text):
    """text as file path, complete or not at all (written as .NAME.part, then renamed)."""
    part = path.with_name(f".{path.name}.part")
    with open(part, "w", encoding="utf-8", newline="") as fh:
        fh.write(text)
        fh.flush()
        os.fsync(fh.fileno())
    os.rename(part, path)


def before_swap(target):
    """Called between the check of the target and the swap (tests inject a race here)."""


def write_atomically(target, files, force=False, warn=_warn):
    """Write {name: text} and its manifest as the complete contents of directory `target`,
    swapped in at once. A target that is not ours is refused (OutputError) unless force."""
    target = Path(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    remove_stale_temporaries(target, warn)
    existed = check_target(target, force)
    files = with_manifest(files)
    tmp = Path(tempfile.mkdtemp(prefix=tmp_prefix(target) + f"{os.getpid()}-", dir=target.parent))
    try:
        _write_file(tmp / MANIFEST, files[MANIFEST])  # first: a killed writer's temporary is recognised
        for name, text in files.items():
            if name != MANIFEST:
                _write_file(tmp / name, text)
        os.chmod(tmp, 0o755)
        before_swap(target)
        _install(tmp, target, force, warn, existed)
    except BaseException:
        if tmp.exists():  # before the swap our new files, after it the old set: only ours is removed
            remove_ours(tmp, target, warn=warn)
        raise


def check_target(target, force):
    if target.is_symlink() or (target.exists() and not target.is_dir()):
        raise OutputError(
            f"{target}: exists and is not a directory; nothing was changed: write elsewhere with another -o"
        )
    if not force and target.is_dir():
        why = foreign(target)
        if why:
            raise OutputError(refusal(target, why))
    return target.is_dir()


def _install(tmp, target, force, warn, checked):
    """Put the complete set tmp at target; the set swapped out is removed as far as it is ours.
    checked: whether the target was a directory when it was checked (else it is checked now)."""
    for _ in range(3):
        if not checked and (target.is_dir() or target.is_symlink()):
            checked = check_target(target, force)  # it appeared meanwhile: ours (another writer) or refused
        if target.is_dir() and not target.is_symlink():
            if exchange(tmp, target):
                remove_ours(tmp, target, force, warn)  # tmp now holds the old set
                return
            old = tmp.with_name(tmp.name + "-old")  # fallback: two renames, a short window
            os.rename(target, old)
            os.rename(tmp, target)
            remove_ours(old, target, force, warn)
            return
        try:
            rename_noreplace(tmp, target)
            return
        except FileExistsError:
            pass
        except OSError as e:
            if e.errno not in (errno.EEXIST, errno.ENOTEMPTY):
                raise
        checked = False
    raise OutputError(f"{target}: keeps changing while contactgen writes it; nothing was changed: try again")


# -- copying files into a directory the user shares (contactgen runtime -o DIR) ---------------


def _check_shared(d, files, listed, manifest):
    """Refuse (OutputError) when a file to write stands in d and is not ours, unchanged."""
    bad = [n for n in sorted(files) if os.path.lexists(d / n) and file_hash(d / n) != listed.get(n, "")]
    if os.path.lexists(d / manifest) and read_manifest(d / manifest) is None:
        bad.append(manifest)
    if bad:
        names = ", ".join(bad[:4]) + (", ..." if len(bad) > 4 else "")
        raise OutputError(
            refusal(
                d,
                f"holds files contactgen did not write or that changed since it wrote them ({names})",
                "copy into another -o, or pass --force to overwrite them",
            )
        )


def _swap_in_file(tmp, dst, expected, force, warn):
    """Put file tmp at dst; the file swapped out is removed only when its hash is `expected`
    (ours, unchanged) or with force, else kept beside dst as DST.kept (or .kept-2, ...)."""
    try:
        rename_noreplace(tmp, dst)
        return
    except FileExistsError:
        pass
    if not exchange(tmp, dst):  # no exchange here: replace after the check (a short window)
        os.replace(tmp, dst)
        return
    if force or (expected is not None and file_hash(tmp) == expected):
        os.unlink(tmp)
        return
    for i in range(1, 1000):
        kept = dst.with_name(f"{dst.name}.kept" + (f"-{i}" if i > 1 else ""))
        try:
            rename_noreplace(tmp, kept)
        except FileExistsError:
            continue
        warn(f"{dst}: a file contactgen did not write appeared while it wrote there; it was kept as {kept}")
        return


def copy_into(d, files, force=False, warn=_warn, manifest=RUNTIME_MANIFEST):
    """Copy {name: bytes} into directory d beside the user's files, with d/manifest listing
    what contactgen wrote there. A file is overwritten only when the manifest lists it with
    its hash (refused, OutputError, unless force); files it listed that are no longer written
    are removed when unchanged. Returns the paths written."""
    d = Path(d)
    d.mkdir(parents=True, exist_ok=True)
    listed = read_manifest(d / manifest) or {}
    if not force:
        _check_shared(d, files, listed, manifest)
    written = []
    for name in sorted(files):
        dst = d / name
        fd, tmp = tempfile.mkstemp(prefix=f".{name}.tmp-{os.getpid()}-", dir=d)
        try:
            with os.fdopen(fd, "wb") as fh:
                fh.write(files[name])
                fh.flush()
                os.fsync(fh.fileno())
            os.chmod(tmp, 0o644)
            before_swap(dst)
        except BaseException:
            os.unlink(tmp)  # not swapped in yet: only our copy
            raise
        _swap_in_file(Path(tmp), dst, listed.get(name), force, warn)
        written.append(dst)
    for name in sorted(set(listed) - set(files)):  # an older version's files, if unchanged
        if file_hash(d / name) == listed[name]:
            os.unlink(d / name)
    fd, tmp = tempfile.mkstemp(prefix=f"{manifest}.tmp-", dir=d)
    with os.fdopen(fd, "w", encoding="utf-8", newline="") as fh:
        fh.write(manifest_text(files))
    os.chmod(tmp, 0o644)
    os.replace(tmp, d / manifest)
    return written
