"""V-Ray .vrmesh proxy files (what a GeomMeshFile loads), read and written in one place.

``read_vrmesh(path).mesh(frame)`` gives a :class:`~vrtools.vray.mesh.TriMesh`; ``write_vrmesh(path,
frames)`` writes one as ply2vrmesh does. Render and convert both go through this package. Inside:
``format`` (layout constants, checksum, names and exporter-info codecs), ``reader``, ``writer``
and ``preview`` (the low-poly preview voxel).
"""

from .format import (CH_EXPORTER, CH_FACE_INFO, CH_FACES, CH_MAP_FACES, CH_MAP_VERTICES, CH_NAMES, CH_NORMAL_FACES,
                     CH_NORMALS, CH_VELOCITIES, CH_VERTICES, CHANNEL_NAMES, DEP_GEOMETRY, FLAG_COMPRESSED, FLAG_FACE,
                     FLAG_INFO, FLAG_MAYA_INFO, FLAG_PLY2VRMESH, FLAG_POINT_CLOUD, FLAG_TOPOLOGY, FLAG_VERTEX,
                     HEADER_SIZE, MAGIC, VERSION, VOXEL_GEOMETRY, VOXEL_PREVIEW, VrmeshNames, channel_label, checksum,
                     encode_names, parse_exporter_info, parse_names)
from .preview import PREVIEW_TYPES, edge_collapse, face_sampling, preview_triangles, sample_faces
from .reader import VrmeshChannel, VrmeshFile, VrmeshFrame, VrmeshVoxel, parse_vrmesh, read_vrmesh
from .writer import EXPORTER_BUILD, VoxelProgress, encode_vrmesh, exporter_text, write_vrmesh

__all__ = [
    "CHANNEL_NAMES", "CH_EXPORTER", "CH_FACES", "CH_FACE_INFO", "CH_MAP_FACES", "CH_MAP_VERTICES", "CH_NAMES",
    "CH_NORMALS", "CH_NORMAL_FACES", "CH_VELOCITIES", "CH_VERTICES", "DEP_GEOMETRY", "EXPORTER_BUILD",
    "FLAG_COMPRESSED", "FLAG_FACE", "FLAG_INFO", "FLAG_MAYA_INFO", "FLAG_PLY2VRMESH", "FLAG_POINT_CLOUD",
    "FLAG_TOPOLOGY", "FLAG_VERTEX", "HEADER_SIZE", "MAGIC", "PREVIEW_TYPES", "VERSION", "VOXEL_GEOMETRY",
    "VOXEL_PREVIEW", "VoxelProgress", "VrmeshChannel", "VrmeshFile", "VrmeshFrame", "VrmeshNames", "VrmeshVoxel",
    "channel_label", "checksum", "edge_collapse", "encode_names", "encode_vrmesh", "exporter_text", "face_sampling",
    "parse_exporter_info", "parse_names", "parse_vrmesh", "preview_triangles", "read_vrmesh", "sample_faces",
    "write_vrmesh",
]
