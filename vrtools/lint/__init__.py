"""vrtools.lint: the .vrscene linter. Not built yet (issue #4)."""
