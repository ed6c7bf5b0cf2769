"""The ``vrtool`` command line: thin wrappers that parse arguments, call the library and map
errors to exit codes (0 clean, 1 findings or failed work, 2 usage or input errors)."""

from __future__ import annotations

import functools
import json
import os
import sys
import time
from typing import Any, Callable

import click

from .signals import Terminated, raise_on_termination
from .version import __version__
from .parse import VrsceneError, load
from .parse.parser import parse_document
from .parse.scene import read_text
from .parse.writer import format_document

EXIT_OK, EXIT_FINDINGS, EXIT_INPUT = 0, 1, 2


def _fail_input(message: str) -> None:
    click.echo(message, err=True)
    sys.exit(EXIT_INPUT)


#: Optional modules -> the extra that installs them (pyproject.toml's optional-dependencies).
EXTRAS = {"embreex": "render", "OpenImageIO": "render", "trimesh": "convert", "xatlas": "convert",
          "pymeshlab": "convert", "mapbox_earcut": "convert", "pxr": "convert", "blosc": "convert",
          "blosc2": "convert", "dask": "dask", "distributed": "dask", "hypothesis": "test"}


def missing_extra_message(err: ModuleNotFoundError) -> str | None:
    """'needs the render extra' for a module an optional extra provides, else None (a real bug)."""
    top = (err.name or "").split(".")[0]
    extra = EXTRAS.get(top)
    if extra is None:
        return None
    return (f"vrtool: this needs the optional '{extra}' dependencies (module '{top}' is not installed): "
            f"pip install 'vrtools[{extra}]'")


def _internal_error(err: BaseException) -> None:
    """A bug: say so plainly and exit 2 (never 1: that would read as "findings" to a CI gate)."""
    if os.environ.get("VRTOOL_DEBUG"):
        raise err
    click.echo(f"vrtool: internal error: {type(err).__name__}: {err} "
               "(set VRTOOL_DEBUG=1 for the traceback and please report it)", err=True)
    sys.exit(EXIT_INPUT)


def handle_errors(fn: Callable[..., Any]) -> Callable[..., Any]:
    """Turn library errors into ``path:line:col: message`` and exit 2; never a traceback."""
    @functools.wraps(fn)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            return fn(*args, **kwargs)
        except VrsceneError as err:
            _fail_input(str(err))
        except BrokenPipeError:  # `vrtool ... | head`: stop quietly
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, sys.stdout.fileno())
            sys.exit(EXIT_OK)
        except ModuleNotFoundError as err:
            message = missing_extra_message(err)
            if message is None:
                _internal_error(err)
            _fail_input(message)
        except (OSError, ValueError) as err:
            from .convert.mesh import MeshError
            _fail_input(str(err) if isinstance(err, MeshError) else f"vrtool: {err}")
        except click.ClickException:
            raise  # usage errors: click prints them and exits 2
        except KeyboardInterrupt:
            click.echo("vrtool: interrupted", err=True)
            sys.exit(130)
        except Terminated as stop:      # SIGTERM/SIGHUP (see run): cleanups have run on the way here
            click.echo(f"vrtool: stopped by {stop.name}", err=True)
            sys.exit(stop.exit_code)
        except Exception as err:  # pragma: no cover - a bug; say so plainly
            _internal_error(err)
    return wrapper


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="vrtool")
def main() -> None:
    """vrtool: lossless .vrscene tools for V-Ray pipelines."""


@main.command()
@click.argument("scene", type=click.Path(dir_okay=False))
@click.option("--json", "as_json", is_flag=True, help="Print the summary as JSON.")
@click.option("--no-includes", is_flag=True, help="Do not read #include'd files.")
@handle_errors
def info(scene: str, as_json: bool, no_includes: bool) -> None:
    """Summarise SCENE: plugins by type, V-Ray version, includes, geometry totals, assets, frames.

    Geometry totals come from payload headers: no payload is decoded.
    """
    if scene.lower().endswith(".vrmesh"):
        from .vray.vrmesh import read_vrmesh
        data = read_vrmesh(scene).summary()
        click.echo(json.dumps(data, indent=2, default=str) if as_json else _summary_text(scene, data))
        return
    from .parse.info import scene_info
    from .vray.files import param_refs
    loaded = load(scene, follow_includes=not no_includes)
    assets = [{"plugin": r.label, "param": r.param, "path": r.path, "loc": str(r.entry.loc if r.entry else r.loc)}
              for r in param_refs(loaded, unread=True)]
    summary = scene_info(loaded, assets=assets)
    if as_json:
        click.echo(json.dumps(summary.to_dict(), indent=2))
        return
    h = summary.header
    click.echo(f"{scene}: {summary.plugin_count} plugins in {summary.block_count} blocks, "
               f"{len(summary.files)} file(s)")
    if h:
        click.echo("  header: " + ", ".join(f"{k}={v}" for k, v in h.items()))
    if summary.includes:
        click.echo("  includes:")
        for inc in summary.includes:
            state = "read" if inc["loaded"] else inc["reason"]
            click.echo(f"    {inc['path']} ({state})")
    click.echo(f"  geometry: {summary.meshes} meshes, {summary.vertices} vertices, {summary.triangles} triangles")
    if summary.frame_range:
        a, b = summary.frame_range
        click.echo(f"  animation: frames {a:g} to {b:g}")
    if summary.assets:
        click.echo("  assets:")
        for a in summary.assets:
            click.echo(f"    {a['path']}  ({a['plugin']}.{a['param']})")
    click.echo("  plugins:")
    width = max((len(t) for t in summary.plugins_by_type), default=0)
    for t, n in summary.plugins_by_type.items():
        click.echo(f"    {t:<{width}}  {n}")


@main.command()
@click.argument("scenes", nargs=-1, required=True, type=click.Path(dir_okay=False))
@click.option("--check", is_flag=True, help="Exit 1 when a file would change; write nothing.")
@click.option("--diff", "show_diff", is_flag=True,
              help="Print a unified diff of what would change; exit 1 if anything would; write nothing.")
@click.option("--in-place", "in_place", is_flag=True, help="Rewrite the files in place.")
@handle_errors
def fmt(scenes: tuple[str, ...], check: bool, show_diff: bool, in_place: bool) -> None:
    """Format SCENES canonically: blocks one blank line apart, '  name=value;' one per line,
    comments kept, payloads and number literals untouched.

    Without --check, --diff or --in-place the formatted text of one file goes to standard output.
    """
    import difflib
    from ._fsutil import atomic_write_text
    if check and in_place:
        raise click.UsageError("--check and --in-place exclude each other")
    if show_diff and (check or in_place):
        raise click.UsageError(f"--diff and {'--check' if check else '--in-place'} exclude each other")
    if not check and not in_place and not show_diff and len(scenes) > 1:
        raise click.UsageError("give --in-place, --check or --diff to format several files")

    def unified(path: str, old: str, new: str) -> str:
        """``a/PATH`` -> ``b/PATH``; a last line without a newline is marked as diff(1) does."""
        lines = difflib.unified_diff(old.splitlines(True), new.splitlines(True), f"a/{path}", f"b/{path}")
        return "".join(ln if ln.endswith("\n") else ln + "\n\\ No newline at end of file\n" for ln in lines)

    changed = 0
    for path in scenes:
        text = read_text(path)
        formatted = format_document(parse_document(text, path))
        if formatted == text:
            continue
        changed += 1
        if check:
            click.echo(f"would reformat {path}")
        elif show_diff:
            click.echo(unified(path, text, formatted), nl=False)
        elif in_place:
            atomic_write_text(path, formatted)
            click.echo(f"reformatted {path}", err=True)
    if not check and not in_place and not show_diff:
        text = read_text(scenes[0])
        click.echo(format_document(parse_document(text, scenes[0])), nl=False)
    if (check or show_diff) and changed:
        sys.exit(EXIT_FINDINGS)


@main.command()
@click.argument("scenes", nargs=-1, required=True, type=click.Path(dir_okay=False))
@handle_errors
def verify(scenes: tuple[str, ...]) -> None:
    """Read SCENES strictly, decode every payload, and check that writing gives each file back
    byte for byte. Exit 1 if any file does not round-trip."""
    bad = 0
    for path in scenes:
        t0 = time.perf_counter()
        scene = load(path, follow_includes=True)
        values = scene.decode_all()
        same = all(_same_as_disk(doc) for doc in scene.documents)
        dt = time.perf_counter() - t0
        size = sum(len(d.text) for d in scene.documents)
        status = "ok" if same else "DIFFERS"
        bad += not same
        click.echo(f"{path}: {status}: {len(scene)} plugins, {values} values decoded, "
                   f"{len(scene.documents)} file(s), {size / 1e6:.2f} MB in {dt:.2f} s")
    if bad:
        sys.exit(EXIT_FINDINGS)


@main.command()
@click.argument("plugin", required=False)
@click.option("--list", "list_all", is_flag=True, help="List every plugin type vrtools knows.")
@click.option("--category", help="With --list: only this category (light, brdf, material, settings, ...).")
@click.option("--search", "word", help="Plugins and parameters whose names contain WORD.")
@click.option("--json", "as_json", is_flag=True, help="Print JSON.")
@handle_errors
def schema(plugin: str | None, list_all: bool, category: str | None, word: str | None, as_json: bool) -> None:
    """Show PLUGIN's parameters (type, default, enum values, range, unit), like plgparams."""
    from .schema import describe
    from .schema.spec import plugin_names, search, spec, suggest_plugins
    if sum(bool(x) for x in (plugin, list_all, word)) != 1:
        raise click.UsageError("give one of PLUGIN, --list or --search WORD")
    if category and not list_all:
        raise click.UsageError("--category goes with --list")
    if list_all:
        specs = [spec(n) for n in plugin_names()]
        rows = [s for s in specs if s is not None and (not category or s.category.lower() == category.lower())]
        if category and not rows:
            cats = sorted({s.category.lower() for s in specs if s is not None})
            _fail_input(f"vrtool: no plugins in category '{category}'; categories: {', '.join(cats)}")
        if as_json:
            click.echo(json.dumps([{"name": s.name, "category": s.category, "current": s.current,
                                    "deprecated": s.deprecation is not None} for s in rows], indent=2))
        else:
            for s in rows:
                mark = "" if s.current else "  (legacy)"
                mark += "  (deprecated)" if s.deprecation else ""
                click.echo(f"{s.name:<36} {s.category}{mark}")
        return
    if word:
        hits = search(word)
        if as_json:
            click.echo(json.dumps([{"plugin": p, "param": q} for p, q in hits], indent=2))
        else:
            for p, q in hits:
                click.echo(p if q is None else f"{p}.{q}")
        if not hits:
            sys.exit(EXIT_FINDINGS)
        return
    assert plugin is not None
    s = spec(plugin)
    if s is None:
        close = suggest_plugins(plugin)
        hint = f"; closest: {', '.join(close)}" if close else ""
        _fail_input(f"vrtool: unknown plugin '{plugin}'{hint}")
    assert s is not None
    if as_json:
        click.echo(json.dumps(describe.plugin_dict(s), indent=2))
    else:
        click.echo("\n".join(describe.plugin_text(s)))


def _summary_text(path: str, data: dict) -> str:
    lines = [f"{path}:"]
    for key, value in data.items():
        lines.append(f"  {key}: {value}")
    return "\n".join(lines)


def _mesh_inputs(paths: tuple[str, ...]) -> list[str]:
    from pathlib import Path
    from .convert.pipeline import is_mesh_input
    out: list[str] = []
    for p in paths:
        path = Path(p)
        if path.is_dir():
            out.extend(str(f) for f in sorted(path.iterdir()) if f.is_file() and is_mesh_input(f.name))
        else:
            out.append(p)
    return out


def _frame_range(ctx: click.Context, param: click.Parameter, value: str | None) -> tuple[float, float] | None:
    """``--vrscene-frames``: ``A-B`` (or one frame ``A``) as two numbers; either may be negative."""
    if value is None:
        return None
    import re
    num = r"-?\d+(?:\.\d*)?"
    m = re.fullmatch(rf"\s*({num})\s*(?:-\s*({num})\s*)?", value)
    if m is None:
        raise click.BadParameter(f"'{value}': expected A-B, e.g. 0-24")
    start = float(m.group(1))
    end = float(m.group(2)) if m.group(2) is not None else start
    if end < start:
        raise click.BadParameter(f"'{value}': the end is before the start")
    return start, end


BIG_INPUT_BYTES = 16 << 20     # inputs at least this big get a progress bar (on a terminal)


def _convert_reporters(inputs: list[str], quiet: bool, stream: Any = None) -> tuple[Any, Any]:
    """(stage message callback, progress-bar callback) for one conversion: nothing when quiet or
    when ``stream`` (stderr) is not a terminal; a bar for big inputs, stage lines for small ones."""
    from .progress import is_terminal, terminal_bar
    stream = sys.stderr if stream is None else stream
    if quiet or not is_terminal(stream):
        return None, None
    size = sum(os.path.getsize(p) for p in inputs if os.path.isfile(p))
    if size >= BIG_INPUT_BYTES:
        label = os.path.basename(inputs[0]) + (f" (+{len(inputs) - 1})" if len(inputs) > 1 else "")
        return None, terminal_bar(label, stream)
    return (lambda msg: click.echo(f"  {msg}", err=True)), None


def _convert_one(job: tuple[list[str], str, Any, bool]) -> list[Any]:
    from .convert.pipeline import convert as run, convert_nodes
    from .convert.pipeline import convert_frames_per_file
    inputs, output, options, quiet = job
    tell, bar = _convert_reporters(inputs, quiet)
    if options.per_node:
        return convert_nodes(inputs, output, options, tell)
    try:
        if options.one_frame_per_file:
            return convert_frames_per_file(inputs, output, options, tell, bar)
        return [run(inputs, output, options, tell, bar)]
    finally:
        if bar is not None:
            bar.close()


@main.command()
@click.argument("paths", nargs=-1, required=True)
@click.option("--info", "info_only", is_flag=True, help="Describe the inputs (like ply2vrmesh -info); write nothing.")
@click.option("--up", type=click.Choice(["y", "z"]), help="Up axis of the output (V-Ray's default is z).")
@click.option("--source-up", type=click.Choice(["y", "z"]), help="Up axis of the input when the file does not say.")
@click.option("--flip", type=click.Choice(["flipYZ", "flipYPosZ", "flipXPosZ"]), help="ply2vrmesh's axis flips; the winding stays correct.")
@click.option("--scale", type=float, default=1.0, show_default=True)
@click.option("--fps", type=click.FloatRange(0, min_open=True), default=None,
              help="Frame rate turning velocities stored per second (Houdini, Alembic without a frame time) into per frame; default 24.")
@click.option("--meters-per-unit", type=float, help="Convert the units a file declares (USD, glTF, .vrscene) to this.")
@click.option("--smooth-angle", type=float, help="Compute smoothed normals where the input has none.")
@click.option("--flip-normals", is_flag=True, help="Turn the mesh inside out (winding and normals).")
@click.option("--flip-vertex-normals", is_flag=True, help="Negate the stored normals only (-flipVertexNormals).")
@click.option("--flip-face-normals", is_flag=True, help="Reverse the winding only (-flipFaceNormals).")
@click.option("--weld", type=float, help="Merge vertices closer than this (0 merges exact duplicates).")
@click.option("--unwrap", is_flag=True, help="Add a UV channel made by xatlas.")
@click.option("--clean", is_flag=True, help="Drop duplicate triangles (degenerate ones are always dropped).")
@click.option("--append", is_flag=True, help="Add the frames to an existing .vrmesh (ply2vrmesh -append).")
@click.option("--map-channel", type=click.IntRange(0, 999), default=1, show_default=True,
              help="Index of the first UV map channel written; more UV sets follow (0 for Maya).")
@click.option("--merge-files", is_flag=True, help="Several inputs into one frame (one merged mesh) instead of one frame each.")
@click.option("--one-frame-per-file", is_flag=True,
              help="One file per frame (inputs, USD time samples, .vrmesh or --vrscene-frames frames): OUT_0001.vrmesh ...")
@click.option("--padding", type=click.IntRange(1, 12), default=4, show_default=True,
              help="Digits of the frame number in --one-frame-per-file names.")
@click.option("--frame", "first_frame", type=int, default=1, show_default=True,
              help="Number of the first --one-frame-per-file file.")
@click.option("--unwrap-max-faces", type=int, default=2_000_000, show_default=True)
@click.option("--faces-per-voxel", type=int, default=10000, show_default=True)
@click.option("--preview-faces", type=int, default=9973, show_default=True)
@click.option("--preview-type", type=click.Choice(["face_sampling", "edge_collapse"]), default="face_sampling",
              show_default=True)
@click.option("--node", help="From a .vrscene: the Node or GeomStaticMesh to convert (default: all meshes).")
@click.option("--apply-transform", is_flag=True, help="From a .vrscene: bake the Node transform.")
@click.option("--vrscene-frames", callback=_frame_range, metavar="A-B",
              help="From a .vrscene: one frame per key time in [A, B] of the animated (interpolate) meshes.")
@click.option("--vrscene-whole-scene", "whole_scene", is_flag=True,
              help="From a .vrscene: every visible Node's mesh, its transform baked, merged into one mesh.")
@click.option("--per-node", is_flag=True, help="One output per glTF node, Alembic object or mesh (OUT_<name>.ext) instead of one merged mesh.")
@click.option("--no-nodes", is_flag=True, help="To .vrscene: only the GeomStaticMesh, no Node or materials.")
@click.option("--proxy-node", help="To .vrscene: a Node whose GeomMeshFile loads this .vrmesh path.")
@click.option("--format", "out_format", type=click.Choice(["vrmesh", "vrscene", "obj", "ply", "glb"]),
              default="vrmesh", show_default=True, help="Output format when OUT is a folder (batch).")
@click.option("--jobs", type=int, default=1, show_default=True, help="Parallel conversions in a batch.")
@click.option("-q", "--quiet", is_flag=True)
@handle_errors
def convert(paths: tuple[str, ...], info_only: bool, up: str | None, source_up: str | None, flip: str | None,
            scale: float, fps: float | None, meters_per_unit: float | None, smooth_angle: float | None,
            flip_normals: bool, flip_vertex_normals: bool, flip_face_normals: bool,
            weld: float | None, unwrap: bool, clean: bool, append: bool, map_channel: int, merge_files: bool,
            one_frame_per_file: bool, padding: int, first_frame: int,
            unwrap_max_faces: int, faces_per_voxel: int, preview_faces: int,
            preview_type: str, node: str | None, apply_transform: bool,
            vrscene_frames: tuple[float, float] | None, whole_scene: bool, per_node: bool, no_nodes: bool,
            proxy_node: str | None, out_format: str, jobs: int, quiet: bool) -> None:
    """Convert meshes: IN... OUT. OBJ, PLY, glTF/GLB, USD, Alembic, Houdini .geo/.bgeo, .vrscene and .vrmesh in; .vrmesh,
    .vrscene (GeomStaticMesh), OBJ, PLY and GLB out. Several inputs into one .vrmesh make frames;
    an OUT folder converts each input on its own (with --jobs)."""
    from pathlib import Path
    from .convert.pipeline import ConvertOptions, read_meshes
    options = ConvertOptions(up=up, source_up=source_up, flip=flip, scale=scale, fps=fps, meters_per_unit=meters_per_unit,
                             smooth_angle=smooth_angle, flip_normals=flip_normals, weld=weld, unwrap=unwrap,
                             unwrap_max_faces=unwrap_max_faces, faces_per_voxel=faces_per_voxel,
                             preview_faces=preview_faces, preview_type=preview_type, node=node,
                             apply_transform=apply_transform, per_node=per_node, scene_nodes=not no_nodes,
                             proxy_node=proxy_node, clean=clean, append=append,
                             flip_vertex_normals=flip_vertex_normals, flip_face_normals=flip_face_normals,
                             map_channel=map_channel, merge_files=merge_files,
                             one_frame_per_file=one_frame_per_file, padding=padding, frame=first_frame,
                             vrscene_frames=vrscene_frames, whole_scene=whole_scene)
    if info_only:
        for path in _mesh_inputs(paths):
            if path.lower().endswith(".vrmesh"):
                from .vray.vrmesh import read_vrmesh
                click.echo(_summary_text(path, read_vrmesh(path).summary()))
                continue
            frames = read_meshes(path, options)
            for i, meshes in enumerate(frames):
                for m in meshes:
                    lo, hi = m.positions.min(axis=0), m.positions.max(axis=0)
                    chans = ", ".join(f"{c.name} ({c.kind})" for c in m.channels) or "none"
                    click.echo(f"{path}: frame {i}: '{m.name}': {m.face_count} polygons, {len(m.positions)} "
                               f"vertices, normals {'yes' if m.normals is not None else 'no'}, channels: {chans}, "
                               f"materials: {', '.join(m.material_names) or 'none'}, "
                               f"bbox {lo.tolist()} - {hi.tolist()}")
        return
    if len(paths) < 2:
        raise click.UsageError("give the input(s) and then the output: vrtool convert IN... OUT")
    *ins, out = paths
    inputs = _mesh_inputs(tuple(ins))
    if not inputs:
        raise click.UsageError("no mesh files among the inputs")
    if Path(out).is_dir():
        jobs_list = [([i], str(Path(out) / f"{Path(i).stem}.{out_format}"), options, quiet) for i in inputs]
    else:
        jobs_list = [(inputs, out, options, quiet)]
    if jobs > 1 and len(jobs_list) > 1:
        jobs_list = [(i, o, opts, True) for i, o, opts, _ in jobs_list]    # no bars from parallel workers
        from concurrent.futures import ProcessPoolExecutor
        from .progress import terminal_bar
        batch = terminal_bar(f"{len(jobs_list)} files, {jobs} jobs", quiet=quiet)
        results = []
        with ProcessPoolExecutor(max_workers=jobs) as pool:
            try:
                for n, rs in enumerate(pool.map(_convert_one, jobs_list), 1):
                    results.extend(rs)
                    if batch is not None:
                        batch(f"{n}/{len(jobs_list)}", n / len(jobs_list))
            finally:
                if batch is not None:
                    batch.close()
    else:
        results = []
        for n, job in enumerate(jobs_list, 1):
            if len(jobs_list) > 1 and not quiet and sys.stderr.isatty():
                click.echo(f"[{n}/{len(jobs_list)}] {job[0][0]}", err=True)
            results.extend(_convert_one(job))
    if not quiet:
        for r in results:
            click.echo(r.summary())
            for note in r.notes:
                click.echo(f"  note: {note.message}")


@main.command()
@click.argument("scene", type=click.Path(dir_okay=False))
@click.option("-o", "--output", required=True, multiple=True, type=click.Path(dir_okay=False),
              help="out.exr (linear) or out.png; repeat to write several from one render")
@click.option("--spp", type=click.IntRange(1), default=None, help="Samples per pixel (default 64 if no other limit).")
@click.option("--time", "time_limit", type=click.FloatRange(0, min_open=True), default=None,
              help="Stop after S seconds.")
@click.option("--noise-threshold", type=click.FloatRange(0, min_open=True), default=None)
@click.option("--width", type=click.IntRange(1), default=None)
@click.option("--height", type=click.IntRange(1), default=None)
@click.option("--region", type=int, nargs=4, default=None, metavar="X0 Y0 X1 Y1")
@click.option("--camera", default=None, help="RenderView name (as V-Ray's -camera).")
@click.option("--seed", type=int, default=0, show_default=True)
@click.option("-q", "--quiet", is_flag=True)
@click.option("--half", is_flag=True, help="EXR as 16-bit half floats (default: 32-bit float).")
@handle_errors
def render(scene: str, output: tuple[str, ...], spp: int | None, time_limit: float | None, noise_threshold: float | None,
           width: int | None, height: int | None, region: tuple[int, int, int, int] | None, camera: str | None,
           seed: int, quiet: bool, half: bool) -> None:
    """Render SCENE with the NumPy + embreex reference path tracer (for validation, not beauty)."""
    from .progress import terminal_bar
    from .render import render_file, tune_malloc, write_outputs
    tune_malloc()      # this is our own process: keep freed heap memory for reuse (~10% faster)
    bar = terminal_bar("render", quiet=quiet)     # None off a terminal: no carriage returns in logs
    try:
        result = render_file(scene, spp=spp, time_limit=time_limit, noise_threshold=noise_threshold, width=width,
                             height=height, region=tuple(region) if region else None, camera=camera, seed=seed,
                             progress=bar)
    finally:
        if bar is not None:
            bar.close()
    write_outputs(result, list(output), half=half)
    if not quiet:
        for warning in result.warnings:
            click.echo(f"warning: {warning.message}", err=True)
    click.echo(result.summary.line())


@main.command()
@click.argument("folder", required=False, type=click.Path(file_okay=False))
@click.option("--spp", type=click.IntRange(1), default=16, show_default=True)
@handle_errors
def demo(folder: str | None, spp: int) -> None:
    """Run the toolchain on a mesh it makes itself: OBJ -> .vrmesh -> scene -> lint -> render.
    Files go to FOLDER (default ./vrtool_demo)."""
    from .demo import run_demo
    from .render import tune_malloc
    tune_malloc()
    run_demo(folder, spp=spp, echo=click.echo)


@main.group()
def assets() -> None:
    """The files scenes reference (textures, proxies, IES profiles, #includes): list and remap."""


@assets.command("list")
@click.argument("scenes", nargs=-1, required=True, type=click.Path(dir_okay=False))
@click.option("--json", "as_json", is_flag=True, help="Print JSON: one object per scene.")
@click.option("--missing", "only_missing", is_flag=True, help="Only files that do not exist; exit 1 if any.")
@handle_errors
def assets_list(scenes: tuple[str, ...], as_json: bool, only_missing: bool) -> None:
    """List every file SCENES reference, where, and whether it exists (resolved as V-Ray does:
    relative to the scene's and the including file's folder, ${VAR}, VRAY_ASSETS_PATH, UDIM and
    frame patterns)."""
    from .assets import list_assets, load_scene, missing
    found = 0
    report = []
    for path in scenes:
        refs = list_assets(load_scene(path))
        lost = missing(refs)
        found += len(lost)
        shown = lost if only_missing else refs
        if as_json:
            report.append({"scene": path, "assets": [r.to_dict() for r in shown], "missing": len(lost)})
        else:
            for r in shown:
                click.echo(str(r))
    if as_json:
        click.echo(json.dumps(report, indent=2))
    if only_missing and found:
        sys.exit(EXIT_FINDINGS)


@assets.command("remap")
@click.argument("scene", type=click.Path(dir_okay=False))
@click.option("--map", "maps", multiple=True, required=True, metavar="FROM=TO",
              help="Rewrite the path prefix FROM to TO (repeatable; the longest FROM wins), "
                   "e.g. --map 'Z:\\proj=/mnt/proj'.")
@click.option("-o", "--output", type=click.Path(dir_okay=False), help="Write the remapped scene here.")
@click.option("--in-place", "in_place", is_flag=True, help="Rewrite the scene and its changed includes.")
@click.option("--check", is_flag=True, help="Exit 1 when any asset is missing after remapping.")
@click.option("--json", "as_json", is_flag=True, help="Print the changes (and missing assets) as JSON.")
@handle_errors
def assets_remap(scene: str, maps: tuple[str, ...], output: str | None, in_place: bool, check: bool,
                 as_json: bool) -> None:
    """Rewrite path prefixes in SCENE's file parameters and #include lines (Windows and POSIX
    forms, either direction); nothing else in the files changes.

    Without -o or --in-place nothing is written: the changes are printed.
    """
    from .assets import list_assets, load_scene, missing, parse_mapping, remap, write_remapped
    if output and in_place:
        raise click.UsageError("-o and --in-place exclude each other")
    mappings = [parse_mapping(m) for m in maps]
    loaded = load_scene(scene)
    changes = remap(loaded, mappings)
    written = write_remapped(loaded, changes, output, in_place=in_place) if output or in_place else []
    lost = []
    if check:  # re-read what was written (OUT's folder decides relative paths), else the scene in memory
        target = output or (scene if in_place else None)
        lost = missing(list_assets(load_scene(target)) if target else list_assets(loaded, changes))
    if as_json:
        click.echo(json.dumps({"changes": [c.to_dict() for c in changes], "written": written,
                               "missing": [r.to_dict() for r in lost]}, indent=2))
    else:
        for c in changes:
            click.echo(str(c))
        for r in lost:
            click.echo(str(r), err=True)
        files = len({c.file for c in changes})
        done = "wrote " + ", ".join(written) if written else "nothing written"
        click.echo(f"{len(changes)} path(s) remapped in {files} file(s); {done}"
                   + (f"; {len(lost)} asset(s) missing" if check else ""), err=True)
    if lost:
        sys.exit(EXIT_FINDINGS)


def _codes(values: tuple[str, ...]) -> list[str]:
    return [c.strip() for v in values for c in v.split(",") if c.strip()]


@main.command()
@click.argument("paths", nargs=-1, type=click.Path())
@click.option("--select", multiple=True, help="Rules to run (codes, prefixes like VR3, names, ALL); comma-separated.")
@click.option("--ignore", multiple=True, help="Rules to skip.")
@click.option("--extend-select", multiple=True, help="Rules to add to the selection.")
@click.option("--config", "config_file", type=click.Path(dir_okay=False, exists=True),
              help="A vrtool.toml or pyproject.toml for every file (default: the nearest one upward from each file).")
@click.option("--standalone", is_flag=True,
              help="Check every file as a whole scene: a fragment's dangling references are errors.")
@click.option("--fix", is_flag=True, help="Apply safe fixes in place.")
@click.option("--unsafe-fixes", is_flag=True, help="With --fix or --diff: also apply fixes that change the render.")
@click.option("--diff", is_flag=True, help="Show what the fixes would change; write nothing.")
@click.option("--output-format", type=click.Choice(["text", "json", "sarif", "github"]), default="text",
              show_default=True)
@click.option("--statistics", is_flag=True, help="Print counts per rule instead of each finding (JSON with --output-format json).")
@click.option("--list-rules", is_flag=True, help="List every rule and exit.")
@click.option("--markdown", is_flag=True, help="With --list-rules: the docs/rules.md catalogue.")
@click.option("--exit-zero", is_flag=True, help="Exit 0 even when there are findings.")
@click.option("--fail-on", type=click.Choice(["info", "warning", "error"]), default="error", show_default=True,
              help="Lowest severity that makes the exit code 1.")
@click.option("-q", "--quiet", is_flag=True, help="No summary line.")
@handle_errors
def lint(paths: tuple[str, ...], select: tuple[str, ...], ignore: tuple[str, ...], extend_select: tuple[str, ...],
         config_file: str | None, standalone: bool, fix: bool, unsafe_fixes: bool, diff: bool, output_format: str,
         statistics: bool, list_rules: bool, markdown: bool, exit_zero: bool, fail_on: str, quiet: bool) -> None:
    """Lint .vrscene files or folders (default: the current folder).

    Each file is linted with the nearest configuration upward from it (--config: one for all).
    Folders are expanded without what the configurations' exclude patterns and .gitignore files
    skip; a file named here is always linted. Exit codes: 0 clean, 1 findings, 2 usage errors or
    unreadable input.
    """
    from pathlib import Path
    from .lint import config as lint_config
    from .lint import report
    from .lint.rule import RULES
    from .lint.run import lint_paths

    if list_rules:
        if markdown:
            click.echo(report.rules_markdown(), nl=False)
        else:
            for code in sorted(RULES):
                r = RULES[code]
                flag = {"safe": "[*]", "unsafe": "[!]"}.get(r.fix or "", "   ")
                click.echo(f"{r.code}  {flag}  {r.name:<32} {r.severity.value:<8} {r.summary}")
        return
    if unsafe_fixes and not (fix or diff):
        raise click.UsageError("--unsafe-fixes goes with --fix or --diff")
    try:
        configs = lint_config.ConfigResolver(
            lint_config.load_file(Path(config_file)) if config_file else None,
            select=_codes(select), ignore=_codes(ignore), extend_select=_codes(extend_select))
        run = lint_paths(paths or (".",), configs, fix=fix, unsafe_fixes=unsafe_fixes, diff=diff,
                         standalone=standalone)
    except lint_config.ConfigError as err:
        _fail_input(f"vrtool: {err}")
    if not run.inputs:
        click.echo("vrtool: no .vrscene files to lint", err=True)
        return
    for bad in run.unreadable:
        click.echo(str(bad), err=True)
    for file_run in run.files:
        for conflict in file_run.conflicts:
            click.echo(f"vrtool: {conflict}", err=True)
        for change in file_run.diffs:
            click.echo(change.unified(), nl=False)
    if diff:
        sys.exit(run.exit_code(fail_on, exit_zero))
    if statistics:
        stats = report.statistics_json if output_format == "json" else report.statistics
        click.echo(stats(run.diagnostics), nl=False)
    else:
        click.echo(report.render(output_format, run.diagnostics, [r.code for r in run.rules]), nl=False)
    if output_format == "text" and not quiet:
        click.echo(report.summary(run.diagnostics, run.fixed, len(run.unreadable)), err=not run.diagnostics)
    sys.exit(run.exit_code(fail_on, exit_zero))


def _same_as_disk(doc: Any) -> bool:
    from .parse.writer import emit_document
    return doc.path is None or emit_document(doc) == read_text(doc.path)


def run() -> None:
    """The ``vrtool`` program: termination signals unwind like Ctrl-C (temporary files are
    removed), then the command group runs."""
    raise_on_termination()
    main()


if __name__ == "__main__":  # pragma: no cover
    run()
