"""Reporters as CI systems read them: SARIF URIs, invocations and notifications; the JSON report's
fields (each documented in docs/json-output.md), end positions, rule URLs and unreadable inputs;
statistics as JSON; docs/rules.md anchors."""

from __future__ import annotations

import json
import re
from pathlib import Path
from urllib.parse import unquote, urlsplit

import pytest

from vrtools.diagnostics import Diagnostic, Severity, SourceLoc
from vrtools.lint import RULES, LintConfig, lint_paths
from vrtools.lint import report
from vrtools.lint.report import artifact_location, as_json, rule_url, sarif, statistics_json

from ..conftest import REPO
from ..runner import run_vrtool

BAD = "RenderView v {\n  fov=\"x\";\n}\nSettingsRaycaster s {\n  embreeUse=0;\n}\n"
CFG = LintConfig(select=["VR103", "VR309"])

# RFC 3986 uri-reference: only unreserved, reserved and percent-escaped characters
URI_CHARS = re.compile(r"^(?:[A-Za-z0-9\-._~:/?#\[\]@!$&'()*+,;=]|%[0-9A-Fa-f]{2})*$")


def cli(*args: str, cwd: Path) -> tuple[int, str, str]:
    return run_vrtool("lint", *args, cwd=cwd)


def tree(tmp_path: Path) -> Path:
    (tmp_path / "my scene#1.vrscene").write_text(BAD)
    (tmp_path / "latin1.vrscene").write_bytes("// caf\xe9\nRenderView v {\n}\n".encode("latin-1"))
    return tmp_path


def physical(result: dict) -> dict:
    return result["locations"][0]["physicalLocation"]


# ---- SARIF --------------------------------------------------------------------------------------

def test_sarif_uris_are_percent_encoded_uri_references_relative_to_srcroot(tmp_path: Path) -> None:
    tree(tmp_path)
    code, out, err = cli("--select", "VR103,VR309", "--output-format", "sarif", ".", cwd=tmp_path)
    run = json.loads(out)["runs"][0]
    assert code == 2 and "latin1.vrscene" in err                     # still on stderr, and in the report
    loc = physical(run["results"][0])["artifactLocation"]
    assert loc == {"uri": "my%20scene%231.vrscene", "uriBaseId": "%SRCROOT%"}
    assert URI_CHARS.match(loc["uri"]) and not urlsplit(loc["uri"]).scheme
    base = run["originalUriBaseIds"]["%SRCROOT%"]["uri"]
    assert base == tmp_path.resolve().as_uri() + "/" and base.endswith("/")
    assert unquote(urlsplit(base + loc["uri"]).path) == str(tmp_path.resolve() / "my scene#1.vrscene")
    assert run["columnKind"] == "unicodeCodePoints"


def test_sarif_absolute_and_climbing_paths_are_file_uris(tmp_path: Path) -> None:
    f = tree(tmp_path) / "my scene#1.vrscene"
    assert artifact_location(str(f)) == {"uri": f.as_uri()}
    assert f.as_uri().startswith("file:///") and "%20" in f.as_uri() and "%23" in f.as_uri()
    sub = tmp_path / "sub"
    sub.mkdir()
    assert artifact_location("../my scene#1.vrscene", sub) == {"uri": f.as_uri()}
    assert artifact_location("./a/../b c.vrscene", sub) == {"uri": "b%20c.vrscene", "uriBaseId": "%SRCROOT%"}
    assert artifact_location("a:b.vrscene")["uri"] == "a%3Ab.vrscene"     # not read as a scheme
    _, out, _ = cli("--select", "VR103", "--output-format", "sarif", str(f), cwd=sub)
    run = json.loads(out)["runs"][0]
    assert physical(run["results"][0])["artifactLocation"] == {"uri": f.as_uri()}
    assert "originalUriBaseIds" not in run                            # no relative URI to resolve


def test_sarif_invocation_and_unreadable_inputs_as_notifications(tmp_path: Path) -> None:
    tree(tmp_path)
    _, out, _ = cli("--select", "VR103", "--output-format", "sarif", ".", cwd=tmp_path)
    (inv,) = json.loads(out)["runs"][0]["invocations"]
    assert inv["executionSuccessful"] is False
    (note,) = inv["toolExecutionNotifications"]
    assert note["level"] == "error" and "latin1.vrscene" in note["message"]["text"]
    assert "UTF-8" in note["message"]["text"]
    assert note["locations"][0]["physicalLocation"]["artifactLocation"] == {
        "uri": "latin1.vrscene", "uriBaseId": "%SRCROOT%"}
    (tmp_path / "latin1.vrscene").unlink()
    _, out, _ = cli("--select", "VR103", "--output-format", "sarif", ".", cwd=tmp_path)
    (inv,) = json.loads(out)["runs"][0]["invocations"]
    assert inv == {"executionSuccessful": True}


def test_sarif_regions_end_at_the_value_token(tmp_path: Path) -> None:
    tree(tmp_path)
    _, out, _ = cli("--select", "VR103,VR309", "--output-format", "sarif", ".", cwd=tmp_path)
    results = json.loads(out)["runs"][0]["results"]
    assert physical(results[0])["region"] == {"startLine": 2, "startColumn": 7, "endLine": 2, "endColumn": 10}
    assert physical(results[1])["region"] == {"startLine": 5, "startColumn": 13, "endLine": 5, "endColumn": 14}


def test_sarif_of_a_plain_list_has_no_end_and_rules_keep_their_docs() -> None:
    d = Diagnostic("VR103", "wrong-type", Severity.ERROR, "m", SourceLoc("a.vrscene", 2, 7))
    run = json.loads(sarif([d], ["VR103"], root="/"))["runs"][0]
    assert physical(run["results"][0])["region"] == {"startLine": 2, "startColumn": 7}
    (rule,) = run["tool"]["driver"]["rules"]
    assert rule["properties"]["docs"] == "docs/rules.md#vr103" and "helpUri" not in rule


def test_sarif_help_uri_when_the_docs_have_an_address(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(report, "DOCS_BASE_URL", "https://example.org/vrtools/")
    (rule,) = json.loads(sarif([], ["VR301"]))["runs"][0]["tool"]["driver"]["rules"]
    assert rule["helpUri"] == "https://example.org/vrtools/docs/rules.md#vr301"


# ---- JSON ---------------------------------------------------------------------------------------

def test_json_findings_have_end_positions_and_rule_urls(tmp_path: Path) -> None:
    tree(tmp_path)
    code, out, _ = cli("--select", "VR103,VR309", "--output-format", "json", ".", cwd=tmp_path)
    entries = json.loads(out)
    assert code == 2
    first = entries[0]
    assert first == {"kind": "finding", "code": "VR103", "name": "wrong-type", "severity": "error",
                     "message": "parameter 'fov' of 'RenderView' takes a number, found a string",
                     "path": "my scene#1.vrscene", "line": 2, "column": 7, "end_line": 2, "end_column": 10,
                     "pointer": "RenderView@v/fov", "fix": None, "url": "docs/rules.md#vr103"}
    assert entries[1]["fix"] == {"description": "set s.embreeUse=1", "safe": True}
    assert (entries[1]["end_line"], entries[1]["end_column"]) == (5, 14)


def test_json_unreadable_inputs_are_entries_not_only_stderr(tmp_path: Path) -> None:
    tree(tmp_path)
    code, out, err = cli("--select", "VR103", "--output-format", "json", ".", cwd=tmp_path)
    *findings, bad = json.loads(out)
    assert [f["kind"] for f in findings] == ["finding"]
    assert bad["kind"] == "unreadable" and bad["code"] is None and bad["name"] == "unreadable-input"
    assert bad["path"] == "latin1.vrscene" and bad["severity"] == "error" and "UTF-8" in bad["message"]
    assert set(bad) == set(findings[0])                               # one shape for every entry
    assert "latin1.vrscene" in err and code == 2
    missing = tmp_path / "missing.vrscene"
    code, out, _ = cli("--output-format", "json", str(missing), cwd=tmp_path)
    (entry,) = json.loads(out)
    assert code == 2 and entry["message"] == "file does not exist" and entry["line"] is None


def test_the_library_s_json_is_the_cli_s(tmp_path: Path) -> None:
    tree(tmp_path)
    run = lint_paths(tmp_path, CFG)
    _, out, _ = cli("--select", "VR103,VR309", "--output-format", "json", str(tmp_path), cwd=tmp_path)
    assert json.loads(out) == json.loads(as_json(run.diagnostics))
    assert json.loads(as_json(run.diagnostics))[-1]["kind"] == "unreadable"
    plain = json.loads(as_json(list(run.diagnostics)))               # a plain list: no ends, no unreadable
    assert plain[0]["end_line"] is None and len(plain) == len(run.diagnostics)


def test_end_positions_of_blocks_includes_and_multi_line_values(tmp_path: Path) -> None:
    f = tmp_path / "s.vrscene"
    f.write_text('#include "nope.vrscene"\nNode n {\n  geometry=m;\n  transform=Transform(\n'
                 '    Matrix(Vector(1, 0, 0), Vector(0, 1, 0), Vector(0, 0, 1)),\n    Vector(0, 0, 0));\n}\n')
    run = lint_paths(f, LintConfig(select=["VR0", "VR2"], standalone=True))
    ends = {d.code: run.diagnostics.end(d) for d in run.diagnostics}
    assert ends["VR201"] == SourceLoc(str(f), 3, 13)                   # 'm' in geometry=m;
    assert ends["VR205"] == SourceLoc(str(f), 1, 23)                   # the include's path, inside the quotes
    doc = run.files[0].result.scene.root
    value = [p for b in doc.blocks for p in b.params if p.name == "transform"][0].value
    d = Diagnostic("VR999", "x", Severity.INFO, "m", doc.loc(value.start))
    assert run.diagnostics.end(d) == SourceLoc(str(f), 6, 21)         # the value spans three lines
    header = Diagnostic("VR999", "x", Severity.INFO, "m", SourceLoc(str(f), 2, 1))
    assert run.diagnostics.end(header) == SourceLoc(str(f), 2, 7)      # 'Node n'


def test_json_output_doc_names_every_field(tmp_path: Path) -> None:
    doc = (REPO / "docs" / "json-output.md").read_text()
    tree(tmp_path)
    _, out, _ = cli("--select", "VR103,VR309", "--output-format", "json", ".", cwd=tmp_path)
    _, stats, _ = cli("--select", "VR103,VR309", "--statistics", "--output-format", "json", ".", cwd=tmp_path)
    keys = {k for e in json.loads(out) for k in e} | {f"fix.{k}" for e in json.loads(out) if e["fix"] for k in e["fix"]}
    keys |= {k for e in json.loads(stats) for k in e}
    for key in keys:
        assert f"`{key}`" in doc, f"docs/json-output.md does not document '{key}'"
    example = re.search(r"```json\n(.*?)```", doc, re.S).group(1)
    assert {k for e in json.loads(example) for k in e} == {k for e in json.loads(out) for k in e}


# ---- statistics, rule docs ----------------------------------------------------------------------

def test_statistics_honour_json(tmp_path: Path) -> None:
    tree(tmp_path)
    code, out, _ = cli("--select", "VR103,VR309", "--statistics", "--output-format", "json", ".", cwd=tmp_path)
    assert code == 2 and json.loads(out) == [
        {"code": "VR103", "name": "wrong-type", "count": 1, "fixable": 0},
        {"code": "VR309", "name": "embree-off", "count": 1, "fixable": 1},
        {"code": None, "name": "unreadable-input", "count": 1, "fixable": 0}]
    assert json.loads(statistics_json([])) == []
    _, text, _ = cli("--select", "VR103,VR309", "--statistics", ".", cwd=tmp_path)
    assert text.splitlines()[0].split() == ["1", "VR103", "wrong-type"]   # text unchanged


def test_every_rule_url_has_its_anchor_in_docs_rules_md() -> None:
    docs = (REPO / "docs" / "rules.md").read_text()
    for code in RULES:
        url = rule_url(code)
        path, anchor = url.split("#")
        assert path == "docs/rules.md" and anchor == code.lower()
        assert f'<a id="{anchor}"></a>\n\n## {code} ' in docs
        assert f"| [{code}](#{anchor}) |" in docs
