// Parallax correction against an oriented box (an AABB has identity axes).
// The ray p + t*d is taken into the box's frame, intersected with the slabs
// from inside, and the hit point brought back out; the cube is then sampled
// along hit - capture point. Mirrors engine/parallax.py (tested against it).

// Where the ray p + t*d leaves the box: the t of the nearest far slab (>= 0).
float box_exit_t(vec3 p, vec3 d, vec3 center, vec3 half_size, vec3 ax, vec3 ay, vec3 az) {
    mat3 to_box = transpose(mat3(ax, ay, az));
    vec3 lp = to_box * (p - center);
    vec3 ld = to_box * d;
    // Points slightly outside still find the far wall; zero components give
    // +inf (never the minimum), not NaN.
    vec3 safe = vec3(abs(ld.x) > 1e-8 ? ld.x : 1e-8, abs(ld.y) > 1e-8 ? ld.y : 1e-8,
                     abs(ld.z) > 1e-8 ? ld.z : 1e-8);
    vec3 t_far = max((half_size - lp) / safe, (-half_size - lp) / safe);
    return max(min(min(t_far.x, t_far.y), t_far.z), 0.0);
}

vec3 parallax_direction(vec3 p, vec3 d, vec3 capture, vec3 center, vec3 half_size,
                        vec3 ax, vec3 ay, vec3 az) {
    float t = box_exit_t(p, d, center, half_size, ax, ay, az);
    vec3 dir = p + d * t - capture;
    return dot(dir, dir) > 1e-12 ? dir : d;
}

// Depth parallax (distance impostors, Szirmay-Kalos et al. 2005): the capture
// kept, per texel, the depth of what it saw; the reflected ray is marched
// through those distances. Constants come from Python (engine/parallax.py,
// which holds the numpy twin of this march; the backend #defines them).
#ifndef DEPTH_STEPS
#define DEPTH_STEPS 12
#define DEPTH_REFINE 5
#define DEPTH_CURVE 0.4
#define DEPTH_THICK 0.1
#define DEPTH_FILL_STEP 0.2
#define DEPTH_FILL_RINGS 6
#define DEPTH_FILL_OUT 0.06
#define DEPTH_TOL_ABS 0.05
#define DEPTH_TOL_REL 0.05
#define DEPTH_REACH 0.995
#endif
// CAPTURE_NEAR, CAPTURE_FAR: every shader's (engine/gl/shaders.py, from engine/render/frame.py)

// The depth along the face's axis (the largest component of q) of what the
// capture saw in direction q, minus q's own: >= 0 where q lies behind it.
float behind_captured(samplerCubeArray depth, float layer, vec3 q) {
    float z = textureLod(depth, vec4(q, layer), 0.0).r;
    float seen = (CAPTURE_NEAR * CAPTURE_FAR) / (CAPTURE_FAR - z * (CAPTURE_FAR - CAPTURE_NEAR));
    vec3 a = abs(q);
    return max(max(a.x, a.y), a.z) - seen;
}

// Where a ray that went behind an object meets the box. If the capture saw
// that point, it is the answer (the ray came out beside the object). If the
// occluder hides it too, what is there is not in the cube (the box would show
// the occluder again: a ghost of it); the guess is the nearest point of the
// same wall the capture saw, looked for along the wall's axes at doubling
// distances, else ``edge`` (the background seen from the ray's last step in front).
vec3 depth_fill(samplerCubeArray depth, float layer, vec3 box, vec3 edge, vec3 capture,
                vec3 center, vec3 half_size, vec3 ax, vec3 ay, vec3 az) {
    mat3 axes = mat3(ax, ay, az);
    vec3 lb = transpose(axes) * (box + capture - center);  // in the box's frame
    vec3 r = abs(lb) / half_size;  // the wall it is on: the largest
    int wall = r.x >= r.y && r.x >= r.z ? 0 : (r.y >= r.z ? 1 : 2);
    vec3 e1 = wall == 0 ? vec3(0.0, 1.0, 0.0) : vec3(1.0, 0.0, 0.0);  // along it
    vec3 e2 = wall == 2 ? vec3(0.0, 1.0, 0.0) : vec3(0.0, 0.0, 1.0);
    // One loop, the box point first (n = 0): a CPU rasteriser runs a loop's
    // first pass even where no pixel needs it, so this costs one depth read there.
    for (int n = 0; n <= 4 * DEPTH_FILL_RINGS; ++n) {
        int m = (n - 1) & 3;
        float reach = n == 0 ? 0.0 : DEPTH_FILL_STEP * float(1 << ((n - 1) >> 2));
        vec3 e = (m < 2 ? e1 : e2) * ((m & 1) == 0 ? reach : -reach);
        vec3 c = n == 0 ? box : axes * clamp(lb + e, -half_size, half_size) + center - capture;
        vec3 aq = abs(c);
        float tol = DEPTH_TOL_ABS + DEPTH_TOL_REL * max(max(aq.x, aq.y), aq.z);
        // Seen: returned DEPTH_FILL_OUT farther out, off the occluder's edge,
        // whose colour the lookup's filter would blend in (a dotted halo).
        if (abs(behind_captured(depth, layer, c)) < tol) {
            if (n == 0) return c;
            vec3 out_ = clamp(lb + e * (1.0 + DEPTH_FILL_OUT / reach), -half_size, half_size);
            return axes * out_ + center - capture;
        }
    }
    return dot(edge, edge) > 1e-12 ? edge : box;
}

// The cube lookup direction for the ray p + t*d, t in (0, t_box], marched
// through the capture's depths: a linear search for the first step that lands
// behind what the capture saw, bisection, then a secant step. A crossing where
// the depth jumps is a silhouette: the ray went behind an object, into what
// the capture point cannot see. Less than DEPTH_THICK behind it, the ray has
// met the object's hidden side (its silhouette is the guess); farther, it
// passed behind the object, and the box is used (see depth_fill). ``unseen``:
// the box point, returned, is hidden from the capture too; only with
// ROOM_FILL (the box is the level's room, which the caller shades: room.glsl),
// else depth_fill guesses and ``unseen`` stays false.
vec3 depth_direction(samplerCubeArray depth, float layer, vec3 p, vec3 d, vec3 capture,
                     float t_box, vec3 center, vec3 half_size, vec3 ax, vec3 ay, vec3 az,
                     out bool unseen) {
    unseen = false;
    vec3 o = p - capture;
    float t_end = t_box * DEPTH_REACH;
    float a = 0.0, fa = -1.0, b = 0.0, fb = 0.0;
    bool found = false;
    for (int i = 1; i <= DEPTH_STEPS; ++i) {
        float x = float(i) / float(DEPTH_STEPS);
        float t = t_end * x * (1.0 - DEPTH_CURVE + DEPTH_CURVE * x);
        float f = behind_captured(depth, layer, o + d * t);
        // No break at the first step behind: every step is read. A loop of a
        // constant count with no break is unrolled, and on llvmpipe that is
        // cheaper than the lanes stopping early (docs/performance.md).
        if (!found) {
            if (f >= 0.0) {
                b = t;
                fb = f;
                found = true;
            } else {
                a = t;
                fa = f;
            }
        }
    }
    vec3 box = o + d * t_box;
    if (!found) return box;
    float a0 = a;  // the last step in front, well clear of any silhouette
    for (int k = 0; k < DEPTH_REFINE; ++k) {
        float m = 0.5 * (a + b);
        float f = behind_captured(depth, layer, o + d * m);
        if (f >= 0.0) {
            b = m;
            fb = f;
        } else {
            a = m;
            fa = f;
        }
    }
    float t = a + (b - a) * (-fa) / max(fb - fa, 1e-6);
    vec3 q = o + d * t;
    vec3 aq = abs(q);
    bool surface = fb - fa < DEPTH_TOL_ABS + DEPTH_TOL_REL * max(max(aq.x, aq.y), aq.z);
    if (surface && dot(q, q) > 1e-12) return q;
    if (fb < DEPTH_THICK) return o + d * b;  // the object's hidden side
#ifdef ROOM_FILL
    vec3 ab = abs(box);
    unseen = abs(behind_captured(depth, layer, box))
             >= DEPTH_TOL_ABS + DEPTH_TOL_REL * max(max(ab.x, ab.y), ab.z);
    return box;
#else
    return depth_fill(depth, layer, box, o + d * a0, capture, center, half_size, ax, ay, az);
#endif
}
