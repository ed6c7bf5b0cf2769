"""glTF 2.0 reader (.gltf with external or data: URI buffers, and binary .glb): the triangle
primitives of the default scene with their node transforms, as MeshData, and each material's PBR
parameters as GltfMaterial for the vrscene writer. Own code (json + numpy), no loader library.

Conventions, converted or kept:

- Texture coordinates: glTF puts the UV origin at the top-left of the image (V grows downwards);
  V-Ray and OBJ put it at the bottom-left. Every TEXCOORD_n is returned as (u, 1 - v, 0) in a
  channel named "TEXCOORD_n".
- Vertex colours: COLOR_n (vec3 or vec4, float or normalised integers) become "COLOR_n" channels
  of kind "color" holding r, g, b (alpha is dropped).
- Units and axes: glTF is metres and Y-up, so meters_per_unit = 1.0 and up_axis = "Y".
- Materials: material_ids are glTF material indices and material_names has one (unique) name per
  glTF material, "material_<i>" when unnamed; primitives without a material get an extra name
  "default" at index len(materials).
- Vertices are per glTF vertex (not welded); normals and channels index them like the positions.

Draco (KHR_draco_mesh_compression) and meshopt (EXT/KHR_meshopt_compression) data are refused with
a MeshError that says how to decompress the file. Skins and morph targets are ignored (the base
shape in the node's transform is read); POINTS and LINES primitives are skipped with a note.
"""

from __future__ import annotations

import base64
import binascii
import json
import logging
import struct
import urllib.parse
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from ..._fsutil import not_a_regular_file
from ...vray.mesh import MapChannel, MeshError, read_input
from ..codes import SIMPLIFIED, SKIPPED_GEOMETRY, Notes
from ..mesh import MeshData, malformed_as_mesh_error
from ..merge import bake_transform, merge_meshes
from ..repair import repair_mesh

log = logging.getLogger(__name__)

_COMPONENT = {5120: np.dtype("<i1"), 5121: np.dtype("<u1"), 5122: np.dtype("<i2"),
              5123: np.dtype("<u2"), 5125: np.dtype("<u4"), 5126: np.dtype("<f4")}
_NORM_MAX = {5120: 127.0, 5121: 255.0, 5122: 32767.0, 5123: 65535.0, 5125: 4294967295.0}
_NCOMP = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT2": 4, "MAT3": 9, "MAT4": 16}
_MODE_NAMES = {0: "POINTS", 1: "LINES", 2: "LINE_LOOP", 3: "LINE_STRIP",
               4: "TRIANGLES", 5: "TRIANGLE_STRIP", 6: "TRIANGLE_FAN"}
_GLB_MAGIC, _CHUNK_JSON, _CHUNK_BIN = 0x46546C67, 0x4E4F534A, 0x004E4942
_DRACO = "KHR_draco_mesh_compression"
_MESHOPT = ("EXT_meshopt_compression", "KHR_meshopt_compression")
_HOW_TO_DECOMPRESS = ("decompress it first, e.g. with glTF-Transform: "
                      "`npx @gltf-transform/cli copy in.glb out.glb` (it decodes Draco and meshopt "
                      "on reading and writes plain buffers)")


# JSON of the wrong shape (a string where an object belongs, a missing key) becomes a MeshError
# rather than a TypeError/KeyError from deep inside the reader
_structure_errors = malformed_as_mesh_error("malformed glTF structure",
                                            (TypeError, KeyError, AttributeError, IndexError, ValueError,
                                             RecursionError))


@dataclass
class GltfTexture:
    """A texture reference of a material: the image's URI as written, the file it names (relative
    URIs resolved against the .gltf's folder; None for images embedded in a buffer or data: URI)."""

    image: int | None
    uri: str | None
    path: Path | None
    mime_type: str | None = None
    texcoord: int = 0                       # which TEXCOORD_n set it reads
    transform: dict | None = None           # KHR_texture_transform as written (not applied)


@dataclass
class GltfMaterial:
    """The metallic-roughness PBR parameters of one glTF material (glTF defaults when absent)."""

    index: int
    name: str                               # the same unique name MeshData.material_names uses
    base_color_factor: tuple[float, float, float, float] = (1.0, 1.0, 1.0, 1.0)   # linear RGBA
    base_color_texture: GltfTexture | None = None
    metallic_factor: float = 1.0
    roughness_factor: float = 1.0
    metallic_roughness_texture: GltfTexture | None = None   # G = roughness, B = metalness
    normal_texture: GltfTexture | None = None
    emissive_factor: tuple[float, float, float] = (0.0, 0.0, 0.0)
    emissive_texture: GltfTexture | None = None
    alpha_mode: str = "OPAQUE"
    alpha_cutoff: float = 0.5
    double_sided: bool = False
    extensions: dict = field(default_factory=dict)   # e.g. KHR_materials_* as written


@_structure_errors
def read_gltf(path: str | Path, *, per_node: bool = False, notes: Notes | None = None) -> list[MeshData]:
    """The triangle meshes of a .gltf/.glb file's default scene (``scene``, else scene 0, else
    every mesh untransformed).

    ``per_node=False``: one MeshData in world space (positions by the node's world matrix, normals
    by its inverse transpose, winding reversed under mirroring transforms). ``per_node=True``: one
    MeshData per mesh node, local positions, its world matrix in ``transform`` and its name (node
    name, else mesh name, else ``node_<i>``); nodes sharing a mesh share its arrays (don't mutate).
    Skipped primitives and ignored features are added to ``notes`` (and logged).
    """
    doc = _Document.load(Path(path), notes)
    names = doc.material_names()
    local: dict[int, MeshData | None] = {}
    out: list[MeshData] = []
    for node_index, mesh_index, world, label in doc.mesh_instances():
        if mesh_index not in local:
            local[mesh_index] = doc.mesh(mesh_index, names)
        mesh = local[mesh_index]
        if mesh is None:
            continue
        if node_index is not None and "skin" in doc.nodes[node_index]:
            doc.notes.add(SIMPLIFIED, f"node {node_index} is skinned: the skin is ignored, the bind pose is read")
        out.append(replace(mesh, transform=world, name=label))
    if not out:
        raise MeshError("the scene has no triangle meshes", doc.where)
    if per_node:
        return out
    return [merge_meshes([bake_transform(m) for m in out], name=doc.path.stem)]


@_structure_errors
def read_gltf_materials(path: str | Path) -> list[GltfMaterial]:
    """Every material of the file, in glTF order (material id i of read_gltf is entry i)."""
    doc = _Document.load(Path(path), None)
    names = doc.material_names()
    out = []
    for i, mat in enumerate(doc.json.get("materials") or []):
        if not isinstance(mat, dict):
            raise MeshError(f"material {i} is not a JSON object", doc.where)
        pbr = mat.get("pbrMetallicRoughness") or {}
        if not isinstance(pbr, dict):
            raise MeshError(f"material {i}: pbrMetallicRoughness must be an object", doc.where)
        out.append(GltfMaterial(
            index=i, name=names[i],
            base_color_factor=_numbers(pbr.get("baseColorFactor", (1, 1, 1, 1)), 4, f"material {i} baseColorFactor",
                                       doc.where),  # type: ignore[arg-type]
            base_color_texture=doc.texture(pbr.get("baseColorTexture"), f"material {i} baseColorTexture"),
            metallic_factor=_numbers([pbr.get("metallicFactor", 1.0)], 1, f"material {i} metallicFactor", doc.where)[0],
            roughness_factor=_numbers([pbr.get("roughnessFactor", 1.0)], 1, f"material {i} roughnessFactor",
                                      doc.where)[0],
            metallic_roughness_texture=doc.texture(pbr.get("metallicRoughnessTexture"),
                                                   f"material {i} metallicRoughnessTexture"),
            normal_texture=doc.texture(mat.get("normalTexture"), f"material {i} normalTexture"),
            emissive_factor=_numbers(mat.get("emissiveFactor", (0, 0, 0)), 3, f"material {i} emissiveFactor",
                                     doc.where),  # type: ignore[arg-type]
            emissive_texture=doc.texture(mat.get("emissiveTexture"), f"material {i} emissiveTexture"),
            alpha_mode=str(mat.get("alphaMode", "OPAQUE")),
            alpha_cutoff=_numbers([mat.get("alphaCutoff", 0.5)], 1, f"material {i} alphaCutoff", doc.where)[0],
            double_sided=bool(mat.get("doubleSided", False)),
            extensions=dict(mat.get("extensions") or {}),
        ))
    return out


@_structure_errors
def read_gltf_image(path: str | Path, image: int) -> tuple[bytes, str | None]:
    """The encoded bytes (PNG, JPEG, ...) and MIME type of image ``image``, wherever it is stored
    (a file, a data: URI or a buffer view, as in most .glb files)."""
    doc = _Document.load(Path(path), None)
    images = doc.json.get("images") or []
    if not _is_int(image) or not 0 <= image < len(images):
        raise MeshError(f"image {image} does not exist: the file has {len(images)}", doc.where)
    img = images[image]
    mime = img.get("mimeType")
    if "bufferView" in img:
        return bytes(doc.buffer_view(img["bufferView"], f"image {image}")[0]), mime
    uri = img.get("uri")
    if not isinstance(uri, str):
        raise MeshError(f"image {image} has neither a uri nor a bufferView", doc.where)
    if uri.startswith("data:"):
        data, data_mime = _decode_data_uri(uri, f"image {image}", doc.where)
        return data, mime or data_mime
    return doc.read_relative(uri, f"image {image}"), mime


class _Document:
    """A parsed glTF file: its JSON, its buffers (loaded on first use) and decoded accessors."""

    def __init__(self, path: Path, doc: dict, glb_bin: memoryview | None, notes: Notes | None) -> None:
        self.path, self.json, self.glb_bin = path, doc, glb_bin
        self.where = str(path)
        self.notes = Notes(notes, path=self.where, log=log)
        self.nodes = doc.get("nodes") or []
        self._buffers: dict[int, memoryview] = {}
        self._accessors: dict[int, np.ndarray] = {}

    # -- loading ---------------------------------------------------------------------------------

    @classmethod
    def load(cls, path: Path, notes: Notes | None) -> "_Document":
        where = str(path)
        data = read_input(path)
        glb_bin = None
        if data[:4] == b"glTF":
            text, glb_bin = _split_glb(data, where)
        else:
            text = data
        try:
            doc = json.loads(bytes(text).decode("utf-8-sig"))
        except RecursionError:
            raise MeshError("the glTF JSON nests too deeply to read", where) from None
        except UnicodeDecodeError as exc:
            raise MeshError(f"the glTF JSON is not UTF-8 (byte {exc.start})", where) from None
        except json.JSONDecodeError as exc:
            raise MeshError(f"the glTF JSON is malformed: {exc.msg} (column {exc.colno})",
                            where, exc.lineno if glb_bin is None else None) from None
        if not isinstance(doc, dict):
            raise MeshError("the glTF JSON is not an object", where)
        _check_shape(doc, where)
        version = str((doc.get("asset") or {}).get("version", "2.0"))
        if version.split(".")[0] != "2":
            raise MeshError(f"glTF version {version}: this reader reads glTF 2.x", where)
        self = cls(path, doc, glb_bin, notes)
        required = doc.get("extensionsRequired") or []
        if _DRACO in required:
            raise self.compressed(_DRACO)
        for ext in _MESHOPT:
            if ext in required:
                raise self.compressed(ext)
        for ext in required:
            if ext != "KHR_mesh_quantization":     # quantised attributes are read as any accessor
                self.notes.add(SIMPLIFIED, f"required extension {ext} is not applied (material extensions "
                               "are passed on as written in GltfMaterial.extensions)")
        return self

    def compressed(self, ext: str) -> MeshError:
        kind = "Draco" if ext == _DRACO else "meshopt"
        return MeshError(f"the file is {kind}-compressed ({ext}), which this reader does not decode; "
                         + _HOW_TO_DECOMPRESS, self.where)

    def resolve(self, uri: str, who: str) -> Path:
        """The file a relative URI names, refused when it leaves the asset's folder (``..``, an
        absolute path, a scheme such as ``file:``) or is not a regular file (a FIFO, a device)."""
        name = urllib.parse.unquote(uri)
        parsed = urllib.parse.urlsplit(uri)
        folder = self.path.parent.resolve()
        file = (folder / name).resolve()
        if (parsed.scheme and len(parsed.scheme) > 1) or Path(name).is_absolute() or name.startswith(("/", "\\")) \
                or not file.is_relative_to(folder):
            raise MeshError(f"{who}: uri '{uri}' leaves the asset's folder: only files in or below "
                            f"'{folder}' are read", self.where)
        why = not_a_regular_file(file)
        if why is not None:
            raise MeshError(f"{who}: '{uri}' {why}", self.where)
        return file

    def read_relative(self, uri: str, who: str) -> bytes:
        file = self.resolve(uri, who)
        try:
            return file.read_bytes()
        except OSError as exc:
            raise MeshError(f"{who}: cannot read '{uri}' ({exc.strerror or exc})", self.where) from None

    def buffer(self, index: object, who: str) -> memoryview:
        if _is_int(index) and index in self._buffers:
            return self._buffers[index]  # type: ignore[index]
        buffers = self.json.get("buffers") or []
        if not _is_int(index) or not 0 <= index < len(buffers):  # type: ignore[operator]
            raise MeshError(f"{who} refers to buffer {index}, but the file has {len(buffers)}", self.where)
        buf = buffers[index]
        uri = buf.get("uri")
        if any(ext in (buf.get("extensions") or {}) for ext in _MESHOPT):
            raise self.compressed(next(e for e in _MESHOPT if e in buf["extensions"]))
        if uri is None:
            if index != 0 or self.glb_bin is None:
                raise MeshError(f"buffer {index} has no uri and the file has no GLB binary chunk", self.where)
            data = self.glb_bin
        elif not isinstance(uri, str):
            raise MeshError(f"buffer {index}: uri must be a string", self.where)
        elif uri.startswith("data:"):
            data = memoryview(_decode_data_uri(uri, f"buffer {index}", self.where)[0])
        else:
            data = memoryview(self.read_relative(uri, f"buffer {index}"))
        length = buf.get("byteLength")
        if not _is_int(length) or length < 0:
            raise MeshError(f"buffer {index}: byteLength must be a non-negative integer", self.where)
        if len(data) < length:
            raise MeshError(f"buffer {index} has {len(data)} bytes, but its byteLength is {length}", self.where)
        self._buffers[index] = data[:length]
        return self._buffers[index]

    def buffer_view(self, index: object, who: str) -> tuple[memoryview, int | None]:
        views = self.json.get("bufferViews") or []
        if not _is_int(index) or not 0 <= index < len(views):  # type: ignore[operator]
            raise MeshError(f"{who} refers to bufferView {index}, but the file has {len(views)}", self.where)
        view = views[index]
        for ext in _MESHOPT:
            if ext in (view.get("extensions") or {}):
                raise self.compressed(ext)
        buf = self.buffer(view.get("buffer"), f"bufferView {index}")
        offset, length = view.get("byteOffset", 0), view.get("byteLength")
        if not _is_int(offset) or not _is_int(length) or offset < 0 or length < 0:
            raise MeshError(f"bufferView {index}: byteOffset and byteLength must be non-negative integers",
                            self.where)
        if offset + length > len(buf):
            raise MeshError(f"bufferView {index} (bytes {offset}..{offset + length}) runs past the end of "
                            f"buffer {view.get('buffer')} ({len(buf)} bytes); {who} uses it", self.where)
        stride = view.get("byteStride")
        return buf[offset:offset + length], stride

    # -- accessors -------------------------------------------------------------------------------

    def _who(self, index: int, what: str) -> str:
        acc = (self.json.get("accessors") or [])[index]
        label = f" '{acc['name']}'" if isinstance(acc.get("name"), str) else ""
        return f"accessor {index}{label} ({what})"

    def raw(self, index: object, what: str, types: tuple[str, ...]) -> tuple[np.ndarray, dict, str]:
        """The accessor's elements as a (count, components) array of its component type, strides
        and sparse substitution applied; its JSON; and a label for messages."""
        accessors = self.json.get("accessors") or []
        if not _is_int(index) or not 0 <= index < len(accessors):  # type: ignore[operator]
            raise MeshError(f"{what} refers to accessor {index}, but the file has {len(accessors)}", self.where)
        acc = accessors[index]
        who = self._who(index, what)
        if acc.get("type") not in types:
            raise MeshError(f"{who} has type {acc.get('type')}: expected {' or '.join(types)}", self.where)
        if index in self._accessors:
            return self._accessors[index], acc, who
        ct = acc.get("componentType")
        dtype = _COMPONENT.get(ct) if _is_int(ct) else None  # type: ignore[arg-type]
        if dtype is None:
            raise MeshError(f"{who} has componentType {acc.get('componentType')}: expected one of "
                            f"{sorted(_COMPONENT)}", self.where)
        ncomp = _NCOMP[acc["type"]]
        count = acc.get("count")
        if not _is_int(count) or count < 0:
            raise MeshError(f"{who}: count must be a non-negative integer, got {count!r}", self.where)
        item = dtype.itemsize * ncomp
        if "bufferView" in acc:
            view, stride = self.buffer_view(acc["bufferView"], who)
            stride = stride or item
            offset = acc.get("byteOffset", 0)
            if not _is_int(stride) or stride < item:
                raise MeshError(f"{who}: byteStride {stride} is smaller than its {item}-byte elements",
                                self.where)
            if not _is_int(offset) or offset < 0:
                raise MeshError(f"{who}: byteOffset must be a non-negative integer", self.where)
            need = offset + stride * (count - 1) + item if count else 0
            if need > len(view):
                raise MeshError(f"{who}: {count} elements of {item} bytes, {stride} bytes apart from byte "
                                f"{offset}, need {need} bytes, but bufferView {acc['bufferView']} has "
                                f"{len(view)}", self.where)
            if count:
                arr = np.ndarray((count, ncomp), dtype=dtype, buffer=view, offset=offset,
                                 strides=(stride, dtype.itemsize)).copy()
            else:
                arr = np.zeros((0, ncomp), dtype=dtype)
        else:
            arr = np.zeros((count, ncomp), dtype=dtype)
        sparse = acc.get("sparse")
        if sparse:
            arr = self._apply_sparse(arr, sparse, dtype, ncomp, who)
        self._accessors[index] = arr
        return arr, acc, who

    def _apply_sparse(self, arr: np.ndarray, sparse: dict, dtype: np.dtype, ncomp: int, who: str) -> np.ndarray:
        n = sparse.get("count")
        if not _is_int(n) or n < 1:
            raise MeshError(f"{who}: sparse count must be a positive integer, got {n!r}", self.where)
        ind, val = sparse.get("indices"), sparse.get("values")
        if not isinstance(ind, dict) or not isinstance(val, dict):
            raise MeshError(f"{who}: sparse indices and values must be objects", self.where)
        ict = ind.get("componentType")
        idtype = _COMPONENT.get(ict) if ict in (5121, 5123, 5125) and _is_int(ict) else None
        if idtype is None:
            raise MeshError(f"{who}: sparse indices componentType must be 5121, 5123 or 5125", self.where)
        indices = self._packed(ind, idtype, 1, n, f"{who} sparse indices")[:, 0].astype(np.int64)
        values = self._packed(val, dtype, ncomp, n, f"{who} sparse values")
        if indices.size and int(indices.max()) >= arr.shape[0]:
            raise MeshError(f"{who}: sparse index {int(indices.max())} is past its {arr.shape[0]} elements",
                            self.where)
        arr[indices] = values
        return arr

    def _packed(self, spec: dict, dtype: np.dtype, ncomp: int, n: int, who: str) -> np.ndarray:
        view, _ = self.buffer_view(spec.get("bufferView"), who)
        offset = spec.get("byteOffset", 0)
        need = offset + n * ncomp * dtype.itemsize
        if not _is_int(offset) or offset < 0 or need > len(view):
            raise MeshError(f"{who}: {n} elements from byte {offset} need {need} bytes, but the bufferView "
                            f"has {len(view)}", self.where)
        return np.frombuffer(view, dtype=dtype, count=n * ncomp, offset=offset).reshape(n, ncomp)

    def floats(self, index: object, what: str, types: tuple[str, ...]) -> np.ndarray:
        """The accessor as float32, normalised integers mapped to [0, 1] or [-1, 1]."""
        arr, acc, _ = self.raw(index, what, types)
        ct = acc["componentType"]
        out = arr.astype(np.float32)
        if ct != 5126 and acc.get("normalized"):
            out /= np.float32(_NORM_MAX[ct])
            if ct in (5120, 5122):
                np.maximum(out, np.float32(-1.0), out=out)
        return out

    def indices(self, index: object, vertex_count: int, what: str) -> np.ndarray:
        arr, acc, who = self.raw(index, what, ("SCALAR",))
        if acc["componentType"] not in (5121, 5123, 5125):
            raise MeshError(f"{who} has componentType {acc['componentType']}: indices must be unsigned "
                            "integers (5121, 5123 or 5125)", self.where)
        idx = arr[:, 0].astype(np.int64)
        if idx.size and int(idx.max()) >= vertex_count:
            bad = int(np.argmax(idx >= vertex_count))
            raise MeshError(f"{who}: index {int(idx[bad])} at position {bad} is past the primitive's "
                            f"{vertex_count} vertices", self.where)
        return idx

    # -- scene -----------------------------------------------------------------------------------

    def material_names(self) -> list[str]:
        """One unique name per material, then "default" if some primitive has no material."""
        names: list[str] = []
        taken: set[str] = set()
        for i, mat in enumerate(self.json.get("materials") or []):
            name = mat.get("name") if isinstance(mat, dict) else None
            name = name if isinstance(name, str) and name else f"material_{i}"
            if name in taken:
                name = f"{name}_{i}"
            while name in taken:
                name += "_"
            taken.add(name)
            names.append(name)
        if any("material" not in p for m in self.json.get("meshes") or [] for p in m.get("primitives") or []):
            name = "default"
            while name in taken:
                name += "_"
            names.append(name)
        return names

    def mesh_instances(self) -> list[tuple[int | None, int, np.ndarray, str]]:
        """(node, mesh, world matrix, name) for every mesh node of the default scene, depth first."""
        meshes = self.json.get("meshes") or []
        scenes = self.json.get("scenes") or []
        if not scenes:
            return [(None, i, np.eye(4), m.get("name") or f"mesh_{i}") for i, m in enumerate(meshes)]
        scene = self.json.get("scene", 0)
        if not _is_int(scene) or not 0 <= scene < len(scenes):
            raise MeshError(f"the default scene is {scene}, but the file has {len(scenes)} scenes", self.where)
        out = []
        seen: set[int] = set()
        stack = [(n, np.eye(4)) for n in reversed(_array_of(scenes[scene].get("nodes"), f"scene {scene} nodes",
                                                             self.where))]
        while stack:
            ni, parent = stack.pop()
            if not _is_int(ni) or not 0 <= ni < len(self.nodes):
                raise MeshError(f"scene {scene} refers to node {ni}, but the file has {len(self.nodes)}",
                                self.where)
            if ni in seen:
                raise MeshError(f"node {ni} is reached twice: glTF nodes must form trees", self.where)
            seen.add(ni)
            node = self.nodes[ni]
            world = parent @ _node_matrix(node, ni, self.where)
            if "mesh" in node:
                mi = node["mesh"]
                if not _is_int(mi) or not 0 <= mi < len(meshes):
                    raise MeshError(f"node {ni} refers to mesh {mi}, but the file has {len(meshes)}", self.where)
                label = node.get("name") or meshes[mi].get("name") or f"node_{ni}"
                out.append((ni, mi, world, str(label)))
            stack.extend((c, world) for c in reversed(_array_of(node.get("children"), f"node {ni} children",
                                                                 self.where)))
        return out

    def mesh(self, index: int, names: list[str]) -> MeshData | None:
        """The mesh's triangle primitives as one MeshData in its local space, or None if it has none."""
        prims = []
        for pi, prim in enumerate(self.json["meshes"][index].get("primitives") or []):
            md = self.primitive(index, pi, prim, names)
            if md is not None:
                prims.append(md)
        if not prims:
            return None
        return merge_meshes(prims)

    def primitive(self, mi: int, pi: int, prim: dict, names: list[str]) -> MeshData | None:
        where = f"mesh {mi} primitive {pi}"
        if _DRACO in (prim.get("extensions") or {}):
            raise self.compressed(_DRACO)
        mode = prim.get("mode", 4)
        if mode not in (4, 5, 6):
            self.notes.add(SKIPPED_GEOMETRY, f"{where}: {_MODE_NAMES.get(mode, f'mode {mode}')} primitive "
                           "skipped (only triangles become mesh faces)")
            return None
        attrs = prim.get("attributes") or {}
        if "POSITION" not in attrs:
            self.notes.add(SKIPPED_GEOMETRY, f"{where}: no POSITION attribute, skipped")
            return None
        if prim.get("targets"):
            self.notes.add(SIMPLIFIED, f"{where}: morph targets ignored, the base shape is read")
        positions = self.floats(attrs["POSITION"], f"{where} POSITION", ("VEC3",))
        n = positions.shape[0]
        if "indices" in prim:
            idx = self.indices(prim["indices"], n, f"{where} indices")
        else:
            idx = np.arange(n, dtype=np.int64)
        tris = _triangles(idx, mode, where, self.where)
        if tris.shape[0] == 0:
            self.notes.add(SKIPPED_GEOMETRY, f"{where}: no triangles, skipped")
            return None
        corners = tris.reshape(-1).astype(np.int32)

        def attribute(name: str, types: tuple[str, ...]) -> np.ndarray:
            arr = self.floats(attrs[name], f"{where} {name}", types)
            if arr.shape[0] != n:
                raise MeshError(f"{self._who(attrs[name], f'{where} {name}')} has {arr.shape[0]} elements, "
                                f"but POSITION has {n}", self.where)
            return arr

        normals = attribute("NORMAL", ("VEC3",)) if "NORMAL" in attrs else None
        channels = []
        for key in sorted((k for k in attrs if _set_number(k, "TEXCOORD_") is not None),
                          key=lambda k: _set_number(k, "TEXCOORD_")):  # type: ignore[arg-type,return-value]
            uv = attribute(key, ("VEC2",))
            values = np.zeros((n, 3), dtype=np.float32)
            values[:, 0] = uv[:, 0]
            values[:, 1] = np.float32(1.0) - uv[:, 1]       # glTF V runs down the image
            channels.append(MapChannel(key, values, corners, "uv"))
        for key in sorted((k for k in attrs if _set_number(k, "COLOR_") is not None),
                          key=lambda k: _set_number(k, "COLOR_")):  # type: ignore[arg-type,return-value]
            rgb = np.ascontiguousarray(attribute(key, ("VEC3", "VEC4"))[:, :3])
            channels.append(MapChannel(key, rgb, corners, "color"))
        material = prim.get("material")
        n_materials = len(self.json.get("materials") or [])
        if material is None:
            mid = n_materials          # the "default" name after the file's materials
        elif _is_int(material) and 0 <= material < n_materials:
            mid = material
        else:
            raise MeshError(f"{where} refers to material {material}, but the file has {n_materials}", self.where)
        md = MeshData(
            positions=positions, face_sizes=np.full(tris.shape[0], 3, dtype=np.int32), corners=corners,
            normals=normals, normal_corners=None if normals is None else corners, channels=channels,
            material_ids=np.full(tris.shape[0], mid, dtype=np.int32), material_names=list(names),
            meters_per_unit=1.0, up_axis="Y", name=str(self.json["meshes"][mi].get("name") or f"mesh_{mi}"),
            source=self.where,
        )
        return repair_mesh(md, self.notes, f"{where}: ")

    def texture(self, info: object, who: str) -> GltfTexture | None:
        if not isinstance(info, dict) or "index" not in info:
            return None
        textures = self.json.get("textures") or []
        ti = info["index"]
        if not _is_int(ti) or not 0 <= ti < len(textures):
            raise MeshError(f"{who} refers to texture {ti}, but the file has {len(textures)}", self.where)
        tex = textures[ti]
        image = tex.get("source")
        if image is None:      # e.g. only KHR_texture_basisu / EXT_texture_webp sources
            image = next((e.get("source") for e in (tex.get("extensions") or {}).values()
                          if isinstance(e, dict) and "source" in e), None)
        images = self.json.get("images") or []
        uri = mime = path = None
        if image is not None:
            if not _is_int(image) or not 0 <= image < len(images):
                raise MeshError(f"texture {ti} refers to image {image}, but the file has {len(images)}", self.where)
            uri, mime = images[image].get("uri"), images[image].get("mimeType")
            if isinstance(uri, str) and not uri.startswith("data:"):
                path = (self.path.parent / urllib.parse.unquote(uri)).resolve()
        return GltfTexture(image=image, uri=uri, path=path, mime_type=mime,
                           texcoord=int(info.get("texCoord", 0)),
                           transform=(info.get("extensions") or {}).get("KHR_texture_transform"))


_TOP_ARRAYS = ("accessors", "bufferViews", "buffers", "meshes", "nodes", "scenes", "materials", "textures",
               "images", "extensionsRequired", "extensionsUsed")


def _check_shape(doc: dict, where: str) -> None:
    """The JSON's top-level arrays hold objects, meshes hold primitives with attribute objects:
    checked up front so that a wrong shape is named, not met later as a TypeError."""
    def kind(x: object) -> str:
        return {dict: "an object", list: "an array", str: "a string", bool: "a boolean",
                type(None): "null"}.get(type(x), "a number")

    if "asset" in doc and not isinstance(doc["asset"], dict):
        raise MeshError(f"'asset' must be an object, not {kind(doc['asset'])}", where)
    for key in _TOP_ARRAYS:
        arr = doc.get(key)
        if arr is None:
            continue
        if not isinstance(arr, list):
            raise MeshError(f"'{key}' must be an array, not {kind(arr)}", where)
        want = str if key.startswith("extensions") else dict
        for i, item in enumerate(arr):
            if not isinstance(item, want):
                raise MeshError(f"{key}[{i}] must be {kind(want())}, not {kind(item)}", where)
    for mi, mesh in enumerate(doc.get("meshes") or []):
        prims = mesh.get("primitives")
        if not isinstance(prims, list) or not all(isinstance(p, dict) for p in prims):
            raise MeshError(f"meshes[{mi}].primitives must be an array of objects", where)
        for pi, prim in enumerate(prims):
            for key in ("attributes", "extensions"):
                if key in prim and not isinstance(prim[key], dict):
                    raise MeshError(f"meshes[{mi}].primitives[{pi}].{key} must be an object, "
                                    f"not {kind(prim[key])}", where)
    for i, acc in enumerate(doc.get("accessors") or []):
        if "sparse" in acc and not isinstance(acc["sparse"], dict):
            raise MeshError(f"accessors[{i}].sparse must be an object, not {kind(acc['sparse'])}", where)


def _split_glb(data: bytes, where: str) -> tuple[memoryview, memoryview | None]:
    """The JSON and BIN chunks of a .glb (header: magic, version 2, total length)."""
    if len(data) < 20:
        raise MeshError(f"the GLB file is {len(data)} bytes: too short for a header and a JSON chunk", where)
    magic, version, length = struct.unpack_from("<III", data, 0)
    if version != 2:
        raise MeshError(f"GLB container version {version}: this reader reads version 2", where)
    if length > len(data):
        raise MeshError(f"the GLB header says {length} bytes, but the file has {len(data)}: truncated?", where)
    view = memoryview(data)
    offset, json_chunk, bin_chunk = 12, None, None
    while offset + 8 <= length:
        size, kind = struct.unpack_from("<II", data, offset)
        start = offset + 8
        if start + size > length:
            raise MeshError(f"GLB chunk at byte {offset} ({size} bytes) runs past the end of the file", where)
        if json_chunk is None:
            if kind != _CHUNK_JSON:
                raise MeshError(f"the first GLB chunk has type 0x{kind:08x}: expected JSON", where)
            json_chunk = view[start:start + size]
        elif kind == _CHUNK_BIN and bin_chunk is None:
            bin_chunk = view[start:start + size]
        offset = start + size
    if json_chunk is None:
        raise MeshError("the GLB file has no JSON chunk", where)
    return json_chunk, bin_chunk


def _decode_data_uri(uri: str, who: str, where: str) -> tuple[bytes, str | None]:
    header, sep, payload = uri.partition(",")
    if not sep:
        raise MeshError(f"{who}: malformed data: URI (no comma)", where)
    mime = header[5:].split(";")[0] or None
    if header.endswith(";base64"):
        try:
            return base64.b64decode(payload, validate=False), mime
        except (binascii.Error, ValueError) as exc:
            raise MeshError(f"{who}: the base64 data: URI does not decode ({exc})", where) from None
    return urllib.parse.unquote_to_bytes(payload), mime


def _is_int(x: object) -> bool:
    return isinstance(x, int) and not isinstance(x, bool)


def _array_of(value: object, who: str, where: str) -> list:
    if value is None:
        return []
    if not isinstance(value, list):
        raise MeshError(f"{who} must be an array", where)
    return value


def _numbers(value: object, n: int, who: str, where: str) -> tuple[float, ...]:
    """``n`` numbers from a JSON array, or a MeshError saying what was found."""
    if (not isinstance(value, (list, tuple)) or len(value) != n
            or not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in value)):
        raise MeshError(f"{who}: expected {n} number{'s' if n > 1 else ''}, got {value!r}", where)
    return tuple(float(x) for x in value)


def _set_number(key: str, prefix: str) -> int | None:
    if key.startswith(prefix) and key[len(prefix):].isdigit():
        return int(key[len(prefix):])
    return None


def _triangles(idx: np.ndarray, mode: int, what: str, where: str) -> np.ndarray:
    """(T, 3) vertex indices of a TRIANGLES, TRIANGLE_STRIP or TRIANGLE_FAN index list.

    Strips follow the glTF spec's alternating order, triangle i = (v_i, v_{i+1+i%2}, v_{i+2-i%2}),
    and drop the degenerate triangles strips use to stitch; fans are (v_{i+1}, v_{i+2}, v_0)."""
    if mode == 4:
        if idx.shape[0] % 3:
            raise MeshError(f"{what}: TRIANGLES with {idx.shape[0]} indices, which is not a multiple of 3", where)
        return idx.reshape(-1, 3)
    if idx.shape[0] < 3:
        return np.zeros((0, 3), dtype=np.int64)
    i = np.arange(idx.shape[0] - 2)
    if mode == 5:
        odd = i & 1
        tris = np.stack([idx[i], idx[i + 1 + odd], idx[i + 2 - odd]], axis=1)
        keep = (tris[:, 0] != tris[:, 1]) & (tris[:, 1] != tris[:, 2]) & (tris[:, 0] != tris[:, 2])
        return tris[keep]
    return np.stack([idx[i + 1], idx[i + 2], np.full(i.shape[0], idx[0])], axis=1)


def _node_matrix(node: dict, index: int, where: str) -> np.ndarray:
    """A node's local matrix (column vectors): ``matrix`` (column-major), else T @ R @ S."""
    try:
        if "matrix" in node:
            m = np.asarray(node["matrix"], dtype=np.float64)
            if m.shape != (16,):
                raise ValueError("matrix must have 16 numbers")
            return m.reshape(4, 4).T
        t = np.asarray(node.get("translation", (0, 0, 0)), dtype=np.float64)
        q = np.asarray(node.get("rotation", (0, 0, 0, 1)), dtype=np.float64)
        s = np.asarray(node.get("scale", (1, 1, 1)), dtype=np.float64)
        if t.shape != (3,) or q.shape != (4,) or s.shape != (3,):
            raise ValueError("translation and scale need 3 numbers, rotation 4")
    except (TypeError, ValueError) as exc:
        raise MeshError(f"node {index}: bad transform ({exc})", where) from None
    norm = np.linalg.norm(q)
    x, y, z, w = q / norm if norm > 0 else (0.0, 0.0, 0.0, 1.0)
    rot = np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])
    m = np.eye(4)
    m[:3, :3] = rot * s[None, :]
    m[:3, 3] = t
    return m
