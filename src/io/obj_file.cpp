#include "io/obj_file.h"

#include <tiny_obj_loader.h>

#include <charconv>
#include <cmath>
#include <cstddef>
#include <string_view>

#include "core/error.h"
#include "io/atomic_file.h"

namespace hairlod::io {

namespace {

constexpr std::size_t kMaxVertices = 10'000'000;

std::string lineAt(std::size_t n) {
  return "line " + std::to_string(n);
}

bool isBlank(char c) {
  return c == ' ' || c == '\t';
}

// Calls f(line_number, line) for each line, split at "\n", "\r\n" or "\r" as tinyobjloader
// does, with leading blanks removed. Stops early when f returns false.
template <class F>
void forEachLine(std::string_view text, F&& f) {
  std::size_t number = 0;
  std::size_t at = 0;
  while (at < text.size()) {
    const std::size_t end = std::min(text.find_first_of("\r\n", at), text.size());
    std::string_view line = text.substr(at, end - at);
    at = end + 1;
    if (end < text.size() && text[end] == '\r' && at < text.size() && text[at] == '\n') ++at;
    ++number;
    while (!line.empty() && isBlank(line.front())) line.remove_prefix(1);
    if (!f(number, line)) return;
  }
}

// Splits off the next blank-separated token of `rest`.
std::string_view nextToken(std::string_view& rest) {
  while (!rest.empty() && isBlank(rest.front())) rest.remove_prefix(1);
  std::size_t n = 0;
  while (n < rest.size() && !isBlank(rest[n])) ++n;
  const std::string_view token = rest.substr(0, n);
  rest.remove_prefix(n);
  return token;
}

// Whether `line` is a statement of the one-letter keyword `key` ("v", "f").
bool isStatement(std::string_view line, char key) {
  return line.size() >= 2 && line[0] == key && isBlank(line[1]);
}

template <class T>
bool parseNumber(std::string_view token, T& value) {
  if (!token.empty() && token.front() == '+') token.remove_prefix(1);
  const auto [end, ec] = std::from_chars(token.data(), token.data() + token.size(), value);
  return ec == std::errc() && end == token.data() + token.size();
}

// Checks what tinyobjloader lets through silently: vertex coordinates that are not numbers
// (it reads "nan" or "abc" as 0), too many vertices, and face indices outside the vertex
// list (it only warns, and drops such quads). Returns the vertex count.
std::size_t scanObj(std::string_view text, const std::string& path) {
  // vertices: three finite numbers each
  std::size_t nvert = 0;
  forEachLine(text, [&](std::size_t number, std::string_view line) {
    if (!isStatement(line, 'v')) return true;
    if (++nvert > kMaxVertices)
      throw InputError(path, lineAt(number),
                       "at most " + std::to_string(kMaxVertices) + " vertices");
    std::string_view rest = line.substr(1);
    static constexpr const char* kAxis[3] = {"x", "y", "z"};
    for (const char* axis : kAxis) {
      const std::string_view token = nextToken(rest);
      float value = 0;
      if (token.empty())
        throw InputError(path, lineAt(number),
                         "a vertex \"v x y z\", missing " + std::string(axis));
      if (!parseNumber(token, value) || !std::isfinite(value))
        throw InputError(path, lineAt(number),
                         "a finite number for vertex " + std::string(axis) + ", found \"" +
                             std::string(token) + "\"");
    }
    return true;
  });

  // faces: positive indices count from the first vertex of the file, negative ones back
  // from the last vertex read so far
  std::size_t seen = 0;
  forEachLine(text, [&](std::size_t number, std::string_view line) {
    if (isStatement(line, 'v')) ++seen;
    if (!isStatement(line, 'f')) return true;
    std::string_view rest = line.substr(1);
    for (std::string_view token = nextToken(rest); !token.empty(); token = nextToken(rest)) {
      long long index = 0;
      if (!parseNumber(token.substr(0, token.find('/')), index) || index == 0)
        continue;  // tinyobjloader reports malformed and zero indices itself
      const bool inside = index > 0 ? static_cast<unsigned long long>(index) <= nvert
                                    : static_cast<unsigned long long>(-index) <= seen;
      if (!inside)
        throw InputError(path, lineAt(number),
                         "vertex index " + std::to_string(index) + " within the " +
                             std::to_string(index > 0 ? nvert : seen) + " vertices" +
                             (index > 0 ? " of the file" : " read so far"));
    }
    return true;
  });
  return nvert;
}

// The first non-empty line of a tinyobjloader message, and the "line N" it names, if any.
void throwParseError(const std::string& path, const std::string& message) {
  std::string_view first = message;
  while (!first.empty() && (first.front() == '\n' || first.front() == '\r')) first.remove_prefix(1);
  first = first.substr(0, first.find_first_of("\r\n"));
  std::string where = "parse";
  const std::size_t at = first.find("line ");
  if (at != std::string_view::npos) {
    std::size_t n = at + 5;
    while (n < first.size() && first[n] >= '0' && first[n] <= '9') ++n;
    if (n > at + 5) where = std::string(first.substr(at, n - at));
  }
  throw InputError(path, where,
                   "a valid OBJ file (tinyobjloader: " +
                       std::string(first.empty() ? "unknown error" : first) + ")");
}

}  // namespace

TriangleMesh readObjMesh(const std::string& path) {
  const std::string text = readFile(path);
  const std::size_t nvert = scanObj(text, path);

  // parse; materials are not needed, and warnings (missing .mtl, ...) are not errors
  tinyobj::ObjReaderConfig config;
  config.triangulate = true;
  config.vertex_color = false;
  tinyobj::ObjReader reader;
  if (!reader.ParseFromString(text, "", config)) throwParseError(path, reader.Error());
  const tinyobj::attrib_t& attrib = reader.GetAttrib();

  // positions
  TriangleMesh mesh;
  const std::size_t nv = attrib.vertices.size() / 3;
  if (nv == 0) throw InputError(path, "vertices", "at least one vertex (\"v x y z\" line)");
  if (nv != nvert)
    throw InputError(path, "vertices",
                     std::to_string(nvert) + " vertices as the file lists, tinyobjloader read " +
                         std::to_string(nv));
  mesh.positions.resize(nv);
  for (std::size_t i = 0; i < nv; ++i) {
    const Vec3 p(attrib.vertices[3 * i], attrib.vertices[3 * i + 1], attrib.vertices[3 * i + 2]);
    if (!p.allFinite())
      throw InputError(path, "vertex " + std::to_string(i + 1), "finite coordinates");
    mesh.positions[i] = p;
  }

  // triangles of all shapes, by position index (nothing welded, nothing split)
  const int nvi = static_cast<int>(nv);
  for (const auto& shape : reader.GetShapes()) {
    const auto& idx = shape.mesh.indices;
    std::size_t at = 0;
    for (const unsigned char count : shape.mesh.num_face_vertices) {
      const std::size_t first = at;
      at += count;
      if (at > idx.size())
        throw InputError(path, "shape " + shape.name, "face index list as long as its faces");
      for (std::size_t k = first; k < at; ++k) {
        const int v = idx[k].vertex_index;
        if (v < 0 || v >= nvi)
          throw InputError(path, "shape " + shape.name,
                           "vertex index " + std::to_string(v + 1) + " within the " +
                               std::to_string(nv) + " vertices");
      }
      // tinyobjloader already triangulated; fan anything it left larger
      for (std::size_t k = first + 2; k < at; ++k)
        mesh.triangles.emplace_back(idx[first].vertex_index, idx[k - 1].vertex_index,
                                    idx[k].vertex_index);
    }
  }
  if (mesh.triangles.empty()) throw InputError(path, "faces", "at least one face (\"f\" line)");

  mesh.computeNormals();
  return mesh;
}

}  // namespace hairlod::io
