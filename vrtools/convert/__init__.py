"""vrtools.convert: meshes to .vrmesh proxies and GeomStaticMesh. Not built yet (issue #5)."""
