"""VR206 windows-path: a Windows absolute path in a file parameter or ``#include``, seen off Windows.

Finds file parameters (the ones VR205 missing-file checks) and ``#include`` lines whose path is a
Windows absolute path: a drive letter (``C:\\textures\\wood.png``, ``C:/textures/wood.png``) or a
UNC share (``\\\\server\\share\\wood.png``), when the linter runs on Linux or macOS
(``os.name != "nt"``; on Windows the rule reports nothing and VR205 checks these files).

Why: scenes exported on a Windows workstation keep its paths; a Linux render worker cannot open
them, so it renders without the textures, proxies or included plugins (guide 1.4: files are
stitched together with ``#include``; the assets are named by path).

Example: ``BitmapBuffer bmp { file="C:\\projects\\shot\\wood.png"; }`` linted on Linux.
Fix: make the path relative to the scene, or remap it on the worker with V-Ray's path remapping
(``-remapPathFile`` / ``VRAY_PATH_REMAP_FILEPATH``), or rewrite the prefixes with ``vrtool assets
remap``. No automatic fix: the right prefix is the user's to give.
"""

from __future__ import annotations

from typing import Iterator

from ...diagnostics import Severity
from ..context import LintContext
from ..rule import Finding, rule
from .. import files

WHY = "it will not resolve on Linux or macOS render workers"


@rule("VR206", "windows-path", Severity.WARNING, "a Windows absolute path, seen off Windows")
def check(ctx: LintContext) -> Iterator[Finding]:
    if files.on_windows():
        return
    for fv in files.file_values(ctx):
        if files.is_windows_path(fv.path):
            yield ctx.finding(f"'{fv.param}' is the Windows path '{fv.path}': {WHY}", fv.plugin, fv.param)
    for inc in ctx.scene.includes:
        if files.is_windows_path(inc.node.path):
            yield ctx.finding(f"'#include' names the Windows path '{inc.node.path}': {WHY}",
                              loc=inc.document.loc(inc.node.path_start))
