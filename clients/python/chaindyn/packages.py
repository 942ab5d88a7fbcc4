"""Finding the mesh files a URDF names, the way ROS resolves them.

``package://NAME/path`` (also ``package:///NAME/path``): the package folder NAME is found in
``package_dirs`` (each a package itself, a folder of packages, or a ``{name: folder}`` dict)
or among the folders enclosing the URDF, by the ``<name>`` of their ``package.xml`` (or,
lacking one, by the folder's own name). ``file://path`` and relative paths are relative to the
URDF's folder (an absolute ``file:///...`` is taken as it is).
"""
from __future__ import annotations

import os
import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path


@dataclass
class MeshRef:
    uri: str            # exactly as the URDF writes it
    path: Path | None   # the local file, None when it was not found
    package: str | None  # the package of a package:// URI
    package_rel: str | None  # the path inside that package
    searched: str = ""  # where it was looked for (for the error message)


def package_name(folder):
    """The <name> of folder/package.xml, or None."""
    f = Path(folder) / "package.xml"
    try:
        root = ET.parse(f).getroot()
    except (OSError, ET.ParseError):
        return None
    name = root.findtext("name")
    return name.strip() if name else None


def _find_package(pkg, urdf_dir, package_dirs):
    roots = []
    if isinstance(package_dirs, dict):
        if pkg in package_dirs:
            return Path(package_dirs[pkg])
    else:
        roots = [Path(d) for d in (package_dirs or [])]
    # A folder given is a package itself, or a folder of packages (searched two levels deep).
    for d in roots:
        if package_name(d) == pkg:
            return d
    for d in roots:
        for sub in sorted(_subfolders(d, 2)):
            if package_name(sub) == pkg:
                return sub
    for d in roots:
        if d.name == pkg and d.is_dir():
            return d
        if (d / pkg).is_dir():
            return d / pkg
    # The folders enclosing the URDF, as a user's checkout of the package has it.
    for d in [urdf_dir, *urdf_dir.parents]:
        if package_name(d) == pkg:
            return d
    for d in [urdf_dir, *urdf_dir.parents]:
        if d.name == pkg:
            return d
    return None


def _subfolders(d, depth):
    try:
        children = [c for c in Path(d).iterdir() if c.is_dir() and not c.name.startswith(".")]
    except OSError:
        return []
    out = list(children)
    if depth > 1:
        for c in children:
            out.extend(_subfolders(c, depth - 1))
    return out


def mesh_uris(urdf_text, include_collision=False):
    """The distinct <mesh filename> strings of the URDF, in document order."""
    root = ET.fromstring(urdf_text)
    seen = []
    tags = ("visual", "collision") if include_collision else ("visual",)
    for link in root.iter("link"):
        for tag in tags:
            for geom in link.iter(tag):
                for mesh in geom.iter("mesh"):
                    uri = mesh.get("filename")
                    if uri and uri not in seen:
                        seen.append(uri)
    return seen


def resolve(uri, urdf_dir, package_dirs=None):
    """A MeshRef for one URI."""
    urdf_dir = Path(urdf_dir)
    if uri.startswith("package://"):
        rest = uri[len("package://"):].lstrip("/")
        pkg, _, rel = rest.partition("/")
        folder = _find_package(pkg, urdf_dir, package_dirs)
        if folder is None:
            return MeshRef(uri, None, pkg, rel, f"no package {pkg!r} in package_dirs or above {urdf_dir}")
        p = folder / rel
        return MeshRef(uri, p if p.is_file() else None, pkg, rel, str(p))
    if uri.startswith("file://"):
        p = Path(uri[len("file://"):])
    elif "://" in uri:
        return MeshRef(uri, None, None, None, "unsupported URI scheme")
    else:
        p = Path(uri)
    if not p.is_absolute():
        p = urdf_dir / p
    return MeshRef(uri, p if p.is_file() else None, None, None, str(p))


def find_meshes(urdf_path, package_dirs=None, include_collision=False):
    """(urdf text, [MeshRef]) for the URDF file at urdf_path."""
    urdf_path = Path(urdf_path)
    text = urdf_path.read_bytes().decode("utf-8")  # as it is: no newline translation
    refs = [resolve(u, urdf_path.resolve().parent, package_dirs) for u in mesh_uris(text, include_collision)]
    return text, refs


# Files a mesh names beside itself that the server takes with it (an OBJ's material library, the
# textures of its materials or of a COLLADA file's images).
COMPANION_EXTENSIONS = (".mtl", ".png", ".jpg", ".jpeg")
_MTL_TEXTURE = re.compile(r"^\s*(map_Ka|map_Kd|map_Ks|map_Ns|map_d|map_bump|map_Bump|bump|disp|decal|refl|norm)\s+(.+?)\s*$")


def _texture_name(rest):
    """The file of an MTL texture statement's arguments (options such as -s 1 1 1 come first)."""
    parts = rest.split()
    return parts[-1] if parts else ""


def _companions_of(path):
    """The files mesh (or MTL) file `path` names, as the names written in it, in order."""
    ext = path.suffix.lower()
    try:
        text = path.read_bytes().decode("utf-8", errors="replace")
    except OSError:
        return []
    names = []
    if ext == ".obj":
        for line in text.splitlines():
            if line.lstrip().startswith("mtllib"):
                # "mtllib a.mtl b.mtl": several libraries may follow
                names.extend(line.split()[1:])
    elif ext == ".mtl":
        for line in text.splitlines():
            m = _MTL_TEXTURE.match(line)
            if m:
                names.append(_texture_name(m.group(2)))
    elif ext == ".dae":
        names.extend(n.strip() for n in re.findall(r"<init_from>\s*([^<]+?)\s*</init_from>", text))
    return names


def companion_files(mesh_path):
    """[(name relative to the mesh's folder, local Path)] of the files mesh_path references that
    exist beside it: an OBJ's MTL files, and the textures those and a COLLADA file's images name.

    Only plain relative names (no '..', no absolute paths, no URL schemes) with an extension the
    server takes (COMPANION_EXTENSIONS) are followed; each file is listed once.
    """
    mesh_path = Path(mesh_path)
    base = mesh_path.parent
    out, seen, todo = [], set(), [(mesh_path, "")]  # (file, its folder relative to the mesh's)
    while todo:
        source, folder = todo.pop(0)
        for name in _companions_of(source):
            name = name.replace("\\", "/")
            if name.startswith("file://"):
                name = name[len("file://"):]
            if ("://" in name or name.startswith("/") or not name
                    or any(part in ("..", "") for part in name.split("/"))):
                continue
            name = folder + "/".join(part for part in name.split("/") if part != ".")
            if not name.lower().endswith(COMPANION_EXTENSIONS) or name in seen:
                continue
            local = base / name
            if not local.is_file():
                continue
            seen.add(name)
            out.append((name, local))
            if name.lower().endswith(".mtl"):  # its textures are named from its own folder
                todo.append((local, name[:name.rfind("/") + 1]))
    return out


def companion_name(mesh_name, companion):
    """The part name of a companion file: beside the mesh's part name (a URI or a path)."""
    head, sep, _ = mesh_name.rpartition("/")
    return f"{head}{sep}{companion}"


_PLAIN = re.compile(r"^[A-Za-z0-9_+.-]+(/[A-Za-z0-9_+.-]+)*$")


def relative_names(refs):
    """For servers that take mesh parts only under relative paths: {uri: relative name}.

    package://P/R becomes R (P/R when the URDF names several packages); a plain relative path
    stays; anything else (file://, '..', absolute) becomes _files/K/basename.
    """
    packages = {r.package for r in refs if r.package}
    out = {}
    for k, r in enumerate(refs):
        if r.package:
            name = r.package_rel if len(packages) == 1 else f"{r.package}/{r.package_rel}"
        else:
            name = r.uri
        if not _PLAIN.match(name) or any(part.startswith(".") for part in name.split("/")):
            name = f"_files/{k}/{os.path.basename(r.uri.rstrip('/')) or 'mesh'}"
        out[r.uri] = name
    return out


def rewrite_uris(urdf_text, mapping):
    """The URDF with each <mesh filename="URI"> of mapping replaced (nothing else changes)."""
    def sub(m):
        quote, uri = m.group(2), m.group(3)
        return f"{m.group(1)}{quote}{mapping.get(_unescape(uri), uri)}{quote}"
    return re.sub(r'(<mesh\b[^>]*?\bfilename\s*=\s*)(["\'])(.*?)\2', sub, urdf_text, flags=re.S)


def _unescape(s):
    return s.replace("&quot;", '"').replace("&apos;", "'").replace("&lt;", "<").replace("&gt;", ">").replace("&amp;", "&")
