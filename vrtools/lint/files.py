"""The lint rules' view of a scene's files (VR205 missing-file, VR206 windows-path).

Which parameters name files, which V-Ray reads and how paths resolve is V-Ray knowledge kept in
one place, :mod:`vrtools.vray.files`; this module hands it to the rules through their
:class:`LintContext`. :func:`on_windows` is looked up here at run time, so a test can pretend the
linter runs on Windows or not.
"""

from __future__ import annotations

from typing import Iterator

from ..parse import Plugin
from ..vray import files as _vray_files
from ..vray.files import READ_WHEN, FileRef, file_params, is_windows_path, looked_text, pattern_of
from .context import LintContext

__all__ = ["READ_WHEN", "FileRef", "file_params", "file_values", "is_read", "is_windows_path", "looked_text",
           "on_windows", "pattern_of", "resolve", "search_bases"]


#: whether the linter runs on Windows (a name of this module, so a test can pretend either way)
on_windows = _vray_files.on_windows


def is_read(ctx: LintContext, plugin: Plugin, param: str) -> bool:
    """Whether V-Ray reads this file parameter with the plugin's current settings."""
    return _vray_files.is_read(plugin, param)


def file_values(ctx: LintContext) -> Iterator[FileRef]:
    """Every distinct non-empty path of every file parameter V-Ray reads, by plugin in file order
    (``plugin``, ``param`` and ``path`` of each; see :func:`vrtools.vray.files.param_refs`)."""
    yield from _vray_files.param_refs(ctx.scene)


def resolve(path: str, bases: list[str], frame_sequence: bool = False) -> tuple[bool, list[str]] | None:
    """(found, the places looked at) for ``path`` as a worker of this platform (:func:`on_windows`)
    resolves it; None when it cannot be judged (unset variable)."""
    return _vray_files.resolve(path, bases, frame_sequence, windows=on_windows())


def search_bases(ctx: LintContext, path: str | None) -> list[str]:
    """The scene's folder and the folder of the file holding the parameter (none for bare text)."""
    return _vray_files.search_bases(ctx.path, path)
