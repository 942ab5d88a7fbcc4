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
    assert d["dof"] == 7 and len([w for w in d["warnings"] if "not found" in str(w) or "mesh_missing" in str(w)]) == 8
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
