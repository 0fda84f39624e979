// The SPH equations of one substep on the particles in cell order (`sorted`), each particle's
// neighbours found in the cells around it (see CELLS_PER_SUPPORT), read as rows of x-adjacent
// cells, with periodic wrap-around. The same equations as `src/sim/equations.rs`, which is
// what the parity tests compare against.
//
// A volume's solids are boundary particles (`src/sim/boundary.rs`) written by the CPU when the
// solids change, after the particles in `sorted` and sorted into the same cells: their cells'
// starts follow the particles' in `cell_start`, so the same candidate rows find them. A boundary
// particle holds its solid's temperature and velocity, and in `pressure` 1 where heat conducts.
//
// The density pass, which visits every candidate anyway, lists each particle's neighbours in
// the neighbour table (`neighbor_slot`), and the vorticity and force passes read the list
// instead of the candidates, most of which are not neighbours. A particle with more
// neighbours than the list holds searches its cells again, in the same order.
#import bevy_sph_fire::common::{
    GpuParticle, GpuSimParams, GpuWindZones, GpuColliders, PARTICLE_WORKGROUP, LAPLACIAN_SOFTENING,
    NEIGHBOR_ROWS, cell_coord, is_across_open_face, open_axes, neighbor_slot,
    neighbor_row, periodic_offset, wrap_position, kernel_value, kernel_derivative,
    kernel_gradient, gradient_from_derivative, wind_zone_weight, resolve_collider,
    ResolvedAir, expanded_rest_density, radiative_cooling_rate, sponge_weight, kelvin,
    fresh_air, burn, mixing, mean_heat_release
}

@group(0) @binding(#{BINDING_PARAMS}) var<uniform> params: GpuSimParams;
@group(0) @binding(#{BINDING_PARTICLES}) var<storage, read_write> particles: array<GpuParticle>;
@group(0) @binding(#{BINDING_SORTED}) var<storage, read_write> sorted: array<GpuParticle>;
@group(0) @binding(#{BINDING_CELL_START}) var<storage, read_write> cell_start: array<u32>;
// The neighbour table: each particle's neighbour count, then the lists (`neighbor_slot`),
// in two pages.
@group(0) @binding(#{BINDING_NEIGHBORS}) var<storage, read_write> neighbors: array<u32>;
@group(0) @binding(#{BINDING_NEIGHBORS_SECOND_PAGE}) var<storage, read_write> neighbors_second_page: array<u32>;
@group(0) @binding(#{BINDING_WIND_ZONES}) var<uniform> wind_zones: GpuWindZones;
@group(0) @binding(#{BINDING_COLLIDERS}) var<uniform> colliders: GpuColliders;

// One row of candidate neighbours: the particles of its one or two runs of cells (see
// `neighbor_row`), `count` of them, the first `first_count` from `first` on in `sorted` and the
// rest from `second` on (`candidate`).
struct CandidateRow {
    first: u32,
    first_count: u32,
    second: u32,
    count: u32,
}

// Row `row` (0..NEIGHBOR_ROWS) of the candidate neighbours of x, in cell `base`; `section` is
// 0 for the volume's particles, cell_count + 1 for its boundary particles. A row is cut once
// for both its runs, which a pass reads in one loop: the cut costs as much as several of the
// row's candidates (7 of the density pass's 32 ms at 30,000 particles on lavapipe).
fn candidate_row(x: vec3<f32>, base: vec3<i32>, row: u32, section: u32) -> CandidateRow {
    let cells = neighbor_row(params, x, base, row) + vec4<u32>(section);
    var candidates = CandidateRow(0u, 0u, 0u, 0u);
    if cells.x != cells.y {
        candidates.first = cell_start[cells.x];
        candidates.first_count = cell_start[cells.y] - candidates.first;
    }
    candidates.count = candidates.first_count;
    if cells.z != cells.w {
        candidates.second = cell_start[cells.z];
        candidates.count += cell_start[cells.w] - candidates.second;
    }
    return candidates;
}

// The `t`th (0..count) candidate of a row, as an index of `sorted`.
fn candidate(candidates: CandidateRow, t: u32) -> u32 {
    return select(
        candidates.first + t,
        candidates.second + t - candidates.first_count,
        t >= candidates.first_count,
    );
}

// Air at x moving at u after every solid of the volume (`SolidBoundary::resolve`).
fn out_of_solids(x: vec3<f32>, u: vec3<f32>) -> ResolvedAir {
    var air = ResolvedAir(x, u);
    for (var c = 0u; c < params.collider_count; c++) {
        air = resolve_collider(colliders.colliders[c], air.position, air.velocity);
    }
    return air;
}

// How many sections of `cell_start` a pass reads: the particles', and the boundary
// particles' where the volume has solids.
fn sections() -> u32 {
    return select(1u, 2u, params.collider_count > 0u);
}

// The wind where a particle is (`WindAt`): the zones' pushes, and the velocity of the air
// around it, the surrounding air's and the zones' together.
struct WindAt {
    push: vec3<f32>,
    air: vec3<f32>,
}

fn wind_at(x: vec3<f32>) -> WindAt {
    var wind = WindAt(vec3<f32>(0.0), params.air_velocity);
    for (var z = 0u; z < params.wind_zone_count; z++) {
        let zone = wind_zones.zones[z];
        let weight = wind_zone_weight(zone, x);
        wind.push += zone.acceleration * weight;
        wind.air += zone.velocity * weight;
    }
    return wind;
}

// Eqs. (8)-(9): density and pressure of every particle, how many neighbours it has, and which
// (as many as its list holds).
@compute @workgroup_size(PARTICLE_WORKGROUP)
fn compute_density(@builtin(global_invocation_id) id: vec3<u32>) {
    let i = id.x;
    if i >= params.particle_count {
        return;
    }
    let x = sorted[i].position;
    let support2 = 4.0 * params.smoothing_length * params.smoothing_length;
    let base = cell_coord(params, x);
    var weight = 0.0;
    var count = 0u;
    // Boundary particles weigh what the air does (Akinci et al. 2012 on a lattice of the
    // air's own spacing), so they add to the same sum; only the air's are counted.
    for (var section = 0u; section < sections(); section++) {
        let offset = section * (params.cell_count + 1u);
        for (var row = 0u; row < NEIGHBOR_ROWS; row++) {
            let candidates = candidate_row(x, base, row, offset);
            for (var t = 0u; t < candidates.count; t++) {
                let j = candidate(candidates, t);
                let d = periodic_offset(params, x, sorted[j].position);
                let r2 = dot(d, d);
                // A solid is never found across an open face (`without_images_across_open_faces`).
                let solid_across = section == 1u && is_across_open_face(params, x, sorted[j].position, d);
                if r2 < support2 && !solid_across {
                    weight += kernel_value(params, sqrt(r2));
                    // The particle is in its own density sum, not in its list.
                    if section == 0u && j != i {
                        if count < params.neighbor_capacity {
                            list_neighbor(i, count, j);
                        }
                        count += 1u;
                    }
                }
            }
        }
    }
    let density = params.mass * weight;
    sorted[i].density = density;
    let rest_density = expanded_rest_density(params, sorted[i].temperature);
    sorted[i].pressure =
        params.stiffness * (density - rest_density) + params.background_pressure;
    neighbors[i] = count;
}

// Lists j as particle i's `n`th neighbour.
fn list_neighbor(i: u32, n: u32, j: u32) {
    let slot = neighbor_slot(params, i, n);
    if slot.x == 0u {
        neighbors[slot.y] = j;
    } else {
        neighbors_second_page[slot.y] = j;
    }
}

// Particle i's `n`th listed neighbour.
fn listed_neighbor(i: u32, n: u32) -> u32 {
    let slot = neighbor_slot(params, i, n);
    if slot.x == 0u {
        return neighbors[slot.y];
    }
    return neighbors_second_page[slot.y];
}

// Whether particle i's neighbours are all in its list; if not, a pass searches its cells.
fn is_listed(i: u32) -> bool {
    return neighbors[i] <= params.neighbor_capacity;
}

// Neighbour j's share of the curl of u at a particle moving at `velocity`, offset d from j.
fn curl_term(velocity: vec3<f32>, j: u32, d: vec3<f32>) -> vec3<f32> {
    // Field by field: other invocations are writing their `acceleration`.
    let gradient = kernel_gradient(params, d, length(d));
    return params.mass / sorted[j].density * cross(gradient, sorted[j].velocity - velocity);
}

// The vorticity of every particle, curl u = sum_j (m / rho_j) grad_i w_ij x (u_j - u_i), into
// the sorted copy's `acceleration` (scratch until the force pass writes the real one). Runs
// only where vorticity confinement is on.
@compute @workgroup_size(PARTICLE_WORKGROUP)
fn compute_vorticity(@builtin(global_invocation_id) id: vec3<u32>) {
    let i = id.x;
    if i >= params.particle_count {
        return;
    }
    let x = sorted[i].position;
    let u = sorted[i].velocity;
    var curl = vec3<f32>(0.0);
    if is_listed(i) {
        for (var n = 0u; n < neighbors[i]; n++) {
            let j = listed_neighbor(i, n);
            curl += curl_term(u, j, periodic_offset(params, x, sorted[j].position));
        }
    } else {
        let support2 = 4.0 * params.smoothing_length * params.smoothing_length;
        let base = cell_coord(params, x);
        for (var row = 0u; row < NEIGHBOR_ROWS; row++) {
            let candidates = candidate_row(x, base, row, 0u);
            for (var t = 0u; t < candidates.count; t++) {
                let j = candidate(candidates, t);
                let d = periodic_offset(params, x, sorted[j].position);
                if dot(d, d) < support2 {
                    curl += curl_term(u, j, d);
                }
            }
        }
    }
    sorted[i].acceleration = curl;
}

// What a particle's neighbours add up to in the force pass.
struct ForceSums {
    temperature_laplacian: f32,
    velocity_laplacian: vec3<f32>,
    composition_laplacian: vec3<f32>,
    pressure: vec3<f32>,
    vorticity_gradient: vec3<f32>,
}

// Neighbour j's share of the force sums of particle `me`, offset d from it; `own_pressure` is
// me's p / rho^2 and `own_vorticity` its curl where confinement is on.
fn add_neighbor_forces(
    sums: ptr<function, ForceSums>,
    me: GpuParticle,
    own_pressure: f32,
    own_vorticity: vec3<f32>,
    j: u32,
    d: vec3<f32>,
) {
    // Field by field, the vorticity only where confinement reads it: a neighbour's fields are
    // most of the pass's memory traffic.
    let r2 = dot(d, d);
    let r = sqrt(r2);
    let eta2 = LAPLACIAN_SOFTENING * params.smoothing_length * params.smoothing_length;
    // One derivative and one reciprocal density serve every term.
    let dw = kernel_derivative(params, r);
    let inv_density = 1.0 / sorted[j].density;
    let volume = params.mass * inv_density;
    // Pair-symmetric (`laplacian_weights`): what me gains from j, j loses to me.
    let c = params.mass * (1.0 / me.density + inv_density) * (-r * dw) / (r2 + eta2);
    // Nothing crosses an open face with a neighbour found across it: for heat it stands in for
    // the room's air, and it exchanges no momentum (`fluid_laplacians`).
    let open_air = is_across_open_face(params, me.position, sorted[j].position, d);
    let t_j = select(sorted[j].temperature, params.ambient_temperature, open_air);
    let u_j = select(sorted[j].velocity, me.velocity, open_air);
    // Fuel, oxygen and smoke mix as heat does (`Laplacians::composition`).
    let c_j = select(sorted[j].composition, fresh_air(), open_air);
    (*sums).temperature_laplacian += c * (t_j - me.temperature);
    (*sums).velocity_laplacian += c * (u_j - me.velocity);
    (*sums).composition_laplacian += c * (c_j - me.composition);
    let gradient = gradient_from_derivative(params, d, r, dw);
    (*sums).pressure +=
        (own_pressure + sorted[j].pressure * inv_density * inv_density) * gradient;
    if params.vorticity_confinement > 0.0 {
        (*sums).vorticity_gradient +=
            volume * (length(sorted[j].acceleration) - length(own_vorticity)) * gradient;
    }
}

// For every particle: diffusion (12, as kappa * laplacian T, and of fuel, oxygen and smoke),
// burning and cooling, acceleration (14)
// with pressure (10), explicit Morris viscosity (11, nu * laplacian u), buoyancy (13), wind
// and local draughts, drag, the CFL clamp (15) and integration (1) with periodic wrap-around. Reads
// `sorted`, writes the next state to `particles` at the same index.
@compute @workgroup_size(PARTICLE_WORKGROUP)
fn compute_forces(@builtin(global_invocation_id) id: vec3<u32>) {
    let i = id.x;
    if i >= params.particle_count {
        return;
    }
    let me = sorted[i];
    let support2 = 4.0 * params.smoothing_length * params.smoothing_length;
    let eta2 = LAPLACIAN_SOFTENING * params.smoothing_length * params.smoothing_length;
    let own_pressure = me.pressure / (me.density * me.density);
    let base = cell_coord(params, me.position);
    let confined = params.vorticity_confinement > 0.0;
    let own_vorticity = select(vec3<f32>(0.0), me.acceleration, confined);
    let wind = wind_at(me.position);
    var sums = ForceSums();
    if is_listed(i) {
        for (var n = 0u; n < neighbors[i]; n++) {
            let j = listed_neighbor(i, n);
            let d = periodic_offset(params, me.position, sorted[j].position);
            add_neighbor_forces(&sums, me, own_pressure, own_vorticity, j, d);
        }
    } else {
        for (var row = 0u; row < NEIGHBOR_ROWS; row++) {
            let candidates = candidate_row(me.position, base, row, 0u);
            for (var t = 0u; t < candidates.count; t++) {
                let j = candidate(candidates, t);
                // Only the position before the distance test: most candidates are not
                // neighbours.
                let d = periodic_offset(params, me.position, sorted[j].position);
                if dot(d, d) < support2 {
                    add_neighbor_forces(&sums, me, own_pressure, own_vorticity, j, d);
                }
            }
        }
    }
    // The solids' boundary particles: the air's own mass, density and pressure mirrored onto
    // them, their solid's velocity, and heat only where it conducts (`boundary_*` in
    // `equations.rs`).
    if params.collider_count > 0u {
        let section = params.cell_count + 1u;
        let volume = params.mass / me.density;
        for (var row = 0u; row < NEIGHBOR_ROWS; row++) {
            let candidates = candidate_row(me.position, base, row, section);
            for (var t = 0u; t < candidates.count; t++) {
                let j = candidate(candidates, t);
                let d = periodic_offset(params, me.position, sorted[j].position);
                let r2 = dot(d, d);
                if r2 >= support2 || is_across_open_face(params, me.position, sorted[j].position, d) {
                    continue;
                }
                let r = sqrt(r2);
                let dw = kernel_derivative(params, r);
                let c = 2.0 * volume * (-r * dw) / (r2 + eta2);
                sums.velocity_laplacian += c * (sorted[j].velocity - me.velocity);
                sums.temperature_laplacian +=
                    sorted[j].pressure * c * (sorted[j].temperature - me.temperature);
                sums.pressure += 2.0 * own_pressure * gradient_from_derivative(params, d, r, dw);
            }
        }
    }
    // Vorticity confinement: eps s (N x omega), N up the gradient of |omega|.
    var confinement = vec3<f32>(0.0);
    let gradient_length = length(sums.vorticity_gradient);
    if confined && gradient_length > 1.1920929e-7 * length(own_vorticity) && gradient_length > 0.0 {
        confinement = params.vorticity_confinement * params.smoothing_length
            * cross(sums.vorticity_gradient / gradient_length, own_vorticity);
    }
    let dt = params.time_step;
    let drag = 1.0 / (1.0 + params.air_drag * sponge_weight(params, me.position) * dt);
    // Diffusion, then burning, then cooling (the knob and radiation), which relaxes to
    // ambient implicitly (`forces_on`).
    let diffused = me.temperature + dt * params.thermal_diffusivity * sums.temperature_laplacian;
    let burnt = burn(
        params,
        me.composition + dt * params.thermal_diffusivity * (sums.composition_laplacian * mixing(params)),
        diffused,
        dt,
    );
    let mixed = burnt.temperature;
    let rate = params.cooling_rate + radiative_cooling_rate(params, mixed);
    let cooling = 1.0 / (1.0 + rate * dt);
    let temperature = params.ambient_temperature + (mixed - params.ambient_temperature) * cooling;

    let t = kelvin(temperature);
    let t0 = kelvin(params.ambient_temperature);
    let buoyancy = params.buoyancy * ((t0 - t) / t);
    let acceleration = params.viscosity * sums.velocity_laplacian - params.mass * sums.pressure
        + buoyancy + params.external_acceleration + wind.push + confinement;
    // Implicit drag towards the air around it.
    // The speed limit is on the speed through the air (`equations::clamp_speed`).
    var through_air = (me.velocity + acceleration * dt - wind.air) * drag;
    let speed = length(through_air);
    if speed > params.max_speed {
        through_air *= params.max_speed / speed;
    }
    let u = wind.air + through_air;
    // Air that leaves through an open face comes back in at the opposite one as fresh ambient
    // air, moving as the air around it there does (`integrate`). No air ends a step inside a
    // solid: where it moved to, nor where it comes back in if it wrapped round.
    let moved = out_of_solids(me.position + u * dt, u);
    let half = params.domain_size * 0.5;
    let outside = (moved.position < -half) | (moved.position >= half);
    let recycled = any(outside & open_axes(params));
    let entering = wrap_position(params, moved.position);
    var entering_velocity = moved.velocity;
    if recycled {
        entering_velocity = wind_at(entering).air;
    }
    let back = out_of_solids(entering, entering_velocity);
    particles[i] = GpuParticle(
        wrap_position(params, back.position),
        select(temperature, params.ambient_temperature, recycled),
        back.velocity,
        me.density,
        acceleration,
        me.pressure,
        select(burnt.composition, fresh_air(), recycled),
        select(mean_heat_release(me.heat_release, burnt.heat_release, dt), 0.0, recycled),
    );
}
