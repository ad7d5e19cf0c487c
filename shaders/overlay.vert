#version 430

// One full-screen triangle showing a texture: the HUD over the frame, and the
// frame onto the window. u_top_first flips v for images that arrive top row
// first (as Pillow draws them); GL's own render targets store the bottom first.
uniform bool u_top_first;
out vec2 v_uv;

void main() {
    vec2 p = vec2(float((gl_VertexID & 1) << 2) - 1.0, float((gl_VertexID & 2) << 1) - 1.0);
    v_uv = p * 0.5 + 0.5;
    if (u_top_first) v_uv.y = 1.0 - v_uv.y;
    gl_Position = vec4(p, 0.0, 1.0);
}
