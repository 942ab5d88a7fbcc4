// Files for the meshconv tests: a private temporary folder and small meshes written as text.
#pragma once

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

namespace chaindyn::meshconv::test {

inline std::filesystem::path TempDir(const std::string& name) {
  auto dir = std::filesystem::temp_directory_path() / ("chaindyn_meshconv_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

inline void WriteText(const std::filesystem::path& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

inline std::string ReadText(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

// The unit cube [0,1]^3 as an OBJ using material `material` from `mtl` (no mtllib if empty);
// `before` is written in front of the mtllib line.
inline std::string CubeObj(const std::string& mtl, const std::string& material = "red", const std::string& before = "") {
  std::string obj = mtl.empty() ? "" : before + "mtllib " + mtl + "\n";
  if (!material.empty()) obj += "usemtl " + material + "\n";
  for (int i = 0; i < 8; ++i)
    obj += "v " + std::to_string(i & 1) + " " + std::to_string((i >> 1) & 1) + " " + std::to_string((i >> 2) & 1) + "\n";
  return obj + "f 1 3 4 2\nf 5 6 8 7\nf 1 2 6 5\nf 3 7 8 4\nf 1 5 7 3\nf 2 4 8 6\n";
}

// A COLLADA file with two meshes under two nodes: a triangle `a` with material A (red, given
// opacity) translated by (tx, 0, 0) and scaled by 2, and a triangle `b` with material B (blue)
// at the origin. Unit `meter` metres per unit, up axis `up`.
inline std::string TwoNodeDae(const std::string& meter, const std::string& up, double tx, const std::string& opacity_a) {
  auto effect = [](const std::string& id, const std::string& rgb, const std::string& transparency) {
    return "<effect id=\"" + id + "\"><profile_COMMON><technique sid=\"common\"><phong><diffuse><color>" + rgb +
           " 1</color></diffuse>" +
           (transparency.empty() ? "" : "<transparent opaque=\"A_ONE\"><color>0 0 0 1</color></transparent><transparency><float>" +
                                            transparency + "</float></transparency>") +
           "</phong></technique></profile_COMMON></effect>";
  };
  auto geometry = [](const std::string& id, const std::string& pos) {
    return "<geometry id=\"" + id + "\"><mesh><source id=\"" + id + "-p\"><float_array id=\"" + id + "-a\" count=\"9\">" + pos +
           "</float_array><technique_common><accessor source=\"#" + id + "-a\" count=\"3\" stride=\"3\"><param name=\"X\" "
           "type=\"float\"/><param name=\"Y\" type=\"float\"/><param name=\"Z\" type=\"float\"/></accessor></technique_common>"
           "</source><vertices id=\"" + id + "-v\"><input semantic=\"POSITION\" source=\"#" + id + "-p\"/></vertices>"
           "<triangles material=\"m\" count=\"1\"><input semantic=\"VERTEX\" source=\"#" + id + "-v\" offset=\"0\"/><p>0 1 2</p>"
           "</triangles></mesh></geometry>";
  };
  auto node = [](const std::string& geom, const std::string& mat, const std::string& xform) {
    return "<node id=\"n" + geom + "\">" + xform + "<instance_geometry url=\"#" + geom + "\"><bind_material><technique_common>"
           "<instance_material symbol=\"m\" target=\"#" + mat + "\"/></technique_common></bind_material></instance_geometry></node>";
  };
  return "<?xml version=\"1.0\" encoding=\"utf-8\"?>\n<COLLADA xmlns=\"http://www.collada.org/2005/11/COLLADASchema\" "
         "version=\"1.4.1\"><asset><unit name=\"u\" meter=\"" + meter + "\"/><up_axis>" + up + "</up_axis></asset>"
         "<library_effects>" + effect("fa", "0.9 0.1 0.1", opacity_a) + effect("fb", "0.1 0.2 0.9", "") + "</library_effects>"
         "<library_materials><material id=\"A\" name=\"A\"><instance_effect url=\"#fa\"/></material>"
         "<material id=\"B\" name=\"B\"><instance_effect url=\"#fb\"/></material></library_materials>"
         "<library_geometries>" + geometry("a", "0 0 0 1 0 0 0 1 0") + geometry("b", "0 0 0 0 0 1 0 1 0") + "</library_geometries>"
         "<library_visual_scenes><visual_scene id=\"s\">" +
         node("a", "A", "<translate>" + std::to_string(tx) + " 0 0</translate><scale>2 2 2</scale>") + node("b", "B", "") +
         "</visual_scene></library_visual_scenes><scene><instance_visual_scene url=\"#s\"/></scene></COLLADA>\n";
}

}  // namespace chaindyn::meshconv::test
