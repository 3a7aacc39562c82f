// The dynamics kernel. This file is compiled once per instruction set (see
// src/sim/CMakeLists.txt): HAIRLOD_KERNEL_NS names the namespace and HAIRLOD_SIMD_WIDTH
// the lanes per vector (8 for AVX2, 16 for AVX-512). dynamics.cpp picks one at run time.
#include <algorithm>
#include <cmath>
#include <cstring>

#include "sim/dynamics_kernel.h"
#include "sim/simd.h"

#ifndef HAIRLOD_KERNEL_NS
#error "HAIRLOD_KERNEL_NS must be defined"
#endif

namespace hairlod::sim::HAIRLOD_KERNEL_NS {
namespace {

using V = FloatV;

// kW 3-vectors
struct V3 {
  V x, y, z;
};
inline V3 operator+(const V3& a, const V3& b) {
  return {a.x + b.x, a.y + b.y, a.z + b.z};
}
inline V3 operator-(const V3& a, const V3& b) {
  return {a.x - b.x, a.y - b.y, a.z - b.z};
}
inline V3 operator*(const V3& a, V s) {
  return {a.x * s, a.y * s, a.z * s};
}
inline V3 operator*(V s, const V3& a) {
  return {a.x * s, a.y * s, a.z * s};
}
inline V3 operator*(const V3& a, float s) {
  return {a.x * s, a.y * s, a.z * s};
}
inline V dot(const V3& a, const V3& b) {
  return a.x * b.x + a.y * b.y + a.z * b.z;
}
inline V3 cross(const V3& a, const V3& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
inline V3 select(const IntV& m, const V3& a, const V3& b) {
  return {m ? a.x : b.x, m ? a.y : b.y, m ? a.z : b.z};
}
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
  // rest direction of segment i in the frame of segment i-1
  V3 rest(int i) const {
    const float* p = rest_base + 4 * i * kLanes;
    return {load(p), load(p + kLanes), load(p + 2 * kLanes)};
  }
  // rest length of segment i
  V len(int i) const { return load(rest_base + (4 * i + 3) * kLanes); }
};

// Parameters shared by every block.
struct Params {
  float mass, inv_mass, k_phi, k_theta, k_root, damping, drag;
  float aniso_s0_sq;  // below sin²φ = this, the θ spring blends into the φ spring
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
  V3 wind[kMaxNodes];                            // air velocity at each node, held over the frame
  V cp[kMaxNodes], rp[kMaxNodes], T[kMaxNodes];  // tridiagonal solve
  V tension_rate;                                // max |T_j| / L_j seen, N/m
};

// Accelerations of nodes 1..n-1 for positions x and velocities v (root prescribed by r).
// Writes acc[1..n-1]; acc[0] = root acceleration.
// Accelerations of nodes 1..n-1 for positions x and velocities v (the root prescribed by
// r), handed to sink(i, a) in node order once each is known.
template <bool kAniso, bool kDamp, class Sink>
void accelerations(const Params& P, const BlockConsts& c, const Nodes& x, const Nodes& v,
                   const Root& r, Scratch& s, Sink&& sink) {
  const int n = c.n;
  const int ns = n - 1;  // segments

  // segment directions; gravity and air drag toward the wind
  const V3 g{splat(P.gravity.x() * P.mass), splat(P.gravity.y() * P.mass),
             splat(P.gravity.z() * P.mass)};
  for (int i = 0; i < ns; ++i) {
    const V3 e = x.a[i + 1] - x.a[i];
    const V e2 = vmax(dot(e, e), splat(1e-18f));
    const V inv = vrsqrt(e2);
    const V L = e2 * inv;
    s.d[i] = e * inv;
    s.L[i] = L;
    s.invL[i] = inv;
    s.f[i + 1] = g + (s.wind[i + 1] - v.a[i + 1]) * splat(P.drag);
  }

  // angular springs: the rest direction of segment i lives in the frame of segment i-1,
  // carried from the root frame by parallel transport along the current shape
  V3 u = r.t;  // carried frame axis x
  V3 z = r.n;  // direction of the parent segment (the scalp normal for i = 0)
  V3 omega_prev = r.omega;
  for (int i = 0; i < ns; ++i) {
    const V3 y = cross(z, u);
    const V3 ri = c.rest(i);
    const V3 rest = u * ri.x + y * ri.y + z * ri.z;
    const V3& d = s.d[i];
    const V zd = dot(z, d);                  // cosine of the bend from the parent
    const V3 err = rest - d * dot(rest, d);  // ⊥ d, |err| = sin(angle to rest)
    const float k = i == 0 ? P.k_root : P.k_phi;
    V3 F;
    if constexpr (kAniso) {
      // split the error into bend (away from the parent, φ) and azimuth (θ) parts
      const V3 q = d * zd - z;
      const V q2 = dot(q, q);
      const V alpha = i == 0 ? splat(0) : vmin(splat(1), q2 * (1.0f / P.aniso_s0_sq));
      const V3 qh = q * (1.0f / vsqrt(vmax(q2, splat(1e-20f))));
      const V3 er = qh * dot(err, qh);
      const V3 ea = err - er;
      const V kth = alpha * P.k_theta + (1.0f - alpha) * k;
      F = (er * k + ea * kth) * s.invL[i];
    } else {
      F = err * (k * s.invL[i]);
    }
    if constexpr (kDamp) {
      // damp the rotation of segment i relative to its parent
      const V3 dv = v.a[i + 1] - v.a[i];
      const V3 dv_perp = dv - d * dot(dv, d);
      const V3 rigid = cross(omega_prev, d) * s.L[i];
      F = F - (dv_perp - rigid) * (P.damping * s.invL[i] * s.invL[i]);
      omega_prev = cross(d, dv) * s.invL[i];
    }
    // the spring turns segment i: +F at its tip, -F at its base, and the reaction G
    // turns the parent segment the other way (no net torque)
    s.f[i + 1] = s.f[i + 1] + F;
    if (i > 0) {
      // G = (d × F) × z · L_i / L_{i-1} = (F (d·z) − d (F·z)) · L_i / L_{i-1}
      const V3 G = (F * zd - d * dot(F, z)) * (s.L[i] * s.invL[i - 1]);
      s.f[i - 1] = s.f[i - 1] + G;
      s.f[i] = s.f[i] - (F + G);
    }
    // carry the frame axis onto segment i (exact while the bend is below ~160°; beyond it
    // the clamp and the re-orthonormalisation keep the axis a unit vector ⊥ d)
    const V cosb = 1.0f + zd;
    const V den = vmax(cosb, splat(kTransportMinDen));
    u = u - (z + d) * (dot(u, d) * vrcp(den));
    if (anyTrue(cosb < kTransportMinDen)) {
      u = u - d * dot(u, d);
      u = u * (1.0f / vsqrt(vmax(dot(u, u), splat(1e-20f))));
    }
    z = d;
  }

  // tensions T_j that keep every segment's length:
  //   b_j T_j − c_j T_{j+1} − c_{j−1} T_{j−1} = m|ė_j|²/L_j + d_j·f_{j+1} − d_j·f_j
  // with b_0 = 1 (the root does not move with the tension), b_j = 2 otherwise,
  // c_j = d_j·d_{j+1}; solved by the Thomas algorithm (the matrix is SPD)
  V cprev = splat(0);
  for (int j = 0; j < ns; ++j) {
    const V3 de = v.a[j + 1] - v.a[j];
    V rhs = dot(de, de) * s.invL[j] * P.mass + dot(s.d[j], s.f[j + 1]);
    const V cj = j + 1 < ns ? dot(s.d[j], s.d[j + 1]) : splat(0);
    if (j == 0) {
      rhs = rhs - dot(s.d[0], r.acc) * P.mass;
      s.cp[0] = cj;  // b_0 = 1
      s.rp[0] = rhs;
    } else {
      rhs = rhs - dot(s.d[j], s.f[j]);
      const V inv = vrcp(2.0f - cprev * s.cp[j - 1]);
      s.cp[j] = cj * inv;
      s.rp[j] = (rhs + cprev * s.rp[j - 1]) * inv;
    }
    cprev = cj;
  }
  s.T[ns - 1] = s.rp[ns - 1];
  for (int j = ns - 2; j >= 0; --j) s.T[j] = s.rp[j] + s.cp[j] * s.T[j + 1];
  // a tension T on a segment of length L stiffens it like a spring of T / L
  for (int j = 0; j < ns; ++j) s.tension_rate = vmax(s.tension_rate, vabs(s.T[j]) * s.invL[j]);

  // accelerations
  for (int i = 1; i < n; ++i) {
    V3 F = s.f[i] - s.d[i - 1] * s.T[i - 1];
    if (i < ns) F = F + s.d[i] * s.T[i];
    sink(i, F * P.inv_mass);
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

// Scratch of one block's integration, and what the restores of its kept sub-steps measured.
struct StepScratch {
  Nodes x0, v0, xs, vs, sx, sv;
  RestoreMeasure restored{splat(0), splat(0)};
};

// One classic RK4 step of length h from the state (x, v), the root following k0 (start),
// km (middle) and k1 (end); then lengths restored (returned: what the restore measured).
// s.tension_rate holds the largest T/L it met.
template <bool kAniso, bool kDamp>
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
    // accumulate the RK4 sums and form the next stage's state node by node
    // (cv may alias vs: node i's stage velocity is read before it is overwritten)
    accelerations<kAniso, kDamp>(P, c, *cx, *cv, *roots[stage], s, [&](int i, const V3& a) {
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
    });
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

// Advances (x, v) over [t, t + h]. A step whose tensions made it unstable for explicit RK4
// (ω·h > 2.8 with ω = 2·sqrt(max T/L / m), a taut segment being a spring of T/L) is
// undone and taken as two half steps, down to h / 2^kMaxRefine; the head kinematics of
// the finer steps are computed on the fly. The restores of the steps kept are measured
// into w.restored (an undone step's are not: its state is thrown away).
template <bool kAniso, bool kDamp>
void advance(const Params& P, const BlockConsts& c, const FrameInputs& in, double t, double h,
             const HeadKinematics& k0, const HeadKinematics& km, const HeadKinematics& k1,
             int depth, Nodes& x, Nodes& v, Scratch& s, StepScratch& w, int& refined) {
  const int n = c.n;
  s.tension_rate = splat(0);
  const RestoreMeasure m =
      rk4Step<kAniso, kDamp>(P, c, k0, km, k1, static_cast<float>(h), x, v, s, w);
  const float limit = static_cast<float>(P.mass * (2.8 / (2.0 * h)) * (2.8 / (2.0 * h)));
  const bool unstable = anyTrue(s.tension_rate > limit);
  if (!unstable || depth >= kMaxRefine) {
    w.restored.length_error = vmax(w.restored.length_error, m.length_error);
    w.restored.move_sq = vmax(w.restored.move_sq, m.move_sq);
    return;
  }
  // redo as two half steps from the state the step started from (kept in w.x0, w.v0)
  ++refined;
  for (int i = 0; i < n; ++i) x.a[i] = w.x0.a[i], v.a[i] = w.v0.a[i];
  const HeadKinematics kq1 = headKinematics(*in.motion, t + 0.25 * h);
  const HeadKinematics kq3 = headKinematics(*in.motion, t + 0.75 * h);
  advance<kAniso, kDamp>(P, c, in, t, 0.5 * h, k0, kq1, km, depth + 1, x, v, s, w, refined);
  advance<kAniso, kDamp>(P, c, in, t + 0.5 * h, 0.5 * h, km, kq3, k1, depth + 1, x, v, s, w,
                         refined);
}

template <bool kAniso, bool kDamp>
BlockResult integrateBlock(const Params& P, const BlockConsts& c, const FrameInputs& in, Nodes& x,
                           Nodes& v, Scratch& s) {
  BlockResult res;
  StepScratch w;
  const int n = c.n;
  int refined = 0;
  // air velocity at the nodes: gusts vary over metres and seconds, so the field is
  // sampled once per frame, at the frame's midpoint and the nodes' start positions
  for (int i = 0; i < n; ++i) s.wind[i] = windAt(in.wind, x.a[i]);
  for (int step = 0; step < in.substeps; ++step) {
    advance<kAniso, kDamp>(P, c, in, in.t0 + step * in.dt, in.dt, in.head[2 * step],
                           in.head[2 * step + 1], in.head[2 * step + 2], 0, x, v, s, w, refined);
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
  P.mass = ph.node_mass;
  P.inv_mass = 1.0f / ph.node_mass;
  P.k_phi = ph.k_phi;
  P.k_theta = ph.k_theta;
  P.k_root = ph.k_root;
  P.damping = ph.bend_damping;
  P.drag = ph.air_drag;
  P.aniso_s0_sq = 0.1f * 0.1f;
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
  const bool damp = P.damping > 0;
  DynamicsStats out;
  BlockConsts c;
  Nodes x, v;
  Scratch scratch;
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
      for (int l = 0; l < kW; ++l) {
        const int sk = lanes[l];
        const Vec3& rp = pool.root_position[sk];
        const Vec3& rn = pool.root_normal[sk];
        const Vec3& rt = pool.root_tangent[sk];
        c.root_p.x[l] = rp.x(), c.root_p.y[l] = rp.y(), c.root_p.z[l] = rp.z();
        c.root_n.x[l] = rn.x(), c.root_n.y[l] = rn.y(), c.root_n.z[l] = rn.z();
        c.root_t.x[l] = rt.x(), c.root_t.y[l] = rt.y(), c.root_t.z[l] = rt.z();
      }
      BlockResult r;
      if (aniso && damp)
        r = integrateBlock<true, true>(P, c, in, x, v, scratch);
      else if (aniso)
        r = integrateBlock<true, false>(P, c, in, x, v, scratch);
      else if (damp)
        r = integrateBlock<false, true>(P, c, in, x, v, scratch);
      else
        r = integrateBlock<false, false>(P, c, in, x, v, scratch);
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
