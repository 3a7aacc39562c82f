#include "style/sag_free.h"

#include <algorithm>
#include <cmath>

#include "core/rod_energy.h"

namespace hairlod::style {
namespace {

// What the head gives a node at p (head frame) loaded by R: nothing off the shell or where R
// pulls away from the head; else the normal part of R cancelled and the tangential part as
// far as friction holds it.
rod::V3<double> contactForce(const SagFreeSupport& s, const Vec3& p, const rod::V3<double>& R,
                             SagFreeStats& st) {
  using D3 = rod::V3<double>;
  const Vec3 q = (p - s.center).cwiseQuotient(s.radii);
  const float f = q.norm();
  const Vec3 grad = q.cwiseQuotient(s.radii);
  // distance outside the ellipsoid, to first order: (f − 1)/|∇f|
  if (!(f > 0) || !(grad.norm() > 0)) return D3{0, 0, 0};
  const float dist = (f - 1.0f) * f / grad.norm();
  if (dist > s.shell) return D3{0, 0, 0};
  const Vec3 nf = grad.normalized();
  const D3 n{nf.x(), nf.y(), nf.z()};
  const double rn = dot(R, n);
  if (!(rn < 0)) return D3{0, 0, 0};
  const D3 rt = R - n * rn;
  const double t = std::sqrt(dot(rt, rt)), hold = -double(s.friction) * rn;
  ++st.supported;
  return n * (-rn) - rt * (t > hold ? hold / t : 1.0);
}

}  // namespace

SagFreeSupport headSupport(const Head& head, const PhysicsDesc& physics) {
  SagFreeSupport s;
  s.center = head.ellipsoid_center;
  s.radii = head.ellipsoid_radii;
  s.shell = physics.collision_offset + 0.02f;
  s.friction = physics.friction;
  return s;
}

SagFreeStats solveSagFree(SkeletonPool& pool, const PhysicsDesc& ph, const Vec3& gravity, float cap,
                          const SagFreeSupport& support) {
  using D3 = rod::V3<double>;
  auto d3 = [](const Vec3& v) { return D3{v.x(), v.y(), v.z()}; };
  SagFreeStats st;
  pool.rest_target.resize(pool.rest_direction.size());
  for (std::size_t k = 0; k < pool.rest_direction.size(); ++k)
    pool.rest_target[k] = rod::bendOf(pool.rest_direction[k]);
  const D3 g = d3(gravity);
  const double w = double(ph.k_theta) - ph.k_phi;
  double sum_change = 0;
  int joints = 0;
  D3 d[kMaxNodes], x[kMaxNodes];
  rod::Frames<double> fr;
  D3 a[kMaxNodes];
  for (int s = 0; s < pool.skeleton_count; ++s) {
    const int o = pool.node_offset[s], n = pool.nodeCount(s), ns = n - 1;
    ++st.skeletons;
    if (ns < 1) continue;
    double L[kMaxNodes];
    for (int i = 0; i < n; ++i) x[i] = d3(pool.rest_position[o + i]);
    for (int i = 0; i < ns; ++i) {
      const D3 e = x[i + 1] - x[i];
      L[i] = std::sqrt(std::max(dot(e, e), 1e-24));
      d[i] = e * (1.0 / L[i]);
    }
    rod::walkFrames(ns, d, d3(pool.root_tangent[s]), d3(pool.root_normal[s]), fr,
                    [&](int i, const D3& ai) { a[i] = ai; });
    D3 Ub{0, 0, 0}, Zb{0, 0, 0};
    D3 eb_next{0, 0, 0}, d_next{0, 0, 0};
    double T_next = 0;
    for (int i = ns - 1; i >= 0; --i) {
      D3 R = eb_next + d_next * T_next + g * double(pool.node_mass[o + i + 1]);
      if (support.shell > 0) R = R + contactForce(support, pool.rest_position[o + i + 1], R, st);
      const D3& di = d[i];
      const double T = dot(di, R);
      const D3 eb_target = R - di * T;
      rod::JointAdjoint<double> r = rod::transportAdjoint(i, d, fr, Ub, Zb);
      const D3 known = r.db - di * dot(di, r.db);
      const D3 G = eb_target * L[i] - known;  // ⊥ d_i: F_i g_i, the joint's share
      const D3& U = fr.U[i];
      const D3& Z = fr.Z[i];
      const D3 Y = cross(Z, U);
      // the joint's ∂E/∂a (⊥ a), then its bend-space gradient: the bend map is conformal,
      // 2/(1 + a_z) times a rotation, so g_κ = (∂κ/∂a) g_a / (2/(1 + a_z))²
      const D3 ga{dot(U, G), dot(Y, G), dot(Z, G)};
      const double sc = rod::bendScale(a[i]);
      D3 gk = rod::bendTangent(a[i], ga) * (1.0 / (sc * sc));
      // κ̄ = κ − K⁻¹ g_κ, K = k I + w q qᵀ as the joint holds it (rod::poolJoint; its q is
      // zero at the root)
      const rod::Joint<double> j = rod::poolJoint(pool, ph, o + i, i == 0);
      const double k = j.k;
      const D3& q = j.aniso;
      D3 change{0, 0, 0};
      if (k > 0) {
        const double qq = dot(q, q);
        const double beta = (k + w * qq) > 0 ? w / (k + w * qq) : 0.0;
        change = (gk - q * (beta * dot(q, gk))) * (1.0 / k);
        const double len = std::sqrt(dot(change, change));
        if (len > cap) {
          // the joint holds what it can
          change = change * (cap / len);
          gk = rod::jointStiffness(j, w, change);
          ++st.capped;
        }
      } else {
        gk = D3{0, 0, 0};
      }
      const D3 gi = rod::bendAdjoint(a[i], gk);
      rod::addJointAdjoint(i, d, fr, gi, r);
      Ub = r.Ua;
      Zb = r.Za;
      // what joint i now gives segment i (the target where nothing was capped)
      eb_next = (r.db - di * dot(di, r.db)) * (1.0 / L[i]);
      d_next = di;
      T_next = T;
      const D3 rest = rod::bendOf(a[i]) - change;
      pool.rest_target[o + i] = Vec3(float(rest.x), float(rest.y), 0.0f);
      const float c = static_cast<float>(std::sqrt(dot(change, change)));
      st.max_target_change = std::max(st.max_target_change, c);
      sum_change += c;
      ++joints;
    }
  }
  st.joints = joints;
  st.mean_target_change = joints ? static_cast<float>(sum_change / joints) : 0.0f;
  return st;
}

}  // namespace hairlod::style
