#include "io/scene_json.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <initializer_list>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include "core/error.h"
#include "io/atomic_file.h"

namespace hairlod::io {
namespace {

// ordered_json keeps the file's key order, so the first unknown key reported is the
// first in the file and sceneToJson writes fields in the order of scene.h.
using Json = nlohmann::ordered_json;

// ---------------------------------------------------------------------------------------
// formatting of values in messages

std::string numberText(double v) {
  return fmt::format("{}", v);
}
/// A float (a value already read into a SceneDesc) as its shortest decimal: 0.003, not
/// 0.003000000026077032.
std::string numberText(float v) {
  return fmt::format("{}", v);
}

/// A short description of a JSON value for "got ..." in a message.
std::string describe(const Json& v) {
  switch (v.type()) {
    case Json::value_t::null:
      return "null";
    case Json::value_t::boolean:
      return v.get<bool>() ? "true" : "false";
    case Json::value_t::number_integer:
      return std::to_string(v.get<std::int64_t>());
    case Json::value_t::number_unsigned:
      return std::to_string(v.get<std::uint64_t>());
    case Json::value_t::number_float:
      return numberText(v.get<double>());
    case Json::value_t::string: {
      std::string s = v.dump(-1, ' ', true);  // quoted, escaped, ASCII only
      if (s.size() > 42) s = s.substr(0, 40) + "...\"";
      return s;
    }
    case Json::value_t::array:
      if (v.empty()) return "an empty array";
      return fmt::format("an array of {} value{}", v.size(), v.size() == 1 ? "" : "s");
    case Json::value_t::object:
      return "an object";
    default:
      return "an unsupported value";
  }
}

/// A closed (or open at either end) interval with its unit, as written in messages and the
/// docs.
struct Range {
  double lo;
  double hi;
  const char* unit = "";
  bool lo_open = false;
  bool hi_open = false;

  bool contains(double v) const {
    return std::isfinite(v) && (lo_open ? v > lo : v >= lo) && (hi_open ? v < hi : v <= hi);
  }
  std::string text() const {
    std::string s = fmt::format("{}{}, {}{}", lo_open ? '(' : '[', numberText(lo), numberText(hi),
                                hi_open ? ')' : ']');
    if (*unit) s += fmt::format(" {}", unit);
    return s;
  }
};

// ---------------------------------------------------------------------------------------
// float output: the shortest decimal that reads back as the same float

Json floatJson(float f) {
  std::array<char, 32> buf{};
  const auto end = std::to_chars(buf.data(), buf.data() + buf.size(), f).ptr;
  double d = 0.0;
  std::from_chars(buf.data(), end, d);
  return d;
}

Json vec3Json(const Vec3& v) {
  return Json::array({floatJson(v.x()), floatJson(v.y()), floatJson(v.z())});
}

// ---------------------------------------------------------------------------------------
// parsing with field paths: a SAX handler that builds the DOM and tracks where it is, so
// that a number overflow (1e999) is reported at its field rather than as a bare exception

class PathTrackingSax {
 public:
  explicit PathTrackingSax(Json& root) : dom_(root, false) {}

  bool null() {
    element();
    return dom_.null();
  }
  bool boolean(bool b) {
    element();
    return dom_.boolean(b);
  }
  bool number_integer(Json::number_integer_t v) {
    element();
    return dom_.number_integer(v);
  }
  bool number_unsigned(Json::number_unsigned_t v) {
    element();
    return dom_.number_unsigned(v);
  }
  bool number_float(Json::number_float_t v, const Json::string_t& s) {
    element();
    return dom_.number_float(v, s);
  }
  bool string(Json::string_t& s) {
    element();
    return dom_.string(s);
  }
  bool binary(Json::binary_t& b) {
    element();
    return dom_.binary(b);
  }
  bool start_object(std::size_t n) {
    element();
    frames_.push_back({false, {}, -1});
    return dom_.start_object(n);
  }
  bool key(Json::string_t& k) {
    frames_.back().key = k;
    return dom_.key(k);
  }
  bool end_object() {
    frames_.pop_back();
    return dom_.end_object();
  }
  bool start_array(std::size_t n) {
    element();
    frames_.push_back({true, {}, -1});
    return dom_.start_array(n);
  }
  bool end_array() {
    frames_.pop_back();
    return dom_.end_array();
  }
  template <class Exception>
  bool parse_error(std::size_t position, const std::string& token, const Exception& ex) {
    error_position = position;
    error_token = token;
    error_what = ex.what();
    error_id = ex.id;
    if constexpr (std::is_same_v<Exception, Json::parse_error>) error_position = ex.byte;
    error_path = currentPath();
    return false;
  }

  std::size_t error_position = 0;
  std::string error_token;
  std::string error_what;
  std::string error_path;
  int error_id = 0;

 private:
  struct Frame {
    bool is_array;
    std::string key;
    long index;
  };

  // a value or a nested container begins: the next element of an enclosing array
  void element() {
    if (!frames_.empty() && frames_.back().is_array) ++frames_.back().index;
  }

  // the path of the value being read when an error occurs (its element() has not run)
  std::string currentPath() const {
    std::string p;
    for (std::size_t i = 0; i < frames_.size(); ++i) {
      const Frame& f = frames_[i];
      const bool last = i + 1 == frames_.size();
      if (f.is_array) {
        p += fmt::format("[{}]", f.index + (last ? 1 : 0));
      } else {
        if (!p.empty()) p += '.';
        p += f.key;
      }
    }
    return p.empty() ? "top level" : p;
  }

  nlohmann::detail::json_sax_dom_parser<Json> dom_;
  std::vector<Frame> frames_;
};

/// Strips nlohmann's "[json.exception.parse_error.101] parse error at line 1, column 2: "
/// prefix to "<reason> (line 1, column 2)".
std::string shortReason(std::string what) {
  if (const auto b = what.find("] ");
      what.starts_with("[json.exception.") && b != std::string::npos)
    what.erase(0, b + 2);
  constexpr std::string_view kAt = "parse error at ";
  if (what.starts_with(kAt)) {
    const auto colon = what.find(": ");
    if (colon != std::string::npos) {
      const std::string where = what.substr(kAt.size(), colon - kAt.size());
      what = what.substr(colon + 2) + " (" + where + ")";
    }
  }
  return what;
}

Json parseJson(const std::string& text, const std::string& file) {
  Json root;
  PathTrackingSax sax(root);
  if (Json::sax_parse(text, &sax)) return root;
  if (sax.error_id == 406) {  // number overflow: a literal beyond the range of a double
    std::string token = sax.error_token;
    if (token.size() > 40) token = token.substr(0, 40) + "...";
    throw InputError(
        file, sax.error_path,
        fmt::format("expected a finite number, got {} (beyond the range of a double)", token));
  }
  throw InputError(file, fmt::format("byte {}", sax.error_position),
                   "invalid JSON: " + shortReason(sax.error_what));
}

// ---------------------------------------------------------------------------------------
// validated reads

class Reader {
 public:
  explicit Reader(std::string file) : file_(std::move(file)) {}

  [[noreturn]] void fail(const std::string& where, const std::string& what) const {
    throw InputError(file_, where, what);
  }

  double number(const Json& v, const std::string& path, const Range& r) const {
    const double d = v.is_number() ? v.get<double>() : 0.0;
    if (!v.is_number() || !r.contains(d))
      fail(path, fmt::format("expected a number in {}, got {}", r.text(), describe(v)));
    return d;
  }

  /// `what` names the kind of integer in the message ("an integer", "an even integer").
  long long integer(const Json& v, const std::string& path, long long lo, long long hi,
                    const char* what = "an integer") const {
    const auto bad = [&] {
      fail(path, fmt::format("expected {} in [{}, {}], got {}", what, lo, hi, describe(v)));
    };
    if (v.is_number_unsigned()) {
      const std::uint64_t u = v.get<std::uint64_t>();
      if (u > static_cast<std::uint64_t>(hi) || static_cast<long long>(u) < lo) bad();
      return static_cast<long long>(u);
    }
    if (v.is_number_integer()) {
      const std::int64_t i = v.get<std::int64_t>();
      if (i < lo || i > hi) bad();
      return i;
    }
    if (v.is_number_float()) {
      const double d = v.get<double>();
      if (!std::isfinite(d) || d != std::floor(d) || d < static_cast<double>(lo) ||
          d > static_cast<double>(hi))
        bad();
      return static_cast<long long>(d);
    }
    bad();
    return 0;
  }

  Vec3 vec3(const Json& v, const std::string& path, const Range& r) const {
    bool ok = v.is_array() && v.size() == 3;
    for (std::size_t i = 0; ok && i < 3; ++i) ok = v[i].is_number();
    if (!ok)
      fail(path,
           fmt::format("expected an array of 3 numbers in {}, got {}", r.text(), describe(v)));
    Vec3 out;
    for (int i = 0; i < 3; ++i)
      out[i] = static_cast<float>(
          number(v[static_cast<std::size_t>(i)], fmt::format("{}[{}]", path, i), r));
    return out;
  }

 private:
  std::string file_;
};

/// One JSON object being read: each read names a field (so the set of known fields is
/// exactly the set of fields read), and finish() rejects any key that was not read.
/// An absent object (json == nullptr) reads as all defaults.
class Obj {
 public:
  Obj(const Reader& reader, const Json* json, std::string path)
      : reader_(&reader), json_(json), path_(std::move(path)) {
    if (json_ && !json_->is_object())
      reader_->fail(path_.empty() ? "top level" : path_,
                    fmt::format("expected an object, got {}", describe(*json_)));
  }

  const Reader& reader() const { return *reader_; }
  std::string pathOf(std::string_view key) const {
    return path_.empty() ? std::string(key) : fmt::format("{}.{}", path_, key);
  }
  [[noreturn]] void fail(std::string_view key, const std::string& what) const {
    reader_->fail(pathOf(key), what);
  }

  /// The value of `key`, nullptr when absent; registers the key as known.
  const Json* get(const char* key) {
    known_.push_back(key);
    if (!json_) return nullptr;
    const auto it = json_->find(key);
    return it == json_->end() ? nullptr : &*it;
  }

  Obj child(const char* key) { return Obj(*reader_, get(key), pathOf(key)); }

  bool number(const char* key, float& out, const Range& r) {
    const Json* v = get(key);
    if (v) out = static_cast<float>(reader_->number(*v, pathOf(key), r));
    return v != nullptr;
  }

  bool integer(const char* key, int& out, int lo, int hi) {
    const Json* v = get(key);
    if (v) out = static_cast<int>(reader_->integer(*v, pathOf(key), lo, hi));
    return v != nullptr;
  }

  /// An even integer in [lo, hi] (lo and hi even), e.g. an image size for ffmpeg.
  bool evenInteger(const char* key, int& out, int lo, int hi) {
    const Json* v = get(key);
    if (!v) return false;
    constexpr const char* kWhat = "an even integer";
    const long long i = reader_->integer(*v, pathOf(key), lo, hi, kWhat);
    if (i % 2 != 0)
      fail(key, fmt::format("expected {} in [{}, {}], got {}", kWhat, lo, hi, describe(*v)));
    out = static_cast<int>(i);
    return true;
  }

  bool u32(const char* key, std::uint32_t& out) {
    const Json* v = get(key);
    if (v) out = static_cast<std::uint32_t>(reader_->integer(*v, pathOf(key), 0, 4294967295LL));
    return v != nullptr;
  }

  bool text(const char* key, std::string& out) {
    const Json* v = get(key);
    if (v && !v->is_string()) fail(key, fmt::format("expected a string, got {}", describe(*v)));
    if (v) out = v->get<std::string>();
    return v != nullptr;
  }

  bool flag(const char* key, bool& out) {
    const Json* v = get(key);
    if (v && !v->is_boolean())
      fail(key, fmt::format("expected true or false, got {}", describe(*v)));
    if (v) out = v->get<bool>();
    return v != nullptr;
  }

  bool vec3(const char* key, Vec3& out, const Range& r) {
    const Json* v = get(key);
    if (v) out = reader_->vec3(*v, pathOf(key), r);
    return v != nullptr;
  }

  /// A string that must be one of `names`; returns its index through `out`.
  bool choice(const char* key, int& out, std::initializer_list<const char*> names) {
    const Json* v = get(key);
    if (!v) return false;
    int i = 0;
    if (v->is_string()) {
      for (const char* n : names) {
        if (v->get<std::string>() == n) {
          out = i;
          return true;
        }
        ++i;
      }
    }
    fail(key, fmt::format("expected one of: {}; got {}", fmt::join(names, ", "), describe(*v)));
  }

  /// An array (of objects, read by the caller); nullptr when absent.
  const Json* array(const char* key) {
    const Json* v = get(key);
    if (v && !v->is_array())
      fail(key, fmt::format("expected an array of objects, got {}", describe(*v)));
    return v;
  }

  void finish() const {
    if (!json_) return;
    for (const auto& [key, value] : json_->items()) {
      bool found = false;
      for (const char* k : known_) found = found || key == k;
      if (!found)
        reader_->fail(pathOf(key),
                      fmt::format("unknown field; expected one of: {}", fmt::join(known_, ", ")));
    }
  }

 private:
  const Reader* reader_;
  const Json* json_;
  std::string path_;
  std::vector<const char*> known_;
};

const char* defaultNote(bool given) {
  return given ? "" : " (the default)";
}

std::string vec3Text(const Vec3& v) {
  return fmt::format("[{}, {}, {}]", numberText(v.x()), numberText(v.y()), numberText(v.z()));
}

// ---------------------------------------------------------------------------------------
// the sections of a scene, in the order of scene.h

// body.mesh naming the built-in body (style::kBuiltInShoulders; io does not depend on style)
constexpr const char* kBuiltInBody = "shoulders";

// units as written in messages (ASCII)
constexpr const char* kM = "m";
constexpr const char* kDeg = "degrees";

void readStyle(Obj o, StyleDesc& s) {
  int kind = static_cast<int>(s.kind);
  if (o.choice("kind", kind, {"straight", "wavy", "curly"})) s.kind = static_cast<StyleKind>(kind);
  o.number("length", s.length, {0.005, 3, kM});
  o.number("length_variation", s.length_variation, {0, 0.9});
  o.number("angle_deg", s.angle_deg, {0, 90, kDeg});
  o.number("period", s.period, {0.005, 1, kM});
  o.number("variation", s.variation, {-0.9, 3});
  o.number("lift_deg", s.lift_deg, {-30, 90, kDeg});
  o.number("droop", s.droop, {0, 4});
  o.number("layer_gap", s.layer_gap, {0, 0.05, kM});
  o.number("jitter_deg", s.jitter_deg, {0, 45, kDeg});
  o.number("smoothness", s.smoothness, {0.002, 0.5, kM});
  o.finish();
}

void readHead(Obj o, HeadDesc& h) {
  o.text("mesh", h.mesh);
  o.number("scale", h.scale, {1e-4, 1e4});
  o.vec3("offset", h.offset, {-100, 100, kM});
  const bool flag_given = o.flag("has_ellipsoid", h.has_ellipsoid);
  const bool center_given = o.vec3("ellipsoid_center", h.ellipsoid_center, {-10, 10, kM});
  const bool radii_given = o.vec3("ellipsoid_radii", h.ellipsoid_radii, {0, 10, kM});
  o.number("hairline_front_deg", h.hairline_front_deg, {0, 180, kDeg});
  o.number("hairline_side_deg", h.hairline_side_deg, {0, 180, kDeg});
  o.number("hairline_back_deg", h.hairline_back_deg, {0, 180, kDeg});
  o.number("part_elevation_deg", h.part_elevation_deg, {-90, 90, kDeg});
  o.finish();

  // an ellipsoid field given implies an ellipsoid, unless has_ellipsoid says otherwise
  if (!flag_given && (center_given || radii_given)) h.has_ellipsoid = true;
  if (!h.has_ellipsoid) return;
  const Range radius{0, 10, kM, true};
  if (!radii_given)
    o.fail("ellipsoid_radii", fmt::format("expected an array of 3 numbers in {} (required when "
                                          "the head has a collision ellipsoid)",
                                          radius.text()));
  for (int i = 0; i < 3; ++i)
    if (!radius.contains(h.ellipsoid_radii[i]))
      o.fail(fmt::format("ellipsoid_radii[{}]", i),
             fmt::format("expected a number in {}, got {}", radius.text(),
                         numberText(h.ellipsoid_radii[i])));
}

void readBody(Obj o, BodyDesc& b) {
  o.text("mesh", b.mesh);
  o.number("scale", b.scale, {1e-4, 1e4});
  o.vec3("offset", b.offset, {-100, 100, kM});
  o.finish();
}

void readHair(Obj o, HairDesc& h) {
  o.text("file", h.file);
  o.number("file_scale", h.file_scale, {1e-4, 1e4});
  o.vec3("file_rotation_deg", h.file_rotation_deg, {-3600, 3600, kDeg});
  o.vec3("file_offset", h.file_offset, {-100, 100, kM});
  int file_nodes = static_cast<int>(h.file_nodes);
  if (o.choice("file_nodes", file_nodes, {"detail", "style"}))
    h.file_nodes = static_cast<HairDesc::FileNodes>(file_nodes);
  o.integer("strands", h.strands, 1, 2000000);
  const bool strips_given = o.integer("strips", h.strips, 1, 100000);
  const bool cps_given = o.integer("clusters_per_strip", h.clusters_per_strip, 1, 16);
  if (h.strips > h.strands)
    o.fail("strips", fmt::format("expected at most hair.strands ({}), got {}{}", h.strands,
                                 h.strips, defaultNote(strips_given)));
  if (static_cast<long long>(h.strips) * h.clusters_per_strip > h.strands)
    o.fail("clusters_per_strip",
           fmt::format("expected hair.strips * hair.clusters_per_strip to be at most hair.strands "
                       "({}), got {} * {}{} = {}",
                       h.strands, h.strips, h.clusters_per_strip, defaultNote(cps_given),
                       static_cast<long long>(h.strips) * h.clusters_per_strip));
  readStyle(o.child("style"), h.style);

  // sections start from hair.style and override the fields they give
  if (const Json* sections = o.array("sections")) {
    for (std::size_t i = 0; i < sections->size(); ++i) {
      Obj e(o.reader(), &(*sections)[i], fmt::format("{}[{}]", o.pathOf("sections"), i));
      SectionStyle sec;
      sec.style = h.style;
      e.integer("first_strip", sec.first_strip, 0, h.strips - 1);
      const bool last_given = e.integer("last_strip", sec.last_strip, 0, h.strips - 1);
      if (sec.last_strip < sec.first_strip)
        e.fail("last_strip", fmt::format("expected at least first_strip ({}), got {}{}",
                                         sec.first_strip, sec.last_strip, defaultNote(last_given)));
      readStyle(e.child("style"), sec.style);
      e.finish();
      h.sections.push_back(std::move(sec));
    }
  }

  o.number("strand_radius", h.strand_radius, {1e-6, 0.1, kM});
  o.number("cluster_radius_top", h.cluster_radius_top, {1e-4, 0.1, kM});
  o.number("cluster_radius_bottom", h.cluster_radius_bottom, {1e-4, 0.1, kM});
  const bool min_given = o.integer("min_nodes", h.min_nodes, 3, 64);
  o.integer("max_nodes", h.max_nodes, 3, 64);
  if (h.min_nodes > h.max_nodes)
    o.fail("min_nodes", fmt::format("expected at most hair.max_nodes ({}), got {}{}", h.max_nodes,
                                    h.min_nodes, defaultNote(min_given)));
  Vec3 color(h.color[0], h.color[1], h.color[2]);
  if (o.vec3("color", color, {0, 1}))
    for (int i = 0; i < 3; ++i) h.color[i] = color[i];
  o.finish();
}

void readPhysics(Obj o, PhysicsDesc& p) {
  o.vec3("gravity", p.gravity, {-100, 100, "m/s^2"});
  if (o.get("node_mass") != nullptr)
    o.fail("node_mass",
           "replaced by physics.hair_linear_density (kg per metre of hair, about node_mass / "
           "segment length), so that hair weighs the same whatever its node count");
  o.number("hair_linear_density", p.hair_linear_density, {1e-9, 10, "kg/m"});
  o.number("k_phi", p.k_phi, {0, 10, "N m/rad^2"});
  o.number("k_theta", p.k_theta, {0, 10, "N m/rad^2"});
  o.number("k_root", p.k_root, {0, 10, "N m/rad^2"});
  o.number("bend_damping", p.bend_damping, {0, 1, "N m s/rad^2"});
  o.flag("sag_free", p.sag_free);
  o.number("sag_free_limit", p.sag_free_limit, {0, 100});
  int integrator = static_cast<int>(p.integrator);
  if (o.choice("integrator", integrator, {"rk4", "implicit"}))
    p.integrator = static_cast<PhysicsDesc::Integrator>(integrator);
  o.number("air_drag", p.air_drag, {0, 1, "N s/m"});
  o.number("friction", p.friction, {0, 2});
  o.number("collision_offset", p.collision_offset, {0, 0.05, kM});
  int surface = static_cast<int>(p.collision_surface);
  if (o.choice("collision_surface", surface, {"mesh", "field", "auto"}))  // ("auto": the fields)
    p.collision_surface =
        surface == 0 ? PhysicsDesc::CollisionSurface::Mesh : PhysicsDesc::CollisionSurface::Field;
  o.number("field_spacing", p.field_spacing, {0.0005, 0.05, kM});
  if (o.get("hair_collision") != nullptr)
    o.fail("hair_collision", "replaced by physics.hair_hair: \"pairs\", \"volume\" or \"off\"");
  int hair_hair = static_cast<int>(p.hair_hair);
  if (o.choice("hair_hair", hair_hair, {"pairs", "volume", "off"}))
    p.hair_hair = static_cast<PhysicsDesc::HairHair>(hair_hair);
  o.number("hair_damping", p.hair_damping, {0, 1});
  o.number("hair_max_push", p.hair_max_push, {0, 0.05, kM});
  o.number("hair_tolerance", p.hair_tolerance, {0, 0.05, kM});
  o.number("hair_friction", p.hair_friction, {0, 1});
  o.number("hair_stiffness", p.hair_stiffness, {0, 1});
  o.number("hair_density_tolerance", p.hair_density_tolerance, {0, 10});
  o.number("hair_volume_cell", p.hair_volume_cell, {0, 0.5, kM});
  o.flag("strand_groups", p.strand_groups);
  o.integer("substeps", p.substeps, 1, 1000);
  o.number("fps", p.fps, {1, 1000, "frames/s"});
  o.finish();
}

void readWind(Obj o, WindDesc& w) {
  if (o.vec3("direction", w.direction, {-1000, 1000})) {
    // normalised in double; a vector already of unit length is kept bit for bit so that
    // a written scene reads back unchanged
    const double x = w.direction.x(), y = w.direction.y(), z = w.direction.z();
    const double norm = std::sqrt(x * x + y * y + z * z);
    if (!(norm > 1e-6))
      o.fail("direction", fmt::format("expected a nonzero vector, got [{}, {}, {}]", numberText(x),
                                      numberText(y), numberText(z)));
    if (std::abs(norm - 1.0) > 1e-6)
      w.direction = Vec3(static_cast<float>(x / norm), static_cast<float>(y / norm),
                         static_cast<float>(z / norm));
  }
  o.number("speed", w.speed, {0, 100, "m/s"});
  o.number("gust_strength", w.gust_strength, {0, 100, "m/s"});
  o.number("gust_frequency", w.gust_frequency, {0, 100, "Hz"});
  o.number("gust_scale", w.gust_scale, {0.01, 100, kM});
  o.u32("seed", w.seed);
  o.finish();
}

void readMotion(Obj o, MotionDesc& m) {
  int kind = static_cast<int>(m.kind);
  if (o.choice("kind", kind, {"still", "nod", "shake", "keyframes"}))
    m.kind = static_cast<MotionKind>(kind);
  o.number("amplitude_deg", m.amplitude_deg, {0, 180, kDeg});
  o.number("frequency", m.frequency, {0, 20, "Hz"});
  o.number("ramp", m.ramp, {0, 60, "s"});
  if (const Json* keys = o.array("keyframes")) {
    for (std::size_t i = 0; i < keys->size(); ++i) {
      Obj e(o.reader(), &(*keys)[i], fmt::format("{}[{}]", o.pathOf("keyframes"), i));
      KeyframeDesc k;
      e.number("time", k.time, {0, 1e6, "s"});
      e.vec3("rotation_deg", k.rotation_deg, {-3600, 3600, kDeg});
      e.vec3("translation", k.translation, {-100, 100, kM});
      e.finish();
      if (i > 0 && !(k.time > m.keyframes.back().time))
        e.fail("time", fmt::format("expected a time after the previous keyframe's ({} s): times "
                                   "must strictly increase, got {}",
                                   numberText(m.keyframes.back().time), numberText(k.time)));
      m.keyframes.push_back(k);
    }
  }
  o.finish();
  if (m.kind == MotionKind::Keyframes && m.keyframes.empty())
    o.fail("keyframes", "expected at least one keyframe when motion.kind is \"keyframes\"");
}

// a camera's position and target must differ (else it has no view direction); named at
// `target`, the second of the two
void checkViewDirection(const Obj& o, const Vec3& position, const Vec3& target) {
  if (!((position.cast<double>() - target.cast<double>()).norm() > 1e-6))
    o.fail("target", fmt::format("expected a point other than position ({}), got {}",
                                 vec3Text(position), vec3Text(target)));
}

void readCamera(Obj o, CameraDesc& c) {
  const Range fov{1, 170, kDeg, true, true};
  const Range point{-10000, 10000, kM};
  o.evenInteger("width", c.width, 16, 16384);
  o.evenInteger("height", c.height, 16, 16384);
  if (o.vec3("up", c.up, {-1000, 1000}) && !(c.up.cast<double>().norm() > 1e-6))
    o.fail("up", fmt::format("expected a nonzero vector, got {}", vec3Text(c.up)));
  o.number("near", c.near, {0, 1000, kM, true});
  const bool far_given = o.number("far", c.far, {0, 1000000, kM, true});
  o.vec3("position", c.position, point);
  o.vec3("target", c.target, point);
  o.number("fov_deg", c.fov_deg, fov);
  // given keyframes replace the default path; [] gives the fixed camera above
  if (const Json* keys = o.array("keyframes")) {
    constexpr std::size_t kMaxKeys = 10000;
    if (keys->size() > kMaxKeys)
      o.fail("keyframes",
             fmt::format("expected at most {} keyframes, got {}", kMaxKeys, describe(*keys)));
    c.keyframes.clear();
    for (std::size_t i = 0; i < keys->size(); ++i) {
      Obj e(o.reader(), &(*keys)[i], fmt::format("{}[{}]", o.pathOf("keyframes"), i));
      CameraKeyDesc k;
      e.number("time", k.time, {0, 1e6, "s"});
      e.vec3("position", k.position, point);
      e.vec3("target", k.target, point);
      e.number("fov_deg", k.fov_deg, fov);
      e.finish();
      if (i > 0 && !(k.time > c.keyframes.back().time))
        e.fail("time", fmt::format("expected a time after the previous keyframe's ({} s): times "
                                   "must strictly increase, got {}",
                                   numberText(c.keyframes.back().time), numberText(k.time)));
      checkViewDirection(e, k.position, k.target);
      c.keyframes.push_back(k);
    }
  }
  o.finish();
  if (!(c.near < c.far))
    o.fail("far", fmt::format("expected more than camera.near ({} m), got {}{}", numberText(c.near),
                              numberText(c.far), defaultNote(far_given)));
  checkViewDirection(o, c.position, c.target);
}

void readLod(Obj o, LodDesc& l) {
  constexpr const char* kPx = "pixels";
  const Range px{0, 1e6, kPx, true};
  const Range force{0, 1000, "N"};
  o.number("strip_max_px", l.strip_max_px, px);
  const bool cluster_px_given = o.number("cluster_max_px", l.cluster_max_px, px);
  if (!(l.strip_max_px < l.cluster_max_px))
    o.fail("cluster_max_px", fmt::format("expected more than lod.strip_max_px ({}), got {}{}",
                                         numberText(l.strip_max_px), numberText(l.cluster_max_px),
                                         defaultNote(cluster_px_given)));
  o.number("height_weight", l.height_weight, {0, 1.9});
  o.number("strip_max_force", l.strip_max_force, force);
  const bool cluster_force_given = o.number("cluster_max_force", l.cluster_max_force, force);
  if (!(l.strip_max_force <= l.cluster_max_force))
    o.fail("cluster_max_force",
           fmt::format("expected at least lod.strip_max_force ({} N), got {}{}",
                       numberText(l.strip_max_force), numberText(l.cluster_max_force),
                       defaultNote(cluster_force_given)));
  o.number("hysteresis", l.hysteresis, {0, 0.9});
  o.integer("min_frames", l.min_frames, 0, 10000);
  o.integer("fade_frames", l.fade_frames, 0, 1000);
  o.number("occluder_scale", l.occluder_scale, {0, 1});
  o.number("frustum_margin", l.frustum_margin, {0, 10, kM});
  o.integer("ring_points", l.ring_points, 3, 16);
  o.integer("max_depth", l.max_depth, 0, 4);
  o.number("pixels_per_edge", l.pixels_per_edge, {0, 1000, kPx, true});
  o.integer("hybrid", l.hybrid, 1, 64);
  o.number("hybrid_spread", l.hybrid_spread, {0, 0.05, kM});
  o.finish();
}

void readSimulation(Obj o, SimulationDesc& s) {
  o.integer("frames", s.frames, 1, 1000000);
  constexpr std::array<const char*, 4> kLods = {"strands", "clusters", "strips", "auto"};
  int lod = -1;
  if (o.choice("lod", lod, {kLods[0], kLods[1], kLods[2], kLods[3]}))
    s.lod = kLods[static_cast<std::size_t>(lod)];
  o.finish();
}

void readRender(Obj o, RenderDesc& r) {
  const Range unit{0, 1};
  const Range direction{-1000, 1000};
  o.vec3("background_top", r.background_top, unit);
  o.vec3("background_bottom", r.background_bottom, unit);
  Vec3 tip = Vec3::Zero();
  if (o.vec3("tip_color", tip, unit)) r.tip_color = tip;
  o.number("color_variation", r.color_variation, {0, 4});
  o.vec3("head_color", r.head_color, unit);
  for (auto [key, v] : {std::pair{"light_direction", &r.light_direction},
                        std::pair{"fill_direction", &r.fill_direction}}) {
    if (o.vec3(key, *v, direction) && !(v->cast<double>().norm() > 1e-6))
      o.fail(key, fmt::format("expected a nonzero vector, got {}", vec3Text(*v)));
  }
  o.vec3("light_color", r.light_color, {0, 100});
  o.number("light_intensity", r.light_intensity, {0, 100});
  o.number("fill_intensity", r.fill_intensity, {0, 100});
  o.number("ambient", r.ambient, {0, 10});
  o.number("specular", r.specular, {0, 100});
  o.number("specular_secondary", r.specular_secondary, {0, 100});
  o.number("shininess", r.shininess, {1, 10000});
  o.number("shininess_secondary", r.shininess_secondary, {1, 10000});
  o.number("highlight_shift", r.highlight_shift, {-1, 1});
  o.number("strand_width_px", r.strand_width_px, {0.25, 16, "pixels"});
  int raster = static_cast<int>(r.strand_raster);
  if (o.choice("strand_raster", raster, {"auto", "gl", "cpu"}))
    r.strand_raster = static_cast<RenderDesc::StrandRaster>(raster);
  o.number("surface_strand_density", r.surface_strand_density, {0.05, 10});
  o.flag("shadows", r.shadows);
  o.integer("shadow_layers", r.shadow_layers, 8, 32);
  o.integer("shadow_map_size", r.shadow_map_size, 64, 4096);
  o.number("strand_opacity", r.strand_opacity, {0, 1});
  if (o.integer("msaa", r.msaa, 1, 4) && r.msaa == 3)
    o.fail("msaa", "expected 1, 2 or 4 samples, got 3");
  o.integer("motion_blur_subframes", r.motion_blur_subframes, 1, 64);
  o.number("shutter", r.shutter, {0, 1});
  o.flag("overlay", r.overlay);
  o.finish();
}

SceneDesc parseSceneImpl(const std::string& text, const std::string& file, bool& name_given) {
  const Json root = parseJson(text, file);
  const Reader reader(file);
  Obj top(reader, &root, "");
  SceneDesc s;
  name_given = top.text("name", s.name);
  top.u32("seed", s.seed);
  readHead(top.child("head"), s.head);
  readBody(top.child("body"), s.body);
  readHair(top.child("hair"), s.hair);
  readPhysics(top.child("physics"), s.physics);
  readWind(top.child("wind"), s.wind);
  readMotion(top.child("motion"), s.motion);
  readCamera(top.child("camera"), s.camera);
  readLod(top.child("lod"), s.lod);
  readSimulation(top.child("simulation"), s.simulation);
  readRender(top.child("render"), s.render);
  top.finish();
  return s;
}

// ---------------------------------------------------------------------------------------
// writing

Json styleJson(const StyleDesc& s) {
  Json j = Json::object();
  j["kind"] = styleKindName(s.kind);
  j["length"] = floatJson(s.length);
  j["length_variation"] = floatJson(s.length_variation);
  j["angle_deg"] = floatJson(s.angle_deg);
  j["period"] = floatJson(s.period);
  j["variation"] = floatJson(s.variation);
  j["lift_deg"] = floatJson(s.lift_deg);
  j["droop"] = floatJson(s.droop);
  j["layer_gap"] = floatJson(s.layer_gap);
  j["jitter_deg"] = floatJson(s.jitter_deg);
  j["smoothness"] = floatJson(s.smoothness);
  return j;
}

Json headJson(const HeadDesc& h) {
  Json j = Json::object();
  j["mesh"] = h.mesh;
  j["scale"] = floatJson(h.scale);
  j["offset"] = vec3Json(h.offset);
  j["has_ellipsoid"] = h.has_ellipsoid;
  j["ellipsoid_center"] = vec3Json(h.ellipsoid_center);
  j["ellipsoid_radii"] = vec3Json(h.ellipsoid_radii);
  j["hairline_front_deg"] = floatJson(h.hairline_front_deg);
  j["hairline_side_deg"] = floatJson(h.hairline_side_deg);
  j["hairline_back_deg"] = floatJson(h.hairline_back_deg);
  j["part_elevation_deg"] = floatJson(h.part_elevation_deg);
  return j;
}

Json bodyJson(const BodyDesc& b) {
  Json j = Json::object();
  j["mesh"] = b.mesh;
  j["scale"] = floatJson(b.scale);
  j["offset"] = vec3Json(b.offset);
  return j;
}

Json hairJson(const HairDesc& h) {
  Json j = Json::object();
  j["file"] = h.file;
  j["file_scale"] = floatJson(h.file_scale);
  j["file_rotation_deg"] = vec3Json(h.file_rotation_deg);
  j["file_offset"] = vec3Json(h.file_offset);
  j["file_nodes"] = std::array<const char*, 2>{"detail", "style"}[static_cast<int>(h.file_nodes)];
  j["strands"] = h.strands;
  j["strips"] = h.strips;
  j["clusters_per_strip"] = h.clusters_per_strip;
  j["style"] = styleJson(h.style);
  Json sections = Json::array();
  for (const SectionStyle& s : h.sections) {
    Json e = Json::object();
    e["first_strip"] = s.first_strip;
    e["last_strip"] = s.last_strip;
    e["style"] = styleJson(s.style);
    sections.push_back(std::move(e));
  }
  j["sections"] = std::move(sections);
  j["strand_radius"] = floatJson(h.strand_radius);
  j["cluster_radius_top"] = floatJson(h.cluster_radius_top);
  j["cluster_radius_bottom"] = floatJson(h.cluster_radius_bottom);
  j["min_nodes"] = h.min_nodes;
  j["max_nodes"] = h.max_nodes;
  j["color"] = Json::array({floatJson(h.color[0]), floatJson(h.color[1]), floatJson(h.color[2])});
  return j;
}

Json physicsJson(const PhysicsDesc& p) {
  Json j = Json::object();
  j["gravity"] = vec3Json(p.gravity);
  j["hair_linear_density"] = floatJson(p.hair_linear_density);
  j["k_phi"] = floatJson(p.k_phi);
  j["k_theta"] = floatJson(p.k_theta);
  j["k_root"] = floatJson(p.k_root);
  j["bend_damping"] = floatJson(p.bend_damping);
  j["sag_free"] = p.sag_free;
  j["sag_free_limit"] = floatJson(p.sag_free_limit);
  j["integrator"] = std::array<const char*, 2>{"rk4", "implicit"}[static_cast<int>(p.integrator)];
  j["air_drag"] = floatJson(p.air_drag);
  j["friction"] = floatJson(p.friction);
  j["collision_offset"] = floatJson(p.collision_offset);
  j["collision_surface"] =
      std::array<const char*, 2>{"mesh", "field"}[static_cast<int>(p.collision_surface)];
  j["field_spacing"] = floatJson(p.field_spacing);
  j["hair_hair"] =
      std::array<const char*, 3>{"pairs", "volume", "off"}[static_cast<int>(p.hair_hair)];
  j["hair_damping"] = floatJson(p.hair_damping);
  j["hair_max_push"] = floatJson(p.hair_max_push);
  j["hair_tolerance"] = floatJson(p.hair_tolerance);
  j["hair_friction"] = floatJson(p.hair_friction);
  j["hair_stiffness"] = floatJson(p.hair_stiffness);
  j["hair_density_tolerance"] = floatJson(p.hair_density_tolerance);
  j["hair_volume_cell"] = floatJson(p.hair_volume_cell);
  j["strand_groups"] = p.strand_groups;
  j["substeps"] = p.substeps;
  j["fps"] = floatJson(p.fps);
  return j;
}

Json windJson(const WindDesc& w) {
  Json j = Json::object();
  j["direction"] = vec3Json(w.direction);
  j["speed"] = floatJson(w.speed);
  j["gust_strength"] = floatJson(w.gust_strength);
  j["gust_frequency"] = floatJson(w.gust_frequency);
  j["gust_scale"] = floatJson(w.gust_scale);
  j["seed"] = w.seed;
  return j;
}

Json motionJson(const MotionDesc& m) {
  Json j = Json::object();
  j["kind"] = motionKindName(m.kind);
  j["amplitude_deg"] = floatJson(m.amplitude_deg);
  j["frequency"] = floatJson(m.frequency);
  j["ramp"] = floatJson(m.ramp);
  Json keys = Json::array();
  for (const KeyframeDesc& k : m.keyframes) {
    Json e = Json::object();
    e["time"] = floatJson(k.time);
    e["rotation_deg"] = vec3Json(k.rotation_deg);
    e["translation"] = vec3Json(k.translation);
    keys.push_back(std::move(e));
  }
  j["keyframes"] = std::move(keys);
  return j;
}

Json cameraJson(const CameraDesc& c) {
  Json j = Json::object();
  j["width"] = c.width;
  j["height"] = c.height;
  j["up"] = vec3Json(c.up);
  j["near"] = floatJson(c.near);
  j["far"] = floatJson(c.far);
  j["position"] = vec3Json(c.position);
  j["target"] = vec3Json(c.target);
  j["fov_deg"] = floatJson(c.fov_deg);
  Json keys = Json::array();
  for (const CameraKeyDesc& k : c.keyframes) {
    Json e = Json::object();
    e["time"] = floatJson(k.time);
    e["position"] = vec3Json(k.position);
    e["target"] = vec3Json(k.target);
    e["fov_deg"] = floatJson(k.fov_deg);
    keys.push_back(std::move(e));
  }
  j["keyframes"] = std::move(keys);
  return j;
}

Json lodJson(const LodDesc& l) {
  Json j = Json::object();
  j["strip_max_px"] = floatJson(l.strip_max_px);
  j["cluster_max_px"] = floatJson(l.cluster_max_px);
  j["height_weight"] = floatJson(l.height_weight);
  j["strip_max_force"] = floatJson(l.strip_max_force);
  j["cluster_max_force"] = floatJson(l.cluster_max_force);
  j["hysteresis"] = floatJson(l.hysteresis);
  j["min_frames"] = l.min_frames;
  j["fade_frames"] = l.fade_frames;
  j["occluder_scale"] = floatJson(l.occluder_scale);
  j["frustum_margin"] = floatJson(l.frustum_margin);
  j["ring_points"] = l.ring_points;
  j["max_depth"] = l.max_depth;
  j["pixels_per_edge"] = floatJson(l.pixels_per_edge);
  j["hybrid"] = l.hybrid;
  j["hybrid_spread"] = floatJson(l.hybrid_spread);
  return j;
}

Json renderJson(const RenderDesc& r) {
  Json j = Json::object();
  j["background_top"] = vec3Json(r.background_top);
  j["background_bottom"] = vec3Json(r.background_bottom);
  if (r.tip_color) j["tip_color"] = vec3Json(*r.tip_color);
  j["color_variation"] = floatJson(r.color_variation);
  j["head_color"] = vec3Json(r.head_color);
  j["light_direction"] = vec3Json(r.light_direction);
  j["light_color"] = vec3Json(r.light_color);
  j["light_intensity"] = floatJson(r.light_intensity);
  j["fill_direction"] = vec3Json(r.fill_direction);
  j["fill_intensity"] = floatJson(r.fill_intensity);
  j["ambient"] = floatJson(r.ambient);
  j["specular"] = floatJson(r.specular);
  j["specular_secondary"] = floatJson(r.specular_secondary);
  j["shininess"] = floatJson(r.shininess);
  j["shininess_secondary"] = floatJson(r.shininess_secondary);
  j["highlight_shift"] = floatJson(r.highlight_shift);
  j["strand_width_px"] = floatJson(r.strand_width_px);
  j["strand_raster"] =
      std::array<const char*, 3>{"auto", "gl", "cpu"}[static_cast<int>(r.strand_raster)];
  j["surface_strand_density"] = floatJson(r.surface_strand_density);
  j["shadows"] = r.shadows;
  j["shadow_layers"] = r.shadow_layers;
  j["shadow_map_size"] = r.shadow_map_size;
  j["strand_opacity"] = floatJson(r.strand_opacity);
  j["msaa"] = r.msaa;
  j["motion_blur_subframes"] = r.motion_blur_subframes;
  j["shutter"] = floatJson(r.shutter);
  j["overlay"] = r.overlay;
  return j;
}

/// Pretty JSON with a 2-space indent; arrays of plain values (vectors, colours) stay on
/// one line.
void writePretty(const Json& j, int indent, std::string& out) {
  // scalars, empty containers and arrays of scalars on one line
  if (!j.is_structured() || j.empty()) {
    out += j.dump();
    return;
  }
  if (j.is_array() &&
      std::none_of(j.begin(), j.end(), [](const Json& e) { return e.is_structured(); })) {
    out += '[';
    for (std::size_t i = 0; i < j.size(); ++i) out += (i ? ", " : "") + j[i].dump();
    out += ']';
    return;
  }
  // objects and arrays of objects one element a line
  const std::string pad(static_cast<std::size_t>(indent) + 2, ' ');
  out += j.is_object() ? "{\n" : "[\n";
  bool first = true;
  for (const auto& [key, value] : j.items()) {
    out += first ? "" : ",\n";
    first = false;
    out += pad;
    if (j.is_object()) out += Json(key).dump() + ": ";
    writePretty(value, indent + 2, out);
  }
  out += '\n' + std::string(static_cast<std::size_t>(indent), ' ') + (j.is_object() ? '}' : ']');
}

}  // namespace

SceneDesc parseScene(const std::string& text, const std::string& file) {
  bool name_given = false;
  return parseSceneImpl(text, file, name_given);
}

SceneDesc readScene(const std::string& path) {
  namespace fs = std::filesystem;
  const std::string text = readFile(path);
  bool name_given = false;
  SceneDesc s = parseSceneImpl(text, path, name_given);
  s.source = path;
  if (!name_given) s.name = fs::path(path).stem().string();

  // relative paths inside the scene are relative to the scene's folder
  const fs::path folder = fs::path(path).parent_path();
  const auto resolve = [&](std::string& p) {
    if (p.empty() || folder.empty() || fs::path(p).is_absolute()) return;
    p = (folder / p).lexically_normal().string();
  };
  resolve(s.head.mesh);
  if (s.body.mesh != kBuiltInBody) resolve(s.body.mesh);
  resolve(s.hair.file);
  return s;
}

std::string sceneToJson(const SceneDesc& scene) {
  Json j = Json::object();
  j["name"] = scene.name;
  j["seed"] = scene.seed;
  j["head"] = headJson(scene.head);
  j["body"] = bodyJson(scene.body);
  j["hair"] = hairJson(scene.hair);
  j["physics"] = physicsJson(scene.physics);
  j["wind"] = windJson(scene.wind);
  j["motion"] = motionJson(scene.motion);
  j["camera"] = cameraJson(scene.camera);
  j["lod"] = lodJson(scene.lod);
  j["simulation"] = Json{{"frames", scene.simulation.frames}, {"lod", scene.simulation.lod}};
  j["render"] = renderJson(scene.render);
  std::string out;
  writePretty(j, 0, out);
  return out + "\n";
}

}  // namespace hairlod::io
