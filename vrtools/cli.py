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


# ---- options every command shares ------------------------------------------------------------------

class FiniteFloat(click.FloatRange):
    """A float option that refuses ``nan`` and ``inf`` (``float()`` accepts both, and ``nan``
    passes every range check), optionally within a range as ``click.FloatRange``:
    ``type=FiniteFloat()``, ``type=FiniteFloat(0, min_open=True)``."""

    name = "float"

    def convert(self, value: Any, param: click.Parameter | None, ctx: click.Context | None) -> Any:
        import math
        number = value if isinstance(value, float) else click.FLOAT.convert(value, param, ctx)
        if not math.isfinite(number):
            self.fail(f"'{value}' is not a finite number", param, ctx)
        return super().convert(number, param, ctx)

    def __repr__(self) -> str:
        return "FiniteFloat" if self.min is None and self.max is None else f"FiniteFloat({self._describe_range()})"


QUIET_HELP = "Print only the results: no progress, notes or summary lines."


def quiet_option(fn: Callable[..., Any]) -> Callable[..., Any]:
    """``-q/--quiet``, the same on every command (see QUIET_HELP); passes ``quiet``."""
    return click.option("-q", "--quiet", is_flag=True, help=QUIET_HELP)(fn)


def jobs_option(help: str = "Parallel jobs (processes).", default: int = 1) -> Callable[..., Any]:
    """``-j/--jobs N`` (at least 1) for commands with parallel work; passes ``jobs``."""
    return click.option("-j", "--jobs", type=click.IntRange(1), default=default, show_default=True, help=help)


SCHEDULER_HELP = ("Where the batch's tasks run: 'processes' (local worker processes, the default), 'local:N' "
                  "(a Dask cluster of N processes on this machine) or tcp://HOST:PORT (a running Dask scheduler; "
                  "needs vrtools[dask]). Default: $VRTOOL_SCHEDULER, else processes.")


def scheduler_option(fn: Callable[..., Any]) -> Callable[..., Any]:
    """``--scheduler ADDRESS`` for batch commands (see SCHEDULER_HELP); passes ``scheduler``
    (None when not given: :func:`vrtools.executor.executor_for` then reads $VRTOOL_SCHEDULER)."""
    return click.option("--scheduler", default=None, metavar="ADDRESS", help=SCHEDULER_HELP)(fn)


def open_executor(scheduler: str | None, jobs: int | None, *, quiet: bool = False) -> Any:
    """The executor of a batch command (:func:`vrtools.executor.executor_for`), its errors as the
    CLI reports them: a bad ``--scheduler`` is a usage error; no Dask installed names the extra and
    an unreachable scheduler is an input error (both exit 2, through :func:`handle_errors`). On a
    Dask cluster, where the tasks run and the dashboard's address go to stderr (unless ``quiet``)."""
    from .executor import executor_for
    try:
        ex = executor_for(scheduler, jobs)
    except ValueError as err:
        where = "--scheduler" if scheduler is not None else "$VRTOOL_SCHEDULER"
        raise click.UsageError(f"{where}: {err}") from None
    if ex.kind == "dask" and not quiet:
        link = ex.dashboard_link
        click.echo(f"vrtool: running on {ex.describe()}" + (f"; dashboard: {link}" if link else ""), err=True)
    return ex


def output_format_option(*formats: str) -> Callable[[Callable[..., Any]], Callable[..., Any]]:
    """``--output-format text|json|...`` (default text) and ``--json``, its alias for
    ``--output-format json``; the command gets ``output_format`` only."""
    def decorate(fn: Callable[..., Any]) -> Callable[..., Any]:
        @functools.wraps(fn)
        def wrapper(*args: Any, output_format: str | None, as_json: bool, **kwargs: Any) -> Any:
            if as_json and output_format not in (None, "json"):
                raise click.UsageError(f"--json and --output-format {output_format} exclude each other")
            return fn(*args, output_format="json" if as_json else output_format or "text", **kwargs)
        wrapper = click.option("--json", "as_json", is_flag=True,
                               help="Same as --output-format json.")(wrapper)
        return click.option("--output-format", type=click.Choice(list(formats)), default=None,
                            help=f"How to print the results: {', '.join(formats)} [default: text].")(wrapper)
    return decorate


def _finite(value: Any) -> Any:
    """``value`` with every NaN or infinity replaced by None: JSON has no NaN (``json.dumps``
    would write a bare ``NaN``, which no JSON parser reads)."""
    import math
    import numbers
    if isinstance(value, bool) or value is None or isinstance(value, (int, str)):
        return value
    if isinstance(value, numbers.Real):
        number = float(value)
        return number if math.isfinite(number) else None
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_finite(v) for v in value]
    if hasattr(value, "tolist"):      # NumPy arrays and scalars
        return _finite(value.tolist())
    return value


def dumps_json(value: Any) -> str:
    """The JSON every command prints: indented, NaN and infinity as null, anything else that is not
    JSON as its text."""
    return json.dumps(_finite(value), indent=2, default=lambda v: _finite(v) if hasattr(v, "tolist") else str(v),
                      allow_nan=False)


MAIN_EPILOG = """\b
Exit codes (every command):
  0    clean: nothing found, all work done
  1    findings (lint, fmt --check/--diff, verify, assets --missing/--check)
       or failed work
  2    usage or input errors: a bad option, an unreadable or invalid file,
       a missing optional extra
  130  interrupted (Ctrl-C); 128+N: stopped by signal N (SIGTERM: 143);
       either way no half-written output is left behind

\b
Shell completion (bash; zsh_source and fish_source for zsh and fish):
  eval "$(_VRTOOL_COMPLETE=bash_source vrtool)"

\b
Environment:
  VRTOOL_DEBUG=1            the traceback of an internal error
  VRTOOL_MAX_DECODED_BYTES  the bytes one load may decode (default: 64x the
                            scene's text, at least 1 GiB, at most half the RAM)

Every command: vrtool COMMAND --help.
"""


@click.group(context_settings={"help_option_names": ["-h", "--help"]}, epilog=MAIN_EPILOG)
@click.version_option(__version__, prog_name="vrtool")
def main() -> None:
    """vrtool: lossless .vrscene tools for V-Ray pipelines: inspect, format, verify, check
    (lint), remap assets, convert meshes to .vrmesh proxies and render validation images.

    Options common to the commands: --output-format text|json (--json for short) where there is
    machine output, -q/--quiet (only the results) on every command, --jobs N for parallel work.
    """


@main.command(short_help="Summarise a scene or a .vrmesh.")
@click.argument("scene", type=click.Path(dir_okay=False))
@output_format_option("text", "json")
@click.option("--no-includes", is_flag=True, help="Do not read #include'd files.")
@quiet_option
@handle_errors
def info(scene: str, output_format: str, no_includes: bool, quiet: bool) -> None:
    """Summarise SCENE: plugins by type, V-Ray version, includes, geometry totals, assets, frames
    (a .vrmesh: its header, as convert --info).

    Geometry totals come from payload headers: no payload is decoded. In JSON, a value that is not
    a finite number (an infinite key time) is null.
    """
    as_json = output_format == "json"
    if scene.lower().endswith(".vrmesh"):
        from .vray.vrmesh import read_vrmesh
        data = read_vrmesh(scene).summary()
        click.echo(dumps_json(data) if as_json else _summary_text(scene, data))
        return
    from .parse.info import scene_info
    from .vray.files import param_refs
    loaded = load(scene, follow_includes=not no_includes)
    assets = [{"plugin": r.label, "param": r.param, "path": r.path, "loc": str(r.entry.loc if r.entry else r.loc)}
              for r in param_refs(loaded, unread=True)]
    summary = scene_info(loaded, assets=assets)
    if as_json:
        click.echo(dumps_json(summary.to_dict()))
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


@main.command(short_help="Format scenes canonically.")
@click.argument("scenes", nargs=-1, required=True, type=click.Path(dir_okay=False))
@click.option("--check", is_flag=True, help="Exit 1 when a file would change; write nothing.")
@click.option("--diff", "show_diff", is_flag=True,
              help="Print a unified diff of what would change; exit 1 if anything would; write nothing.")
@click.option("--in-place", "in_place", is_flag=True, help="Rewrite the files in place (atomically).")
@quiet_option
@handle_errors
def fmt(scenes: tuple[str, ...], check: bool, show_diff: bool, in_place: bool, quiet: bool) -> None:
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
            if not quiet:
                click.echo(f"reformatted {path}", err=True)
    if not check and not in_place and not show_diff:
        text = read_text(scenes[0])
        click.echo(format_document(parse_document(text, scenes[0])), nl=False)
    if (check or show_diff) and changed:
        sys.exit(EXIT_FINDINGS)


@main.command(short_help="Check that scenes read and round-trip byte for byte.")
@click.argument("scenes", nargs=-1, required=True, type=click.Path(dir_okay=False))
@output_format_option("text", "json")
@click.option("-q", "--quiet", is_flag=True, help="Print only the files that do not round-trip.")
@handle_errors
def verify(scenes: tuple[str, ...], output_format: str, quiet: bool) -> None:
    """Read SCENES strictly, decode every payload, and check that writing gives each file back
    byte for byte. Exit 1 if any file does not round-trip."""
    bad = 0
    report = []
    for path in scenes:
        t0 = time.perf_counter()
        scene = load(path, follow_includes=True)
        values = scene.decode_all()
        differs = [doc.path for doc in scene.documents if not _same_as_disk(doc)]
        dt = time.perf_counter() - t0
        size = sum(len(d.text) for d in scene.documents)
        bad += bool(differs)
        report.append({"path": path, "ok": not differs, "plugins": len(scene), "values_decoded": values,
                       "files": [d.path for d in scene.documents], "differs": differs, "bytes": size})
        if output_format == "text" and (differs or not quiet):
            click.echo(f"{path}: {'DIFFERS' if differs else 'ok'}: {len(scene)} plugins, {values} values decoded, "
                       f"{len(scene.documents)} file(s), {size / 1e6:.2f} MB in {dt:.2f} s")
    if output_format == "json":
        click.echo(dumps_json(report))
    if bad:
        sys.exit(EXIT_FINDINGS)


@main.command(short_help="Show a plugin's parameters, list or search plugins.")
@click.argument("plugin", required=False)
@click.option("--list", "list_all", is_flag=True, help="List every plugin type vrtools knows.")
@click.option("--category", help="With --list: only this category (light, brdf, material, settings, ...).")
@click.option("--search", "word", metavar="WORD", help="Plugins and parameters whose names contain WORD; exit 1 if none.")
@output_format_option("text", "json")
@quiet_option
@handle_errors
def schema(plugin: str | None, list_all: bool, category: str | None, word: str | None, output_format: str,
           quiet: bool) -> None:
    """Show PLUGIN's parameters (type, default, enum values, range, unit), like plgparams."""
    from .schema import describe
    as_json = output_format == "json"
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
            click.echo(dumps_json([{"name": s.name, "category": s.category, "current": s.current,
                                    "deprecated": s.deprecation is not None} for s in rows]))
        else:
            for s in rows:
                mark = "" if s.current else "  (legacy)"
                mark += "  (deprecated)" if s.deprecation else ""
                click.echo(f"{s.name:<36} {s.category}{mark}")
        return
    if word:
        hits = search(word)
        if as_json:
            click.echo(dumps_json([{"plugin": p, "param": q} for p, q in hits]))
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
        click.echo(dumps_json(describe.plugin_dict(s)))
    else:
        click.echo("\n".join(describe.plugin_text(s)))


def _summary_text(path: str, data: dict) -> str:
    lines = [f"{path}:"]
    for key, value in data.items():
        lines.append(f"  {key}: {value}")
    return "\n".join(lines)


def _mesh_inputs(paths: tuple[str, ...]) -> list[str]:
    """Convert's inputs: files as given, folders as their mesh files (sorted), and quoted
    wildcards (``'in/*.obj'``, as ply2vrmesh takes them) expanded in lexical order; a pattern that
    matches nothing is kept, so that reading it names it."""
    import glob
    from pathlib import Path
    from .convert.pipeline import is_mesh_input
    out: list[str] = []
    for p in paths:
        path = Path(p)
        if path.is_dir():
            out.extend(str(f) for f in sorted(path.iterdir()) if f.is_file() and is_mesh_input(f.name))
        elif not path.exists() and glob.has_magic(p):
            hits = sorted(glob.glob(p))
            out.extend(h for h in hits if os.path.isfile(h)) if hits else out.append(p)
        else:
            out.append(p)
    return out


def _is_output_folder(out: str, n_inputs: int) -> bool:
    """Whether OUT names a folder: an existing one, one written with a trailing separator, or,
    with several inputs, a name without an extension (created when missing)."""
    from pathlib import Path
    if Path(out).is_dir() or out.endswith(("/", os.sep)):
        return True
    return n_inputs > 1 and Path(out).suffix == "" and not Path(out).exists()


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
    """A single conversion (not a batch), in this process, with its stage lines or progress bar
    on a terminal; its input error is the command's."""
    from .convert.batch import convert_any
    inputs, output, options, quiet = job
    tell, bar = _convert_reporters(inputs, quiet)
    try:
        return convert_any(inputs, output, options, tell, None if options.per_node else bar)
    finally:
        if bar is not None:
            bar.close()


def _print_convert_result(result: Any) -> None:
    """A conversion's summary line and its notes, on stdout."""
    click.echo(result.summary())
    for note in result.notes:
        click.echo(f"  note: {note.message}")


def _report_batch_item(item: Any, as_json: bool, quiet: bool) -> None:
    """One finished job of a batch: a note when it was run again (stderr), its error (stderr) or
    its results (stdout; in JSON they are printed at the end)."""
    if item.retried and not quiet:
        click.echo(f"vrtool: note: {item.input} was converted again after a worker process died "
                   f"({item.attempts} attempts)", err=True)
    if item.error is not None:
        click.echo(item.error, err=True)
    if not as_json and not quiet:
        for r in item.results:
            _print_convert_result(r)


def _check_batch_outputs(items: list[Any], quiet: bool) -> list[str]:
    """After a batch: remove what killed workers left half-written (a note each), and the message
    of every output a result names that does not exist here (printed on stderr)."""
    from .convert.batch import missing_outputs, remove_stale_temporaries
    for path in remove_stale_temporaries(items):
        if not quiet:
            click.echo(f"vrtool: note: removed {path}, left by a worker process that died while writing it", err=True)
    messages = [f"vrtool: {path}: a worker reported writing it, but it does not exist here (the workers of a "
                "remote Dask scheduler write to their own disk and folder: give absolute paths on a file system "
                "they share)" for path in missing_outputs(items)]
    for message in messages:
        click.echo(message, err=True)
    return messages


def _convert_batch(jobs: list[Any], scheduler: str | None, n_jobs: int | None, as_json: bool,
                   quiet: bool) -> None:
    """An OUT/ batch: every input a task on the executor, each result printed as it streams
    back in input order, one progress bar over the tasks on a terminal. A bad file, or a task
    whose worker died on every attempt, fails alone (exit 2 at the end); a task run again after
    a worker died gets a note; every output the results name must exist here (else exit 2)."""
    from .convert.batch import run_batch
    from .progress import terminal_bar
    items: list[Any] = []
    with open_executor(scheduler, n_jobs, quiet=quiet) as ex:
        bar = terminal_bar(f"convert {len(jobs)} files", quiet=quiet or as_json)
        done = [0]

        def progress(finished: int, total: int) -> None:
            done[0] = finished
            if bar is not None:
                bar(f"{finished}/{total}", finished / total)

        try:
            for item in run_batch(ex, jobs, on_progress=progress):
                items.append(item)
                if bar is not None:
                    bar.clear()
                _report_batch_item(item, as_json, quiet)
                if bar is not None and done[0] < len(jobs):     # the bar again, below the lines printed
                    progress(done[0], len(jobs))
        finally:
            if bar is not None:
                bar.close()
    missing = _check_batch_outputs(items, quiet)
    errors = [item.error for item in items if item.error is not None]
    if as_json:
        click.echo(dumps_json({"results": [r.to_dict() for item in items for r in item.results],
                               "errors": errors + missing,
                               "retried": [{"input": item.input, "attempts": item.attempts}
                                           for item in items if item.retried]}))
    elif not quiet:
        if errors:
            click.echo(f"vrtool: {len(errors)} of {len(jobs)} input(s) failed", err=True)
        if missing:
            click.echo(f"vrtool: {len(missing)} output(s) missing", err=True)
    if errors or missing:
        sys.exit(EXIT_INPUT)


def _mesh_info(path: str, options: Any) -> dict[str, Any]:
    """``--info`` of one input: a .vrmesh's voxel summary, else each frame's meshes as read."""
    from .convert.pipeline import read_meshes
    from .convert.codes import Notes
    if path.lower().endswith(".vrmesh"):
        from .vray.vrmesh import read_vrmesh
        return {"file": path, "format": "vrmesh", **read_vrmesh(path).summary()}
    notes = Notes(strict=options.strict)
    frames = read_meshes(path, options, notes=notes)
    meshes = []
    for i, frame in enumerate(frames):
        for m in frame:
            lo, hi = m.positions.min(axis=0), m.positions.max(axis=0)
            meshes.append({"frame": i, "name": m.name, "polygons": m.face_count,
                           "triangles": int((m.face_sizes - 2).sum()), "vertices": len(m.positions),
                           "normals": m.normals is not None,
                           "channels": [{"name": c.name, "kind": c.kind} for c in m.channels],
                           "materials": list(m.material_names), "bbox": [lo.tolist(), hi.tolist()],
                           "up_axis": m.up_axis, "meters_per_unit": m.meters_per_unit})
    return {"file": path, "format": os.path.splitext(path)[1].lstrip(".").lower(), "frames": len(frames),
            "meshes": meshes, "notes": [{"code": d.code, "message": d.message} for d in notes]}


def _xyz(v: Any) -> str:
    return "(" + ", ".join(f"{float(x):.6g}" for x in v) + ")"


def _mesh_info_text(info: dict[str, Any]) -> str:
    """``--info`` as readable lines (no Python reprs)."""
    path = info["file"]
    if info["format"] == "vrmesh":
        lines = [f"{path}: .vrmesh, {info.get('frames', 1)} frame(s)"]
        for fr in info.get("frame_info") or []:
            box = fr.get("bbox")
            lines.append(f"  frame {fr['frame']}: {fr['faces']} triangles, {fr['vertices']} vertices, "
                         f"{fr['geometry_voxels']} geometry voxels, preview {fr['preview_faces']} faces, normals "
                         f"{'yes' if fr.get('normals') else 'no'}")
            chans = ", ".join(f"{c.get('name') or c.get('index')}" for c in fr.get("map_channels") or []) or "none"
            mats = ", ".join(f"{m['id']} {m['name'] or '(unnamed)'}" for m in fr.get("materials") or []) or "none"
            lines.append(f"    map channels: {chans}")
            lines.append(f"    materials: {mats}")
            if box:
                lines.append(f"    bbox: {_xyz(box[0])} to {_xyz(box[1])}")
        return "\n".join(lines)
    lines = [f"{path}: {info['format']}, {info['frames']} frame(s), {len(info['meshes'])} mesh(es)"]
    for m in info["meshes"]:
        chans = ", ".join(f"{c['name']} ({c['kind']})" for c in m["channels"]) or "none"
        lines.append(f"  frame {m['frame']} '{m['name']}': {m['polygons']} polygons ({m['triangles']} triangles), "
                     f"{m['vertices']} vertices, normals {'yes' if m['normals'] else 'no'}")
        lines.append(f"    map channels: {chans}")
        lines.append(f"    materials: {', '.join(m['materials']) or 'none'}")
        lines.append(f"    bbox: {_xyz(m['bbox'][0])} to {_xyz(m['bbox'][1])}"
                     + (f", +{m['up_axis']} up" if m["up_axis"] else "")
                     + (f", {m['meters_per_unit']:g} m per unit" if m["meters_per_unit"] else ""))
    for n in info["notes"]:
        lines.append(f"  note: {n['message']}")
    return "\n".join(lines)


CONVERT_EPILOG = """\b
Up axis: without --up the axes stay as the file has them (as ply2vrmesh
  does; a note says when the file declares +Y up). V-Ray itself has no up
  axis: give --up z for scenes of Z-up hosts (3ds Max, Blender, SketchUp,
  Rhino, Cinema 4D... exported .vrscene), --up y for Y-up ones (Maya,
  Houdini).
\b
Dirty input: what has one obvious repair is repaired, each repair a note
  with the file, line and count (faces with fewer than 3 corners dropped,
  UVs or normals whose indices are out of range dropped, NaN colours and UVs
  set to 0, PLY values beyond the header ignored); the summary line counts
  them. --strict refuses such input instead (exit 2, nothing written). NaN
  positions a face uses, vertex indices past the vertex count and
  truncated binary files are errors either way.
\b
Batch: an OUT folder (existing, ending in '/', or, with several inputs, a
  name without an extension) is created and gets one file per input;
  quoted wildcards ('in/*.obj') are expanded. Each input is a task on
  local worker processes (--jobs, all cores by default) or on a Dask
  cluster (--scheduler local:N or tcp://HOST:PORT); results are printed
  in input order as they arrive. A bad file is reported and the others
  are converted (the same with any --jobs or --scheduler); a task whose
  worker process died is run again once (a note says so); the exit code
  is 2 if any input failed or an output is missing afterwards. With a
  remote scheduler, give paths its workers see.
"""


@main.command(epilog=CONVERT_EPILOG)
@click.argument("paths", nargs=-1, required=True)
@click.option("--info", "info_only", is_flag=True,
              help="Describe the inputs (like ply2vrmesh -info) and write nothing; --output-format json for JSON.")
@click.option("--up", type=click.Choice(["y", "z"]),
              help="Rotate the mesh so that this axis is up (from the file's up axis, or --source-up). Default: "
                   "keep the file's axes (see below).")
@click.option("--source-up", type=click.Choice(["y", "z"]),
              help="Up axis of the input when the file does not say (OBJ, PLY); used with --up.")
@click.option("--flip", type=click.Choice(["flipYZ", "flipYPosZ", "flipXPosZ"]),
              help="ply2vrmesh's axis flips; the winding stays correct.")
@click.option("--scale", type=FiniteFloat(), default=1.0, show_default=True,
              help="Multiply every position (and velocity) by this factor.")
@click.option("--fps", type=FiniteFloat(0, min_open=True), default=None,
              help="Frame rate turning velocities stored per second (Houdini, PLY, Alembic without a frame time) "
                   "into per frame; default 24.")
@click.option("--velocity", "velocity", metavar="NAME",
              help="Read velocities from this attribute (ply2vrmesh -velocityAttrName): a Houdini point "
                   "attribute (default 'v'), PLY vertex properties NAMEx NAMEy NAMEz (or NAME_x ...). USD, "
                   "Alembic, glTF and .vrscene velocities come from the format's own field.")
@click.option("--meters-per-unit", type=FiniteFloat(0, min_open=True),
              help="Convert the units a file declares (USD, glTF, .vrscene) to this.")
@click.option("--smooth-normals", is_flag=True,
              help="Compute smoothed normals where the input has none (ply2vrmesh -smoothNormals), at "
                   "--smooth-angle (default 30 degrees).")
@click.option("--smooth-angle", type=FiniteFloat(0, 180), metavar="DEGREES",
              help="Crease angle of --smooth-normals; implies it (ply2vrmesh -smoothAngle).")
@click.option("--flip-normals", is_flag=True, help="Turn the mesh inside out (winding and normals).")
@click.option("--flip-vertex-normals", is_flag=True, help="Negate the stored normals only (-flipVertexNormals).")
@click.option("--flip-face-normals", is_flag=True, help="Reverse the winding only (-flipFaceNormals).")
@click.option("--weld", type=FiniteFloat(0), help="Merge vertices closer than this (0 merges exact duplicates).")
@click.option("--unwrap", is_flag=True, help="Add a UV channel made by xatlas.")
@click.option("--clean", is_flag=True, help="Drop duplicate triangles (degenerate ones are always dropped).")
@click.option("--strict", is_flag=True,
              help="Refuse dirty input instead of repairing it: every repair is an error (exit 2, nothing written).")
@click.option("--append", is_flag=True, help="Add the frames to an existing .vrmesh (ply2vrmesh -append).")
@click.option("--map-channel", type=click.IntRange(0, 999), default=1, show_default=True,
              help="Index of the first UV map channel written; more UV sets follow (0 for Maya).")
@click.option("--merge-files", is_flag=True, help="Several inputs into one frame (one merged mesh) instead of one frame each.")
@click.option("--merge-voxels", is_flag=True,
              help="ply2vrmesh -mergeVoxels (merge a file's objects before voxelizing): what vrtool always does, "
                   "so the flag changes nothing; --per-node writes one file per object instead.")
@click.option("--one-frame-per-file", is_flag=True,
              help="One file per frame (inputs, USD time samples, .vrmesh or --vrscene-frames frames): OUT_0001.vrmesh ...")
@click.option("--padding", type=click.IntRange(1, 12), default=4, show_default=True,
              help="Digits of the frame number in --one-frame-per-file names.")
@click.option("--frame", "first_frame", type=int, default=1, show_default=True,
              help="Number of the first --one-frame-per-file file.")
@click.option("--unwrap-max-faces", type=click.IntRange(1), default=2_000_000, show_default=True,
              help="--unwrap refuses meshes with more triangles than this (xatlas time and memory grow fast).")
@click.option("--faces-per-voxel", type=click.IntRange(1), default=10000, show_default=True,
              help="Most triangles in one .vrmesh voxel (ply2vrmesh -facesPerVoxel): V-Ray loads voxels on demand.")
@click.option("--preview-faces", type=click.IntRange(0), default=9973, show_default=True,
              help="Triangles in the .vrmesh preview voxel that viewports draw (ply2vrmesh -previewFaces).")
@click.option("--preview-type", type=click.Choice(["face_sampling", "clustering", "edge_collapse", "combined"]),
              default="face_sampling", show_default=True,
              help="How the preview is made: evenly spaced source triangles; vertex clustering on a grid; quadric "
                   "edge collapse (pymeshlab); clustering then edge collapse, for very large meshes.")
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
@click.option("-j", "--jobs", type=click.IntRange(1), default=None,
              help="Parallel conversions in a batch (an OUT folder): local worker processes (default: all cores; "
                   "1: one after the other in this process). A single conversion runs in this process.")
@scheduler_option
@output_format_option("text", "json")
@quiet_option
@handle_errors
def convert(paths: tuple[str, ...], info_only: bool, up: str | None, source_up: str | None, flip: str | None,
            scale: float, fps: float | None, velocity: str | None, meters_per_unit: float | None,
            smooth_normals: bool, smooth_angle: float | None,
            flip_normals: bool, flip_vertex_normals: bool, flip_face_normals: bool,
            weld: float | None, unwrap: bool, clean: bool, strict: bool, append: bool, map_channel: int,
            merge_files: bool, merge_voxels: bool, one_frame_per_file: bool, padding: int, first_frame: int,
            unwrap_max_faces: int, faces_per_voxel: int, preview_faces: int,
            preview_type: str, node: str | None, apply_transform: bool,
            vrscene_frames: tuple[float, float] | None, whole_scene: bool, per_node: bool, no_nodes: bool,
            proxy_node: str | None, out_format: str, jobs: int | None, scheduler: str | None, output_format: str,
            quiet: bool) -> None:
    """Convert meshes: IN... OUT. OBJ, PLY, glTF/GLB, USD, Alembic, Houdini .geo/.bgeo, .vrscene and .vrmesh in; .vrmesh,
    .vrscene (GeomStaticMesh), OBJ (+ .mtl), PLY and GLB out, keeping materials, normals and UVs.
    Several inputs into one .vrmesh make frames; an OUT folder converts each input on its own, each a task on
    local worker processes (--jobs) or a Dask cluster (--scheduler)."""
    from pathlib import Path
    from .convert.pipeline import ConvertOptions
    from .malloc import tune_malloc
    tune_malloc()      # our own process: NumPy temporaries reused instead of page-faulted again (vrtools.malloc)
    if smooth_normals and smooth_angle is None:
        smooth_angle = 30.0
    options = ConvertOptions(up=up, source_up=source_up, flip=flip, scale=scale, fps=fps, meters_per_unit=meters_per_unit,
                             smooth_angle=smooth_angle, flip_normals=flip_normals, weld=weld, unwrap=unwrap,
                             unwrap_max_faces=unwrap_max_faces, faces_per_voxel=faces_per_voxel,
                             preview_faces=preview_faces, preview_type=preview_type, node=node,
                             apply_transform=apply_transform, per_node=per_node, scene_nodes=not no_nodes,
                             proxy_node=proxy_node, clean=clean, append=append,
                             flip_vertex_normals=flip_vertex_normals, flip_face_normals=flip_face_normals,
                             map_channel=map_channel, merge_files=merge_files,
                             one_frame_per_file=one_frame_per_file, padding=padding, frame=first_frame,
                             vrscene_frames=vrscene_frames, whole_scene=whole_scene, strict=strict,
                             velocity=velocity)
    as_json = output_format == "json"
    if info_only:
        infos = [_mesh_info(path, options) for path in _mesh_inputs(paths)]
        if as_json:
            click.echo(dumps_json(infos))
        else:
            click.echo("\n".join(_mesh_info_text(i) for i in infos))
        return
    if len(paths) < 2:
        raise click.UsageError("give the input(s) and then the output: vrtool convert IN... OUT")
    *ins, out = paths
    inputs = _mesh_inputs(tuple(ins))
    if not inputs:
        raise click.UsageError("no mesh files among the inputs")
    if not _is_output_folder(out, len(inputs)):
        if (scheduler is not None or jobs is not None) and not quiet and not as_json:
            click.echo("vrtool: note: --jobs and --scheduler apply to batches (an OUT/ folder); one conversion "
                       "runs in this process", err=True)
        results = _convert_one((inputs, out, options, quiet))    # one conversion: its error is the command's
        if as_json:
            click.echo(dumps_json({"results": [r.to_dict() for r in results], "errors": [], "retried": []}))
        elif not quiet:
            for r in results:
                _print_convert_result(r)
        return
    from .convert.batch import batch_jobs
    Path(out).mkdir(parents=True, exist_ok=True)
    _convert_batch(batch_jobs(inputs, out, options, fmt=out_format), scheduler, jobs, as_json, quiet)


RENDER_EPILOG = """\b
Sampling: with none of --spp, --time and --noise-threshold the scene
  decides, as V-Ray does: SettingsImageSampler (fixed, adaptive, progressive: subdivs squared are
  samples per pixel, its noise threshold, progressive_maxTime), or
  SettingsRTEngine's stop conditions with --rt-engine; a scene with neither
  renders 64 spp. Any of the three replaces the scene's stop conditions; a
  scene whose settings never stop needs --spp or --time. The summary line
  names what stopped the render. See docs/render-sampling.md.

\b
Tiles and frames run as tasks on vrtools' executor: local worker processes
  (-j of them, default one per core) or a Dask cluster (--scheduler local:N or
  tcp://HOST:PORT; -j does not apply there). The workers read the scene file
  themselves: on a cluster it and the output folder must be at the same path.
  --tiles N     one image cut into N tiles, the same image bit for bit as
                without --tiles; a time limit (--time, or the scene's) is
                refused: each tile would stop at its own time
  --frames A-B  frames A to B (also A, or A-B:STEP), each at its own time
                (interpolate keys are frame numbers), written by its worker:
                a run of # in the file name is the frame (out.####.exr ->
                out.0001.exr), else .NNNN goes before the extension; a frame
                that fails is reported and the others finish (exit 2)
  Examples:
    vrtool render scene.vrscene -o beauty.exr --tiles 16 --scheduler local:4
    vrtool render shot.vrscene -o shot.####.exr --frames 1-24 --spp 64
"""


@main.command(short_help="Render a validation image of a scene.", epilog=RENDER_EPILOG)
@click.argument("scene", type=click.Path(dir_okay=False))
@click.option("-o", "--output", required=True, multiple=True, type=click.Path(dir_okay=False),
              help="out.exr (linear, with alpha and AOV layers) or out.png (RGBA); repeat to write several "
                   "from one render. With --frames a pattern: out.####.exr, or out.exr for out.NNNN.exr.")
@click.option("--spp", type=click.IntRange(1), default=None,
              help="Samples per pixel (exactly, or at most with --noise-threshold); replaces the scene's limits.")
@click.option("--min-spp", type=click.IntRange(1), default=None,
              help="Samples every pixel takes before its noise may stop it.")
@click.option("--time", "time_limit", type=FiniteFloat(0, min_open=True), default=None,
              help="Stop after S seconds; replaces the scene's limits (not with --tiles).")
@click.option("--noise-threshold", type=FiniteFloat(0, min_open=True), default=None,
              help="Stop a pixel once its noise is below this (V-Ray's threshold scale); replaces the scene's "
                   "limits.")
@click.option("--rt-engine", is_flag=True,
              help="Follow SettingsRTEngine's stop conditions (as V-Ray's -rtEngine) instead of "
                   "SettingsImageSampler's.")
@click.option("--width", type=click.IntRange(1), default=None, help="Image width (default: SettingsOutput's).")
@click.option("--height", type=click.IntRange(1), default=None,
              help="Image height (default: SettingsOutput's, or its aspect ratio with --width).")
@click.option("--region", type=int, nargs=4, default=None, metavar="X0 Y0 X1 Y1",
              help="Render only these pixels (default: SettingsOutput's region, else the whole image).")
@click.option("--camera", default=None, help="RenderView name (as V-Ray's -camera).")
@click.option("--seed", type=int, default=0, show_default=True, help="Random seed: the same seed, the same image.")
@click.option("--tiles", type=click.IntRange(1), default=None, metavar="N",
              help="Cut the image into N tiles, each a task on the executor (see below); the same image bit for "
                   "bit.")
@click.option("--frames", default=None, metavar="RANGE",
              help="Render the animation frames A-B (or A, or A-B:STEP), each a task at its own time (see below).")
@scheduler_option
@click.option("-j", "--jobs", type=click.IntRange(1), default=None,
              help="Worker processes (default: one per core); with --tiles or --frames the local pool's size (not "
                   "used on a Dask --scheduler). The image is the same for any number.")
@click.option("-q", "--quiet", is_flag=True, help="Print only the summary line: no progress, no warnings.")
@click.option("--half", is_flag=True, help="EXR as 16-bit half floats (default: 32-bit float).")
@click.option("--timestamp", is_flag=True,
              help="Write the capture date (capDate) and render time into EXR files (default: neither, so the "
                   "same render writes the same bytes).")
@output_format_option("text", "json")
@handle_errors
def render(scene: str, output: tuple[str, ...], spp: int | None, min_spp: int | None, time_limit: float | None,
           noise_threshold: float | None, rt_engine: bool, width: int | None, height: int | None,
           region: tuple[int, int, int, int] | None, camera: str | None, seed: int, tiles: int | None,
           frames: str | None, scheduler: str | None, jobs: int | None, quiet: bool, half: bool, timestamp: bool,
           output_format: str) -> None:
    """Render SCENE with the NumPy + embreex reference path tracer (for validation, not beauty).

    Prints the warnings (what was approximated or left out) on stderr and a summary line on
    stdout (with --output-format json: the summary and warnings as JSON; with --frames one line,
    or one JSON summary, per frame).
    """
    from .progress import terminal_bar
    from .render import default_jobs, render_file, tune_malloc, write_outputs
    tune_malloc()      # this is our own process: keep freed heap memory for reuse (~10% faster)
    as_json = output_format == "json"
    bar = terminal_bar("render", quiet=quiet or as_json)   # None off a terminal: no carriage returns in logs
    options = dict(spp=spp, time_limit=time_limit, noise_threshold=noise_threshold, width=width, height=height,
                   region=tuple(region) if region else None, camera=camera, seed=seed, min_spp=min_spp,
                   rt_engine=rt_engine)

    def report(result: Any) -> None:
        write_outputs(result, list(output), half=half, timestamp=timestamp)
        if as_json:
            click.echo(dumps_json({"scene": scene, **result.summary.to_dict()}))
            return
        if not quiet:
            for warning in result.warnings:
                click.echo(f"warning: {warning.message}", err=True)
        click.echo(result.summary.line())

    if tiles is None and frames is None:
        if scheduler is not None:
            raise click.UsageError("--scheduler applies to --tiles and --frames renders only")
        try:
            result = render_file(scene, progress=bar, jobs=jobs if jobs is not None else default_jobs(), **options)
        finally:
            if bar is not None:
                bar.close()
        report(result)
        return
    from .render.distributed import TileFailed, parse_frames, render_frames, render_tiles
    if tiles is not None and frames is not None:
        raise click.UsageError("--tiles and --frames exclude each other (each frame is already one task)")
    try:
        frame_list = parse_frames(frames) if frames is not None else []
    except ValueError as err:
        raise click.BadParameter(str(err), param_hint="'--frames'") from None
    unit = "tiles" if tiles is not None else "frames"

    def progress(done: int, total: int) -> None:
        if bar is not None:
            bar(unit, done / total, f"{done}/{total} {unit}")

    with open_executor(scheduler, jobs, quiet=quiet or as_json) as ex:
        if jobs is not None and ex.kind == "dask" and not (quiet or as_json):
            click.echo("vrtool: -j/--jobs does not apply on a Dask cluster: its workers run the tasks", err=True)
        if tiles is not None:
            try:
                if bar is not None:
                    bar("compiling", 0.0)
                result = render_tiles(scene, ex, tiles, on_progress=progress, **options)   # type: ignore[arg-type]
            except TileFailed as err:
                if bar is not None:
                    bar.close()
                _fail_input(f"vrtool: {err}; nothing was written")
            finally:
                if bar is not None:
                    bar.close()
            report(result)
            return
        rows: list[dict[str, Any]] = []
        failed = 0
        shown: set[str] = set()
        try:
            for fr in render_frames(scene, ex, frame_list, list(output), half=half, timestamp=timestamp,
                                    on_progress=progress, **options):   # type: ignore[arg-type]
                if bar is not None:
                    bar.close()         # a line of its own under the bar
                failed += not fr.ok
                if as_json:
                    rows.append({"scene": scene, **fr.summary.to_dict()} if fr.ok and fr.summary is not None else
                                {"scene": scene, "frame": float(fr.frame), "outputs": fr.outputs, "error": fr.error})
                    continue
                if not fr.ok:
                    click.echo(f"vrtool: frame {fr.frame} failed: {fr.error}", err=True)
                    continue
                if not quiet and fr.summary is not None:
                    for warning in fr.summary.warnings:
                        if warning.message not in shown:      # once, not once per frame
                            shown.add(warning.message)
                            click.echo(f"warning: {warning.message}", err=True)
                click.echo(fr.summary.line() if fr.summary is not None else f"frame {fr.frame}")
        finally:
            if bar is not None:
                bar.close()
    if as_json:
        click.echo(dumps_json(rows))
    if failed:
        _fail_input(f"vrtool: {failed} of {len(frame_list)} frames failed")


@main.command(short_help="Compare two renders: error metrics, a heatmap, a pass/fail gate.")
@click.argument("reference", type=click.Path(dir_okay=False))
@click.argument("test", type=click.Path(dir_okay=False))
@click.option("--heatmap", "heatmap_path", type=click.Path(dir_okay=False), default=None,
              help="Write a false-colour image of the per-pixel relative error here (PNG).")
@click.option("--heatmap-max", type=FiniteFloat(0, min_open=True), default=None,
              help="The relative error shown as white in the heatmap (default: the 99th percentile).")
@click.option("--max-rmse", type=FiniteFloat(0), default=None, help="Exit 1 when the RMSE exceeds this.")
@click.option("--max-relmse", type=FiniteFloat(0), default=None,
              help="Exit 1 when the relative MSE exceeds this.")
@click.option("--max-flip", type=FiniteFloat(0), default=None,
              help="Exit 1 when the mean FLIP error exceeds this (needs flip-evaluator).")
@click.option("--min-ssim", type=FiniteFloat(-1, 1), default=None, help="Exit 1 when the SSIM is below this.")
@click.option("--no-exposure-match", is_flag=True,
              help="Compare the images as they are (default: TEST is scaled to REFERENCE's mean luminance).")
@click.option("-q", "--quiet", is_flag=True, help="Print only the thresholds that fail.")
@output_format_option("text", "json")
@handle_errors
def compare(reference: str, test: str, heatmap_path: str | None, heatmap_max: float | None, max_rmse: float | None,
            max_relmse: float | None, max_flip: float | None, min_ssim: float | None, no_exposure_match: bool,
            quiet: bool, output_format: str) -> None:
    """Compare TEST with REFERENCE (EXR, PNG, any image OpenImageIO reads): per-channel mean ratio,
    RMSE and relative MSE, SSIM and (with flip-evaluator installed) FLIP, after matching resolution
    and exposure. Exit 1 when a --max-*/--min-* threshold fails, so it can gate a pipeline."""
    from .render.compare import compare_files
    res = compare_files(reference, test, match_exposure=not no_exposure_match, heatmap_path=heatmap_path,
                        heatmap_scale=heatmap_max)
    failed = res.exceeded(max_rmse=max_rmse, max_relmse=max_relmse, max_flip=max_flip, min_ssim=min_ssim)
    if output_format == "json":
        click.echo(dumps_json({**res.to_dict(), "failed": failed, "passed": not failed}))
    elif not quiet:
        for line in res.lines():
            click.echo(line)
    if output_format != "json":
        for message in failed:
            click.echo(f"compare: FAIL: {message}", err=True)
    if failed:
        sys.exit(EXIT_FINDINGS)


@main.command(short_help="Run the whole toolchain on a mesh it makes itself.")
@click.argument("folder", required=False, type=click.Path(file_okay=False))
@click.option("--spp", type=click.IntRange(1), default=16, show_default=True,
              help="Samples per pixel of the preview render.")
@click.option("-q", "--quiet", is_flag=True, help="Print nothing: only the files are written.")
@handle_errors
def demo(folder: str | None, spp: int, quiet: bool) -> None:
    """Run the toolchain on a mesh it makes itself: OBJ -> .vrmesh -> scene -> lint -> render.
    Files go to FOLDER (default ./vrtool_demo)."""
    from .demo import run_demo
    from .render import tune_malloc
    tune_malloc()
    run_demo(folder, spp=spp, echo=(lambda line: None) if quiet else click.echo)


@main.group(short_help="List and remap the files scenes reference.")
def assets() -> None:
    """The files scenes reference (textures, proxies, IES profiles, #includes): list and remap."""


@assets.command("list")
@click.argument("scenes", nargs=-1, required=True, type=click.Path(dir_okay=False))
@output_format_option("text", "json")
@click.option("--missing", "only_missing", is_flag=True, help="Only files that do not exist; exit 1 if any.")
@quiet_option
@handle_errors
def assets_list(scenes: tuple[str, ...], output_format: str, only_missing: bool, quiet: bool) -> None:
    """List every file SCENES reference, where, and whether it exists (resolved as V-Ray does:
    relative to the scene's and the including file's folder, ${VAR}, VRAY_ASSETS_PATH, UDIM and
    frame patterns)."""
    from .assets import list_assets, load_scene, missing
    as_json = output_format == "json"     # JSON: one object per scene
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
        click.echo(dumps_json(report))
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
@output_format_option("text", "json")
@click.option("-q", "--quiet", is_flag=True, help="No summary line (the changes and missing assets are still printed).")
@handle_errors
def assets_remap(scene: str, maps: tuple[str, ...], output: str | None, in_place: bool, check: bool,
                 output_format: str, quiet: bool) -> None:
    """Rewrite path prefixes in SCENE's file parameters and #include lines (Windows and POSIX
    forms, either direction); nothing else in the files changes.

    Without -o or --in-place nothing is written: the changes are printed.
    """
    from .assets import list_assets, load_scene, missing, parse_mapping, remap, write_remapped
    as_json = output_format == "json"     # JSON: the changes, the files written and the missing assets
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
        click.echo(dumps_json({"changes": [c.to_dict() for c in changes], "written": written,
                               "missing": [r.to_dict() for r in lost]}))
    else:
        for c in changes:
            click.echo(str(c))
        for r in lost:
            click.echo(str(r), err=True)
        files = len({c.file for c in changes})
        done = "wrote " + ", ".join(written) if written else "nothing written"
        if not quiet:
            click.echo(f"{len(changes)} path(s) remapped in {files} file(s); {done}"
                       + (f"; {len(lost)} asset(s) missing" if check else ""), err=True)
    if lost:
        sys.exit(EXIT_FINDINGS)


def _lint_in_workers(files: list[str], jobs: int | None, scheduler: str | None) -> bool:
    """Whether ``vrtool lint`` checks ``files`` on an executor rather than in this process: never
    for one file or ``--jobs 1``; always when --jobs N, --scheduler or $VRTOOL_SCHEDULER asks;
    else when the input is big enough to repay starting the workers (lint.run.worth_a_pool)."""
    from .executor import ENV_VAR
    from .lint.run import worth_a_pool
    if len(files) < 2 or jobs == 1:
        return False
    if jobs is not None or scheduler is not None or os.environ.get(ENV_VAR, "").strip():
        return True
    return worth_a_pool(files)


def _codes(values: tuple[str, ...]) -> list[str]:
    return [c.strip() for v in values for c in v.split(",") if c.strip()]


@main.command(short_help="Check scenes against the lint rules; fix what is safe.")
@click.argument("paths", nargs=-1, type=click.Path())
@click.option("--select", multiple=True, help="Rules to run (codes, prefixes like VR3, names, ALL); comma-separated.")
@click.option("--ignore", multiple=True, help="Rules to skip.")
@click.option("--extend-select", multiple=True, help="Rules to add to the selection.")
@click.option("--config", "config_file", type=click.Path(dir_okay=False, exists=True),
              help="A vrtool.toml or pyproject.toml for every file (default: the nearest one upward from each file).")
@click.option("--follow-symlinks", is_flag=True,
              help="In folders, also lint symbolic links that lead out of the folder (default: skipped, with a note).")
@click.option("--standalone", is_flag=True,
              help="Check every file as a whole scene: a fragment's dangling references are errors.")
@click.option("--fix", is_flag=True, help="Apply safe fixes in place.")
@click.option("--unsafe-fixes", is_flag=True, help="With --fix or --diff: also apply fixes that change the render.")
@click.option("--diff", is_flag=True, help="Show what the fixes would change; write nothing.")
@output_format_option("text", "json", "sarif", "github")
@click.option("--statistics", is_flag=True, help="Print counts per rule instead of each finding (JSON with --output-format json).")
@click.option("--list-rules", is_flag=True, help="List every rule and exit.")
@click.option("--markdown", is_flag=True, help="With --list-rules: the docs/rules.md catalogue.")
@click.option("--exit-zero", is_flag=True, help="Exit 0 even when there are findings.")
@click.option("--fail-on", type=click.Choice(["info", "warning", "error"]), default="error", show_default=True,
              help="Lowest severity that makes the exit code 1.")
@click.option("-q", "--quiet", is_flag=True, help="Print only the findings: no summary line, no progress.")
@click.option("-j", "--jobs", type=click.IntRange(1), default=None,
              help="Lint the files on this many local worker processes (1: in this process). Default: in this "
                   "process for one file or small inputs (below 16 MB in all), else all cores (or "
                   "$VRTOOL_SCHEDULER's cluster when it is set and there are several files). --fix and --diff "
                   "always run in this process (fixes of files sharing includes are one transaction).")
@scheduler_option
@handle_errors
def lint(paths: tuple[str, ...], select: tuple[str, ...], ignore: tuple[str, ...], extend_select: tuple[str, ...],
         config_file: str | None, standalone: bool, fix: bool, unsafe_fixes: bool, diff: bool, output_format: str,
         statistics: bool, list_rules: bool, markdown: bool, exit_zero: bool, fail_on: str, quiet: bool,
         jobs: int | None, scheduler: str | None, follow_symlinks: bool) -> None:
    """Lint .vrscene files or folders (default: the current folder).

    Each file is linted with the nearest configuration upward from it (--config: one for all).
    Folders are expanded without what the configurations' exclude patterns and .gitignore files
    skip; a file named here is always linted. When checking, each file can be a task on local
    worker processes (--jobs) or a Dask cluster (--scheduler): the report is the same as in this
    process. Exit codes: 0 clean, 1 findings, 2 usage errors or unreadable input (or a file whose
    worker process died).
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
    from contextlib import ExitStack
    from .progress import terminal_bar
    bar = terminal_bar("lint", quiet=quiet or output_format != "text")
    try:
        with ExitStack() as stack:
            def where(files: list[str]) -> Any:
                """The executor for these files, or None: this process (see _lint_in_workers)."""
                if not _lint_in_workers(files, jobs, scheduler):
                    return None
                return stack.enter_context(open_executor(scheduler, jobs, quiet=quiet))

            def progress(done: int, total: int) -> None:
                if bar is not None and total > 1:       # a bar for a tree, not for one file
                    bar(f"{done}/{total}", done / total)

            configs = lint_config.ConfigResolver(
                lint_config.load_file(Path(config_file)) if config_file else None,
                select=_codes(select), ignore=_codes(ignore), extend_select=_codes(extend_select))
            run = lint_paths(paths or (".",), configs, fix=fix, unsafe_fixes=unsafe_fixes, diff=diff,
                             standalone=standalone, executor=where, on_progress=progress,
                             follow_symlinks=follow_symlinks)
    except lint_config.ConfigError as err:
        _fail_input(f"vrtool: {err}")
    finally:
        if bar is not None:
            bar.close()
    if not run.inputs:
        click.echo("vrtool: no .vrscene files to lint", err=True)
        return
    for bad in run.unreadable:
        click.echo(str(bad), err=True)
    if not quiet:
        for skipped in run.skipped:
            click.echo(f"vrtool: note: {skipped} (--follow-symlinks lints it)", err=True)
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
