//! The GPU backend on a real device (Mesa's lavapipe on CI): parity with the CPU solver, the
//! grid sort on uneven distributions, whole-scene behaviour, and buffer lifecycle.

use crate::common::{
    Scene, bench_scene_in, create_gpu_app, create_pipelined_gpu_app, default_scene,
    gpu_default_scene, gpu_or_skip, gpu_plugin, headless_app_on, mean, read_particles,
    render_component, set_frame_time, settle, synchronous_render_plugin,
};
use bevy::prelude::*;
use bevy::render::render_resource::WgpuLimits;
use bevy_sph_fire::paper::TestBench;
use bevy_sph_fire::prelude::*;
use bevy_sph_fire::render_world::CELLS_PER_SUPPORT;
use bevy_sph_fire::render_world::NeighborTable;
use bevy_sph_fire::sim::grid::{Domain, UniformGrid};
use bevy_sph_fire::sim::{
    FireSolver, Particles, SphParams, flow_extremes, lattice_fill, unit_hash,
};
use bevy_sph_fire::{FireGpuMemory, FireVolumeInputs, GpuFireStatus};
use bevy_sph_fire::{FireParticleUpload, GpuParticle, ReadbackFireParticles};

/// Runs exactly one solver step, then stops the clock.
fn step_once(app: &mut App) {
    let dt = app.world().resource::<FireSettings>().solver_step();
    set_frame_time(app, dt);
    app.update();
    set_frame_time(app, 0.0);
}

/// For every GPU particle (by its position before the step), the index of the CPU particle at
/// the same place.
fn match_particles(gpu: &[GpuParticle], cpu: &[Vec3]) -> Vec<usize> {
    gpu.iter()
        .map(|g| {
            let p = g.position();
            let (index, distance) = cpu
                .iter()
                .enumerate()
                .map(|(i, q)| (i, p.distance(*q)))
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .unwrap();
            assert!(
                distance < 1e-4,
                "no CPU particle at {p} (nearest {distance})"
            );
            index
        })
        .collect()
}

/// Largest `|a − b|` relative to the largest `|b|`.
fn relative_error(pairs: impl Iterator<Item = (Vec3, Vec3)>) -> f32 {
    let (diff, scale) = pairs.fold((0.0f32, 0.0f32), |(d, s), (a, b)| {
        (d.max(a.distance(b)), s.max(b.length()))
    });
    diff / scale.max(f32::MIN_POSITIVE)
}

/// One step from a stirred, unevenly heated state (random velocities up to 1.5 m/s a side,
/// temperatures from 25 to 2000 °C, on bench 2's lattice shaken by a fifth of a spacing),
/// uploaded to the GPU and stepped there and on the CPU solver, once with every term and
/// once with each force alone, so that each is compared particle by particle.
///
/// Tolerances, relative to the largest value of each quantity: both sides evaluate the same
/// f32 expressions per pair and differ only in the order they sum a particle's ~50 neighbours
/// (the GPU in cell order, the CPU in grid order), which costs a few units in the last place
/// of the largest term. Density sums positive terms: 1e-5. Pressure `k(ρ − ρ_0) + p_b`, the
/// diffusive temperature change and the pressure and viscous accelerations are sums of terms
/// that largely cancel, which amplifies that rounding about tenfold: 1e-4, for the velocity
/// too. Positions move by `u dt` from the same start: 1e-5 m. Cooling is off but in the case
/// that radiates, so that elsewhere the temperature change is diffusion alone.
#[test]
fn one_gpu_step_matches_the_cpu_solver_term_by_term_from_a_stirred_hot_state() {
    check_one_step_term_by_term(false, |settings, _| create_gpu_app(settings));
}

/// The same step on a device whose storage bindings hold neighbour lists of only 55 entries
/// a particle, split over the table's two pages, against about 57 neighbours on the stirred
/// lattice, so that part of the particles read their lists (from both pages) and the rest
/// search their cells again (`sph.wgsl`): both ways give the CPU's step.
#[test]
fn a_gpu_step_whose_neighbour_lists_overflow_still_matches_the_cpu_solver() {
    // Pages of 28 rows: the counts and 27 entries in the first, 28 entries in the second.
    const PAGE_ROWS: u64 = 28;
    check_one_step_term_by_term(true, |settings, particles| {
        let limits = WgpuLimits {
            max_storage_buffer_binding_size: PAGE_ROWS * 4 * particles as u64,
            ..WgpuLimits::default()
        };
        assert_eq!(
            NeighborTable::new(particles as u32, &limits),
            NeighborTable {
                capacity: 2 * PAGE_ROWS as u32 - 1,
                first_page_rows: PAGE_ROWS as u32
            }
        );
        constrained_gpu_app(settings, limits)
    });
}

/// `lists_overflow`: whether some particles' neighbours are in no list, so that the GPU's
/// stats measure the closing speed of the rest alone.
fn check_one_step_term_by_term(
    lists_overflow: bool,
    create_app: impl FnOnce(FireSettings, usize) -> Option<App>,
) {
    let bench = TestBench::Bench2;
    // No cooling, so that a particle's temperature change in the step is its diffusion.
    let full = FireSettings {
        cooling_rate: 0.0,
        ..FireSettings::default()
    };
    let volume = FireVolume::for_bench(bench);
    let domain = Domain::periodic(volume.size);
    let spacing = full.rest_spacing();
    let (lattice, _) = lattice_fill(&domain, spacing, volume.particle_budget as usize);
    let n = lattice.len();
    let Some(mut app) = create_app(full.clone(), n) else {
        return;
    };
    let random = |i: usize, k: u32| unit_hash(i as u32 * 7 + k) * 2.0 - 1.0;
    let mut start = Particles::at_rest(
        (0..n)
            .map(|i| {
                let shake = Vec3::new(random(i, 0), random(i, 1), random(i, 2));
                domain.wrap_position(lattice[i] + shake * 0.2 * spacing)
            })
            .collect(),
        full.ambient_temperature,
    );
    for i in 0..n {
        start.velocities[i] = Vec3::new(random(i, 3), random(i, 4), random(i, 5)) * 1.5;
        start.temperatures[i] = 25.0 + 1975.0 * unit_hash(i as u32 * 7 + 6);
    }
    let entity = app.world_mut().spawn(volume.clone()).id();
    // The one step below is lost if the compute pipelines are still compiling (lavapipe takes
    // a while on a loaded machine): wait for the first stats, which come once they run.
    set_frame_time(&mut app, 0.0);
    for _ in 0..600 {
        if app.world().get::<GpuFireStatus>(entity).is_some() {
            break;
        }
        app.update();
    }
    assert!(
        app.world().get::<GpuFireStatus>(entity).is_some(),
        "the pipelines never became ready"
    );

    let only = |stiffness: bool, viscosity: bool, buoyancy: bool| FireSettings {
        pressure_stiffness: if stiffness {
            full.pressure_stiffness
        } else {
            0.0
        },
        background_pressure: if stiffness {
            full.background_pressure
        } else {
            0.0
        },
        viscosity: if viscosity { full.viscosity } else { 0.0 },
        buoyancy_scale: if buoyancy { full.buoyancy_scale } else { 0.0 },
        ..full.clone()
    };
    // Still air in the periodic box, and a wind through the box with every face open: air
    // leaving comes back in as ambient air, and neighbours across a face exchange no momentum.
    let still = (VolumeBoundary::Periodic, Vec3::ZERO, false);
    let windy = (VolumeBoundary::Open, Vec3::new(0.4, 0.0, -0.2), false);
    // A wind through which many particles move faster than the speed limit (5.3 m/s), though
    // none moves that fast itself: the limit is on the speed through the air.
    let fast_wind = Vec3::new(-4.0, 0.0, 2.0);
    let past_the_limit = (VolumeBoundary::Open, fast_wind, false);
    // Gas of every mixture, from fresh air to rich and smoky, at every temperature from below
    // condensation to past ignition, with a burner releasing fuel and a heat source.
    let burning = (VolumeBoundary::Periodic, Vec3::ZERO, true);
    let mut matter = start.clone();
    for (i, c) in matter.compositions.iter_mut().enumerate() {
        let fuel = 0.1 * unit_hash(i as u32 * 11 + 1);
        *c = bevy_sph_fire::sim::combustion::Composition {
            fuel,
            oxygen: 0.232 * (1.0 - fuel) * unit_hash(i as u32 * 11 + 2),
            smoke: 0.01 * unit_hash(i as u32 * 11 + 3),
        };
    }
    // Heat released in earlier steps, which each particle's mean carries on.
    for (i, q) in matter.heat_releases.iter_mut().enumerate() {
        *q = 1e6 * unit_hash(i as u32 * 11 + 4);
    }
    let cases = [
        ("every term", full.clone(), still),
        ("pressure alone", only(true, false, false), still),
        ("viscosity alone", only(false, true, false), still),
        ("buoyancy alone", only(false, false, true), still),
        (
            "vorticity confinement alone",
            FireSettings {
                vorticity_confinement: 5.0,
                ..only(false, false, false)
            },
            still,
        ),
        ("every term, open faces in a wind", full.clone(), windy),
        (
            "every term, open faces in a wind past the speed limit",
            full.clone(),
            past_the_limit,
        ),
        (
            "viscosity alone, open faces in a wind",
            only(false, true, false),
            windy,
        ),
        // The hot gas radiates (about 17/s at 2000 °C with a = 1/m) and rests at its
        // temperature's density.
        (
            "every term, radiating and expanding",
            FireSettings {
                radiative_absorption: 1.0,
                thermal_expansion: 1.0,
                ..full.clone()
            },
            still,
        ),
        ("every term, burning", full.clone(), burning),
    ];
    for (case, settings, (boundary, wind, with_matter)) in cases {
        let start = if with_matter { &matter } else { &start };
        if with_matter {
            // About 2 % of each particle in the burner's box is new fuel after the step.
            let (size, rest) = (Vec3::splat(0.5), settings.rest_density);
            let rate = 0.02 * size.element_product() * rest / settings.solver_step();
            let world = app.world_mut();
            world.spawn(FuelSource::burner(size, rate, 300.0));
            let (wick, wick_size) = bench.heat_source();
            world.spawn((
                HeatSource::new(wick_size),
                Transform::from_translation(wick),
            ));
        }
        app.insert_resource(settings.clone());
        app.insert_resource(Wind::blowing(wind));
        app.world_mut().entity_mut(entity).insert((
            FireVolume {
                boundary,
                ..volume.clone()
            },
            FireParticleUpload::new(GpuParticle::from_particles(start)),
        ));
        settle(&mut app, 3);
        step_once(&mut app);
        // The sources the GPU stepped with.
        let sources = app
            .world()
            .get::<bevy_sph_fire::FireVolumeInputs>(entity)
            .unwrap()
            .sources
            .clone();
        assert_eq!(sources.len(), if with_matter { 2 } else { 0 }, "{case}");
        let readback = read_particles(&mut app, entity, 1);
        assert_eq!(
            readback.steps, 1,
            "{case}: the readback is of the first step"
        );

        let mut solver = FireSolver::new(boundary.domain(volume.size), start.clone());
        solver.step(
            &SphParams {
                air_velocity: wind,
                ..settings.sph_params(settings.gravity, settings.external_acceleration)
            },
            &settings.kernel(),
            &sources,
            &[],
        );
        let cpu = solver.particles();
        let index = match_particles(&readback.sorted, &start.positions);
        let mut seen = vec![false; n];
        for &i in &index {
            assert!(
                !seen[i],
                "{case}: two GPU particles matched CPU particle {i}"
            );
            seen[i] = true;
        }
        let scalar_error = |gpu: &dyn Fn(usize) -> f32, cpu: &[f32]| {
            let scale = cpu.iter().fold(0.0f32, |m, v| m.max(v.abs()));
            (0..n)
                .map(|k| (gpu(k) - cpu[index[k]]).abs())
                .fold(0.0f32, f32::max)
                / scale.max(f32::MIN_POSITIVE)
        };
        let density = scalar_error(&|k| readback.sorted[k].density, &cpu.densities);
        let pressure = scalar_error(&|k| readback.sorted[k].pressure, &cpu.pressures);
        // The step's change of temperature: diffusion, and the sources and burning where
        // there are any.
        let cpu_diffusion: Vec<f32> = (0..n)
            .map(|i| cpu.temperatures[i] - start.temperatures[i])
            .collect();
        let temperature = scalar_error(
            &|k| readback.particles[k].temperature - start.temperatures[index[k]],
            &cpu_diffusion,
        );
        let velocity = relative_error(
            (0..n).map(|k| (readback.particles[k].velocity(), cpu.velocities[index[k]])),
        );
        let acceleration = relative_error((0..n).map(|k| {
            (
                readback.particles[k].acceleration(),
                cpu.accelerations[index[k]],
            )
        }));
        let largest = cpu
            .accelerations
            .iter()
            .fold(0.0f32, |m, a| m.max(a.length()));
        let position = (0..n)
            .map(|k| {
                domain
                    .offset(readback.particles[k].position(), cpu.positions[index[k]])
                    .length()
            })
            .fold(0.0f32, f32::max);
        // Particles whose speed through the air the step cut to the speed limit.
        let limit = settings.max_speed();
        let at_limit = cpu
            .velocities
            .iter()
            .filter(|u| ((**u - wind).length() - limit).abs() < 1e-4 * limit)
            .count();
        println!(
            "GPU vs CPU, one step, {case}: largest acceleration {largest:.2} m/s²; errors \
             relative to the largest value: density {density:.1e}, pressure {pressure:.1e}, \
             diffusion (temperature change) {temperature:.1e}, acceleration \
             {acceleration:.1e}, velocity {velocity:.1e}; position {position:.1e} m; \
             {at_limit} particles at the {limit:.3} m/s speed limit"
        );
        assert!(
            largest > 1.0,
            "{case}: the term is exercised ({largest} m/s²)"
        );
        if wind == fast_wind {
            assert!(at_limit > 0, "{case}: the speed limit is exercised");
        }
        // The flow's extremes the next step follows, from the GPU's stats of this step.
        let (closing, most) = flow_extremes(
            cpu,
            solver.neighbors(),
            solver.domain(),
            settings.kernel_support(),
        );
        let stats = *app.world().get::<FireStats>(entity).unwrap();
        let stepped = app.world().get::<GpuFireStatus>(entity).unwrap().steps;
        println!(
            "  flow: neighbours close at up to {:.4} m/s on the GPU, {closing:.4} on the CPU; \
             largest acceleration {:.3} against {most:.3} m/s² (stats of step {stepped})",
            stats.max_closing_speed, stats.max_acceleration
        );
        assert_eq!(stepped, 1, "{case}: the stats are of the step");
        assert!(closing > 0.1, "{case}: neighbours close ({closing} m/s)");
        assert!(
            (stats.max_acceleration / most - 1.0).abs() < 1e-4,
            "{case}: largest acceleration {} against {most}",
            stats.max_acceleration
        );
        let closing_error = stats.max_closing_speed / closing - 1.0;
        if lists_overflow {
            assert!(closing_error < 1e-4, "{case}: closing {closing_error}");
        } else {
            assert!(
                closing_error.abs() < 1e-4,
                "{case}: closing {closing_error}"
            );
        }
        assert!(density < 1e-5, "{case}: density {density}");
        if settings.pressure_stiffness > 0.0 {
            assert!(pressure < 1e-4, "{case}: pressure {pressure}");
        }
        assert!(temperature < 1e-4, "{case}: diffusion {temperature}");
        assert!(acceleration < 1e-4, "{case}: acceleration {acceleration}");
        assert!(velocity < 1e-4, "{case}: velocity {velocity}");
        assert!(position < 1e-5, "{case}: position {position}");
        if with_matter {
            let fraction = |pick: fn(Vec3) -> f32| {
                let gpu = |k: usize| pick(Vec3::from_array(readback.particles[k].composition));
                let cpu: Vec<f32> = cpu.compositions.iter().map(|c| pick(c.to_vec3())).collect();
                scalar_error(&gpu, &cpu)
            };
            let (fuel, oxygen, smoke) = (fraction(|c| c.x), fraction(|c| c.y), fraction(|c| c.z));
            let release = scalar_error(&|k| readback.particles[k].heat_release, &cpu.heat_releases);
            let burners = cpu.heat_releases.iter().filter(|&&q| q > 0.0).count();
            println!(
                "  and burning: {burners} particles burn; errors of fuel {fuel:.1e}, oxygen \
                 {oxygen:.1e}, smoke {smoke:.1e}, heat release {release:.1e}"
            );
            assert!(burners > n / 10, "{case}: {burners} of {n} particles burn");
            for (what, error) in [
                ("fuel", fuel),
                ("oxygen", oxygen),
                ("smoke", smoke),
                ("heat release", release),
            ] {
                assert!(error < 1e-4, "{case}: {what} {error}");
            }
        }
    }
}

#[test]
fn gpu_and_cpu_flames_agree_after_three_hundred_steps() {
    let Some(mut gpu) = gpu_default_scene() else {
        return;
    };
    let mut cpu = default_scene();
    let summary = |scene: &mut Scene| {
        for _ in 0..200 {
            scene.app.update();
        }
        let samples: Vec<FireStats> = (0..100)
            .map(|_| {
                scene.app.update();
                scene.stats()
            })
            .collect();
        (
            mean(samples.iter().map(|s| s.flame_particles as f32)),
            mean(samples.iter().map(|s| s.centroid.y - scene.wick.y)),
            mean(samples.iter().map(|s| s.size().y)),
            mean(samples.iter().map(|s| s.size().x)),
        )
    };
    let (gpu_count, gpu_centroid, gpu_height, gpu_width) = summary(&mut gpu);
    let (cpu_count, cpu_centroid, cpu_height, cpu_width) = summary(&mut cpu);
    let status = *gpu.app.world().get::<GpuFireStatus>(gpu.volume).unwrap();
    println!(
        "steps 200-300 (GPU at step {}, {:.1} neighbours): flame particles GPU {gpu_count:.1} \
         / CPU {cpu_count:.1}; centroid above wick {gpu_centroid:.2} / {cpu_centroid:.2}; height \
         {gpu_height:.2} / {cpu_height:.2}; width {gpu_width:.2} / {cpu_width:.2}",
        status.steps, status.mean_neighbors
    );
    assert!(status.steps >= 295, "GPU ran {} steps", status.steps);
    assert!(gpu_count > 0.0 && cpu_count > 0.0);
    assert!(
        (gpu_count - cpu_count).abs() < 0.25 * cpu_count,
        "flame particles {gpu_count} vs {cpu_count}"
    );
    assert!(
        (gpu_centroid - cpu_centroid).abs() < 0.25,
        "centroid {gpu_centroid} vs {cpu_centroid}"
    );
    assert!(
        (gpu_height - cpu_height).abs() < 0.25 * cpu_height,
        "height {gpu_height} vs {cpu_height}"
    );
    assert!(
        (gpu_width - cpu_width).abs() < 0.25 * cpu_width,
        "width {gpu_width} vs {cpu_width}"
    );
}

/// Uploads `positions` into a `size` box on settings with support 0.5 (cells
/// 0.5 / [`CELLS_PER_SUPPORT`] = 0.5 wide, exact in binary), runs one substep and checks the
/// sort and the densities against the CPU.
fn check_grid_sort(case: &str, size: Vec3, positions: Vec<Vec3>) {
    check_grid_sort_in(case, size, positions, create_gpu_app);
}

fn check_grid_sort_in(
    case: &str,
    size: Vec3,
    positions: Vec<Vec3>,
    create: fn(FireSettings) -> Option<App>,
) {
    let settings = FireSettings {
        smoothing_length: 0.25,
        ..FireSettings::default()
    };
    let Some(mut app) = create(settings.clone()) else {
        return;
    };
    let n = positions.len();
    let upload = positions
        .iter()
        .map(|&p| GpuParticle::at_rest(p, settings.ambient_temperature))
        .collect();
    let volume = app
        .world_mut()
        .spawn((
            FireVolume::new(size, n as u32),
            FireParticleUpload::new(upload),
        ))
        .id();
    settle(&mut app, 3);
    step_once(&mut app);
    let readback = read_particles(&mut app, volume, 1);

    let domain = Domain::periodic(size);
    let grid = UniformGrid::new(domain, settings.kernel_support() / CELLS_PER_SUPPORT as f32);
    let cells = grid.cells().element_product() as usize;
    let starts = &readback.cell_start;
    assert_eq!(starts.len(), cells + 1, "{case}: cell starts");
    assert_eq!(starts[0], 0, "{case}");
    assert_eq!(
        starts[cells] as usize, n,
        "{case}: the last cell ends at the particle count"
    );
    assert!(
        starts.windows(2).all(|w| w[0] <= w[1]),
        "{case}: starts rise"
    );
    // The sorted buffer is a permutation of the upload.
    let key = |p: Vec3| p.to_array().map(f32::to_bits);
    let mut uploaded: Vec<_> = positions.iter().map(|&p| key(p)).collect();
    let mut sorted: Vec<_> = readback.sorted.iter().map(|p| key(p.position())).collect();
    uploaded.sort_unstable();
    sorted.sort_unstable();
    assert_eq!(
        uploaded, sorted,
        "{case}: sorted is a permutation of the upload"
    );
    // Every particle sits in the cell the CPU grid puts it in.
    for c in 0..cells {
        for k in starts[c]..starts[c + 1] {
            let p = readback.sorted[k as usize].position();
            let expected = grid.cell_of(p);
            assert_eq!(expected, c as u32, "{case}: particle at {p} in cell {c}");
        }
    }
    // And the neighbour search over that grid finds what the CPU finds.
    let mut cpu = FireSolver::new(domain, Particles::at_rest(positions.clone(), 25.0));
    cpu.find_neighbors(settings.kernel_support());
    cpu.compute_density_pressure(
        &settings.sph_params(settings.gravity, Vec3::ZERO),
        &settings.kernel(),
    );
    let index = match_particles(&readback.sorted, &positions);
    let scale = cpu
        .particles()
        .densities
        .iter()
        .fold(0.0f32, |m, d| m.max(*d));
    let worst = (0..n)
        .map(|k| (readback.sorted[k].density - cpu.particles().densities[index[k]]).abs())
        .fold(0.0f32, f32::max)
        / scale;
    println!(
        "{case}: {n} particles in {cells} cells, {} non-empty, density error {worst:.1e}",
        starts.windows(2).filter(|w| w[1] > w[0]).count()
    );
    assert!(worst < 1e-5, "{case}: density error {worst}");
}

/// A repeatable position on a 1/64 lattice inside `size` (exact in binary, so wrapping is
/// the identity).
fn lattice_point(size: Vec3, seed: u32) -> Vec3 {
    let mut state = seed.wrapping_mul(2_654_435_761).wrapping_add(12_345);
    let mut next = |extent: f32| {
        state ^= state << 13;
        state ^= state >> 17;
        state ^= state << 5;
        let steps = (extent * 64.0) as u32;
        (state % steps) as f32 / 64.0 - extent * 0.5
    };
    Vec3::new(next(size.x), next(size.y), next(size.z))
}

#[test]
fn the_gpu_grid_sort_handles_one_full_cell() {
    let size = Vec3::splat(4.0);
    // 300 particles crowded into one 0.5-wide cell, the other 511 empty.
    let positions = (0..300u32)
        .map(|i| Vec3::splat(0.25) + (lattice_point(Vec3::splat(0.5), i) * 0.9))
        .map(|p| (p * 64.0).round() / 64.0)
        .collect();
    check_grid_sort("one full cell", size, positions);
}

#[test]
fn with_pipelined_rendering_a_particle_readback_still_shows_the_sorted_grid() {
    let size = Vec3::splat(4.0);
    let positions = (0..500u32).map(|i| lattice_point(size, i)).collect();
    check_grid_sort_in(
        "pipelined, 500 random particles",
        size,
        positions,
        create_pipelined_gpu_app,
    );
}

#[test]
fn the_gpu_grid_sort_handles_particles_on_cell_faces() {
    let size = Vec3::new(4.0, 3.0, 2.5);
    // Every particle on a face, edge or corner of the 0.5 grid, the domain's faces included.
    let mut positions = Vec::new();
    for z in 0..5 {
        for y in 0..6 {
            for x in 0..8 {
                if (x + y + z) % 3 == 0 {
                    positions.push(Vec3::new(x as f32, y as f32, z as f32) * 0.5 - size * 0.5);
                }
            }
        }
    }
    check_grid_sort("cell faces", size, positions);
}

#[test]
fn the_gpu_grid_sort_handles_more_cells_than_two_scan_levels() {
    // 80³ = 512,000 cells: three levels of the prefix sum (512,001 → 2,001 → 8), and almost
    // every cell empty.
    let size = Vec3::splat(40.0);
    let positions = (0..2000).map(|i| lattice_point(size, i)).collect();
    check_grid_sort("512k cells", size, positions);
}

#[test]
fn a_headless_gpu_app_forms_a_flame_above_the_source_and_a_gust_bends_it() {
    let Some(scene) = gpu_default_scene() else {
        return;
    };
    check_flame_forms_and_bends(scene);
}

#[test]
fn with_pipelined_rendering_the_gpu_flame_forms_and_bends_too() {
    let Some(app) = create_pipelined_gpu_app(FireSettings::default()) else {
        return;
    };
    check_flame_forms_and_bends(bench_scene_in(app, TestBench::Bench2));
}

fn check_flame_forms_and_bends(mut scene: Scene) {
    let (settled, bent) = scene.blow_gust();
    let last = settled.last().unwrap();
    assert!(last.is_lit(), "{last:?}");
    let centroid_y = mean(settled.iter().map(|s| s.centroid.y));
    let before = mean(settled.iter().map(|s| s.centroid.x));
    println!(
        "GPU flame: centroid {:.2} above the wick; centroid x before {before:.2}, during the \
         gust {bent:.2}",
        centroid_y - scene.wick.y
    );
    assert!(centroid_y > scene.wick.y + 0.2, "centroid {centroid_y}");
    assert!(bent > before + 0.4, "bent {bent} vs {before}");
}

#[test]
fn spawning_and_despawning_gpu_volumes_frees_their_buffers() {
    if let Some(app) = create_gpu_app(FireSettings::default()) {
        check_buffer_lifecycle(app);
    }
}

#[test]
fn with_pipelined_rendering_gpu_volumes_free_their_buffers_too() {
    if let Some(app) = create_pipelined_gpu_app(FireSettings::default()) {
        check_buffer_lifecycle(app);
    }
}

fn check_buffer_lifecycle(mut app: App) {
    settle(&mut app, 2);
    let start = *app.world().resource::<FireGpuMemory>();
    assert_eq!(start, FireGpuMemory::default(), "no volumes, no buffers");
    let memory = |app: &App| *app.world().resource::<FireGpuMemory>();
    for round in 0..3 {
        let a = app
            .world_mut()
            .spawn((
                FireVolume::for_bench(TestBench::Bench2),
                ReadbackFireParticles,
            ))
            .id();
        let b = app
            .world_mut()
            .spawn(FireVolume::new(Vec3::splat(4.0), 500))
            .id();
        set_frame_time(&mut app, 0.03);
        for _ in 0..4 {
            app.update();
        }
        // Stop the particle readbacks so their staging buffers do not blur the counts below.
        app.world_mut()
            .entity_mut(a)
            .remove::<ReadbackFireParticles>();
        for _ in 0..4 {
            app.update();
        }
        let both = memory(&app);
        // Each volume holds its particles twice (state and sorted copy) at 48 bytes each.
        let particles = |e: Entity| app.world().get::<FireStats>(e).unwrap().particles as u64;
        let (na, nb) = (particles(a), particles(b));
        assert!(na > 2800 && nb > 100, "{na} and {nb} particles");
        assert!(
            both.bytes >= 2 * 48 * (na + nb),
            "{both:?} for {na} + {nb} particles"
        );
        // A new budget reallocates the volume.
        app.world_mut()
            .get_mut::<FireVolume>(b)
            .unwrap()
            .particle_budget = 200;
        for _ in 0..4 {
            app.update();
        }
        let resized = memory(&app);
        // Removing the component frees the render world's state as despawning does.
        if round == 1 {
            app.world_mut().entity_mut(a).remove::<FireVolume>();
        } else {
            app.world_mut().despawn(a);
        }
        app.world_mut().despawn(b);
        let mut frames = 0;
        while memory(&app) != start && frames < 30 {
            app.update();
            frames += 1;
        }
        println!(
            "round {round}: two volumes {} buffers / {} bytes; resized {} bytes; freed after \
             {frames} frames",
            both.buffers, both.bytes, resized.bytes
        );
        assert!(resized.bytes < both.bytes, "{resized:?} vs {both:?}");
        assert_eq!(memory(&app), start, "round {round}: every buffer freed");
        if round == 1 {
            use bevy_sph_fire::render_world::{ExtractedFireVolume, GpuFireVolume};
            assert!(render_component::<ExtractedFireVolume>(&app, a).is_none());
            assert!(render_component::<GpuFireVolume>(&app, a).is_none());
            app.world_mut().despawn(a);
        }
    }
}

#[test]
fn a_settings_change_reaches_the_gpu_without_a_restart() {
    let Some(mut scene) = gpu_default_scene() else {
        return;
    };
    scene.run_seconds(0.5);
    // Stats are taken after a step's diffusion and cooling, so the hottest particle is a
    // little below the source.
    let before = scene.stats().max_temperature;
    assert!(
        before > 1800.0 && before <= 2000.0,
        "hottest particle {before} °C"
    );
    scene
        .app
        .world_mut()
        .resource_mut::<FireSettings>()
        .heat_source_temperature = 1500.0;
    scene.run_seconds(3.0);
    let after = scene.stats().max_temperature;
    println!("hottest particle: {before:.0} °C from a 2000 °C source, {after:.0} °C at 1500 °C");
    assert!(
        after > 1300.0 && after <= 1500.0,
        "hottest particle {after} °C"
    );
}

#[test]
fn two_gpu_volumes_burn_side_by_side_and_a_new_smoothing_length_rebuilds_their_grids() {
    let bench = TestBench::Bench2;
    let Some(mut app) = create_gpu_app(FireSettings::default()) else {
        return;
    };
    let (wick, wick_size) = bench.heat_source();
    let volumes: Vec<(Entity, Vec3)> = [-6.0f32, 6.0]
        .into_iter()
        .map(|x| {
            let at = Vec3::new(x, 0.0, 0.0);
            let world = app.world_mut();
            world.spawn((
                HeatSource::new(wick_size),
                Transform::from_translation(at + wick),
            ));
            let volume = world
                .spawn((
                    FireVolume::for_bench(bench),
                    Transform::from_translation(at),
                ))
                .id();
            (volume, at + wick)
        })
        .collect();
    for _ in 0..60 {
        app.update();
    }
    let status = |app: &App, volume| *app.world().get::<GpuFireStatus>(volume).unwrap();
    let before: Vec<GpuFireStatus> = volumes.iter().map(|&(v, _)| status(&app, v)).collect();
    for &(volume, wick) in &volumes {
        let stats = *app.world().get::<FireStats>(volume).unwrap();
        println!("volume at x = {:.0}: {stats:?}", wick.x);
        assert!(stats.is_lit(), "{stats:?}");
        assert!(
            (stats.centroid.x - wick.x).abs() < 0.5,
            "{stats:?} vs wick {wick}"
        );
        assert!(stats.centroid.y > wick.y, "{stats:?} vs wick {wick}");
    }
    // A wider kernel: fewer, larger grid cells and more neighbours, without a restart.
    app.world_mut()
        .resource_mut::<FireSettings>()
        .smoothing_length *= 1.15;
    for _ in 0..20 {
        app.update();
    }
    for (&(volume, _), before) in volumes.iter().zip(&before) {
        let after = status(&app, volume);
        let stats = *app.world().get::<FireStats>(volume).unwrap();
        println!(
            "smoothing length ×1.15: neighbours {:.1} → {:.1}, steps {} → {}",
            before.mean_neighbors, after.mean_neighbors, before.steps, after.steps
        );
        assert!(after.steps >= before.steps + 15, "{after:?} vs {before:?}");
        assert!(
            after.mean_neighbors > 1.3 * before.mean_neighbors,
            "{after:?} vs {before:?}"
        );
        assert!(stats.max_temperature.is_finite() && stats.centroid.is_finite());
    }
}

/// A headless app on `settings` whose device is held to `limits`, except for binding arrays,
/// which stay at the adapter's: Bevy's materials go bindless wherever the adapter has the
/// feature (Mesa 25's lavapipe has it), whatever the limits, and `WgpuLimits::default()`
/// allows none.
fn constrained_gpu_app(settings: FireSettings, limits: WgpuLimits) -> Option<App> {
    let limits = WgpuLimits {
        max_binding_array_elements_per_shader_stage: u32::MAX,
        max_binding_array_sampler_elements_per_shader_stage: u32::MAX,
        ..limits
    };
    let render = bevy::render::RenderPlugin {
        render_creation: bevy::render::settings::WgpuSettings {
            constrained_limits: Some(limits),
            ..default()
        }
        .into(),
        ..synchronous_render_plugin()
    };
    let time_step = settings.time_step;
    gpu_or_skip(headless_app_on(render, gpu_plugin(settings), time_step))
}

#[test]
fn a_device_too_small_for_the_shaders_falls_back_to_the_cpu_and_the_fire_still_burns() {
    use bevy_sph_fire::CpuSimulation;
    let bench = TestBench::Bench2;
    // Workgroups of 128: enough for Bevy's own passes, too few for the fire's 256-wide scans.
    let Some(app) = constrained_gpu_app(
        FireSettings::default(),
        WgpuLimits {
            max_compute_invocations_per_workgroup: 128,
            max_compute_workgroup_size_x: 128,
            ..WgpuLimits::default()
        },
    ) else {
        return;
    };
    assert_eq!(*app.world().resource::<FireBackend>(), FireBackend::Cpu);
    let mut scene = bench_scene_in(app, bench);
    scene.run_seconds(1.5);
    assert!(
        scene
            .app
            .world()
            .get::<CpuSimulation>(scene.volume)
            .is_some(),
        "the CPU solver runs the volume"
    );
    let stats = scene.stats();
    assert!(
        stats.is_lit() && stats.centroid.y > scene.wick.y,
        "{stats:?}"
    );
}

#[test]
fn the_render_world_is_sent_only_what_changed_and_a_moved_source_moves_the_flame() {
    use bevy_sph_fire::render_world::ExtractedFireVolume;
    let Some(mut scene) = gpu_default_scene() else {
        return;
    };
    let revision = |scene: &Scene| {
        render_component::<ExtractedFireVolume>(&scene.app, scene.volume)
            .unwrap()
            .copies
    };
    scene.run_seconds(2.0);
    let settled = revision(&scene);
    scene.run_seconds(0.5);
    assert_eq!(
        revision(&scene),
        settled,
        "nothing changed, nothing was re-sent"
    );
    let before = scene.stats().centroid;

    // Move the wick 1 unit along +x: its heat box is re-sent and the flame follows.
    scene
        .app
        .world_mut()
        .get_mut::<Transform>(scene.source)
        .unwrap()
        .translation
        .x += 1.0;
    scene.run_seconds(0.1);
    let moved = revision(&scene);
    assert!(moved > settled, "the moved source was sent");
    scene.run_seconds(2.0);
    assert_eq!(revision(&scene), moved, "and only once");
    let after = scene.stats().centroid;
    println!(
        "flame centroid x {:.2} → {:.2} after moving the wick by 1; revisions {settled} → {moved}",
        before.x, after.x
    );
    assert!((after.x - before.x - 1.0).abs() < 0.3, "{before} → {after}");
}

#[test]
fn gpu_stats_of_a_flame_bent_across_a_periodic_face_and_of_a_sources_gas_match_the_cpu_summary() {
    let settings = FireSettings::default();
    let Some(mut app) = create_gpu_app(settings.clone()) else {
        return;
    };
    // A cold lattice, with a flame leaning out of the +x face and on through the −x face.
    let size = Vec3::new(4.0, 8.0, 4.0);
    let domain = Domain::periodic(size);
    let (positions, _) = lattice_fill(&domain, settings.rest_spacing(), 10_000);
    let mut particles = Particles::at_rest(positions, settings.ambient_temperature);
    for i in 0..particles.len() {
        let p = particles.positions[i];
        // Distance along x from the plane x = 1.6, through the face.
        let dx = domain.offset(p, Vec3::new(1.6, p.y, p.z)).x;
        if (0.0..1.2).contains(&(dx + 0.2)) && p.y.abs() < 1.5 && p.z.abs() < 0.6 {
            particles.temperatures[i] = 1900.0 - 200.0 * dx.abs() - 50.0 * p.y.abs();
        }
        // Burning in a ball round the origin, which the fuel source's box below cuts.
        particles.heat_releases[i] = (2.0 - p.length()).max(0.0) * 1e4;
    }
    let volume = app
        .world_mut()
        .spawn((
            FireVolume::new(size, particles.len() as u32),
            FireParticleUpload::new(GpuParticle::from_particles(&particles)),
        ))
        .id();
    // A fuel source releasing nothing, whose box's gas the stats measure: the burning within
    // a kernel support of it too.
    app.world_mut().spawn((
        FuelSource::burner(Vec3::splat(0.4), 0.0, 25.0),
        Transform::from_xyz(0.2, 0.0, 0.0),
    ));
    // No steps: the stats reduction runs on the uploaded particles as they are.
    settle(&mut app, 6);
    let stats = *app.world().get::<FireStats>(volume).unwrap();
    let sources = &app.world().get::<FireVolumeInputs>(volume).unwrap().sources;
    let expected = bevy_sph_fire::sim::summarize_flame(
        &particles,
        &domain,
        800.0,
        settings.particle_mass,
        sources,
        settings.kernel_support(),
    );
    println!("GPU stats {stats:?}; CPU summary {expected:?}");
    assert!(
        expected.max.x > 2.0 && expected.min.x < 2.0,
        "the flame crosses the face"
    );
    assert_eq!(stats.flame_particles, expected.count);
    assert!(
        (stats.centroid - expected.centroid).length() < 1e-3,
        "{stats:?}"
    );
    assert!(
        (stats.min - expected.min).length() < 1e-3 && (stats.max - expected.max).length() < 1e-3
    );
    assert_eq!(stats.max_temperature, expected.max_temperature);
    let (gpu, cpu) = (stats.source_gas[0], expected.sources[0]);
    assert!(cpu.particles > 0, "{cpu:?}");
    assert!(
        cpu.heat_release > 0.0 && cpu.heat_release < 0.9 * expected.heat_release,
        "the burning near the box is some of the volume's: {cpu:?}"
    );
    assert_eq!(gpu.particles, cpu.particles);
    assert_eq!(gpu.max_temperature, cpu.max_temperature);
    assert!((gpu.temperature_sum / cpu.temperature_sum - 1.0).abs() < 1e-5);
    assert!(
        (gpu.heat_release / cpu.heat_release - 1.0).abs() < 1e-5,
        "{gpu:?} against {cpu:?}"
    );
}

#[test]
fn a_volume_of_over_a_hundred_thousand_particles_runs_on_the_gpu() {
    let settings = FireSettings::default();
    let Some(mut app) = create_gpu_app(settings.clone()) else {
        return;
    };
    let spacing = settings.rest_spacing();
    // 40 × 80 × 40 = 128,000 particles at rest spacing.
    let size = Vec3::new(40.0, 80.0, 40.0) * spacing;
    let volume = app.world_mut().spawn(FireVolume::new(size, 128_000)).id();
    app.world_mut().spawn((
        HeatSource::new(Vec3::splat(3.0 * spacing)),
        Transform::from_xyz(0.0, -0.3 * size.y, 0.0),
    ));
    settle(&mut app, 3);
    set_frame_time(&mut app, settings.time_step);
    for _ in 0..3 {
        app.update();
    }
    set_frame_time(&mut app, 0.0);
    let readback = read_particles(&mut app, volume, 3);
    let status = *app.world().get::<GpuFireStatus>(volume).unwrap();
    let stats = *app.world().get::<FireStats>(volume).unwrap();
    println!(
        "{} particles on the GPU, {} steps, {:.1} neighbours each, {} flame particles",
        readback.particles.len(),
        status.steps,
        status.mean_neighbors,
        stats.flame_particles
    );
    assert_eq!(readback.particles.len(), 128_000);
    assert!(
        readback
            .particles
            .iter()
            .all(|p| p.position().is_finite() && p.velocity().is_finite())
    );
    // The rest lattice at s = 1.2 spacings has 56 neighbours within 2s.
    assert!((status.mean_neighbors - 56.0).abs() < 3.0, "{status:?}");
    assert!(stats.is_lit(), "{stats:?}");
}

#[test]
fn a_volume_the_device_cannot_hold_is_refused_and_the_others_run() {
    let bench = TestBench::Bench2;
    // Storage bindings of 2 MiB at most: 43,690 particles of 48 bytes.
    let Some(app) = constrained_gpu_app(
        FireSettings::default(),
        WgpuLimits {
            max_storage_buffer_binding_size: 2 << 20,
            ..WgpuLimits::default()
        },
    ) else {
        return;
    };
    assert_eq!(*app.world().resource::<FireBackend>(), FireBackend::Gpu);
    let mut scene = bench_scene_in(app, bench);
    let spacing = FireSettings::default().rest_spacing();
    let big = scene
        .app
        .world_mut()
        .spawn((
            FireVolume::new(Vec3::splat(40.0 * spacing), 64_000),
            Transform::from_xyz(100.0, 0.0, 0.0),
        ))
        .id();
    scene.run_seconds(1.0);
    assert!(scene.stats().is_lit(), "the bench volume runs");
    assert!(
        scene.app.world().get::<GpuFireStatus>(big).is_none(),
        "the 64,000-particle volume is not simulated"
    );
    assert_eq!(
        scene.app.world().get::<FireStats>(big).unwrap().particles,
        0
    );
}

#[test]
fn a_particle_gone_bad_in_the_gpu_buffer_is_detected_and_the_volume_refilled() {
    use bevy::render::RenderApp;
    use bevy::render::renderer::RenderQueue;
    use bevy_sph_fire::render_world::GpuFireVolume;
    let Some(mut scene) = gpu_default_scene() else {
        return;
    };
    scene.run_seconds(2.0);
    let before = *scene
        .app
        .world()
        .get::<GpuFireStatus>(scene.volume)
        .unwrap();
    // What a driver bug or a cosmic ray might do: a NaN written straight into the buffer.
    {
        let render = scene.app.get_sub_app(RenderApp).unwrap().world();
        let volume = render_component::<GpuFireVolume>(&scene.app, scene.volume).unwrap();
        let buffer = volume.particles();
        let queue = render.resource::<RenderQueue>();
        let bad = GpuParticle {
            velocity: [f32::NAN; 3],
            ..GpuParticle::at_rest(Vec3::ZERO, 25.0)
        };
        queue.write_buffer(buffer, 0, bytemuck::bytes_of(&bad));
    }
    scene.run_seconds(0.6);
    let status = *scene
        .app
        .world()
        .get::<GpuFireStatus>(scene.volume)
        .unwrap();
    println!(
        "steps before the NaN {}, a second later {}",
        before.steps, status.steps
    );
    assert!(
        status.steps < before.steps,
        "refilled, so counting from zero again"
    );
    let readback = read_particles(&mut scene.app, scene.volume, 1);
    assert!(readback.particles.iter().all(|p| p.position().is_finite()
        && p.velocity().is_finite()
        && p.temperature.is_finite()));
}

#[test]
fn on_the_gpu_a_settings_change_that_makes_one_volume_too_small_refuses_it_alone() {
    use bevy_sph_fire::render_world::GpuFireVolume;
    let Some(mut scene) = gpu_default_scene() else {
        return;
    };
    let narrow = scene
        .app
        .world_mut()
        .spawn((
            FireVolume::new(Vec3::splat(2.0), 1000),
            Transform::from_xyz(100.0, 0.0, 0.0),
        ))
        .id();
    let simulated = |scene: &Scene, entity: Entity| {
        render_component::<GpuFireVolume>(&scene.app, entity).is_some()
    };
    scene.run_seconds(1.0);
    assert!(simulated(&scene, narrow) && simulated(&scene, scene.volume));
    scene
        .app
        .world_mut()
        .resource_mut::<FireSettings>()
        .smoothing_length = 0.55;
    scene.run_seconds(1.0);
    assert!(!simulated(&scene, narrow), "the narrow volume is refused");
    assert!(simulated(&scene, scene.volume));
    let before = scene
        .app
        .world()
        .get::<GpuFireStatus>(scene.volume)
        .unwrap()
        .steps;
    scene.run_seconds(0.5);
    let after = scene
        .app
        .world()
        .get::<GpuFireStatus>(scene.volume)
        .unwrap()
        .steps;
    assert!(
        after > before && scene.stats().is_lit(),
        "the bench volume burns on"
    );
}

#[test]
fn an_empty_volume_reports_the_same_stats_on_both_backends() {
    let Some(mut app) = create_gpu_app(FireSettings::default()) else {
        return;
    };
    let volume = app
        .world_mut()
        .spawn((
            FireVolume::new(Vec3::splat(4.0), 1),
            FireParticleUpload::new(Vec::new()),
        ))
        .id();
    settle(&mut app, 6);
    let gpu = *app.world().get::<FireStats>(volume).unwrap();
    let cpu = FireStats::from_summary(
        &bevy_sph_fire::sim::summarize_flame(
            &Particles::default(),
            &Domain::periodic(Vec3::splat(4.0)),
            800.0,
            1.0,
            &[],
            1.0,
        ),
        0,
        &bevy::math::Affine3A::IDENTITY,
    );
    assert_eq!(gpu, cpu, "GPU {gpu:?} vs CPU {cpu:?}");
    assert_eq!(gpu.max_temperature, 0.0);
}

/// `FireQuality::Auto` comes to the level of the adapter's class: low on a software renderer
/// (lavapipe) and without a renderer, high on a discrete GPU, medium on any other; a level the
/// game sets is kept.
#[test]
fn auto_quality_follows_the_adapter_class_and_a_chosen_level_is_kept() {
    use bevy::render::RenderApp;
    use bevy::render::renderer::RenderAdapterInfo;
    let cpu = crate::common::create_app(FireSettings::default());
    assert_eq!(
        cpu.world().resource::<ActiveFireQuality>().0,
        FireQuality::Low
    );
    let Some(gpu) = crate::common::create_gpu_app(FireSettings::default()) else {
        return;
    };
    let info = gpu
        .sub_app(RenderApp)
        .world()
        .resource::<RenderAdapterInfo>();
    let expected = match format!("{:?}", info.device_type).as_str() {
        "Cpu" => FireQuality::Low,
        "DiscreteGpu" => FireQuality::High,
        _ => FireQuality::Medium,
    };
    assert_eq!(
        gpu.world().resource::<ActiveFireQuality>().0,
        expected,
        "on {:?} ({:?})",
        info.name,
        info.device_type
    );
    let mut chosen = App::new();
    chosen.insert_resource(FireQuality::High).add_plugins((
        MinimalPlugins,
        TransformPlugin,
        FirePlugin::default(),
    ));
    assert_eq!(
        chosen.world().resource::<ActiveFireQuality>().0,
        FireQuality::High
    );
}

/// Left to choose, the plugin runs the fire on the CPU solver on a software renderer (lavapipe,
/// whose compute shaders run on the same cores, slower) and in compute shaders on any other
/// device; asked for the GPU, it runs there on any device that can. Either way the fire burns.
#[test]
fn the_automatic_backend_is_the_cpu_on_a_software_renderer_and_the_gpu_elsewhere() {
    use bevy::render::RenderApp;
    use bevy::render::renderer::RenderAdapterInfo;
    let bench = TestBench::Bench2;
    let settings = FireSettings::default();
    let automatic = FirePlugin::default().with_settings(settings.clone());
    let Some(app) = gpu_or_skip(headless_app_on(
        synchronous_render_plugin(),
        automatic,
        settings.time_step,
    )) else {
        return;
    };
    let software = format!(
        "{:?}",
        app.sub_app(RenderApp)
            .world()
            .resource::<RenderAdapterInfo>()
            .device_type
    ) == "Cpu";
    let expected = if software {
        FireBackend::Cpu
    } else {
        FireBackend::Gpu
    };
    assert_eq!(*app.world().resource::<FireBackend>(), expected);
    let mut scene = bench_scene_in(app, bench);
    scene.run_seconds(1.5);
    assert!(scene.stats().is_lit(), "{:?}", scene.stats());

    let Some(asked) = create_gpu_app(settings) else {
        return;
    };
    assert_eq!(*asked.world().resource::<FireBackend>(), FireBackend::Gpu);
}
