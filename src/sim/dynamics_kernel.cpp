// The dynamics kernel. This file is compiled once per instruction set (see
// src/sim/CMakeLists.txt): HAIRLOD_KERNEL_NS names the namespace and HAIRLOD_SIMD_WIDTH
// the lanes per vector (8 for AVX2, 16 for AVX-512). dynamics.cpp picks one at run time.
#include <algorithm>
#include <cmath>
#include <cstring>

#include "core/rod_energy.h"
#include "sim/dynamics_kernel.h"
#include "sim/simd.h"

#ifndef HAIRLOD_KERNEL_NS
#error "HAIRLOD_KERNEL_NS must be defined"
#endif

namespace hairlod::sim::HAIRLOD_KERNEL_NS {
namespace {

using V = FloatV;

// kW 3-vectors (core/rod_energy.h)
using V3 = rod::V3<V>;
// 3x3 matrix (broadcast to all lanes) times per-lane vector
inline V3 mul(const Mat3d& M, const V3& p) {
  auto r = [&](int i) {
    return p.x * static_cast<float>(M(i, 0)) + p.y * static_cast<float>(M(i, 1)) +
           p.z * static_cast<float>(M(i, 2));
  };
  return {r(0), r(1), r(2)};
}
inline V3 mulT(const Mat3d& M, const V3& p) {
  auto r = [&](int i) {
    return p.x * static_cast<float>(M(0, i)) + p.y * static_cast<float>(M(1, i)) +
           p.z * static_cast<float>(M(2, i));
  };
  return {r(0), r(1), r(2)};
}
inline V3 splat3(const Vec3d& v) {
  return {splat(static_cast<float>(v.x())), splat(static_cast<float>(v.y())),
          splat(static_cast<float>(v.z()))};
}

// Node arrays of one block, node-major: a[i] holds node i of every lane.
struct Nodes {
  V3 a[kMaxNodes];
};

// Per-block constants gathered from the model.
struct BlockConsts {
  int n = 0;
  const float* rest_base = nullptr;  // the pack's first lane in SkeletonPool::block_consts
  V3 root_p, root_n, root_t;         // head frame

  static V load(const float* p) {
    V v;
    std::memcpy(&v, p, sizeof(V));
    return v;
  }
  const float* at(int i, int comp) const { return rest_base + (kBlockConsts * i + comp) * kLanes; }
  // rest target of joint i in its frame (core/rod_energy.h)
  V3 rest(int i) const { return {load(at(i, 0)), load(at(i, 1)), load(at(i, 2))}; }
  // rest length of segment i
  V len(int i) const { return load(at(i, 3)); }
  // azimuthal direction of joint i in its frame
  V3 aniso(int i) const { return {load(at(i, 4)), load(at(i, 5)), load(at(i, 6))}; }
  // mass of node i
  V mass(int i) const { return load(at(i, 7)); }
  // joint i's rest stiffness factor (rod::restStiffnessFactor)
  V stiff(int i) const { return load(at(i, 8)); }
};

// Parameters shared by every block.
struct Params {
  float k_phi, k_theta, k_root, damping, drag, friction;
  bool implicit;  // linearly implicit Euler instead of RK4
  Vec3 gravity;
};

// The root's world state at one stage time.
struct Root {
  V3 p, v, acc, n, t;
  V3 omega;  // head angular velocity
};

inline Root rootAt(const BlockConsts& c, const HeadKinematics& k) {
  Root r;
  const V3 T = splat3(k.T), dT = splat3(k.dT), ddT = splat3(k.ddT);
  r.p = mul(k.R, c.root_p) + T;
  r.v = mul(k.dR, c.root_p) + dT;
  r.acc = mul(k.ddR, c.root_p) + ddT;
  r.n = mul(k.R, c.root_n);
  r.t = mul(k.R, c.root_t);
  r.omega = splat3(k.omega);
  return r;
}

// Wind velocity at x (the same sum as WindField::sample, kW at a time).
inline V3 windAt(const WindField& w, const V3& x) {
  V3 r{splat(w.steady.x()), splat(w.steady.y()), splat(w.steady.z())};
  for (int k = 0; k < w.waves; ++k) {
    const Vec3& kv = w.wave_vector[k];
    const V s = vsin(x.x * kv.x() + x.y * kv.y() + x.z * kv.z() + w.phase[k]);
    r.x += s * w.amplitude[k].x();
    r.y += s * w.amplitude[k].y();
    r.z += s * w.amplitude[k].z();
  }
  return r;
}

// Scratch of one force evaluation.
struct Scratch {
  V3 d[kMaxNodes];  // unit segment directions
  V L[kMaxNodes];   // current segment lengths
  V invL[kMaxNodes];
  V3 f[kMaxNodes];                               // applied (non-constraint) forces
  V3 g[kMaxNodes];                               // ∂E/∂a of each joint
  V3 a[kMaxNodes];                               // each joint's local direction
  V3 wind[kMaxNodes];                            // air velocity at each node, held over the frame
  V inv_mass[kMaxNodes];                         // 1/m per node (0 at the root: prescribed)
  V cp[kMaxNodes], rp[kMaxNodes], T[kMaxNodes];  // tridiagonal solve
  rod::Frames<V> fr;                             // the joints' frames
  V tension_rate;                                // max |T_j| / (L_j m), 1/s²
  // the contacts the last head pass left (NodeState): the outward normal and the point, in
  // the head's frame (cn, cpt: a zero normal for none) and in the body's (bn, bpt); whether any
  // lane of node i has one
  V3 cn[kMaxNodes], cpt[kMaxNodes], bn[kMaxNodes], bpt[kMaxNodes];
  bool contact[kMaxNodes];
  V3 support[kMaxNodes];  // the hair–hair support kept from the last volume pass, m/s²
};

// Joint i's stiffness k_i c_i in bend units (core/rod_energy.h).
inline V jointK(const Params& P, const BlockConsts& c, int i) {
  return splat(i == 0 ? P.k_root : P.k_phi) * c.stiff(i);
}

// Joint i's constants (core/rod_energy.h, rod::poolJoint in double).
template <bool kAniso>
inline rod::Joint<V> joint(const Params& P, const BlockConsts& c, int i) {
  rod::Joint<V> j;
  j.rest = c.rest(i);
  const V f = c.stiff(i);
  j.k = jointK(P, c, i);
  // c_i w q qᵀ = w (√c_i q)(√c_i q)ᵀ
  j.aniso = kAniso ? c.aniso(i) * vsqrt(f) : V3{splat(0), splat(0), splat(0)};
  return j;
}

// Accelerations of nodes 1..n-1 for positions x and velocities v (the root prescribed by
// r), handed to sink(i, a) in node order once each is known.
template <bool kAniso, class Sink>
void accelerations(const Params& P, const BlockConsts& c, const Nodes& x, const Nodes& v,
                   const Root& r, Scratch& s, Sink&& sink) {
  const int n = c.n;
  const int ns = n - 1;  // segments

  // segment directions; gravity and air drag toward the wind
  const V3 g{splat(P.gravity.x()), splat(P.gravity.y()), splat(P.gravity.z())};
  s.f[0] = {splat(0), splat(0), splat(0)};
  for (int i = 0; i < ns; ++i) {
    const V3 e = x.a[i + 1] - x.a[i];
    const V e2 = vmax(dot(e, e), splat(1e-18f));
    const V inv = vrsqrt(e2);
    const V L = e2 * inv;
    s.d[i] = e * inv;
    s.L[i] = L;
    s.invL[i] = inv;
    s.f[i + 1] =
        (g + s.support[i + 1]) * c.mass(i + 1) + (s.wind[i + 1] - v.a[i + 1]) * splat(P.drag);
  }

  // angular springs: −∂E/∂x of the joints' energy (core/rod_energy.h), the frames carried
  // from the root frame by parallel transport along the current shape
  const V w = splat(kAniso ? P.k_theta - P.k_phi : 0.0f);
  rod::walkFrames(ns, s.d, r.t, r.n, s.fr, [&](int i, const V3& a) {
    s.a[i] = a;
    s.g[i] = rod::jointGradient(a, joint<kAniso>(P, c, i), w);
  });
  rod::backPropagate(ns, s.d, s.invL, s.fr, s.g, s.f);

  // tensions T_j that keep every segment's length (μ_i = 1/m_i, μ_0 = 0: the root is
  // prescribed):
  //   (μ_j + μ_{j+1}) T_j − c_j μ_{j+1} T_{j+1} − c_{j−1} μ_j T_{j−1}
  //     = |ė_j|²/L_j + μ_{j+1} d_j·f_{j+1} − μ_j d_j·f_j − [j = 0] d_0·a_root
  // with c_j = d_j·d_{j+1}; symmetric and diagonally dominant, solved by the Thomas algorithm
  for (int j = 0; j < ns; ++j) {
    const V mu0 = s.inv_mass[j], mu1 = s.inv_mass[j + 1];
    const V3 de = v.a[j + 1] - v.a[j];
    V rhs = dot(de, de) * s.invL[j] + mu1 * dot(s.d[j], s.f[j + 1]);
    rhs = j == 0 ? rhs - dot(s.d[0], r.acc) : rhs - mu0 * dot(s.d[j], s.f[j]);
    const V b = mu0 + mu1;
    const V e = j + 1 < ns ? -dot(s.d[j], s.d[j + 1]) * mu1 : splat(0);  // (j, j+1)
    if (j == 0) {
      const V inv = vrcp(b);
      s.cp[0] = e * inv;
      s.rp[0] = rhs * inv;
    } else {
      const V eprev = -dot(s.d[j - 1], s.d[j]) * mu0;  // (j, j−1)
      const V inv = vrcp(b - eprev * s.cp[j - 1]);
      s.cp[j] = e * inv;
      s.rp[j] = (rhs - eprev * s.rp[j - 1]) * inv;
    }
  }
  s.T[ns - 1] = s.rp[ns - 1];
  for (int j = ns - 2; j >= 0; --j) s.T[j] = s.rp[j] - s.cp[j] * s.T[j + 1];
  // a tension T on a segment of length L stiffens it like a spring of T / L
  for (int j = 0; j < ns; ++j)
    s.tension_rate = vmax(s.tension_rate, vabs(s.T[j]) * s.invL[j] * s.inv_mass[j + 1]);

  // accelerations
  for (int i = 1; i < n; ++i) {
    V3 F = s.f[i] - s.d[i - 1] * s.T[i - 1];
    if (i < ns) F = F + s.d[i] * s.T[i];
    sink(i, F * s.inv_mass[i]);
  }
}

// per-lane statistics of one block over a frame
struct BlockResult {
  int refined = 0;          // sub-steps redone as two halves
  IntV finite;              // lanes whose positions and velocities are all finite
  V max_length_error;       // relative, what the integrator left before its restores
  V max_length_correction;  // m, the largest node move of the restores
};

// What one length restore found and did, per lane.
struct RestoreMeasure {
  V length_error;  // max |L_j / len_j − 1| of the positions the integrator left
  V move_sq;       // max squared distance a node moved (m²)
};

constexpr int kMaxRefine = 6;  // a sub-step is halved at most this many times

// Restores segment lengths from the root outward and removes stretching velocity; returns
// the length error it found and how far it moved the nodes (node i is re-placed from its
// moved parent, so its move is measured from where the integrator left it). (Head, body
// and hair–hair collisions are the collide layer's, once per frame after this.)
RestoreMeasure restoreLengths(const BlockConsts& c, Nodes& x, Nodes& v) {
  RestoreMeasure m{splat(0), splat(0)};
  V3 left = x.a[0];  // the integrator's position of node i-1 (the root is not moved)
  for (int i = 1; i < c.n; ++i) {
    const V3 xi = x.a[i];
    const V len = c.len(i - 1);
    // the integrator's segment, before any restore
    const V3 e0 = xi - left;
    const V e02 = dot(e0, e0);
    m.length_error =
        vmax(m.length_error, vabs(e02 * vrsqrt(vmax(e02, splat(1e-30f))) / len - 1.0f));
    // the restore, from the moved parent
    const V3 e = xi - x.a[i - 1];
    const V3 d = e * vrsqrt(vmax(dot(e, e), splat(1e-30f)));
    x.a[i] = x.a[i - 1] + d * len;
    const V3 dv = v.a[i] - v.a[i - 1];
    v.a[i] = v.a[i] - d * dot(dv, d);
    const V3 moved = x.a[i] - xi;
    m.move_sq = vmax(m.move_sq, dot(moved, moved));
    left = xi;
  }
  return m;
}

// 3×3 matrices, one per lane.
struct M3 {
  V m[3][3];
};
inline V3 mulM(const M3& A, const V3& p) {
  return {A.m[0][0] * p.x + A.m[0][1] * p.y + A.m[0][2] * p.z,
          A.m[1][0] * p.x + A.m[1][1] * p.y + A.m[1][2] * p.z,
          A.m[2][0] * p.x + A.m[2][1] * p.y + A.m[2][2] * p.z};
}
inline V3 mulMT(const M3& A, const V3& p) {
  return {A.m[0][0] * p.x + A.m[1][0] * p.y + A.m[2][0] * p.z,
          A.m[0][1] * p.x + A.m[1][1] * p.y + A.m[2][1] * p.z,
          A.m[0][2] * p.x + A.m[1][2] * p.y + A.m[2][2] * p.z};
}
inline V comp(const V3& a, int k) {
  return k == 0 ? a.x : (k == 1 ? a.y : a.z);
}
// [a]× [b]×, the map p ↦ a × (b × p) = b (a·p) − p (a·b)
inline M3 crossCross(const V3& a, const V3& b) {
  M3 r;
  const V ab = dot(a, b);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r.m[i][j] = comp(b, i) * comp(a, j) - (i == j ? ab : splat(0));
  return r;
}

// The linear system of one implicit step over nodes 1..n−1 (3 unknowns each): symmetric,
// banded (a joint couples nodes i−1..i+1, so rows 8 apart at most), stored by rows as
// band[r][k] = A[r][r−k].
constexpr int kBand = 8;
struct Band {
  V band[3 * kMaxNodes][kBand + 1];   // the preconditioner, factored in place
  V plain[3 * kMaxNodes][kBand + 1];  // M + h(C̃ + drag) + h² (tensions' stiffness)
  V rhs[3 * kMaxNodes];               // the right side, then the solution
  V r[3 * kMaxNodes], z[3 * kMaxNodes], p[3 * kMaxNodes], q[3 * kMaxNodes];  // CG
};

// Cholesky of a symmetric band matrix in place (the diagonal kept inverted).
void bandFactor(V (*band)[kBand + 1], int N) {
  for (int row = 0; row < N; ++row) {
    const int reach = std::min(row, kBand);
    for (int k = reach; k >= 1; --k) {
      const int col = row - k;
      V sum = band[row][k];
      for (int m = k + 1; m <= reach; ++m) sum = sum - band[row][m] * band[col][m - k];
      band[row][k] = sum * band[col][0];
    }
    V diag = band[row][0];
    for (int m = 1; m <= reach; ++m) diag = diag - band[row][m] * band[row][m];
    band[row][0] = vrsqrt(vmax(diag, splat(1e-30f)));
  }
}
// x ← A⁻¹ x with A factored by bandFactor.
void bandSolve(const V (*band)[kBand + 1], int N, V* x) {
  for (int row = 0; row < N; ++row) {
    V sum = x[row];
    const int reach = std::min(row, kBand);
    for (int m = 1; m <= reach; ++m) sum = sum - band[row][m] * x[row - m];
    x[row] = sum * band[row][0];
  }
  for (int row = N - 1; row >= 0; --row) {
    V sum = x[row];
    const int reach = std::min(N - 1 - row, kBand);
    for (int m = 1; m <= reach; ++m) sum = sum - band[row + m][m] * x[row + m];
    x[row] = sum * band[row][0];
  }
}
// out = A y for a symmetric band matrix stored by its lower band.
void bandMul(const V (*band)[kBand + 1], int N, const V* y, V* out) {
  for (int row = 0; row < N; ++row) {
    V sum = band[row][0] * y[row];
    for (int k = 1; k <= std::min(row, kBand); ++k) sum = sum + band[row][k] * y[row - k];
    for (int k = 1; k <= std::min(N - 1 - row, kBand); ++k)
      sum = sum + band[row + k][k] * y[row + k];
    out[row] = sum;
  }
}
V dotN(const V* a, const V* b, int N) {
  V sum = splat(0);
  for (int i = 0; i < N; ++i) sum = sum + a[i] * b[i];
  return sum;
}

// Scratch of one block's integration, and what the restores of its kept sub-steps measured.
struct StepScratch {
  Nodes x0, v0, xs, vs, sx, sv, acc;
  Band sys;
  RestoreMeasure restored{splat(0), splat(0)};
};

// The springs' Gauss–Newton stiffness times y (N = 3(n−1) values, nodes 1..n−1; the root
// held): Σ J_iᵀ K_i J_i y with the exact J_i = ∂a_i/∂x (core/rod_energy.h), at the shape
// whose frames and directions s holds. out may not alias y.
template <bool kAniso>
void springStiffnessTimes(const Params& P, const BlockConsts& c, Scratch& s, const V* y, V* out) {
  const int n = c.n, ns = n - 1;
  V3 yy[kMaxNodes];
  yy[0] = {splat(0), splat(0), splat(0)};
  for (int i = 1; i < n; ++i) yy[i] = {y[3 * (i - 1)], y[3 * (i - 1) + 1], y[3 * (i - 1) + 2]};
  const V w = splat(kAniso ? P.k_theta - P.k_phi : 0.0f);
  rod::jointTangents(ns, s.d, s.invL, s.fr, yy, [&](int i, const V3& da) {
    s.g[i] = rod::jointStiffnessTimes(s.a[i], joint<kAniso>(P, c, i), w, da);
  });
  for (int i = 0; i < n; ++i) yy[i] = {splat(0), splat(0), splat(0)};
  rod::backPropagate(ns, s.d, s.invL, s.fr, s.g, yy);
  for (int i = 1; i < n; ++i) {
    out[3 * (i - 1)] = -yy[i].x;
    out[3 * (i - 1) + 1] = -yy[i].y;
    out[3 * (i - 1) + 2] = -yy[i].z;
  }
}

constexpr float kHoldLength = 1000.0f;  // the lengths' term in the solve, × node mass
// conjugate-gradient iterations at most: measured on scenes/fig1-long-curly-red.json with
// k_φ = 8e-4, 3, 6 and 12 iterations give curvatures within 2 % of each other after 20
// frames (44.9, 45.8, 45.8 1/m) at 35, 51 and 71 ms a frame
constexpr int kMaxCg = 4;
constexpr float kCgTolerance = 1e-3f;  // relative, in the preconditioned norm

// The implicit solve (docs/ARCHITECTURE.md "Implicit steps") of
//   (M + h(C̃ + drag) + h²(H + G_T)) Δv = h(M·acc + f_damp) − h²(H + G_T)(v − v_rigid)
// into sys.rhs, with acc[i] the nodes' accelerations. H = Σ J_iᵀ K_i J_i is the springs'
// Gauss–Newton stiffness (exact at the rest shape, positive semi-definite) and G_T the
// tensions' geometric stiffness. H is dense for bent hair (a joint's frame is carried from
// the root), so the system is solved by preconditioned conjugate gradients, each product
// with H taken exactly (springStiffnessTimes, O(n)), the preconditioner the band matrix with
// H̃ in H's place: H̃ = Σ J̃_iᵀ K_i J̃_i with the joint linearised as if its frame turned with
// its parent segment,
//   δa_i ≈ F_iᵀ [A_i (δx_{i+1} − δx_i) + B_i (δx_i − δx_{i−1})],
//   A_i = (I − d_i d_iᵀ)/L_i,  B_i = [d_i]×[d_{i−1}]×/L_{i−1}  (B_0 = 0),
// exact for straight hair. The bend damping is C̃ = c Σ J̃_iᵀ J̃_i on the velocity relative
// to the head's rigid motion (hair carried rigidly by the head is not damped); it is its own
// definition, so taken exactly by the band. With springs false (acc null: the RK4
// integrator's damping step) the system is M + hC̃ alone, solved directly.
template <bool kAniso>
void solveImplicit(const Params& P, const BlockConsts& c, const Nodes& x, const Nodes& v,
                   const Root& r, Scratch& s, const V3* acc, float h, bool springs, Band& sys) {
  const int n = c.n, ns = n - 1, N = 3 * ns;
  for (int row = 0; row < N; ++row) {
    for (int k = 0; k <= kBand; ++k) sys.band[row][k] = sys.plain[row][k] = splat(0);
    sys.rhs[row] = splat(0);
  }
  // the mass, drag and applied acceleration
  for (int i = 1; i < n; ++i) {
    const V m = c.mass(i);
    const V diag = springs ? m + splat(h * P.drag) : m;
    const V3 f = acc ? acc[i] * (m * h) : V3{splat(0), splat(0), splat(0)};
    for (int a = 0; a < 3; ++a) {
      sys.plain[3 * (i - 1) + a][0] = diag;
      sys.rhs[3 * (i - 1) + a] = comp(f, a);
    }
  }
  const float sk = springs ? h * h : 0.0f;
  const float hc = h * P.damping;
  if (springs) {
    // the tensions' geometric stiffness: a segment under tension T > 0 resists turning like
    // a spring of T/L across it, (T/L)(I − d dᵀ) between its two nodes (positive
    // semi-definite; a compressed segment adds nothing). And the segments' lengths: the
    // solve may not ease a bend by stretching a segment (the restore would undo it and the
    // bend come back), so a stiff term μ d dᵀ (μ = kHoldLength × the node's mass) holds
    // d·(Δv_{j+1} − Δv_j) near 0, the linearised constraint; v is on the constraint already,
    // so it adds nothing to the right side
    for (int j = 0; j < ns; ++j) {
      const V t = vmax(s.T[j], splat(0)) * s.invL[j] * sk;
      const V mu =
          (c.mass(j + 1) + splat(sk * std::max(P.k_phi, P.k_root)) * s.invL[j] * s.invL[j]) *
          kHoldLength;
      const V3& d = s.d[j];
      const V3 dv = v.a[j + 1] - v.a[j];
      const V3 pdv = (dv - d * dot(d, dv)) * t;
      for (int a = 0; a < 3; ++a) {
        sys.rhs[3 * j + a] = sys.rhs[3 * j + a] - comp(pdv, a);
        if (j > 0) sys.rhs[3 * (j - 1) + a] = sys.rhs[3 * (j - 1) + a] + comp(pdv, a);
      }
      // node j+1 (rows 3j..3j+2) and node j (rows 3(j−1)..): +e on both diagonal blocks,
      // −e between them
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) {
          const V dd = comp(d, a) * comp(d, b);
          const V e = ((a == b ? splat(1) : splat(0)) - dd) * t + dd * mu;
          if (b <= a) {
            sys.plain[3 * j + a][a - b] = sys.plain[3 * j + a][a - b] + e;
            if (j > 0) sys.plain[3 * (j - 1) + a][a - b] = sys.plain[3 * (j - 1) + a][a - b] + e;
          }
          if (j > 0) sys.plain[3 * j + a][3 + a - b] = sys.plain[3 * j + a][3 + a - b] - e;
        }
    }
  }
  const V w = splat(kAniso ? P.k_theta - P.k_phi : 0.0f);
  for (int i = 0; i < ns; ++i) {
    // G[0..2]: the blocks of nodes i−1, i, i+1
    M3 G[3];
    const V3& d = s.d[i];
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b)
        G[2].m[a][b] = ((a == b ? splat(1) : splat(0)) - comp(d, a) * comp(d, b)) * s.invL[i];
    if (i > 0) {
      const M3 B = crossCross(d, s.d[i - 1]);
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) {
          const V Bab = B.m[a][b] * s.invL[i - 1];
          G[1].m[a][b] = Bab - G[2].m[a][b];
          G[0].m[a][b] = -Bab;
        }
    } else {
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) G[1].m[a][b] = -G[2].m[a][b];
    }
    const int first = i == 0 ? 1 : 0;  // node i−1 exists from joint 1 on
    // preconditioner: s_k K_i in local directions, the bend map being 2/(1 + a_z) times a
    // rotation (a quarter turn about z near a = z; taken so for q); damping: h c I
    const V f = c.stiff(i);
    const V k = jointK(P, c, i);
    const V scale = springs ? rod::bendScale(s.a[i]) : splat(1);
    const V alpha = k * sk * scale * scale;
    V3 qw{splat(0), splat(0), splat(0)};
    V beta = splat(0);
    if (kAniso && springs && i > 0) {
      const V3 q = c.aniso(i);
      const V3& U = s.fr.U[i];
      const V3& Z = s.fr.Z[i];
      qw = U * q.y - cross(Z, U) * q.x;
      beta = w * f * sk * scale * scale;
    }
    // the joint's damped rate J̃ (v − v_rigid)
    V3 rel{splat(0), splat(0), splat(0)};
    for (int b = 0; b < 3; ++b) {
      const int node = i - 1 + b;
      if (node < 0) continue;
      const V3 vr = r.v + cross(r.omega, x.a[node] - r.p);
      rel = rel + mulM(G[b], v.a[node] - vr);
    }
    const V3 t = rel * splat(hc);
    for (int p = first; p < 3; ++p) {
      const int np = i - 1 + p;
      if (np < 1) continue;
      const V3 gt = mulMT(G[p], t);
      for (int a = 0; a < 3; ++a)
        sys.rhs[3 * (np - 1) + a] = sys.rhs[3 * (np - 1) + a] - comp(gt, a);
      const V3 gpq = mulMT(G[p], qw);
      for (int q = first; q <= p; ++q) {
        const int nq = i - 1 + q;
        if (nq < 1) continue;
        const V3 gqq = mulMT(G[q], qw);
        for (int a = 0; a < 3; ++a)
          for (int b = 0; b < 3; ++b) {
            const int row = 3 * (np - 1) + a, col = 3 * (nq - 1) + b;
            if (col > row) continue;
            const V gg = G[p].m[0][a] * G[q].m[0][b] + G[p].m[1][a] * G[q].m[1][b] +
                         G[p].m[2][a] * G[q].m[2][b];
            sys.plain[row][row - col] = sys.plain[row][row - col] + gg * splat(hc);
            if (springs)
              sys.band[row][row - col] =
                  sys.band[row][row - col] + alpha * gg + beta * comp(gpq, a) * comp(gqq, b);
          }
      }
    }
  }
  for (int row = 0; row < N; ++row)
    for (int k = 0; k <= kBand; ++k) sys.band[row][k] = sys.band[row][k] + sys.plain[row][k];
  bandFactor(sys.band, N);
  if (!springs) {
    bandSolve(sys.band, N, sys.rhs);
    return;
  }
  // the springs' part of the right side: −h² H (v − v_rigid)
  for (int i = 1; i < n; ++i) {
    const V3 rel = v.a[i] - (r.v + cross(r.omega, x.a[i] - r.p));
    for (int a = 0; a < 3; ++a) sys.z[3 * (i - 1) + a] = comp(rel, a);
  }
  springStiffnessTimes<kAniso>(P, c, s, sys.z, sys.q);
  for (int row = 0; row < N; ++row) sys.rhs[row] = sys.rhs[row] - sys.q[row] * sk;
  // preconditioned conjugate gradients from Δv = 0; a lane stops once its residual is
  // small, so what a skeleton gets does not depend on the lanes beside it
  V* b = sys.rhs;
  for (int row = 0; row < N; ++row) {
    sys.r[row] = b[row];
    sys.z[row] = b[row];
    b[row] = splat(0);  // b now holds the solution
  }
  bandSolve(sys.band, N, sys.z);
  for (int row = 0; row < N; ++row) sys.p[row] = sys.z[row];
  V rz = dotN(sys.r, sys.z, N);
  const V stop = rz * (kCgTolerance * kCgTolerance);
  IntV active = rz > 1e-30f;
  for (int it = 0; it < kMaxCg && anyTrue(active); ++it) {
    springStiffnessTimes<kAniso>(P, c, s, sys.p, sys.q);
    V tmp[3 * kMaxNodes];
    bandMul(sys.plain, N, sys.p, tmp);
    for (int row = 0; row < N; ++row) sys.q[row] = tmp[row] + sys.q[row] * sk;
    const V pq = dotN(sys.p, sys.q, N);
    const V step = active & (pq > 0.0f) ? rz / vmax(pq, splat(1e-30f)) : splat(0);
    for (int row = 0; row < N; ++row) {
      b[row] = b[row] + step * sys.p[row];
      sys.r[row] = sys.r[row] - step * sys.q[row];
      sys.z[row] = sys.r[row];
    }
    bandSolve(sys.band, N, sys.z);
    const V rz_new = dotN(sys.r, sys.z, N);
    active &= rz_new > stop;
    const V beta_cg = rz_new / vmax(rz, splat(1e-30f));
    for (int row = 0; row < N; ++row) sys.p[row] = sys.z[row] + beta_cg * sys.p[row];
    rz = rz_new;
  }
}

// One classic RK4 step of length h from the state (x, v), the root following k0 (start),
// km (middle) and k1 (end); then lengths restored (returned: what the restore measured).
// s.tension_rate holds the largest T/L it met.
template <bool kAniso>
RestoreMeasure rk4Step(const Params& P, const BlockConsts& c, const HeadKinematics& k0,
                       const HeadKinematics& km, const HeadKinematics& k1, float h, Nodes& x,
                       Nodes& v, Scratch& s, StepScratch& w) {
  const int n = c.n;
  const Root r0 = rootAt(c, k0), rm = rootAt(c, km), r1 = rootAt(c, k1);
  x.a[0] = r0.p;
  v.a[0] = r0.v;
  for (int i = 0; i < n; ++i) {
    w.x0.a[i] = x.a[i];
    w.v0.a[i] = v.a[i];
  }
  // k1 at t, k2 and k3 at t + h/2, k4 at t + h
  const float wt[4] = {h / 6, h / 3, h / 3, h / 6};
  const float adv[3] = {h / 2, h / 2, h};
  const Root* roots[4] = {&r0, &rm, &rm, &r1};
  const Nodes* cx = &w.x0;
  const Nodes* cv = &w.v0;
  for (int stage = 0; stage < 4; ++stage) {
    const V wk = splat(wt[stage]);
    const V ak = splat(stage < 3 ? adv[stage] : 0.0f);
    accelerations<kAniso>(P, c, *cx, *cv, *roots[stage], s,
                          [&](int i, const V3& a) { w.acc.a[i] = a; });
    // accumulate the RK4 sums and form the next stage's state node by node
    // (cv may alias vs: node i's stage velocity is read before it is overwritten)
    for (int i = 1; i < n; ++i) {
      const V3& a = w.acc.a[i];
      const V3 vi = cv->a[i];
      if (stage == 0) {
        w.sx.a[i] = vi * wk;
        w.sv.a[i] = a * wk;
      } else {
        w.sx.a[i] = w.sx.a[i] + vi * wk;
        w.sv.a[i] = w.sv.a[i] + a * wk;
      }
      if (stage < 3) {
        w.xs.a[i] = w.x0.a[i] + vi * ak;
        w.vs.a[i] = w.v0.a[i] + a * ak;
      }
    }
    if (stage < 3) {
      const Root& next = *roots[stage + 1];
      w.xs.a[0] = next.p;
      w.vs.a[0] = next.v;
      cx = &w.xs;
      cv = &w.vs;
    }
  }
  for (int i = 1; i < n; ++i) {
    x.a[i] = w.x0.a[i] + w.sx.a[i];
    v.a[i] = w.v0.a[i] + w.sv.a[i];
  }
  x.a[0] = r1.p;
  v.a[0] = r1.v;
  return restoreLengths(c, x, v);
}

// One linearly implicit Euler step of length h (docs/ARCHITECTURE.md "Implicit steps"):
//   (M + h(C̃ + drag) + h² H̃) Δv = h (M a(x, v) + f_damp) − h² H̃ v,
//   v ← v + Δv, x ← x + h v, lengths restored,
// with a(x, v) the exact accelerations (springs, gravity, drag, tensions) at the start.
template <bool kAniso>
RestoreMeasure implicitStep(const Params& P, const BlockConsts& c, const HeadKinematics& k0,
                            const HeadKinematics& k1, float h, Nodes& x, Nodes& v, Scratch& s,
                            StepScratch& w) {
  const int n = c.n;
  const Root r0 = rootAt(c, k0), r1 = rootAt(c, k1);
  x.a[0] = r0.p;
  v.a[0] = r0.v;
  for (int i = 0; i < n; ++i) {
    w.x0.a[i] = x.a[i];
    w.v0.a[i] = v.a[i];
  }
  accelerations<kAniso>(P, c, x, v, r0, s, [&](int i, const V3& a) { w.sv.a[i] = a; });
  solveImplicit<kAniso>(P, c, x, v, r0, s, w.sv.a, h, true, w.sys);
  for (int i = 1; i < n; ++i) {
    const int r = 3 * (i - 1);
    v.a[i] = v.a[i] + V3{w.sys.rhs[r], w.sys.rhs[r + 1], w.sys.rhs[r + 2]};
    x.a[i] = x.a[i] + v.a[i] * h;
  }
  x.a[0] = r1.p;
  v.a[0] = r1.v;
  return restoreLengths(c, x, v);
}

// The RK4 integrator's bend damping: a backward Euler step of the damping alone after each
// RK4 step (its rate c/(m L²) is far beyond what an explicit step of h holds),
// (M + h C̃) Δv = −h C̃ v_rel: stable however large c, the joints' relative turning taken
// off at the end of every sub-step (within the RK4 stages the hair moves undamped).
template <bool kAniso>
void dampingStep(const Params& P, const BlockConsts& c, const HeadKinematics& k1, float h, Nodes& x,
                 Nodes& v, Scratch& s, StepScratch& w) {
  const int n = c.n;
  const Root r1 = rootAt(c, k1);
  for (int i = 0; i < n - 1; ++i) {
    const V3 e = x.a[i + 1] - x.a[i];
    s.invL[i] = vrsqrt(vmax(dot(e, e), splat(1e-18f)));
    s.d[i] = e * s.invL[i];
  }
  solveImplicit<kAniso>(P, c, x, v, r1, s, nullptr, h, false, w.sys);
  for (int i = 1; i < n; ++i) {
    const int r = 3 * (i - 1);
    v.a[i] = v.a[i] + V3{w.sys.rhs[r], w.sys.rhs[r + 1], w.sys.rhs[r + 2]};
  }
}

// Advances (x, v) over [t, t + h]. A step whose tensions made it unstable for an explicit
// step (ω·h > 2.8 with ω = 2·sqrt(max T/(L m)), a taut segment being a spring of T/L) is
// undone and taken as two half steps, down to h / 2^kMaxRefine; the head kinematics of
// the finer steps are computed on the fly. The restores of the steps kept are measured
// into w.restored (an undone step's are not: its state is thrown away).
template <bool kAniso>
void advance(const Params& P, const BlockConsts& c, const FrameInputs& in, double t, double h,
             const HeadKinematics& k0, const HeadKinematics& km, const HeadKinematics& k1,
             int depth, Nodes& x, Nodes& v, Scratch& s, StepScratch& w, int& refined) {
  const int n = c.n;
  s.tension_rate = splat(0);
  const float hf = static_cast<float>(h);
  const RestoreMeasure m = P.implicit ? implicitStep<kAniso>(P, c, k0, k1, hf, x, v, s, w)
                                      : rk4Step<kAniso>(P, c, k0, km, k1, hf, x, v, s, w);
  // (the implicit step takes the tensions' stiffness into its solve: no halving)
  const float limit = static_cast<float>((2.8 / (2.0 * h)) * (2.8 / (2.0 * h)));
  const bool unstable = !P.implicit && anyTrue(s.tension_rate > limit);
  if (!unstable || depth >= kMaxRefine) {
    if (!P.implicit && P.damping > 0) dampingStep<kAniso>(P, c, k1, hf, x, v, s, w);
    w.restored.length_error = vmax(w.restored.length_error, m.length_error);
    w.restored.move_sq = vmax(w.restored.move_sq, m.move_sq);
    return;
  }
  // redo as two half steps from the state the step started from (kept in w.x0, w.v0)
  ++refined;
  for (int i = 0; i < n; ++i) x.a[i] = w.x0.a[i], v.a[i] = w.v0.a[i];
  const HeadKinematics kq1 = headKinematics(*in.motion, t + 0.25 * h);
  const HeadKinematics kq3 = headKinematics(*in.motion, t + 0.75 * h);
  advance<kAniso>(P, c, in, t, 0.5 * h, k0, kq1, km, depth + 1, x, v, s, w, refined);
  advance<kAniso>(P, c, in, t + 0.5 * h, 0.5 * h, km, kq3, k1, depth + 1, x, v, s, w, refined);
}

// The most a sub-step puts a node back onto its kept contact's plane: a deeper move is fast
// hair, left to the frame's pass. Hair resting on the head, pressed in by its springs, sinks
// up to ~2 mm a sub-step: on a still head of 2000 strands 690 nodes still reached the frame's
// pass with a 1 mm bound, 7 with 2 mm.
constexpr float kKeptPush = 2e-3f;  // m

// The kept contacts at the end of a sub-step, the head at k there: a node behind its plane
// (carried by the head, or the body, which follows the head's translation) is put back on it,
// and its speed into the surface is taken off with Coulomb friction along it (the head pass's
// response, setResponse, at the sub-step's scale). So hair resting on the head stays on it
// through the frame, where an unhindered frame let the springs and gravity push it in, the
// pass at the frame's end put it back, and the springs, bent further by that, gave the energy
// back as motion (a crown strand between its root and a node held on the scalp flicked
// sideways 3–6 mm a frame on a still head). The pass at the frame's end finds every contact
// anew.
void keepContacts(const Params& P, const BlockConsts& c, const HeadKinematics& k, Nodes& x,
                  Nodes& v, const Scratch& s) {
  const V3 T = splat3(k.T), dT = splat3(k.dT);
  for (int i = 1; i < c.n; ++i) {
    if (!s.contact[i]) continue;
    for (int mesh = 0; mesh < 2; ++mesh) {
      // the node in the mesh's frame against the plane through the contact's point, while it
      // is near the point (a lane without a contact has n = 0: nothing changes)
      const V3& nl = mesh == 0 ? s.cn[i] : s.bn[i];
      const V3 local = mesh == 0 ? mulT(k.R, x.a[i] - T) : x.a[i] - T;
      const V3 off = local - (mesh == 0 ? s.cpt[i] : s.bpt[i]);
      const V along = dot(off, nl);
      const IntV near = nearContactPoint(dot(off, off), along);
      const V3 n = mesh == 0 ? mul(k.R, nl) : nl;
      const V push = near ? vmin(vmax(-along, splat(0)), splat(kKeptPush)) : splat(0);
      x.a[i] = x.a[i] + n * push;
      // the speed into the surface (moving with the head, or the body) taken off
      const V3 vs = mesh == 0 ? mul(k.dR, local) + dT : dT;
      const V3 vr = v.a[i] - vs;
      const V vn = dot(vr, n);
      const V3 vt = vr - n * vn;
      const V vt_len = vsqrt(dot(vt, vt));
      const V keep = vmax(splat(0), splat(1) + splat(P.friction) * vmin(vn, splat(0)) /
                                                   vmax(vt_len, splat(1e-12f)));
      const V3 moved = vs + vt * keep;
      const IntV into = near & (vn < 0.0f);
      v.a[i] = {into ? moved.x : v.a[i].x, into ? moved.y : v.a[i].y, into ? moved.z : v.a[i].z};
    }
  }
}

template <bool kAniso>
BlockResult integrateBlock(const Params& P, const BlockConsts& c, const FrameInputs& in, Nodes& x,
                           Nodes& v, Scratch& s, StepScratch& w) {
  BlockResult res;
  w.restored = {splat(0), splat(0)};
  const int n = c.n;
  int refined = 0;
  // air velocity at the nodes: gusts vary over metres and seconds, so the field is
  // sampled once per frame, at the frame's midpoint and the nodes' start positions
  for (int i = 0; i < n; ++i) s.wind[i] = windAt(in.wind, x.a[i]);
  s.inv_mass[0] = splat(0);
  for (int i = 1; i < n; ++i) s.inv_mass[i] = vrcp(c.mass(i));
  for (int step = 0; step < in.substeps; ++step) {
    advance<kAniso>(P, c, in, in.t0 + step * in.dt, in.dt, in.head[2 * step], in.head[2 * step + 1],
                    in.head[2 * step + 2], 0, x, v, s, w, refined);
    keepContacts(P, c, in.head[2 * step + 2], x, v, s);
  }
  res.refined = refined;

  // what the frame left: finite lanes; what its restores found and did
  IntV ok = ~IntV{};
  for (int i = 0; i < n; ++i)
    ok &= finite(x.a[i].x + x.a[i].y + x.a[i].z + v.a[i].x + v.a[i].y + v.a[i].z);
  res.finite = ok;
  res.max_length_error = w.restored.length_error;
  res.max_length_correction = vsqrt(w.restored.move_sq);
  return res;
}

Params makeParams(const Model& m, const FrameInputs& in) {
  const PhysicsDesc& ph = m.scene.physics;
  Params P{};
  P.k_phi = ph.k_phi;
  P.k_theta = ph.k_theta;
  P.k_root = ph.k_root;
  P.damping = ph.bend_damping;
  P.drag = ph.air_drag;
  P.friction = ph.friction;
  P.implicit = ph.integrator == PhysicsDesc::Integrator::Implicit;
  P.gravity = in.gravity;
  return P;
}

}  // namespace

DynamicsStats integrateBlocks(const Model& model, State& state, Level level, const FrameInputs& in,
                              int block_begin, int block_end) {
  const SkeletonPool& pool = model.pool(level);
  NodeState& ns = state.level(level);
  const Params P = makeParams(model, in);
  const bool aniso = P.k_phi != P.k_theta;
  DynamicsStats out;
  BlockConsts c;
  Nodes x, v;
  Scratch scratch;
  StepScratch work;
  // the sections simulated at this level (without a mask: those at the level)
  const std::vector<std::uint8_t>& mask = state.simulated[levelIndex(level)];
  const bool use_mask = !mask.empty();
  for (int b = block_begin; b != block_end; ++b) {
    for (int pack = 0; pack < kLanes / kW; ++pack) {
      const int first = pack * kW;
      if (first >= pool.block_lanes[b]) break;
      const int* lanes = &pool.block_skeleton[static_cast<std::size_t>(b) * kLanes + first];
      // which lanes are active at this level
      bool active[kW];
      int live = 0;
      for (int l = 0; l < kW; ++l) {
        const int sec = pool.section[lanes[l]];
        active[l] = first + l < pool.block_lanes[b] &&
                    (use_mask ? mask[sec] != 0 : state.section_level[sec] == level);
        live += active[l] ? 1 : 0;
      }
      if (live == 0) continue;
      const int n = pool.nodeCount(lanes[0]);
      c.n = n;
      c.rest_base =
          &pool.block_consts[static_cast<std::size_t>(pool.block_consts_offset[b]) + first];
      // gather
      IntV offset;
      for (int l = 0; l < kW; ++l) offset[l] = pool.node_offset[lanes[l]];
      for (int i = 0; i < n; ++i) {
        const IntV idx = offset + i;
        x.a[i] = {gather(ns.px.data(), idx), gather(ns.py.data(), idx), gather(ns.pz.data(), idx)};
        v.a[i] = {gather(ns.vx.data(), idx), gather(ns.vy.data(), idx), gather(ns.vz.data(), idx)};
      }
      // the hair–hair support kept from the last volume pass (none while hair–hair is off)
      for (int i = 0; i < n; ++i) {
        scratch.support[i] = {splat(0), splat(0), splat(0)};
        if (!in.hair_support || i == 0 || !ns.hasContacts()) continue;
        const IntV idx = offset + i;
        const V3 a{gather(ns.ax.data(), idx), gather(ns.ay.data(), idx), gather(ns.az.data(), idx)};
        for (int l = 0; l < kW; ++l)  // (an inactive lane keeps its nodes: no support)
          if (active[l])
            scratch.support[i].x[l] = a.x[l], scratch.support[i].y[l] = a.y[l],
            scratch.support[i].z[l] = a.z[l];
      }
      // the contacts kept from the last head pass (none while the head is off)
      for (int i = 0; i < n; ++i) {
        scratch.contact[i] = false;
        if (!in.head_contacts || i == 0 || !ns.hasContacts()) continue;
        const IntV idx = offset + i;
        const V mesh = gather(ns.cw.data(), idx);
        bool any = false;
        for (int l = 0; l < kW; ++l) any |= active[l] && mesh[l] != 0.0f;
        if (!any) continue;
        scratch.contact[i] = true;
        const V3 nl{gather(ns.cnx.data(), idx), gather(ns.cny.data(), idx),
                    gather(ns.cnz.data(), idx)};
        const V3 pl{gather(ns.cpx.data(), idx), gather(ns.cpy.data(), idx),
                    gather(ns.cpz.data(), idx)};
        for (int l = 0; l < kW; ++l) {
          // (an inactive lane keeps its nodes: no contact)
          const bool head = active[l] && mesh[l] == 1.0f, body = active[l] && mesh[l] == 2.0f;
          scratch.cn[i].x[l] = head ? nl.x[l] : 0.0f, scratch.bn[i].x[l] = body ? nl.x[l] : 0.0f;
          scratch.cn[i].y[l] = head ? nl.y[l] : 0.0f, scratch.bn[i].y[l] = body ? nl.y[l] : 0.0f;
          scratch.cn[i].z[l] = head ? nl.z[l] : 0.0f, scratch.bn[i].z[l] = body ? nl.z[l] : 0.0f;
          scratch.cpt[i].x[l] = pl.x[l], scratch.bpt[i].x[l] = pl.x[l];
          scratch.cpt[i].y[l] = pl.y[l], scratch.bpt[i].y[l] = pl.y[l];
          scratch.cpt[i].z[l] = pl.z[l], scratch.bpt[i].z[l] = pl.z[l];
        }
      }
      for (int l = 0; l < kW; ++l) {
        const int sk = lanes[l];
        const Vec3& rp = pool.root_position[sk];
        const Vec3& rn = pool.root_normal[sk];
        const Vec3& rt = pool.root_tangent[sk];
        c.root_p.x[l] = rp.x(), c.root_p.y[l] = rp.y(), c.root_p.z[l] = rp.z();
        c.root_n.x[l] = rn.x(), c.root_n.y[l] = rn.y(), c.root_n.z[l] = rn.z();
        c.root_t.x[l] = rt.x(), c.root_t.y[l] = rt.y(), c.root_t.z[l] = rt.z();
      }
      const BlockResult r = aniso ? integrateBlock<true>(P, c, in, x, v, scratch, work)
                                  : integrateBlock<false>(P, c, in, x, v, scratch, work);
      // scatter the active lanes and take their statistics
      for (int l = 0; l < kW; ++l) {
        if (!active[l]) continue;
        const int o = pool.node_offset[lanes[l]];
        if (!r.finite[l]) {
          // last resort: a skeleton whose integration broke down restarts from its rest
          // shape carried by the head (counted in the statistics)
          const HeadKinematics& ke = in.head[2 * in.substeps];
          for (int i = 0; i < n; ++i) {
            const Vec3d p = pool.rest_position[o + i].cast<double>();
            ns.setPosition(o + i, ke.position(p).cast<float>());
            ns.setVelocity(o + i, ke.velocity(p).cast<float>());
            if (ns.hasContacts()) ns.clearKept(o + i);
          }
          ++out.resets;
          continue;
        }
        for (int i = 0; i < n; ++i) {
          ns.px[o + i] = x.a[i].x[l], ns.py[o + i] = x.a[i].y[l], ns.pz[o + i] = x.a[i].z[l];
          ns.vx[o + i] = v.a[i].x[l], ns.vy[o + i] = v.a[i].y[l], ns.vz[o + i] = v.a[i].z[l];
        }
        out.max_length_error = std::max(out.max_length_error, r.max_length_error[l]);
        out.max_length_correction = std::max(out.max_length_correction, r.max_length_correction[l]);
      }
      out.active_skeletons += live;
      out.refined += r.refined;
    }
  }
  return out;
}

}  // namespace hairlod::sim::HAIRLOD_KERNEL_NS
