//! Random values, finite and not, written straight into every public field a game can set:
//! nothing panics, no particle ever becomes non-finite, and valid values written afterwards
//! burn normally again. The CPU backend runs the long version, the GPU a shorter one.

use crate::common::{create_app, create_gpu_app, read_particles, settle};
use bevy::prelude::*;
use bevy_sph_fire::paper::TestBench;
use bevy_sph_fire::prelude::*;
use bevy_sph_fire::{CpuSimulation, FuelRelease, Wick};

/// A small xorshift generator, so every run writes the same values, and the entities it
/// writes into.
struct Rng {
    state: u64,
    volume: Entity,
    source: Entity,
    collider: Entity,
    fuel: Entity,
}

impl Rng {
    fn new(seed: u64, fire: &SmallFire) -> Self {
        Self {
            state: seed,
            volume: fire.volume,
            source: fire.source,
            collider: fire.collider,
            fuel: fire.fuel,
        }
    }

    fn next(&mut self) -> u64 {
        self.state ^= self.state << 13;
        self.state ^= self.state >> 7;
        self.state ^= self.state << 17;
        self.state
    }

    fn unit(&mut self) -> f32 {
        (self.next() >> 40) as f32 / (1u64 << 24) as f32
    }

    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }

    /// A value to write over `current`: one of the special values, or `current` scaled by up to
    /// a thousand either way, sometimes negated.
    fn value(&mut self, current: f32) -> f32 {
        match self.below(10) {
            0 => f32::NAN,
            1 => f32::INFINITY,
            2 => f32::NEG_INFINITY,
            3 => 0.0,
            4 => -1.0,
            5 => 1.0e30,
            6 => -1.0e-30,
            _ => {
                let base = if current == 0.0 { 1.0 } else { current };
                let sign = if self.below(4) == 0 { -1.0 } else { 1.0 };
                sign * base * 10f32.powf(self.unit() * 6.0 - 3.0)
            }
        }
    }

    fn count(&mut self, current: u32) -> u32 {
        match self.below(4) {
            0 => 0,
            1 => u32::MAX,
            _ => (current as f32 * 10f32.powf(self.unit() * 4.0 - 2.0)) as u32,
        }
    }
}

/// Writes a random value into one field, chosen by `field`, of the settings, the wind, the
/// heat source, the volume, their transforms or the appearance; or sends a random gust.
/// Returns the field's name.
fn write_random(world: &mut World, rng: &mut Rng) -> &'static str {
    macro_rules! fields {
        ($( $name:literal => |$w:ident, $r:ident| $body:expr ),* $(,)?) => {{
            let writers: &[(&'static str, fn(&mut World, &mut Rng))] = &[
                $( ($name, |$w: &mut World, $r: &mut Rng| {
                    $body;
                }) ),*
            ];
            let (name, write) = writers[rng.below(writers.len())];
            write(world, rng);
            name
        }};
    }
    macro_rules! float {
        ($place:expr, $r:ident) => {{
            let v = $r.value($place);
            $place = v;
        }};
    }
    fields! {
        "FireSettings.particle_count" => |w, r| {
            let mut s = w.resource_mut::<FireSettings>();
            s.particle_count = r.count(s.particle_count);
        },
        "FireSettings.particle_mass" => |w, r| float!(w.resource_mut::<FireSettings>().particle_mass, r),
        "FireSettings.particle_diameter" => |w, r| float!(w.resource_mut::<FireSettings>().particle_diameter, r),
        "FireSettings.pressure_stiffness" => |w, r| float!(w.resource_mut::<FireSettings>().pressure_stiffness, r),
        "FireSettings.background_pressure" => |w, r| float!(w.resource_mut::<FireSettings>().background_pressure, r),
        "FireSettings.viscosity" => |w, r| float!(w.resource_mut::<FireSettings>().viscosity, r),
        "FireSettings.thermal_diffusivity" => |w, r| float!(w.resource_mut::<FireSettings>().thermal_diffusivity, r),
        "FireSettings.rest_density" => |w, r| float!(w.resource_mut::<FireSettings>().rest_density, r),
        "FireSettings.ambient_temperature" => |w, r| float!(w.resource_mut::<FireSettings>().ambient_temperature, r),
        "FireSettings.external_acceleration" => |w, r| {
            let axis = r.below(3);
            float!(w.resource_mut::<FireSettings>().external_acceleration[axis], r)
        },
        "FireSettings.gravity" => |w, r| {
            let axis = r.below(3);
            float!(w.resource_mut::<FireSettings>().gravity[axis], r)
        },
        "FireSettings.buoyancy_scale" => |w, r| float!(w.resource_mut::<FireSettings>().buoyancy_scale, r),
        "FireSettings.smoothing_length" => |w, r| float!(w.resource_mut::<FireSettings>().smoothing_length, r),
        "FireSettings.time_step" => |w, r| float!(w.resource_mut::<FireSettings>().time_step, r),
        "FireSettings.max_steps_per_frame" => |w, r| {
            let mut s = w.resource_mut::<FireSettings>();
            s.max_steps_per_frame = r.count(s.max_steps_per_frame);
        },
        "FireSettings.heat_source_temperature" => |w, r| float!(w.resource_mut::<FireSettings>().heat_source_temperature, r),
        "FireSettings.flame_threshold" => |w, r| float!(w.resource_mut::<FireSettings>().flame_threshold, r),
        "FireSettings.cooling_rate" => |w, r| float!(w.resource_mut::<FireSettings>().cooling_rate, r),
        "FireSettings.radiative_absorption" => |w, r| float!(w.resource_mut::<FireSettings>().radiative_absorption, r),
        "FireSettings.thermal_expansion" => |w, r| float!(w.resource_mut::<FireSettings>().thermal_expansion, r),
        "FireSettings.air_drag" => |w, r| float!(w.resource_mut::<FireSettings>().air_drag, r),
        "FireSettings.vorticity_confinement" => |w, r| float!(w.resource_mut::<FireSettings>().vorticity_confinement, r),
        "FireSettings.tuned_spacing" => |w, r| float!(w.resource_mut::<FireSettings>().tuned_spacing, r),
        "FireSettings.combustion" => |w, r| {
            let mut s = w.resource_mut::<FireSettings>();
            let c = &mut s.combustion;
            match r.below(10) {
                0 => float!(c.heat_of_combustion, r),
                9 => float!(c.fuel_lewis_number, r),
                1 => float!(c.stoichiometric_oxygen, r),
                2 => float!(c.ignition_temperature, r),
                3 => float!(c.burn_rate, r),
                4 => float!(c.soot_yield, r),
                5 => float!(c.condensation_temperature, r),
                6 => float!(c.flame_temperature, r),
                7 => float!(c.critical_flame_temperature, r),
                _ => float!(c.condensation_rate, r),
            }
        },
        "FuelSource" => |w, r| {
            let mut fuel = w.get_mut::<FuelSource>(r.fuel).unwrap();
            match r.below(5) {
                axis @ 0..3 => float!(fuel.size[axis], r),
                3 => float!(fuel.vapour_temperature, r),
                _ => fuel.enabled = r.below(2) == 0,
            }
        },
        "FuelSource.release" => |w, r| {
            let mut fuel = w.get_mut::<FuelSource>(r.fuel).unwrap();
            let mut wick = Wick::CANDLE;
            match r.below(6) {
                0 => float!(wick.rate, r),
                1 => float!(wick.ignition_temperature, r),
                2 => float!(wick.burning_temperature, r),
                3 => float!(wick.response_time, r),
                4 => float!(wick.heating_rate, r),
                _ => {
                    let mut rate = 1e-3;
                    float!(rate, r);
                    fuel.release = FuelRelease::Burner { rate };
                    return;
                }
            }
            fuel.release = FuelRelease::Wick(wick);
        },
        "FuelSourceState.ignite" => |w, r| {
            w.get_mut::<FuelSourceState>(r.fuel).unwrap().ignite();
        },
        "Wind.base" => |w, r| {
            let axis = r.below(3);
            float!(w.resource_mut::<Wind>().base[axis], r)
        },
        "WindGust" => |w, r| {
            let mut gust = WindGust::new(Vec3::X, 5.0);
            match r.below(7) {
                axis @ 0..3 => gust.direction[axis] = r.value(1.0),
                3 => gust.strength = r.value(5.0),
                4 => gust.rise = r.value(0.25),
                5 => gust.hold = r.value(1.0),
                _ => gust.fall = r.value(0.5),
            }
            w.write_message(gust);
        },
        "HeatSource.size" => |w, r| {
            let axis = r.below(3);
            float!(w.get_mut::<HeatSource>(r.source).unwrap().size[axis], r)
        },
        "HeatSource.enabled" => |w, r| {
            w.get_mut::<HeatSource>(r.source).unwrap().enabled = r.below(2) == 0;
        },
        "HeatSource.temperature" => |w, r| {
            let t = if r.below(3) == 0 { None } else { Some(r.value(2000.0)) };
            w.get_mut::<HeatSource>(r.source).unwrap().temperature = t;
        },
        "FireVolume.size" => |w, r| {
            let axis = r.below(3);
            float!(w.get_mut::<FireVolume>(r.volume).unwrap().size[axis], r)
        },
        "FireVolume.particle_budget" => |w, r| {
            let mut v = w.get_mut::<FireVolume>(r.volume).unwrap();
            v.particle_budget = r.count(v.particle_budget);
        },
        "volume Transform" => |w, r| {
            let mut t = w.get_mut::<Transform>(r.volume).unwrap();
            let axis = r.below(3);
            match r.below(3) {
                0 => float!(t.translation[axis], r),
                1 => float!(t.scale[axis], r),
                _ => t.rotation = Quat::from_axis_angle(Vec3::X, r.value(1.0)),
            }
        },
        "heat source Transform" => |w, r| {
            let mut t = w.get_mut::<Transform>(r.source).unwrap();
            let axis = r.below(3);
            match r.below(3) {
                0 => float!(t.translation[axis], r),
                1 => float!(t.scale[axis], r),
                _ => t.rotation = Quat::from_axis_angle(Vec3::Z, r.value(1.0)),
            }
        },
        "FireAppearance" => |w, r| {
            if let Some(mut look) = w.get_resource_mut::<FireAppearance>() {
                match r.below(10) {
                    0 => float!(look.flame_opacity, r),
                    7 => float!(look.smoke_opacity, r),
                    8 => float!(look.smoke_color.green, r),
                    1 => match &mut look.palette {
                        FirePalette::Blackbody { brightness } => float!(*brightness, r),
                        FirePalette::Ramp {
                            hot_air_opacity, ..
                        } => float!(*hot_air_opacity, r),
                    },
                    6 => {
                        look.palette = FirePalette::Ramp {
                            core_color: LinearRgba::rgb(r.value(5.0), 1.0, 1.0),
                            flame_color: LinearRgba::RED,
                            hot_air_color: LinearRgba::RED,
                            hot_air_opacity: r.value(1.0),
                        }
                    }
                    2 => float!(look.billboard_spacings, r),
                    3 => float!(look.softness, r),
                    4 => float!(look.soft_particle_spacings, r),
                    5 => float!(look.velocity_stretch, r),
                    _ => float!(look.reaction_color.blue, r),
                }
            }
        },
        "FireVolume.boundary" => |w, r| {
            let kind = |r: &mut Rng| [FaceKind::Periodic, FaceKind::Open, FaceKind::Wall][r.below(3)];
            let boundary = match r.below(3) {
                0 => VolumeBoundary::Periodic,
                1 => VolumeBoundary::Open,
                _ => VolumeBoundary::PerAxis { x: kind(r), y: kind(r), z: kind(r) },
            };
            w.get_mut::<FireVolume>(r.volume).unwrap().boundary = boundary;
        },
        "FireCollider.shape" => |w, r| {
            let shape = match r.below(3) {
                0 => ColliderShape::Sphere(r.value(0.5)),
                1 => {
                    let mut size = Vec3::splat(0.5);
                    size[r.below(3)] = r.value(0.5);
                    ColliderShape::Box(size)
                }
                _ => ColliderShape::Capsule { radius: r.value(0.3), length: r.value(0.5) },
            };
            w.get_mut::<FireCollider>(r.collider).unwrap().shape = shape;
        },
        "FireCollider.temperature" => |w, r| {
            let t = if r.below(3) == 0 { None } else { Some(r.value(300.0)) };
            w.get_mut::<FireCollider>(r.collider).unwrap().temperature = t;
        },
        "Flammable" => |w, r| {
            let mut flammable = w.get_mut::<Flammable>(r.collider).unwrap();
            match r.below(4) {
                0 => float!(flammable.fuel_load, r),
                1 => float!(flammable.surface.rate, r),
                2 => float!(flammable.surface.ignition_temperature, r),
                _ => float!(flammable.surface.response_time, r),
            }
        },
        "FireCollider.enabled" => |w, r| {
            w.get_mut::<FireCollider>(r.collider).unwrap().enabled = r.below(2) == 0;
        },
        "collider Transform" => |w, r| {
            let mut t = w.get_mut::<Transform>(r.collider).unwrap();
            let axis = r.below(3);
            match r.below(3) {
                0 => float!(t.translation[axis], r),
                1 => float!(t.scale[axis], r),
                _ => t.rotation = Quat::from_axis_angle(Vec3::Y, r.value(1.0)),
            }
        },
    }
}

/// Where the collider stands while values are valid: a ball of paper beside the flame.
fn collider_at(wick: Vec3) -> (FireCollider, Flammable, Transform) {
    let spacing = FireSettings::default().rest_spacing();
    (
        FireCollider::sphere(spacing),
        Flammable::paper(1e-3, 1e-4),
        Transform::from_translation(wick + Vec3::new(2.5, 3.0, 0.0) * spacing),
    )
}

/// Puts every value back to a bench 2 scene's.
fn restore(world: &mut World, fire: &SmallFire) {
    let SmallFire {
        volume,
        source,
        collider,
        fuel,
        size: volume_size,
        wick,
    } = *fire;
    *world.get_mut::<FuelSource>(fuel).unwrap() = burner();
    let (ball, paper, at) = collider_at(wick);
    *world.get_mut::<FireCollider>(collider).unwrap() = ball;
    *world.get_mut::<Flammable>(collider).unwrap() = paper;
    *world.get_mut::<Transform>(collider).unwrap() = at;
    let bench = TestBench::Bench2;
    let settings = FireSettings::default();
    let particle_count = settings.particle_count;
    *world.resource_mut::<FireSettings>() = settings;
    *world.resource_mut::<Wind>() = Wind::default();
    if let Some(mut look) = world.get_resource_mut::<FireAppearance>() {
        *look = FireAppearance::default();
    }
    *world.get_mut::<FireVolume>(volume).unwrap() = FireVolume::new(volume_size, particle_count);
    *world.get_mut::<Transform>(volume).unwrap() = Transform::IDENTITY;
    *world.get_mut::<HeatSource>(source).unwrap() = HeatSource::new(bench.heat_source().1);
    *world.get_mut::<Transform>(source).unwrap() = Transform::from_translation(wick);
}

/// The fuzzed fire's gas burner, beside its heat source.
fn burner() -> FuelSource {
    FuelSource::burner(Vec3::splat(0.2), 1e-3, 25.0)
}

/// A small fire's entities, size and wick.
#[derive(Clone, Copy)]
struct SmallFire {
    volume: Entity,
    source: Entity,
    collider: Entity,
    fuel: Entity,
    size: Vec3,
    wick: Vec3,
}

/// A bench 2 fire in a box a little over the smallest the kernel allows (so that even 256
/// steps a frame stay quick), with a collider beside the flame.
fn small_fire(mut app: App) -> (App, SmallFire) {
    let bench = TestBench::Bench2;
    let settings = FireSettings::default();
    let size = Vec3::new(7.0, 14.0, 7.0) * settings.rest_spacing();
    let wick = Vec3::new(0.0, -0.3 * size.y, 0.0);
    let volume = app
        .world_mut()
        .spawn(FireVolume::new(size, settings.particle_count))
        .id();
    let source = app
        .world_mut()
        .spawn((
            HeatSource::new(bench.heat_source().1),
            Transform::from_translation(wick),
        ))
        .id();
    let collider = app.world_mut().spawn(collider_at(wick)).id();
    let fuel = app
        .world_mut()
        .spawn((burner(), Transform::from_translation(wick + Vec3::X * 0.3)))
        .id();
    let fire = SmallFire {
        volume,
        source,
        collider,
        fuel,
        size,
        wick,
    };
    (app, fire)
}

#[test]
fn random_values_in_every_public_field_never_break_the_cpu_fire() {
    let (mut app, fire) = small_fire(create_app(FireSettings::default()));
    let (volume, wick) = (fire.volume, fire.wick);
    let mut rng = Rng::new(0x5eed_f1e5, &fire);
    let mut cases = 0;
    let mut fields = std::collections::BTreeSet::new();
    for frame in 0..600 {
        for _ in 0..1 + rng.below(3) {
            fields.insert(write_random(app.world_mut(), &mut rng));
            cases += 1;
        }
        app.update();
        if let Some(simulation) = app.world().get::<CpuSimulation>(volume) {
            let p = simulation.solver().particles();
            assert!(p.is_finite(), "frame {frame}: a particle is not finite");
        }
        // Back to valid values now and then, so that what follows starts from a live fire.
        if frame % 100 == 99 {
            restore(app.world_mut(), &fire);
            app.update();
        }
    }
    println!(
        "{cases} random writes over 600 frames into {} fields",
        fields.len()
    );
    restore(app.world_mut(), &fire);
    for _ in 0..100 {
        app.update();
    }
    let stats = *app.world().get::<FireStats>(volume).unwrap();
    let p = app
        .world()
        .get::<CpuSimulation>(volume)
        .unwrap()
        .solver()
        .particles();
    assert!(p.is_finite());
    // A refill would hide a NaN that reached the particles: there must have been none.
    let status = app.world().get::<FireVolumeStatus>(volume).unwrap();
    assert_eq!(
        status.refills(),
        0,
        "no random value may reach the particles"
    );
    assert!(
        stats.is_lit() && stats.centroid.y > wick.y,
        "burns again: {stats:?}"
    );
}

#[test]
fn random_values_in_every_public_field_never_break_the_gpu_fire() {
    let Some(app) = create_gpu_app(FireSettings::default()) else {
        return;
    };
    let (mut app, fire) = small_fire(app);
    let (volume, wick) = (fire.volume, fire.wick);
    settle(&mut app, 3);
    crate::common::set_frame_time(&mut app, FireSettings::default().time_step);
    let mut rng = Rng::new(0x0dd_ba11, &fire);
    let mut cases = 0;
    for _ in 0..120 {
        for _ in 0..1 + rng.below(3) {
            write_random(app.world_mut(), &mut rng);
            cases += 1;
        }
        app.update();
    }
    restore(app.world_mut(), &fire);
    for _ in 0..100 {
        app.update();
    }
    let readback = read_particles(&mut app, volume, 1);
    let bad = readback
        .particles
        .iter()
        .filter(|p| {
            !(p.position().is_finite() && p.velocity().is_finite() && p.temperature.is_finite())
        })
        .count();
    let stats = *app.world().get::<FireStats>(volume).unwrap();
    println!("{cases} random writes over 120 frames; then {stats:?}");
    assert_eq!(bad, 0, "non-finite particles on the GPU");
    let status = app.world().get::<FireVolumeStatus>(volume).unwrap();
    assert_eq!(
        status.refills(),
        0,
        "no random value may reach the particles"
    );
    assert!(
        stats.is_lit() && stats.centroid.y > wick.y,
        "burns again: {stats:?}"
    );
}
