//! Air that moves: a wind given as the air's velocity moves a volume's air at that speed,
//! whatever its drag; a volume carried through still air leaves its air behind, so a carried
//! torch's flame trails and stands again when the torch stops (both backends); and air that
//! leaves through an open face comes back with none of the heat it carried.
//!
//! `cargo test --test integration air -- --nocapture` prints the figures.

use crate::common::{
    Scene, create_app, create_gpu_app, mean, read_particles, scene_in, set_frame_time,
};
use bevy::prelude::*;
use bevy_sph_fire::prelude::*;
use bevy_sph_fire::sim::equations;
use bevy_sph_fire::{FireResolution, TimeStepControl};

pub(crate) const FRAME: f32 = 1.0 / 60.0;

/// `preset`'s fire in a box with `boundary`'s faces, in `app` at 60 frames a second.
pub(crate) fn preset_scene(app: App, preset: FirePreset, boundary: VolumeBoundary) -> Scene {
    described_scene(app, &preset.description(), boundary)
}

/// The described fire in a box with `boundary`'s faces, in `app` at 60 frames a second.
fn described_scene(mut app: App, fire: &FireDescription, boundary: VolumeBoundary) -> Scene {
    set_frame_time(&mut app, FRAME);
    let volume = FireVolume {
        boundary,
        ..fire.volume()
    };
    let mut scene = scene_in(
        app,
        volume,
        fire.heat_source_position(),
        fire.heat_source_size,
    );
    let settings = fire.settings().expect("a valid description");
    scene
        .app
        .world_mut()
        .entity_mut(scene.volume)
        .insert(VolumeFireSettings(settings));
    scene
}

/// The torch preset's air alone (no heat source), at two particles across its heat source (a
/// fifth of the preset's cost: there is no flame to resolve), in a box with `boundary`'s
/// faces, with its drag times `drag_factor`, in a wind of `wind` m/s along x and a wind zone
/// around the whole volume whose air moves at `zone` m/s along x on top: the mean velocity of
/// its air after `seconds`.
fn air_in_wind(
    mut app: App,
    boundary: VolumeBoundary,
    [wind, zone, drag_factor]: [f32; 3],
    seconds: f32,
) -> Vec3 {
    set_frame_time(&mut app, FRAME);
    let torch = FirePreset::Torch
        .description()
        .with_resolution(FireResolution::AcrossHeatSource(2.0));
    let mut settings = torch.settings().unwrap();
    settings.air_drag *= drag_factor;
    let volume = app
        .world_mut()
        .spawn((
            torch.volume().with_boundary(boundary),
            VolumeFireSettings(settings),
        ))
        .id();
    app.insert_resource(Wind::blowing(Vec3::X * wind));
    app.world_mut().spawn(WindZone::blowing(
        ZoneShape::Box(2.0 * torch.volume_size()),
        Vec3::X,
        zone,
    ));
    for _ in 0..(seconds / FRAME) as u32 {
        app.update();
    }
    let readback = read_particles(&mut app, volume, 1);
    readback
        .particles
        .iter()
        .map(|p| p.velocity())
        .sum::<Vec3>()
        / readback.particles.len() as f32
}

/// In a periodic box the drag moves the air to the wind's speed, in five of its relaxation
/// times; in an open one the drag acts only in the sponge along the faces, and the air that
/// comes in upwind at the wind's speed carries the rest along, in three crossings of the box at
/// the wind's speed (1.5 s at 0.5 m/s), and at least half a second.
fn check_wind_speed(
    backend: &str,
    cases: &[(VolumeBoundary, [f32; 3])],
    make_app: impl Fn() -> Option<App>,
) {
    let drag = FirePreset::Torch.settings().air_drag;
    // Half a metre a second in all: the wind's, at two drags, and the wind's and a zone's
    // together.
    for &(boundary, [wind, zone, factor]) in cases {
        let seconds = match boundary {
            VolumeBoundary::Periodic => 5.0 / (drag * factor),
            _ => (1.5 * 0.5 / (wind + zone)).max(0.5),
        };
        let Some(app) = make_app() else {
            return;
        };
        let air = air_in_wind(app, boundary, [wind, zone, factor], seconds);
        let speed = wind + zone;
        println!(
            "{backend}, {boundary:?}: drag {:.2}/s, after {seconds:.2} s the air moves at \
             {air:.3} m/s in a {wind} m/s wind and a {zone} m/s zone",
            drag * factor
        );
        assert!(
            (air.x - speed).abs() < 0.03 * speed,
            "{backend}, {boundary:?}: {air} at drag {}",
            drag * factor
        );
        assert!(
            air.y.abs() < 0.03 * speed && air.z.abs() < 0.03 * speed,
            "{air}"
        );
    }
}

#[test]
fn wind_and_zones_of_half_a_metre_a_second_move_the_air_at_that_speed_whatever_the_drag_on_the_cpu()
{
    use VolumeBoundary::{Open, Periodic};
    let cases = [
        (Periodic, [0.5, 0.0, 1.0]),
        (Periodic, [0.5, 0.0, 0.5]),
        (Open, [0.5, 0.0, 1.0]),
        (Open, [0.2, 0.3, 1.0]),
    ];
    check_wind_speed("cpu", &cases, || Some(create_app(FireSettings::default())));
}

#[test]
fn wind_and_zones_of_half_a_metre_a_second_move_the_air_at_that_speed_whatever_the_drag_on_the_gpu()
{
    // The two mechanisms, the drag and the inflow (the CPU test takes every case).
    use VolumeBoundary::{Open, Periodic};
    let cases = [(Periodic, [0.5, 0.0, 0.5]), (Open, [0.2, 0.3, 1.0])];
    check_wind_speed("gpu", &cases, || create_gpu_app(FireSettings::default()));
}

/// A wind of 8 m/s, faster than the torch preset's 6.7 m/s speed limit: the limit is on the
/// speed through the air, so the open box's air moves at the wind's speed, not the limit's.
fn check_wind_faster_than_the_speed_limit(backend: &str, make_app: impl Fn() -> Option<App>) {
    let limit = FirePreset::Torch.settings().max_speed();
    assert!(limit < 8.0, "the torch's speed limit is {limit} m/s");
    check_wind_speed(
        backend,
        &[(VolumeBoundary::Open, [8.0, 0.0, 1.0])],
        make_app,
    );
}

#[test]
fn a_wind_faster_than_the_speed_limit_moves_the_air_at_the_winds_speed_on_the_cpu() {
    check_wind_faster_than_the_speed_limit("cpu", || Some(create_app(FireSettings::default())));
}

#[test]
fn a_wind_faster_than_the_speed_limit_moves_the_air_at_the_winds_speed_on_the_gpu() {
    check_wind_faster_than_the_speed_limit("gpu", || create_gpu_app(FireSettings::default()));
}

/// Each frame's step as a share of the solver step (the step of still air), and the closing
/// speed the volume's stats measured, over `seconds` of `scene` at 60 frames a second.
fn step_shares(scene: &mut Scene, seconds: f32) -> Vec<(f32, f32)> {
    let settings = scene
        .app
        .world()
        .get::<VolumeFireSettings>(scene.volume)
        .unwrap()
        .0
        .clone();
    (0..(seconds / FRAME).round() as u32)
        .map(|_| {
            let before = scene
                .app
                .world()
                .get::<FireClock>(scene.volume)
                .unwrap()
                .simulated_seconds();
            scene.app.update();
            let clock = scene.app.world().get::<FireClock>(scene.volume).unwrap();
            let advanced = clock.simulated_seconds() - before;
            let frame = scene.app.world().resource::<Time>().delta_secs() as f64;
            assert!(
                (advanced - frame).abs() < 1e-6,
                "every frame simulates its own time ({advanced} s of {frame} s)"
            );
            (
                clock.step_length() / settings.solver_step(),
                scene.stats().max_closing_speed,
            )
        })
        .collect()
}

/// The candle preset's flame at two particles across its wick (a fifth of the cost) in its
/// open box, then a wind of 2 m/s switched on: the fresh air that comes in upwind runs into the
/// box's still air at about the wind's speed, so the step follows it down (`c / (c + 1.5 w)`,
/// about half for the candle's 3 m/s sound speed), and lengthens again once the box's air moves
/// with the wind. Every frame still simulates its own time.
fn check_step_follows_the_flow(backend: &str, app: Option<App>) {
    let Some(app) = app else {
        return;
    };
    let candle = FirePreset::Candle
        .description()
        .with_resolution(FireResolution::AcrossHeatSource(2.0));
    let mut scene = described_scene(app, &candle, VolumeBoundary::Open);
    let sound = candle.settings().unwrap().pressure_stiffness.sqrt();
    // The front crosses the 48 mm box in about 25 ms; the box's air moves with the wind
    // about 0.1 s later.
    let still = step_shares(&mut scene, 0.35);
    scene.app.insert_resource(Wind::blowing(2.0 * Vec3::X));
    let front = step_shares(&mut scene, 0.1);
    let after = step_shares(&mut scene, 0.3);
    let summary = |phase: &[(f32, f32)]| {
        let shares = phase.iter().map(|(share, _)| *share);
        let closing = phase.iter().map(|(_, w)| *w).fold(0.0f32, f32::max);
        let least = shares.clone().fold(f32::INFINITY, f32::min);
        (mean(shares), least, closing)
    };
    let (still, front, after) = (
        summary(&still[10..]),
        summary(&front),
        summary(&after[15..]),
    );
    for (phase, (share, least, closing)) in [
        ("still air", still),
        ("the wind's front", front),
        ("in the wind", after),
    ] {
        println!(
            "{backend}, candle preset at 2 across, {phase}: steps {share:.3} of still air's on average, \
             {least:.3} at the shortest; neighbours closed at up to {closing:.2} m/s (sound \
             {sound:.2} m/s)"
        );
    }
    assert!(
        front.1 < 0.75 && front.1 < still.1 - 0.1,
        "{backend}: the front shortens the step ({front:?} against {still:?})"
    );
    assert!(
        after.0 > front.1 + 0.1,
        "{backend}: the step lengthens again ({after:?} after {front:?})"
    );
}

#[test]
fn the_step_shortens_where_air_runs_into_air_and_lengthens_again_on_the_cpu() {
    check_step_follows_the_flow("cpu", Some(create_app(FireSettings::default())));
}

#[test]
fn the_step_shortens_where_air_runs_into_air_and_lengthens_again_on_the_gpu() {
    check_step_follows_the_flow("gpu", create_gpu_app(FireSettings::default()));
}

/// How a torch is carried in [`carried_torch`].
#[derive(Clone, Copy)]
struct Carried {
    /// Its walking speed, m/s.
    speed: f32,
    /// How long it takes to reach that speed from rest, and to stop again, s (0: at once).
    setting_off: f32,
    /// Whether it burns on its own head ([`FirePreset::fuel_source`], lit as the scene
    /// starts) rather than on the preset's heat source.
    on_fuel: bool,
}

/// The torch preset's flame carried along +x as `carried` says for 1.5 s after 1.5 s at rest
/// (its flame forms in about a second), then brought to a stop and held still for 1.5 s: its
/// mean lean against the direction of travel (degrees from upright, positive when it trails)
/// at rest, carried and at rest again, each over the phase's last 0.75 s.
fn carried_torch(app: App, carried: Carried) -> (f32, f32, f32) {
    let Scene {
        mut app,
        volume,
        source,
        ..
    } = preset_scene(app, FirePreset::Torch, VolumeBoundary::Periodic);
    if carried.on_fuel {
        app.world_mut()
            .entity_mut(source)
            .remove::<HeatSource>()
            .insert((
                FirePreset::Torch.fuel_source().unwrap(),
                FuelSourceState::lit(),
            ));
    }
    // The heat source is carried with the volume.
    app.world_mut().entity_mut(volume).add_child(source);
    // The share of its speed the torch has reached `t` seconds after it sets off.
    let reached = |t: f32| {
        if carried.setting_off > 0.0 {
            (t / carried.setting_off).min(1.0)
        } else {
            1.0
        }
    };
    // The flame's lean each frame, `None` while it is out, with the torch at `speed(t)` m/s
    // `t` seconds into the phase.
    let lean = |app: &mut App, frames: u32, speed: &dyn Fn(f32) -> f32| -> Vec<Option<f32>> {
        (0..frames)
            .map(|k| {
                app.world_mut()
                    .get_mut::<Transform>(volume)
                    .unwrap()
                    .translation
                    .x += speed((k + 1) as f32 * FRAME) * FRAME;
                app.update();
                let stats = *app.world().get::<FireStats>(volume).unwrap();
                let at = app
                    .world()
                    .get::<GlobalTransform>(source)
                    .unwrap()
                    .translation();
                let d = stats.centroid - at;
                stats.is_lit().then(|| (-d.x).atan2(d.y).to_degrees())
            })
            .collect()
    };
    let settled = lean(&mut app, 90, &|_| 0.0);
    let walking = lean(&mut app, 90, &|t| carried.speed * reached(t));
    let stopped = lean(&mut app, 90, &|t| carried.speed * (1.0 - reached(t)));
    if let Some(head) = app.world().get::<FuelSourceState>(source) {
        assert!(head.is_burning(), "the torch's head burns at the end");
    }
    let last_part = |phase: &str, v: &[Option<f32>]| {
        let out = v.iter().filter(|lean| lean.is_none()).count();
        println!("{phase}: out in {out} of {} frames", v.len());
        assert_eq!(out, 0, "{phase}: the torch stays lit");
        mean(v[v.len() - 45..].iter().flatten().copied())
    };
    (
        last_part("settled", &settled[45..]),
        last_part("carried", &walking),
        last_part("stopped", &stopped),
    )
}

/// On the GPU only: on the CPU the same carrying is tested on the torch's own fuel (below),
/// where it must also stay lit, and a second CPU run of this one cost the suite 34 s.
#[test]
fn a_torch_carried_at_walking_pace_trails_its_flame_and_stands_again_when_it_stops_on_the_gpu() {
    let Some(app) = create_gpu_app(FireSettings::default()) else {
        return;
    };
    let (settled, carried, stopped) = carried_torch(
        app,
        Carried {
            speed: 1.4,
            setting_off: 0.0,
            on_fuel: false,
        },
    );
    println!(
        "gpu: the torch leans {settled:.1}° at rest, trails {carried:.1}° carried at \
         1.4 m/s, {stopped:.1}° stopped again"
    );
    assert!(settled.abs() < 5.0, "gpu: upright at rest, {settled}°");
    assert!(carried > 20.0, "gpu: trails, {carried}°");
    assert!(stopped.abs() < 8.0, "gpu: stands again, {stopped}°");
}

/// The torch on its own head carried as a walker sets off and stops, at 2 m/s² (1.4 m/s
/// reached in 0.7 s): it burns on throughout and trails its flame. Swung from rest to
/// 1.4 m/s in one frame (84 m/s²), it is blown out, as a hard gust blows out a candle: its
/// flame was gone in 54 of the walk's 90 frames, and its head cooled below its ignition
/// temperature.
#[test]
fn a_torch_on_its_own_fuel_carried_as_a_walker_sets_off_stays_lit_and_trails_its_flame() {
    let (settled, carried, stopped) = carried_torch(
        create_app(FireSettings::default()),
        Carried {
            speed: 1.4,
            setting_off: 0.7,
            on_fuel: true,
        },
    );
    println!(
        "the torch on its own head leans {settled:.1}° at rest, trails {carried:.1}° carried at \
         1.4 m/s (reached in 0.7 s), {stopped:.1}° stopped again"
    );
    assert!(settled.abs() < 5.0, "upright at rest, {settled}°");
    assert!(carried > 20.0, "trails, {carried}°");
    assert!(stopped.abs() < 8.0, "stands again, {stopped}°");
}

/// What the air crossing the top face of a box open on `boundary`'s faces carries round:
/// the torch preset burns in still air for 1.5 s, then over 0.5 s every particle that went out
/// through the top in a frame (from the top fifth of the box to the bottom fifth) is
/// followed: the mean of its upward speed and temperature rise over ambient in the step
/// before, and in the step it is back in at the bottom.
fn carried_round(boundary: VolumeBoundary) -> ([f32; 2], [f32; 2], usize) {
    let preset = FirePreset::Torch;
    let size = preset.volume_size();
    let ambient = preset.settings().ambient_temperature;
    let mut scene = preset_scene(create_app(FireSettings::default()), preset, boundary);
    for _ in 0..90 {
        scene.app.update();
    }
    // From here one step a frame, so that the air is seen in the step it comes back in: the
    // fixed step, which the flow cannot split in two.
    let step = preset.settings().time_step;
    set_frame_time(&mut scene.app, step);
    scene
        .app
        .world_mut()
        .get_mut::<VolumeFireSettings>(scene.volume)
        .unwrap()
        .time_step_control = TimeStepControl::Fixed;
    let particles = |scene: &Scene| scene.simulation().solver().particles().clone();
    let (mut before, mut after) = (Vec::new(), Vec::new());
    for _ in 0..(0.5 / step) as u32 {
        let last = particles(&scene);
        scene.app.update();
        let now = particles(&scene);
        for i in 0..now.positions.len() {
            if last.positions[i].y > 0.3 * size.y && now.positions[i].y < -0.3 * size.y {
                before.push((last.velocities[i].y, last.temperatures[i] - ambient));
                after.push((now.velocities[i].y, now.temperatures[i] - ambient));
            }
        }
    }
    let means = |v: &[(f32, f32)]| {
        [
            mean(v.iter().map(|(u, _)| *u)),
            mean(v.iter().map(|(_, t)| *t)),
        ]
    };
    (means(&before), means(&after), before.len())
}

#[test]
fn air_that_leaves_through_an_open_top_comes_back_with_none_of_its_heat_or_momentum() {
    let (out_periodic, in_periodic, n_periodic) = carried_round(VolumeBoundary::Periodic);
    let (out_open, in_open, n_open) = carried_round(VolumeBoundary::Open);
    for (name, out, back, n) in [
        ("periodic", out_periodic, in_periodic, n_periodic),
        ("open", out_open, in_open, n_open),
    ] {
        println!(
            "{name}: {n} particles left through the top in 0.5 s, rising at {:.3} m/s and \
             {:.1} °C over ambient; back in at the bottom, {:.3} m/s and \
             {:.3} °C",
            out[0], out[1], back[0], back[1]
        );
    }
    // A periodic box gives the plume's heat and momentum back under the flame; an open one
    // gives back room air, at rest in still air.
    assert!(in_periodic[1] > 0.7 * out_periodic[1], "{in_periodic:?}");
    assert!(in_periodic[0] > 0.7 * out_periodic[0], "{in_periodic:?}");
    assert!(
        in_open[1] < 0.05 * out_open[1],
        "{in_open:?} of {out_open:?}"
    );
    assert!(
        in_open[0].abs() < 0.05 * out_open[0],
        "{in_open:?} of {out_open:?}"
    );
}

/// One fire's air, as issue "Air that behaves like air" asks it measured: over the flame
/// particles of every frame of a second, the share whose speed through the air is within 2 %
/// of the speed limit, and the 95th percentile Mach number `|u| / √k` and that relative to the
/// wind, `|u − U| / √k`; over every particle of every frame, the mean and the 99th percentile
/// of the density error `|ρ/ρ₀(T) − 1|` (the rest density of the particle's temperature where
/// the gas expands); the flame's mean height and width; its mean tilt (degrees downwind of
/// upright), seen from the heat source's centre and from the middle of its floor, the last four
/// NaN if the flame was out throughout; and the mean step as a share of still air's (the
/// solver step), which the flow shortens ([`TimeStepControl::FollowFlow`]).
#[derive(Debug, Default)]
struct AirFigures {
    clamp_share: f32,
    mach_95: f32,
    relative_mach_95: f32,
    density_error: f32,
    density_error_99: f32,
    height: f32,
    width: f32,
    tilt: f32,
    base_tilt: f32,
    step_share: f32,
}

/// The reports' warm-up and measuring window, s: a second after two.
const REPORT_SPAN: [f32; 2] = [2.0, 1.0];

/// A fire to measure: its settings (the world's), and a function that makes its scene.
struct MeasuredFire {
    name: &'static str,
    settings: FireSettings,
    scene: Box<dyn Fn(App) -> Scene>,
}

impl MeasuredFire {
    /// The candle room's fire, among the room's solids, the window shut.
    fn candle_room() -> Self {
        Self {
            name: "candle room",
            settings: crate::candle::candle_fire::candle_settings(),
            scene: Box::new(|mut app| {
                use crate::candle::candle_fire::{WICK, spawn_candle_fire, spawn_room_colliders};
                set_frame_time(&mut app, FRAME);
                let volume = spawn_candle_fire(app.world_mut()).volume;
                spawn_room_colliders(app.world_mut());
                Scene {
                    app,
                    volume,
                    source: Entity::PLACEHOLDER,
                    wick: WICK,
                }
            }),
        }
    }

    /// `preset`'s fire in its box open on every face, named `name`.
    fn open_preset(name: &'static str, preset: FirePreset) -> Self {
        Self {
            name,
            settings: preset.settings(),
            scene: Box::new(move |app| preset_scene(app, preset, VolumeBoundary::Open)),
        }
    }
}

/// `fire` in a wind of `wind` m/s along x, measured over `window` seconds after `warm_up`.
fn measure_air(fire: &MeasuredFire, wind: f32, [warm_up, window]: [f32; 2]) -> AirFigures {
    let settings = &fire.settings;
    let mut scene = (fire.scene)(create_app(settings.clone()));
    scene.app.insert_resource(Wind::blowing(Vec3::X * wind));
    for _ in 0..(warm_up / FRAME).round() as u32 {
        scene.app.update();
    }
    let (limit, sound) = (settings.max_speed(), settings.pressure_stiffness.sqrt());
    let (mut clamped, mut machs, mut relative_machs, mut errors) =
        (0usize, Vec::new(), Vec::new(), Vec::new());
    let mut figures = AirFigures::default();
    let (mut heights, mut widths) = (Vec::new(), Vec::new());
    let (mut tilts, mut base_tilts, mut steps) = (Vec::new(), Vec::new(), Vec::new());
    // The middle of the heat source's floor, where a pool fire's flame stands on its fuel.
    let base = scene
        .app
        .world()
        .get::<HeatSource>(scene.source)
        .map_or(scene.wick, |source| {
            scene.wick - 0.5 * source.size.y * Vec3::Y
        });
    for _ in 0..(window / FRAME).round() as u32 {
        scene.app.update();
        let clock = scene.app.world().get::<FireClock>(scene.volume).unwrap();
        steps.push(clock.step_length() / settings.solver_step());
        let p = scene.simulation().solver().particles();
        for (u, _) in p
            .velocities
            .iter()
            .zip(&p.temperatures)
            .filter(|(_, t)| **t > settings.flame_threshold)
        {
            // Through the air: a uniform drift compresses nothing (SPH's sums see only
            // velocity differences), so this is the Mach number of the flame's own flow, as in
            // a flame carried through still air, and the speed the limit is on.
            let through_air = (*u - Vec3::X * wind).length();
            clamped += usize::from(through_air >= 0.98 * limit);
            machs.push(u.length() / sound);
            relative_machs.push(through_air / sound);
        }
        // Against the rest density of each particle's temperature, where hot gas expands.
        errors.extend(p.densities.iter().zip(&p.temperatures).map(|(d, t)| {
            let rest = equations::expanded_rest_density(
                settings.rest_density,
                settings.thermal_expansion,
                settings.ambient_temperature,
                *t,
            );
            (d / rest - 1.0).abs()
        }));
        let stats = scene.stats();
        if stats.is_lit() {
            heights.push(stats.size().y);
            widths.push(stats.size().x.max(stats.size().z));
            let lean = |from: Vec3| {
                let d = stats.centroid - from;
                d.x.atan2(d.y).to_degrees()
            };
            tilts.push(lean(scene.wick));
            base_tilts.push(lean(base));
        }
    }
    machs.sort_by(f32::total_cmp);
    relative_machs.sort_by(f32::total_cmp);
    errors.sort_by(f32::total_cmp);
    figures.clamp_share = clamped as f32 / machs.len().max(1) as f32;
    let p95 = |v: &[f32]| v.get(v.len() * 95 / 100).copied().unwrap_or(0.0);
    figures.mach_95 = p95(&machs);
    figures.relative_mach_95 = p95(&relative_machs);
    figures.density_error = mean(errors.iter().copied());
    figures.density_error_99 = errors[errors.len() * 99 / 100];
    // NaN where the flame was out in every frame (the candle room's candle, on its wick, blows
    // out in a wind of 1 m/s).
    let lit_mean = |v: Vec<f32>| if v.is_empty() { f32::NAN } else { mean(v) };
    figures.height = lit_mean(heights);
    figures.width = lit_mean(widths);
    figures.tilt = lit_mean(tilts);
    figures.base_tilt = lit_mean(base_tilts);
    figures.step_share = mean(steps);
    figures
}

/// The table of the report, for the three presets (in their open boxes) and the candle
/// room's fire, at rest and in winds of 0.5 to 4 m/s:
/// `cargo test --test integration air_report -- --ignored --nocapture`.
#[test]
#[ignore = "a report: a few minutes; run with --ignored --nocapture"]
fn air_report() {
    let fires = [
        MeasuredFire::open_preset("candle preset", FirePreset::Candle),
        MeasuredFire::open_preset("torch preset", FirePreset::Torch),
        MeasuredFire::open_preset("campfire preset", FirePreset::Campfire),
        MeasuredFire::candle_room(),
    ];
    print_air_header();
    for fire in &fires {
        // At rest, in the 2 m/s of the bounds, and the tilts it asks for.
        for wind in [0.0, 0.5, 1.0, 2.0, 4.0] {
            print_air_row(fire, wind, &measure_air(fire, wind, REPORT_SPAN));
        }
    }
}

/// The air report's row for the candle room at rest alone (about 75 s):
/// `cargo test --test integration the_candle_rooms_air_at_rest -- --ignored --nocapture`.
#[test]
#[ignore = "a report: about a minute and a half; run with --ignored --nocapture"]
fn the_candle_rooms_air_at_rest() {
    let fire = MeasuredFire::candle_room();
    print_air_header();
    print_air_row(&fire, 0.0, &measure_air(&fire, 0.0, REPORT_SPAN));
}

/// The head of the air report's table.
fn print_air_header() {
    println!(
        "| fire | speed limit m/s | sound speed m/s | wind m/s | clamp share | Mach p95 | \
         Mach p95 in the wind's frame | density error mean / p99 | height mm | width mm | tilt ° | \
         step / still air's |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|");
}

/// One row of the air report: `fire` in a wind of `wind` m/s.
fn print_air_row(fire: &MeasuredFire, wind: f32, f: &AirFigures) {
    println!(
        "| {} | {:.2} | {:.2} | {wind} | {:.0} % | {:.2} | {:.2} | {:.1} / {:.1} % | \
         {:.1} | {:.1} | {:.1} | {:.3} |",
        fire.name,
        fire.settings.max_speed(),
        fire.settings.pressure_stiffness.sqrt(),
        100.0 * f.clamp_share,
        f.mach_95,
        f.relative_mach_95,
        100.0 * f.density_error,
        100.0 * f.density_error_99,
        1000.0 * f.height,
        1000.0 * f.width,
        f.tilt,
        f.step_share
    );
}

/// A pool fire's burning rate and width, for the published correlations of its flame's tilt in
/// a cross wind, which both take the wind speed `U` over the fire's own velocity scale
/// `u_c = (g ṁ'' D / ρ_a)^{1/3}` (`ṁ''` its fuel's burning rate per area, `D` its width):
/// `u* = U / u_c`.
#[derive(Clone, Copy, Debug)]
struct PoolFire {
    /// Fuel burnt per unit area of the source, kg/(m² s).
    burning_rate: f32,
    /// The source's width, m.
    width: f32,
}

impl PoolFire {
    /// `preset`'s fire burning on its own fuel ([`FirePreset::fuel_source`]): its wick's full
    /// rate over its heat source's floor. For the candle a candle's wick (1.9 mg/s, about what
    /// Hamins, Bundy and Dillon 2005 measured), for the torch that wick Froude-scaled to the
    /// 6 cm head (0.11 g/s, 0.029 kg/(m² s)). The tilt report gave the torch a 6 cm pool of
    /// kerosene's rate (Babrauskas's `ṁ''∞ (1 − e^{−kβ D})`, 0.0074 kg/(m² s)) until the torch
    /// had a fuel of its own.
    fn on_its_fuel(preset: FirePreset) -> Self {
        let width = preset.heat_source().1.x;
        Self {
            burning_rate: crate::combustion::own_wick(preset).rate / (width * width),
            width,
        }
    }

    /// `u* = U / (g ṁ'' D / ρ_a)^{1/3}` for a wind of `wind` m/s.
    fn dimensionless_wind(&self, wind: f32, settings: &FireSettings) -> f32 {
        let scale =
            settings.gravity.length() * self.burning_rate * self.width / settings.rest_density;
        wind / scale.cbrt()
    }

    /// The American Gas Association's correlation (Mudan 1984, "Thermal radiation hazards
    /// from hydrocarbon pool fires", *Prog. Energy Combust. Sci.* 10): `cos θ = 1` up to
    /// `u* = 1`, `1/√u*` above; θ in degrees from upright.
    fn aga_tilt(&self, wind: f32, settings: &FireSettings) -> f32 {
        let u = self.dimensionless_wind(wind, settings);
        (1.0 / u.sqrt()).min(1.0).acos().to_degrees()
    }

    /// Thomas's correlation for wood-crib flames (Thomas 1963, as given by Mudan 1984):
    /// `cos θ = 0.7 u*^{−0.49}`, θ in degrees from upright.
    fn thomas_tilt(&self, wind: f32, settings: &FireSettings) -> f32 {
        let u = self.dimensionless_wind(wind, settings);
        (0.7 * u.powf(-0.49)).min(1.0).acos().to_degrees()
    }
}

/// How far a simulated tilt `measured` is from a correlation's `predicted` (degrees), as the
/// ratio of their cosines (the correlations are laws of `cos θ`), the larger over the smaller.
fn cosine_factor(measured: f32, predicted: f32) -> f32 {
    let [a, b] = [measured, predicted].map(|t| t.to_radians().cos());
    a.max(b) / a.min(b)
}

/// The worst [`cosine_factor`] against the AGA correlation that the tilt report measured
/// (`flame_tilt_report`: 3.15, the candle in 4 m/s), with a margin.
const AGA_COSINE_FACTOR: f32 = 3.5;

/// The torch preset's flame (in its open box) in cross winds of 0.5 and 2 m/s, each measured
/// over half a second after 1.5 s: it leans further in the stronger wind, and in both its tilt
/// from the middle of its heat source's floor is within [`AGA_COSINE_FACTOR`] of the AGA
/// correlation's in `cos θ`. The CI-sized part of `flame_tilt_report`.
#[test]
fn the_torchs_flame_leans_further_in_a_stronger_wind_in_line_with_the_aga_correlation() {
    let fire = MeasuredFire::open_preset("torch preset", FirePreset::Torch);
    let settings = &fire.settings;
    let pool = PoolFire::on_its_fuel(FirePreset::Torch);
    let tilts = [0.5, 2.0].map(|wind| {
        let tilt = measure_air(&fire, wind, [1.5, 0.5]).base_tilt;
        let aga = pool.aga_tilt(wind, settings);
        let factor = cosine_factor(tilt, aga);
        println!(
            "{} in {wind} m/s (u* = {:.1}): {tilt:.1}° from upright, the AGA correlation \
             {aga:.1}°, cos θ a factor {factor:.2} apart",
            fire.name,
            pool.dimensionless_wind(wind, settings)
        );
        assert!(
            factor < AGA_COSINE_FACTOR,
            "{wind} m/s: {tilt}° against {aga}°"
        );
        tilt
    });
    assert!(
        tilts[1] > tilts[0] + 10.0,
        "the flame leans further in the stronger wind: {tilts:?}"
    );
}

/// The cross winds of the tilt report, m/s.
const TILT_WINDS: [f32; 5] = [0.25, 0.5, 1.0, 2.0, 4.0];

/// The tilt of the candle and torch presets' flames (in their open boxes) in cross winds of
/// 0.25 to 4 m/s against the AGA and Thomas pool-fire correlations, and the campfire's
/// (whose description has no burning rate to compare); writes the plot to
/// `docs/images/flame_tilt.png`:
/// `cargo test --test integration flame_tilt_report -- --ignored --nocapture`.
#[test]
#[ignore = "a report: several minutes; run with --ignored --nocapture"]
fn flame_tilt_report() {
    use crate::plot::{PlotSpec, Series, SeriesLabelPosition, write_line_plot};
    let fires = [
        (
            FirePreset::Candle,
            "candle preset",
            Some(PoolFire::on_its_fuel(FirePreset::Candle)),
        ),
        (
            FirePreset::Torch,
            "torch preset",
            Some(PoolFire::on_its_fuel(FirePreset::Torch)),
        ),
        (FirePreset::Campfire, "campfire preset", None),
    ];
    println!(
        "| fire | ṁ'' kg/(m² s) | D mm | wind m/s | u* | tilt from the source's centre ° | \
         tilt from its floor ° | AGA ° | Thomas ° | cos θ factor, floor to AGA | height mm |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|");
    let mut series = Vec::new();
    for (preset, name, pool) in fires {
        let fire = MeasuredFire::open_preset(name, preset);
        let settings = &fire.settings;
        let mut measured = Vec::new();
        for wind in TILT_WINDS {
            let f = measure_air(&fire, wind, REPORT_SPAN);
            measured.push((wind as f64, f.base_tilt as f64));
            let correlated = pool.map(|pool| {
                let aga = pool.aga_tilt(wind, settings);
                format!(
                    "{:.4} | {:.0} | {wind} | {:.1} | {:.1} | {:.1} | {aga:.1} | {:.1} | {:.2}",
                    pool.burning_rate,
                    1000.0 * pool.width,
                    pool.dimensionless_wind(wind, settings),
                    f.tilt,
                    f.base_tilt,
                    pool.thomas_tilt(wind, settings),
                    cosine_factor(f.base_tilt, aga),
                )
            });
            let row = correlated.unwrap_or_else(|| {
                format!(" | | {wind} | | {:.1} | {:.1} | | |", f.tilt, f.base_tilt)
            });
            println!("| {name} | {row} | {:.1} |", 1000.0 * f.height);
        }
        series.push(Series {
            name: format!("{name}, simulated"),
            points: measured,
        });
        if let Some(pool) = pool {
            // The correlations as curves, not only at the measured winds.
            let winds: Vec<f32> = (0..=60)
                .map(|i| 0.25 * 16f32.powf(i as f32 / 60.0))
                .collect();
            let curve = |correlation: &str, tilt: &dyn Fn(f32) -> f32| Series {
                name: format!("{name}, {correlation}"),
                points: winds.iter().map(|&w| (w as f64, tilt(w) as f64)).collect(),
            };
            series.push(curve("AGA", &|w| pool.aga_tilt(w, settings)));
            series.push(curve("Thomas", &|w| pool.thomas_tilt(w, settings)));
        }
    }
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/images/flame_tilt.png");
    write_line_plot(
        &path,
        &PlotSpec {
            title: "Flame tilt in a cross wind",
            x_label: "wind speed, m/s",
            y_label: "tilt from upright, degrees",
            log_log: false,
            legend: SeriesLabelPosition::LowerRight,
        },
        &series,
    )
    .expect("the plot is written");
    println!("plot: {}", path.display());
}
