// Camera-facing billboards, one instance per particle, read straight from the simulation's
// particle buffer. Colour and opacity come from temperature (paper §3.4): flame particles
// (above the threshold) ramp from red at the threshold to the hot core at the source's
// temperature, cooler particles show as faint hot air, ambient air is not drawn at all.
// Blending is additive, so overlapping billboards give the same result in any draw order.
// In a view with a depth prepass they are soft particles: they fade near the scene's
// geometry.
#import bevy_render::view::View
#import bevy_sph_fire::common::GpuParticle

struct GpuBillboardParams {
    world_from_volume: mat4x4<f32>,
    core_color: vec4<f32>,
    flame_color: vec4<f32>,
    hot_air_color: vec4<f32>,
    flame_threshold: f32,
    core_temperature: f32,
    ambient_temperature: f32,
    size: f32,
    flame_opacity: f32,
    hot_air_opacity: f32,
    softness: f32,
    // View-space distance over which a billboard fades as it nears the scene (soft particles).
    soft_distance: f32,
    // Motion stretch, seconds, and the most a billboard is lengthened (times its size).
    velocity_stretch: f32,
    max_stretch: f32,
    _padding: vec2<f32>,
}

@group(0) @binding(0) var<uniform> view: View;
@group(1) @binding(0) var<uniform> billboard: GpuBillboardParams;
@group(1) @binding(1) var<storage, read> particles: array<GpuParticle>;
#ifdef SOFT_PARTICLES
// The view's depth prepass: the opaque scene's depth, which the main pass cannot sample.
#ifdef MULTISAMPLED
@group(2) @binding(0) var scene_depth: texture_depth_multisampled_2d;
#else
@group(2) @binding(0) var scene_depth: texture_depth_2d;
#endif
#endif

struct VertexOutput {
    @builtin(position) clip_position: vec4<f32>,
    @location(0) corner: vec2<f32>,
    // Premultiplied by opacity.
    @location(1) color: vec3<f32>,
}

// Colour (premultiplied by opacity) of a particle at temperature `t`.
fn emission(t: f32) -> vec3<f32> {
    if t > billboard.flame_threshold {
        let span = max(billboard.core_temperature - billboard.flame_threshold, 1e-3);
        let heat = smoothstep(0.0, 1.0, clamp((t - billboard.flame_threshold) / span, 0.0, 1.0));
        let color = mix(billboard.flame_color.rgb, billboard.core_color.rgb, heat);
        return color * billboard.flame_opacity;
    }
    let span = max(billboard.flame_threshold - billboard.ambient_temperature, 1e-3);
    let warmth = clamp((t - billboard.ambient_temperature) / span, 0.0, 1.0);
    return billboard.hot_air_color.rgb * (billboard.hot_air_opacity * warmth * warmth);
}

@vertex
fn vertex(
    @builtin(vertex_index) vertex_index: u32,
    @builtin(instance_index) instance_index: u32,
) -> VertexOutput {
    var corners = array<vec2<f32>, 6>(
        vec2(-1.0, -1.0), vec2(1.0, -1.0), vec2(1.0, 1.0),
        vec2(-1.0, -1.0), vec2(1.0, 1.0), vec2(-1.0, 1.0),
    );
    let particle = particles[instance_index];
    var out: VertexOutput;
    out.corner = corners[vertex_index];
    out.color = emission(particle.temperature);
    if max(out.color.r, max(out.color.g, out.color.b)) < 1.0 / 1024.0 {
        // Invisible air: a degenerate quad outside the clip volume, so no fragment runs.
        out.clip_position = vec4<f32>(2.0, 2.0, 2.0, 1.0);
        return out;
    }
    let center = (billboard.world_from_volume * vec4<f32>(particle.position, 1.0)).xyz;
    let right = view.world_from_view[0].xyz;
    let up = view.world_from_view[1].xyz;
    // The size is in the volume's units, so it scales with the volume.
    let half_size = 0.5 * billboard.size * length(billboard.world_from_volume[0].xyz);
    // Motion stretch: the quad's x axis along the velocity as the camera sees it, lengthened
    // by the distance covered in `velocity_stretch` seconds.
    let velocity = (billboard.world_from_volume * vec4<f32>(particle.velocity, 0.0)).xyz;
    let on_screen = vec2<f32>(dot(velocity, right), dot(velocity, up));
    let speed = length(on_screen);
    var along = vec2<f32>(1.0, 0.0);
    var stretch = 1.0;
    if speed * billboard.velocity_stretch > 1e-6 * half_size {
        along = on_screen / speed;
        stretch = min(1.0 + speed * billboard.velocity_stretch / (2.0 * half_size), billboard.max_stretch);
    }
    let across = vec2<f32>(-along.y, along.x);
    let offset = (along * out.corner.x * stretch + across * out.corner.y) * half_size;
    let world = center + right * offset.x + up * offset.y;
    out.clip_position = view.clip_from_world * vec4<f32>(world, 1.0);
    return out;
}

// Distance in front of the camera of a point at framebuffer depth `depth` (reverse-Z), for
// perspective and orthographic views alike.
fn view_distance(depth: f32) -> f32 {
    let p = view.view_from_clip * vec4<f32>(0.0, 0.0, depth, 1.0);
    return -p.z / p.w;
}

@fragment
fn fragment(in: VertexOutput) -> @location(0) vec4<f32> {
    // A soft round falloff computed here, so no texture is needed.
    let r2 = dot(in.corner, in.corner);
    if r2 >= 1.0 {
        discard;
    }
    var falloff = pow(1.0 - r2, billboard.softness);
#ifdef SOFT_PARTICLES
    // Fade as the billboard nears the geometry behind it, so no hard line cuts across where a
    // flat billboard meets a solid (the candle, the table).
    let scene = textureLoad(scene_depth, vec2<i32>(in.clip_position.xy), 0);
    let gap = view_distance(scene) - view_distance(in.clip_position.z);
    falloff *= clamp(gap / billboard.soft_distance, 0.0, 1.0);
#endif
    return vec4<f32>(in.color * falloff, 0.0);
}
