"""Mesh files that Drake cannot use, rewritten as Wavefront OBJ.

Drake takes the convex hull of every collision mesh and draws meshes in
Meshcat from .obj, .gltf and .vtk files; robot descriptions from ROS mostly
ship STL and COLLADA (.dae). An STL file (binary or ASCII) becomes an OBJ with
the same triangles. A COLLADA file becomes an OBJ of its triangles in metres
(its <lines>, edges that bound no surface, skipped: a Panda's visuals hold some),
its node matrices applied and its up_axis ignored, as ROS's tools ignore it
(TIAGo's Y_UP collision meshes match their STL visuals only so); one whose
geometry or transforms this reader does not know raises MeshError, and the
caller leaves that shape out. Converted
files are kept in a cache folder keyed by the source's content.
"""

import hashlib
import os
import re
import tempfile
from pathlib import Path
from xml.etree import ElementTree

import numpy as np

from stc_drake.errors import MeshError

DRAKE_MESH_SUFFIXES = (".obj", ".gltf", ".vtk")
CONVERTIBLE_SUFFIXES = (".stl", ".dae")
CACHE_FOLDER = "stc-drake-meshes"
DRAKE_NAMESPACE = "http://drake.mit.edu"
FORMAT_VERSION = b"stc-drake obj 2\n"  # part of each cached file's key: a new reader makes new files


def obj_for(path: str | Path) -> Path:
    """An OBJ file holding the mesh of the STL or COLLADA file at `path` (m).

    The file is taken from the cache when there, else written there.

    Args:
        path: The STL or COLLADA file.

    Returns:
        The OBJ file in the cache.

    Raises:
        MeshError: For a file that cannot be read or rewritten.
    """
    path = Path(path)
    try:
        data = path.read_bytes()
    except OSError as error:
        raise MeshError(f"cannot read '{path}': {error.strerror}") from None
    cached = cache_directory() / f"{hashlib.sha256(FORMAT_VERSION + data).hexdigest()[:24]}.obj"
    if cached.is_file():
        return cached
    suffix = path.suffix.lower()
    if suffix == ".stl":
        vertices, faces = read_stl(data)
    elif suffix == ".dae":
        vertices, faces = read_collada(data)
    else:
        raise MeshError(f"'{path.name}': no reader for {suffix} files")
    if len(faces) == 0:
        raise MeshError(f"'{path.name}' holds no triangles")
    write_atomically(cached, obj_text(vertices, faces))
    return cached


def cache_directory() -> Path:
    """The folder of converted meshes, made if needed.

    Returns:
        $STC_DRAKE_MESH_CACHE, else this user's own in the system's temporary folder
        (made private to the user).

    Raises:
        MeshError: If it cannot be used.
    """
    chosen = os.environ.get("STC_DRAKE_MESH_CACHE")
    folder = Path(chosen) if chosen else Path(tempfile.gettempdir()) / f"{CACHE_FOLDER}-{os.getuid()}"
    try:
        folder.mkdir(mode=0o700, parents=True, exist_ok=True)
        if not chosen and folder.stat().st_uid != os.getuid():
            raise MeshError(f"the mesh cache '{folder}' belongs to another user; set STC_DRAKE_MESH_CACHE")
    except OSError as error:
        raise MeshError(f"cannot use the mesh cache '{folder}' ({error.strerror}); set STC_DRAKE_MESH_CACHE "
                        "to a folder of yours") from None
    return folder


def read_stl(data: bytes) -> tuple[np.ndarray, np.ndarray]:
    """The mesh of an STL file's bytes, binary or ASCII.

    Args:
        data: The file's bytes.

    Returns:
        (vertices (n × 3), triangles (m × 3) of vertex indices).

    Raises:
        MeshError: If the bytes are no STL file, a vertex is not three finite numbers, or a face
            names a vertex the file lacks.
    """
    if len(data) >= 84:
        count = int.from_bytes(data[80:84], "little")
        # Binary: a header, a count and 50 bytes a triangle (some writers add bytes at the end).
        if len(data) == 84 + 50 * count or (len(data) > 84 + 50 * count and b"facet" not in data[:1000]):
            records = np.frombuffer(data, dtype=np.dtype([("normal", "<f4", 3), ("corners", "<f4", (3, 3)),
                                                          ("attribute", "<u2")]), count=count, offset=84)
            return _checked(*_shared_corners(records["corners"].astype(float).reshape(-1, 3)), "STL")
    text = data.decode("ascii", errors="replace")
    numbers = re.findall(r"vertex\s+(\S+)\s+(\S+)\s+(\S+)", text)
    if not text.lstrip().startswith("solid") or len(numbers) % 3:
        raise MeshError("not an STL file (neither binary nor ASCII triangles)")
    try:
        corners = np.array(numbers, dtype=float)
    except ValueError:
        raise MeshError("an STL vertex is not three numbers") from None
    return _checked(*_shared_corners(corners), "STL")


def _checked(vertices, faces, what):
    """(vertices, faces) if every vertex is finite and every face names three of them."""
    if not np.all(np.isfinite(vertices)):
        raise MeshError(f"{what}: a vertex is not finite")
    if faces.size and (faces.min() < 0 or faces.max() >= len(vertices)):
        raise MeshError(f"{what}: a face names a vertex the file lacks")
    return vertices, faces


def _shared_corners(corners):
    """(vertices, triangles) of triangle corners listed three by three, equal corners merged."""
    vertices, index = np.unique(corners, axis=0, return_inverse=True)
    return vertices, index.reshape(-1, 3)


def read_collada(data: bytes) -> tuple[np.ndarray, np.ndarray]:
    """The mesh of a COLLADA file's bytes: every geometry instance of its scene.

    Its nodes' matrices are applied and the vertices scaled to metres.

    Args:
        data: The file's bytes.

    Returns:
        (vertices (n × 3), triangles (m × 3) of vertex indices).

    Raises:
        MeshError: For what it cannot read exactly.
    """
    try:
        vertices, faces = _read_collada(data)
    except MeshError:
        raise
    except (AttributeError, KeyError, IndexError, StopIteration, TypeError, ValueError) as error:
        raise MeshError(f"a COLLADA element is missing or malformed ({type(error).__name__}: {error})") from None
    return _checked(vertices, faces, "COLLADA")


def _read_collada(data):
    try:
        root = ElementTree.fromstring(data)
    except ElementTree.ParseError as error:
        raise MeshError(f"not valid COLLADA XML: {error}") from None
    namespace = root.tag.partition("}")[0] + "}" if root.tag.startswith("{") else ""

    def tag(name):
        return f"{namespace}{name}"

    unit = root.find(f"{tag('asset')}/{tag('unit')}")
    scale = float(unit.get("meter", "1")) if unit is not None else 1.0
    geometries = {g.get("id"): g for g in root.iter(tag("geometry"))}
    vertices, faces = [], []
    count = 0

    def visit(node, transform):
        nonlocal count
        for child in node:  # a node's transforms apply in their order
            if child.tag in (tag("translate"), tag("rotate"), tag("scale"), tag("lookat"), tag("skew"),
                             tag("instance_node"), tag("instance_controller")):
                raise MeshError(f"a node's <{child.tag.removeprefix(namespace)}> (only <matrix> and "
                                "<instance_geometry> are read)")
            if child.tag == tag("matrix"):
                transform = transform @ np.array(child.text.split(), dtype=float).reshape(4, 4)
        for instance in node.findall(tag("instance_geometry")):
            geometry = geometries.get(instance.get("url", "").lstrip("#"))
            if geometry is None:
                raise MeshError(f"the geometry '{instance.get('url')}' is not in the file")
            points, triangles = _collada_triangles(geometry, tag)
            points = (np.column_stack([points, np.ones(len(points))]) @ transform.T)[:, :3]
            vertices.append(points)
            faces.append(triangles + count)
            count += len(points)
        for child in node.findall(tag("node")):
            visit(child, transform)

    scenes = list(root.iter(tag("visual_scene")))
    chosen = root.find(f"{tag('scene')}/{tag('instance_visual_scene')}")
    if chosen is not None:  # the scene the file instantiates, if it says
        scenes = [scene for scene in scenes if scene.get("id") == chosen.get("url", "").lstrip("#")]
    if not scenes:
        raise MeshError("no <visual_scene>")
    for scene in scenes:
        for node in scene.findall(tag("node")):
            visit(node, np.eye(4))
    if not vertices or not sum(len(f) for f in faces):
        raise MeshError("no triangles in its scene's geometry")
    return scale * np.vstack(vertices), np.vstack(faces)


def _collada_triangles(geometry, tag):
    mesh = geometry.find(tag("mesh"))
    if mesh is None:
        raise MeshError(f"geometry '{geometry.get('id')}' is not a <mesh>")
    sources = {s.get("id"): s for s in mesh.findall(tag("source"))}
    vertex_inputs = mesh.find(tag("vertices"))
    position = next((i for i in vertex_inputs.findall(tag("input")) if i.get("semantic") == "POSITION"), None) \
        if vertex_inputs is not None else None
    if position is None:
        raise MeshError(f"geometry '{geometry.get('id')}' has no vertex positions")
    source = sources[position.get("source").lstrip("#")]
    accessor = source.find(f"{tag('technique_common')}/{tag('accessor')}")
    if accessor is not None and accessor.get("stride", "3") != "3":
        raise MeshError(f"geometry '{geometry.get('id')}' has positions of stride {accessor.get('stride')} "
                        "(only 3 is read)")
    points = np.array(source.find(tag("float_array")).text.split(), dtype=float).reshape(-1, 3)
    triangles = []
    for primitive in mesh:
        name = primitive.tag.removeprefix(tag(""))
        if name in ("source", "vertices", "extra", "lines", "linestrips"):  # lines bound no surface
            continue
        if name not in ("triangles", "polylist"):
            raise MeshError(f"geometry '{geometry.get('id')}' has <{name}> primitives (only triangles, "
                            "polylists and lines, which are skipped, are read)")
        inputs = primitive.findall(tag("input"))
        stride = 1 + max(int(i.get("offset", "0")) for i in inputs)
        offset = next(int(i.get("offset", "0")) for i in inputs if i.get("semantic") == "VERTEX")
        indices = np.array(primitive.find(tag("p")).text.split(), dtype=int).reshape(-1, stride)[:, offset]
        if name == "triangles":
            triangles.append(indices.reshape(-1, 3))
            continue
        counts = np.array(primitive.find(tag("vcount")).text.split(), dtype=int)
        starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
        for start, n in zip(starts, counts):  # a polygon as a fan of triangles
            fan = [[indices[start], indices[start + k], indices[start + k + 1]] for k in range(1, n - 1)]
            triangles.append(np.array(fan, dtype=int).reshape(-1, 3))
    if not triangles:  # lines alone: nothing to draw or to collide with
        return np.zeros((0, 3)), np.zeros((0, 3), dtype=int)
    return points, np.vstack(triangles)


def obj_text(vertices: np.ndarray, faces: np.ndarray) -> str:
    """Wavefront OBJ text of vertices (m) and triangles (0-based indices).

    Args:
        vertices: (n × 3) vertices (m).
        faces: (m × 3) triangles of 0-based vertex indices.

    Returns:
        The text.
    """
    lines = [f"v {x!r} {y!r} {z!r}" for x, y, z in np.asarray(vertices, dtype=float).tolist()]
    lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in np.asarray(faces, dtype=int).tolist()]
    return "\n".join(lines) + "\n"


def write_atomically(path: Path, text: str) -> None:
    """Writes `text` to `path` through a temporary file, so that a reader never sees half of it.

    Args:
        path: The file to write.
        text: Its text.
    """
    handle, temporary = tempfile.mkstemp(dir=path.parent, suffix=".part")
    with os.fdopen(handle, "w") as stream:
        stream.write(text)
    os.chmod(temporary, 0o644)
    os.replace(temporary, path)


def cached_copy(path: str | Path, tree: ElementTree.ElementTree) -> str:
    """The file of an edited URDF element tree, in the mesh cache under a name of its text's hash.

    Args:
        path: The URDF file the tree was read from (its name starts the copy's).
        tree: The edited tree.

    Returns:
        The copy's path.

    Raises:
        MeshError: If the cache cannot be used.
    """
    ElementTree.register_namespace("drake", DRAKE_NAMESPACE)  # Drake reads drake:… by its prefix
    text = ElementTree.tostring(tree.getroot(), encoding="unicode")
    copy = cache_directory() / f"{Path(path).stem}-{hashlib.sha256(text.encode()).hexdigest()[:16]}.urdf"
    if not copy.is_file():
        write_atomically(copy, text)
    return str(copy)


def urdf_with_usable_meshes(path: str | Path, package_map, tree: ElementTree.ElementTree | None = None,
                            edited: bool = False) -> tuple[str, list[str], list[str]]:
    """A URDF file equal to the one at `path` but for its meshes.

    Meshes Drake cannot use are rewritten as OBJ, and a shape whose mesh cannot be
    read is left out.

    Args:
        path: The URDF file.
        package_map: Resolves the mesh URLs.
        tree: Its element tree, if already read; this edits it.
        edited: Whether `tree` holds edits of its own, so that a copy is written whatever
            the meshes need.

    Returns:
        (the file to parse, the notes on shapes left out, the conversions made); the file
        is `path` itself when nothing needs changing.

    Raises:
        MeshError: If the mesh cache, where the rewritten file goes, cannot be used.
    """
    path = Path(path)
    ElementTree.register_namespace("drake", DRAKE_NAMESPACE)  # Drake reads drake:… by its prefix
    tree = tree or ElementTree.parse(path)
    changed, omitted, converted = edited, [], []
    for link in tree.getroot().iter("link"):
        for shape in [*link.findall("visual"), *link.findall("collision")]:
            mesh = shape.find("geometry/mesh")
            if mesh is None or not mesh.get("filename"):
                continue
            url = mesh.get("filename")
            try:
                source = Path(package_map.ResolveUrl(url) if "://" in url else path.parent / url)
                if not source.is_file():
                    raise MeshError("no such file")
                if source.suffix.lower() in DRAKE_MESH_SUFFIXES:
                    usable = source
                elif source.suffix.lower() in CONVERTIBLE_SUFFIXES:
                    usable = obj_for(source)
                    converted.append(f"{url} → {usable}")
                else:
                    raise MeshError(f"Drake reads no {source.suffix} meshes")
            except (MeshError, RuntimeError) as error:
                link.remove(shape)
                omitted.append(f"the {shape.tag} mesh of link '{link.get('name')}' ({Path(url).name}: {error})")
                changed = True
                continue
            changed |= usable != source
            mesh.set("filename", str(usable.resolve()))
    if not changed:
        return str(path), [], converted
    rewritten = cached_copy(path, tree)
    notes = []
    if omitted:
        notes.append(f"left out {len(omitted)} shapes whose mesh it cannot read: " + "; ".join(omitted)
                     + " (convert them to .obj and point the model at the new files)")
    return str(rewritten), notes, converted
