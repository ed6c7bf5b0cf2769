"""vrtools.schema: V-Ray plugin parameter specs as data, and a checker. Not built yet (issue #3)."""
