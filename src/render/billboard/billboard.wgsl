// Camera-facing billboards, one instance per particle, read straight from the simulation's
// particle buffer. Colour comes from temperature through the palette's emission table
// (`src/render/palette.rs`: blackbody emission, tone-mapped, or an artist's ramp), and the
// heat sources' reaction zones glow blue at their bottom; ambient air is not drawn at all.
// Blending is additive, so overlapping billboards give the same result in any draw order.
// With SMOKE the same quads draw the particles' smoke instead, over what is behind it by its
// opacity (Beer-Lambert in the smoke fraction), lit by the scene's lights, in a pass before
// the flame's.
// In a view with a depth prepass they are soft particles: they fade near the scene's
// geometry.
#import bevy_render::view::View
#import bevy_sph_fire::common::GpuParticle

// `palette::EMISSION_SAMPLES`, `gpu_types::MAX_REACTION_ZONES` and `MAX_SMOKE_LIGHTS`.
const EMISSION_SAMPLES: u32 = #{EMISSION_SAMPLES}u;
const MAX_REACTION_ZONES: u32 = #{MAX_REACTION_ZONES}u;
const MAX_SMOKE_LIGHTS: u32 = #{MAX_SMOKE_LIGHTS}u;

// A heat source, the flame's reaction zone (`GpuReactionZone`).
struct GpuReactionZone {
    volume_to_box: mat4x4<f32>,
    half_extents: vec3<f32>,
    // 1: only burning gas glows (a wick's flame base).
    burning_only: u32,
    // Against gravity, in the box's frame.
    up: vec3<f32>,
    padding_b: f32,
}

// A point light that lights the smoke (`GpuSmokeLight`).
struct GpuSmokeLight {
    position: vec3<f32>,
    inverse_range_squared: f32,
    // Linear colour times luminous intensity, cd.
    intensity: vec3<f32>,
    padding: f32,
}

struct GpuBillboardParams {
    world_from_volume: mat4x4<f32>,
    // Premultiplied by opacity, as is the table.
    reaction_color: vec4<f32>,
    // The share of the light on smoke that it scatters towards the camera.
    smoke_color: vec4<f32>,
    // Ambient and directional light on smoke, as a white diffuse surface's radiance, cd/m².
    smoke_uniform_light: vec4<f32>,
    // Emission at temperatures evenly spaced from ambient to the hottest source.
    emission: array<vec4<f32>, EMISSION_SAMPLES>,
    reaction_zones: array<GpuReactionZone, MAX_REACTION_ZONES>,
    smoke_lights: array<GpuSmokeLight, MAX_SMOKE_LIGHTS>,
    ambient_temperature: f32,
    hottest_temperature: f32,
    size: f32,
    softness: f32,
    // View-space distance over which a billboard fades as it nears the scene (soft particles).
    soft_distance: f32,
    // Motion stretch, seconds, and the most a billboard is lengthened (times its size).
    velocity_stretch: f32,
    max_stretch: f32,
    reaction_zone_count: u32,
    // A billboard of smoke fraction Y is 1 - exp(-smoke_absorption Y) opaque.
    smoke_absorption: f32,
    // The heat release, W/kg, at which burning gas glows the reaction colour in full.
    full_glow_heat_release: f32,
    smoke_light_count: u32,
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
    // The smoke's opacity (0 in the flame's additive pass).
    @location(2) alpha: f32,
}

// How much of a particle at `x` glows as reaction zone `zone`: fully in the box's lower
// two fifths, fading out towards its top, none outside it.
fn reaction(zone: GpuReactionZone, x: vec3<f32>) -> f32 {
    let local = (zone.volume_to_box * vec4<f32>(x, 1.0)).xyz;
    if any(abs(local) > zone.half_extents) {
        return 0.0;
    }
    let reach = max(dot(abs(zone.up), zone.half_extents), 1e-6);
    let height = 0.5 * (dot(local, zone.up) / reach + 1.0);
    return 1.0 - smoothstep(0.4, 1.0, height);
}

// Colour (premultiplied by opacity) of `particle`: the palette at its temperature, or the
// reaction's glow where it burns or sits in a heat source's reaction zone.
fn emission(particle: GpuParticle) -> vec3<f32> {
    let span = max(billboard.hottest_temperature - billboard.ambient_temperature, 1e-3);
    let u = clamp((particle.temperature - billboard.ambient_temperature) / span, 0.0, 1.0)
        * f32(EMISSION_SAMPLES - 1u);
    let below = min(u32(u), EMISSION_SAMPLES - 2u);
    let glow = mix(billboard.emission[below].rgb, billboard.emission[below + 1u].rgb, u - f32(below));
    // Where fuel burns, the reaction glows by the heat it releases; in a heat source's box,
    // at the box's bottom.
    let burning = clamp(particle.heat_release / billboard.full_glow_heat_release, 0.0, 1.0);
    var zone = burning;
    // At a wick's flame base, gas that burns at a hundredth of the full glow's rate glows
    // fully: that is where the fuel meets the air, blue in a candle.
    let base = clamp(100.0 * burning, 0.0, 1.0);
    for (var z = 0u; z < billboard.reaction_zone_count; z++) {
        let reaction_zone = billboard.reaction_zones[z];
        var glow = reaction(reaction_zone, particle.position);
        if reaction_zone.burning_only == 1u {
            glow *= base;
        }
        zone = max(zone, glow);
    }
    return mix(glow, billboard.reaction_color.rgb, zone);
}

// The light falling on smoke at `x`, world space, as the radiance a white diffuse surface
// facing every light would send back (Bevy's units, before the view's exposure): the uniform
// light, and each point light's illuminance over pi with Bevy's distance and range falloff.
// Smoke scatters light every way, so it takes no normal, and it casts no shadow.
fn smoke_light(x: vec3<f32>) -> vec3<f32> {
    var light = billboard.smoke_uniform_light.rgb;
    for (var i = 0u; i < billboard.smoke_light_count; i++) {
        let lamp = billboard.smoke_lights[i];
        let to_lamp = lamp.position - x;
        let distance_squared = dot(to_lamp, to_lamp);
        let range = saturate(1.0 - pow(distance_squared * lamp.inverse_range_squared, 2.0));
        light += lamp.intensity * range * range / (max(distance_squared, 1e-4) * 3.14159265);
    }
    return light;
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
    let center = (billboard.world_from_volume * vec4<f32>(particle.position, 1.0)).xyz;
#ifdef SMOKE
    out.alpha = 1.0 - exp(-billboard.smoke_absorption * particle.composition.z);
    out.color = billboard.smoke_color.rgb * smoke_light(center) * view.exposure * out.alpha;
    if out.alpha < 1.0 / 1024.0 {
#else
    out.alpha = 0.0;
    out.color = emission(particle);
    if max(out.color.r, max(out.color.g, out.color.b)) < 1.0 / 1024.0 {
#endif
        // Invisible air: a degenerate quad outside the clip volume, so no fragment runs.
        out.clip_position = vec4<f32>(2.0, 2.0, 2.0, 1.0);
        return out;
    }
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
    return vec4<f32>(in.color * falloff, in.alpha * falloff);
}
