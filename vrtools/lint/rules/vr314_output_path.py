"""VR314 output-path: where the render is saved will not work on a render farm.

Checks ``SettingsOutput`` of a renderable scene (one with a ``RenderView``): no ``img_file``
(V-Ray saves no image unless the job passes ``-imgFile``), and an output folder (``img_dir``, or
the folder part of ``img_file``) that is relative (resolved against the render node's working
folder), inside a user's home folder (``/home/NAME``, ``/Users/NAME``, ``C:/Users/NAME``, ``~``:
a farm node has no such user), or a Windows drive path (a Linux node cannot write ``C:/...``).
One finding for the file name, one for the folder listing every problem.

Why: Farm practice: every node must be able to write the frame, and a job that renders without
saving burns its hours for nothing. The guide (6.1) leaves output naming to the application:
these checks are ours.

Example: ``SettingsOutput { img_file="beauty.exr"; img_dir="C:/Users/me/renders/"; }``.
Fix: write the output to a shared location (``vrtool assets remap`` rewrites Windows paths for
files read; outputs are set where the job is submitted). No automatic fix.
"""

from __future__ import annotations

import re
from typing import Iterator

from ...diagnostics import Severity
from ..context import LintContext
from ..rule import Finding, rule
from ._plain import text

_DRIVE = re.compile(r"^[A-Za-z]:[\\/]")
_HOME = re.compile(r"^(~|/home/[^/\\]+|/Users/[^/\\]+|[A-Za-z]:[\\/]Users[\\/][^/\\]+)([\\/]|$)", re.I)


def folder_problems(folder: str) -> list[str]:
    """What is wrong with an output folder for farm rendering (empty list: nothing)."""
    problems = []
    if _HOME.match(folder):
        problems.append("inside a user's home folder, which a farm node does not have")
    if _DRIVE.match(folder):
        problems.append("a Windows drive path, which a Linux render node cannot write")
    elif not (folder.startswith(("/", "\\\\", "//", "~", "$")) or _DRIVE.match(folder)):
        problems.append("relative, so it depends on the render node's working folder")
    return problems


@rule("VR314", "output-path", Severity.WARNING, "the output image path does not work on a farm")
def check(ctx: LintContext) -> Iterator[Finding]:
    if not ctx.plugins("RenderView"):
        return
    for p in ctx.plugins("SettingsOutput"):
        name = text(ctx.stored(p, "img_file")) or ""
        if not name.strip():
            yield ctx.finding("'SettingsOutput.img_file' is not set: V-Ray saves no image unless the job "
                              "passes -imgFile; expected the output file name",
                              p, "img_file" if ctx.is_set(p, "img_file") else None)
        folder = text(ctx.stored(p, "img_dir")) or ""
        param = "img_dir"
        if not folder.strip():
            head = re.split(r"[\\/]", name)
            folder, param = ("/".join(head[:-1]) + "/", "img_file") if len(head) > 1 else ("", "img_file")
        if folder.strip():
            problems = folder_problems(folder)
            if problems:
                yield ctx.finding(f"output folder '{folder}' ('SettingsOutput.{param}') is " + "; and ".join(problems),
                                  p, param)
