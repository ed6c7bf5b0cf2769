"""Atomic output: write to a temporary file beside the target, then rename it into place.

:func:`atomic_file` does that for one file; :func:`write_files` for several as one transaction
(every temporary is written before the first rename, and a failure puts every target back). Both
write through symbolic links (the link stays, its target gets the new bytes) and keep an existing
file's permission bits (and, where allowed, its owner).
"""

from __future__ import annotations

import os
import secrets
import shutil
import stat
import tempfile
from contextlib import contextmanager
from dataclasses import dataclass
from typing import BinaryIO, Iterator, Sequence


class WriteError(OSError):
    """A write failed at ``path`` (the target the caller named, not a temporary); ``reason`` says
    why. ``not_restored`` lists (path, where its original bytes are) for a target that could not be
    put back after a failed rename (empty unless the file system failed twice)."""

    def __init__(self, path: str, cause: BaseException,
                 not_restored: Sequence[tuple[str, str]] = ()) -> None:
        reason = (cause.strerror if isinstance(cause, OSError) and cause.strerror else str(cause)) \
            or type(cause).__name__
        super().__init__(cause.errno if isinstance(cause, OSError) else None, reason)
        self.path = path
        self.reason = reason
        self.cause = cause
        self.not_restored = list(not_restored)

    def __str__(self) -> str:
        text = f"{self.path}: {self.reason}"
        for path, kept in self.not_restored:
            text += f"; could not put back '{path}' (its original bytes are in '{kept}')"
        return text


def write_target(path: str | os.PathLike[str]) -> str:
    """The file a write to ``path`` changes: a symbolic link's target (followed to the end)."""
    return os.path.realpath(os.fspath(path))


def _temporary_beside(target: str, suffix: str = ".tmp") -> tuple[int, str]:
    folder = os.path.dirname(target) or "."
    return tempfile.mkstemp(prefix=f".{os.path.basename(target)}.", suffix=suffix, dir=folder)


def _new_file_mode() -> int:
    umask = os.umask(0)
    os.umask(umask)
    return 0o666 & ~umask


def _take_mode(tmp: str, target: str) -> None:
    """Give ``tmp`` the permission bits (and, where allowed, the owner) of ``target``; a new
    target gets the umask's permissions."""
    try:
        st = os.stat(target)
    except FileNotFoundError:
        os.chmod(tmp, _new_file_mode())
        return
    mine = os.stat(tmp)
    if hasattr(os, "chown") and (mine.st_uid, mine.st_gid) != (st.st_uid, st.st_gid):
        try:
            os.chown(tmp, st.st_uid, st.st_gid)
        except OSError:
            pass   # not allowed to give the file away: it keeps the writer's owner
    os.chmod(tmp, st.st_mode & 0o7777)


def _unlink_quietly(path: str) -> None:
    try:
        os.unlink(path)
    except OSError:
        pass


def _sync_folder(folder: str) -> None:
    """Make the renames in ``folder`` durable where the platform allows it."""
    try:
        fd = os.open(folder or ".", os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def _keep_original(target: str) -> str:
    """A second name for ``target``'s current bytes beside it (a hard link, else a copy)."""
    folder, name = os.path.split(target)
    while True:
        keep = os.path.join(folder, f".{name}.{secrets.token_hex(4)}.orig")
        try:
            os.link(target, keep)
            return keep
        except FileExistsError:
            continue
        except OSError:
            break   # no hard links here (some network and FAT file systems): copy instead
    fd, keep = _temporary_beside(target, ".orig")
    os.close(fd)
    try:
        shutil.copy2(target, keep)
    except BaseException:
        _unlink_quietly(keep)
        raise
    return keep


@contextmanager
def atomic_file(path: str | os.PathLike[str]) -> Iterator[BinaryIO]:
    """A temporary binary file beside ``path`` (open for writing and reading back), fsynced and
    renamed onto ``path`` when the block succeeds, removed when it does not: a crash never leaves
    a half-written file behind. An existing target keeps its permissions; a new one gets the
    umask's. A symbolic link is written through."""
    target = write_target(path)
    fd, tmp = _temporary_beside(target)
    try:
        with os.fdopen(fd, "w+b") as fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        _take_mode(tmp, target)
        os.replace(tmp, target)
    except BaseException:
        _unlink_quietly(tmp)
        raise


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes) -> None:
    """Write ``data`` to ``path`` through :func:`atomic_file`."""
    with atomic_file(path) as fh:
        fh.write(data)


def atomic_write_text(path: str | os.PathLike[str], text: str) -> None:
    """Text variant of :func:`atomic_write_bytes`; UTF-8, newlines written exactly as given."""
    atomic_write_bytes(path, text.encode("utf-8"))


@dataclass
class _Staged:
    path: str            # as the caller named it
    target: str          # the file that changes (symbolic links followed)
    tmp: str | None = None
    kept: str | None = None    # the original's bytes under a second name, while renaming
    existed: bool = False
    renamed: bool = False


def write_files(files: Sequence[tuple[str | os.PathLike[str], bytes]]) -> None:
    """Write several files as one transaction: every temporary is written (beside its target)
    and synced first, then all are renamed into place. If any step fails, the temporaries are
    removed and every target that was already replaced is put back, so each original stays
    byte-identical; :class:`WriteError` names the file that failed. Two paths naming the same file
    are a ValueError."""
    staged: list[_Staged] = []
    seen: dict[str, str] = {}
    for path, _ in files:
        given = os.fspath(path)
        target = write_target(given)
        if target in seen:
            raise ValueError(f"'{seen[target]}' and '{given}' are the same file: it can be written once")
        seen[target] = given
        staged.append(_Staged(given, target))

    def discard() -> None:
        for s in staged:
            if s.tmp is not None:
                _unlink_quietly(s.tmp)
            if s.kept is not None:
                _unlink_quietly(s.kept)

    current = staged[0] if staged else None
    try:
        for s, (_, data) in zip(staged, files):          # 1. every temporary, written and synced
            current = s
            fd, s.tmp = _temporary_beside(s.target)
            with os.fdopen(fd, "wb") as fh:
                fh.write(data)
                fh.flush()
                os.fsync(fh.fileno())
            _take_mode(s.tmp, s.target)
        for s in staged:                                  # 2. a second name for every original
            current = s
            s.existed = os.path.lexists(s.target)
            if s.existed:
                s.kept = _keep_original(s.target)
    except BaseException as exc:
        discard()
        if isinstance(exc, OSError) and current is not None:
            raise WriteError(current.path, exc) from exc
        raise
    try:
        for s in staged:                                  # 3. the renames
            current = s
            assert s.tmp is not None
            os.replace(s.tmp, s.target)
            s.renamed, s.tmp = True, None
    except BaseException as exc:
        lost: list[tuple[str, str]] = []
        for s in reversed(staged):                        # put back what was replaced
            if not s.renamed:
                continue
            try:
                if s.kept is not None:
                    os.replace(s.kept, s.target)
                    s.kept = None
                elif not s.existed:
                    os.unlink(s.target)
            except OSError:
                if s.kept is not None:
                    lost.append((s.path, s.kept))
                s.kept = None            # keep the only copy of the original
        discard()
        if isinstance(exc, OSError) and current is not None:
            raise WriteError(current.path, exc, lost) from exc
        raise
    for s in staged:                                      # 4. done: drop the second names
        if s.kept is not None:
            _unlink_quietly(s.kept)
            s.kept = None
    for folder in dict.fromkeys(os.path.dirname(s.target) for s in staged):
        _sync_folder(folder)


def not_a_regular_file(path: str | os.PathLike[str]) -> str | None:
    """Why ``path`` must not be read as an input file, or None when it may: a folder, or a FIFO,
    device or socket (``/dev/zero`` would fill memory, a FIFO would block forever). Asked before
    opening; a missing file is None here (opening it says so)."""
    try:
        mode = os.stat(path).st_mode
    except OSError:
        return None
    if stat.S_ISDIR(mode):
        return "is a folder, not a file"
    if not stat.S_ISREG(mode):
        kind = "a FIFO" if stat.S_ISFIFO(mode) else "a device" if stat.S_ISCHR(mode) or stat.S_ISBLK(mode) \
            else "a socket" if stat.S_ISSOCK(mode) else "not a regular file"
        return f"is {kind}, not a regular file"
    return None
