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

from . import __version__
from .parse import VrsceneError, dumps, load
from .parse.parser import parse_document
from .parse.scene import read_text
from .parse.writer import format_document

EXIT_OK, EXIT_FINDINGS, EXIT_INPUT = 0, 1, 2


def _fail_input(message: str) -> None:
    click.echo(message, err=True)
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
        except (OSError, ValueError) as err:
            _fail_input(f"vrtool: {err}")
        except click.ClickException:
            raise  # usage errors: click prints them and exits 2
        except KeyboardInterrupt:
            click.echo("vrtool: interrupted", err=True)
            sys.exit(130)
        except Exception as err:  # pragma: no cover - a bug; say so plainly
            if os.environ.get("VRTOOL_DEBUG"):
                raise
            click.echo(f"vrtool: internal error: {type(err).__name__}: {err} "
                       "(set VRTOOL_DEBUG=1 for the traceback and please report it)", err=True)
            sys.exit(EXIT_FINDINGS)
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
    from .parse.info import scene_info
    from .schema.overlay import FILE_PARAMS
    summary = scene_info(load(scene, follow_includes=not no_includes), FILE_PARAMS)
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
            click.echo(f"    {a.path}  ({a.plugin}.{a.param})")
    click.echo("  plugins:")
    width = max((len(t) for t in summary.plugins_by_type), default=0)
    for t, n in summary.plugins_by_type.items():
        click.echo(f"    {t:<{width}}  {n}")


@main.command()
@click.argument("scenes", nargs=-1, required=True, type=click.Path(dir_okay=False))
@click.option("--check", is_flag=True, help="Exit 1 when a file would change; write nothing.")
@click.option("--in-place", "in_place", is_flag=True, help="Rewrite the files in place.")
@handle_errors
def fmt(scenes: tuple[str, ...], check: bool, in_place: bool) -> None:
    """Format SCENES canonically: blocks one blank line apart, '  name=value;' one per line,
    comments kept, payloads and number literals untouched.

    Without --check or --in-place the formatted text of one file goes to standard output.
    """
    from ._fsutil import atomic_write_text
    if check and in_place:
        raise click.UsageError("--check and --in-place exclude each other")
    if not check and not in_place and len(scenes) > 1:
        raise click.UsageError("give --in-place or --check to format several files")
    changed = 0
    for path in scenes:
        text = read_text(path)
        formatted = format_document(parse_document(text, path))
        if formatted == text:
            continue
        changed += 1
        if check:
            click.echo(f"would reformat {path}")
        elif in_place:
            atomic_write_text(path, formatted)
            click.echo(f"reformatted {path}", err=True)
    if not check and not in_place:
        text = read_text(scenes[0])
        click.echo(format_document(parse_document(text, scenes[0])), nl=False)
    if check and changed:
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


def _same_as_disk(doc: Any) -> bool:
    from .parse.writer import emit_document
    return doc.path is None or emit_document(doc) == read_text(doc.path)


if __name__ == "__main__":  # pragma: no cover
    main()
