#version 430

// One full-screen triangle; v_uv runs 0..1 over the screen with v = 0 at the
// top, because the overlay image arrives top row first (as Pillow draws it).
out vec2 v_uv;

void main() {
    vec2 p = vec2(float((gl_VertexID & 1) << 2) - 1.0, float((gl_VertexID & 2) << 1) - 1.0);
    v_uv = vec2(p.x * 0.5 + 0.5, 0.5 - p.y * 0.5);
    gl_Position = vec4(p, 0.0, 1.0);
}
