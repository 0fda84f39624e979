// The uniform-grid counting sort of one substep (Hoetzlein's Fluids v3 scheme): heat and fuel
// sources and atomic cell counts in one pass, an exclusive prefix sum (`scan.wgsl`), then a scatter
// that copies each particle into cell order so neighbour reads are contiguous.
#import bevy_sph_fire::common::{
    GpuParticle, GpuSimParams, GpuSourceBox, PARTICLE_WORKGROUP, cell_coord, cell_index
}

@group(0) @binding(#{BINDING_PARAMS}) var<uniform> params: GpuSimParams;
@group(0) @binding(#{BINDING_PARTICLES}) var<storage, read_write> particles: array<GpuParticle>;
@group(0) @binding(#{BINDING_SORTED}) var<storage, read_write> sorted: array<GpuParticle>;
@group(0) @binding(#{BINDING_CELL_START}) var<storage, read_write> cell_start: array<atomic<u32>>;
@group(0) @binding(#{BINDING_PARTICLE_CELL}) var<storage, read_write> particle_cell: array<vec2<u32>>;
@group(0) @binding(#{BINDING_SOURCE_BOXES}) var<storage, read> source_boxes: array<GpuSourceBox>;

@compute @workgroup_size(#{SCAN_BLOCK})
fn clear_cells(@builtin(global_invocation_id) id: vec3<u32>) {
    // One more entry than cells: after the scan it holds the particle total, the end of the
    // last cell.
    if id.x <= params.cell_count {
        atomicStore(&cell_start[id.x], 0u);
    }
}

@compute @workgroup_size(PARTICLE_WORKGROUP)
fn count_cells(@builtin(global_invocation_id) id: vec3<u32>) {
    let i = id.x;
    if i >= params.particle_count {
        return;
    }
    let x = particles[i].position;
    // Paper §3.3: a particle inside a heat source takes its temperature, the last source
    // listed where they overlap, and a wick heats it towards its own; a fuel source mixes in
    // the vapour it released over the step, at the vapour's temperature
    // (`FireSolver::apply_sources`).
    var temperature = particles[i].temperature;
    var composition = particles[i].composition;
    for (var b = 0u; b < params.source_box_count; b++) {
        let source = source_boxes[b];
        let local = (source.volume_to_box * vec4<f32>(x, 1.0)).xyz;
        if all(abs(local) <= source.half_extents) {
            let added = clamp(source.fuel_release * params.time_step / params.mass, 0.0, 1.0);
            if added > 0.0 {
                // The vapour displaces its share of the gas (`Composition::with_fuel_added`).
                let a = clamp(added / max(1.0 - composition.x, 1.1920929e-7), 0.0, 1.0);
                composition = composition * (1.0 - a) + vec3<f32>(a, 0.0, 0.0);
                temperature += added * (source.vapour_temperature - temperature);
            }
            if source.holds_temperature == 1u && source.heating_rate == 0.0 {
                temperature = source.temperature;
            } else if source.holds_temperature == 1u {
                let share = 1.0 - exp(-source.heating_rate * params.time_step);
                temperature += share * (source.temperature - temperature);
            }
        }
    }
    particles[i].temperature = temperature;
    particles[i].composition = composition;
    let cell = cell_index(params, cell_coord(params, x));
    let rank = atomicAdd(&cell_start[cell], 1u);
    particle_cell[i] = vec2<u32>(cell, rank);
}

@compute @workgroup_size(PARTICLE_WORKGROUP)
fn scatter_particles(@builtin(global_invocation_id) id: vec3<u32>) {
    let i = id.x;
    if i >= params.particle_count {
        return;
    }
    let slot = particle_cell[i];
    sorted[atomicLoad(&cell_start[slot.x]) + slot.y] = particles[i];
}
