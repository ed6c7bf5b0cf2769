"""V-Ray scene semantics shared by every feature: one module per V-Ray concept, decoded in one place.

Between ``schema`` and the feature packages (convert, lint, render, assets): each module here turns
a part of a parsed scene into what the features work with, so the features never decode it
themselves.

``mesh``: GeomStaticMesh <-> mesh data (``TriMesh``, ``MapChannel``, ``MeshSample``); ``vrmesh``: the
.vrmesh format a GeomMeshFile loads; ``bitmap``: BitmapBuffer colour decoding (which transfer
function applies); ``files``: a scene's file references. Animated values are read with
``vrtools.parse.values`` (``first_key``, ``key_at``, ``keyframes``), on the value type itself.
"""
