// Strand curves: one vertex per subdivided point, positions and tangents as six float
// streams (the geometry's structure-of-arrays, uploaded without interleaving), the curve
// each point belongs to as an integer stream.
layout(location = 0) in float px;
layout(location = 1) in float py;
layout(location = 2) in float pz;
layout(location = 3) in float tx;
layout(location = 4) in float ty;
layout(location = 5) in float tz;
layout(location = 6) in uint curve;

#ifdef STRAND_CAPTURE
layout(std430, binding = 2) writeonly buffer Captured { vec4 captured[]; };
#endif

out VertexData {
  vec3 color;       // main pass: shaded and gamma-encoded
  flat float alpha;  // coverage: the cross-fade alpha (× strand coverage in the main pass)
  flat uint bits;   // bits 0-5: the mask's salt (curve & 63); bit 6: fading out
} v;

void main() {
  vec3 p = vec3(px, py, pz);
  Curve c = curves[curve];
  v.bits = (curve & 63u) | ((c.flags & 4u) != 0u ? 64u : 0u);
  // shaded per point: a strand is a pixel wide and its points a few pixels apart, so
  // per-fragment shading would cost many times as much for the same picture (on
  // llvmpipe a 1-pixel line runs the fragment shader on whole 4×4 blocks); the colour is
  // gamma-encoded here, so the fragment shader only writes it
  float u = float(uint(gl_VertexID) - c.first) / float(max(c.count, 2u) - 1u);
  vec3 base = mix(root_color.rgb, tip_color.rgb, u) * c.brightness;
  if (misc.x > 0.5) base = mix(base, overlayColor(c.flags & 3u), 0.75);
  vec3 T = normalize(vec3(tx, ty, tz));
  vec3 V = normalize(camera_pos.xyz - p);
  // a strand has no surface normal: the one facing the viewer across the strand
  vec3 N = normalize(V - dot(V, T) * T + vec3(1e-6));
  v.color = encodeOutput(shadeHair(p, T, N, base, transmittance(p))).rgb;
  v.alpha = c.alpha * misc.y;
  gl_Position = view_proj * vec4(p, 1.0);
#ifdef STRAND_CAPTURE
  // the CPU rasteriser's input (strand_raster.h, RasterPoint): window x, y, depth and clip
  // w, then the shaded colour
  vec4 cp = gl_Position;
  vec3 ndc = cp.xyz / cp.w;
  captured[2 * gl_VertexID] = vec4((ndc.xy * 0.5 + 0.5) * view.xy, ndc.z * 0.5 + 0.5, cp.w);
  captured[2 * gl_VertexID + 1] = vec4(v.color, 0.0);
#endif
}
