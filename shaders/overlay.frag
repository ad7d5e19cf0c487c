#version 430

// The HUD image, straight (not premultiplied) alpha; blending happens in GL.
layout(binding = 7) uniform sampler2D u_overlay;
in vec2 v_uv;
out vec4 f_color;

void main() {
    f_color = texture(u_overlay, v_uv);
}
