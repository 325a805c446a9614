"""GLSL sources: instanced capsules (shaded, soft blob or flat disc) and the backdrop."""

CAPSULE_VS = """
#version 330
in vec2 tmpl;            // x: -1 midpoint, 0 around p0, 1 around p1; y: angle from the axis
in vec2 p0;
in vec2 p1;
in float radius;
in vec4 colour;
in float mode;           // 0 shaded capsule, 1 soft blob (shadow), 2 flat disc (marker)
uniform vec2 scale;
uniform vec2 offset;
uniform float px_m;      // one pixel in metres: the outline grows by it for the AA ramp
out vec2 v_world;
flat out vec2 v_p0;
flat out vec2 v_p1;
flat out float v_r;
flat out vec4 v_colour;
flat out float v_mode;
void main() {
    vec2 d = p1 - p0;
    float len = length(d);
    vec2 dir = len > 1e-9 ? d / len : vec2(1.0, 0.0);
    vec2 pos;
    if (tmpl.x < 0.0) {
        pos = 0.5 * (p0 + p1);
    } else {
        vec2 c = tmpl.x > 0.5 ? p1 : p0;
        float a = atan(dir.y, dir.x) + tmpl.y;
        pos = c + (radius + px_m) * vec2(cos(a), sin(a));
    }
    v_world = pos; v_p0 = p0; v_p1 = p1; v_r = radius;
    v_colour = colour; v_mode = mode;
    gl_Position = vec4(pos * scale + offset, 0.0, 1.0);
}
"""

CAPSULE_FS = """
#version 330
in vec2 v_world;
flat in vec2 v_p0;
flat in vec2 v_p1;
flat in float v_r;
flat in vec4 v_colour;
flat in float v_mode;
uniform vec3 light_dir;
uniform float px_m;
out vec4 f_colour;
void main() {
    vec2 pa = v_world - v_p0;
    vec2 ba = v_p1 - v_p0;
    float h = clamp(dot(pa, ba) / max(dot(ba, ba), 1e-12), 0.0, 1.0);
    vec2 off = pa - ba * h;
    float d = length(off);
    float rr = min(d / max(v_r, 1e-9), 1.0);
    // analytic anti-aliasing: the pixel's coverage of the exact outline
    float coverage = clamp((v_r - d) / px_m + 0.5, 0.0, 1.0);
    if (v_mode > 1.5) {
        f_colour = vec4(v_colour.rgb, v_colour.a * coverage);
        return;
    }
    if (v_mode > 0.5) {
        float a = 1.0 - smoothstep(0.0, 1.0, rr);
        f_colour = vec4(v_colour.rgb, v_colour.a * a * a);
        return;
    }
    vec3 n = vec3(off / max(v_r, 1e-9), sqrt(max(1.0 - rr * rr, 0.0)));
    float diffuse = max(dot(n, light_dir), 0.0);
    vec3 halfway = normalize(light_dir + vec3(0.0, 0.0, 1.0));
    float s = max(dot(n, halfway), 0.0);
    s *= s; s *= s; s *= s; s *= s; s *= s;  // ^32
    float edge = 1.0 - n.z;
    vec3 c = v_colour.rgb * (0.32 + 0.68 * diffuse - 0.15 * edge * edge) + 0.22 * s;
    f_colour = vec4(c, v_colour.a * coverage);
}
"""

BACKDROP_VS = """
#version 330
in vec2 pos;                   // world, m
in vec4 colour;
in float tex;                  // 0 plain, 1 wall texture, 2 floor texture
uniform vec2 scale;
uniform vec2 offset;
out vec2 v_world;
out vec4 v_colour;
flat out float v_tex;
void main() {
    v_world = pos; v_colour = colour; v_tex = tex;
    gl_Position = vec4(pos * scale + offset, 0.999, 1.0);
}
"""

BACKDROP_FS = """
#version 330
in vec2 v_world;
in vec4 v_colour;
flat in float v_tex;
uniform sampler2D wall_tex;
uniform sampler2D floor_tex;
uniform float tex_m;           // texture tile size, m
out vec4 f_colour;
void main() {
    vec4 c = v_colour;
    if (v_tex > 1.5) {
        c.rgb *= texture(floor_tex, v_world / (0.5 * tex_m)).rgb * 1.6;
    } else if (v_tex > 0.5) {
        c.rgb *= texture(wall_tex, v_world / tex_m).rgb * 1.6;
    }
    f_colour = c;
}
"""

COMPOSITE_VS = """
#version 330
in vec2 pos;                 // the viewport's corners, -1..1
void main() {
    gl_Position = vec4(pos, 0.0, 1.0);
}
"""

# the multisampled figure (premultiplied colour, coverage), resolved (its samples
# averaged) while it is laid over the frame
COMPOSITE_FS = """
#version 330
uniform sampler2DMS region;
uniform ivec2 origin;        // the region's lower-left pixel in the frame
uniform int samples;
out vec4 f_colour;
void main() {
    ivec2 p = ivec2(gl_FragCoord.xy) - origin;
    vec4 c = vec4(0.0);
    for (int i = 0; i < samples; ++i) {
        c += texelFetch(region, p, i);
    }
    f_colour = c / float(samples);
}
"""
