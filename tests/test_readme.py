"""Every example in README.md runs against the files the repository ships, and prints what the
README shows.

The README's conventions (also written at the top of its command reference):

- A shell example is a fenced ``text`` block whose first line starts with ``$ ``. Each ``$ ``
  line is a command; the lines after it, up to the next ``$ `` line, are what it prints (standard
  output and standard error interleaved, as on a terminal). A line that is just ``...`` stands for
  any number of lines (none included). Trailing blanks are ignored.
- A command exits 0 unless its comment says otherwise: ``$ vrtool lint farm.vrscene   # exit 1``.
  Anything else after ``#`` is a comment for the reader.
- ``vrtool ...`` runs in this process (``vrtools.cli.main``); ``> FILE`` sends its standard output
  to FILE. ``mkdir``, ``diff``, ``cat`` and ``ls`` run as the programs of those names. Nothing else
  may be shown as a command: a reader could not tell it was not checked.
- Every ``## `` section of the README starts in a fresh copy of ``fixtures/readme/`` (the tour's
  folder, ``/tmp/tour`` in the README); the examples of a section run in order in that copy, so a
  later one sees the files an earlier one wrote.
- Before comparing, the copy's path becomes ``/tmp/tour`` and measured times (``0.12 s``,
  ``3.1 Mrays/s``) become placeholders, in the output and in the README alike.
- A ``pycon`` block is a doctest (``>>>`` lines, expected output after them, ``...`` as doctest's
  ELLIPSIS), run in its section's folder; the blocks of a section share their names.
- A ``toml`` block is a vrtool configuration that must load; a ``yaml`` block naming hooks names
  hooks that ``.pre-commit-hooks.yaml`` defines. A ``sh`` block (installation, ``make``) is not
  run, and shows no ``vrtool`` command.

``python tests/test_readme.py`` prints every shell example with the output the tool gives today,
to paste into the README after a deliberate change.
"""

from __future__ import annotations

import doctest
import os
import re
import shlex
import shutil
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
README = REPO / "README.md"
TOUR_FILES = REPO / "fixtures" / "readme"
TOUR = "/tmp/tour"                       # the folder the README's tour works in
PROGRAMS = {"mkdir", "diff", "cat", "ls"}
ELLIPSIS = "..."


# ---- reading the README ---------------------------------------------------------------------------

@dataclass
class Example:
    """One command and its expected output, or one doctest block."""

    section: int            # index of the '## ' section
    line: int               # 1-based line in README.md
    kind: str               # "shell" or "pycon"
    command: str            # the shell line after '$ ' (without its comment), or the doctest text
    expected: list[str] = field(default_factory=list)
    exit_code: int = 0

    @property
    def id(self) -> str:
        words = self.command.split()[:3] if self.kind == "shell" else ["python"]
        return f"L{self.line}-" + "-".join(re.sub(r"[^\w.]+", "", w) for w in words)


@dataclass
class Block:
    lang: str
    line: int               # line of the opening fence
    section: int
    lines: list[str]


def blocks(text: str) -> list[Block]:
    """Fenced blocks with their language, first line and section."""
    out: list[Block] = []
    section = 0
    lines = text.splitlines()
    i = 0
    while i < len(lines):
        ln = lines[i]
        if ln.startswith("## "):
            section += 1
        m = re.match(r"^```(\S*)\s*$", ln)
        if m:
            j = i + 1
            while j < len(lines) and not lines[j].startswith("```"):
                j += 1
            out.append(Block(m.group(1), i + 1, section, lines[i + 1:j]))
            i = j
        i += 1
    return out


def split_comment(line: str) -> tuple[str, str]:
    """``cmd  # comment`` -> (cmd, comment); a '#' inside quotes is not a comment."""
    quote = None
    for k, ch in enumerate(line):
        if quote:
            if ch == quote:
                quote = None
        elif ch in "'\"":
            quote = ch
        elif ch == "#" and (k == 0 or line[k - 1].isspace()):
            return line[:k].rstrip(), line[k + 1:].strip()
    return line.rstrip(), ""


def examples(text: str | None = None) -> list[Example]:
    text = README.read_text(encoding="utf-8") if text is None else text
    out: list[Example] = []
    for b in blocks(text):
        if b.lang == "text" and b.lines and b.lines[0].startswith("$ "):
            current: Example | None = None
            for k, ln in enumerate(b.lines):
                if ln.startswith("$ "):
                    command, comment = split_comment(ln[2:])
                    m = re.search(r"\bexit (\d+)\b", comment)
                    current = Example(b.section, b.line + 1 + k, "shell", command,
                                      exit_code=int(m.group(1)) if m else 0)
                    out.append(current)
                else:
                    assert current is not None
                    current.expected.append(ln)
        elif b.lang == "pycon":
            out.append(Example(b.section, b.line + 1, "pycon", "\n".join(b.lines) + "\n"))
    return out


# ---- running ----------------------------------------------------------------------------------------

TIMES = [(re.compile(r"\b\d+(?:\.\d+)? Mrays/s"), "<rate> Mrays/s"),
         (re.compile(r"\b\d+(?:\.\d+)? s\b"), "<time> s")]


def normalise(text: str, folder: Path | None = None) -> list[str]:
    if folder is not None:
        for form in {str(folder.resolve()), str(folder)}:
            text = text.replace(form, TOUR)
    for pattern, placeholder in TIMES:
        text = pattern.sub(placeholder, text)
    return [ln.rstrip() for ln in text.splitlines()]


def matches(expected: list[str], actual: list[str]) -> bool:
    """Line by line; an ``...`` line matches any run of lines (none included)."""
    if not expected:
        return not actual
    if expected[0] == ELLIPSIS:
        return any(matches(expected[1:], actual[k:]) for k in range(len(actual) + 1))
    return bool(actual) and expected[0] == actual[0] and matches(expected[1:], actual[1:])


@dataclass
class Outcome:
    exit_code: int
    output: str


def run_shell(command: str, folder: Path) -> Outcome:
    words = shlex.split(command)
    redirect = None
    if ">" in words:
        k = words.index(">")
        assert k == len(words) - 2, f"'>' must be followed by one file name: {command}"
        redirect, words = words[-1], words[:k]
    program = words[0]
    if program == "vrtool":
        from click.testing import CliRunner
        from vrtools.cli import main
        old = os.getcwd()
        os.chdir(folder)
        try:
            env = {"VRAY_ASSETS_PATH": None, "VRTOOL_SCHEDULER": None, "VRTOOL_DEBUG": None, "COLUMNS": "80"}
            r = CliRunner(env=env).invoke(main, words[1:], prog_name="vrtool")
        finally:
            os.chdir(old)
        if r.exception is not None and not isinstance(r.exception, SystemExit):
            raise r.exception
        if redirect is None:
            return Outcome(r.exit_code, r.output)
        (folder / redirect).write_text(r.stdout)
        return Outcome(r.exit_code, r.stderr)
    assert program in PROGRAMS, f"the README shows '{program}', which this test cannot run: {command}"
    if shutil.which(program) is None:
        pytest.skip(f"no '{program}' program on this machine")
    p = subprocess.run(words, cwd=folder, capture_output=True, text=True)
    if redirect is not None:
        (folder / redirect).write_text(p.stdout)
        return Outcome(p.returncode, p.stderr)
    return Outcome(p.returncode, p.stdout + p.stderr)


def run_doctest(ex: Example, folder: Path, globs: dict) -> Outcome:
    test = doctest.DocTestParser().get_doctest(ex.command, globs, f"README.md:{ex.line}", str(README), ex.line)
    report: list[str] = []
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    old = os.getcwd()
    os.chdir(folder)
    try:
        result = runner.run(test, out=report.append, clear_globs=False)
    finally:
        os.chdir(old)
    globs.update(test.globs)         # DocTest copies its globals: hand the names on to the next block
    return Outcome(1 if result.failed else 0, "".join(report))


class Tour:
    """The README's sections, each in its own copy of fixtures/readme, run up to the example a test
    asks for (so that one test can be run on its own, with what comes before it in its section)."""

    def __init__(self, root: Path, all_examples: list[Example]) -> None:
        self.root = root
        self.examples = all_examples
        self.outcomes: dict[int, Outcome] = {}
        self.globs: dict[int, dict] = {}

    def folder(self, section: int) -> Path:
        path = self.root / f"section{section}"
        if not path.exists():
            shutil.copytree(TOUR_FILES, path)
        return path

    def outcome(self, ex: Example) -> Outcome:
        for k, other in enumerate(self.examples):
            if other.section != ex.section or k in self.outcomes:
                continue
            folder = self.folder(other.section)
            if other.kind == "shell":
                self.outcomes[k] = run_shell(other.command, folder)
            else:
                self.outcomes[k] = run_doctest(other, folder, self.globs.setdefault(other.section, {}))
            if other is ex:
                break
        return self.outcomes[self.examples.index(ex)]


EXAMPLES = examples()


@pytest.fixture(scope="module")
def tour(tmp_path_factory: pytest.TempPathFactory) -> Tour:
    return Tour(tmp_path_factory.mktemp("readme"), EXAMPLES)


@pytest.mark.parametrize("ex", EXAMPLES, ids=[e.id for e in EXAMPLES])
def test_example(tour: Tour, ex: Example) -> None:
    got = tour.outcome(ex)
    if ex.kind == "pycon":
        assert got.exit_code == 0, f"README.md:{ex.line}: the Python example fails:\n{got.output}"
        return
    folder = tour.folder(ex.section)
    actual = normalise(got.output, folder)
    expected = normalise("\n".join(ex.expected))
    shown = "\n".join(actual)
    assert got.exit_code == ex.exit_code, (f"README.md:{ex.line}: '{ex.command}' exited {got.exit_code}, "
                                           f"the README says {ex.exit_code}:\n{shown}")
    assert matches(expected, actual), f"README.md:{ex.line}: '{ex.command}' printed:\n{shown}"


# ---- the conventions themselves and the README's other blocks --------------------------------------

def test_the_readme_has_examples_of_every_command() -> None:
    from vrtools.cli import main
    shown = {e.command.split()[1] for e in EXAMPLES if e.kind == "shell" and e.command.startswith("vrtool ")}
    assert set(main.commands) - {"compare"} <= shown, set(main.commands) - shown
    assert any(e.kind == "pycon" for e in EXAMPLES)


def test_no_unchecked_vrtool_command() -> None:
    """A vrtool command outside a checked block would be a claim nobody tests."""
    for b in blocks(README.read_text(encoding="utf-8")):
        if b.lang == "text" and b.lines and b.lines[0].startswith("$ "):
            continue
        for k, ln in enumerate(b.lines):
            assert not re.match(r"^\s*(\$ )?vrtool\s", ln), f"README.md:{b.line + 1 + k}: '{ln}' is not checked"


def test_toml_blocks_are_valid_configurations(tmp_path: Path) -> None:
    from vrtools.lint.config import load_file
    found = 0
    for b in blocks(README.read_text(encoding="utf-8")):
        if b.lang == "toml":
            name = "vrtool.toml" if any(ln.startswith("[lint") for ln in b.lines) else "pyproject.toml"
            path = tmp_path / f"b{b.line}" / name
            path.parent.mkdir()
            path.write_text("\n".join(b.lines) + "\n")
            load_file(path)                              # raises ConfigError with the reason
            found += 1
    assert found


def test_yaml_blocks_name_hooks_that_exist() -> None:
    hooks = set(re.findall(r"^- id: (\S+)", (REPO / ".pre-commit-hooks.yaml").read_text(), re.M))
    named = [h for b in blocks(README.read_text(encoding="utf-8")) if b.lang == "yaml"
             for ln in b.lines for h in re.findall(r"^\s*- id: (\S+)", ln)]
    assert named and set(named) <= hooks, (named, hooks)


def test_counts_the_readme_claims() -> None:
    """'59 lint rules', '489 V-Ray plugins': the numbers the README states are the registry's."""
    from vrtools.lint.rule import RULES
    from vrtools.schema.spec import plugin_names
    text = re.sub(r"^```.*?^```", "", README.read_text(encoding="utf-8"), flags=re.M | re.S)   # prose only
    rules = {int(n) for n in re.findall(r"\b(\d+) (?:lint )?rules\b", text)}
    plugins = {int(n) for n in re.findall(r"\b(\d+) (?:V-Ray )?plugins\b", text)}
    assert rules == {len(RULES)}, rules
    assert plugins == {len(plugin_names())}, plugins


@pytest.mark.parametrize("expected, actual, ok", [
    (["a", "...", "d"], ["a", "b", "c", "d"], True),
    (["a", "..."], ["a"], True),
    (["...", "c"], ["a", "b"], False),
    (["a", "b"], ["a", "b", "c"], False),
    (["a"], [], False),
])
def test_ellipsis_matching(expected: list[str], actual: list[str], ok: bool) -> None:
    assert matches(expected, actual) is ok


def test_parsing_the_conventions() -> None:
    text = ("## one\n```text\n$ vrtool lint a.vrscene   # exit 1: findings\nline\n...\n"
            "$ vrtool fmt --map 'a#b' x  # a comment\n```\n## two\n```pycon\n>>> 1 + 1\n2\n```\n"
            "```text\nnot an example\n```\n")
    got = examples(text)
    assert [(e.section, e.kind, e.command, e.expected, e.exit_code) for e in got] == [
        (1, "shell", "vrtool lint a.vrscene", ["line", "..."], 1),
        (1, "shell", "vrtool fmt --map 'a#b' x", [], 0),
        (2, "pycon", ">>> 1 + 1\n2\n", [], 0)]
    assert normalise("/x/y/f: 0.12 s, 3.1 Mrays/s", Path("/x/y")) == ["/tmp/tour/f: <time> s, <rate> Mrays/s"]


if __name__ == "__main__":       # print what every shell example gives today
    import tempfile
    with tempfile.TemporaryDirectory() as tmp:
        t = Tour(Path(tmp), EXAMPLES)
        for e in EXAMPLES:
            o = t.outcome(e)
            if e.kind == "shell":
                code = f"   # exit {o.exit_code}" if o.exit_code else ""
                print(f"README.md:{e.line}\n$ {e.command}{code}")
                print("\n".join(normalise(o.output, t.folder(e.section))))
            else:
                print(f"README.md:{e.line} (python): {'ok' if o.exit_code == 0 else o.output}")
            print()
        sys.exit(0)
