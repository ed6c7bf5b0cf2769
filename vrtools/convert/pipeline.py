"""``vrtool convert``'s work: read any supported mesh, process it, write .vrmesh / .vrscene / OBJ /
PLY / GLB. One function per step, each usable from Python."""

from __future__ import annotations

import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Iterator

import numpy as np

from ..diagnostics import Diagnostic
from ..vray.mesh import MeshError, TriMesh
from . import codes as C
from .codes import Notes, file_loc
from .mesh import MeshData
from .progress import ProgressCallback, StageProgress
from .triangulate import TriangulationReport, triangulate

READ_EXTENSIONS = (".obj", ".ply", ".gltf", ".glb", ".usd", ".usda", ".usdc", ".usdz", ".vrscene", ".vrmesh",
                   ".geo", ".bgeo", ".sc", ".geogz", ".bgeogz", ".hclassic", ".abc")
WRITE_EXTENSIONS = (".vrmesh", ".vrscene", ".obj", ".ply", ".glb")


def is_mesh_input(path: str) -> bool:
    """Whether a file name is one ``read_meshes`` reads (also two-part suffixes: .geo.gz, .bgeo.sc)."""
    from .readers.houdini import is_houdini_path
    name = path.lower()
    return is_houdini_path(name) or (name.endswith(READ_EXTENSIONS) and not name.endswith(".sc"))


@dataclass
class ConvertOptions:
    """Every option of ``vrtool convert`` (ply2vrmesh's names in the comments)."""

    up: str | None = None                   # output up axis y|z (source up from the file or source_up)
    source_up: str | None = None
    flip: str | None = None                 # flipYZ | flipYPosZ | flipXPosZ (-flipYZ, ...)
    scale: float = 1.0
    fps: float | None = None                # -fps: frame rate turning velocities per second into per frame
    meters_per_unit: float | None = None    # convert declared units (USD, glTF, .vrscene) to this
    smooth_angle: float | None = None       # -smoothAngle; computes normals where missing
    flip_normals: bool = False              # -flipNormals (both of the next two)
    flip_vertex_normals: bool = False       # -flipVertexNormals: negate the normals only
    flip_face_normals: bool = False         # -flipFaceNormals: reverse the winding only
    weld: float | None = None               # merge vertices closer than this (0: exact duplicates)
    unwrap: bool = False
    unwrap_max_faces: int = 2_000_000
    faces_per_voxel: int = 10000            # -facesPerVoxel
    preview_faces: int = 9973               # -previewFaces
    preview_type: str = "face_sampling"     # -previewType
    node: str | None = None                 # -vrsceneNodeName
    apply_transform: bool = False           # -vrsceneApplyTm
    per_node: bool = False                  # glTF: one proxy per node
    scene_nodes: bool = True                # .vrscene output: Node + materials around the mesh
    proxy_node: str | None = None           # .vrscene output: a GeomMeshFile pointing at this .vrmesh
    clean: bool = False                     # drop duplicate triangles
    append: bool = False                    # -append: add the frames to an existing .vrmesh
    map_channel: int = 1                    # -mapChannel: index of the first map channel (0 for Maya)
    merge_files: bool = False               # -mergeFiles: all inputs into one frame
    one_frame_per_file: bool = False        # -oneFramePerFile: OUT_<frame>.ext per frame
    padding: int = 4                        # -padding: digits of the frame number in those names
    frame: int = 1                          # -frame: the number of the first of those files
    vrscene_frames: tuple[float, float] | None = None   # -vrsceneFrames a-b: one frame per key time
    whole_scene: bool = False               # -vrsceneWholeScene: every Node's mesh, baked, merged
    strict: bool = False                    # every repair of dirty input is an error instead
    velocity: str | None = None             # -velocityAttrName: Houdini point / PLY vertex attribute


@dataclass
class ConvertResult:
    output: str
    frames: int
    triangles: int
    vertices: int
    map_channels: int
    materials: int
    seconds: float
    voxels: int | None = None
    bytes: int = 0
    notes: list[Diagnostic] = field(default_factory=list)   # VRC codes (vrtools.convert.codes)
    files: list[str] = field(default_factory=list)          # every file written (OBJ: and its .mtl)

    @property
    def repairs(self) -> int:
        """How many repairs of dirty input were made (VRC15 notes)."""
        return sum(1 for d in self.notes if d.code == C.REPAIRED.code)

    def summary(self) -> str:
        vox = f", {self.voxels} voxels" if self.voxels is not None else ""
        frames = f"{self.frames} frames, " if self.frames > 1 else ""
        fixed = f", {self.repairs} repair{'s' if self.repairs != 1 else ''} of dirty input" if self.repairs else ""
        return (f"{self.output}: {frames}{self.triangles} triangles, {self.vertices} vertices{vox}, "
                f"{self.map_channels} map channels, {self.materials} materials, "
                f"{self.bytes / 1e6:.2f} MB in {self.seconds:.2f} s{fixed}")

    def to_dict(self) -> dict:
        """The result as JSON-ready data (``vrtool convert --output-format json``)."""
        return {"output": self.output, "files": self.files or [self.output], "frames": self.frames,
                "triangles": self.triangles, "vertices": self.vertices, "voxels": self.voxels,
                "map_channels": self.map_channels, "materials": self.materials, "bytes": self.bytes,
                "seconds": round(self.seconds, 3), "repairs": self.repairs,
                "notes": [{"code": d.code, "name": d.name, "severity": d.severity.value, "message": d.message,
                           "file": d.loc.path if d.loc else None, "line": (d.loc.line or None) if d.loc else None}
                          for d in self.notes]}


def read_meshes(path: str, options: ConvertOptions | None = None,
                progress: Callable[[int, int], None] | None = None,
                notes: Notes | None = None) -> list[list[MeshData]]:
    """Frames of meshes from one file: ``[[mesh, ...], ...]`` (one frame unless animated: USD time
    samples, a multi-frame .vrmesh, a .vrscene with ``vrscene_frames``).
    ``progress(bytes_read, file_size)`` follows the reading where the reader reports it (OBJ);
    every reader's notes (what it skipped, assumed, repaired) go to ``notes`` (a new collector,
    strict with ``options.strict``, when None). A folder, FIFO or device is refused unread."""
    o = options or ConvertOptions()
    ext = Path(path).suffix.lower()
    if notes is None:
        notes = Notes(strict=o.strict)
    from ..vray.mesh import check_input
    check_input(path)
    if not os.path.isfile(path):
        raise MeshError("file does not exist", path)
    if ext != ".vrscene" and (o.vrscene_frames is not None or o.whole_scene):
        raise MeshError("--vrscene-frames and --vrscene-whole-scene read .vrscene inputs only", path)
    from .readers.houdini import is_houdini_path
    if is_houdini_path(path):               # .geo .bgeo, gzip (.gz, .bgeogz) and Blosc (.sc) forms
        from .readers.houdini import read_houdini
        return [[read_houdini(path, notes=notes, velocity=o.velocity or "v",
                              **({'fps': o.fps} if o.fps else {}))]]
    if o.velocity and ext != ".ply":
        notes.add(C.OPTION_WITHOUT_EFFECT, f"--velocity {o.velocity}: read from Houdini and PLY inputs only; "
                  f"{ext} velocities come from the format's own field", loc=file_loc(path))
    if ext == ".obj":
        from .readers.obj import read_obj
        return [[read_obj(path, progress=progress, notes=notes)]]
    if ext == ".ply":
        from .readers.ply import read_ply
        return [[read_ply(path, notes=notes, velocity=o.velocity, fps=o.fps or 24.0)]]
    if ext in (".gltf", ".glb"):
        from .readers.gltf import read_gltf
        return [read_gltf(path, per_node=o.per_node, notes=notes)]
    if ext in (".usd", ".usda", ".usdc", ".usdz"):
        from .readers.usd import read_usd_frames
        frames = read_usd_frames(path, notes=notes)
        return [meshes for _, meshes in frames]
    if ext == ".abc":
        from .readers.abc import read_abc_frames
        return [meshes for _, meshes in read_abc_frames(path, per_object=o.per_node, notes=notes, fps=o.fps)]
    if ext == ".vrscene":
        from .vrscene_io import read_vrscene, read_vrscene_frames
        if o.vrscene_frames is not None:
            timed = read_vrscene_frames(path, o.vrscene_frames, node=o.node, apply_transform=o.apply_transform,
                                        whole_scene=o.whole_scene, notes=notes)
            if notes is not None:
                notes.add(C.FRAMES, f"{Path(path).name}: frames at key times {', '.join(f'{t:g}' for t, _ in timed)}",
                          loc=file_loc(path))
            return [meshes for _, meshes in timed]
        return [read_vrscene(path, node=o.node, apply_transform=o.apply_transform, whole_scene=o.whole_scene,
                             notes=notes)]
    if ext == ".vrmesh":
        from ..vray.vrmesh import read_vrmesh
        vf = read_vrmesh(path)
        return [[_tri_to_mesh(vf.mesh(i), path)] for i in range(vf.frame_count)]
    raise MeshError(f"unknown input format '{ext}': expected one of {', '.join(READ_EXTENSIONS)}", path)


def source_materials(path: str) -> list:
    """What the source says about its materials (OBJ .mtl, glTF PBR), as vrscene MaterialInfo."""
    from .vrscene_io import MaterialInfo
    ext = Path(path).suffix.lower()
    out: list[MaterialInfo] = []
    if ext == ".obj":
        from .readers.obj import read_obj_materials
        for m in read_obj_materials(path):
            rough = None if m.shininess is None else float(1.0 - min(max(m.shininess, 0.0), 1000.0) / 1000.0)
            tex = m.diffuse_map_path
            out.append(MaterialInfo(m.name, tuple(m.diffuse) if m.diffuse else (0.5, 0.5, 0.5), rough, None,
                                    str(tex) if tex is not None else None))
    elif ext in (".gltf", ".glb"):
        from .readers.gltf import read_gltf_materials
        for m in read_gltf_materials(path):
            tex = m.base_color_texture
            out.append(MaterialInfo(m.name, tuple(m.base_color_factor[:3]), m.roughness_factor, m.metallic_factor,
                                    str(tex.path) if tex is not None and getattr(tex, "path", None) else None))
    return out


def _tri_to_mesh(tri: TriMesh, path: str) -> MeshData:
    """A triangle mesh (from a .vrmesh) as MeshData, so it runs through the same pipeline."""
    from ..vray.mesh import MapChannel
    t = tri.triangle_count
    positions, faces = tri.positions, tri.faces.reshape(-1).astype(np.int32)
    velocities = tri.velocities
    if len(positions):                  # voxels repeat their border vertices: weld exact duplicates
        key = positions if velocities is None else np.hstack([positions, velocities])
        uniq, first, inverse = np.unique(key, axis=0, return_index=True, return_inverse=True)
        if len(uniq) < len(positions):
            order = np.argsort(first, kind="stable")          # keep the first-seen order
            rank = np.empty(len(order), np.int64)
            rank[order] = np.arange(len(order))
            keep = first[order]
            faces = rank[inverse.reshape(-1)][faces].astype(np.int32)
            positions = positions[keep]
            velocities = None if velocities is None else velocities[keep]

    def dedupe(values: np.ndarray, corners: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        uniq, first, inverse = np.unique(values, axis=0, return_index=True, return_inverse=True)
        if len(uniq) == len(values):
            return values, corners
        order = np.argsort(first, kind="stable")
        rank = np.empty(len(order), np.int64)
        rank[order] = np.arange(len(order))
        return values[first[order]], rank[inverse.reshape(-1)][corners].astype(np.int32)

    normals = normal_corners = None
    if tri.normals is not None and tri.normal_faces is not None:
        normals, normal_corners = dedupe(tri.normals, tri.normal_faces.reshape(-1))
    channels = []
    for c in tri.channels:
        values, corners = dedupe(c.values, c.corners.reshape(-1))
        channels.append(MapChannel(c.name, values, corners, c.kind))
    return MeshData(positions, np.full(t, 3, np.int32), faces, normals=normals, normal_corners=normal_corners,
                    channels=channels, material_ids=tri.material_ids, material_names=list(tri.material_names),
                    smoothing_groups=tri.smoothing_groups, velocities=velocities,
                    edge_visibility=tri.edge_visibility, name=tri.name, source=path)


def process(mesh: MeshData, o: ConvertOptions, notes: Notes) -> tuple[TriMesh, TriangulationReport]:
    """Units, axes, scale, welding, normals, then triangulation and unwrapping, in that order."""
    from . import process as P
    if o.meters_per_unit is not None and P.convert_units(mesh, o.meters_per_unit):
        notes.add(C.PROCESSED, f"units: scaled to {o.meters_per_unit:g} m per unit")
    if o.up is not None and P.set_up_axis(mesh, o.up, o.source_up):
        notes.add(C.PROCESSED, f"up axis: rotated to +{o.up.upper()}")
    elif o.up is None and mesh.up_axis is not None and mesh.up_axis.upper() != "Z":
        notes.add(C.PROCESSED, f"up axis: the file is +{mesh.up_axis.upper()} up and is kept as it is (as "
                  "ply2vrmesh does); --up z turns it +Z up for 3ds Max, Blender and other Z-up scenes")
    if o.flip is not None:
        if o.flip not in P.AXIS_FLIPS:
            raise MeshError(f"unknown flip '{o.flip}': expected {', '.join(sorted(P.AXIS_FLIPS))}", mesh.source)
        P.apply_linear(mesh, P.AXIS_FLIPS[o.flip])
    if o.scale != 1.0:
        P.scale_mesh(mesh, o.scale)
    if o.weld is not None:
        removed = P.weld(mesh, o.weld)
        if removed:
            notes.add(C.PROCESSED, f"weld: merged {removed} vertices")
    if o.smooth_angle is not None and P.smooth_normals(mesh, o.smooth_angle):
        notes.add(C.PROCESSED, f"normals: smoothed at {o.smooth_angle:g} degrees")
    if o.flip_normals or o.flip_face_normals:
        P.reverse_winding(mesh)
    if (o.flip_normals or o.flip_vertex_normals) and not P.flip_vertex_normals(mesh) and o.flip_vertex_normals:
        notes.add(C.OPTION_WITHOUT_EFFECT, "--flip-vertex-normals: the mesh has no normals to flip")
    tri, report = triangulate(mesh)
    if o.clean:
        removed = P.remove_duplicate_faces(tri)
        if removed:
            notes.add(C.PROCESSED, f"clean: dropped {removed} duplicate triangle(s)")
    if report.degenerate:
        notes.add(C.DROPPED_FACES, f"dropped {report.degenerate} degenerate polygon(s)")
    if o.unwrap:
        P.unwrap(tri, max_faces=o.unwrap_max_faces)
        notes.add(C.PROCESSED, f"unwrap: new map channel {len(tri.channels)} 'unwrap'")
    elif not any(c.kind == "uv" for c in tri.channels):
        notes.add(C.NO_UVS, "the mesh has no UVs: add --unwrap for a map channel made by xatlas")
    return tri, report


def _merge(meshes: list[MeshData]) -> MeshData:
    if len(meshes) == 1:
        return meshes[0]
    from .merge import merge_meshes
    return merge_meshes(meshes)


def _check_output(inputs: list[str], output: str, o: ConvertOptions) -> str:
    ext = Path(output).suffix.lower()
    if ext not in WRITE_EXTENSIONS:
        raise MeshError(f"unknown output format '{ext}': expected one of {', '.join(WRITE_EXTENSIONS)}", output)
    for path in inputs:
        if os.path.abspath(path) == os.path.abspath(output):
            raise MeshError("the output would overwrite the input", output)
    if o.append and ext != ".vrmesh":
        raise MeshError("--append works on .vrmesh outputs only", output)
    if o.append and o.one_frame_per_file:
        raise MeshError("--append and --one-frame-per-file do not go together", output)
    if not 0 <= o.map_channel or o.map_channel > 999:
        raise MeshError(f"--map-channel {o.map_channel}: expected 0 to 999", output)
    return ext


def frame_file_name(output: str, number: int, padding: int = 4) -> str:
    """``-oneFramePerFile``'s name for frame ``number``: ``dir/stem_<number, zero-padded to
    padding digits>.ext`` (``anim.vrmesh``, 7 -> ``anim_0007.vrmesh``)."""
    out = Path(output)
    return str(out.with_name(f"{out.stem}_{number:0{max(1, padding)}d}{out.suffix}"))


def iter_frames(inputs: list[str], o: ConvertOptions, notes: Notes,
                progress: Callable[[str], None] | None = None,
                tracker: StageProgress | None = None) -> Iterator[TriMesh]:
    """The processed frames of ``inputs`` in order, one at a time: each input's frames after the
    previous input's, or with ``merge_files`` frame ``k`` of every input merged into one mesh
    (an input with one frame is part of every frame)."""
    def reader(i: int) -> Callable[[int, int], None] | None:
        return None if tracker is None else (lambda done, total: tracker.read(i, done, total))

    if o.merge_files and len(inputs) > 1:
        per_file = []
        for i, path in enumerate(inputs):
            per_file.append(read_meshes(path, o, reader(i), notes))
            if tracker is not None:
                tracker.read(i, 1, 1)
        counts = [len(f) for f in per_file]
        n = max(counts)
        if any(c not in (1, n) for c in counts):
            raise MeshError("--merge-files: the inputs have " + ", ".join(map(str, counts)) + " frames; "
                            "each needs the same number (or one, shared by every frame)", inputs[0])
        notes.add(C.FRAMES, f"merge files: {len(inputs)} inputs merged into "
                  + ("one frame" if n == 1 else f"each of {n} frames"))
        from .merge import merge_meshes
        for k in range(n):
            parts = [m for f in per_file for m in (f[k] if len(f) > 1 else f[0])]
            if k == n - 1:
                del per_file                   # the sources go as soon as the last frame is merged
            mesh = merge_meshes(parts, name=Path(inputs[0]).stem)
            del parts
            if progress:
                progress(f"merged {len(inputs)} inputs: {mesh.face_count} polygons; triangulating")
            tri, _ = process(mesh, o, notes)
            del mesh
            if tracker is not None and k == n - 1:
                for i in range(len(inputs)):
                    tracker.triangulated(i)
            yield tri
        return
    for i, path in enumerate(inputs):
        file_frames = read_meshes(path, o, reader(i), notes)
        if tracker is not None:
            tracker.read(i, 1, 1)
        while file_frames:                     # each source mesh is dropped once triangulated
            mesh = _merge(file_frames.pop(0))
            if progress:
                progress(f"read {path}: {mesh.face_count} polygons; triangulating")
            tri, _ = process(mesh, o, notes)
            del mesh
            if tracker is not None and not file_frames:
                tracker.triangulated(i)
            yield tri


def convert(inputs: list[str], output: str, options: ConvertOptions | None = None,
            progress: Callable[[str], None] | None = None,
            on_progress: ProgressCallback | None = None) -> ConvertResult:
    """Convert one or more inputs into one output. Several inputs (or an animated USD, a
    multi-frame .vrmesh, ``vrscene_frames``) make a multi-frame .vrmesh, or with ``merge_files``
    one frame holding every input; other outputs get the first frame (with a note). Nothing is
    written on error. ``one_frame_per_file`` is :func:`convert_frames_per_file`'s.

    ``progress(message)`` gets a line per step; ``on_progress(stage, fraction)`` the overall
    fraction done (bytes read, triangulation, voxels written, preview; see
    :class:`vrtools.convert.progress.StageProgress`), ending with exactly one 1.0."""
    o = options or ConvertOptions()
    if o.one_frame_per_file:
        raise MeshError("one_frame_per_file writes several files: call convert_frames_per_file", output)
    t0 = time.perf_counter()
    _check_output(inputs, output, o)
    tracker = StageProgress(on_progress, len(inputs))
    notes = Notes(strict=o.strict)
    frames = list(iter_frames(inputs, o, notes, progress, tracker))
    if not frames:
        raise MeshError("no mesh found in the input", inputs[0] if inputs else None)
    result = write_frames(frames, output, o, inputs, notes, t0, progress, tracker)
    tracker.finish()
    return result


def write_frames(frames: list[TriMesh], output: str, o: ConvertOptions, inputs: list[str], notes: Notes,
                 t0: float, progress: Callable[[str], None] | None = None,
                 tracker: StageProgress | None = None) -> ConvertResult:
    """Write processed frames to ``output`` (its extension chooses the format) and summarise."""
    ext = Path(output).suffix.lower()
    if progress:
        progress(f"writing {output}: {sum(f.triangle_count for f in frames)} triangles")
    first = frames[0]
    voxels = None
    if ext == ".vrmesh":
        from ..vray.vrmesh import read_vrmesh, write_vrmesh
        if o.append and os.path.isfile(output):
            old = read_vrmesh(output)
            frames = [old.mesh(i) for i in range(old.frame_count)] + frames
            notes.add(C.FRAMES, f"append: {old.frame_count} frame(s) kept, {len(frames) - old.frame_count} added")
        info = write_vrmesh(output, frames, faces_per_voxel=o.faces_per_voxel, preview_faces=o.preview_faces,
                            preview_type=o.preview_type, exporter_info=f"vrtool convert {' '.join(inputs)}",
                            first_map_channel=o.map_channel,
                            progress=None if tracker is None else tracker.write)
        voxels = int(info.get("voxels", 0)) if isinstance(info, dict) else None
    elif ext == ".vrscene":
        from .vrscene_io import write_vrscene
        materials = [m for path in inputs for m in source_materials(path)]
        write_vrscene(output, frames[:1], nodes=o.scene_nodes, proxy_file=o.proxy_node, materials=materials,
                      first_map_channel=o.map_channel)
        if len(frames) > 1:
            notes.add(C.FIRST_FRAME_ONLY, "a .vrscene gets the first frame only (--one-frame-per-file writes one per "
                      "frame)")
    else:
        from .writers import write_mesh_file
        diffuse = {m.name: m.base_color for path in inputs for m in source_materials(path)} if ext == ".obj" else None
        written = write_mesh_file(output, first, diffuse=diffuse)
        if len(frames) > 1:
            notes.add(C.FIRST_FRAME_ONLY, f"a {ext} gets the first frame only (--one-frame-per-file writes one per "
                      "frame)")
    if tracker is not None and ext != ".vrmesh":
        tracker.write("write", 1, 1)
    if ext in (".obj", ".ply", ".glb"):
        files = written
    else:
        files = [output]
    return ConvertResult(output, len(frames), first.triangle_count, len(first.positions), len(first.channels),
                         len(set(first.material_ids.tolist())) if first.material_ids is not None else 1,
                         time.perf_counter() - t0, voxels, sum(os.path.getsize(f) for f in files), notes.diagnostics,
                         files)


def convert_frames_per_file(inputs: list[str], output: str, options: ConvertOptions | None = None,
                            progress: Callable[[str], None] | None = None,
                            on_progress: ProgressCallback | None = None) -> list[ConvertResult]:
    """``-oneFramePerFile``: every frame :func:`iter_frames` makes (several inputs, USD time
    samples, a multi-frame .vrmesh, ``vrscene_frames``) in a file of its own, named by
    :func:`frame_file_name` from ``options.frame`` on. Frames are processed and written one at a
    time; on an error the files this call already wrote are removed."""
    o = options or ConvertOptions()
    _check_output(inputs, output, o)
    tracker = StageProgress(on_progress, len(inputs))
    notes = Notes(strict=o.strict)
    results: list[ConvertResult] = []
    written: list[str] = []
    try:
        t0 = time.perf_counter()
        for k, tri in enumerate(iter_frames(inputs, o, notes, progress, tracker)):
            name = frame_file_name(output, o.frame + k, o.padding)
            _check_output(inputs, name, o)
            results.append(write_frames([tri], name, o, inputs, notes, t0, progress))
            written.append(name)
            notes = Notes(strict=o.strict)
            t0 = time.perf_counter()
    except BaseException:
        for name in written:
            try:
                os.remove(name)
            except OSError:
                pass
        raise
    if not results:
        raise MeshError("no mesh found in the input", inputs[0] if inputs else None)
    tracker.finish()
    return results


def convert_nodes(inputs: list[str], output: str, options: ConvertOptions | None = None,
                  progress: Callable[[str], None] | None = None) -> list[ConvertResult]:
    """One output per mesh of the input (glTF nodes, USD or .vrscene meshes), each in world space:
    ``OUT`` gives the folder, stem and format; files are ``<stem>_<mesh name><ext>``."""
    from .merge import bake_transform
    from .vrscene_io import safe_name
    o = options or ConvertOptions()
    out = Path(output)
    _check_output(inputs, output, o)
    results: list[ConvertResult] = []
    seen: set[str] = set()
    for path in inputs:
        read_notes = Notes(strict=o.strict)
        for k, mesh in enumerate(read_meshes(path, o, notes=read_notes)[0]):
            t0 = time.perf_counter()
            stem = safe_name(mesh.name)
            while stem in seen:
                stem += "_"
            seen.add(stem)
            notes = Notes(strict=o.strict)
            if k == 0:                     # what reading the file noted goes with its first output
                for d in read_notes:
                    notes.report(d)
            tri, _ = process(bake_transform(mesh), o, notes)
            results.append(write_frames([tri], str(out.with_name(f"{out.stem}_{stem}{out.suffix}")), o,
                                        [path], notes, t0, progress))
    return results
