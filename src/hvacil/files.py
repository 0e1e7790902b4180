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
    complete new one, never a partial one.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp_name = tempfile.mkstemp(prefix=f".{path.name}.hvacil-incomplete-", suffix=".tmp", dir=path.parent)
    os.close(fd)
    # mkstemp makes the file private (0600); give it the permissions an ordinary new file gets under the umask.
    os.chmod(tmp_name, 0o666 & ~current_umask())
    tmp = Path(tmp_name)
    try:
        write(tmp)
        with open(tmp, "rb+") as handle:
            os.fsync(handle.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path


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
    stage = Path(tempfile.mkdtemp(prefix=f".{out.name}.hvacil-incomplete-", dir=out.parent))
    os.chmod(stage, 0o777 & ~current_umask())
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
