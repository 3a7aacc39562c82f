#pragma once
// The skeleton's angular springs as an energy (paper §4.1, docs/ARCHITECTURE.md "Angular
// springs from an energy"), written once for every number type that needs it: float and
// double (the model builder's sag-free solve, `hairlod info`, tests) and the dynamics
// kernel's lanes (lanes::Floats<W>, one skeleton per lane).
//
// A skeleton of n nodes has ns = n − 1 segments with unit directions d_i. Joint i holds
// segment i against the frame F_i = (U_i, Y_i = Z_i × U_i, Z_i) it leaves from: the root
// frame (combing tangent, n × t, scalp normal) turned by the head for i = 0, else the frame
// of segment i − 1 carried from the root by parallel transport (Z_i = d_{i−1}). Its local
// direction a_i = F_iᵀ d_i is (sin φ cos θ, sin φ sin θ, cos φ) in the paper's angles, and
// its bend vector
//
//   κ_i = 2 (−a_y, a_x) / (1 + a_z)   (length 2 tan(φ/2), pointing along the bend's axis)
//
// is the discrete curvature binormal of discrete elastic rods (Bergou et al. 2008) in the
// joint's frame: a map of the sphere of directions onto the plane that is conformal (its
// derivative is s(a) = 2/(1 + a_z) times a rotation) and unbounded, so a joint can hold any
// torque. The joint's energy is
//
//   E_i = ½ c_i k_i |κ_i − κ̄_i|² + ½ c_i w ((κ_i − κ̄_i)·q_i)²,   c_i = 1 / s(r_i)²
//
// with κ̄_i the rest bend (the styled direction's, or the sag-free one), k_i = k_root at the
// root and k_φ elsewhere, q_i = (r_x, r_y) / max(|r_xy|, s0) the azimuthal direction in the
// bend plane of the styled rest direction r_i (zero at the root) and w = k_θ − k_φ: a change
// of the bend costs k_φ, a turn of its azimuth k_θ (as arc), and a straight rest direction has
// no azimuth. c_i = ((1 + r_z)/2)² = cos⁴(φ0/2) makes those the paper's angular stiffnesses
// at the styled direction, whatever its bend (without it a joint bent φ0 at rest would be
// 1/cos⁴(φ0/2) stiffer: 2.2× at 70°). E = Σ E_i depends on the positions alone (the transport is a
// function of them), so the spring forces −∂E/∂x are exact, conservative, sum to zero over the
// nodes and vanish at the rest shape, a minimum (E ≥ 0 = E(rest)). The gradient is taken by
// reverse-mode differentiation through the transport, O(n) per skeleton (springGradient). A fold
// beyond about 160° (1 + a_z < 0.05) is clamped, like the transport.

#include <algorithm>
#include <cmath>

#include "core/lanes.h"
#include "core/model.h"

namespace hairlod::rod {

/// A 3-vector of any number type T (float, double or lanes).
template <class T>
struct V3 {
  T x, y, z;
};
template <class T>
inline V3<T> operator+(const V3<T>& a, const V3<T>& b) {
  return {a.x + b.x, a.y + b.y, a.z + b.z};
}
template <class T>
inline V3<T> operator-(const V3<T>& a, const V3<T>& b) {
  return {a.x - b.x, a.y - b.y, a.z - b.z};
}
template <class T>
inline V3<T> operator-(const V3<T>& a) {
  return {-a.x, -a.y, -a.z};
}
template <class T, class S>
inline V3<T> operator*(const V3<T>& a, S s) {
  return {a.x * s, a.y * s, a.z * s};
}
template <class T, class S>
inline V3<T> operator*(S s, const V3<T>& a) {
  return {a.x * s, a.y * s, a.z * s};
}
template <class T>
inline T dot(const V3<T>& a, const V3<T>& b) {
  return a.x * b.x + a.y * b.y + a.z * b.z;
}
template <class T>
inline V3<T> cross(const V3<T>& a, const V3<T>& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}

// the few functions the transport needs, for each number type
inline float rmax(float a, float b) {
  return std::max(a, b);
}
inline double rmax(double a, double b) {
  return std::max(a, b);
}
template <lanes::FloatLanes L>
inline L rmax(L a, L b) {
  return lanes::vmax(a, b);
}
inline float rrsqrt(float a) {
  return 1.0f / std::sqrt(a);
}
inline double rrsqrt(double a) {
  return 1.0 / std::sqrt(a);
}
template <lanes::FloatLanes L>
inline L rrsqrt(L a) {
  return lanes::vrsqrt(a);
}
/// 1 where x > 0, else 0.
inline float rpositive(float x) {
  return x > 0 ? 1.0f : 0.0f;
}
inline double rpositive(double x) {
  return x > 0 ? 1.0 : 0.0;
}
template <lanes::FloatLanes L>
inline L rpositive(L x) {
  return x > 0.0f ? L{} + 1.0f : L{};
}
inline bool rany(bool b) {
  return b;
}
template <lanes::IntLanes I>
inline bool rany(I m) {
  for (int l = 0; l < lanes::kWidth<I>; ++l)
    if (m[l]) return true;
  return false;
}

/// The azimuthal direction q of a styled rest direction r in the bend plane (docs above);
/// zero at the root.
inline Vec3 azimuthDirection(const Vec3& r, bool root) {
  constexpr float kS0 = 0.1f;  // below sin φ0 = 0.1 the azimuth fades out
  if (root) return Vec3::Zero();
  const float s = std::sqrt(r.x() * r.x() + r.y() * r.y());
  return Vec3(r.x(), r.y(), 0.0f) / std::max(s, kS0);
}

/// c = ((1 + r_z)/2)², the joint's stiffness in bend units over its angular stiffness at the
/// styled direction r (1/s(r)², s unclamped: a rest folded past the clamp is as soft as the
/// clamp's), docs above.
inline float restStiffnessFactor(const Vec3& r) {
  const float h = 0.5f * std::max(1.0f + r.z(), kTransportMinDen);
  return h * h;
}

/// 2 / (1 + a_z), clamped like the transport, and whether the clamp is off (1) or on (0).
template <class T>
inline T bendScale(const V3<T>& a, T* unclamped = nullptr) {
  const T den = 1.0f + a.z;
  if (unclamped) *unclamped = rpositive(den - kTransportMinDen);
  return 2.0f / rmax(den, T{} + kTransportMinDen);
}
/// The bend vector κ of a local direction a, (κx, κy, 0).
template <class T>
inline V3<T> bendOf(const V3<T>& a) {
  const T inv = bendScale(a);
  return {-a.y * inv, a.x * inv, T{}};
}
inline Vec3 bendOf(const Vec3& a) {
  const V3<float> k = bendOf(V3<float>{a.x(), a.y(), a.z()});
  return {k.x, k.y, 0.0f};
}
/// δκ = (∂κ/∂a) δa at a.
template <class T>
inline V3<T> bendTangent(const V3<T>& a, const V3<T>& da) {
  T pos;
  const T inv = bendScale(a, &pos);
  const T kx = -a.y * inv, ky = a.x * inv;
  const T dz = da.z * inv * 0.5f * pos;
  return {-da.y * inv - kx * dz, da.x * inv - ky * dz, T{}};
}
/// (∂κ/∂a)ᵀ g_κ at a.
template <class T>
inline V3<T> bendAdjoint(const V3<T>& a, const V3<T>& gk) {
  T pos;
  const T inv = bendScale(a, &pos);
  const T kx = -a.y * inv, ky = a.x * inv;
  return {gk.y * inv, -gk.x * inv, -(gk.x * kx + gk.y * ky) * inv * 0.5f * pos};
}

/// Carries the frame axis u (⊥ z) from direction z onto d; cosb = 1 + z·d before the
/// clamp. Exact while the bend is below about 160°; beyond it the clamp and the
/// re-orthonormalisation keep u a unit vector ⊥ d.
template <class T>
inline V3<T> transport(const V3<T>& u, const V3<T>& z, const V3<T>& d, T cosb) {
  const T den = rmax(cosb, T{} + kTransportMinDen);
  V3<T> v = u - (z + d) * (dot(u, d) / den);
  if (rany(cosb < kTransportMinDen)) {
    v = v - d * dot(v, d);
    v = v * rrsqrt(rmax(dot(v, v), T{} + 1e-20f));
  }
  return v;
}

/// Per-joint constants: rest bend κ̄ and azimuthal direction q (in the joint's frame, z
/// components 0), stiffness k; w = k_θ − k_φ is shared.
template <class T>
struct Joint {
  V3<T> rest, aniso;
  T k;
};

/// Joint k of `pool` in double precision (root: the first joint of its skeleton): the rest
/// target, and the stiffness c (k_i I + w q qᵀ) of the docs above written as the kernel holds
/// it, k_i c I + w (√c q)(√c q)ᵀ, w = k_θ − k_φ passed apart.
inline Joint<double> poolJoint(const SkeletonPool& pool, const PhysicsDesc& ph, int k, bool root) {
  const Vec3& r = pool.rest_direction[k];
  const double c = restStiffnessFactor(r);
  const Vec3 rest = pool.rest_target.empty() ? bendOf(r) : pool.rest_target[k];
  const Vec3 q = azimuthDirection(r, root);
  const double sc = std::sqrt(c);
  Joint<double> j;
  j.rest = {rest.x(), rest.y(), rest.z()};
  j.aniso = {q.x() * sc, q.y() * sc, q.z() * sc};
  j.k = (root ? ph.k_root : ph.k_phi) * c;
  return j;
}

/// K g for the joint's stiffness K = k I + w q qᵀ (bend space).
template <class T>
inline V3<T> jointStiffness(const Joint<T>& j, T w, const V3<T>& e) {
  return e * j.k + j.aniso * (w * dot(e, j.aniso));
}
/// ∂E_i/∂a for a local direction a.
template <class T>
inline V3<T> jointGradient(const V3<T>& a, const Joint<T>& j, T w) {
  return bendAdjoint(a, jointStiffness(j, w, bendOf(a) - j.rest));
}
template <class T>
inline T jointEnergy(const V3<T>& a, const Joint<T>& j, T w) {
  const V3<T> e = bendOf(a) - j.rest;
  const T eq = dot(e, j.aniso);
  return 0.5f * (j.k * dot(e, e) + w * eq * eq);
}
/// The Gauss–Newton stiffness of the joint in local directions: (∂κ/∂a)ᵀ K (∂κ/∂a) δa.
template <class T>
inline V3<T> jointStiffnessTimes(const V3<T>& a, const Joint<T>& j, T w, const V3<T>& da) {
  return bendAdjoint(a, jointStiffness(j, w, bendTangent(a, da)));
}

/// Frames met on the way out (per joint i: U_i, Z_i, 1 + Z_i·d_i), kept for the way back.
template <class T, int N = kMaxNodes>
struct Frames {
  V3<T> U[N], Z[N];
  T cosb[N];
};

/// Walks the frames from the root frame (u0, z0) along the unit directions d[0..ns), storing
/// them in fr and handing each joint's local direction to visit(i, a).
template <class T, class Visit, int N>
inline void walkFrames(int ns, const V3<T>* d, V3<T> u, V3<T> z, Frames<T, N>& fr, Visit&& visit) {
  for (int i = 0; i < ns; ++i) {
    const V3<T> y = cross(z, u);
    const V3<T>& di = d[i];
    const T zd = dot(z, di);
    fr.U[i] = u;
    fr.Z[i] = z;
    fr.cosb[i] = 1.0f + zd;
    visit(i, V3<T>{dot(u, di), dot(y, di), zd});
    u = transport(u, z, di, fr.cosb[i]);
    z = di;
  }
}

/// One joint of the way back (backPropagate): given the adjoints (Ub, Zb) of the frame
/// leaving joint i, the adjoint of d_i and those of the frame entering it, with the joint's
/// own energy left out (addJointAdjoint adds it; both are linear).
template <class T>
struct JointAdjoint {
  V3<T> db, Ua, Za;
};
template <class T, int N>
inline JointAdjoint<T> transportAdjoint(int i, const V3<T>* d, const Frames<T, N>& fr,
                                        const V3<T>& Ub, const V3<T>& Zb) {
  const V3<T>& di = d[i];
  const V3<T>& U = fr.U[i];
  const V3<T>& Z = fr.Z[i];
  // the frame leaving joint i: Z_{i+1} = d_i, U_{i+1} = U − (Z + d)·α/c, α = U·d
  const T c = rmax(fr.cosb[i], T{} + kTransportMinDen);
  const T inv_c = 1.0f / c;
  const T alpha = dot(U, di);
  const V3<T> s = Z + di;
  const T sigma = dot(Ub, s);
  JointAdjoint<T> r;
  r.Ua = Ub - di * (sigma * inv_c);
  r.Za = Ub * (-alpha * inv_c);
  r.db = Zb - U * (sigma * inv_c) + r.Za;
  // ∂c/∂(Z·d) is 0 where the clamp acts
  const T dc = sigma * alpha * inv_c * inv_c * rpositive(fr.cosb[i] - kTransportMinDen);
  r.db = r.db + Z * dc;
  r.Za = r.Za + di * dc;
  return r;
}
/// Adds joint i's energy, g = ∂E_i/∂a_i with a = (U·d, Y·d, Z·d) and Y = Z × U, to r.
template <class T, int N>
inline void addJointAdjoint(int i, const V3<T>* d, const Frames<T, N>& fr, const V3<T>& g,
                            JointAdjoint<T>& r) {
  const V3<T>& di = d[i];
  const V3<T>& U = fr.U[i];
  const V3<T>& Z = fr.Z[i];
  const V3<T> Y = cross(Z, U);
  const V3<T> Yb = di * g.y;
  r.db = r.db + U * g.x + Y * g.y + Z * g.z;
  r.Ua = r.Ua + di * g.x + cross(Yb, Z);
  r.Za = r.Za + di * g.z + cross(U, Yb);
}

/// The way back: given g[i] = ∂E/∂a_i for every joint (walkFrames' order), accumulates
/// −∂E/∂x into force[0..ns] (node i+1 gets −ē_i, node i +ē_i). invL[i] = 1/|e_i|.
template <class T, int N>
inline void backPropagate(int ns, const V3<T>* d, const T* invL, const Frames<T, N>& fr,
                          const V3<T>* g, V3<T>* force) {
  V3<T> Ub{T{}, T{}, T{}}, Zb{T{}, T{}, T{}};  // adjoints of the frame leaving joint i
  for (int i = ns - 1; i >= 0; --i) {
    JointAdjoint<T> r = transportAdjoint(i, d, fr, Ub, Zb);
    addJointAdjoint(i, d, fr, g[i], r);
    // d = e/|e|
    const V3<T>& di = d[i];
    const V3<T> eb = (r.db - di * dot(di, r.db)) * invL[i];
    force[i + 1] = force[i + 1] - eb;
    force[i] = force[i] + eb;
    Ub = r.Ua;
    Zb = r.Za;
  }
}

/// The forward (tangent) pass: the change δa_i of every joint's local direction for node
/// moves y[0..ns] (the root frame held), from the frames fr of walkFrames at the same shape.
/// visit(i, δa_i) in order. With backPropagate of g_i = K_i δa_i this is the Gauss–Newton
/// product Σ J_iᵀ K_i J_i y, the springs' exact stiffness at the rest shape.
template <class T, class Visit, int N>
inline void jointTangents(int ns, const V3<T>* d, const T* invL, const Frames<T, N>& fr,
                          const V3<T>* y, Visit&& visit) {
  V3<T> dU{T{}, T{}, T{}}, dZ{T{}, T{}, T{}};
  for (int i = 0; i < ns; ++i) {
    const V3<T>& di = d[i];
    const V3<T>& U = fr.U[i];
    const V3<T>& Z = fr.Z[i];
    const V3<T> Y = cross(Z, U);
    const V3<T> de = y[i + 1] - y[i];
    const V3<T> dd = (de - di * dot(di, de)) * invL[i];
    const V3<T> dY = cross(dZ, U) + cross(Z, dU);
    const T dalpha = dot(dU, di) + dot(U, dd);
    visit(i, V3<T>{dalpha, dot(dY, di) + dot(Y, dd), dot(dZ, di) + dot(Z, dd)});
    // the transport's tangent: U' = U − (Z + d) α / c
    const T c = rmax(fr.cosb[i], T{} + kTransportMinDen);
    const T inv_c = 1.0f / c;
    const T alpha = dot(U, di);
    const V3<T> s = Z + di;
    const T dc = (dot(dZ, di) + dot(Z, dd)) * rpositive(fr.cosb[i] - kTransportMinDen);
    dU = dU - (dZ + dd) * (alpha * inv_c) - s * (dalpha * inv_c) + s * (alpha * dc * inv_c * inv_c);
    dZ = dd;
  }
}

/// The springs' energy of one skeleton and its forces −∂E/∂x added to force[0..n): the
/// positions x[0..n), the root frame (u0, z0), joint(i) the constants of joint i.
template <class T, class JointFn>
inline T springGradient(int n, const V3<T>* x, const V3<T>& u0, const V3<T>& z0, JointFn joint, T w,
                        V3<T>* force) {
  const int ns = n - 1;
  V3<T> d[kMaxNodes], g[kMaxNodes];
  T invL[kMaxNodes];
  for (int i = 0; i < ns; ++i) {
    const V3<T> e = x[i + 1] - x[i];
    invL[i] = rrsqrt(rmax(dot(e, e), T{} + 1e-18f));
    d[i] = e * invL[i];
  }
  Frames<T> fr;
  T energy{};
  walkFrames(ns, d, u0, z0, fr, [&](int i, const V3<T>& a) {
    const Joint<T> j = joint(i);
    energy = energy + jointEnergy(a, j, w);
    g[i] = jointGradient(a, j, w);
  });
  backPropagate(ns, d, invL, fr, g, force);
  return energy;
}

}  // namespace hairlod::rod
