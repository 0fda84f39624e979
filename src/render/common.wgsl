// Shared by every fire compute pass: the particle and parameter layouts, the cubic-spline
// kernel (paper eqs. 2-3, with eq. 3's inner branch corrected to 3/4) and the periodic grid.
// The Rust mirrors of these structs are in `src/render/gpu_types.rs`; a test parses this file
// and checks that every size and offset matches.
#define_import_path bevy_sph_fire::common

struct GpuParticle {
    position: vec3<f32>,
    temperature: f32,
    velocity: vec3<f32>,
    density: f32,
    acceleration: vec3<f32>,
    pressure: f32,
    // Mass fractions of fuel, oxygen and smoke (`sim::combustion::Composition`).
    composition: vec3<f32>,
    // Heat its burning released, W/kg, over the last `HEAT_RELEASE_TIME`.
    heat_release: f32,
}

struct GpuSimParams {
    domain_size: vec3<f32>,
    particle_count: u32,
    cells: vec3<u32>,
    cell_count: u32,
    cell_size: vec3<f32>,
    smoothing_length: f32,
    // Gravity times the buoyancy scale.
    buoyancy: vec3<f32>,
    mass: f32,
    external_acceleration: vec3<f32>,
    rest_density: f32,
    // The surrounding air's velocity, which drag relaxes to.
    air_velocity: vec3<f32>,
    air_drag: f32,
    stiffness: f32,
    viscosity: f32,
    thermal_diffusivity: f32,
    ambient_temperature: f32,
    time_step: f32,
    max_speed: f32,
    background_pressure: f32,
    cooling_rate: f32,
    // The hot gas's Planck-mean absorption coefficient, 1/m.
    radiative_absorption: f32,
    // How far hot gas expands, 0 to 1.
    thermal_expansion: f32,
    source_box_count: u32,
    flame_threshold: f32,
    kernel_norm: f32,
    vorticity_confinement: f32,
    wind_zone_count: u32,
    // One bit per open axis (x 1, y 2, z 4).
    open_faces: u32,
    // Colliders in use. With any, `sorted` holds the boundary particles after the volume's
    // own, and `cell_start` their cells' starts after its own, from entry cell_count + 1.
    collider_count: u32,
    // Neighbours each particle's list holds (see `neighbor_slot`); 0 where the device cannot
    // bind a table that large.
    neighbor_capacity: u32,
    // Rows of the neighbour table its first page holds; the rest are in the second.
    neighbor_page_rows: u32,
    // The fuel (`sim::combustion::Combustion`): the temperature rise of burning all of a
    // particle, dH / c_p, K; then its constants as there.
    combustion_heat: f32,
    stoichiometric_oxygen: f32,
    ignition_temperature: f32,
    burn_rate: f32,
    soot_yield: f32,
    condensation_temperature: f32,
    condensation_rate: f32,
    heat_of_combustion: f32,
    critical_flame_temperature: f32,
    fuel_lewis_number: f32,
    _padding_a: u32,
    _padding_b: u32,
    _padding_c: u32,
}

// A heat or fuel source (`sim::SourceBox`): where `holds_temperature` is 1 the air inside
// takes `temperature`, at once where `heating_rate` is 0 and as 1 - exp(-rate dt) of the way
// otherwise; fuel vapour is mixed into each particle inside at `fuel_release` kg/s.
struct GpuSourceBox {
    // Volume-local position to the box's own frame, where the box is centred and axis-aligned.
    volume_to_box: mat4x4<f32>,
    half_extents: vec3<f32>,
    temperature: f32,
    fuel_release: f32,
    vapour_temperature: f32,
    holds_temperature: u32,
    heating_rate: f32,
}

// A local draught (src/sim/mod.rs `VolumeWindZone`): `acceleration` and the air's `velocity`
// inside a box of `half_extents` rounded by `radius`, fading as (1 - d/falloff)^2 over the
// distance d beyond it.
struct GpuWindZone {
    volume_to_zone: mat4x4<f32>,
    half_extents: vec3<f32>,
    radius: f32,
    acceleration: vec3<f32>,
    falloff: f32,
    velocity: vec3<f32>,
}

// Every wind zone of a volume, in a uniform (MAX_WIND_ZONES is `wind::MAX_WIND_ZONES`).
const MAX_WIND_ZONES: u32 = #{MAX_WIND_ZONES}u;
struct GpuWindZones {
    zones: array<GpuWindZone, MAX_WIND_ZONES>,
}

// A rigid solid (src/sim/boundary.rs `SolidCollider`): a box of `half_extents` rounded by
// `radius`, moving at `velocity` and turning at `angular_velocity` about `centre`. Padding
// names: naga_oil refuses, in an imported module, a leading underscore or a trailing digit.
struct GpuCollider {
    volume_to_collider: mat4x4<f32>,
    half_extents: vec3<f32>,
    radius: f32,
    velocity: vec3<f32>,
    padding_a: f32,
    angular_velocity: vec3<f32>,
    padding_b: f32,
    centre: vec3<f32>,
    padding_c: f32,
}

// Every collider of a volume, in a uniform (MAX_FIRE_COLLIDERS is `collider::MAX_FIRE_COLLIDERS`).
const MAX_FIRE_COLLIDERS: u32 = #{MAX_FIRE_COLLIDERS}u;
struct GpuColliders {
    colliders: array<GpuCollider, MAX_FIRE_COLLIDERS>,
}

// Particle passes run one invocation per particle in workgroups of this size, and the
// Laplacian's softening is eta^2 = LAPLACIAN_SOFTENING s^2. Values written as shader defs come from
// Rust as shader defs (`pipelines::fire_shader_defs`); every other constant here has a Rust
// twin of the same name, and a test reads both and compares them.
const PARTICLE_WORKGROUP: u32 = #{PARTICLE_WORKGROUP}u;
const LAPLACIAN_SOFTENING: f32 = 0.01;
const ABSOLUTE_ZERO_CELSIUS: f32 = -273.15;
// `equations::STEFAN_BOLTZMANN` and `equations::AIR_HEAT_CAPACITY_KELVIN`, as literals (a
// shader def carries no float); `wgsl_constants_are_the_rust_ones`
// holds them equal.
const STEFAN_BOLTZMANN: f32 = 5.670374e-8;
const AIR_HEAT_CAPACITY_KELVIN: f32 = 405935.40625;
// Grid cells per kernel support on each axis: a particle's neighbours lie within this many
// cells of its own, in NEIGHBOR_ROWS rows of x-adjacent cells.
const NEIGHBOR_REACH: i32 = #{NEIGHBOR_REACH};
const NEIGHBOR_ROWS: u32 = #{NEIGHBOR_ROWS}u;

// Where the `n`th neighbour of particle `i` is in the neighbour table, as a page (0 or 1)
// and an index into it. Row 0 of the table holds every particle's neighbour count, row 1
// entry 0 of every particle, row n + 1 entry n, so the invocations of a workgroup, which step
// through their lists together, read neighbouring words, as a GPU's memory coalesces best.
// The first `neighbor_page_rows` rows are the first page and the rest the second, each a
// binding of its own, so a device's largest binding holds half the table. Each particle's
// list in a row of its own (`count + i * capacity + n`) measured 5 % faster a substep on
// lavapipe, whose invocations are CPU threads' SIMD lanes (115-119 ms against 124-140 at
// 30,000 particles, alternated); that is not what a GPU is built for, so the table stays in
// this order.
fn neighbor_slot(p: GpuSimParams, i: u32, n: u32) -> vec2<u32> {
    let row = n + 1u;
    if row < p.neighbor_page_rows {
        return vec2<u32>(0u, row * p.particle_count + i);
    }
    return vec2<u32>(1u, (row - p.neighbor_page_rows) * p.particle_count + i);
}

// Cubic spline w(r), eq. (2), as one expression for both branches: with t = max(2 - q, 0) and
// u = max(1 - q, 0), (t^3 / 4 - u^3) is 1 - 3q^2/2 + 3q^3/4 for q <= 1 and t^3 / 4 beyond,
// so the invocations of a workgroup take no divergent branch.
fn kernel_value(p: GpuSimParams, r: f32) -> f32 {
    let q = r / p.smoothing_length;
    let t = max(2.0 - q, 0.0);
    let u = max(1.0 - q, 0.0);
    return p.kernel_norm * (0.25 * t * t * t - u * u * u);
}

// dw/dr, eq. (3) with the inner branch's 3/4 (the paper prints 3/2): the derivative of the
// same expression, (3u^2 - 3t^2/4) / s, which is 3q(-1 + 3q/4) / s for q <= 1.
fn kernel_derivative(p: GpuSimParams, r: f32) -> f32 {
    let q = r / p.smoothing_length;
    let t = max(2.0 - q, 0.0);
    let u = max(1.0 - q, 0.0);
    return p.kernel_norm / p.smoothing_length * (3.0 * u * u - 0.75 * t * t);
}

// ∇w(d) for the offset d = x_i - x_j at distance r = |d|.
fn kernel_gradient(p: GpuSimParams, d: vec3<f32>, r: f32) -> vec3<f32> {
    return gradient_from_derivative(p, d, r, kernel_derivative(p, r));
}

// ∇w(d) from dw/dr at r = |d| already in hand, for a pass that needs both.
fn gradient_from_derivative(p: GpuSimParams, d: vec3<f32>, r: f32, dw: f32) -> vec3<f32> {
    if r <= 1.1920929e-7 * 2.0 * p.smoothing_length {
        return vec3<f32>(0.0);
    }
    return d * (dw / r);
}

// Back into [-size/2, size/2) on every axis.
fn wrap_position(p: GpuSimParams, x: vec3<f32>) -> vec3<f32> {
    let half = p.domain_size * 0.5;
    var w = x + half;
    w -= p.domain_size * floor(w / p.domain_size);
    // `floor` can leave w == size after rounding; fold that onto the lower face.
    w = select(w, vec3<f32>(0.0), w >= p.domain_size);
    return w - half;
}

// Which axes' faces are open (`open_faces`, one bit per axis).
fn open_axes(p: GpuSimParams) -> vec3<bool> {
    return (vec3<u32>(p.open_faces) & vec3<u32>(1u, 2u, 4u)) != vec3<u32>(0u);
}

// Whether `d`, the offset from y to x, reaches y's image across an open face of the volume.
fn is_across_open_face(p: GpuSimParams, x: vec3<f32>, y: vec3<f32>, d: vec3<f32>) -> bool {
    return any((d != x - y) & open_axes(p));
}

// How much of the drag acts at x: all of it without open faces, else only in a sponge one
// kernel support deep inside them (`Domain::sponge_weight`).
fn sponge_weight(p: GpuSimParams, x: vec3<f32>) -> f32 {
    let open = open_axes(p);
    if !any(open) {
        return 1.0;
    }
    let inside = p.domain_size * 0.5 - abs(x);
    let r = clamp(vec3<f32>(1.0) - inside / (2.0 * p.smoothing_length), vec3<f32>(0.0), vec3<f32>(1.0));
    let w = select(vec3<f32>(0.0), r * r, open);
    return max(w.x, max(w.y, w.z));
}

// The minimum-image offset a - b of two wrapped positions.
fn periodic_offset(p: GpuSimParams, a: vec3<f32>, b: vec3<f32>) -> vec3<f32> {
    let half = p.domain_size * 0.5;
    var d = a - b;
    d = select(d, d - p.domain_size, d > half);
    return select(d, d + p.domain_size, d < -half);
}

fn cell_coord(p: GpuSimParams, x: vec3<f32>) -> vec3<i32> {
    let c = vec3<i32>(floor((x + p.domain_size * 0.5) / p.cell_size));
    return clamp(c, vec3<i32>(0), vec3<i32>(p.cells) - vec3<i32>(1));
}

// Cell coordinates wrap around the periodic faces; c is at most one period outside the grid
// on each axis. A compare, not a remainder: integer division is a loop over the lanes on a
// CPU's vector unit, and this runs once a row of candidate cells.
fn cell_index(p: GpuSimParams, c: vec3<i32>) -> u32 {
    let n = vec3<i32>(p.cells);
    var w = select(c, c + n, c < vec3<i32>(0));
    w = select(w, w - n, w >= n);
    return u32(w.x + n.x * (w.y + n.y * w.z));
}

// The `row`th (0..NEIGHBOR_ROWS) row of x-adjacent cells around `base`, the cell of x, as at
// most two runs of consecutive cell indices, [r.x, r.y) and [r.z, r.w): cells are numbered x
// fastest, so a row is one run unless it wraps around a periodic x face, and a pass reads each
// run's particles as one range of the sorted array. The row is cut to the cells the kernel's
// support reaches from x: none where the row's band of cells is farther than the support
// across y and z, and along x only the cells within what is left of it (each bound widened by
// a thousandth of a cell, so rounding never cuts off a neighbour). Along an axis with fewer
// cells than a row spans, the axis is scanned whole from cell 0, so no cell is visited twice;
// the rows past it are empty.
fn neighbor_row(p: GpuSimParams, x: vec3<f32>, base: vec3<i32>, row: u32) -> vec4<u32> {
    let n = vec3<i32>(p.cells);
    let span = 2 * NEIGHBOR_REACH + 1;
    let offset = vec2<i32>(i32(row % u32(span)), i32(row / u32(span))) - vec2<i32>(NEIGHBOR_REACH);
    let wide = n.yz >= vec2<i32>(span);
    // On a narrow axis the offsets map to cells 0, 1, ..., of which only those < n exist.
    let narrow = offset + vec2<i32>(NEIGHBOR_REACH);
    if !all(wide | (narrow < n.yz)) {
        return vec4<u32>(0u);
    }
    let half = p.domain_size * 0.5;
    let margin = 1e-3 * p.cell_size;
    // The row's band of cells on y and z, widened by the margin, and how far x is from it
    // (0 on a narrow axis, which is scanned whole).
    let low_edge = vec2<f32>(base.yz + offset) * p.cell_size.yz - half.yz - margin.yz;
    let high_edge = low_edge + p.cell_size.yz + 2.0 * margin.yz;
    let outside = max(max(low_edge - x.yz, x.yz - high_edge), vec2<f32>(0.0));
    let gap = select(vec2<f32>(0.0), outside, wide);
    let reach2 = 4.0 * p.smoothing_length * p.smoothing_length - dot(gap, gap);
    if reach2 <= 0.0 {
        return vec4<u32>(0u);
    }
    let line = cell_index(p, vec3<i32>(0, select(narrow, base.yz + offset, wide)));
    if n.x < span {
        return vec4<u32>(line, line + u32(n.x), 0u, 0u);
    }
    let reach = sqrt(reach2) + margin.x;
    let lo = max(base.x - NEIGHBOR_REACH, i32(floor((x.x - reach + half.x) / p.cell_size.x)));
    let hi = min(
        base.x + NEIGHBOR_REACH + 1,
        i32(floor((x.x + reach + half.x) / p.cell_size.x)) + 1,
    );
    if lo < 0 {
        return vec4<u32>(line, line + u32(hi), line + u32(n.x + lo), line + u32(n.x));
    }
    if hi > n.x {
        return vec4<u32>(line + u32(lo), line + u32(n.x), line, line + u32(hi - n.x));
    }
    return vec4<u32>(line + u32(lo), line + u32(hi), 0u, 0u);
}

// The push of `zone` on air at `x`, measured from x itself (the zone is a place in the world,
// not tiled with the periodic box).
fn wind_zone_weight(zone: GpuWindZone, x: vec3<f32>) -> f32 {
    let local = (zone.volume_to_zone * vec4<f32>(x, 1.0)).xyz;
    let d = max(length(max(abs(local) - zone.half_extents, vec3<f32>(0.0))) - zone.radius, 0.0);
    var weight = 0.0;
    if d <= 0.0 {
        weight = 1.0;
    } else if zone.falloff > 0.0 {
        let w = max(1.0 - d / zone.falloff, 0.0);
        weight = w * w;
    }
    return weight;
}

// Air at x moving at u after the solid: moved out to its surface if inside, and without its
// velocity into the solid relative to the solid's own (`SolidCollider::resolve`).
struct ResolvedAir {
    position: vec3<f32>,
    velocity: vec3<f32>,
}

fn resolve_collider(solid: GpuCollider, x: vec3<f32>, u: vec3<f32>) -> ResolvedAir {
    let local = (solid.volume_to_collider * vec4<f32>(x, 1.0)).xyz;
    let q = abs(local) - solid.half_extents;
    let outside = max(q, vec3<f32>(0.0));
    let d = length(outside) + min(max(q.x, max(q.y, q.z)), 0.0) - solid.radius;
    if d >= 0.0 {
        return ResolvedAir(x, u);
    }
    // Which side of each axis x is on (a point on a mid-plane counts as the + side).
    let side = select(vec3<f32>(-1.0), vec3<f32>(1.0), local >= vec3<f32>(0.0));
    var n_local: vec3<f32>;
    if dot(outside, outside) > 0.0 {
        n_local = normalize(outside) * side;
    } else if q.x >= q.y && q.x >= q.z {
        n_local = vec3<f32>(side.x, 0.0, 0.0);
    } else if q.y >= q.z {
        n_local = vec3<f32>(0.0, side.y, 0.0);
    } else {
        n_local = vec3<f32>(0.0, 0.0, side.z);
    }
    // The frame is a rotation and a translation: its inverse rotation is its transpose.
    let m = solid.volume_to_collider;
    let n = transpose(mat3x3<f32>(m[0].xyz, m[1].xyz, m[2].xyz)) * n_local;
    let moved = x - n * d;
    let wall = solid.velocity + cross(solid.angular_velocity, moved - solid.centre);
    let into = dot(u - wall, n);
    return ResolvedAir(moved, select(u, u - n * into, into < 0.0));
}

// A temperature in °C on the absolute scale, K (`equations::kelvin`).
fn kelvin(celsius: f32) -> f32 {
    return celsius - ABSOLUTE_ZERO_CELSIUS;
}

// The rest density of eq. (9) for gas at `temperature` (`equations::expanded_rest_density`).
fn expanded_rest_density(p: GpuSimParams, temperature: f32) -> f32 {
    let t0 = kelvin(p.ambient_temperature);
    let t = kelvin(temperature);
    return p.rest_density / max(1.0 + p.thermal_expansion * (t - t0) / t0, 1.1920929e-7);
}

// The rate at which gas at `temperature` cools by radiating, 1/s
// (`equations::radiative_cooling_rate`).
fn radiative_cooling_rate(p: GpuSimParams, temperature: f32) -> f32 {
    let t0 = kelvin(p.ambient_temperature);
    let t = max(kelvin(temperature), 0.0);
    return 4.0 * p.radiative_absorption * STEFAN_BOLTZMANN * (t + t0) * (t * t + t0 * t0) * t
        / AIR_HEAT_CAPACITY_KELVIN;
}

// Oxygen's share of air by mass (`combustion::AIR_OXYGEN`).
const AIR_OXYGEN: f32 = 0.232;

// Fresh air's composition: no fuel, air's oxygen, no smoke.
fn fresh_air() -> vec3<f32> {
    return vec3<f32>(0.0, AIR_OXYGEN, 0.0);
}

// What fuel, oxygen and smoke each diffuse at, as a share of the thermal diffusivity
// (`Combustion::mixing`).
fn mixing(p: GpuSimParams) -> vec3<f32> {
    return vec3<f32>(1.0 / p.fuel_lewis_number, 1.0, 0.0);
}

// A particle after `burn`: its composition, temperature, and heat released, W/kg.
struct Burnt {
    composition: vec3<f32>,
    temperature: f32,
    heat_release: f32,
}

// Whether gas can burn (`Combustion::can_burn`): past the ignition temperature, with an
// oxidizer rich enough in oxygen for a stoichiometric flame to pass the critical flame
// temperature.
fn can_burn(p: GpuSimParams, composition: vec3<f32>, temperature: f32) -> bool {
    let oxidizer = max(1.0 - composition.x - composition.z, 1.17549435e-38);
    let oxygen = min(composition.y / oxidizer, 1.0);
    let fuel = oxygen / max(p.stoichiometric_oxygen + oxygen, 1.17549435e-38);
    let flame = temperature + fuel * p.combustion_heat;
    return kelvin(temperature) > kelvin(p.ignition_temperature)
        && kelvin(flame) >= kelvin(p.critical_flame_temperature);
}

// One step of the one-step reaction (`combustion::burn`): where the gas can burn, fuel, then
// smoke, burns with the oxygen there is and soot forms from the fuel left short of air; below
// the condensation temperature vapour condenses into smoke.
fn burn(p: GpuSimParams, composition: vec3<f32>, temperature: f32, dt: f32) -> Burnt {
    var y_f = composition.x;
    var y_o = composition.y;
    var y_s = composition.z;
    let s = p.stoichiometric_oxygen;
    var burnt = 0.0;
    if can_burn(p, composition, temperature) {
        let share = 1.0 - exp(-p.burn_rate * dt);
        let burnt_fuel = share * min(y_f, y_o / s);
        y_f -= burnt_fuel;
        y_o = max(y_o - s * burnt_fuel, 0.0);
        let burnt_smoke = share * min(y_s, y_o / s);
        y_s -= burnt_smoke;
        y_o = max(y_o - s * burnt_smoke, 0.0);
        burnt = burnt_fuel + burnt_smoke;
        let soot = p.soot_yield * share * max(y_f - y_o / s, 0.0);
        y_f -= soot;
        y_s += soot;
    } else if kelvin(temperature) < kelvin(p.condensation_temperature) {
        let condensed = (1.0 - exp(-p.condensation_rate * dt)) * y_f;
        y_f -= condensed;
        y_s += condensed;
    }
    var heat_release = 0.0;
    if dt > 0.0 {
        heat_release = burnt * p.heat_of_combustion / dt;
    }
    return Burnt(vec3<f32>(y_f, y_o, y_s), temperature + burnt * p.combustion_heat, heat_release);
}

// `combustion::HEAT_RELEASE_TIME`, s.
const HEAT_RELEASE_TIME: f32 = 1.0 / 60.0;

// A particle's heat release averaged over the last `HEAT_RELEASE_TIME`, after a step of `dt`
// that released `step` (`combustion::mean_heat_release`).
fn mean_heat_release(mean: f32, step: f32, dt: f32) -> f32 {
    return mean + (step - mean) * (1.0 - exp(-dt / HEAT_RELEASE_TIME));
}
