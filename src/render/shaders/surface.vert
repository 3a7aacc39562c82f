// Strip and cluster surfaces: refined vertices (positions, tangents along the skeleton)
// as six float streams, the piece and texture coordinates per vertex.
//
// Shaded per vertex, except for what the strand texture and the surface's roundness
// change per fragment: the triangles are a few pixels at the depth the screen asks for,
// and on llvmpipe every instruction of the fragment shader runs for each of the many
// layers of tubes. The vertex gives the Kajiya–Kay terms with the view-facing normal
// across the strands; the fragment multiplies in its texture colour and the volume term
// on its geometric normal (shadeHair of the fragment, to the highlights' normal).
layout(location = 0) in float px;
layout(location = 1) in float py;
layout(location = 2) in float pz;
layout(location = 3) in float tx;
layout(location = 4) in float ty;
layout(location = 5) in float tz;
layout(location = 6) in uint piece;
layout(location = 7) in vec2 uv;  // u root → tip, v across / around

out SurfaceData {
  vec3 world;
  vec2 uv;
  vec3 normal;       // the view-facing normal across the strands
  vec3 ambient;      // multiplies the base colour: ambient and the secondary highlights
  vec3 key_diffuse;  // × base × the key light's volume term (shadowed)
  vec3 fill_diffuse;
  vec3 highlight;    // the white primary highlights, added
  flat vec3 info;  // the piece's alpha, texture repeats across, shadow opacity
  flat uint bits;         // bits 0-5: the mask's salt; bit 6: fading out; bits 7-8: level
} v;

void main() {
  vec3 p = vec3(px, py, pz);
  Piece q = pieces[piece];
  v.world = p;
  v.uv = uv;
  v.info = vec3(q.alpha, q.texture_scale, q.shadow_opacity);
  v.bits = (piece & 63u) | ((q.flags & 4u) != 0u ? 64u : 0u) | ((q.flags & 3u) << 7);
#ifdef SHADOW_PASS
  v.normal = vec3(0.0);
  v.ambient = v.key_diffuse = v.fill_diffuse = v.highlight = vec3(0.0);
  gl_Position = light_view_proj * vec4(p, 1.0);
#else
  vec3 T = normalize(vec3(tx, ty, tz));
  vec3 V = normalize(camera_pos.xyz - p);
  vec3 N = normalize(V - dot(V, T) * T + vec3(1e-6));
  float t = transmittance(p);
  vec3 k = kajiyaKayTerms(T, V, N, key_dir.xyz);
  vec3 f = kajiyaKayTerms(T, V, N, fill_dir.xyz);
  v.normal = N;
  v.ambient = vec3(root_color.w) + t * key_color.rgb * k.z + fill_color.rgb * f.z;
  v.key_diffuse = t * key_color.rgb * k.x;
  v.fill_diffuse = fill_color.rgb * f.x;
  v.highlight = t * key_color.rgb * k.y + fill_color.rgb * f.y;
  gl_Position = view_proj * vec4(p, 1.0);
#endif
}
