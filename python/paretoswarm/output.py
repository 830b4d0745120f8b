"""Safe output: every file and folder the product writes appears whole or not at all, only
where the user asked, and a name read from an input file becomes a file name only through
`safe_filename`.

**One file** (`atomic_write`, `atomic_path`): the bytes go to a temporary file in the
target's own folder, are flushed to disk (fsync), and the temporary file is renamed over the
target (`os.replace`: POSIX rename(2) is atomic within one file system). After a crash, a
``kill -9`` or a full disk at any moment the target holds its old content or the whole new
one, never a mix.

**A folder of files** (`atomic_folder`): the files are written into a fresh temporary folder
beside the target, which then takes the target's place in one step. On Linux that step is
renameat2(RENAME_EXCHANGE), which swaps two paths atomically (rename(2) cannot replace a
folder that is not empty); a reader sees the old folder or the new one, never a mix. Where
the kernel or the file system cannot exchange (another system, an old kernel, some network
file systems) the old folder is renamed aside and the new one renamed in: a reader may then
find no folder for an instant, and still never a mix. The temporary folder is new and
private (mode 0700 until the swap), so no link planted in the old folder can redirect a
write. Since the whole folder is replaced, an existing target must be empty or hold only
what an earlier `atomic_folder` wrote (its manifest, `MANIFEST`, lists it): a folder with
the user's own files is refused, never emptied.

**Leftovers.** `atomic_write` writes into an unnamed file (Linux ``O_TMPFILE``) and gives it
a name only when it is complete (``linkat``): a ``kill -9`` while writing leaves nothing. A
writer that needs a path (an image library, ffmpeg, a folder) gets a temporary name that is
recognisable — ``.<target>.paretoswarm-<host>-<pid>-<random>.tmp`` — and the next write
into that folder removes those of processes of this host that no longer run (`sweep`):
never a file of a live process, of another host sharing the folder, or of another user.

**Where** (the same rule for every command, checked before any work by
`check_output_file`, `check_output_dir` and `check_output_folder`, which also create and
remove a real temporary file or folder there, so that a full disk, a read-only or virtual
file system (``/proc``) is reported before the work, not after it): missing folders are
created below the nearest existing ancestor, which must be a writable folder; a target file
must not be a folder and, if it exists, must be a regular file (not ``/dev/full``, a pipe).
Every `OSError` of a write becomes one `OutputError` line.
"""

from __future__ import annotations

import contextvars
import ctypes
import errno
import hashlib
import json
import os
import platform
import re
import secrets
import shutil
import socket
import stat
from collections.abc import Iterator
from contextlib import contextmanager, suppress
from pathlib import Path

from .errors import OutputError

#: Characters kept in a file name made from a robot name; everything else becomes ``_``.
_SAFE = re.compile(r"[^A-Za-z0-9_.-]")
#: Longest file name stem made from a name (file systems allow 255 bytes per name).
_MAX_STEM = 80
#: Names Windows reserves whatever the extension (a plan may be exported on Windows).
_RESERVED = frozenset(["con", "prn", "aux", "nul", *(f"com{i}" for i in range(10)), *(f"lpt{i}" for i in range(10))])

#: The file `atomic_folder` puts in every folder it writes: the list of what it wrote, so
#: that a later write may replace the folder (and only then).
MANIFEST = ".paretoswarm-folder.json"
MANIFEST_FORMAT = "paretoswarm.folder/1"


def safe_filename(name: str) -> str:
    """A file name stem for ``name`` that cannot leave its folder: only letters, digits,
    ``_``, ``-`` and ``.``, not starting with ``.``, at most 80 characters, never a reserved
    device name. A name that is already such a stem is kept as it is; any other gets a short
    digest of the original appended, so two different names never share a file."""
    text = str(name)
    cleaned = _SAFE.sub("_", text).lstrip(".")[:_MAX_STEM]
    if cleaned == text and cleaned and cleaned.lower().split(".")[0] not in _RESERVED:
        return cleaned
    digest = hashlib.sha256(text.encode("utf-8", "surrogatepass")).hexdigest()[:10]
    return f"{cleaned or 'robot'}-{digest}"


def file_names(names, suffix: str = "") -> dict[str, str]:
    """``{name: safe file name}`` for distinct ``names``; the file names are distinct too
    (case-insensitively, for case-insensitive file systems)."""
    out: dict[str, str] = {}
    taken: set[str] = set()
    for name in names:
        stem = safe_filename(name)
        if stem.lower() in taken:  # e.g. "A" and "a", or a name equal to another's sanitized form
            stem = f"{stem}-{hashlib.sha256(str(name).encode('utf-8', 'surrogatepass')).hexdigest()[:10]}"
        taken.add(stem.lower())
        out[name] = stem + suffix
    return out


def inside(folder: str | Path, filename: str) -> Path:
    """``folder / filename``, refusing (with `OutputError`) anything that would resolve
    outside ``folder``: a last line of defence behind `safe_filename`."""
    base = Path(folder).resolve()
    target = (base / filename).resolve()
    if target.parent != base:
        raise OutputError(f"refusing to write {filename!r}: it would land outside {folder}")
    return base / filename


# --- where: the rule, checked before the work ----------------------------------------------


def check_output_file(path: str | Path, suffixes: tuple[str, ...] | None = None) -> Path:
    """``path`` if a file can be written there atomically, checked by the rule (module text)
    and by creating and removing a temporary file in its folder; missing folders are created
    for that and removed again. Raises `OutputError`."""
    path = Path(path)
    if suffixes is not None and path.suffix.lower() not in suffixes:
        raise OutputError(f"cannot write {path}: the file name must end in {' or '.join(suffixes)}")
    _check_file_target(path)
    with _parents_for_a_moment(path.parent, path) as folder:
        _probe_file(folder, path)
    return path


def check_output_dir(folder: str | Path) -> Path:
    """``folder`` if files can be written into it (it is a folder, or can be created below
    a writable one), checked by creating and removing a temporary file there."""
    folder = Path(folder)
    try:
        if folder.exists() and not folder.is_dir():
            raise OutputError(f"cannot write into {folder}: it is not a folder")
    except OSError as e:
        raise _describe(folder, e) from None
    with _parents_for_a_moment(folder, folder) as made:
        _probe_file(made, folder)
    return folder


def check_output_folder(target: str | Path) -> Path:
    """``target`` if `atomic_folder` can write it: not a file or a link, empty or an earlier
    `atomic_folder`'s output (nothing else in it), and its parent can take a new folder
    (created and removed here). Raises `OutputError`."""
    full = _folder_target(target)
    _check_replaceable(full)
    with _parents_for_a_moment(full.parent, full) as parent:
        os.rmdir(_temp_dir(parent, full.name))
    return Path(target)


def _check_file_target(path: Path) -> None:
    try:
        if path.is_dir():
            raise OutputError(f"cannot write {path}: it is a folder; name a file")
        if path.exists() and not stat.S_ISREG(path.stat().st_mode):
            raise OutputError(f"cannot write {path}: it is not a regular file")
    except OSError as e:  # a name too long, a loop of links, ...
        raise _describe(path, e) from None


def _nearest_existing(folder: Path, target: Path) -> Path:
    """The nearest ancestor of ``folder`` (itself included) that exists; it must be a
    writable folder."""
    here = folder
    while not os.path.lexists(here):
        if here.parent == here:
            break
        here = here.parent
    if not here.is_dir():
        raise OutputError(f"cannot write {target}: {here} is not a folder")
    if not os.access(here, os.W_OK | os.X_OK):
        raise OutputError(f"cannot write {target}: permission denied in {here}")
    return here


def make_parents(folder: str | Path, target: str | Path | None = None) -> list[Path]:
    """Create ``folder`` and its missing ancestors (``mkdir -p``) below the nearest existing
    one, which must be a writable folder; returns the folders created, outermost first."""
    folder = Path(folder)
    target = Path(target) if target is not None else folder
    base = _nearest_existing(folder, target)
    missing = []
    here = folder
    while here != base:
        missing.append(here)
        here = here.parent
    made = []
    for step in reversed(missing):
        try:
            os.mkdir(step)
        except FileExistsError:
            if not step.is_dir():
                raise OutputError(f"cannot write {target}: {step} is not a folder") from None
            continue
        except OSError as e:
            raise _describe(target, e) from None
        made.append(step)
    return made


@contextmanager
def _parents(folder: Path, target: Path, keep: bool) -> Iterator[Path]:
    """``folder``, created with its missing ancestors; they are removed again when the block
    fails, and also when it succeeds unless ``keep`` (a check leaves nothing behind)."""
    made = make_parents(folder, target)
    ok = False
    try:
        yield folder
        ok = True
    finally:
        if not (ok and keep):
            for step in reversed(made):
                with suppress(OSError):
                    os.rmdir(step)


def _parents_for_a_moment(folder: Path, target: Path):
    return _parents(folder, target, keep=False)


def _probe_file(folder: Path, target: Path) -> None:
    """Create, write a block into, and remove a temporary file in ``folder``: what a write
    there will need (an inode, a block, a file system that takes files)."""
    fd, tmp = _temp_file(folder, target.name, target.suffix, target)
    try:
        try:
            os.write(fd, b"\0" * 4096)
        except OSError as e:
            raise _describe(target, e) from None
    finally:
        os.close(fd)
        with suppress(OSError):
            os.unlink(tmp)


def _describe(path: str | Path, e: OSError) -> OutputError:
    return OutputError(f"cannot write {path}: {e.strerror or e}")


def _cannot_create(target: Path, what: str, folder: Path, e: OSError) -> OutputError:
    return OutputError(f"cannot write {target}: cannot create {what} in {folder} ({e.strerror or e})")


# --- recognisable temporary names, and the sweep of a dead writer's ------------------------

#: This host, in temporary names: a sweep never removes what a process of another host
#: sharing the folder (a network file system, a container) is writing.
_HOST = hashlib.sha256(socket.gethostname().encode("utf-8", "replace")).hexdigest()[:8]
_TEMP = re.compile(
    r"\.(?P<stem>.*)\.paretoswarm-(?P<host>[0-9a-f]{8})-(?P<pid>[0-9]{1,10})-[0-9a-f]{8}\.(tmp|old)(\..*)?"
)


def _temp_name(stem: str, kind: str = "tmp", suffix: str = "") -> str:
    # Long names are cut, so that the temporary name stays within 255 bytes.
    short = stem if len(stem.encode("utf-8", "surrogateescape")) <= 96 else safe_filename(stem)[:60]
    return f".{short}.paretoswarm-{_HOST}-{os.getpid()}-{secrets.token_hex(4)}.{kind}{suffix[:16]}"


def _temp_file(folder: Path, stem: str, suffix: str, target: Path) -> tuple[int, Path]:
    sweep(folder)
    for _ in range(100):
        tmp = folder / _temp_name(stem, "tmp", suffix)
        try:
            return os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_CLOEXEC, 0o600), tmp
        except FileExistsError:
            continue
        except OSError as e:
            raise _cannot_create(target, "a file", folder, e) from None
    raise OutputError(f"cannot write {target}: no free temporary name in {folder}")


def _temp_dir(folder: Path, stem: str) -> Path:
    sweep(folder)
    for _ in range(100):
        tmp = folder / _temp_name(stem)
        try:
            os.mkdir(tmp, 0o700)
            return tmp
        except FileExistsError:
            continue
        except OSError as e:
            raise _cannot_create(folder / stem, "a folder", folder, e) from None
    raise OutputError(f"cannot write {folder / stem}: no free temporary name in {folder}")


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OverflowError):
        return True
    return True


def sweep(folder: str | Path) -> list[Path]:
    """Remove the temporary files and folders that writers of this host, owned by this
    user, left in ``folder`` when they were killed (their process no longer runs); returns
    what was removed. Never follows a link, never touches anything else."""
    removed = []
    try:
        entries = list(os.scandir(folder))
    except OSError:
        return removed
    for entry in entries:
        found = _TEMP.fullmatch(entry.name)
        if not found or found["host"] != _HOST or _alive(int(found["pid"])):
            continue
        try:
            info = entry.stat(follow_symlinks=False)
            if info.st_uid != os.geteuid():
                continue
            if stat.S_ISDIR(info.st_mode):
                shutil.rmtree(entry.path)
            elif stat.S_ISREG(info.st_mode):
                os.unlink(entry.path)
            else:
                continue
        except OSError:
            continue
        removed.append(Path(entry.path))
    return removed


# --- one file ------------------------------------------------------------------------------

#: The folders `atomic_folder` is filling in this context. A file written inside one needs
#: no temporary file or fsync of its own: the whole folder appears at once, made durable
#: once (`_seal`), or not at all.
_WORK: contextvars.ContextVar[tuple[Path, ...]] = contextvars.ContextVar("paretoswarm_work", default=())


def _in_work(path: Path) -> bool:
    folders = _WORK.get()
    if not folders:
        return False
    full = Path(os.path.abspath(path))
    return any(work in full.parents for work in folders)


def _new_mode(target: Path) -> int:
    """The old file's mode, or what a new file gets under the umask (mkstemp-like
    creation makes 0600 files)."""
    try:
        return stat.S_IMODE(target.stat().st_mode)
    except OSError:
        umask = os.umask(0)
        os.umask(umask)
        return 0o666 & ~umask


@contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """A temporary path next to ``path`` (same suffix, so libraries that choose the format
    by suffix still work) to write to; on success it replaces ``path`` atomically, on any
    failure it is removed and ``path`` is left as it was. Missing folders are created."""
    path = Path(path)
    _check_file_target(path)
    if _in_work(path):
        make_parents(path.parent, path)
        yield path
        return
    with _parents(path.parent, path, keep=True):
        fd, tmp_path = _temp_file(path.parent, path.name, path.suffix, path)
        os.close(fd)
        try:
            yield tmp_path
            _fsync(tmp_path)
            os.chmod(tmp_path, _new_mode(path))
            os.replace(tmp_path, path)
        except OSError as e:
            tmp_path.unlink(missing_ok=True)
            raise _describe(path, e) from None
        except BaseException:
            tmp_path.unlink(missing_ok=True)
            raise
    _fsync_dir(path.parent)


def atomic_write(path: str | Path, data: str | bytes) -> Path:
    """Write ``data`` (text as UTF-8) to ``path`` atomically; returns ``path``. Missing
    folders are created. The bytes go to an unnamed file where the system has them (Linux
    ``O_TMPFILE``), so that a killed writer leaves nothing behind but, if killed in the
    instant between naming that file and renaming it over an existing target, one file of
    a recognisable name that the next check or write in the folder sweeps."""
    path = Path(path)
    raw = data.encode("utf-8") if isinstance(data, str) else data
    _check_file_target(path)
    if _in_work(path):
        make_parents(path.parent, path)
        try:
            path.write_bytes(raw)
        except OSError as e:
            raise _describe(path, e) from None
        return path
    with _parents(path.parent, path, keep=True):
        if not _write_unnamed(path, raw):
            with atomic_path(path) as tmp, open(tmp, "wb") as f:
                f.write(raw)
    return path


def _write_all(fd: int, raw: bytes) -> None:
    view = memoryview(raw)
    while view:
        view = view[os.write(fd, view[: 1 << 24]) :]


def _write_unnamed(path: Path, raw: bytes) -> bool:
    """Write through an ``O_TMPFILE`` file linked in when complete: True when done, False
    when this system cannot (then the caller uses a named temporary file)."""
    flag = getattr(os, "O_TMPFILE", 0)
    if not flag or _LINKAT is None:
        return False
    mode = _new_mode(path)
    try:
        fd = os.open(path.parent, flag | os.O_WRONLY | os.O_CLOEXEC, mode)
    except OSError as e:
        if e.errno in (errno.EOPNOTSUPP, errno.EISDIR, errno.EINVAL, errno.ENOENT):
            return False  # no O_TMPFILE on this file system (or kernel)
        raise _describe(path, e) from None
    try:
        try:
            _write_all(fd, raw)
            os.fchmod(fd, mode)
            os.fsync(fd)
        except OSError as e:
            raise _describe(path, e) from None
        if not _link_into_place(fd, path):
            return False
    finally:
        os.close(fd)
    _fsync_dir(path.parent)
    return True


def _link_into_place(fd: int, path: Path) -> bool:
    """Give the unnamed file behind ``fd`` the name ``path``: directly when ``path`` is new
    (nothing is left at any moment), else under a temporary name renamed over it. False
    when this system cannot link an unnamed file."""
    try:
        return _link(fd, path)
    except FileExistsError:
        pass
    except OSError as e:
        raise _describe(path, e) from None
    tmp = path.parent / _temp_name(path.name)
    try:
        if not _link(fd, tmp):
            return False
        os.replace(tmp, path)
    except OSError as e:
        with suppress(OSError):
            os.unlink(tmp)
        raise _describe(path, e) from None
    return True


_AT_EMPTY_PATH = 0x1000
_AT_SYMLINK_FOLLOW = 0x400
#: Errors of linkat that mean "not this way" (privileges, /proc, kernel), not a bad target.
_CANNOT_LINK = (errno.EPERM, errno.EACCES, errno.EXDEV, errno.ENOENT, errno.EINVAL, errno.ENOSYS, errno.EOPNOTSUPP)


def _libc_linkat():
    if platform.system() != "Linux":
        return None
    try:
        function = ctypes.CDLL(None, use_errno=True).linkat
    except (OSError, AttributeError):
        return None
    function.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_int]
    return function


_LINKAT = _libc_linkat()


def _link(fd: int, path: Path) -> bool:
    """linkat the open unnamed file ``fd`` to ``path``: by the descriptor itself
    (AT_EMPTY_PATH: Linux 6.10 allows it to the opener, older kernels to root), else through
    /proc/self/fd. True when linked, False when neither way works here; FileExistsError
    when ``path`` exists, another OSError for any other failure."""
    name = os.fsencode(path)
    attempts = ((fd, b"", _AT_EMPTY_PATH), (_AT_FDCWD, f"/proc/self/fd/{fd}".encode(), _AT_SYMLINK_FOLLOW))
    for source_dir, source, flags in attempts:
        if _LINKAT(source_dir, source, _AT_FDCWD, name, flags) == 0:
            return True
        code = ctypes.get_errno()
        if code == errno.EEXIST:
            raise FileExistsError(code, os.strerror(code), str(path))
        if code not in _CANNOT_LINK:
            raise OSError(code, os.strerror(code), str(path))
    return False


# --- a folder of files ---------------------------------------------------------------------


def _folder_target(target: str | Path) -> Path:
    """``target`` as an absolute path (``.`` and ``..`` resolved, links kept), refusing the
    file system's root and the current folder or one of its ancestors (replacing it would
    leave this process in a removed folder)."""
    full = Path(os.path.abspath(target))
    if full.parent == full:
        raise OutputError(f"cannot write {target}: it is the root of the file system; name a new folder")
    here = Path(os.path.abspath(os.getcwd()))
    if full == here or full in here.parents:
        raise OutputError(
            f"cannot write {target}: it is the current folder (the output replaces the folder whole); name a new folder"
        )
    return full


def _check_replaceable(target: Path) -> None:
    """Refuse a target that `atomic_folder` must not replace (module text)."""
    try:
        _check_replaceable_folder(target)
    except OSError as e:  # a name too long, a folder that cannot be read, ...
        raise _describe(target, e) from None


def _check_replaceable_folder(target: Path) -> None:
    if target.is_symlink():
        raise OutputError(f"cannot write {target}: it is a symbolic link; name the folder itself")
    if not target.exists():
        return
    if not target.is_dir():
        raise OutputError(f"cannot write {target}: it exists and is not a folder")
    written = _manifest_entries(target)
    for entry in sorted(_entries(target)):
        if entry not in written:
            from .names import terminal_text

            raise OutputError(
                f"cannot write {target}: it holds '{terminal_text(entry)}', which paretoswarm did not write "
                "(the output replaces the folder whole); move it away or name a new or empty folder"
            )


def _entries(folder: Path) -> set[str]:
    """Every entry below ``folder`` by its relative path, folders ending in ``/``; links are
    listed as what they are, never followed."""
    out: set[str] = set()
    for here, dirs, files in os.walk(folder, followlinks=False):
        rel = Path(here).relative_to(folder)
        for name in dirs:
            full = Path(here) / name
            out.add((rel / name).as_posix() + ("" if full.is_symlink() else "/"))
        out.update((rel / name).as_posix() for name in files)
    out.discard(MANIFEST)
    return out


def _manifest_entries(folder: Path) -> set[str]:
    try:
        with open(folder / MANIFEST, "rb") as f:
            if not stat.S_ISREG(os.fstat(f.fileno()).st_mode):
                return set()
            data = json.loads(f.read(64 << 20))
    except (OSError, ValueError):
        return set()
    if not isinstance(data, dict) or data.get("format") != MANIFEST_FORMAT or not isinstance(data.get("entries"), list):
        return set()
    return {e for e in data["entries"] if isinstance(e, str)}


@contextmanager
def atomic_folder(target: str | Path, create: bool = True) -> Iterator[Path]:
    """A new folder to write into, inside a private temporary folder beside ``target``; when
    the block ends without an error it takes ``target``'s place atomically (module text),
    else it is removed and ``target`` is left as it was. ``target`` must be missing, empty
    or an earlier `atomic_folder`'s (`check_output_folder`); missing parents are created.
    With ``create=False`` the folder yielded does not exist yet, for a library that insists
    on creating it (rosbags' writer)."""
    target = _folder_target(target)
    _check_replaceable(target)
    with _parents(target.parent, target, keep=True):
        private = _temp_dir(target.parent, target.name).resolve()
        work = private / target.name
        try:
            if create:
                os.mkdir(work)
            token = _WORK.set((*_WORK.get(), work))
            try:
                yield work
            finally:
                _WORK.reset(token)
            if not work.is_dir() or work.is_symlink():
                raise OutputError(f"cannot write {target}: the writer made no folder")
            _seal(work, target)
            _check_replaceable(target)  # again: the user may have put a file there meanwhile
            _swap_in(work, target)
        except OSError as e:
            shutil.rmtree(private, ignore_errors=True)
            raise _describe(target, e) from None
        except BaseException:
            shutil.rmtree(private, ignore_errors=True)
            raise
    shutil.rmtree(private, ignore_errors=True)  # the old folder, after an exchange


def relocate(paths, work: Path, target: Path) -> list[Path]:
    """``paths`` written inside `atomic_folder`'s ``work`` as they are once it became ``target``."""
    return [Path(target) / Path(p).relative_to(work) for p in paths]


def _seal(work: Path, target: Path) -> None:
    """Write the manifest, give the folder its final mode and make everything durable."""
    entries = sorted(_entries(work))
    manifest = {"format": MANIFEST_FORMAT, "entries": entries}
    with open(work / MANIFEST, "w", encoding="utf-8") as f:
        json.dump(manifest, f, indent=0)
    if not _syncfs(work):
        for here, _dirs, files in os.walk(work, followlinks=False):
            for name in files:
                full = os.path.join(here, name)
                if not os.path.islink(full):
                    _fsync(Path(full))
            _fsync_dir(Path(here))
    mode = stat.S_IMODE(target.stat().st_mode) if target.is_dir() else 0o777 & ~_umask()
    os.chmod(work, mode)  # the private folder around it stays 0700 until it is removed


def _umask() -> int:
    umask = os.umask(0)
    os.umask(umask)
    return umask


def _swap_in(work: Path, target: Path) -> None:
    """``work`` becomes ``target``; the old ``target`` (if any) ends up where ``work`` was
    (an exchange) or beside it, for the caller to remove with the private folder."""
    if not os.path.lexists(target):
        if _renameat2(work, target, RENAME_NOREPLACE) is None:
            os.rename(work, target)  # a folder created there meanwhile must be empty (rename(2))
    elif _renameat2(work, target, RENAME_EXCHANGE) is None:
        aside = work.parent / "old"
        os.rename(target, aside)  # a reader may find no folder until the next rename
        try:
            os.rename(work, target)
        except OSError:
            os.rename(aside, target)
            raise
    _fsync_dir(target.parent)


RENAME_NOREPLACE = 1
RENAME_EXCHANGE = 2
_AT_FDCWD = -100
#: renameat2's system call number where glibc lacks the wrapper (before 2.28).
_SYS_RENAMEAT2 = {"x86_64": 316, "aarch64": 276, "arm64": 276}


def _libc_renameat2():
    if platform.system() != "Linux":
        return None
    try:
        libc = ctypes.CDLL(None, use_errno=True)
    except OSError:
        return None
    function = getattr(libc, "renameat2", None)
    if function is not None:
        function.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_uint]
        return function
    number = _SYS_RENAMEAT2.get(platform.machine())
    if number is None:
        return None
    libc.syscall.restype = ctypes.c_long

    def via_syscall(olddir, old, newdir, new, flags):
        return libc.syscall(
            ctypes.c_long(number), ctypes.c_int(olddir), old, ctypes.c_int(newdir), new, ctypes.c_uint(flags)
        )

    return via_syscall


_RENAMEAT2 = _libc_renameat2()


def _renameat2(source: Path, target: Path, flags: int) -> bool | None:
    """renameat2(2) with ``flags``: True when done, None when this system or file system
    cannot (then the caller falls back to rename(2)); other errors raise `OSError`."""
    if _RENAMEAT2 is None:
        return None
    result = _RENAMEAT2(_AT_FDCWD, os.fsencode(source), _AT_FDCWD, os.fsencode(target), flags)
    if result == 0:
        return True
    code = ctypes.get_errno()
    if code in (errno.EINVAL, errno.ENOSYS, errno.EOPNOTSUPP):
        return None
    raise OSError(code, os.strerror(code), str(target))


def _libc_syncfs():
    if platform.system() != "Linux":
        return None
    try:
        function = ctypes.CDLL(None, use_errno=True).syncfs
    except (OSError, AttributeError):
        return None
    function.argtypes = [ctypes.c_int]
    return function


_SYNCFS = _libc_syncfs()


def _syncfs(folder: Path) -> bool:
    """Flush the whole file system ``folder`` is on (Linux syncfs(2)): one call for a folder
    of thousands of files instead of an fsync each (about 7 ms each on this machine's disk).
    False where there is no syncfs or it fails (then the caller syncs file by file)."""
    if _SYNCFS is None:
        return False
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return False
    try:
        return _SYNCFS(fd) == 0
    finally:
        os.close(fd)


def _fsync(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _fsync_dir(folder: Path) -> None:
    """Make a rename itself durable (POSIX: fsync the folder); best effort."""
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)
