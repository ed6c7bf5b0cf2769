"""VR205 missing-file: a texture, proxy, IES, cache or ``#include`` file that does not exist.

Finds file parameters (``BitmapBuffer.file``, ``GeomMeshFile.file``, ``LightIES.ies_file``,
``VRayScene.filepath``, ``MtlVRmat.filename``, ... every parameter the schema marks as a file)
naming a file that is not there, and ``#include`` lines whose file is missing. Paths resolve the
way V-Ray resolves them:

- ``${NAME}`` is replaced by the environment variable (a path using an unset one is skipped);
- a relative path is looked for relative to the folder of the scene being linted and, for a
  parameter in an included file, to that file's folder; backslashes also count as ``/`` on
  Linux and macOS. The current folder is not tried: the result must not depend on where the
  linter runs, and a render worker's current folder is unknown (so text linted without a file
  name has its relative paths skipped);
- failing that, a file of the same name is looked for in each folder of ``VRAY_ASSETS_PATH``
  (separated by ``;``, or also ``:`` off Windows), as V-Ray does;
- a path with a tile or frame token (``<UDIM>``, ``<UVTILE>``, ``<U>``/``<V>``, ``$U``/``$V``,
  ``$nU``/``$nV``, ``<frameNum>``, ``####``, ``%04d``; tokens are case-insensitive) is a pattern:
  at least one file must match it. So is a ``BitmapBuffer`` with ``frame_sequence=1`` (our
  reading: the last number in its file name stands for the frame).

Empty strings are not findings, nor are files V-Ray does not read in the current settings
(``SettingsIrradianceMap``/``SettingsLightCache.file`` unless ``mode`` is "From file",
``SettingsCaustics.file`` unless ``mode=1``, ``CameraPhysical.lens_file`` unless
``distortion_type=2``, ``BitmapBuffer`` with ``load_file=0``, ...). A Windows absolute path seen off
Windows is VR206 windows-path's finding, not this rule's.

Why: the assets are only named by path (guide 5.2: ``BitmapBuffer`` "loads an image file"; A.1:
``GeomMeshFile.file``, ``LightIES.ies_file``; 1.4: ``#include``). V-Ray reports
``No file "..." exists`` and renders on without the asset: black or missing textures, missing
proxies, a light without its IES profile, a scene without the included plugins.

Example: ``BitmapBuffer bmp { file="textures/wood.png"; }`` with no ``textures/wood.png`` beside
the scene.
Fix: correct the path, copy the file next to the scene, or add its folder to ``VRAY_ASSETS_PATH``.
"""

from __future__ import annotations

from typing import Iterator

from ...diagnostics import Severity
from ..context import LintContext
from .. import files
from ..files import file_values, is_windows_path, looked_text, pattern_of, resolve, search_bases
from ..rule import Finding, rule


@rule("VR205", "missing-file", Severity.ERROR, "a referenced file does not exist")
def check(ctx: LintContext) -> Iterator[Finding]:
    windows = files.on_windows()
    for fv in file_values(ctx):
        if not windows and is_windows_path(fv.path):
            continue  # VR206
        sequence = fv.sequence
        result = resolve(fv.path, search_bases(ctx, fv.plugin.path), sequence)
        if result is None or result[0]:
            continue
        if pattern_of(fv.path):
            what = "a pattern no file matches"
        elif sequence:
            what = "and no file of its frame sequence exists"
        else:
            what = "which does not exist"
        yield ctx.finding(f"'{fv.param}' names '{fv.path}', {what}: looked for {looked_text(result[1])}",
                          fv.plugin, fv.param)
    for inc in ctx.scene.includes:
        if inc.reason != "missing" or (not windows and is_windows_path(inc.node.path)):
            continue
        looked = f"'{inc.resolved}'" if inc.resolved else "beside the including file"
        yield ctx.finding(f"included file '{inc.node.path}' does not exist: looked for {looked}",
                          loc=inc.document.loc(inc.node.path_start))
