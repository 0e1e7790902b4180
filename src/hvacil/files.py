"""Atomic file writes: an interrupted write never leaves a half-written output behind."""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import tempfile
import threading
from pathlib import Path
from typing import Any, Callable, Iterable, Iterator

from .errors import ConfigError, DataError


def write_atomic(path: str | Path, write: Callable[[Path], None]) -> Path:
    """Write ``path`` by calling ``write(tmp)`` on a temporary file beside it, then renaming it into place.

    The rename is atomic on POSIX file systems, so readers see the old file or the
    complete new one, never a partial one. A file that exists keeps its permissions (a
    user's 0600 stays 0600); a new one gets those of an ordinary new file under the
    umask. Temporary files of earlier writes of the same ``path`` that a kill left
    behind are removed once this write has succeeded.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    prefix = f".{path.name}.hvacil-incomplete-"
    fd, tmp_name = tempfile.mkstemp(prefix=prefix, suffix=".tmp", dir=path.parent)
    os.close(fd)
    # mkstemp makes the file private (0600): the old file's mode, or an ordinary new file's.
    os.chmod(tmp_name, _mode_of(path, 0o666 & ~current_umask()))
    tmp = Path(tmp_name)
    try:
        write(tmp)
        with open(tmp, "rb+") as handle:
            os.fsync(handle.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    _remove_leftovers(path.parent, prefix)
    return path


def _mode_of(path: Path, default: int) -> int:
    """The permission bits of ``path`` if it exists, else ``default``."""
    try:
        return path.stat().st_mode & 0o7777
    except OSError:
        return default


#: A temporary file untouched this long is a leftover of an interrupted write, not another writer's [s].
LEFTOVER_AGE_S = 60.0


def _remove_leftovers(folder: Path, prefix: str) -> None:
    """Remove what interrupted writes of one target left in ``folder`` (names starting with ``prefix``, untouched
    for ``LEFTOVER_AGE_S``: a write still under way in another process is left alone)."""
    import time

    for leftover in folder.glob(f"{glob_escape(prefix)}*"):
        try:
            if time.time() - leftover.lstat().st_mtime < LEFTOVER_AGE_S:
                continue
            if leftover.is_dir() and not leftover.is_symlink():
                shutil.rmtree(leftover, ignore_errors=True)
            else:
                leftover.unlink(missing_ok=True)
        except OSError:  # gone meanwhile, or not ours to remove: it stays
            continue


def glob_escape(text: str) -> str:
    """``text`` with glob's special characters escaped."""
    import glob

    return glob.escape(text)


def current_umask() -> int:
    """The process's umask, read without changing it where the system tells it (Linux ``/proc``).

    Elsewhere it is read by setting and restoring it, which briefly changes it for
    every thread; under a lock at least hvacil's own writes do not race each other.
    """
    try:
        with open("/proc/self/status", encoding="ascii") as handle:
            for line in handle:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError):
        pass
    with _UMASK_LOCK:
        umask = os.umask(0o22)
        os.umask(umask)
    return umask


_UMASK_LOCK = threading.Lock()


def write_text_atomic(path: str | Path, text: str) -> Path:
    """Write a text file atomically (UTF-8)."""
    return write_atomic(path, lambda tmp: tmp.write_text(text, encoding="utf-8"))


def write_json_atomic(path: str | Path, data: Any) -> Path:
    """Write JSON atomically, indented, with a trailing newline."""
    return write_text_atomic(path, json.dumps(data, indent=2, default=_jsonable) + "\n")


def _jsonable(value: Any) -> Any:
    if hasattr(value, "isoformat"):
        return value.isoformat()
    if hasattr(value, "item"):
        return value.item()
    if hasattr(value, "tolist"):
        return value.tolist()
    raise TypeError(f"cannot write {type(value).__name__} as JSON")


@contextlib.contextmanager
def replaced_folder(out: str | Path) -> Iterator[Path]:
    """Write a set of outputs into a fresh folder, then swap it in for ``out``: readers never see two runs mixed.

    Yields a staging folder beside ``out`` (``.NAME.hvacil-incomplete-XXXX``). When the
    block ends normally, every entry of the old ``out`` that the new run did not write
    (a user's own files, an earlier ``compare/`` subfolder) is moved into the staging
    folder, the old folder is renamed away, the staging folder renamed to ``out`` and
    the old one removed. If the block raises (an error, Ctrl-C) the staging folder is
    removed and ``out`` is untouched. A kill during the swap itself leaves the two
    folders side by side under names that say what they are; nothing is deleted.
    """
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ConfigError(f"--out {out} is a file; give a folder (it is created if missing)")
    out.parent.mkdir(parents=True, exist_ok=True)
    prefix = f".{out.name}.hvacil-incomplete-"
    stage = Path(tempfile.mkdtemp(prefix=prefix, dir=out.parent))
    os.chmod(stage, _mode_of(out, 0o777 & ~current_umask()))  # an existing folder keeps its permissions
    try:
        yield stage
    except BaseException:
        shutil.rmtree(stage, ignore_errors=True)
        raise
    if out.exists():
        for entry in out.iterdir():
            if not (stage / entry.name).exists():
                os.rename(entry, stage / entry.name)
        previous = out.with_name(f".{out.name}.hvacil-previous-{stage.name.rsplit('-', 1)[-1]}")
        os.rename(out, previous)
        os.rename(stage, out)
        shutil.rmtree(previous, ignore_errors=True)
    else:
        os.rename(stage, out)
    _remove_leftovers(out.parent, prefix)  # what earlier interrupted runs of this folder left
    _remove_leftovers(out.parent, f".{out.name}.hvacil-previous-")


def check_writable(path: str | Path, kind: str) -> None:
    """Refuse, before any work, an output that cannot be written: a file where a folder is wanted or the
    reverse, or a place without write permission (``kind`` is ``"folder"`` or ``"file"``)."""
    path = Path(path)
    if kind == "folder" and path.exists() and not path.is_dir():
        raise ConfigError(f"--out {path} is a file; give a folder (it is created if missing)")
    if kind == "file" and path.is_dir():
        raise ConfigError(f"--out {path} is a folder; give a file name")
    existing = path if (kind == "folder" and path.is_dir()) else path.parent
    while not existing.exists():
        existing = existing.parent
    if not existing.is_dir():
        raise ConfigError(f"--out {path}: {existing} is a file, so {path} cannot be created")
    if not os.access(existing, os.W_OK | os.X_OK):
        raise ConfigError(f"--out {path}: no permission to write in {existing}")


def refuse_folder(path: Path, expected: str) -> None:
    """Refuse a folder given where a file is read (:class:`DataError` naming ``expected``), and a path the system
    cannot even look at (a name too long, a loop of links) with the system's reason, not a traceback."""
    try:
        folder = path.is_dir()
    except OSError as exc:
        raise DataError(f"{path}: cannot read: {exc.strerror or exc}") from None
    if folder:
        raise DataError(f"{path}: is a folder; expected {expected}")


def same_path(a: Path, b: Path) -> bool:
    """Whether ``a`` and ``b`` name the same file or folder (via ``..``, a symlink or a hard link), or ``a`` lies
    inside the folder ``b``."""
    try:
        if a.exists() and b.exists() and os.path.samefile(a, b):
            return True
        resolved_a, resolved_b = a.resolve(), b.resolve()
    except OSError:  # a path the system cannot look at is refused by its reader, with the system's reason
        return False
    return resolved_a == resolved_b or resolved_a.is_relative_to(resolved_b)


def refuse_overwriting_inputs(written: Iterable[tuple[str, Path]], inputs: Iterable[tuple[str, Path]]) -> None:
    """Refuse, before any work, a run whose output is one of its inputs: a file it reads would be replaced.

    ``written`` pairs what the user gave (``--out h.toml``) with each path the run writes
    there; ``inputs`` pairs an option (``--log``) with each file it reads. Raises
    :class:`ConfigError` naming both.
    """
    inputs = list(inputs)
    for given, out in written:
        for option, path in inputs:
            if same_path(Path(path), Path(out)):
                raise ConfigError(f"{given}: this run writes {out}, which is the {option} file {path} it reads; a "
                                  "run never writes over its own input: give another output")
