"""VR003 bad-payload: a hex, ZIPB or ZIPC list that does not decode.

Finds payloads whose declared sizes disagree with their zlib stream, truncated or corrupt
streams, and payload sizes that are not a whole number of elements. This rule decodes every
payload, so it runs with the geometry rules.

Why: V-Ray refuses the whole file, or drops the mesh, when a payload is damaged (a truncated
transfer or a bad hand edit).

Example: ``faces=ListIntHex("ZIPC34000000...")`` declaring 52 bytes whose stream inflates to 48.
Fix: re-export the geometry.
"""

from __future__ import annotations

from typing import Iterator

from ...diagnostics import Severity
from ...parse.syntax import VCall, VName, VNumber, VString
from ..context import LintContext
from ..rule import Finding, rule

#: Values whose decoding cannot fail once the parser has read them (numbers, strings, references,
#: and the fixed-arity calls of numbers): VR003 leaves them alone instead of decoding every Color of
#: a scene (on 20,000 one-Color plugins it was 1.64 of the lint's 1.73 s).
_PLAIN_CALLS = frozenset({"Color", "AColor", "Vector", "Matrix", "Transform"})


def _cannot_fail(node: object) -> bool:
    kind = type(node)
    return kind is VNumber or kind is VString or kind is VName or (kind is VCall and node.name in _PLAIN_CALLS)  # type: ignore[attr-defined]


@rule("VR003", "bad-payload", Severity.ERROR, "a hex, ZIPB or ZIPC list does not decode", needs_geometry=True)
def check(ctx: LintContext) -> Iterator[Finding]:
    checked = [(plugin, entry) for plugin in ctx.plugins()
               if not plugin.plain          # the reader's fast scan proved its values plain: nothing to decode
               for entry in plugin.entries() if not _cannot_fail(entry.param.value)]
    errors = ctx.scene.decode_each([entry for _, entry in checked])    # the payloads inflate on every core
    for (plugin, entry), err in zip(checked, errors):
        if err is not None:
            yield ctx.finding(err.message, plugin, entry.param.name, loc=err.loc)
