#include "io/obj_file.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "core/error.h"

namespace fs = std::filesystem;
using hairlod::InputError;
using hairlod::TriangleMesh;
using hairlod::Vec3;
using hairlod::io::readObjMesh;

namespace {

// Writes `text` to a scratch file and returns its path.
std::string objFile(const std::string& name, const std::string& text) {
  const fs::path dir = fs::path(HAIRLOD_TEST_TMP) / "obj_file";
  fs::create_directories(dir);
  const fs::path path = dir / name;
  std::ofstream(path, std::ios::binary) << text;
  return path.string();
}

// The message of the InputError that reading `path` throws ("" and a failure if none).
std::string readError(const std::string& path) {
  try {
    readObjMesh(path);
  } catch (const InputError& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "not an InputError: " << e.what();
    return "";
  }
  ADD_FAILURE() << "no error";
  return "";
}

// Checks that reading `text` fails with a message "PATH: WHERE: ..." .
void expectError(const std::string& name, const std::string& text, const std::string& where) {
  const std::string path = objFile(name, text);
  const std::string msg = readError(path);
  EXPECT_EQ(msg.rfind(path + ": " + where, 0), 0u) << msg;
}

const char* kQuad =
    "# unit quad in the z = 0 plane\n"
    "v 0 0 0\n"
    "v 2 0 0\n"
    "v 2 1 0\n"
    "v 0 1 0\n"
    "f 1 2 3 4\n";

}  // namespace

TEST(ObjFile, QuadBecomesTwoTriangles) {
  const TriangleMesh m = readObjMesh(objFile("quad.obj", kQuad));
  ASSERT_EQ(m.vertexCount(), 4);
  ASSERT_EQ(m.triangleCount(), 2);
  EXPECT_EQ(m.positions[2], Vec3(2, 1, 0));
  // the two triangles cover the quad once, counter-clockwise seen from +z
  float area = 0;
  for (const auto& t : m.triangles) {
    const Vec3 n =
        (m.positions[t[1]] - m.positions[t[0]]).cross(m.positions[t[2]] - m.positions[t[0]]);
    EXPECT_GT(n.z(), 0);
    area += 0.5f * n.norm();
  }
  EXPECT_FLOAT_EQ(area, 2.0f);
  ASSERT_EQ(m.normals.size(), 4u);
  for (const auto& n : m.normals) EXPECT_TRUE(n.isApprox(Vec3(0, 0, 1))) << n.transpose();
}

TEST(ObjFile, ShapesMergedAndNotWelded) {
  // two triangles in separate objects, sharing no vertex; texcoords and normals ignored
  const TriangleMesh m = readObjMesh(objFile("two.obj",
                                             "o a\n"
                                             "v 0 0 0\nv 1 0 0\nv 0 1 0\n"
                                             "vt 0 0\nvn 0 0 1\n"
                                             "f 1/1/1 2/1/1 3/1/1\n"
                                             "o b\n"
                                             "v 0 0 1\r\nv 0 1 1\r\nv 1 0 1\r\n"
                                             "f -3 -2 -1\r\n"));
  ASSERT_EQ(m.vertexCount(), 6);
  ASSERT_EQ(m.triangleCount(), 2);
  EXPECT_EQ(m.triangles[1], Eigen::Vector3i(3, 4, 5));
  EXPECT_TRUE(m.normals[0].isApprox(Vec3(0, 0, 1)));
  EXPECT_TRUE(m.normals[4].isApprox(Vec3(0, 0, -1)));
}

TEST(ObjFile, MissingFile) {
  const fs::path path = fs::path(HAIRLOD_TEST_TMP) / "obj_file" / "absent.obj";
  const std::string msg = readError(path.string());
  EXPECT_EQ(msg.rfind(path.string() + ": open: ", 0), 0u) << msg;
}

TEST(ObjFile, EmptyFileHasNoVertices) {
  expectError("empty.obj", "", "vertices: ");
}

TEST(ObjFile, GarbageText) {
  expectError("garbage.obj", "this is not\n\x01\x02\x03 an OBJ file at all\n", "vertices: ");
}

TEST(ObjFile, VerticesButNoFaces) {
  expectError("no_faces.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n", "faces: ");
}

TEST(ObjFile, FaceIndexBeyondVertices) {
  expectError("oob_tri.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n", "line 4: ");
  // tinyobjloader silently drops such a quad; the reader must not
  expectError("oob_quad.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 3 9\n", "line 5: ");
  // negative indices count back from the vertices read so far
  expectError("oob_neg.obj", "v 0 0 0\nv 1 0 0\nf -1 -2 -3\nv 0 1 0\n", "line 3: ");
}

TEST(ObjFile, ZeroFaceIndexReportedByTinyobj) {
  expectError("zero.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n", "line 4: ");
}

TEST(ObjFile, NonFiniteCoordinates) {
  expectError("nan.obj", "v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "line 1: ");
  expectError("inf.obj", "v 0 0 0\nv 1 1e999 0\nv 0 1 0\nf 1 2 3\n", "line 2: ");
  expectError("word.obj", "v 0 0 0\nv 1 0 0\nv 0 one 0\nf 1 2 3\n", "line 3: ");
  expectError("short.obj", "v 0 0 0\nv 1 0\nv 0 1 0\nf 1 2 3\n", "line 2: ");
}
