"""Safe output: every file the product writes is written atomically, only inside the folder
the user chose, and a name read from an input file becomes a file name only through
`safe_filename`.

Atomic: the bytes go to a temporary file in the target's own folder, are flushed to disk
(fsync), and then `os.replace` renames it over the target. A rename within one file system
is atomic (POSIX rename(2)), so after a crash, a ``kill -9`` or a full disk at any moment
the target holds either its old content or the complete new one, never a mix.

The rule for output locations, the same for every command: the folder must already exist
and be writable, the target must not be a folder, and an existing target must be a regular
file. It is checked before any computation (`check_output_file`, `check_output_dir`).
"""

from __future__ import annotations

import hashlib
import os
import re
import shutil
import stat
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from .errors import OutputError

#: Characters kept in a file name made from a robot name; everything else becomes ``_``.
_SAFE = re.compile(r"[^A-Za-z0-9_.-]")
#: Longest file name stem made from a name (file systems allow 255 bytes per name).
_MAX_STEM = 80
#: Names Windows reserves whatever the extension (a plan may be exported on Windows).
_RESERVED = frozenset(["con", "prn", "aux", "nul", *(f"com{i}" for i in range(10)), *(f"lpt{i}" for i in range(10))])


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


def check_output_dir(folder: str | Path) -> Path:
    """``folder`` if files can be written into it: it exists, is a folder and is writable."""
    folder = Path(folder)
    if not folder.exists():
        raise OutputError(f"cannot write into {folder}: the folder does not exist")
    if not folder.is_dir():
        raise OutputError(f"cannot write into {folder}: it is not a folder")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise OutputError(f"cannot write into {folder}: permission denied")
    return folder


def check_output_file(path: str | Path, suffixes: tuple[str, ...] | None = None) -> Path:
    """``path`` if it can be written atomically: its folder passes `check_output_dir`, it is
    not a folder, and if it exists it is a regular file (not ``/dev/full``, a pipe, ...)."""
    path = Path(path)
    if suffixes is not None and path.suffix.lower() not in suffixes:
        raise OutputError(f"cannot write {path}: the file name must end in {' or '.join(suffixes)}")
    if path.is_dir():
        raise OutputError(f"cannot write {path}: it is a folder; name a file")
    if path.exists() and not stat.S_ISREG(path.stat().st_mode):
        raise OutputError(f"cannot write {path}: it is not a regular file")
    folder = path.parent
    if not folder.exists():
        raise OutputError(f"cannot write {path}: the folder {folder} does not exist")
    if not folder.is_dir():
        raise OutputError(f"cannot write {path}: {folder} is not a folder")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise OutputError(f"cannot write {path}: permission denied in {folder}")
    return path


def _describe(path: Path, e: OSError) -> OutputError:
    return OutputError(f"cannot write {path}: {e.strerror or e}")


@contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """A temporary path next to ``path`` (same suffix, so libraries that choose the format
    by suffix still work) to write to; on success it replaces ``path`` atomically, on any
    failure it is removed and ``path`` is left as it was."""
    path = Path(path)
    check_output_file(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=f".tmp{path.suffix}", dir=path.parent)
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        yield tmp_path
        _fsync(tmp_path)
        _keep_mode(path, tmp_path)
        os.replace(tmp_path, path)
    except OSError as e:
        tmp_path.unlink(missing_ok=True)
        raise _describe(path, e) from None
    except BaseException:
        tmp_path.unlink(missing_ok=True)
        raise
    _fsync_dir(path.parent)


def atomic_write(path: str | Path, data: str | bytes) -> Path:
    """Write ``data`` (text as UTF-8) to ``path`` atomically; returns ``path``."""
    raw = data.encode("utf-8") if isinstance(data, str) else data
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as f:
            f.write(raw)
    return Path(path)


@contextmanager
def atomic_dir(path: str | Path) -> Iterator[Path]:
    """A temporary folder next to ``path`` to fill; on success it takes the place of
    ``path`` (an old folder there is moved aside first and removed after), on failure it
    is removed and ``path`` is left as it was."""
    path = Path(path)
    check_output_dir(path.parent)
    if path.exists() and not path.is_dir():
        raise OutputError(f"cannot write {path}: it exists and is not a folder")
    tmp = Path(tempfile.mkdtemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent))
    work = tmp / path.name
    try:
        yield work
        old = None
        if path.exists():
            old = tmp / ".old"
            os.replace(path, old)
        os.replace(work, path)
    except OSError as e:
        shutil.rmtree(tmp, ignore_errors=True)
        raise _describe(path, e) from None
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    shutil.rmtree(tmp, ignore_errors=True)


def _keep_mode(target: Path, tmp: Path) -> None:
    """mkstemp creates 0600 files; give the new file the old one's mode, or the umask's."""
    try:
        mode = stat.S_IMODE(target.stat().st_mode)
    except FileNotFoundError:
        umask = os.umask(0)
        os.umask(umask)
        mode = 0o666 & ~umask
    os.chmod(tmp, mode)


def _fsync(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _fsync_dir(folder: Path) -> None:
    """Make the rename itself durable (POSIX: fsync the folder); best effort."""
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
