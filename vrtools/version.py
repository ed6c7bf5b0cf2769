"""The version of vrtools, in a module of its own so that every subpackage can name it without
importing the package root (whose ``__init__`` imports parse)."""

__version__ = "0.1.0"
