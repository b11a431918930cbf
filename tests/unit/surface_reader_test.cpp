// Surface files read back from tiny files written here: STL (ascii and
// binary) and OBJ through Assimp, VTP (ascii and appended raw) through the
// VTK XML reader, and the errors that name the file.
#include <gtest/gtest.h>

#include <cstring>
#include <fstream>

#include "test_util.hpp"
#include "tetvr/surface_mesh.hpp"

using namespace tetvr;

namespace {

std::string write(const std::string& name, const std::string& bytes) {
  const std::string path = test::outputPath(name);
  std::ofstream(path, std::ios::binary) << bytes;
  return path;
}

// The triangles' corners, as (x, y, z) in order.
std::vector<std::array<float, 9>> corners(const SurfaceMesh& s) {
  std::vector<std::array<float, 9>> out;
  for (size_t t = 0; t < s.triangleCount(); ++t) {
    std::array<float, 9> c;
    for (int k = 0; k < 3; ++k)
      for (int j = 0; j < 3; ++j) c[size_t(3 * k + j)] = s.points[3 * s.triangles[3 * t + size_t(k)] + size_t(j)];
    out.push_back(c);
  }
  return out;
}

std::string expectInputError(const std::string& path) {
  try {
    readSurface(path);
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    return e.what();
  }
  ADD_FAILURE() << path << " read without an error";
  return "";
}

}  // namespace

TEST(SurfaceReader, AsciiAndBinaryStl) {
  const std::string ascii = write("surface_ascii.stl",
                                  "solid t\n facet normal 0 0 1\n  outer loop\n   vertex 0 0 0\n   vertex 1 0 0\n"
                                  "   vertex 0 1 0\n  endloop\n endfacet\n facet normal 0 0 1\n  outer loop\n"
                                  "   vertex 1 0 0\n   vertex 1 1 0.5\n   vertex 0 1 0\n  endloop\n endfacet\nendsolid t\n");
  const SurfaceMesh a = readSurface(ascii);
  ASSERT_EQ(a.triangleCount(), 2u);
  EXPECT_EQ(corners(a)[1], (std::array<float, 9>{1, 0, 0, 1, 1, 0.5f, 0, 1, 0}));
  EXPECT_EQ(a.source, ascii);
  // Binary: 80-byte header, a count, 50 bytes per facet.
  std::string bin(80, '\0');
  const uint32_t n = 1;
  bin.append(reinterpret_cast<const char*>(&n), 4);
  const float f[12] = {0, 0, 1, 2, 0, 0, 0, 3, 0, 0, 0, 4};
  bin.append(reinterpret_cast<const char*>(f), sizeof f);
  bin.append(2, '\0');
  const SurfaceMesh b = readSurface(write("surface_binary.stl", bin));
  ASSERT_EQ(b.triangleCount(), 1u);
  EXPECT_EQ(corners(b)[0], (std::array<float, 9>{2, 0, 0, 0, 3, 0, 0, 0, 4}));
}

TEST(SurfaceReader, ObjPolygonsAreTriangulated) {
  const std::string path = write("surface_quad.obj",
                                 "# a unit square and a triangle\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 2\n"
                                 "f 1 2 3 4\nf 1 2 5\n");
  const SurfaceMesh s = readSurface(path);
  ASSERT_EQ(s.triangleCount(), 3u);
  double area = 0;
  for (size_t t = 0; t < 3; ++t) {
    const uint32_t* v = &s.triangles[3 * t];
    area += 0.5 * length(cross(s.point(v[1]) - s.point(v[0]), s.point(v[2]) - s.point(v[0])));
  }
  EXPECT_NEAR(area, 1.0 + 1.0, 1e-6);
}

TEST(SurfaceReader, VtpAsciiAndAppendedRaw) {
  const std::string ascii = write("surface_ascii.vtp", R"(<?xml version="1.0"?>
<VTKFile type="PolyData" version="0.1" byte_order="LittleEndian">
 <PolyData>
  <Piece NumberOfPoints="5" NumberOfVerts="0" NumberOfLines="0" NumberOfStrips="0" NumberOfPolys="2">
   <PointData>
    <DataArray type="Float32" Name="Normals" NumberOfComponents="3" format="ascii">0 0 1 0 0 1 0 0 1 0 0 1 1 0 0</DataArray>
   </PointData>
   <Points><DataArray type="Float32" NumberOfComponents="3" format="ascii">0 0 0 1 0 0 1 1 0 0 1 0 0 0 3</DataArray></Points>
   <Polys>
    <DataArray type="Int32" Name="connectivity" format="ascii">0 1 2 3 0 1 4</DataArray>
    <DataArray type="Int32" Name="offsets" format="ascii">4 7</DataArray>
   </Polys>
  </Piece>
 </PolyData>
</VTKFile>
)");
  const SurfaceMesh a = readSurface(ascii);
  ASSERT_EQ(a.triangleCount(), 3u);  // the quad as a fan of two, the triangle
  EXPECT_EQ(corners(a)[1], (std::array<float, 9>{0, 0, 0, 1, 1, 0, 0, 1, 0}));
  EXPECT_EQ(corners(a)[2], (std::array<float, 9>{0, 0, 0, 1, 0, 0, 0, 0, 3}));
  ASSERT_EQ(a.normals.size(), 15u);
  EXPECT_EQ(a.normals[12], 1.0f);
  // Appended raw: UInt32 byte counts before each array.
  std::string data;
  auto block = [&](const void* p, uint32_t bytes) {
    data.append(reinterpret_cast<const char*>(&bytes), 4);
    data.append(static_cast<const char*>(p), bytes);
  };
  const double pts[9] = {0, 0, 0, 4, 0, 0, 0, 5, 0};
  const int64_t conn[3] = {0, 1, 2}, offs[1] = {3};
  block(pts, sizeof pts);
  const size_t o1 = data.size();
  block(conn, sizeof conn);
  const size_t o2 = data.size();
  block(offs, sizeof offs);
  const std::string head = R"(<?xml version="1.0"?>
<VTKFile type="PolyData" version="1.0" byte_order="LittleEndian" header_type="UInt32">
 <PolyData><Piece NumberOfPoints="3" NumberOfPolys="1">
  <Points><DataArray type="Float64" NumberOfComponents="3" format="appended" offset="0"/></Points>
  <Polys>
   <DataArray type="Int64" Name="connectivity" format="appended" offset=")" + std::to_string(o1) + R"("/>
   <DataArray type="Int64" Name="offsets" format="appended" offset=")" + std::to_string(o2) + R"("/>
  </Polys>
 </Piece></PolyData>
 <AppendedData encoding="raw">_)";
  const SurfaceMesh b = readSurface(write("surface_raw.vtp", head + data + "\n </AppendedData>\n</VTKFile>\n"));
  ASSERT_EQ(b.triangleCount(), 1u);
  EXPECT_EQ(corners(b)[0], (std::array<float, 9>{0, 0, 0, 4, 0, 0, 0, 5, 0}));
}

TEST(SurfaceReader, BadFilesAreInputErrorsNamingTheFile) {
  expectInputError(test::outputPath("surface_missing.stl"));
  expectInputError(write("surface_garbage.stl", "solid x\n facet normal 0 0 1\n outer loop\n vertex 0 0\n"));
  expectInputError(write("surface_garbage.obj", "f 1 2 3\n"));
  expectInputError(write("surface_empty.obj", "# nothing\n"));
  const std::string ext = expectInputError(write("surface_unknown.ply", "ply\n"));
  EXPECT_NE(ext.find(".ply"), std::string::npos);
  expectInputError(write("surface_grid.vtp", R"(<?xml version="1.0"?><VTKFile type="UnstructuredGrid"><UnstructuredGrid/></VTKFile>)"));
  // A polygon naming a point that is not there.
  expectInputError(write("surface_badindex.vtp", R"(<?xml version="1.0"?>
<VTKFile type="PolyData" byte_order="LittleEndian"><PolyData><Piece NumberOfPoints="3" NumberOfPolys="1">
<Points><DataArray type="Float32" NumberOfComponents="3" format="ascii">0 0 0 1 0 0 0 1 0</DataArray></Points>
<Polys><DataArray type="Int32" Name="connectivity" format="ascii">0 1 7</DataArray>
<DataArray type="Int32" Name="offsets" format="ascii">3</DataArray></Polys></Piece></PolyData></VTKFile>)"));
  // Strips are refused with the way out.
  const std::string strips = expectInputError(write("surface_strips.vtp", R"(<?xml version="1.0"?>
<VTKFile type="PolyData"><PolyData><Piece NumberOfPoints="0" NumberOfStrips="1" NumberOfPolys="0"/></PolyData></VTKFile>)"));
  EXPECT_NE(strips.find("strips"), std::string::npos);
}
