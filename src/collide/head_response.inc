// A part of collision.cpp's translation unit (see there): the head and body response
// (collision.h, step 2), per skeleton from the root outward. Each segment is moved out of the
// meshes, exactly by their hierarchies (meshesForSkeleton, meshesForStrip) or by their distance
// fields (fieldsForSkeletons, fieldsForStrip), turned about its final parent with its length
// kept, and its node is given the velocity response against the surface (walkNode,
// setResponse: no speed into it, Coulomb friction along it).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>

#include "collide/collision.h"
#include "collide/lanes.h"
#include "core/frames.h"

namespace hairlod::collide {

namespace {

constexpr int kRounds = 4;        // turns of a segment out of the meshes per node
constexpr float kMargin = 0.04f;  // m, beyond its reach a query looks this far (clearance)
// m, a push goes this much beyond the reach: the next round's query, in float, finds the
// segment clear rather than a rounding short of it, and a segment resting on the head keeps
// a clearance that lets small motions skip the next frame's query
constexpr float kPushSlack = 2e-4f;
constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr float kTouching = 1e-7f;  // m, a core this near the surface touches or crosses it

using lanes::F8;
using lanes::I8;

// Sets node's final position q (its parent's end p) and its velocity: no stretching velocity
// relative to the parent and, where it touched a surface (outward `normal`, moving at
// `surface_velocity`), no speed into the surface and Coulomb friction along it; with
// `stick`, no speed along it either (only away from it).
[[gnu::always_inline]] inline void setResponse(NodeState& ns, int node, const Vec3& p,
                                               const Vec3& q, bool touched, const Vec3& normal,
                                               const Vec3& surface_velocity, float friction,
                                               bool stick = false) {
  ns.setPosition(node, q);
  const Vec3 d = (q - p).normalized();
  Vec3 v = ns.velocity(node);
  v -= d * (v - ns.velocity(node - 1)).dot(d);
  if (touched) {
    Vec3 vr = v - surface_velocity;
    const float vn = vr.dot(normal);
    if (vn < 0.0f) {
      const Vec3 vt = vr - vn * normal;
      const float vt_len = vt.norm();
      const float keep = vt_len > 1e-12f ? std::max(0.0f, 1.0f - friction * -vn / vt_len) : 0.0f;
      vr = keep * vt;
    }
    if (stick) vr = std::max(0.0f, vr.dot(normal)) * normal;
    v = surface_velocity + vr;
  }
  ns.setVelocity(node, v);
}

// The tip of segment p → q (length len) turned so that the segment leaves p on the outer side
// of the tangent plane with outward normal n, by a little: outside a locally convex surface
// whenever p is outside.
[[gnu::always_inline]] inline Vec3 turnOntoTangentPlane(const Vec3& p, const Vec3& q, float len,
                                                        const Vec3& n) {
  Vec3 d = (q - p).normalized();
  d -= n * (std::min(d.dot(n), 0.0f) - 0.01f);
  return p + len * d.normalized();
}

// The tip of segment p → q (length len) turned about p, in the plane of the segment and n (a
// unit normal), the least that brings n·q up to `height`, or as near as the length allows: a
// move of the tip along n and the length restored after it does nothing where the segment
// points into the surface (a strip's tip coming down onto the shoulders).
inline Vec3 liftTip(const Vec3& p, const Vec3& q, float len, const Vec3& n, float height) {
  const Vec3 d = (q - p).normalized();
  const float now = d.dot(n), want = std::clamp((height - n.dot(p)) / len, -1.0f, 1.0f);
  if (want <= now) return q;
  Vec3 t = d - now * n;
  const float tl = t.norm();
  if (tl > 1e-6f) {
    t /= tl;
  } else {  // (along n: any direction across it)
    t = std::abs(n.x()) < 0.9f ? Vec3(n.cross(Vec3::UnitX())) : Vec3(n.cross(Vec3::UnitY()));
    t.normalize();
  }
  return p + len * (std::sqrt(std::max(0.0f, 1.0f - want * want)) * t + want * n);
}

// The last resort for the tip q of segment p → q (length len) found inside a surface after
// the rounds: turned onto the tangent plane of each surface it is inside (insideOf(x, c,
// outward): whether x is inside surface c, and its outward normal there). With two surfaces,
// a tip still inside one sits in the concave crease where they meet (the neck entering the
// body), where a turn out of one goes into the other, or inside both where the solids
// overlap: the segment then leaves p along the bisector of the surfaces' outward directions
// at p (outwardAt(p, c), zero where there is none), the way out of the crease.
template <class InsideOf, class OutwardAt>
Vec3 turnOutOfSurfaces(const Vec3& p, Vec3 q, float len, int ncol, const InsideOf& insideOf,
                       const OutwardAt& outwardAt) {
  bool inside = false;
  Vec3 outward;
  for (int c = 0; c < ncol; ++c) {
    if (!insideOf(q, c, outward)) continue;
    q = turnOntoTangentPlane(p, q, len, outward);
    inside = true;
  }
  if (!inside || ncol < 2 || !(insideOf(q, 0, outward) || insideOf(q, 1, outward))) return q;
  Vec3 away = Vec3::Zero();
  for (int c = 0; c < ncol; ++c) away += outwardAt(p, c);
  return away.squaredNorm() > 1e-12f ? Vec3(p + len * away.normalized()) : q;
}

// Head and body for one skeleton, root outward: the segments in contact, the queries made
// and the deepest node left inside.
struct SkeletonResult {
  int contacts = 0, queries = 0;
  float penetration = 0.0f;
  void add(const SkeletonResult& r) {
    contacts += r.contacts;
    queries += r.queries;
    penetration = std::max(penetration, r.penetration);
  }
  void addTo(CollisionStats& out) const {
    out.head_contacts += contacts;
    out.head_queries += queries;
    out.max_penetration = std::max(out.max_penetration, penetration);
  }
};

// The segment ending at `node` (the index-th of its skeleton) as the head and body see it:
// its parent end (final), its rest length and its reach (the larger node radius plus the
// offset).
struct SkeletonSegment {
  int node, index;
  Vec3 p;
  float length, reach;
};

// What a segment's response found: whether it touched a surface, the outward normal there
// and the surface's velocity.
struct SurfaceContact {
  bool touched = false;
  bool stick = false;  // speed along the surface taken off too (a strip's edge: see meshesForStrip)
  Vec3 normal = Vec3::UnitY(), velocity = Vec3::Zero();
  const Collider* col = nullptr;  // the mesh of the last push
};

// How far a strand's drawn curve leaves the chord of the segment ending at `node` (the
// index-th of its skeleton, of n nodes): the four-point scheme's inserted point less the
// chord's midpoint, |p_{i−1} + p_i − p_{i−2} − p_{i+1}| / 16 (ends reflected as the scheme's,
// lod/drawn_points.h), from the nodes as they are now. Where the hair bends into a crease (the
// neck entering the shoulders) the curve bulges toward the surface by this much, so a strand
// segment keeps it beyond its reach. Strips and clusters are drawn as surfaces around their
// nodes, which their reach already holds.
inline float curveBulge(const SkeletonPool& pool, const NodeState& ns, int node, int index) {
  const Vec3 b = ns.position(node - 1), c = ns.position(node);
  const Vec3 a = index > 1 ? ns.position(node - 2) : Vec3(2.0f * b - c);
  // (a skeleton's last node has no segment of its own: length 0)
  const Vec3 d = pool.segment_length[node] > 0.0f ? ns.position(node + 1) : Vec3(2.0f * c - b);
  return (b + c - a - d).norm() * (1.0f / 16.0f);
}

// The reach of the segment ending at `node`: its larger node radius and the offset, and for a
// strand (a pool without children) the bulge of its drawn curve.
inline float segmentReach(const SkeletonPool& pool, const NodeState& ns, int node, int index,
                          const CollisionParams& P) {
  const float reach = std::max(pool.radius[node - 1], pool.radius[node]) + P.offset;
  return pool.child_begin.empty() ? reach + curveBulge(pool, ns, node, index) : reach;
}

// A node the pass found clear of every surface at q: a contact kept from before stays while
// the node rests on its plane near the point (within kContactKeep of the plane and
// kContactReach of the point along it: the sub-steps held it there, just beyond its reach, so
// the pass finds it clear), and ends once the node has left it.
constexpr float kContactKeep = 5e-4f;  // m
inline void keepOrClearContact(NodeState& ns, int node, const Vec3& q, const Collider* cols,
                               int ncol) {
  if (!ns.hasContacts() || ns.cw[node] == 0.0f) return;
  for (int c = 0; c < ncol; ++c) {
    if (static_cast<float>(cols[c].mesh) != ns.cw[node]) continue;
    const Vec3 n(ns.cnx[node], ns.cny[node], ns.cnz[node]);
    const Vec3 at(ns.cpx[node], ns.cpy[node], ns.cpz[node]);
    const Vec3 off = cols[c].toLocal(q) - at;
    if (n.dot(off) <= kContactKeep && nearContactPoint(off.squaredNorm(), n.dot(off))) return;
  }
  ns.clearContact(node);
}

// The contact a pass leaves on a node it put at q (NodeState): the plane through q along the
// last push's surface normal, in that mesh's frame; a strip's edge contact (stick) is its
// edge's, not its node's, and is not kept.
inline void leaveContact(NodeState& ns, int node, const Vec3& q, const SurfaceContact& sc,
                         const Collider* cols, int ncol) {
  if (!ns.hasContacts()) return;
  if (sc.touched && !sc.stick && sc.col != nullptr) {
    ns.setContact(node, sc.col->mesh, sc.col->R.transpose() * sc.normal, sc.col->toLocal(q));
  } else {
    keepOrClearContact(ns, node, q, cols, ncol);
  }
}

// The segment ending at `node` (the index-th of its skeleton, its parent final):
// resolve(segment, q, contact, result) moves its tip q out of the surfaces, then the node
// takes q and its velocity response.
template <class Resolve>
void walkNode(const SkeletonPool& pool, NodeState& ns, int node, int index, const Collider* cols,
              int ncol, const CollisionParams& P, const Resolve& resolve, SkeletonResult& res) {
  const SkeletonSegment seg{node, index, ns.position(node - 1), pool.segment_length[node - 1],
                            segmentReach(pool, ns, node, index, P)};
  Vec3 q = ns.position(node);
  SurfaceContact sc;
  resolve(seg, q, sc, res);
  if (sc.touched) ++res.contacts;
  setResponse(ns, node, seg.p, q, sc.touched, sc.normal, sc.velocity, P.friction, sc.stick);
  leaveContact(ns, node, q, sc, cols, ncol);  // (for the next frame's sub-steps)
}

// Walks skeleton s from the root outward, node by node (walkNode).
template <class Resolve>
SkeletonResult walkSkeleton(const SkeletonPool& pool, NodeState& ns, int s, const Collider* cols,
                            int ncol, const CollisionParams& P, const Resolve& resolve) {
  SkeletonResult res;
  const int o = pool.node_offset[s], n = pool.nodeCount(s);
  for (int i = 1; i < n; ++i) walkNode(pool, ns, o + i, i, cols, ncol, P, resolve, res);
  return res;
}

// Head and body by their hierarchies for one skeleton (see collision.h).
SkeletonResult meshesForSkeleton(const SkeletonPool& pool, NodeState& ns, int s,
                                 const Collider* cols, int ncol, const CollisionParams& P,
                                 std::array<CollisionScratch::Clearance, 2>& cache, int seed[2]) {
  const int o = pool.node_offset[s], n = pool.nodeCount(s);
  float parent_clear[2] = {-kInf, -kInf};  // per mesh: the clearance of the root (unknown)
  const auto resolve = [&](const SkeletonSegment& seg, Vec3& q, SurfaceContact& sc,
                           SkeletonResult& res) {
    const int node = seg.node, i = seg.index;
    const Vec3& p = seg.p;
    const float len = seg.length, reach = seg.reach;
    bool &touched = sc.touched, moved = false, crossed = false;
    Vec3 &normal = sc.normal, &surface_velocity = sc.velocity;
    // the tip where the last push found the segment outside, and by how much
    Vec3 pushed_from = q;
    float pushed_clear = 0.0f;
    float seen[2] = {-kInf, -kInf};  // per mesh: the clearance found for the segment as queried
    for (int round = 0; round < kRounds; ++round) {
      // the length from the final parent first, so that what is queried is what stays
      const Vec3 e = q - p;
      const float el = e.norm();
      if (el > 1e-12f) q = p + (len / el) * e;
      moved = crossed = false;
      for (int c = 0; c < ncol; ++c) {
        const Collider& col = cols[c];
        CollisionScratch::Clearance& cl = cache[c];
        const Vec3 la = col.toLocal(p), lb = col.toLocal(q);
        // a lower bound of the segment's clearance now (signed distance is 1-Lipschitz):
        // it was outside by cl.distance at (cl.a, cl.b), and its ends moved by `shift`
        // since; and it lies within its length of its parent's end, whose clearance this
        // frame is at least parent_clear
        const float shift = std::max((la - cl.a[node]).norm(), (lb - cl.b[node]).norm());
        const float own = cl.distance[node] >= 0.0f ? cl.distance[node] - shift : -kInf;
        const float clear = std::max(own, parent_clear[c] - len);
        if (clear >= reach) {
          if (clear > own) cl.distance[node] = clear, cl.a[node] = la, cl.b[node] = lb;
          seen[c] = clear;
          continue;
        }
        // a segment found clear last time whose parent is clear of the surface this frame (so
        // its parent end is outside): first its bound by the field's exact vertex values (a
        // few samples along it), then by the hierarchy's float distances (below)
        if (i > 1 && parent_clear[c] >= reach && own > -kInf && !col.field->empty()) {
          const float lower = col.field->segmentClearance(la, lb, reach);
          if (lower >= reach) {
            cl.distance[node] = seen[c] = lower, cl.a[node] = la, cl.b[node] = lb;
            continue;
          }
        }
        ++res.queries;
        // not found within `look` means outside by more: the segment is not deeper inside
        // than its lower bound allows (the shift bounds that too, and looking that much
        // farther keeps a clearance that lasts)
        const float look = own > -kInf     ? reach + kMargin + shift
                           : clear > -kInf ? reach + kMargin + std::max(0.0f, -clear)
                                           : kFar;
        MeshContact hit;
        // the root segment starts on the scalp, which it always touches: only its tip is
        // queried. The hint: this segment's triangle last time, else its parent's, else (a
        // root segment) the root segment's of the skeleton before (both near it)
        const int hint = cl.hint[node] >= 0 ? cl.hint[node] : i > 1 ? cl.hint[node - 1] : seed[c];
        cl.a[node] = la;
        cl.b[node] = lb;
        // a segment found clear last time whose parent is clear of the surface this frame
        // (so its parent end is outside) is first shown clear if it can be: the float
        // distances bound its distance from below without an exact test, and a segment
        // farther than its reach from the surface lies wholly on its parent end's side of
        // it. The rest (and the few this cannot clear) take the exact query. This changes
        // the cost, never the result.
        if (i > 1 && parent_clear[c] >= reach && own > -kInf) {
          float lower;
          int triangle;
          if (!col.bvh->segmentClearance(la, lb, look, lower, triangle, hint)) {
            cl.distance[node] = seen[c] = look;
            continue;
          }
          if (lower >= reach) {
            cl.hint[node] = triangle;
            cl.distance[node] = seen[c] = lower;
            continue;
          }
        }
        const bool found = i == 1 ? col.bvh->closestToPoint(lb, look, hit, hint)
                                  : col.bvh->closestToSegment(la, lb, look, hit, hint);
        if (!found) {
          cl.distance[node] = seen[c] = look;
          continue;
        }
        cl.hint[node] = hit.triangle;
        const bool outside = hit.distance > kTouching && !hit.inside;
        if (outside && hit.distance >= reach) {
          cl.distance[node] = seen[c] = hit.distance;
          continue;
        }
        cl.distance[node] = -1.0f;  // in contact: unknown until it is queried again
        seen[c] = -kInf;
        Vec3 dq;
        if (outside) {
          // turn the segment about p so that its closest point leaves by the shortfall
          const float t = i == 1 ? 1.0f : std::max(hit.t, 0.2f);
          dq = ((reach + kPushSlack - hit.distance) / t) * hit.normal;
          pushed_from = q;
          pushed_clear = hit.distance;
        } else {
          // the core crosses the surface or lies inside: the tip node is inside (its parent
          // is outside); put it back on the surface at its reach
          MeshContact tip;
          if (i > 1 && col.bvh->closestToPoint(lb, len + look, tip, hit.triangle) && tip.inside)
            hit = tip;
          dq = hit.on_mesh + (reach + kPushSlack) * hit.normal - lb;
          crossed = true;
        }
        q += col.R * dq;
        normal = col.R * hit.normal;
        surface_velocity = col.velocity(hit.on_mesh);
        sc.col = &col;
        moved = touched = true;
      }
      // every mesh found the final segment clear (or skipped it); or, with one mesh, the
      // segment was outside it and only short of its reach (within its offset from the
      // surface): turned out of the nearest triangle's reach, it is not verified again this
      // frame (another triangle may still be within the offset, which the next frame's query
      // finds). Two meshes are verified: a push out of one can go into the other.
      if (!moved || (!crossed && ncol == 1)) break;
    }
    if (moved && !crossed && ncol == 1) {
      // the tip, measured (near the triangle it left, which seeds the search); unless it
      // moved less than the segment's distance from the surface where it was pushed from:
      // then no point of the straight way there can have reached the surface (distance is
      // 1-Lipschitz), so it is outside still (a shallow push, most resting hair); or the
      // field's vertex values show it outside (98 % of the rest on the shaking benchmark)
      q = p + len * (q - p).normalized();
      MeshContact chk;
      CollisionScratch::Clearance& cl = cache[0];
      constexpr float kRoundingSlack = 1e-6f;  // m, far above the float error of the two
      const Vec3 local = cols[0].toLocal(q);
      if ((q - pushed_from).norm() >= pushed_clear - kRoundingSlack &&
          !(cols[0].field->clearance(local) > 0.0f) &&
          cols[0].bvh->closestToPoint(local, kFar, chk, cl.hint[node]) && chk.inside)
        res.penetration = std::max(res.penetration, chk.distance);
    } else if (moved) {
      // the rounds ended with a move: restore the length, and if the tip is still inside
      // turn it out (turnOutOfSurfaces: onto the tangent plane there, outside a locally convex
      // surface whenever the parent is outside); then measure what is left
      q = p + len * (q - p).normalized();
      q = turnOutOfSurfaces(
          p, q, len, ncol,
          [&](const Vec3& x, int c, Vec3& outward) {
            MeshContact chk;
            if (!cols[c].bvh->closestToPoint(cols[c].toLocal(x), kFar, chk) || !chk.inside)
              return false;
            outward = cols[c].R * chk.normal;
            return true;
          },
          [&](const Vec3& x, int c) {
            MeshContact at;
            return cols[c].bvh->closestToPoint(cols[c].toLocal(x), kFar, at)
                       ? Vec3(cols[c].R * at.normal)
                       : Vec3(Vec3::Zero());
          });
      for (int c = 0; c < ncol; ++c) {
        MeshContact chk;
        cache[c].distance[node] = -1.0f;
        if (cols[c].bvh->closestToPoint(cols[c].toLocal(q), kFar, chk) && chk.inside)
          res.penetration = std::max(res.penetration, chk.distance);
      }
    }
    // the next segment's parent: what was found holds if the segment did not move after
    for (int c = 0; c < ncol; ++c) parent_clear[c] = moved ? -kInf : seen[c];
  };
  const SkeletonResult res = walkSkeleton(pool, ns, s, cols, ncol, P, resolve);
  for (int c = 0; c < ncol && n > 1; ++c)
    if (cache[c].hint[o + 1] >= 0) seed[c] = cache[c].hint[o + 1];
  return res;
}

// Head and body by their hierarchies for one strip, root outward. A strip segment is the box
// of its clusters (paper §5.3) along three lines: its centre line, swept by the strip's radius
// (the reach of its middle cluster), and its two drawn edges, parent node ∓ the parent's drawn
// half width to tip ∓ the tip's (carried by the node frames, so the box's base is its parent's
// tip edge), which keep a quarter of the offset: the drawn surface stays out of the head and
// body, and the edges push only where the strip is rolled or bent across a curved surface.
// (Edges swept by the full radius, and edges at the offset, were tried: on a curved head both
// edges touch at rest, their pushes along the surface's tilted normals rolled the strip from
// edge to edge frame after frame, and a still strip chattered at ~1 m/s; an edge's contact
// also takes the speed along the surface off. The rectangle query of the whole box before that: it
// keeps the tip's width down to its base, where only the parent can move it, and its pushes there,
// amplified by turning the segment about its parent, kicked the strip by up to 46 mm.)
// Each line nearer than its reach needs the tip moved along its contact's normal (or, for a
// line whose tip end is inside, that end put back on the surface); one move gives each line
// what it needs. The width turns with the segment (its frame is carried along it). The root
// segment starts on the scalp: only its tip's three points are queried. A segment skips its
// queries while its clearance, last found, less how far its ends and widths moved since, or
// its parent's less its reach from the parent node, shows it clear.
SkeletonResult meshesForStrip(const SkeletonPool& pool, NodeState& ns, int s, const Mat3& head_R,
                              const Collider* cols, int ncol, const CollisionParams& P,
                              std::array<CollisionScratch::Clearance, 2>& cache) {
  Frame frame = rootFrame(pool, s, head_R);  // the parent node's frame (final)
  const int o = pool.node_offset[s];
  Vec3 base_w = frame.toWorld(pool.half_width[o]);  // the parent's drawn half width
  float parent_clear[2] = {-kInf, -kInf};
  const auto widthAt = [&](const Vec3& p, const Vec3& q, int node) {
    const Vec3 e = q - p;
    const float l = e.norm();
    const Frame f = l > 1e-12f ? transportFrame(frame, e / l) : frame;
    const Vec3 w = f.toWorld(pool.half_width[node]);
    return Vec3(w - w.dot(f.z) * f.z);
  };
  const auto resolve = [&](const SkeletonSegment& seg, Vec3& q, SurfaceContact& sc,
                           SkeletonResult& res) {
    const int node = seg.node, i = seg.index;
    const Vec3& p = seg.p;
    const float len = seg.length, reach = seg.reach;
    const float edge_reach = 0.25f * P.offset;
    bool moved = false;
    float seen[2] = {-kInf, -kInf};
    for (int round = 0; round < kRounds; ++round) {
      const Vec3 e = q - p;
      const float el = e.norm();
      if (el > 1e-12f) q = p + (len / el) * e;
      const Vec3 w = widthAt(p, q, node);
      moved = false;
      for (int c = 0; c < ncol; ++c) {
        const Collider& col = cols[c];
        CollisionScratch::Clearance& cl = cache[c];
        const Vec3 la = col.toLocal(p), lb = col.toLocal(q);
        const Vec3 lw = col.R.transpose() * w, lw0 = col.R.transpose() * base_w;
        const float shift = std::max((la - cl.a[node]).norm(), (lb - cl.b[node]).norm()) +
                            std::max((lw - cl.w[node]).norm(), (lw0 - cl.w0[node]).norm());
        const float own = cl.distance[node] >= 0.0f ? cl.distance[node] - shift : -kInf;
        // every point of the three lines lies within len + the larger width of the parent node
        const float clear = std::max(own, parent_clear[c] - len - std::max(lw.norm(), lw0.norm()));
        if (clear >= reach) {
          if (clear > own)
            cl.distance[node] = clear, cl.a[node] = la, cl.b[node] = lb, cl.w[node] = lw,
            cl.w0[node] = lw0;
          seen[c] = clear;
          continue;
        }
        cl.a[node] = la, cl.b[node] = lb, cl.w[node] = lw, cl.w0[node] = lw0;
        const float look = own > -kInf     ? reach + kMargin + shift
                           : clear > -kInf ? reach + kMargin + std::max(0.0f, -clear)
                                           : kFar;
        // the three lines: what each needs of the tip (a move along its contact's normal, or
        // for a line whose tip end is inside, that end put back on the surface at its reach),
        // then one move that gives each line what it needs, the largest need first and each
        // other's remainder along its own normal after it (a strip lying across a curved
        // surface touches with both edges: pushed by one edge at a time it rolled from edge to
        // edge, frame after frame)
        struct Need {
          Vec3 normal, on_mesh;
          float amount;  // m, along the normal
          bool edge = false;
        };
        Need needs[3];
        int count = 0, largest = -1;
        float least = look;
        int hint = cl.hint[node] >= 0 ? cl.hint[node] : i > 1 ? cl.hint[node - 1] : -1;
        for (int k = -1; k <= 1; ++k) {
          const float f = static_cast<float>(k);
          const Vec3 a = la + f * lw0, b = lb + f * lw;
          // the centre line keeps the strip's reach, an edge a quarter of the offset (above)
          const float need = k == 0 ? reach : edge_reach;
          ++res.queries;
          MeshContact hit;
          const bool found = i == 1 ? col.bvh->closestToPoint(b, look, hit, hint)
                                    : col.bvh->closestToSegment(a, b, look, hit, hint);
          if (!found) continue;
          hint = hit.triangle;
          const bool outside = hit.distance > kTouching && !hit.inside;
          // (the clearance kept is the centre line's: an edge's counts as its distance plus
          // what its reach falls short of the centre's)
          least = std::min(least, outside ? hit.distance + (reach - need) : -1.0f);
          if (outside && hit.distance >= need) continue;
          Need& nd = needs[count];
          if (outside) {
            // the line turned about p so that its closest point leaves by the shortfall
            const float t = i == 1 ? 1.0f : std::max(hit.t, 0.2f);
            nd = {hit.normal, hit.on_mesh, (need + kPushSlack - hit.distance) / t};
          } else {
            // the line crosses the surface or lies inside. Its tip end inside: that end back
            // on the surface at its reach. Else it crosses near its base (an edge's base, its
            // parent's drawn edge, may be inside where the parent could not lift it, as at a
            // root on a curved scalp): that is the parent's to mend, and a move of the tip
            // there would throw the segment; nearer the tip it is turned out as above
            MeshContact tip;
            if (col.bvh->closestToPoint(b, len + look, tip, hit.triangle) && tip.inside) {
              const Vec3 move = tip.on_mesh + (need + kPushSlack) * tip.normal - b;
              const float ml = move.norm();
              nd = {ml > 1e-12f ? Vec3(move / ml) : tip.normal, tip.on_mesh, ml};
            } else if (i > 1 && hit.t >= 0.25f) {
              nd = {hit.normal, hit.on_mesh, (need + kPushSlack) / hit.t};
            } else {
              continue;
            }
          }
          nd.edge = k != 0;
          if (largest < 0 || nd.amount > needs[largest].amount) largest = count;
          ++count;
        }
        cl.hint[node] = hint;
        if (count == 0) {
          cl.distance[node] = seen[c] = least;
          continue;
        }
        cl.distance[node] = -1.0f;  // in contact: unknown until it is queried again
        seen[c] = -kInf;
        Vec3 dq = needs[largest].amount * needs[largest].normal;
        for (int k = 0; k < count; ++k) {
          const float rest = needs[k].amount - dq.dot(needs[k].normal);
          if (k != largest && rest > 0.0f) dq += rest * needs[k].normal;
        }
        q += col.R * dq;
        sc.normal = col.R * needs[largest].normal;
        sc.velocity = col.velocity(needs[largest].on_mesh);
        sc.col = &col;
        sc.stick = sc.stick || needs[largest].edge;
        moved = sc.touched = true;
      }
      if (!moved) break;
    }
    if (moved) {
      // the rounds ended with a move: the length restored, then a tip point (the node or an
      // end of its drawn width) still inside is put back on the surface (the segment turned by
      // its depth along the surface's normal, its length kept), twice at most; what is left
      // is measured (for the response's own count; the drawn measure is the step's)
      q = p + len * (q - p).normalized();
      for (int mend = 0; mend < 2; ++mend) {
        const Vec3 w = widthAt(p, q, node);
        bool inside = false;
        for (int c = 0; c < ncol; ++c) {
          cache[c].distance[node] = -1.0f;
          for (int k = -1; k <= 1; ++k) {
            MeshContact chk;
            if (!cols[c].bvh->closestToPoint(cols[c].toLocal(q + static_cast<float>(k) * w), kFar,
                                             chk) ||
                !chk.inside)
              continue;
            if (mend == 1) {
              res.penetration = std::max(res.penetration, chk.distance);
              continue;
            }
            q += (chk.distance + edge_reach + kPushSlack) * (cols[c].R * chk.normal);
            inside = true;
          }
        }
        if (!inside) break;
        q = p + len * (q - p).normalized();
      }
    }
    for (int c = 0; c < ncol; ++c) parent_clear[c] = moved ? -kInf : seen[c];
  };
  SkeletonResult res;
  const int n = pool.nodeCount(s);
  for (int i = 1; i < n; ++i) {
    walkNode(pool, ns, o + i, i, cols, ncol, P, resolve, res);
    const Vec3 e = ns.position(o + i) - ns.position(o + i - 1);
    const float l = e.norm();
    if (l > 1e-12f) frame = transportFrame(frame, e / l);
    base_w = frame.toWorld(pool.half_width[o + i]);
    base_w -= base_w.dot(frame.z) * frame.z;
  }
  return res;
}

// Head and body by their distance fields for one skeleton, root outward: a node nearer than
// its reach is moved out along the field's gradient (turned about its final parent, its length
// kept), then measured against the true meshes (see collision.h). Eight rounds at most: in the
// crease where the neck enters the body a push out of one field goes into the other, and
// alternating pushes converge slowly (with four, strands' curves and a cluster's tube were
// left up to 1.9 and 6 mm inside there on the shoulders scene).
constexpr int kFieldRounds = 8;
// a segment whose direction is within asin(√0.05) ≈ 13° of the gradient points into the
// surface: pushing its tip ⊥ it would take it far; it is pushed along the gradient instead
constexpr float kTurnable = 0.05f;

// The node ending segment `seg` (at q) against the true meshes: outside still while it has
// moved less than the clearance it was last measured at (1-Lipschitz), or outside for certain
// by the field's exact vertex values, else a point query near last time's triangle. `skip`:
// which meshes the caller has shown it outside of by the first test.
void measureFieldNode(int node, const Vec3& q, const Collider* cols, int ncol, unsigned skip,
                      std::array<CollisionScratch::Clearance, 2>& cache, SkeletonResult& res) {
  for (int c = 0; c < ncol; ++c) {
    if (skip >> c & 1) continue;
    CollisionScratch::Clearance& cl = cache[c];
    const Vec3 local = cols[c].toLocal(q);
    if (cl.distance[node] >= 0.0f && (local - cl.b[node]).norm() < cl.distance[node]) continue;
    cl.b[node] = local;
    // outside for certain by the field's exact vertex values (most hair near the surface)
    const float certain = cols[c].field->clearance(local);
    if (certain > 0.0f) {
      cl.distance[node] = certain;
      continue;
    }
    ++res.queries;
    MeshContact hit;
    if (!cols[c].bvh->closestToPoint(local, kFar, hit, cl.hint[node])) continue;  // (empty)
    cl.hint[node] = hit.triangle;
    cl.distance[node] = hit.inside ? -1.0f : hit.distance;
    if (hit.inside) res.penetration = std::max(res.penetration, hit.distance);
  }
}

// The unit outward direction of col's field at `local` (the mesh's frame), its gradient there
// g: along the gradient; where it vanishes (deep inside, where the field is flat at −band),
// away from the mesh's centre.
inline Vec3 fieldOutward(const Collider& col, const Vec3& local, const Vec3& g) {
  const float gl = g.norm();
  return gl > 1e-6f ? Vec3(g / gl) : Vec3(local - col.bvh->boundingSphere().p).normalized();
}

// Segment `seg`'s tip q moved out of the fields (see collision.h), then measured.
void fieldSegment(const SkeletonSegment& seg, Vec3& q, SurfaceContact& sc, SkeletonResult& res,
                  const Collider* cols, int ncol, std::array<CollisionScratch::Clearance, 2>& cache,
                  bool measure) {
  const Vec3& p = seg.p;
  const float len = seg.length, reach = seg.reach;
  bool clear = false;  // the last round found the tip clear of every field
  for (int round = 0; round < kFieldRounds; ++round) {
    const Vec3 e = q - p;
    const float el = e.norm();
    if (el > 1e-12f) q = p + (len / el) * e;
    bool moved = false;
    for (int c = 0; c < ncol; ++c) {
      const Collider& col = cols[c];
      if (col.field->empty()) continue;
      const Vec3 local = col.toLocal(q);
      Vec3 g;
      const float d = col.field->sample(local, g);
      if (d >= reach) continue;
      const Vec3 nl = fieldOutward(col, local, g);
      const Vec3 normal = col.R * nl;
      sc.normal = normal;
      sc.col = &col;
      // the segment turned about p (the tip moved ⊥ the segment) so that the tip gains the
      // shortfall along the gradient; a segment pointing into the surface is turned toward it
      const float shortfall = reach + kPushSlack - d;
      const Vec3 u = (q - p).normalized();
      const Vec3 t = normal - normal.dot(u) * u;
      const float tt = t.squaredNorm();
      q += tt > kTurnable ? Vec3((shortfall / tt) * t) : Vec3(shortfall * normal);
      sc.velocity = col.velocity(local - d * nl);
      moved = sc.touched = true;
    }
    if (!moved) {
      clear = true;
      break;
    }
  }
  if (sc.touched) {
    q = p + len * (q - p).normalized();
    // still inside: out as the exact collision turns (turnOutOfSurfaces), by the gradients.
    // Not when the last round found the tip at least its reach outside every field: the
    // length's restoring moved it by a rounding since, which leaves it outside
    if (!clear)
      q = turnOutOfSurfaces(
          p, q, len, ncol,
          [&](const Vec3& x, int c, Vec3& outward) {
            Vec3 g;
            if (cols[c].field->empty() || cols[c].field->sample(cols[c].toLocal(x), g) >= 0.0f ||
                !(g.squaredNorm() > 1e-12f))
              return false;
            outward = cols[c].R * g.normalized();
            return true;
          },
          [&](const Vec3& x, int c) {
            Vec3 g = Vec3::Zero();
            if (!cols[c].field->empty()) cols[c].field->sample(cols[c].toLocal(x), g);
            return g.squaredNorm() > 1e-12f ? Vec3(cols[c].R * g.normalized()) : Vec3(Vec3::Zero());
          });
  }
  if (measure) measureFieldNode(seg.node, q, cols, ncol, 0, cache, res);
}

// The field collision of the segment ending at `node` (the index-th of its skeleton), one by
// one: moved out, measured, its node given its response.
void fieldNode(const SkeletonPool& pool, NodeState& ns, int node, int index, const Collider* cols,
               int ncol, const CollisionParams& P,
               std::array<CollisionScratch::Clearance, 2>& cache, SkeletonResult& res) {
  walkNode(
      pool, ns, node, index, cols, ncol, P,
      [&](const SkeletonSegment& seg, Vec3& q, SurfaceContact& sc, SkeletonResult& r) {
        fieldSegment(seg, q, sc, r, cols, ncol, cache, P.measure);
      },
      res);
}

// The field's trilinear value at eight points (the mesh's frame), +band off the grid.
F8 sampleField8(const DistanceField& field, const F8& x, const F8& y, const F8& z) {
  float xs[8], ys[8], zs[8], d[8];
  std::memcpy(xs, &x, sizeof xs);
  std::memcpy(ys, &y, sizeof ys);
  std::memcpy(zs, &z, sizeof zs);
  field.sample8(xs, ys, zs, d);
  F8 out;
  std::memcpy(&out, d, sizeof out);
  return out;
}

// Head and body by their distance fields for up to eight skeletons at once (skel[0 .. count),
// one a lane), root outward. A node whose field value (after its length is restored from its
// final parent) is at least its reach on every mesh is left where it is: its measurement's
// first test and its velocity response run in lanes. The rest take fieldNode, one by one. A
// lane computes what fieldNode would (the same arithmetic, to rounding): the result depends on
// the skeleton and its inputs, not on which lanes it shares.
SkeletonResult fieldsForSkeletons(const SkeletonPool& pool, NodeState& ns, const int* skel,
                                  int count, const Collider* cols, int ncol,
                                  const CollisionParams& P,
                                  std::array<CollisionScratch::Clearance, 2>& cache) {
  SkeletonResult res;
  int o[8], n[8], most = 0;
  for (int q = 0; q < 8; ++q) {
    const int s = skel[q < count ? q : 0];  // spare lanes repeat the first (never written)
    o[q] = pool.node_offset[s];
    n[q] = q < count ? pool.nodeCount(s) : 0;
    most = std::max(most, n[q]);
  }
  for (int i = 1; i < most; ++i) {
    // the lanes whose skeleton has ended (or that have none) read a live lane's node
    int live = 0;
    while (n[live] <= i) ++live;
    int node[8];
    F8 px, py, pz, qx, qy, qz, len, reach;
    for (int q = 0; q < 8; ++q) {
      node[q] = i < n[q] ? o[q] + i : o[live] + i;
      const int k = node[q];
      px[q] = ns.px[k - 1], py[q] = ns.py[k - 1], pz[q] = ns.pz[k - 1];
      qx[q] = ns.px[k], qy[q] = ns.py[k], qz[q] = ns.pz[k];
      len[q] = pool.segment_length[k - 1];
      reach[q] = segmentReach(pool, ns, k, i, P);
    }
    // the length from the final parent
    const F8 ex = qx - px, ey = qy - py, ez = qz - pz;
    F8 el;
    for (int q = 0; q < 8; ++q) el[q] = std::sqrt(ex[q] * ex[q] + ey[q] * ey[q] + ez[q] * ez[q]);
    const I8 long_enough = el > 1e-12f;
    const F8 f = long_enough ? len / el : F8{} + 1.0f;
    const F8 rx = px + f * ex, ry = py + f * ey, rz = pz + f * ez;
    // near a surface (by the field), or not a lane this time
    I8 near = I8{} + 0;
    for (int q = 0; q < 8; ++q) near[q] = i < n[q] ? 0 : -1;
    F8 lx[2], ly[2], lz[2];
    for (int c = 0; c < ncol; ++c) {
      const Collider& col = cols[c];
      const F8 wx = rx - col.T.x(), wy = ry - col.T.y(), wz = rz - col.T.z();
      lx[c] = col.R(0, 0) * wx + col.R(1, 0) * wy + col.R(2, 0) * wz;
      ly[c] = col.R(0, 1) * wx + col.R(1, 1) * wy + col.R(2, 1) * wz;
      lz[c] = col.R(0, 2) * wx + col.R(1, 2) * wy + col.R(2, 2) * wz;
      if (col.field->empty()) continue;
      near |= sampleField8(*col.field, lx[c], ly[c], lz[c]) < reach;
    }
    // the measurement's first test: moved less than the clearance last measured
    unsigned measured[8] = {};
    for (int c = 0; c < ncol; ++c) {
      const CollisionScratch::Clearance& cl = cache[c];
      F8 dist, bx, by, bz;
      for (int q = 0; q < 8; ++q) {
        const int k = node[q];
        dist[q] = cl.distance[k];
        bx[q] = cl.b[k].x(), by[q] = cl.b[k].y(), bz[q] = cl.b[k].z();
      }
      const F8 mx = lx[c] - bx, my = ly[c] - by, mz = lz[c] - bz;
      F8 moved;
      for (int q = 0; q < 8; ++q)
        moved[q] = std::sqrt(mx[q] * mx[q] + my[q] * my[q] + mz[q] * mz[q]);
      const I8 still = (dist >= 0.0f) & (moved < dist);
      for (int q = 0; q < 8; ++q) measured[q] |= still[q] ? 1u << c : 0u;
    }
    // the velocity: no stretching speed relative to the parent
    F8 vx, vy, vz, wx, wy, wz;
    for (int q = 0; q < 8; ++q) {
      const int k = node[q];
      vx[q] = ns.vx[k], vy[q] = ns.vy[k], vz[q] = ns.vz[k];
      wx[q] = ns.vx[k - 1], wy[q] = ns.vy[k - 1], wz[q] = ns.vz[k - 1];
    }
    const F8 dx = rx - px, dy = ry - py, dz = rz - pz;
    F8 dl;
    for (int q = 0; q < 8; ++q) dl[q] = std::sqrt(dx[q] * dx[q] + dy[q] * dy[q] + dz[q] * dz[q]);
    const F8 inv = dl > 0.0f ? 1.0f / dl : F8{} + 1.0f;
    const F8 ux = dx * inv, uy = dy * inv, uz = dz * inv;
    const F8 stretch = (vx - wx) * ux + (vy - wy) * uy + (vz - wz) * uz;
    const F8 nvx = vx - ux * stretch, nvy = vy - uy * stretch, nvz = vz - uz * stretch;
    for (int q = 0; q < 8; ++q) {
      if (i >= n[q]) continue;
      const int k = node[q];
      if (near[q]) {
        fieldNode(pool, ns, k, i, cols, ncol, P, cache, res);
        continue;
      }
      ns.px[k] = rx[q], ns.py[k] = ry[q], ns.pz[k] = rz[q];
      ns.vx[k] = nvx[q], ns.vy[k] = nvy[q], ns.vz[k] = nvz[q];
      keepOrClearContact(ns, k, Vec3(rx[q], ry[q], rz[q]), cols, ncol);
      if (P.measure && measured[q] != (1u << ncol) - 1)
        measureFieldNode(k, Vec3(rx[q], ry[q], rz[q]), cols, ncol, measured[q], cache, res);
    }
  }
  return res;
}

// Head and body by their distance fields for one strip, root outward: the segment's three
// lines (meshesForStrip: the centre with the strip's reach, the drawn edges with a quarter of
// the offset) sampled at their tip ends and midpoints. Each round gathers what every sample
// nearer than its reach needs of the tip (its shortfall over where along the segment it lies,
// along the field's gradient) and makes one move that gives each what it needs, the largest
// first and each other's remainder along its own gradient after it, as meshesForStrip does
// (one sample a round left strips of fig1 with an edge 24 mm inside the head); then a sample
// still inside is lifted out, eight times at most (liftTip: turning the segment, where pushing
// the tip along the gradient and restoring the length undid the push on a strip coming down
// onto the shoulders), and the tip node measured as fieldSegment does.
SkeletonResult fieldsForStrip(const SkeletonPool& pool, NodeState& ns, int s, const Mat3& head_R,
                              const Collider* cols, int ncol, const CollisionParams& P,
                              std::array<CollisionScratch::Clearance, 2>& cache) {
  Frame frame = rootFrame(pool, s, head_R);
  const int o = pool.node_offset[s];
  Vec3 base_w = frame.toWorld(pool.half_width[o]);
  const float edge_reach = 0.25f * P.offset;
  const auto widthAt = [&](const Vec3& p, const Vec3& q, int node) {
    const Frame f = transportFrame(frame, (q - p).normalized());
    const Vec3 w = f.toWorld(pool.half_width[node]);
    return Vec3(w - w.dot(f.z) * f.z);
  };
  // sample j of segment p → q (its tip's drawn half width w): the three lines' tip ends
  // (j < 3), then their midpoints, and how far along the segment it lies
  const auto samplePoint = [&](int j, const Vec3& p, const Vec3& q, const Vec3& w, float& along) {
    const float k = static_cast<float>(j % 3 - 1);
    along = j < 3 ? 1.0f : 0.5f;
    return j < 3 ? Vec3(q + k * w) : Vec3(0.5f * (p + q) + 0.5f * k * (base_w + w));
  };
  // the field of collider c at x (world): its value, and the outward normal (world)
  const auto fieldAt = [&](const Collider& col, const Vec3& x, Vec3& normal, Vec3& on_surface) {
    const Vec3 local = col.toLocal(x);
    Vec3 g;
    const float dist = col.field->sample(local, g);
    const Vec3 nl = fieldOutward(col, local, g);
    normal = col.R * nl;
    on_surface = local - dist * nl;
    return dist;
  };
  const auto resolve = [&](const SkeletonSegment& seg, Vec3& q, SurfaceContact& sc,
                           SkeletonResult& res) {
    const Vec3& p = seg.p;
    const float len = seg.length, reach = seg.reach;
    bool moved = false;
    for (int round = 0; round < kFieldRounds; ++round) {
      const Vec3 e = q - p;
      const float el = e.norm();
      if (el > 1e-12f) q = p + (len / el) * e;
      const Vec3 w = widthAt(p, q, seg.node);
      moved = false;
      for (int c = 0; c < ncol; ++c) {
        const Collider& col = cols[c];
        if (col.field->empty()) continue;
        struct Need {
          Vec3 normal, on_surface;
          float amount;  // m of the tip, along the normal
          bool edge;
        };
        Need needs[6];
        int count = 0, largest = -1;
        for (int j = 0; j < (seg.index == 1 ? 3 : 6); ++j) {
          float along;
          const Vec3 x = samplePoint(j, p, q, w, along);
          Vec3 normal, on_surface;
          const float dist = fieldAt(col, x, normal, on_surface);
          // the centre keeps the strip's reach, the drawn edges a quarter of the offset (as
          // meshesForStrip)
          const float need = j % 3 == 1 ? reach : std::min(edge_reach, reach);
          if (dist >= need) continue;
          needs[count] = {normal, on_surface, (need + kPushSlack - dist) / along, j % 3 != 1};
          if (largest < 0 || needs[count].amount > needs[largest].amount) largest = count;
          ++count;
        }
        if (count == 0) continue;
        Vec3 dq = needs[largest].amount * needs[largest].normal;
        for (int k = 0; k < count; ++k) {
          const float rest = needs[k].amount - dq.dot(needs[k].normal);
          if (k != largest && rest > 0.0f) dq += rest * needs[k].normal;
        }
        q += dq;
        sc.normal = needs[largest].normal;
        sc.velocity = col.velocity(needs[largest].on_surface);
        sc.col = &col;
        sc.stick = sc.stick || needs[largest].edge;
        moved = sc.touched = true;
      }
      if (!moved) break;
    }
    q = p + len * (q - p).normalized();
    if (moved) {
      // the rounds ended with a move: a sample (the tip node, an end of its drawn width, a
      // midpoint) still inside is put back on the surface (the segment turned about p, its
      // length kept, liftTip), eight times at most
      for (int mend = 0; mend < 8; ++mend) {
        const Vec3 w = widthAt(p, q, seg.node);
        bool inside = false;
        for (int c = 0; c < ncol; ++c) {
          if (cols[c].field->empty()) continue;
          for (int j = 0; j < (seg.index == 1 ? 3 : 6); ++j) {
            float along;
            const Vec3 x = samplePoint(j, p, q, w, along);
            Vec3 normal, on_surface;
            const float dist = fieldAt(cols[c], x, normal, on_surface);
            if (dist >= 0.0f) continue;
            q = liftTip(p, q, len, normal,
                        normal.dot(q) + (edge_reach + kPushSlack - dist) / along);
            inside = true;
          }
        }
        if (!inside) break;
      }
    }
    if (P.measure) measureFieldNode(seg.node, q, cols, ncol, 0, cache, res);
  };
  SkeletonResult res;
  const int n = pool.nodeCount(s);
  for (int i = 1; i < n; ++i) {
    walkNode(pool, ns, o + i, i, cols, ncol, P, resolve, res);
    const Vec3 e = ns.position(o + i) - ns.position(o + i - 1);
    const float l = e.norm();
    if (l > 1e-12f) frame = transportFrame(frame, e / l);
    base_w = frame.toWorld(pool.half_width[o + i]);
    base_w -= base_w.dot(frame.z) * frame.z;
  }
  return res;
}

}  // namespace

}  // namespace hairlod::collide
