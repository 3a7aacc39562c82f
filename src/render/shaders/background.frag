in vec2 uv;
layout(location = 0) out vec4 color;

void main() {
  color = encodeOutput(mix(bg_bottom.rgb, bg_top.rgb, uv.y));
}
