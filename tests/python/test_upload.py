"""upload_robot with a real description package (Kinova Gen3: package:// URIs, STL meshes)."""
import email.parser
import email.policy
import shutil

import numpy as np
import pytest

import chaindyn
from chaindyn import packages

from conftest import ROOT
from test_client import png_size

KORTEX = ROOT / "tests" / "data" / "realworld" / "kortex_description"
GEN3 = KORTEX / "arms" / "gen3" / "7dof" / "urdf" / "GEN3-7DOF-NOVISION_FOR_URDF_ARM_V12.urdf"


def test_finds_package_meshes_by_package_xml():
    text, refs = packages.find_meshes(GEN3)
    assert len(refs) == 8  # distinct visual meshes; the base and the 7 links
    for r in refs:
        assert r.uri.startswith("package://kortex_description/arms/gen3/7dof/meshes/")
        assert r.path is not None and r.path.is_file() and r.package == "kortex_description"
        assert r.path.resolve() == (KORTEX / r.package_rel).resolve()
    both = packages.mesh_uris(text, include_collision=True)
    assert set(both) == {r.uri for r in refs}


def test_package_dirs_and_uri_forms(tmp_path):
    pkg = tmp_path / "src" / "some_folder"
    (pkg / "meshes").mkdir(parents=True)
    (pkg / "package.xml").write_text("<package><name>my_pkg</name></package>")
    (pkg / "meshes" / "a.stl").write_bytes(b"solid a\nendsolid a\n")
    urdf_dir = tmp_path / "elsewhere"
    urdf_dir.mkdir()
    (urdf_dir / "b.stl").write_bytes(b"solid b\nendsolid b\n")
    for uri in ("package://my_pkg/meshes/a.stl", "package:///my_pkg/meshes/a.stl"):
        assert packages.resolve(uri, urdf_dir).path is None  # not above the URDF
        for dirs in ([tmp_path / "src"], [pkg], {"my_pkg": pkg}):
            assert packages.resolve(uri, urdf_dir, dirs).path == pkg / "meshes" / "a.stl"
    assert packages.resolve("b.stl", urdf_dir).path == urdf_dir / "b.stl"
    assert packages.resolve("file://b.stl", urdf_dir).path == urdf_dir / "b.stl"
    assert packages.resolve(f"file://{urdf_dir}/b.stl", tmp_path).path == urdf_dir / "b.stl"
    assert packages.resolve("http://x/b.stl", urdf_dir).path is None


def test_rewrite_keeps_everything_else():
    text = GEN3.read_text()
    _, refs = packages.find_meshes(GEN3)
    names = packages.relative_names(refs)
    out = packages.rewrite_uris(text, names)
    assert "package://" not in out
    assert out.replace("arms/gen3/7dof/meshes/", "package://kortex_description/arms/gen3/7dof/meshes/") == text


def test_upload_gen3_then_compute_render_delete(client):
    d = client.upload_robot("gen3_py", GEN3)
    assert d["name"] == "gen3_py" and d["dof"] == 7 and d["source"] == "uploaded"
    assert not [w for w in d["warnings"] if "not found" in str(w) or "mesh_missing" in str(w)], d["warnings"]
    assert len(d["meshes"]) == 8
    assert "gen3_py" in [r["name"] for r in client.robots()]
    assert client.robot("gen3_py")["dof"] == 7
    q = [0, 0.26, 3.14, -2.27, 0, 0.96, 1.57]
    tau = client.inverse_dynamics("gen3_py", q, np.zeros(7), np.zeros(7))
    g = client.bias_forces("gen3_py", q, np.zeros(7)).g
    np.testing.assert_allclose(tau, g, rtol=1e-9, atol=1e-9)
    png = client.render("gen3_py", q, width=200, height=150)
    assert png_size(png) == (200, 150)
    with pytest.raises(chaindyn.ProblemError) as e:
        client.upload_robot("gen3_py", GEN3)
    assert e.value.status == 409
    client.delete_robot("gen3_py")
    assert "gen3_py" not in [r["name"] for r in client.robots()]
    with pytest.raises(chaindyn.ProblemError) as e:
        client.robot("gen3_py")
    assert e.value.status == 404


def parts(body, content_type):
    """The multipart body's parts as [(name, filename, bytes)], read by the standard library's parser."""
    msg = email.parser.BytesParser(policy=email.policy.HTTP).parsebytes(
        b"Content-Type: " + content_type.encode() + b"\r\n\r\n" + body)
    return [(p.get_param("name", header="content-disposition"), p.get_filename(), p.get_payload(decode=True))
            for p in msg.iter_parts()]


def test_upload_sends_the_urdf_strings_then_what_the_server_takes(client, monkeypatch):
    """Parts named exactly as the URDF writes; a server that takes only relative paths gets those."""
    sent = []
    real = client._t.request

    def spy(method, path, body=None, content_type=None, **kw):
        try:
            r = real(method, path, body=body, content_type=content_type, **kw)
            sent.append((method, path, body, content_type, r.status))
            return r
        except chaindyn.ProblemError as e:
            sent.append((method, path, body, content_type, e))
            raise
    monkeypatch.setattr(client._t, "request", spy)
    _, refs = packages.find_meshes(GEN3)
    d = client.upload_robot("gen3_spy", GEN3)
    first = parts(sent[0][2], sent[0][3])
    assert first[0][0] == "urdf" and first[0][2] == GEN3.read_bytes()  # the URDF untouched
    assert [(n, f) for n, f, _ in first[1:]] == [("mesh", r.uri) for r in refs]
    assert all(data == r.path.read_bytes() for (_, _, data), r in zip(first[1:], refs))
    if isinstance(sent[0][4], chaindyn.ProblemError):  # a server that predates URI-named parts
        assert sent[0][4].status == 400 and "safe relative path" in sent[0][4].detail
        second = parts(sent[1][2], sent[1][3])
        assert [f for _, f, _ in second[1:]] == [r.package_rel for r in refs]
        assert second[0][2].decode() == GEN3.read_bytes().decode().replace("package://kortex_description/", "")
        assert len(sent) == 2 and sent[1][4] == 201
    else:
        assert len(sent) == 1 and sent[0][4] == 201
    assert len(d["meshes"]) == 8 and not [w for w in d["warnings"] if "not found" in str(w) or "mesh_missing" in str(w)]
    client.delete_robot("gen3_spy")


def test_upload_allow_missing_meshes(client, tmp_path):
    urdf = tmp_path / "gen3.urdf"  # no package.xml around it: the meshes cannot be found
    shutil.copy(GEN3, urdf)
    d = client.upload_robot("gen3_bare", urdf, allow_missing=True)
    missing = [w for w in d["warnings"] if w["kind"] == "mesh_missing"]
    # each of the 8 links names its mesh twice: as <visual> (not drawn) and <collision> (touches nothing)
    assert d["dof"] == 7 and len([w for w in missing if "not drawn" in w["detail"]]) == 8
    assert len([w for w in missing if "touches nothing" in w["detail"]]) == 8
    q = [0, 0.26, 3.14, -2.27, 0, 0.96, 1.57]
    client.upload_robot("gen3_full", GEN3)
    # The meshes are drawn: the picture differs from the same robot without them.
    assert client.render("gen3_bare", q, width=120, height=90) != client.render("gen3_full", q, width=120, height=90)
    client.delete_robot("gen3_bare")
    client.delete_robot("gen3_full")


def test_upload_copied_package_with_package_dirs(client, tmp_path):
    """The URDF outside its package (package_dirs finds the package by its package.xml)."""
    pkg = tmp_path / "ws" / "kinova"  # folder name differs from the package name
    shutil.copytree(KORTEX / "arms", pkg / "arms")
    shutil.copy(KORTEX / "package.xml", pkg / "package.xml")
    urdf = tmp_path / "gen3.urdf"
    shutil.copy(GEN3, urdf)
    with pytest.raises(FileNotFoundError) as e:
        client.upload_robot("gen3_dirs", urdf)
    assert "package_dirs" in str(e.value)
    d = client.upload_robot("gen3_dirs", urdf, package_dirs=[tmp_path / "ws"])
    assert len(d["meshes"]) == 8 and not [w for w in d["warnings"] if "not found" in str(w) or "mesh_missing" in str(w)]
    client.delete_robot("gen3_dirs")


def test_upload_bad_urdf_is_a_problem(client, tmp_path):
    bad = tmp_path / "bad.urdf"
    bad.write_text('<robot name="x"><link name="a"/><joint name="j" type="revolute"><parent link="a"/>'
                   '<child link="b"/></joint></robot>')
    with pytest.raises(chaindyn.ProblemError) as e:
        client.upload_robot("bad_py", bad)
    assert e.value.status == 400 and "URDF" in e.value.detail


def test_relative_names_for_servers_before_uri_parts(tmp_path):
    refs = [packages.MeshRef("package://a/m/x.stl", tmp_path, "a", "m/x.stl"),
            packages.MeshRef("package://b/m/x.stl", tmp_path, "b", "m/x.stl"),
            packages.MeshRef("meshes/y.obj", tmp_path, None, None),
            packages.MeshRef("../meshes/z.stl", tmp_path, None, None),
            packages.MeshRef("file:///abs/w.STL", tmp_path, None, None)]
    assert packages.relative_names(refs) == {
        "package://a/m/x.stl": "a/m/x.stl", "package://b/m/x.stl": "b/m/x.stl", "meshes/y.obj": "meshes/y.obj",
        "../meshes/z.stl": "_files/3/z.stl", "file:///abs/w.STL": "_files/4/w.STL"}
    assert packages.relative_names(refs[:1]) == {"package://a/m/x.stl": "m/x.stl"}
    text = '<robot><link name="l"><visual><geometry><mesh filename=\'../meshes/z.stl\' scale="1 1 1"/>' \
           '</geometry></visual></link></robot>'
    assert packages.rewrite_uris(text, {"../meshes/z.stl": "_files/3/z.stl"}) == text.replace("../meshes", "_files/3")


STL = b"""solid t
facet normal 0 0 1
outer loop
vertex 0 0 0
vertex 0.1 0 0
vertex 0 0.1 0
endloop
endfacet
endsolid t
"""


def test_upload_relative_meshes_one_request(client, tmp_path, monkeypatch):
    (tmp_path / "meshes").mkdir()
    (tmp_path / "meshes" / "tri.stl").write_bytes(STL)
    urdf = tmp_path / "one.urdf"
    urdf.write_text('<robot name="one"><link name="base"/><link name="arm"><inertial><mass value="1"/>'
                    '<inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>'
                    '<visual><geometry><mesh filename="meshes/tri.stl"/></geometry></visual></link>'
                    '<joint name="j" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/>'
                    '<limit lower="-3" upper="3" effort="10" velocity="1"/></joint></robot>')
    calls = []
    real = client._t.request
    monkeypatch.setattr(client._t, "request", lambda *a, **k: calls.append(a) or real(*a, **k))
    d = client.upload_robot("one_py", urdf)
    assert len(calls) == 1 and d["dof"] == 1 and d["meshes"] == ["tri.stl"] and d["warnings"] == []
    assert client.robot_urdf("one_py") == urdf.read_text()
    client.delete_robot("one_py")


# ---- the files a mesh references go with it (tests/data/regressions/obj_with_mtl) ------------
REGRESSIONS = ROOT / "tests" / "data" / "regressions"
OBJ_PKG = REGRESSIONS / "obj_with_mtl"
OBJ_URDF = OBJ_PKG / "urdf" / "arm.urdf"


def decode_png(png):
    """(width, height, channels, rows of bytes) of an 8-bit, non-interlaced RGB/RGBA PNG."""
    import struct
    import zlib
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    pos, idat, w = 8, b"", None
    while pos < len(png):
        n, kind = struct.unpack(">I4s", png[pos:pos + 8])
        data = png[pos + 8:pos + 8 + n]
        if kind == b"IHDR":
            w, h, depth, ctype, _, _, interlace = struct.unpack(">IIBBBBB", data)
            assert depth == 8 and ctype in (2, 6) and interlace == 0
            ch = 3 if ctype == 2 else 4
        elif kind == b"IDAT":
            idat += data
        pos += 12 + n
    raw, stride, rows, prev = zlib.decompress(idat), w * ch, [], bytearray(w * ch)
    for y in range(h):
        f, line = raw[y * (stride + 1)], bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for i in range(stride):
            a = line[i - ch] if i >= ch else 0
            b, c = prev[i], (prev[i - ch] if i >= ch else 0)
            if f == 1:
                line[i] = (line[i] + a) & 255
            elif f == 2:
                line[i] = (line[i] + b) & 255
            elif f == 3:
                line[i] = (line[i] + (a + b) // 2) & 255
            elif f == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                line[i] = (line[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        rows.append(bytes(line))
        prev = line
    return w, h, ch, rows


def orange_pixels(png):
    """Pixels of the MTL's orange (Kd 0.95 0.45 0.05, lit): red well above blue, green between."""
    w, h, ch, rows = decode_png(png)
    count = 0
    for row in rows:
        for x in range(w):
            r, g, b = row[x * ch], row[x * ch + 1], row[x * ch + 2]
            count += r > 100 and r > g + 30 and g > b + 30
    return count


def test_companion_files_of_an_obj(tmp_path):
    mesh = OBJ_PKG / "meshes" / "body.obj"
    assert packages.companion_files(mesh) == [
        ("body.mtl", OBJ_PKG / "meshes" / "body.mtl"),
        ("textures/body.png", OBJ_PKG / "meshes" / "textures" / "body.png")]
    assert packages.companion_name("package://obj_with_mtl/meshes/body.obj", "textures/body.png") == \
        "package://obj_with_mtl/meshes/textures/body.png"
    assert packages.companion_name("body.obj", "body.mtl") == "body.mtl"
    # only plain relative names of files that exist, with an extension the server takes
    (tmp_path / "sub").mkdir()
    (tmp_path / "a.mtl").write_text("newmtl a\nKd 1 0 0\nmap_Kd -s 1 1 1 ../x.png\nmap_Ks /etc/x.png\nbump b.txt\n")
    (tmp_path / "b.txt").write_text("x")
    (tmp_path / "sub" / "c.mtl").write_text("newmtl c\nmap_Kd a.jpg\n")
    (tmp_path / "m.obj").write_text("mtllib a.mtl ../a.mtl /etc/passwd.mtl sub/c.mtl gone.mtl\nv 0 0 0\n")
    assert packages.companion_files(tmp_path / "m.obj") == [("a.mtl", tmp_path / "a.mtl"),
                                                            ("sub/c.mtl", tmp_path / "sub" / "c.mtl")]
    (tmp_path / "t.dae").write_text("<COLLADA><library_images><image id='i'><init_from>sub/t.png</init_from>"
                                    "</image></library_images></COLLADA>")
    (tmp_path / "sub" / "t.png").write_bytes(b"\x89PNG")
    assert packages.companion_files(tmp_path / "t.dae") == [("sub/t.png", tmp_path / "sub" / "t.png")]


def test_upload_sends_an_objs_mtl_and_texture(client, monkeypatch):
    """An OBJ's colour is in its MTL: upload_robot sends the MTL (and the texture it names) beside
    the OBJ, so the robot is drawn in the MTL's orange; the OBJ alone is drawn grey."""
    sent = []
    real = client._t.request

    def spy(method, path, body=None, content_type=None, **kw):
        sent.append(parts(body, content_type) if body else [])
        return real(method, path, body=body, content_type=content_type, **kw)
    monkeypatch.setattr(client._t, "request", spy)
    d = client.upload_robot("obj_mtl_py", OBJ_URDF)
    names = [f for _, f, _ in sent[-1][1:]]
    assert names[0] in ("package://obj_with_mtl/meshes/body.obj", "meshes/body.obj"), names
    head = names[0][:-len("body.obj")]
    assert names == [head + "body.obj", head + "body.mtl", head + "textures/body.png"], names
    assert sent[-1][2][2] == (OBJ_PKG / "meshes" / "body.mtl").read_bytes()
    assert d["dof"] == 1 and not [w for w in d["warnings"] if "mesh" in str(w)], d["warnings"]
    with_mtl = client.render("obj_mtl_py", [0.3], width=160, height=120, grid=False)
    assert orange_pixels(with_mtl) > 200
    # The same upload without the companions (the client before it sent them): grey.
    text = OBJ_URDF.read_text()
    client._upload("obj_alone_py", text.replace("package://obj_with_mtl/", ""),
                   [("meshes/body.obj", (OBJ_PKG / "meshes" / "body.obj").read_bytes())])
    alone = client.render("obj_alone_py", [0.3], width=160, height=120, grid=False)
    assert orange_pixels(alone) == 0
    client.delete_robot("obj_mtl_py")
    client.delete_robot("obj_alone_py")


@pytest.mark.parametrize("file, kind, dof", [
    ("dust_inertia.urdf", "inertia_clamped", 4),
    ("welded_milligram.urdf", "inertia_ignored", 2),
    ("mimic_missing_leader.urdf", "mimic_joint_missing", 2),
    ("file_absolute_missing.urdf", "mesh_missing", 1),
])
def test_upload_published_robot_cases_load_with_a_warning(client, file, kind, dof):
    """Each regression URDF was refused (400); uploaded as a user would, it loads with one warning
    of the kind that names the case, and its dynamics answer."""
    name = "reg_" + file.split(".")[0]
    d = client.upload_robot(name, REGRESSIONS / "urdf" / file, allow_missing=True)
    assert d["dof"] == dof
    assert [w["kind"] for w in d["warnings"]] == [kind], d["warnings"]
    tau = client.inverse_dynamics(name, np.full(dof, 0.2), np.zeros(dof), np.zeros(dof))
    assert np.all(np.isfinite(tau))
    client.delete_robot(name)
