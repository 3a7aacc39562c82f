// The CPU strand path's colours (render/strand_raster.h): every strand point shaded as
// strand.vert shades it, packed to RGBA8 (one uint a point: llvmpipe's buffer writes cost
// more than the shading; the CPU projects the points itself). A compute shader, because
// llvmpipe runs those across its threads (a vertex shader runs on one).
layout(local_size_x = 64) in;
layout(std430, binding = 3) readonly buffer Px { float px[]; };
layout(std430, binding = 4) readonly buffer Py { float py[]; };
layout(std430, binding = 5) readonly buffer Pz { float pz[]; };
layout(std430, binding = 6) readonly buffer Tx { float tx[]; };
layout(std430, binding = 7) readonly buffer Ty { float ty[]; };
layout(std430, binding = 8) readonly buffer Tz { float tz[]; };
layout(std430, binding = 9) readonly buffer PointCurve { uint point_curve[]; };
layout(std430, binding = 2) writeonly buffer Captured { uint captured[]; };
layout(location = 0) uniform uint point_count;

void main() {
  uint i = gl_GlobalInvocationID.x;
  if (i >= point_count) return;
  vec3 p = vec3(px[i], py[i], pz[i]);
  vec3 color = strandPointColor(i, p, vec3(tx[i], ty[i], tz[i]), curves[point_curve[i]]);
  captured[i] = packUnorm4x8(vec4(color, 1.0));
}
