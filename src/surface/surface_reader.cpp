// Surface files: .vtp through the project's VTK XML reader (mesh/vtu_reader:
// its PolyData mode), .stl and .obj through Assimp (Debian's libassimp). Each
// file is read through the input guard (io/input_file.hpp) and every error
// names it.
#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <algorithm>
#include <cctype>

#include "io/input_file.hpp"
#include "surface/vtp_polys.hpp"
#include "tetvr/surface_mesh.hpp"

namespace tetvr {
namespace {

std::string lowerExtension(const std::string& path) {
  const auto dot = path.find_last_of('.');
  const auto slash = path.find_last_of('/');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return "";
  std::string e = path.substr(dot + 1);
  for (char& c : e) c = char(std::tolower(static_cast<unsigned char>(c)));
  return e;
}

SurfaceMesh readWithAssimp(const std::string& path, const std::string& ext) {
  const std::string bytes = io::readInputFile(path, "surface file");
  if (bytes.empty()) throw InputError(path + ": empty file");
  Assimp::Importer importer;
  // Triangulated, with the node transforms applied; points are not merged
  // (an STL's corners come per triangle: they are merged below, exactly).
  const aiScene* scene = importer.ReadFileFromMemory(
      bytes.data(), bytes.size(), aiProcess_Triangulate | aiProcess_PreTransformVertices | aiProcess_SortByPType,
      ext.c_str());
  if (!scene || (scene->mFlags & AI_SCENE_FLAGS_INCOMPLETE))
    throw InputError(path + ": not a readable " + ext + " file (" + importer.GetErrorString() + ")");
  SurfaceMesh s;
  s.source = path;
  bool normals = true;
  for (unsigned i = 0; i < scene->mNumMeshes; ++i) normals = normals && scene->mMeshes[i]->HasNormals();
  for (unsigned i = 0; i < scene->mNumMeshes; ++i) {
    const aiMesh* m = scene->mMeshes[i];
    const uint32_t base = uint32_t(s.pointCount());
    for (unsigned k = 0; k < m->mNumVertices; ++k) {
      s.points.insert(s.points.end(), {m->mVertices[k].x, m->mVertices[k].y, m->mVertices[k].z});
      if (normals) s.normals.insert(s.normals.end(), {m->mNormals[k].x, m->mNormals[k].y, m->mNormals[k].z});
    }
    for (unsigned f = 0; f < m->mNumFaces; ++f) {
      const aiFace& face = m->mFaces[f];
      if (face.mNumIndices != 3) continue;  // points and lines
      for (int k = 0; k < 3; ++k) s.triangles.push_back(base + face.mIndices[k]);
    }
  }
  // An STL's facet normals are per face: shading uses the faces' own then.
  if (ext == "stl") s.normals.clear();
  return s;
}

}  // namespace

SurfaceMesh readSurface(const std::string& path) {
  const std::string ext = lowerExtension(path);
  SurfaceMesh s;
  if (ext == "vtp") {
    s = surface::readVtpPolygons(path);
  } else if (ext == "stl" || ext == "obj") {
    s = readWithAssimp(path, ext);
  } else {
    io::checkInputFile(path, "surface file");
    throw InputError(path + ": unknown surface file type '." + ext + "' (expected .vtp, .stl or .obj)");
  }
  s.source = path;
  s.validate();
  if (s.triangleCount() == 0) throw InputError(path + ": holds no triangles");
  return s;
}

}  // namespace tetvr
