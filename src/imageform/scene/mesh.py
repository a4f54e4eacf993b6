"""
Mesh objects: PLY, OBJ and STL files in a scene
================================================

``[[objects]] type = "mesh"`` places a triangle mesh from a file in the
scene (contract section "Your own scenes"). The file's vertices are scaled by
``unit`` (mm per unit of the file), rotated about the world x, then y, then z
axis by ``rotate`` (degrees), then moved to ``center``: the mesh's
``to_world`` is ``T(center) R_z R_y R_x S(unit)``.

Loading: PLY and OBJ are read by Mitsuba's own ``ply`` and ``obj`` shape
plugins. Mitsuba 3.9.1 has no STL plugin, so binary and ASCII STL files are
read with numpy here (:func:`read_stl`) and handed to Mitsuba as an
``mi.Mesh`` built from the transformed vertices (three vertices per facet,
flat shading, no texture coordinates).

Shading (``shading``): ``"flat"`` gives each triangle its own normal (Mitsuba's ``face_normals`` [1]; the
STL mesh has no vertex normals), ``"smooth"`` the file's vertex normals. Without the key a PLY or OBJ file
with vertex normals is smooth and every other file flat: Mitsuba's loaders would otherwise average the normals
of shared vertices, which bends the light over a cube's flat faces.

Checks, all when the scene is loaded (before anything renders), each a
one-line :class:`~imageform.scene.schema.SceneError`: a missing file, a file
that no loader reads as a mesh, ``shading = "smooth"`` on an STL file (it holds facet normals only), an empty
mesh (no triangle), non-finite
vertex positions, more than :data:`MAX_MESH_TRIANGLES` triangles, and a
``pattern = { type = "image" }`` on a mesh without texture coordinates. The
render's pre-flight memory check adds :func:`memory_estimate`.

References
----------
.. [1] Mitsuba 3 documentation, "Shapes: PLY (Stanford Triangle Format) mesh loader" and "Wavefront OBJ
   mesh loader" (``ply``, ``obj``; ``to_world``, ``face_normals``).
.. [2] 3D Systems, "StereoLithography Interface Specification" (1989): the binary layout (80-byte header,
   uint32 count, 50 bytes per facet) and the ASCII ``facet normal ... vertex ...`` layout.
"""

from __future__ import annotations

import functools
import hashlib
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .._signals import sigint_deferred
from ..units import MAX_SCENE_LENGTH, MIN_SCENE_LENGTH, MM
from .errors import SceneError

__all__ = ["MESH_FORMATS", "MAX_MESH_TRIANGLES", "MESH_BYTES_PER_TRIANGLE", "MeshSpec", "rotation_matrix",
           "mesh_to_world", "read_stl", "inspect_mesh", "triangle_mesh", "mesh_shape", "memory_estimate",
           "check_mesh_memory", "file_digest"]

MESH_FORMATS = ("ply", "obj", "stl")
"""File name endings of the mesh files read (case-insensitive)."""

MAX_MESH_TRIANGLES = 50_000_000
"""Triangles in one mesh at most (about 8 GB of Mitsuba's mesh and acceleration structure at
:data:`MESH_BYTES_PER_TRIANGLE`)."""

MESH_BYTES_PER_TRIANGLE = 160
"""Peak bytes a mesh adds to a render per triangle (the check at scene load, Mitsuba's vertex and index
buffers and the LLVM backend's acceleration structure): measured as the peak RSS of a whole render with a
binary PLY sheet less that with a plane, 147 B at 1.0e6 and 155 B at 2.0e6 triangles (llvm_ad_mono, 64^2 px;
``benchmarks/results.md``, "Meshes")."""


@dataclass(frozen=True)
class MeshSpec:
    """A checked mesh file and its placement (SI): ``scale`` is metres per unit of the file."""

    path: str
    format: str
    scale: float
    rotate: tuple
    triangles: int
    vertices: int
    has_texcoords: bool
    digest: str
    shading: str = "flat"
    """``"flat"`` (each triangle's own normal) or ``"smooth"`` (the file's vertex normals)."""

    def table(self) -> dict:
        """The resolved keys in the file's terms (mm per unit, degrees) for the sidecar."""
        return {"path": self.path, "format": self.format, "unit": self.scale / MM,
                "rotate": [math.degrees(a) for a in self.rotate], "triangles": self.triangles,
                "vertices": self.vertices, "texture_coordinates": self.has_texcoords, "shading": self.shading,
                "sha256": self.digest}


def rotation_matrix(rotate) -> np.ndarray:
    """The 3 x 3 rotation about the world x, then y, then z axis by ``rotate`` (radians): ``R_z R_y R_x``.

    SciPy's extrinsic ``"xyz"`` Euler angles (lower case: the fixed world axes, the first angle applied first)
    of an active, right-handed rotation.

    Examples
    --------
    >>> import math
    >>> R = rotation_matrix((0.0, math.pi / 2, 0.0))     # +x turns to -z about y (right-handed)
    >>> [round(float(c), 12) + 0.0 for c in R @ [1.0, 0.0, 0.0]]
    [0.0, 0.0, -1.0]
    """
    from scipy.spatial.transform import Rotation  # 0.1 s to 0.4 s to import: only for a scene with a mesh

    return Rotation.from_euler("xyz", [float(a) for a in rotate]).as_matrix()


def mesh_to_world(mesh: MeshSpec, center) -> np.ndarray:
    """The 4 x 4 ``to_world`` of a mesh (metres): scale, rotate, then move to ``center``.

    Examples
    --------
    >>> spec = MeshSpec("m.ply", "ply", 1e-3, (0.0, 0.0, 0.0), 2, 4, False, "")
    >>> (mesh_to_world(spec, (0.0, 0.0, 1.0)) @ [10.0, 0.0, 0.0, 1.0]).tolist()   # 10 mm to the right
    [0.01, 0.0, 1.0, 1.0]
    """
    m = np.eye(4)
    m[:3, :3] = rotation_matrix(mesh.rotate) * mesh.scale
    m[:3, 3] = np.asarray(center, float)
    return m


def file_digest(path) -> str:
    """SHA-256 (hex) of a file's bytes, read in 1 MiB blocks."""
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def read_stl(path) -> tuple[np.ndarray, np.ndarray]:
    """Facets of a binary or ASCII STL file [2]: ``(vertices (n, 3, 3), normals (n, 3))`` in file units.

    A binary file is one whose size is ``84 + 50 n`` for the count ``n`` in its header; anything else must be
    ASCII (``solid ... facet normal ... outer loop vertex ... endloop endfacet ... endsolid``).

    Raises
    ------
    ValueError
        The file is neither (one line saying why).
    """
    data = Path(path).read_bytes()
    if len(data) >= 84:
        count = int(np.frombuffer(data, "<u4", 1, 80)[0])
        if len(data) == 84 + 50 * count:
            record = np.dtype([("normal", "<f4", 3), ("vertices", "<f4", (3, 3)), ("attribute", "<u2")])
            facets = np.frombuffer(data, record, count, 84)
            return facets["vertices"].astype(np.float64), facets["normal"].astype(np.float64)
    head = data[:512].lstrip().lower()
    if not head.startswith(b"solid"):
        size = (f"size {len(data)} B is not 84 + 50 x {count}, the {count} triangles its header counts"
                if len(data) >= 84 else f"size {len(data)} B is less than its 84-byte header")
        raise ValueError(f"neither binary STL ({size}) nor ASCII STL (no 'solid' at the start)")
    words = data.split()
    vertex_at = [i for i, w in enumerate(words) if w.lower() == b"vertex"]
    normal_at = [i for i, w in enumerate(words) if w.lower() == b"normal"]
    try:
        vertices = np.array([[float(words[i + k]) for k in (1, 2, 3)] for i in vertex_at], float)
        normals = np.array([[float(words[i + k]) for k in (1, 2, 3)] for i in normal_at], float)
    except (ValueError, IndexError):
        raise ValueError("ASCII STL with a vertex or normal that is not three numbers") from None
    if len(vertices) != 3 * len(normals):
        raise ValueError(f"ASCII STL with {len(vertices)} vertices for {len(normals)} facets (3 each)")
    return vertices.reshape(-1, 3, 3), normals.reshape(-1, 3)


def _ply_counts(path) -> tuple[int, int] | None:
    """``(vertices, faces)`` from a PLY header, or None when the file has no PLY header."""
    with open(path, "rb") as handle:
        head = handle.read(65536)
    if not head.startswith(b"ply"):
        return None
    counts = {}
    for line in head.split(b"end_header")[0].splitlines():
        parts = line.split()
        if len(parts) == 3 and parts[0] == b"element" and parts[2].isdigit():
            counts[parts[1].decode(errors="replace")] = int(parts[2])
    return counts.get("vertex", 0), counts.get("face", 0)


def _too_many(where, source, count, limit):
    return SceneError(f"{where}.path = {source!r} is out of range: the mesh has {count} triangles, at most "
                      f"{limit} (MAX_MESH_TRIANGLES)")


def _mitsuba():
    """Mitsuba with a variant set (the current one, else ``scalar_rgb``) for loading files at scene load."""
    with sigint_deferred():
        import mitsuba as mi

        if mi.variant() is None:
            mi.set_variant("scalar_rgb")
    return mi


def inspect_mesh(source: str, path: Path, where: str, scale: float, rotate: tuple,
                 shading: str | None = None) -> MeshSpec:
    """Check a mesh file (every refusal of the module docstring) and return its :class:`MeshSpec`.

    ``source`` is the path as the scene file gives it (for messages), ``path`` where it is; ``scale`` in m per
    file unit, ``rotate`` in radians; ``shading`` ``"flat"``, ``"smooth"`` or None (smooth for a PLY or OBJ
    file with vertex normals, else flat).
    """
    head = f"{where}.path = {source!r} is invalid"
    if not path.exists():
        raise SceneError(f"{head}: {str(path)!r} does not exist")
    if not path.is_file():
        raise SceneError(f"{head}: {str(path)!r} is not a regular file")
    stat = path.stat()
    kind, triangles, vertices, has_texcoords, has_normals, digest, extent = _checked_file(
        source, str(path), where, (stat.st_size, stat.st_mtime_ns, stat.st_ctime_ns, stat.st_ino), MAX_MESH_TRIANGLES)
    reach = extent * float(scale)        # the largest |coordinate| after scaling (m)
    if reach > 0 and not MIN_SCENE_LENGTH <= reach <= MAX_SCENE_LENGTH:
        raise SceneError(f"{where}.unit = {scale / MM:.6g} is out of range: it puts the mesh's farthest vertex "
                         f"{reach:.3g} m from its origin; Mitsuba's float32 geometry needs {MIN_SCENE_LENGTH:.3g} to "
                         f"{MAX_SCENE_LENGTH:.3g} m (mm per unit of the file)")
    if shading == "smooth" and kind == "stl":
        raise SceneError(f'{where}.shading = "smooth" is invalid for {source!r}: an STL file holds facet normals '
                         'only; must be "flat"')
    if shading is None:
        shading = "smooth" if has_normals else "flat"
    return MeshSpec(path=str(path), format=kind, scale=float(scale), rotate=tuple(float(a) for a in rotate),
                    triangles=triangles, vertices=vertices, has_texcoords=has_texcoords, digest=digest,
                    shading=shading)


@functools.lru_cache(maxsize=16)
def _checked_file(source: str, name: str, where: str, identity: tuple, limit: int):
    """The checks of :func:`inspect_mesh` on one file version (``identity``: size, times, inode), kept for the
    process: a sweep's cases share one mesh file. Returns ``(format, triangles, vertices, has_texcoords,
    has_normals, sha256, extent)`` (``has_normals``: the file gives vertex normals); a refusal is raised (and not
    kept)."""
    path = Path(name)
    head = f"{where}.path = {source!r} is invalid"
    kind = path.suffix.lower().lstrip(".")
    if kind not in MESH_FORMATS:
        raise SceneError(f"{head}: the file name must end in {', '.join('.' + f for f in MESH_FORMATS)} "
                         "(PLY, OBJ or STL)")
    has_texcoords = has_normals = False
    if kind == "stl":
        try:
            facets, _ = read_stl(path)
        except ValueError as error:
            raise SceneError(f"{head}: not a mesh ({error})") from None
        triangles, vertices = len(facets), 3 * len(facets)
        if triangles > limit:
            raise _too_many(where, source, triangles, limit)
        positions = facets
    else:
        if kind == "ply":
            counts = _ply_counts(path)
            if counts is None:
                raise SceneError(f"{head}: not a mesh (no PLY header)")
            if counts[1] > limit:     # before loading: a polygon is at least one triangle
                raise _too_many(where, source, counts[1], limit)
        mi = _mitsuba()
        try:
            loaded = mi.load_dict({"type": kind, "filename": str(path)})
        except Exception as error:  # noqa: BLE001 - Mitsuba's loader says why
            first = next((line for line in str(error).splitlines() if line.strip()), type(error).__name__)
            reason = first.split("]")[-1].strip() or first
            if "invalid vertex position" in reason:     # Mitsuba's own finiteness check
                raise SceneError(f"{head}: vertex positions are not finite (NaN or inf; {reason}); all must be "
                                 "finite numbers") from None
            raise SceneError(f"{head}: not a mesh that Mitsuba's {kind} loader reads ({reason})") from None
        triangles, vertices = int(loaded.face_count()), int(loaded.vertex_count())
        if triangles > limit:
            raise _too_many(where, source, triangles, limit)
        has_texcoords = bool(loaded.has_vertex_texcoords())
        has_normals = _file_has_normals(path, kind)
        positions = np.asarray(mi.traverse(loaded)["vertex_positions"], float) if vertices else np.zeros(0)
    if triangles == 0 or vertices == 0:
        raise SceneError(f"{head}: the mesh is empty ({triangles} triangles, {vertices} vertices)")
    finite = np.isfinite(positions)
    if not finite.all():
        bad = int((~finite).reshape(-1, 3).any(axis=1).sum()) if positions.size % 3 == 0 else int((~finite).sum())
        raise SceneError(f"{head}: {bad} vertex positions are not finite (NaN or inf); all must be finite numbers")
    return (kind, triangles, vertices, has_texcoords, has_normals, file_digest(path),
            float(np.max(np.abs(positions))))


def _file_has_normals(path: Path, kind: str) -> bool:
    """Whether a PLY file's vertices have ``nx`` properties or an OBJ file has ``vn`` lines (Mitsuba computes
    vertex normals where a file has none, so the loaded mesh cannot tell)."""
    if kind == "ply":
        with open(path, "rb") as handle:
            header = handle.read(65536).split(b"end_header")[0]
        return any(line.split()[-1:] == [b"nx"] for line in header.splitlines() if line.startswith(b"property"))
    with open(path, "rb") as handle:
        return any(line.lstrip().startswith(b"vn ") for line in handle)


def triangle_mesh(mi, name: str, vertices, faces, surface: dict):
    """An ``mi.Mesh`` of ``vertices`` (``(n, 3)``, world frame, m) and ``faces`` (``(m, 3)`` vertex indices),
    flat shaded (face normals), without texture coordinates, built in memory.

    ``surface`` holds the ``bsdf`` (and ``emitter``) dict entries of its surface description. A scene dict
    that holds the mesh under a key gives it that key as its id.
    """
    props = mi.Properties()
    for key, value in surface.items():
        props[key] = mi.load_dict(value)
    shape = mi.Mesh(name, len(vertices), len(faces), props=props, has_vertex_normals=False,
                    has_vertex_texcoords=False)
    params = mi.traverse(shape)
    positions, indices = params["vertex_positions"], params["faces"]    # flat buffers of the variant's types
    params["vertex_positions"] = type(positions)(np.ascontiguousarray(vertices, np.float32).ravel())
    params["faces"] = type(indices)(np.ascontiguousarray(faces, np.uint32).ravel())
    params.update()
    return shape


def mesh_shape(mi, mesh: MeshSpec, center, surface: dict):
    """The Mitsuba shape of a mesh: a ``ply``/``obj`` dict entry (``face_normals`` when flat shaded), or an
    ``mi.Mesh`` for STL (:func:`triangle_mesh`, three vertices per facet, flat shaded).

    ``surface`` holds the ``bsdf`` (and ``emitter``) dict entries of the object's surface description.
    """
    to_world = mesh_to_world(mesh, center)
    if mesh.format != "stl":
        return {"type": mesh.format, "filename": mesh.path, "to_world": mi.ScalarTransform4f(to_world),
                "face_normals": mesh.shading == "flat", **surface}
    facets, _ = read_stl(mesh.path)
    points = facets.reshape(-1, 3) @ to_world[:3, :3].T + to_world[:3, 3]
    return triangle_mesh(mi, Path(mesh.path).name, points, np.arange(len(points)).reshape(-1, 3), surface)


def memory_estimate(scene) -> float:
    """Peak bytes the scene's meshes add to a render (:data:`MESH_BYTES_PER_TRIANGLE` per triangle)."""
    return float(sum(MESH_BYTES_PER_TRIANGLE * o.mesh.triangles for o in scene.objects
                     if getattr(o, "mesh", None) is not None))


def check_mesh_memory(scene, film_bytes: float, usable_bytes: float) -> None:
    """Refuse a scene whose meshes and film together need more than ``usable_bytes`` (the render's pre-flight
    check): one line naming the largest mesh, the triangle count and the estimate."""
    meshes = [(o.mesh.triangles, i, o.mesh) for i, o in enumerate(scene.objects) if getattr(o, "mesh", None)]
    if not meshes:
        return
    need = film_bytes + memory_estimate(scene)
    if need > usable_bytes:
        triangles, index, mesh = max(meshes, key=lambda m: m[0])
        raise ValueError(f"objects[{index}].path = {mesh.path!r} is out of range: its {triangles} triangles "
                         f"({MESH_BYTES_PER_TRIANGLE} bytes each) and the film need about {need / 1e9:.3g} GB, "
                         f"{usable_bytes / 1e9:.3g} GB can be used here")
