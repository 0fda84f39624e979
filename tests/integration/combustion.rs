//! Fire that burns: fuel released into the air burns where it is hot enough and releases its
//! heat of combustion (both backends); a burner releases its rate; a candle burns on its own
//! wick in still air, a gust past a threshold blows it out and it smokes, and a match relights
//! it.
//!
//! `cargo test --test integration combustion -- --nocapture` prints the figures.

use crate::air::FRAME;
use crate::candle::candle_fire::{MATCH_TIME, match_flame};
use crate::common::{
    cpu_particles, create_app, create_gpu_app, mean, read_particles, set_frame_time,
};
use bevy::prelude::*;
use bevy_sph_fire::prelude::*;
use bevy_sph_fire::sim::combustion::{Composition, GAS_SPECIFIC_HEAT};
use bevy_sph_fire::sim::{Particles, lattice_fill};
use bevy_sph_fire::{FireParticleUpload, GpuParticle, ReadbackFireParticles};
use bevy_sph_fire::{Flammable, FlammableBurntOut, FlammableState};
use bevy_sph_fire::{FuelRelease, Wick};

/// `preset`'s volume, cut to three quarters of its height (for the candle 72 mm, as much air
/// above the wick as the flame and its smoke need here, for three quarters of the cost), with
/// its own fuel source lit where its heat source would be ([`FirePreset::fuel_source`]), at 60
/// frames a second: the app, the volume and the fuel source.
fn fuel_scene(preset: FirePreset) -> (App, Entity, Entity) {
    let mut app = create_app(preset.settings());
    set_frame_time(&mut app, FRAME);
    let (wick, _) = preset.heat_source();
    let full = preset.volume();
    let volume = FireVolume {
        size: full.size * Vec3::new(1.0, 0.75, 1.0),
        particle_budget: full.particle_budget * 3 / 4,
        ..full
    };
    // The wick as far above the floor as in the preset's volume.
    let wick = wick + Vec3::Y * 0.125 * full.size.y;
    let volume = app
        .world_mut()
        .spawn((volume, VolumeFireSettings(preset.settings())))
        .id();
    let source = spawn_lit(app.world_mut(), preset, wick);
    (app, volume, source)
}

/// `preset`'s own fuel source at `at`, lit as it spawns.
fn spawn_lit(world: &mut World, preset: FirePreset, at: Vec3) -> Entity {
    world
        .spawn((
            preset
                .fuel_source()
                .expect("the preset burns on its own fuel"),
            FuelSourceState::lit(),
            Transform::from_translation(at),
        ))
        .id()
}

/// The wick `preset` burns on ([`FirePreset::fuel_source`]).
pub(crate) fn own_wick(preset: FirePreset) -> Wick {
    match preset.fuel_source().map(|source| source.release) {
        Some(FuelRelease::Wick(wick)) => wick,
        _ => panic!("{preset:?} burns on a wick"),
    }
}

/// The heat `preset`'s own wick releases at full heat, W.
fn full_heat(preset: FirePreset) -> f32 {
    own_wick(preset).rate * preset.settings().combustion.heat_of_combustion
}

/// `seconds` scaled from the candle's to `preset`'s by Froude similarity (times grow as `√D`).
fn similar_time(preset: FirePreset, seconds: f32) -> f32 {
    seconds * preset.scale().sqrt()
}

/// What a frame of a burning scene shows.
#[derive(Clone, Copy, Debug)]
struct Frame {
    heat_release: f32,
    /// Heat released within a kernel support of the wick's box, W: its flame at the wick.
    at_wick: f32,
    burning: bool,
    smoke: f32,
    wick: f32,
    /// The height of the flame particles' centres' extents, m.
    flame_height: f32,
    /// Whether the wick's [`FuelIgnited`] and [`FuelWentOut`] were sent this frame.
    ignited: bool,
    went_out: bool,
}

fn frame(app: &App, volume: Entity, wick: Entity) -> Frame {
    let stats = app.world().get::<FireStats>(volume).unwrap();
    let state = app.world().get::<FuelSourceState>(wick).unwrap();
    Frame {
        heat_release: stats.heat_release_rate,
        at_wick: state.box_heat_release().unwrap_or(0.0),
        burning: state.is_burning(),
        smoke: stats.smoke_mass,
        wick: state.wick_temperature().unwrap_or(f32::NAN),
        flame_height: stats.size().y,
        ignited: sent::<FuelIgnited>(app, |m| m.source == wick),
        went_out: sent::<FuelWentOut>(app, |m| m.source == wick),
    }
}

/// Whether a message `M` that `is_it` was sent this frame.
fn sent<M: Message>(app: &App, is_it: impl Fn(&M) -> bool) -> bool {
    app.world()
        .resource::<Messages<M>>()
        .iter_current_update_messages()
        .any(is_it)
}

/// Runs `seconds` of frames and returns each.
fn run(app: &mut App, volume: Entity, wick: Entity, seconds: f32) -> Vec<Frame> {
    (0..(seconds / FRAME).round() as u32)
        .map(|_| {
            app.update();
            frame(app, volume, wick)
        })
        .collect()
}

/// A lean mixture of paraffin and air (2 % fuel) in a ball in the middle of a closed periodic
/// box, lit by its own heat (1,000 °C), with no radiation or cooling, for 0.2 s: the heat the
/// gas gained is the heat of combustion of the fuel and smoke that burnt.
fn check_burnt_fuel_heats_the_gas(app: Option<App>, backend: &str) {
    let Some(mut app) = app else {
        return;
    };
    set_frame_time(&mut app, FRAME);
    let settings = app.world().resource::<FireSettings>().clone();
    let volume = FirePreset::Candle
        .volume()
        .with_boundary(VolumeBoundary::Periodic);
    let domain = volume.boundary.domain(volume.size);
    let (positions, _) = lattice_fill(
        &domain,
        settings.rest_spacing(),
        volume.particle_budget as usize,
    );
    let mut start = Particles::at_rest(positions, settings.ambient_temperature);
    for i in 0..start.len() {
        if start.positions[i].length() < 0.012 {
            start.temperatures[i] = 1_000.0;
            start.compositions[i] = Composition::AIR.with_fuel_added(0.02);
        }
    }
    let entity = app
        .world_mut()
        .spawn((
            volume,
            FireParticleUpload::new(GpuParticle::from_particles(&start)),
            ReadbackFireParticles,
        ))
        .id();
    let steps = (0.2 / settings.solver_step()).round() as u64;
    let end = GpuParticle::to_particles(&read_particles(&mut app, entity, steps).particles);
    let m = settings.particle_mass;
    let heat = |p: &Particles| m * GAS_SPECIFIC_HEAT * p.temperatures.iter().sum::<f32>();
    let chemical = |p: &Particles| {
        let (fuel, smoke) = p.fuel_and_smoke(m);
        settings.combustion.heat_of_combustion * (fuel + smoke)
    };
    let gained = heat(&end) - heat(&start);
    let released = chemical(&start) - chemical(&end);
    let (fuel_start, _) = start.fuel_and_smoke(m);
    let (fuel_end, smoke_end) = end.fuel_and_smoke(m);
    println!(
        "{backend}: {:.3e} kg of fuel at the start, {fuel_end:.3e} kg and {smoke_end:.3e} kg \
         of smoke after 0.2 s; the gas gained {gained:.4} J, the fuel burnt releases \
         {released:.4} J ({:+.3} %)",
        fuel_start,
        100.0 * (gained / released - 1.0)
    );
    assert!(
        fuel_end + smoke_end < 0.2 * fuel_start,
        "most of the fuel burnt: {fuel_end:.3e} + {smoke_end:.3e} of {fuel_start:.3e} kg left"
    );
    assert!(
        (gained / released - 1.0).abs() < 0.05,
        "the heat gained, {gained} J, is the heat of combustion of what burnt, {released} J"
    );
}

/// The candle preset without radiation or cooling, so that heat only moves.
fn closed_candle_settings() -> FireSettings {
    FireSettings {
        radiative_absorption: 0.0,
        cooling_rate: 0.0,
        ..FirePreset::Candle.settings()
    }
}

#[test]
fn burnt_fuel_heats_the_gas_by_its_heat_of_combustion() {
    check_burnt_fuel_heats_the_gas(Some(create_app(closed_candle_settings())), "CPU");
}

#[test]
fn burnt_fuel_heats_the_gas_by_its_heat_of_combustion_on_the_gpu() {
    check_burnt_fuel_heats_the_gas(create_gpu_app(closed_candle_settings()), "GPU");
}

/// A gas burner of 1 mg/s in cold air, which does not light: after 0.5 s the volume holds
/// what it released, as vapour and as the smoke it condenses into.
#[test]
fn a_burner_releases_its_rate_in_kilograms_a_second() {
    let settings = FirePreset::Candle.settings();
    let mut app = create_app(settings.clone());
    set_frame_time(&mut app, FRAME);
    let volume = app
        .world_mut()
        .spawn(
            FirePreset::Candle
                .volume()
                .with_boundary(VolumeBoundary::Periodic),
        )
        .id();
    let rate = 1e-6;
    let burner = app
        .world_mut()
        .spawn(FuelSource::burner(Vec3::splat(0.015), rate, 25.0))
        .id();
    let frames = (0.5 / FRAME).round() as u32;
    for _ in 0..frames {
        app.update();
    }
    let stats = app.world().get::<FireStats>(volume).unwrap();
    let held = stats.fuel_mass + stats.smoke_mass;
    let state = app.world().get::<FuelSourceState>(burner).unwrap();
    let simulated = app
        .world()
        .get::<FireClock>(volume)
        .unwrap()
        .simulated_seconds() as f32;
    let expected = rate * simulated;
    println!(
        "a burner of {rate:.1e} kg/s for {simulated:.3} s: the volume holds {:.4e} kg of vapour and \
         {:.4e} kg of smoke, {held:.4e} kg against {expected:.4e} kg ({:+.2} %); the source \
         counts {:.4e} kg released, among {:?} particles",
        stats.fuel_mass,
        stats.smoke_mass,
        100.0 * (held / expected - 1.0),
        state.released(),
        state.box_particles()
    );
    assert!(!state.is_burning(), "cold vapour does not light");
    assert!((state.released() as f32 / expected - 1.0).abs() < 1e-3);
    assert!(
        (held / expected - 1.0).abs() < 0.05,
        "{held} kg held against {expected} kg released"
    );
}

/// `preset` lit on its own fuel in still air ([`fuel_scene`]), after its flame has formed (the
/// candle's 0.6 s, [`similar_time`] for a larger fire): it burns on for `seconds`, never going
/// out, and its heat release over each half second stays within 20 % of its mean, which is its
/// fuel burning. Returns the scene, burning.
fn check_burns_steadily(preset: FirePreset, seconds: f32) -> (App, Entity, Entity) {
    let (mut app, volume, wick) = fuel_scene(preset);
    run(&mut app, volume, wick, similar_time(preset, 0.6));
    let frames = run(&mut app, volume, wick, seconds);
    let per_half_second = (0.5 / FRAME).round() as usize;
    let windows: Vec<f32> = frames
        .chunks(per_half_second)
        .map(|w| mean(w.iter().map(|f| f.heat_release)))
        .collect();
    let overall = mean(windows.iter().copied());
    let (low, high) = windows
        .iter()
        .fold((f32::MAX, f32::MIN), |(l, h), &w| (l.min(w), h.max(w)));
    let full = full_heat(preset);
    // The extents of the flame particles' centres, plus a spacing, as the presets' tests take.
    let height = mean(frames.iter().map(|f| f.flame_height)) + preset.settings().rest_spacing();
    let wick_temperature = mean(frames.iter().map(|f| f.wick));
    let at_wick = mean(frames.iter().map(|f| f.at_wick));
    let least_at_wick = frames.iter().map(|f| f.at_wick).fold(f32::MAX, f32::min);
    println!(
        "{preset:?} on its own fuel in still air, {seconds} s after its flame formed: heat \
         release {overall:.1} W (its fuel burnt in full is {full:.1} W), half-second means from \
         {low:.1} to {high:.1} W, {at_wick:.1} W of it at the wick (the least in a frame \
         {least_at_wick:.1} W); wick at {wick_temperature:.0} °C; flame {:.0} mm tall",
        height * 1e3
    );
    assert!(
        frames.iter().all(|f| f.burning),
        "{preset:?} went out in still air"
    );
    assert!(
        !frames.iter().any(|f| f.went_out),
        "no FuelWentOut was sent"
    );
    assert!(
        low > 0.8 * overall && high < 1.2 * overall,
        "the heat release strays past 20 % of its mean {overall} W: {low} to {high} W"
    );
    (app, volume, wick)
}

/// A candle left alone burns steadily for a second; a breeze of 0.5 m/s for half a second
/// leaves it burning; then a bucket of water thrown over it (a cold zone, a heat source at
/// 15 °C around its flame, soaking the wick for 0.8 s) puts it out with a [`FuelWentOut`], and
/// the wick, cooled with it (its temperature follows the gas round it over half a second),
/// stays out.
#[test]
fn a_candle_burns_steadily_survives_a_breeze_and_water_puts_it_out() {
    let (mut app, volume, wick) = check_burns_steadily(FirePreset::Candle, 1.0);
    app.insert_resource(Wind::blowing(Vec3::X * 0.5));
    let breeze = run(&mut app, volume, wick, 0.5);
    app.insert_resource(Wind::default());
    let calm = run(&mut app, volume, wick, 0.3);
    println!(
        "a breeze of 0.5 m/s for 0.5 s: {}",
        if breeze.iter().chain(&calm).all(|f| f.burning) {
            "it burns on"
        } else {
            "it went out"
        }
    );
    assert!(
        breeze.iter().chain(&calm).all(|f| f.burning),
        "a 0.5 m/s breeze blew the candle out"
    );
    let wick_at = app.world().get::<Transform>(wick).unwrap().translation;
    let water = app
        .world_mut()
        .spawn((
            HeatSource::new(Vec3::new(0.04, 0.08, 0.04)).with_temperature(15.0),
            Transform::from_translation(wick_at + Vec3::Y * 0.03),
        ))
        .id();
    let doused = run(&mut app, volume, wick, 0.8);
    app.world_mut().despawn(water);
    let after = run(&mut app, volume, wick, 0.4);
    let out_at = doused.iter().chain(&after).position(|f| f.went_out);
    println!(
        "water over the candle for 0.8 s: FuelWentOut {} s after it landed; 0.4 s later \
         {:.1} W, wick at {:.0} °C",
        out_at.map_or(f32::NAN, |k| k as f32 * FRAME),
        after.last().unwrap().heat_release,
        after.last().unwrap().wick
    );
    assert!(out_at.is_some(), "the water did not put the candle out");
    assert!(after.iter().all(|f| !f.burning), "the candle relit");
}

/// The mean oxygen mass fraction of a CPU volume's air (its particles all weigh the same).
fn oxygen_share(app: &App, volume: Entity) -> f32 {
    let particles = cpu_particles(app, volume);
    mean(particles.compositions.iter().map(|c| c.oxygen))
}

/// A lit candle under a sealed jar of cold glass (a support-thick slab on every face at room
/// temperature, 32 × 56 × 32 mm of air inside, 57 ml), its wick 16 mm above the floor, for
/// 8 s: it burns the jar's oxygen down and starves, its heat release in the last second under
/// a third of its strongest second's, guttering (out and in again) as it dies, where in open
/// air it burns on (the steady test). Air whose oxygen the flame has spent no longer burns
/// ([`Combustion::can_burn`](bevy_sph_fire::Combustion::can_burn)). With the fuel vapour
/// mixing at `κ/6` the flame burns the hotter and leaner: it went out between 6 and 7 s, at
/// 8.9 % oxygen by mass (12.5 % when the vapour mixed as heat does).
#[test]
fn a_candle_under_a_sealed_jar_starves_as_it_burns_the_jars_oxygen() {
    let settings = FirePreset::Candle.settings();
    let mut app = create_app(settings.clone());
    set_frame_time(&mut app, FRAME);
    let wall = settings.kernel_support();
    let air = Vec3::new(0.032, 0.056, 0.032);
    let size = air + Vec3::splat(2.0 * wall);
    let jar = FireVolume::new(
        size,
        (size / settings.rest_spacing()).element_product() as u32,
    )
    .with_boundary(VolumeBoundary::Periodic);
    let volume = app
        .world_mut()
        .spawn((jar, VolumeFireSettings(settings.clone())))
        .id();
    // Glass at room temperature on every side, a support thick: its faces take the heat away.
    for axis in 0..3 {
        let mut extents = size;
        extents[axis] = wall;
        for side in [-1.0, 1.0] {
            let mut centre = Vec3::ZERO;
            centre[axis] = side * 0.5 * (size[axis] - wall);
            app.world_mut().spawn((
                FireCollider::cuboid(extents).with_temperature(settings.ambient_temperature),
                Transform::from_translation(centre),
            ));
        }
    }
    let wick_at = Vec3::Y * (0.016 - 0.5 * air.y);
    let wick = spawn_lit(app.world_mut(), FirePreset::Candle, wick_at);
    app.update();
    let fresh = oxygen_share(&app, volume);
    let per_second = (1.0 / FRAME).round() as usize;
    let mut seconds = Vec::new();
    for _ in 0..8 {
        let frames = run(&mut app, volume, wick, 1.0);
        seconds.push((
            mean(frames.iter().map(|f| f.heat_release)),
            oxygen_share(&app, volume),
            frames.iter().filter(|f| f.burning).count() as f32 / per_second as f32,
            frames.iter().filter(|f| f.went_out).count(),
            mean(frames.iter().map(|f| f.at_wick)),
        ));
    }
    println!(
        "a candle under a sealed jar of {:.0} ml, {:.1} % oxygen by mass at the start; each \
         second's mean heat release (and at the wick), the oxygen at its end, the share of its \
         frames burning and its FuelWentOut:",
        air.element_product() * 1e6,
        100.0 * fresh
    );
    for (k, (heat, oxygen, burning, went_out, at_wick)) in seconds.iter().enumerate() {
        println!(
            "  {}–{} s: {heat:.1} W ({at_wick:.1} W), {:.1} % oxygen, {:.0} % burning, \
             {went_out} went out",
            k,
            k + 1,
            100.0 * oxygen,
            100.0 * burning
        );
    }
    let last = seconds[seconds.len() - 1];
    let strongest = seconds.iter().map(|s| s.0).fold(0.0, f32::max);
    assert!(
        last.0 < strongest / 3.0,
        "the candle under the jar burns on: {} W in the last second against {strongest} W in \
         its strongest",
        last.0
    );
    assert!(
        last.1 < 0.7 * fresh,
        "the flame starved with most of the jar's oxygen left: {} of {fresh}",
        last.1
    );
    assert!(
        seconds.iter().any(|s| s.3 > 0),
        "the starving candle never counted as out"
    );
}

/// How cleanly the candle burns: the candle lit on its wick in still air for four seconds,
/// every 0.3 s its heat release against its wick's (its combustion efficiency), the smoke and
/// the unburnt vapour in its box and its wick's temperature; then where the smoke is, in
/// 10 mm bands of height round the wick. One run (46 s here): 87 to 108 % of the wick's heat
/// from 0.6 to 3.9 s (each a mean over 0.3 s, so the vapour a step left burns in the next
/// mean), the smoke from 0.7 to 4.9 × 10⁻⁸ kg, and at 3.9 s most of it soot glowing in the
/// flame (1,020 to 1,270 °C, 2 to 3 mm from the axis, up to 30 mm above the wick), 0.024 of
/// its fractions above 40 mm. With the fuel vapour and the smoke mixing as heat does (before
/// `Combustion::fuel_lewis_number`), 76 to 97 %, up to 8.6 × 10⁻⁸ kg, and 0.28 of the
/// fractions above 40 mm, in a cool sheath (160 to 220 °C, 9 to 11 mm out): vapour that had
/// spread out of the flame's base unburnt, and had condensed, and soot spread out of its
/// core, which the candle room's light drew as a glowing column.
#[test]
#[ignore = "a report: about a minute"]
fn the_burning_candles_smoke_and_efficiency() {
    let preset = FirePreset::Candle;
    let (mut app, volume, wick) = fuel_scene(preset);
    let full = full_heat(preset);
    for k in 1..=13 {
        let frames = run(&mut app, volume, wick, 0.3);
        let f = frames[frames.len() - 1];
        let heat = mean(frames.iter().map(|f| f.heat_release));
        let stats = app.world().get::<FireStats>(volume).unwrap();
        println!(
            "{:.1} s: {heat:.1} W over the last 0.3 s, {:.0} % of the wick's {full:.1} W; smoke \
             {:.2e} kg, vapour {:.2e} kg; wick {:.0} °C",
            0.3 * k as f32,
            100.0 * heat / full,
            f.smoke,
            stats.fuel_mass,
            f.wick
        );
    }
    let particles = cpu_particles(&app, volume);
    let at = app
        .world()
        .get::<GlobalTransform>(wick)
        .unwrap()
        .translation();
    // (smoke, smoke × temperature, smoke × distance from the axis) in 10 mm bands from 10 mm
    // below the wick.
    let mut bands = [[0.0_f32; 3]; 8];
    for ((x, c), t) in particles
        .positions
        .iter()
        .zip(&particles.compositions)
        .zip(&particles.temperatures)
    {
        let d = *x - at;
        let band = ((d.y + 0.01) / 0.01).floor().clamp(0.0, 7.0) as usize;
        let axis = Vec2::new(d.x, d.z).length();
        for (sum, value) in bands[band].iter_mut().zip([1.0, *t, axis]) {
            *sum += c.smoke * value;
        }
    }
    for (k, [smoke, heat, axis]) in bands.iter().enumerate() {
        if *smoke > 0.0 {
            println!(
                "  {:>3} to {:>3} mm above the wick: smoke fractions summing to {smoke:.3}, at \
                 {:.0} °C, {:.1} mm from the axis",
                10 * k as i32 - 10,
                10 * k as i32,
                heat / smoke,
                1e3 * axis / smoke
            );
        }
    }
}

#[test]
#[ignore = "a minute of simulated time: about 10 minutes on two cores"]
fn a_candle_left_alone_in_still_air_burns_a_minute_steadily() {
    let _burning = check_burns_steadily(FirePreset::Candle, 60.0);
}

/// A lit candle, then a gust of `speed` m/s across it for half a second, then still air: the
/// frames before the gust (after the flame formed), during it, and for `after` seconds after.
fn blow_at_candle(speed: f32, after: f32) -> (App, Entity, Entity, [Vec<Frame>; 3]) {
    let (mut app, volume, wick) = fuel_scene(FirePreset::Candle);
    run(&mut app, volume, wick, 0.6);
    let before = run(&mut app, volume, wick, 0.3);
    app.insert_resource(Wind::blowing(Vec3::X * speed));
    let during = run(&mut app, volume, wick, 0.5);
    app.insert_resource(Wind::default());
    let after = run(&mut app, volume, wick, after);
    (app, volume, wick, [before, during, after])
}

/// Where the smoke is: its mass-weighted height above the wick, m.
fn smoke_height(app: &App, volume: Entity, wick: Entity) -> f32 {
    let particles = cpu_particles(app, volume);
    let wick_y = app
        .world()
        .get::<GlobalTransform>(wick)
        .unwrap()
        .translation()
        .y;
    let (weighted, total) = particles
        .positions
        .iter()
        .zip(&particles.compositions)
        .fold((0.0, 0.0), |(w, t), (x, c)| {
            (w + c.smoke * (x.y - wick_y), t + c.smoke)
        });
    weighted / total
}

/// Gusts of `speeds` m/s (rising, the last past the threshold) for half a second at a lit
/// candle: the weakest of several leaves it burning; past a threshold it goes out within the gust (with a
/// [`FuelWentOut`]) and stays out, and its wick, cooling, gives off smoke that rises. The
/// candle the last gust blew out stays out for 0.6 s; then a match held to its wick for half a
/// second (a small, short-lived heat source) lights it again (with a [`FuelIgnited`]), and it
/// burns on.
fn check_gusts(speeds: &[f32]) {
    let mut outcomes = Vec::new();
    for (k, &speed) in speeds.iter().enumerate() {
        let last = k + 1 == speeds.len();
        let (mut app, volume, wick, [before, during, after]) =
            blow_at_candle(speed, if last { 0.6 } else { 0.5 });
        let out_at = during
            .iter()
            .chain(&after)
            .position(|f| !f.burning)
            .map(|k| k as f32 * FRAME);
        let stays_out = out_at.is_some() && !after.iter().skip(15).any(|f| f.burning);
        let clean = mean(before.iter().map(|f| f.smoke));
        let smoky = after.iter().map(|f| f.smoke).fold(0.0, f32::max);
        let went_out = during.iter().chain(&after).filter(|f| f.went_out).count();
        println!(
            "a gust of {speed} m/s for 0.5 s: {}; FuelWentOut sent {went_out} times; smoke after \
             it up to {:.1} times the burning candle's ({smoky:.2e} against {clean:.2e} kg), \
             {:.1} mm above the wick",
            match (out_at, stays_out) {
                (Some(t), true) => format!("out {t:.2} s after the gust began, and stays out"),
                (Some(t), false) => format!("guttered at {t:.2} s and relit"),
                (None, _) => "still burning".to_string(),
            },
            smoky / clean,
            1e3 * smoke_height(&app, volume, wick),
        );
        outcomes.push((speed, stays_out, smoky / clean, went_out));
        if last {
            relight_with_a_match(&mut app, volume, wick);
        }
    }
    let threshold = outcomes.iter().find(|o| o.1).map(|o| o.0);
    println!(
        "blown out from {threshold:?} m/s; a hydrocarbon flame burns into still mixture at \
         about 0.4 m/s (its laminar burning velocity), so air faster than that carries it off \
         the wick"
    );
    let (first, last) = (outcomes[0], outcomes[outcomes.len() - 1]);
    if outcomes.len() > 1 {
        assert!(!first.1, "a {} m/s breeze blew the candle out", first.0);
    }
    assert!(last.1, "a {} m/s gust left the candle burning", last.0);
    for &(speed, out, smoke, went_out) in &outcomes {
        if out {
            assert_eq!(went_out, 1, "blown out at {speed} m/s: FuelWentOut once");
            assert!(
                smoke > 3.0,
                "blown out at {speed} m/s it smokes {smoke} times as much"
            );
        }
    }
}

#[test]
fn a_gust_of_two_metres_a_second_blows_the_candle_out_it_smokes_and_a_match_relights_it() {
    check_gusts(&[2.0]);
}

#[test]
#[ignore = "five gusts: about four minutes on two cores"]
fn gusts_from_half_a_metre_to_two_metres_a_second_find_the_candles_blow_out_speed() {
    check_gusts(&[0.5, 0.75, 1.0, 1.5, 2.0]);
}

/// Holds a match to the blown-out wick for half a second and checks that the candle burns on.
fn relight_with_a_match(app: &mut App, volume: Entity, wick: Entity) {
    let wick_at = app.world().get::<Transform>(wick).unwrap().translation;
    let r#match = app
        .world_mut()
        .spawn((match_flame(), Transform::from_translation(wick_at)))
        .id();
    let held = run(app, volume, wick, MATCH_TIME);
    app.world_mut().despawn(r#match);
    let later = run(app, volume, wick, 0.5);
    let lit_at = held.iter().chain(&later).position(|f| f.ignited);
    // Each frame's figure is one step's burning, which flickers: the half second's mean.
    let relit = mean(later.iter().map(|f| f.heat_release));
    println!(
        "a match held 0.5 s to the wick, out for 0.6 s: {}; over the half second after it, {:.1} W",
        lit_at.map_or("not lit".to_string(), |k| format!(
            "FuelIgnited {:.2} s after it was struck",
            k as f32 * FRAME
        )),
        relit
    );
    assert!(lit_at.is_some(), "the match did not light the wick");
    assert!(
        later.iter().all(|f| f.burning),
        "the relit candle went out again"
    );
    assert!(relit > 40.0, "the relit candle burns at {relit} W");
}

/// A candle whose flame has formed (0.6 s after it was lit), then a sheet of paper (a 10 mm
/// flammable box, 0.1 mg of fuel burning at up to 1 mg/s) held 14 mm above its wick, in its
/// plume, and another beside it and below it, out of the plume: the one in the plume catches
/// ([`FuelIgnited`]) within the time printed, burns its load and burns out
/// ([`FlammableBurntOut`]); the one beside the candle never catches.
#[test]
fn paper_in_a_candles_plume_catches_and_burns_out_and_paper_beside_it_does_not() {
    let (mut app, volume, wick) = fuel_scene(FirePreset::Candle);
    // The flame forms first: what catches the paper is the candle's own flame, not the
    // lighting's.
    run(&mut app, volume, wick, 0.6);
    check_paper_in_the_plume(app, volume, wick, FirePreset::Candle);
}

/// The torch on its own head ([`FirePreset::fuel_source`], the candle's wick five times the
/// size) burns steadily for a second after its flame has formed, and lights paper held in its
/// plume, the candle's test five times the size ([`check_paper_in_the_plume`]).
#[test]
fn a_torch_burns_steadily_on_its_own_head_and_lights_paper_in_its_plume() {
    let (app, volume, head) = check_burns_steadily(FirePreset::Torch, 1.0);
    check_paper_in_the_plume(app, volume, head, FirePreset::Torch);
}

/// Paper by `preset`'s burning fuel source `wick`, whose flame has formed: the candle's sheet
/// ([`paper_in_a_candles_plume_catches_and_burns_out_and_paper_beside_it_does_not`]) scaled to
/// the preset by Froude similarity, its size and places with the fire's width, its load as its
/// volume, its surface as `Wick::froude_scaled` and the time it is watched for (2.1 s on the
/// candle) as `√D`. The sheet above the wick catches and burns out; the one beside it never
/// catches.
fn check_paper_in_the_plume(mut app: App, volume: Entity, wick: Entity, preset: FirePreset) {
    let scale = preset.scale();
    let wick_at = app.world().get::<Transform>(wick).unwrap().translation;
    let load = 1e-7 * scale.powi(3);
    let mut paper = Flammable::paper(load, 1e-6);
    paper.surface = paper.surface.froude_scaled(scale);
    let mut spawn_paper = |offset: Vec3| {
        app.world_mut()
            .spawn((
                FireCollider::cuboid(Vec3::splat(0.01 * scale)),
                paper,
                Transform::from_translation(wick_at + offset * scale),
            ))
            .id()
    };
    let above = spawn_paper(Vec3::Y * 0.014);
    let beside = spawn_paper(Vec3::new(0.017, -0.008, 0.0));
    let mut caught = None;
    let mut burnt_out = None;
    let mut beside_caught = false;
    let frames = (similar_time(preset, 2.1) / FRAME).round() as u32;
    for k in 0..frames {
        app.update();
        let t = (k + 1) as f32 * FRAME;
        if sent::<FuelIgnited>(&app, |m| m.source == above) {
            caught.get_or_insert(t);
        }
        if sent::<FlammableBurntOut>(&app, |m| m.entity == above) {
            burnt_out.get_or_insert(t);
        }
        beside_caught |= sent::<FuelIgnited>(&app, |m| m.source == beside);
    }
    let remaining = |e: Entity| {
        let world = app.world();
        world
            .get::<FlammableState>(e)
            .unwrap()
            .remaining(world.get::<Flammable>(e).unwrap())
    };
    let beside_state = app.world().get::<FuelSourceState>(beside).unwrap();
    println!(
        "{preset:?}: paper held {:.0} mm above it: caught {caught:?} s after it was put there, \
         burnt out at {burnt_out:?} s, {:.2e} kg left; paper beside it: {}, its surface at \
         {:.0} °C, {:.2e} kg left; the fire burns: {}",
        14.0 * scale,
        remaining(above),
        if beside_caught {
            "caught"
        } else {
            "never caught"
        },
        beside_state.wick_temperature().unwrap_or(f32::NAN),
        remaining(beside),
        frame(&app, volume, wick).burning
    );
    assert!(caught.is_some(), "the paper in the plume never caught");
    assert!(
        burnt_out.is_some(),
        "the paper in the plume never burnt out"
    );
    assert_eq!(remaining(above), 0.0);
    assert!(!beside_caught, "the paper beside the fire caught");
    assert_eq!(remaining(beside), load);
}

/// A lit candle wick in the candle preset's whole volume with boxes of three sizes, 0.5 s
/// after 0.7 s: the flame's height and width (the extents of its flame particles' centres),
/// its heat release and hottest gas. The figures of [`Wick::CANDLE_BOX`]'s docs.
#[test]
#[ignore = "a report: about a minute"]
fn the_wick_box_sets_the_flames_shape() {
    for size in [
        Vec3::splat(0.012),
        Vec3::new(0.006, 0.010, 0.006),
        Vec3::new(0.004, 0.008, 0.004),
    ] {
        let mut app = create_app(FirePreset::Candle.settings());
        set_frame_time(&mut app, FRAME);
        let preset = FirePreset::Candle;
        let (wick_at, _) = preset.heat_source();
        let volume = app.world_mut().spawn(preset.volume()).id();
        let wick = app
            .world_mut()
            .spawn((
                FuelSource::candle_wick(size),
                FuelSourceState::lit(),
                Transform::from_translation(wick_at),
            ))
            .id();
        run(&mut app, volume, wick, 0.7);
        let mut h = Vec::new();
        let mut w = Vec::new();
        let mut q = Vec::new();
        let mut top = Vec::new();
        for _ in 0..30 {
            app.update();
            let s = *app.world().get::<FireStats>(volume).unwrap();
            h.push(s.size().y);
            w.push(s.size().x);
            q.push(s.heat_release_rate);
            top.push(s.max_temperature);
        }
        let st = app.world().get::<FuelSourceState>(wick).unwrap();
        println!(
            "wick {size}: flame {:.1} mm tall, {:.1} mm wide, {:.1} W, max T {:.0}, burning {}",
            mean(h) * 1e3,
            mean(w) * 1e3,
            mean(q),
            mean(top),
            st.is_burning()
        );
    }
}
