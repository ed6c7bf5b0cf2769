"""The type model: which .vrscene value kinds each V-Ray parameter type accepts.

Kinds come from the syntax alone (``vrtools.parse.decode.value_kind``), so checking types never
decodes a payload. ``interpolate`` is unwrapped by the caller: each key's value is checked.
"""

from __future__ import annotations

_NUM = frozenset({"int", "float"})
_REF = frozenset({"ref", "outref"})
_TRANSFORM = frozenset({"Transform", "TransformHex"})

_TYPED_LISTS = frozenset({"ListInt", "ListIntHex", "ListFloat", "ListFloatHex", "ListVector", "ListVectorHex",
                          "ListColor", "ListColorHex", "ListString"})
_INT_LISTS = frozenset({"ListInt", "ListIntHex"})
_FLOAT_LISTS = frozenset({"ListFloat", "ListFloatHex"}) | _INT_LISTS
_VECTOR_LISTS = frozenset({"ListVector", "ListVectorHex"})
_COLOR_LISTS = frozenset({"ListColor", "ListColorHex"}) | _VECTOR_LISTS

#: V-Ray parameter type -> accepted value kinds of a single (non-list) parameter.
SCALAR: dict[str, frozenset[str]] = {
    "INT": _NUM,                      # files write ints; an integral float is tolerated (see checker)
    "BOOL": _NUM,                     # V-Ray's BOOL is an int: values other than 0/1 are modes (checker)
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
}

#: List type -> (the element's scalar type, or None for a list of anything; the typed lists whose
#: elements are of that type).
LISTS: dict[str, tuple[str | None, frozenset[str]]] = {
    "PLUGIN_LIST": ("PLUGIN", frozenset()),
    "INT_LIST": ("INT", _INT_LISTS),
    "BOOL_LIST": ("BOOL", _INT_LISTS),
    "FLOAT_LIST": ("FLOAT", _FLOAT_LISTS),
    "VECTOR_LIST": ("VECTOR", _VECTOR_LISTS),
    "COLOR_LIST": ("COLOR", _COLOR_LISTS),
    "STRING_LIST": ("STRING", frozenset({"ListString"})),
    "TEXTURE_LIST": ("TEXTURE", _COLOR_LISTS | _FLOAT_LISTS),
    "FLOAT_TEXTURE_LIST": ("FLOAT_TEXTURE", _FLOAT_LISTS),
    "TRANSFORM_LIST": ("TRANSFORM", frozenset()),
    "LIST": (None, _TYPED_LISTS),
    "LIST_LIST": (None, _TYPED_LISTS),
}
_ANY_SCALAR = frozenset().union(*SCALAR.values()) | {"string"}


def _list_accepts(element: str | None, typed: frozenset[str]) -> frozenset[str]:
    """One rule for every list type, from V-Ray's coercions: the generic ``List(...)``, every typed
    list whose elements are of the element type, and a single element (V-Ray reads a scalar where a
    list is declared as a list of one; the facts' own defaults for list parameters are scalars)."""
    return frozenset({"List"}) | typed | (SCALAR[element] if element is not None else _ANY_SCALAR)


#: V-Ray parameter type -> accepted value kinds.
ACCEPTED: dict[str, frozenset[str]] = {
    **SCALAR, **{name: _list_accepts(element, typed) for name, (element, typed) in LISTS.items()}}

#: How messages name each V-Ray parameter type (V-Ray's words, not the facts' enum names).
TYPE_NAMES: dict[str, str] = {
    "INT": "an integer", "BOOL": "a boolean (0 or 1)", "FLOAT": "a number", "ENUM": "one of a set of values",
    "STRING": "a string", "COLOR": "a colour", "ACOLOR": "a colour with alpha", "VECTOR": "a vector",
    "MATRIX": "a matrix", "TRANSFORM": "a transform", "TEXTURE": "a colour texture",
    "FLOAT_TEXTURE": "a float texture", "INT_TEXTURE": "an integer texture", "VECTOR_TEXTURE": "a vector texture",
    "MATRIX_TEXTURE": "a matrix texture", "TRANSFORM_TEXTURE": "a transform texture", "PLUGIN": "a plugin",
    "MATERIAL": "a material", "UVWGEN": "a UVW generator", "PLUGIN_LIST": "a list of plugins",
    "INT_LIST": "a list of integers", "BOOL_LIST": "a list of booleans", "FLOAT_LIST": "a list of numbers",
    "VECTOR_LIST": "a list of vectors", "COLOR_LIST": "a list of colours", "STRING_LIST": "a list of strings",
    "TEXTURE_LIST": "a list of textures", "FLOAT_TEXTURE_LIST": "a list of float textures",
    "TRANSFORM_LIST": "a list of transforms", "LIST": "a list", "LIST_LIST": "a list of lists",
}


def type_name(ptype: str) -> str:
    """A V-Ray parameter type in words: ``LIST_LIST`` -> 'a list of lists'."""
    return TYPE_NAMES.get(ptype, ptype.lower().replace("_", " "))


#: How messages name each kind.
KIND_NAMES: dict[str, str] = {
    "int": "an integer", "float": "a number", "string": "a string", "ref": "a plugin reference",
    "outref": "a plugin output reference", "tuple": "a parenthesised tuple", "List": "a list",
    "ListInt": "a list of integers (ListInt)", "ListIntHex": "a list of integers (ListIntHex)",
    "ListFloat": "a list of numbers (ListFloat)", "ListFloatHex": "a list of numbers (ListFloatHex)",
    "ListVector": "a list of vectors (ListVector)", "ListVectorHex": "a list of vectors (ListVectorHex)",
    "ListColor": "a list of colours (ListColor)", "ListColorHex": "a list of colours (ListColorHex)",
    "ListString": "a list of strings (ListString)", "Color": "a colour (Color)",
    "AColor": "a colour with alpha (AColor)", "Vector": "a vector (Vector)", "Matrix": "a matrix (Matrix)",
    "Transform": "a transform (Transform)", "TransformHex": "a transform (TransformHex)",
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
        return type_name(ptype)
    if ptype in LISTS:
        element, _ = LISTS[ptype]
        one = f"or one {type_name(element).split(' ', 1)[1]}" if element else "or a single value"
        return f"{type_name(ptype)} ({one})"
    names = []
    rest = set(allowed)
    if _NUM <= rest:
        names.append("a number")
        rest -= _NUM
    if _REF <= rest:
        names.append("a plugin or its output")
        rest -= _REF
    names += [kind_name(k) for k in sorted(rest)]
    return " or ".join(dict.fromkeys(names))
