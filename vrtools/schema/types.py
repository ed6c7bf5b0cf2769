"""The type model: which .vrscene value kinds each V-Ray parameter type accepts.

Kinds come from the syntax alone (``vrtools.parse.decode.value_kind``), so checking types never
decodes a payload. ``interpolate`` is unwrapped by the caller: each key's value is checked.
"""

from __future__ import annotations

_NUM = frozenset({"int", "float"})
_REF = frozenset({"ref", "outref"})
_TRANSFORM = frozenset({"Transform", "TransformHex"})

#: V-Ray parameter type -> accepted value kinds.
ACCEPTED: dict[str, frozenset[str]] = {
    "INT": _NUM,                      # files write ints; an integral float is tolerated (see checker)
    "BOOL": _NUM,
    "FLOAT": _NUM,
    "ENUM": _NUM | {"string"},
    "STRING": frozenset({"string"}),
    "COLOR": frozenset({"Color", "AColor"}),
    "ACOLOR": frozenset({"AColor", "Color"}),
    "VECTOR": frozenset({"Vector"}),
    "MATRIX": frozenset({"Matrix"}),
    "TRANSFORM": _TRANSFORM,
    # texture slots are polymorphic: a plain value of the slot's kind, or a plugin / its output
    "TEXTURE": frozenset({"Color", "AColor"}) | _NUM | _REF,
    "FLOAT_TEXTURE": _NUM | _REF,
    "INT_TEXTURE": _NUM | _REF,
    "VECTOR_TEXTURE": frozenset({"Vector", "Color"}) | _REF,
    "MATRIX_TEXTURE": frozenset({"Matrix"}) | _TRANSFORM | _REF,
    "TRANSFORM_TEXTURE": _TRANSFORM | _REF,
    "PLUGIN": _REF,
    "MATERIAL": _REF,
    "UVWGEN": _REF,
    "PLUGIN_LIST": frozenset({"List"}) | _REF,
    "INT_LIST": frozenset({"ListInt", "ListIntHex", "List"}),
    "BOOL_LIST": frozenset({"ListInt", "ListIntHex", "List"}),
    "FLOAT_LIST": frozenset({"ListFloat", "ListFloatHex", "List"}),
    "VECTOR_LIST": frozenset({"ListVector", "ListVectorHex", "List"}),
    "COLOR_LIST": frozenset({"ListColor", "ListColorHex", "ListVector", "ListVectorHex", "List"}),
    "STRING_LIST": frozenset({"ListString", "List"}),
    "TEXTURE_LIST": frozenset({"List"}),
    "FLOAT_TEXTURE_LIST": frozenset({"List", "ListFloat", "ListFloatHex"}),
    "TRANSFORM_LIST": frozenset({"List"}),
    "LIST": frozenset({"List"}),
    "LIST_LIST": frozenset({"List"}),
}

#: How messages name each kind.
KIND_NAMES: dict[str, str] = {
    "int": "an integer", "float": "a number", "string": "a string", "ref": "a plugin reference",
    "outref": "a plugin output reference", "tuple": "a parenthesised tuple",
}

#: Parameter types whose references point at textures (outputs of texture plugins are allowed).
TEXTURE_TYPES = frozenset({"TEXTURE", "FLOAT_TEXTURE", "INT_TEXTURE", "VECTOR_TEXTURE", "MATRIX_TEXTURE",
                           "TRANSFORM_TEXTURE", "TEXTURE_LIST", "FLOAT_TEXTURE_LIST"})


def kind_name(kind: str) -> str:
    return KIND_NAMES.get(kind, f"{kind}(...)")


def accepts(ptype: str, kind: str) -> bool:
    """Whether a value of ``kind`` may stand in a parameter of type ``ptype`` (unknown types: yes)."""
    allowed = ACCEPTED.get(ptype)
    return allowed is None or kind in allowed


def describe(ptype: str) -> str:
    """The accepted kinds of a type, as a message fragment."""
    allowed = ACCEPTED.get(ptype)
    if not allowed:
        return ptype
    names = []
    rest = set(allowed)
    if _NUM <= rest:
        names.append("a number")
        rest -= _NUM
    names += [kind_name(k) for k in sorted(rest)]
    return " or ".join(names)
