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

out VertexData {
  vec3 color;       // main pass: shaded and gamma-encoded
  flat float alpha;  // coverage: the cross-fade alpha (× strand coverage in the main pass)
  flat uint bits;   // bits 0-5: the mask's salt (curve & 63); bit 6: fading out
} v;

void main() {
  vec3 p = vec3(px, py, pz);
  Curve c = curves[curve];
  v.bits = (curve & 63u) | ((c.flags & 4u) != 0u ? 64u : 0u);
  v.color = strandPointColor(uint(gl_VertexID), p, vec3(tx, ty, tz), c);
  v.alpha = c.alpha * misc.y;
  gl_Position = view_proj * vec4(p, 1.0);
}
