"""Mesh readers, one module per format; each returns MeshData (or a list of them)."""
