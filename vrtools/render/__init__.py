"""vrtools.render: a NumPy + embreex reference path tracer. Not built yet (issue #6)."""
