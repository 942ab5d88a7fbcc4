#include "meshconv/import.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <memory>

#include <assimp/BaseImporter.h>
#include <assimp/IOSystem.hpp>
#include <assimp/Importer.hpp>
#include <assimp/MemoryIOWrapper.h>
#include <assimp/config.h>
#include <assimp/material.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

namespace chaindyn::meshconv {
namespace {

std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

std::string ExtensionOf(const std::string& name) {
  const auto dot = name.rfind('.');
  return dot == std::string::npos ? "" : Lower(name.substr(dot));
}

// assimp's view of the files: only those in `files` it may read (see the header), by plain
// name; every other request is refused and noted.
class MemoryFiles : public Assimp::IOSystem {
 public:
  MemoryFiles(const std::vector<InputFile>& files, const std::string& main, std::vector<std::string>& warnings)
      : files_(files), main_(main), obj_(ExtensionOf(main) == ".obj"), warnings_(warnings) {}

  bool Exists(const char* name) const override { return Find(name) != nullptr; }
  char getOsSeparator() const override { return '/'; }
  Assimp::IOStream* Open(const char* name, const char* mode) override {
    if (!mode || std::strchr(mode, 'w') || std::strchr(mode, 'a') || std::strchr(mode, '+')) return nullptr;
    const InputFile* f = Find(name);
    if (!f) {
      warnings_.push_back(std::string("refused to open '") + Printable(name) +
                          "': only the mesh itself and, for an OBJ, a .mtl file beside it are read");
      return nullptr;
    }
    return new Assimp::MemoryIOStream(reinterpret_cast<const std::uint8_t*>(f->bytes.data()), f->bytes.size());
  }
  void Close(Assimp::IOStream* stream) override { delete stream; }

 private:
  const InputFile* Find(const char* raw) const {
    if (!raw) return nullptr;
    std::string name = raw;
    while (name.rfind("./", 0) == 0) name.erase(0, 2);
    if (name.empty() || name.find('/') != std::string::npos || name.find('\\') != std::string::npos) return nullptr;
    if (name != main_ && !(obj_ && ExtensionOf(name) == ".mtl")) return nullptr;
    for (const InputFile& f : files_)
      if (f.name == name) return &f;
    return nullptr;
  }
  static std::string Printable(const char* s) {
    std::string out;
    for (; s && *s && out.size() < 200; ++s) out += (static_cast<unsigned char>(*s) < 0x20) ? '?' : *s;
    return out;
  }
  const std::vector<InputFile>& files_;
  std::string main_;
  bool obj_;
  std::vector<std::string>& warnings_;
};

// An importer that knows only the format of `extension` ("stl", "obj", "dae", "ply").
void KeepOnlyImporter(Assimp::Importer& importer, const std::string& extension) {
  const Assimp::BaseImporter* keep = importer.GetImporter(extension.c_str());
  if (!keep) throw ImportError("assimp has no importer for '" + extension + "'");
  std::vector<Assimp::BaseImporter*> drop;
  for (size_t i = 0; i < importer.GetImporterCount(); ++i) {
    Assimp::BaseImporter* imp = importer.GetImporter(i);
    if (imp && imp != keep) drop.push_back(imp);
  }
  for (Assimp::BaseImporter* imp : drop)
    if (importer.UnregisterLoader(imp) == aiReturn_SUCCESS) delete imp;  // ownership returns to us
}

// Triangles the scene has once every node's mesh instances are baked, stopping past `cap`
// (a node graph can instance one mesh many times over).
std::size_t InstancedTriangles(const aiScene* scene, const aiNode* node, int depth, std::size_t cap, std::size_t sum) {
  if (!node || depth > 1000) throw ImportError("node hierarchy deeper than 1000 levels");
  for (unsigned i = 0; i < node->mNumMeshes && sum <= cap; ++i)
    if (node->mMeshes[i] < scene->mNumMeshes) sum += scene->mMeshes[node->mMeshes[i]]->mNumFaces;
  for (unsigned c = 0; c < node->mNumChildren && sum <= cap; ++c)
    sum = InstancedTriangles(scene, node->mChildren[c], depth + 1, cap, sum);
  return sum;
}

float Clamp01(float x) { return std::isfinite(x) ? std::clamp(x, 0.0f, 1.0f) : 1.0f; }

// Colour and opacity of `mat` into `out` (header: "Materials").
void ReadMaterial(const aiMaterial* mat, bool colourless, Submesh& out, std::vector<std::string>& warnings) {
  aiString name;
  aiColor4D diffuse;
  const bool named = mat->Get(AI_MATKEY_NAME, name) == aiReturn_SUCCESS;
  if (colourless || (named && std::strcmp(name.C_Str(), AI_DEFAULT_MATERIAL_NAME) == 0)) return;
  if (mat->Get(AI_MATKEY_COLOR_DIFFUSE, diffuse) != aiReturn_SUCCESS) return;
  out.color[0] = Clamp01(diffuse.r), out.color[1] = Clamp01(diffuse.g), out.color[2] = Clamp01(diffuse.b);
  out.color[3] = Clamp01(diffuse.a);
  out.has_color = true;
  float opacity = out.color[3];
  mat->Get(AI_MATKEY_OPACITY, opacity);
  opacity = Clamp01(opacity);
  if (opacity == 0.0f) {
    warnings.push_back(std::string("material '") + (named ? name.C_Str() : "") +
                       "' has opacity 0, taken as opaque (CAD exports write 0 for 'not set')");
    opacity = 1.0f;
  }
  out.opacity = opacity;
}

// One assimp mesh (triangles, normals present) to a submesh; y_up: from assimp's Y up to Z up.
Submesh ToSubmesh(const aiMesh* am, bool y_up) {
  Submesh part;
  part.positions.resize(3 * static_cast<size_t>(am->mNumVertices));
  part.normals.resize(3 * static_cast<size_t>(am->mNumVertices));
  for (unsigned v = 0; v < am->mNumVertices; ++v) {
    aiVector3D p = am->mVertices[v], n = am->mNormals[v];
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
      throw ImportError("vertex " + std::to_string(v) + " is not finite");
    const float len = std::sqrt(n.x * n.x + n.y * n.y + n.z * n.z);
    if (!(len > 0) || !std::isfinite(len)) n = aiVector3D(0, 0, y_up ? -1 : 1);  // (0,0,1) after the turn
    else n /= len;
    // p_link = R_x(+90 deg) p_assimp = (x, -z, y)
    if (y_up) p = aiVector3D(p.x, -p.z, p.y), n = aiVector3D(n.x, -n.z, n.y);
    float* P = &part.positions[3 * v];
    float* N = &part.normals[3 * v];
    P[0] = p.x, P[1] = p.y, P[2] = p.z;
    N[0] = n.x, N[1] = n.y, N[2] = n.z;
  }
  part.indices.reserve(3 * static_cast<size_t>(am->mNumFaces));
  for (unsigned f = 0; f < am->mNumFaces; ++f) {
    const aiFace& face = am->mFaces[f];
    if (face.mNumIndices != 3) continue;
    for (int k = 0; k < 3; ++k) {
      if (face.mIndices[k] >= am->mNumVertices) throw ImportError("face " + std::to_string(f) + " indexes past the vertices");
      part.indices.push_back(face.mIndices[k]);
    }
  }
  return part;
}

const InputFile& MainFile(const std::vector<InputFile>& files, const std::string& main) {
  for (const InputFile& f : files)
    if (f.name == main) return f;
  throw ImportError("the input '" + main + "' is not among the files read");
}

}  // namespace

void CheckStlHeader(std::string_view head, std::uint64_t size, const ImportLimits& limits) {
  if (head.size() >= 84) {
    std::uint32_t n = 0;
    for (int k = 0; k < 4; ++k) n |= static_cast<std::uint32_t>(static_cast<unsigned char>(head[80 + k])) << (8 * k);
    if (84 + 50 * static_cast<std::uint64_t>(n) == size) {
      if (n == 0) throw ImportError("empty binary STL (0 triangles)");
      if (n > limits.max_triangles)
        throw ImportError("has " + std::to_string(n) + " triangles, the limit is " + std::to_string(limits.max_triangles));
      return;
    }
    if (head.substr(0, 5) != "solid")
      throw ImportError("corrupt binary STL: declares " + std::to_string(n) + " triangles (" +
                        std::to_string(84 + 50 * static_cast<std::uint64_t>(n)) + " bytes) but the file has " +
                        std::to_string(size) + " bytes");
    return;
  }
  if (head.substr(0, 5) != "solid")
    throw ImportError("corrupt STL: " + std::to_string(size) + " bytes is too short for a binary STL");
}

ImportResult ImportMesh(const std::vector<InputFile>& files, const std::string& main, const ImportLimits& limits) {
  const std::string ext = ExtensionOf(main);
  if (!IsSupportedMeshExtension(ext))
    throw ImportError("unsupported mesh format '" + ext + "' (STL, OBJ, DAE and PLY are supported)");
  const InputFile& input = MainFile(files, main);
  if (input.bytes.empty()) throw ImportError("empty file");
  const bool stl = ext == ".stl", collada = ext == ".dae";
  if (stl) CheckStlHeader(std::string_view(input.bytes).substr(0, 84), input.bytes.size(), limits);
  ImportResult out;
  Assimp::Importer importer;
  KeepOnlyImporter(importer, ext.substr(1));
  importer.SetIOHandler(new MemoryFiles(files, main, out.warnings));  // the importer owns it
  importer.SetPropertyInteger(AI_CONFIG_PP_SBP_REMOVE, aiPrimitiveType_POINT | aiPrimitiveType_LINE);
  importer.SetPropertyFloat(AI_CONFIG_PP_GSN_MAX_SMOOTHING_ANGLE, 60.0f);
  // Cameras and lights are no part of a link's shape; a file's (two cameras sharing a name)
  // fail assimp's structure validation, so they go before it (see the header).
  importer.SetPropertyInteger(AI_CONFIG_PP_RVC_FLAGS, aiComponent_CAMERAS | aiComponent_LIGHTS);
  importer.SetPropertyBool(AI_CONFIG_IMPORT_COLLADA_IGNORE_UP_DIRECTION,
                           limits.collada_up_axis == ColladaUpAxis::kIgnore);
  const aiScene* ai = importer.ReadFile(main, 0);
  if (!ai) throw ImportError(std::string("cannot parse: ") + importer.GetErrorString());
  if (ai->mNumCameras > 0 || ai->mNumLights > 0) {
    ai = importer.ApplyPostProcessing(aiProcess_RemoveComponent);
    if (!ai) throw ImportError(std::string("cannot drop the file's cameras and lights: ") + importer.GetErrorString());
  }
  ai = importer.ApplyPostProcessing(aiProcess_ValidateDataStructure);
  if (!ai) throw ImportError(std::string("cannot parse: ") + importer.GetErrorString());
  if (ai->mFlags & AI_SCENE_FLAGS_INCOMPLETE) throw ImportError("incomplete scene (no meshes)");
  std::size_t raw = 0;
  for (unsigned m = 0; m < ai->mNumMeshes; ++m) raw += ai->mMeshes[m]->mNumFaces;
  if (raw > limits.max_triangles)
    throw ImportError("has " + std::to_string(raw) + " triangles, the limit is " + std::to_string(limits.max_triangles));
  if (InstancedTriangles(ai, ai->mRootNode, 0, limits.max_triangles, 0) > limits.max_triangles)
    throw ImportError("has over " + std::to_string(limits.max_triangles) +
                      " triangles once its node instances are baked, the limit is " + std::to_string(limits.max_triangles));
  unsigned flags = aiProcess_Triangulate | aiProcess_JoinIdenticalVertices | aiProcess_GenSmoothNormals |
                   aiProcess_PreTransformVertices | aiProcess_SortByPType;
  if (stl) flags |= aiProcess_DropNormals;  // per-face normals: regenerate smooth ones
  ai = importer.ApplyPostProcessing(flags);
  if (!ai) throw ImportError(std::string("cannot post-process: ") + importer.GetErrorString());

  for (unsigned m = 0; m < ai->mNumMeshes; ++m) {
    const aiMesh* am = ai->mMeshes[m];
    if (!(am->mPrimitiveTypes & aiPrimitiveType_TRIANGLE) || am->mNumFaces == 0 || !am->mNormals) continue;
    Submesh part = ToSubmesh(am, collada && limits.collada_up_axis == ColladaUpAxis::kHonour);
    if (part.indices.empty()) continue;
    if (am->mMaterialIndex < ai->mNumMaterials)
      ReadMaterial(ai->mMaterials[am->mMaterialIndex], stl || ext == ".ply", part, out.warnings);
    out.mesh.submeshes.push_back(std::move(part));
  }
  if (out.mesh.triangles() == 0) throw ImportError("has no triangles");
  out.mesh.ComputeBounds();
  return out;
}

}  // namespace chaindyn::meshconv
