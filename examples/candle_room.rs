//! A candle burning on its wick on a table in a small room with a window. Open the window
//! (Space) and the draught bends the flame away from it; close it and the flame steadies. A
//! gust that bursts the window open (G) blows the candle out: it gutters, goes out and smoke
//! rises from the wick. A match struck at the wick (M) lights it again. Hold a twist of paper
//! over the flame (P) and it catches, burns and burns out. Pass a hand over it (H) and the
//! flame is dragged along. A point light at the flame follows its `FireStats`, so the room
//! flickers with it. The candle's and the paper's events are printed as they happen.
//!
//! ```text
//! cargo run --example candle_room --features window    # in a window: Space opens the window
//! cargo run --example candle_room -- --headless --frames 150 --open-at 60 --out frames
//! cargo run --example candle_room -- --headless --frames 210 --gust-at 45 --match-at 120
//! ```
//!
//! The fire's resolution is the quality the plugin picks for the device ([`FireQuality`]:
//! low on a software renderer such as lavapipe, high on a discrete GPU), or `--quality
//! low|medium|high`. The fire is simulated where the plugin chooses (the CPU solver on a
//! software renderer such as lavapipe, whose "GPU" is the same cores, the GPU elsewhere), or
//! `--backend cpu|gpu`.
//!
//! `--headless` renders off screen (no display needed) and writes `frame_NNNN.png` into `--out`
//! for every frame, `--size WIDTHxHEIGHT` pixels (640x400 by default; in a window, the window's
//! size, 1280x720 by default); the window opens at frame `--open-at` (and closes again at
//! `--close-at`, if given), a gust bursts it open at `--gust-at` (and it shuts again 0.6 s
//! later), a match is struck at `--match-at` and the paper held over the flame at
//! `--paper-at`. `--apng PATH` then writes an animation of every `--apng-every`th
//! frame (4 by default) from `--apng-from` on, cropped to `--apng-crop WIDTHxHEIGHT` round the
//! middle of the frame, where the flame is (half the frame each way by default), at 30 fps /
//! every; with `--reuse-frames` it does only that, from the frames already in `--out`. Without
//! `--headless` the window also opens and closes by itself every few seconds when `--scripted`
//! is passed. `--report-fps` prints the frame rate every five seconds of wall-clock
//! time (in a window or off screen), with the fire's GPU time per compute stage where the
//! adapter has timestamp queries.
//!
//! In a window a frame advances the world by at most 1/30 s, as the capture mode's frames do:
//! on a device too slow for the fire's steps (lavapipe) the fire runs behind real time rather
//! than every frame taking more steps and getting slower. At low quality (what a software
//! renderer gets) the room is drawn without shadows, MSAA or bloom.

#[path = "support/apng.rs"]
mod apng;
#[path = "../tests/support/headless.rs"]
mod headless;

use bevy::camera::RenderTarget;
use bevy::diagnostic::DiagnosticsStore;
use bevy::input::mouse::{AccumulatedMouseMotion, AccumulatedMouseScroll};
use bevy::post_process::bloom::Bloom;
use bevy::prelude::*;
use bevy::render::render_resource::TextureFormat;
use bevy::render::view::screenshot::{Screenshot, save_to_disk};
use bevy::window::WindowResolution;
use bevy_sph_fire::FIRE_GPU_STAGES;
use bevy_sph_fire::prelude::*;
use candle_fire::{
    CANDLE_CENTRE, CANDLE_HEIGHT, CANDLE_RADIUS, GUST_OPEN_FOR, HAND_LENGTH, HAND_RADIUS,
    HAND_SWEEP, MATCH_TIME, Orbit, PANE_FROM_HINGE, PANE_HINGE, PANE_SIZE, PAPER_SIZE, ROOM_BLOCKS,
    Surface, WICK, WindowDraught, block_collider, candle_camera, candle_collider, candle_settings,
    hand_at, hand_collider, match_flame, paper_spill, spawn_candle_fire, window_air_speed,
    window_draught,
};
use std::path::PathBuf;

#[path = "../tests/support/candle_fire.rs"]
mod candle_fire;

#[derive(Resource, Clone, Debug)]
struct Options {
    headless: bool,
    scripted: bool,
    frames: u32,
    open_at: Option<u32>,
    close_at: Option<u32>,
    /// `--gust-at`, `--match-at`, `--paper-at`: the frames at which the capture mode's script
    /// bursts the window open, strikes a match and holds the paper over the flame.
    gust_at: Option<u32>,
    match_at: Option<u32>,
    paper_at: Option<u32>,
    out: PathBuf,
    /// `--size`: the frames' size off screen (640×400 unless given), the window's in one.
    size: Option<UVec2>,
    apng: Option<PathBuf>,
    apng_every: u32,
    apng_from: u32,
    apng_crop: Option<UVec2>,
    reuse_frames: bool,
    quality: Option<FireQuality>,
    /// `--backend cpu|gpu`: where the fire is simulated (the plugin's choice unless given:
    /// the CPU solver on a software renderer, the GPU elsewhere).
    backend: Option<FireBackend>,
    report_fps: bool,
}

impl Options {
    /// The size of the capture mode's frames.
    fn frame_size(&self) -> UVec2 {
        self.size.unwrap_or(UVec2::new(640, 400))
    }

    fn from_args() -> Self {
        let args: Vec<String> = std::env::args().collect();
        let value = |name: &str| {
            args.iter()
                .position(|a| a == name)
                .and_then(|i| args.get(i + 1))
                .cloned()
        };
        let number = |name: &str| value(name).and_then(|v| v.parse().ok());
        let headless = args.iter().any(|a| a == "--headless");
        Self {
            headless,
            scripted: headless || args.iter().any(|a| a == "--scripted"),
            frames: number("--frames").unwrap_or(150),
            open_at: number("--open-at").or(Some(60)),
            close_at: number("--close-at"),
            gust_at: number("--gust-at"),
            match_at: number("--match-at"),
            paper_at: number("--paper-at"),
            out: value("--out")
                .map(PathBuf::from)
                .unwrap_or_else(|| "frames".into()),
            size: value("--size").and_then(|v| pixels(&v)),
            apng_crop: value("--apng-crop").and_then(|v| pixels(&v)),
            reuse_frames: args.iter().any(|a| a == "--reuse-frames"),
            report_fps: args.iter().any(|a| a == "--report-fps"),
            quality: value("--quality").and_then(|v| match v.as_str() {
                "low" => Some(FireQuality::Low),
                "medium" => Some(FireQuality::Medium),
                "high" => Some(FireQuality::High),
                _ => None,
            }),
            backend: value("--backend").and_then(|v| match v.as_str() {
                "cpu" => Some(FireBackend::Cpu),
                "gpu" => Some(FireBackend::Gpu),
                _ => None,
            }),
            apng: value("--apng").map(PathBuf::from),
            apng_every: number("--apng-every").unwrap_or(4).max(1),
            apng_from: number("--apng-from").unwrap_or(0),
        }
    }
}

/// Prints the mean frame rate every five seconds of wall-clock time (`--report-fps`; not
/// `Time<Real>`, which the capture mode's fixed frames drive), the fire's solver steps per
/// frame, and its GPU time per stage where the adapter has timestamp queries.
fn report_frame_rate(
    mut since: Local<Option<(std::time::Instant, u32, u64)>>,
    clocks: Query<&FireClock>,
    mut diagnostics: ResMut<DiagnosticsStore>,
) {
    let now = std::time::Instant::now();
    let (start, frames, steps) = since.get_or_insert((now, 0, 0));
    *frames += 1;
    *steps += clocks
        .iter()
        .map(|clock| u64::from(clock.steps_this_frame()))
        .sum::<u64>();
    let elapsed = now.duration_since(*start).as_secs_f32();
    if elapsed < 5.0 {
        return;
    }
    let stages: Vec<String> = FIRE_GPU_STAGES
        .iter()
        .filter_map(|stage| {
            let diagnostic = diagnostics.get_mut(&headless::gpu_stage_path(stage))?;
            let mean = diagnostic.average()?;
            diagnostic.clear_history();
            Some(format!("{stage} {mean:.1}"))
        })
        .collect();
    println!(
        "{:.2} frames per second over the last {elapsed:.1} s, {:.1} solver steps per frame; \
         fire GPU ms per span: {}",
        *frames as f32 / elapsed,
        *steps as f32 / *frames as f32,
        if stages.is_empty() {
            "no timestamps".to_string()
        } else {
            stages.join(", ")
        }
    );
    *since = Some((now, 0, 0));
}

/// Renders `--frames` frames into `--out`.
fn render_frames(app: &mut App, options: &Options) {
    std::fs::create_dir_all(&options.out).expect("the --out folder can be created");
    app.add_systems(PostUpdate, capture_frame);
    app.finish();
    app.cleanup();
    for _ in 0..options.frames {
        app.update();
    }
    // Screenshots arrive a few frames after they are taken.
    for _ in 0..10 {
        app.update();
    }
    if let Some(backend) = app.world().get_resource::<FireBackend>() {
        println!(
            "wrote {} frames to {} (fire on the {backend:?} backend)",
            options.frames,
            options.out.display()
        );
    }
}

/// `WIDTHxHEIGHT`, each at least 16 pixels.
fn pixels(value: &str) -> Option<UVec2> {
    let (w, h) = value.split_once('x')?;
    Some(UVec2::new(w.parse().ok()?, h.parse().ok()?)).filter(|s| s.min_element() >= 16)
}

/// The number of the frame being run, from 0: what the capture mode's script counts by.
/// Advanced in `Last`, so every system of a frame sees the same number whatever its order.
#[derive(Resource, Default)]
struct ScriptFrame(u32);

fn count_frames(mut frame: ResMut<ScriptFrame>) {
    frame.0 += 1;
}

/// The window's state, toggled by Space or the script.
#[derive(Resource, Default)]
struct WindowState {
    open: bool,
    /// Seconds since a gust burst the window open (G or `--gust-at`), while it blows and until
    /// the window shuts again.
    since_gust: Option<f32>,
}

/// Whether a capture mode's script acts at this frame (`at`) or a key was pressed.
fn triggered(
    keys: &Option<Res<ButtonInput<KeyCode>>>,
    key: KeyCode,
    frame: u32,
    at: Option<u32>,
) -> bool {
    keys.as_ref().is_some_and(|k| k.just_pressed(key)) || Some(frame) == at
}

/// A struck match at the wick: how long it has burnt.
#[derive(Component)]
struct Match(f32);

/// The twist of paper held over the candle.
#[derive(Component)]
struct Paper;

#[derive(Component)]
struct WindowPane;

#[derive(Component)]
struct CandleLight;

/// A hand passing over the candle (H), a moving collider: how long it has been passing.
#[derive(Component)]
struct Hand(f32);

#[derive(Resource)]
struct Offscreen(Handle<Image>);

fn main() -> AppExit {
    let options = Options::from_args();
    if !options.headless && !cfg!(feature = "window") {
        eprintln!(
            "candle_room: built without the `window` feature, so there is no window to open: \
             run `cargo run --example candle_room --features window`, or pass --headless to \
             render frames off screen"
        );
        return AppExit::from_code(2);
    }
    let mut app = App::new();
    if options.headless {
        app.add_plugins(headless::windowless_plugins());
        // Frames of a fixed length, so the script plays the same however slow the machine.
        headless::set_frame_time(&mut app, 1.0 / 30.0);
    } else {
        let resolution = options
            .size
            .map_or_else(default, |size| WindowResolution::new(size.x, size.y));
        app.add_plugins(
            DefaultPlugins.set(WindowPlugin {
                primary_window: Some(Window {
                    // The controls live in the title, which needs no text renderer (and no font stack to
                    // build) in the examples' dependencies.
                    title:
                        "bevy_sph_fire: candle room  |  Space: open / close the window  |  G: a \
                        gust  |  M: strike a match  |  P: hold a paper over the flame  |  H: pass \
                        a hand over it  |  drag: orbit  |  scroll: zoom"
                            .into(),
                    resolution,
                    ..default()
                }),
                ..default()
            }),
        );
        // A frame longer than this advances the world (and the fire) by this alone, as the
        // capture mode's frames do, so on a slow device the fire runs behind real time instead
        // of taking more steps per frame and slowing every frame after.
        app.world_mut()
            .resource_mut::<Time<Virtual>>()
            .set_max_delta(std::time::Duration::from_secs_f32(1.0 / 30.0));
    }
    let mut fire = FirePlugin::default().with_settings(candle_settings());
    if let Some(backend) = options.backend {
        fire = fire.with_backend(backend);
    }
    app.add_plugins(fire)
        .insert_resource(ClearColor(Color::srgb(0.02, 0.03, 0.08)))
        .insert_resource(GlobalAmbientLight {
            color: Color::srgb(0.6, 0.7, 1.0),
            brightness: 30.0,
            ..default()
        })
        // A blown-out candle's trail of smoke, thicker than the default look's so it shows in
        // the dark room.
        .insert_resource(FireAppearance {
            smoke_opacity: 0.35,
            ..default()
        })
        .insert_resource(options.clone())
        .init_resource::<WindowState>()
        .init_resource::<ScriptFrame>()
        .add_systems(Last, count_frames)
        .add_systems(Startup, (setup_room, setup_fire, setup_camera))
        .add_systems(
            Update,
            (
                (toggle_window, blow_through_window).chain(),
                strike_match,
                hold_paper_over_the_flame,
                char_burning_paper,
                report_fire_events,
                swing_window_pane,
                follow_flame_with_light,
                orbit_camera,
                pass_hand,
            ),
        );
    if options.report_fps {
        app.add_plugins(bevy::render::diagnostic::RenderDiagnosticsPlugin)
            .add_systems(Last, report_frame_rate);
    }
    if !options.headless {
        return app.run();
    }
    if !options.reuse_frames {
        render_frames(&mut app, &options);
    }
    if let Some(path) = &options.apng {
        let frames: Vec<PathBuf> = (options.apng_from..=options.frames)
            .step_by(options.apng_every as usize)
            .map(|f| options.out.join(format!("frame_{f:04}.png")))
            .collect();
        let size = options.frame_size();
        let wanted = options.apng_crop.unwrap_or(size / 2).min(size);
        let crop = apng::Crop {
            x: (size.x - wanted.x) / 2,
            y: (size.y - wanted.y) / 2,
            width: wanted.x,
            height: wanted.y,
        };
        let fps = (30 / options.apng_every).max(1) as u16;
        match apng::write_apng(&frames, crop, fps, path) {
            Ok(bytes) => println!(
                "wrote {} frames at {fps} fps, {}x{}, to {} ({:.2} MiB)",
                frames.len(),
                crop.width,
                crop.height,
                path.display(),
                bytes as f64 / (1 << 20) as f64
            ),
            Err(error) => {
                eprintln!("the animation could not be written: {error}");
                return AppExit::error();
            }
        }
    }
    AppExit::Success
}

fn setup_room(
    mut commands: Commands,
    mut meshes: ResMut<Assets<Mesh>>,
    mut materials: ResMut<Assets<StandardMaterial>>,
) {
    let plaster = materials.add(StandardMaterial {
        base_color: Color::srgb(0.75, 0.70, 0.62),
        perceptual_roughness: 0.9,
        ..default()
    });
    let floor = materials.add(StandardMaterial {
        base_color: Color::srgb(0.35, 0.22, 0.14),
        perceptual_roughness: 0.7,
        ..default()
    });
    let wood = materials.add(StandardMaterial {
        base_color: Color::srgb(0.45, 0.28, 0.16),
        perceptual_roughness: 0.6,
        ..default()
    });
    let wax = materials.add(StandardMaterial {
        base_color: Color::srgb(0.95, 0.92, 0.85),
        perceptual_roughness: 0.4,
        ..default()
    });
    let glass = materials.add(StandardMaterial {
        base_color: Color::srgba(0.6, 0.75, 0.9, 0.25),
        alpha_mode: AlphaMode::Blend,
        ..default()
    });
    // Every solid is drawn and is a collider the fire's air flows around.
    for (surface, size, centre) in ROOM_BLOCKS {
        let material = match surface {
            Surface::Floorboards => &floor,
            Surface::Plaster => &plaster,
            Surface::Wood => &wood,
        };
        commands.spawn((
            Mesh3d(meshes.add(Cuboid::from_size(size))),
            MeshMaterial3d(material.clone()),
            block_collider(size, centre),
        ));
    }
    commands.spawn((
        Mesh3d(meshes.add(Cylinder::new(CANDLE_RADIUS, CANDLE_HEIGHT))),
        MeshMaterial3d(wax),
        candle_collider(),
        Transform::from_translation(CANDLE_CENTRE),
    ));
    // The window pane swings on its hinge (`swing_window_pane`), a moving collider.
    commands
        .spawn((
            Transform::from_translation(PANE_HINGE),
            Visibility::default(),
            WindowPane,
        ))
        .with_child((
            Mesh3d(meshes.add(Cuboid::from_size(PANE_SIZE))),
            MeshMaterial3d(glass),
            FireCollider::cuboid(PANE_SIZE),
            Transform::from_translation(PANE_FROM_HINGE),
        ));
}

/// The quality the plugin chose for this device, unless --quality says otherwise.
fn chosen_quality(options: &Options, active: ActiveFireQuality) -> ActiveFireQuality {
    options.quality.map_or(active, ActiveFireQuality)
}

/// Whether to draw the room for a slow device (low quality, which a software renderer gets):
/// in a window, without shadows, MSAA or bloom, which a CPU rasterizer pays for at every pixel
/// (bloom alone is a fifth of a frame at 1280×720 on lavapipe).
fn light_rendering(options: &Options, active: ActiveFireQuality) -> bool {
    !options.headless && chosen_quality(options, active).0 == FireQuality::Low
}

fn setup_fire(mut commands: Commands, options: Res<Options>, active: Res<ActiveFireQuality>) {
    let quality = chosen_quality(&options, *active);
    let settings = quality
        .apply(&candle_settings())
        .expect("every quality level of the candle is valid");
    println!(
        "fire quality {:?}: particles {:.1} mm apart, up to {}",
        quality.0,
        settings.rest_spacing() * 1e3,
        settings.particle_count
    );
    commands.insert_resource(settings);
    commands.queue(|world: &mut World| {
        spawn_candle_fire(world);
    });
    // The night outside, through the window: what shows the smoke once the candle is out.
    commands.spawn((
        DirectionalLight {
            color: Color::srgb(0.6, 0.7, 1.0),
            illuminance: 500.0,
            ..default()
        },
        Transform::from_xyz(3.0, 2.5, 0.5).looking_at(WICK, Vec3::Y),
    ));
    commands.spawn((
        PointLight {
            color: Color::srgb(1.0, 0.62, 0.3),
            intensity: 0.0,
            range: 8.0,
            shadow_maps_enabled: !options.headless && !light_rendering(&options, *active),
            ..default()
        },
        Transform::from_translation(WICK + Vec3::Y * 0.015),
        CandleLight,
    ));
}

fn setup_camera(
    mut commands: Commands,
    options: Res<Options>,
    active: Res<ActiveFireQuality>,
    mut images: ResMut<Assets<Image>>,
) {
    let mut camera = commands.spawn(candle_camera());
    if light_rendering(&options, *active) {
        camera.insert(Msaa::Off).remove::<Bloom>();
    }
    if options.headless {
        let target = images.add(Image::new_target_texture(
            options.frame_size().x,
            options.frame_size().y,
            TextureFormat::Rgba8UnormSrgb,
            None,
        ));
        camera.insert(RenderTarget::from(target.clone()));
        commands.insert_resource(Offscreen(target));
    }
}

fn orbit_camera(
    buttons: Option<Res<ButtonInput<MouseButton>>>,
    motion: Option<Res<AccumulatedMouseMotion>>,
    scroll: Option<Res<AccumulatedMouseScroll>>,
    mut cameras: Query<(&mut Orbit, &mut Transform)>,
) {
    let (Some(buttons), Some(motion), Some(scroll)) = (buttons, motion, scroll) else {
        return;
    };
    for (mut orbit, mut transform) in &mut cameras {
        if buttons.pressed(MouseButton::Left) || buttons.pressed(MouseButton::Right) {
            orbit.yaw -= motion.delta.x * 0.005;
            orbit.pitch = (orbit.pitch - motion.delta.y * 0.005).clamp(-1.4, 1.4);
        }
        orbit.distance = (orbit.distance * (1.0 - scroll.delta.y * 0.1)).clamp(0.1, 3.5);
        *transform = orbit.transform();
    }
}

/// Opens or closes the window (Space, or the script), sending the push of air that moves as
/// it swings in the window's zone; a gust (G, or the script) bursts it open.
fn toggle_window(
    keys: Option<Res<ButtonInput<KeyCode>>>,
    options: Res<Options>,
    time: Res<Time>,
    frame: Res<ScriptFrame>,
    mut state: ResMut<WindowState>,
    wind_zones: Query<Entity, With<WindowDraught>>,
    mut gusts: MessageWriter<WindGust>,
) {
    let frame = frame.0;
    if let Some(t) = &mut state.since_gust {
        *t += time.delta_secs();
    }
    let gust = triggered(&keys, KeyCode::KeyG, frame, options.gust_at);
    let pressed = keys
        .as_ref()
        .is_some_and(|k| k.just_pressed(KeyCode::Space));
    let scripted = if options.headless {
        Some(frame) == options.open_at
            || Some(frame) == options.close_at
            || (state.open && state.since_gust.is_some_and(|t| t >= GUST_OPEN_FOR))
    } else {
        // Every six seconds in a window with --scripted.
        options.scripted && (time.elapsed_secs() % 6.0) < time.delta_secs() && frame > 0
    };
    if gust {
        state.since_gust = Some(0.0);
    }
    if !((pressed || scripted) || (gust && !state.open)) {
        return;
    }
    state.open = !state.open;
    if !state.open {
        state.since_gust = None;
    }
    if let Ok(entity) = wind_zones.single() {
        gusts.write(window_draught(state.open, entity));
    }
}

/// The air at the window: a gust's while it blows, the draught's while the window is open.
fn blow_through_window(
    state: Res<WindowState>,
    mut wind_zones: Query<&mut WindZone, With<WindowDraught>>,
) {
    for mut zone in &mut wind_zones {
        zone.air_speed = window_air_speed(state.open, state.since_gust);
    }
}

/// M (or the script) strikes a match at the wick; it burns out after [`MATCH_TIME`].
fn strike_match(
    mut commands: Commands,
    keys: Option<Res<ButtonInput<KeyCode>>>,
    options: Res<Options>,
    frame: Res<ScriptFrame>,
    time: Res<Time>,
    mut matches: Query<(Entity, &mut Match)>,
) {
    for (entity, mut burning) in &mut matches {
        burning.0 += time.delta_secs();
        if burning.0 > MATCH_TIME {
            commands.entity(entity).despawn();
        }
    }
    if triggered(&keys, KeyCode::KeyM, frame.0, options.match_at) && matches.is_empty() {
        println!("a match is struck at the wick");
        commands.spawn((match_flame(), Transform::from_translation(WICK), Match(0.0)));
    }
}

/// P (or the script) holds a twist of paper over the flame.
fn hold_paper_over_the_flame(
    mut commands: Commands,
    keys: Option<Res<ButtonInput<KeyCode>>>,
    options: Res<Options>,
    frame: Res<ScriptFrame>,
    papers: Query<(), With<Paper>>,
    mut meshes: ResMut<Assets<Mesh>>,
    mut materials: ResMut<Assets<StandardMaterial>>,
) {
    if triggered(&keys, KeyCode::KeyP, frame.0, options.paper_at) && papers.is_empty() {
        println!("a twist of paper is held over the flame");
        commands.spawn((
            paper_spill(),
            Mesh3d(meshes.add(Sphere::new(0.5 * PAPER_SIZE.x))),
            MeshMaterial3d(materials.add(StandardMaterial {
                base_color: UNBURNT_PAPER,
                perceptual_roughness: 0.9,
                ..default()
            })),
            Paper,
        ));
    }
}

const UNBURNT_PAPER: Color = Color::srgb(0.9, 0.88, 0.8);

/// The paper chars as it burns (black once its load is spent) and is gone once it has burnt
/// out.
fn char_burning_paper(
    mut commands: Commands,
    papers: Query<
        (
            Entity,
            &Flammable,
            &FlammableState,
            &MeshMaterial3d<StandardMaterial>,
        ),
        With<Paper>,
    >,
    mut burnt_out: MessageReader<FlammableBurntOut>,
    mut materials: ResMut<Assets<StandardMaterial>>,
) {
    let burnt: Vec<Entity> = burnt_out.read().map(|m| m.entity).collect();
    for (entity, flammable, burning, material) in &papers {
        if burnt.contains(&entity) {
            commands.entity(entity).despawn();
        } else if let Some(mut material) = materials.get_mut(&material.0) {
            let left = burning.remaining(flammable) / flammable.fuel_load;
            material.base_color = Color::srgb(0.05, 0.04, 0.03).mix(&UNBURNT_PAPER, left);
        }
    }
}

/// Prints when the candle or the paper catches, goes out or burns out.
fn report_fire_events(
    time: Res<Time>,
    papers: Query<(), With<Paper>>,
    mut ignited: MessageReader<FuelIgnited>,
    mut went_out: MessageReader<FuelWentOut>,
    mut burnt_out: MessageReader<FlammableBurntOut>,
) {
    let at = time.elapsed_secs();
    let what = |entity: Entity| {
        if papers.contains(entity) {
            "the paper"
        } else {
            "the candle"
        }
    };
    for m in ignited.read() {
        println!("{at:.2} s: {} caught", what(m.source));
    }
    for m in went_out.read() {
        println!("{at:.2} s: {} went out", what(m.source));
    }
    for _ in burnt_out.read() {
        println!("{at:.2} s: the paper burnt out");
    }
}

/// H passes a hand over the candle: it pushes the flame the way it moves and holds its tip
/// down, and it is gone once it has passed.
fn pass_hand(
    mut commands: Commands,
    keys: Option<Res<ButtonInput<KeyCode>>>,
    time: Res<Time>,
    mut hands: Query<(Entity, &mut Hand, &mut Transform)>,
    mut meshes: ResMut<Assets<Mesh>>,
    mut materials: ResMut<Assets<StandardMaterial>>,
) {
    for (entity, mut hand, mut transform) in &mut hands {
        hand.0 += time.delta_secs();
        *transform = hand_at(hand.0);
        if hand.0 > HAND_SWEEP {
            commands.entity(entity).despawn();
        }
    }
    if keys.is_some_and(|k| k.just_pressed(KeyCode::KeyH)) && hands.is_empty() {
        commands.spawn((
            Mesh3d(meshes.add(Capsule3d::new(HAND_RADIUS, HAND_LENGTH))),
            MeshMaterial3d(materials.add(StandardMaterial {
                base_color: Color::srgb(0.8, 0.6, 0.5),
                perceptual_roughness: 0.8,
                ..default()
            })),
            hand_collider(),
            hand_at(0.0),
            Hand(0.0),
        ));
    }
}

fn swing_window_pane(
    state: Res<WindowState>,
    time: Res<Time>,
    mut panes: Query<&mut Transform, With<WindowPane>>,
) {
    let target = if state.open { -1.3 } else { 0.0 };
    for mut transform in &mut panes {
        let (angle, _, _) = transform.rotation.to_euler(EulerRot::YXZ);
        let step = (target - angle).clamp(-3.0 * time.delta_secs(), 3.0 * time.delta_secs());
        transform.rotation = Quat::from_rotation_y(angle + step);
    }
}

/// The candle's light sits in the flame and burns as brightly as the flame is big.
fn follow_flame_with_light(
    volumes: Query<&FireStats>,
    settings: Res<FireSettings>,
    mut lights: Query<(&mut PointLight, &mut Transform), With<CandleLight>>,
) {
    // A flame particle stands for less air at a finer quality: light by the flame's volume.
    let particle_volume = (settings.rest_spacing() / candle_settings().rest_spacing()).powi(3);
    let Some(stats) = volumes.iter().next() else {
        return;
    };
    for (mut light, mut transform) in &mut lights {
        if stats.is_lit() {
            // Two flame heights above its centre: the light of a whole flame, not of a point
            // a centimetre over the wax (which would light the candle's top white).
            transform.translation = stats.centroid + Vec3::Y * 2.0 * stats.size().y;
        }
        // About 40 flame particles at low quality is a calm candle.
        light.intensity = 4_000.0 * stats.flame_particles as f32 * particle_volume / 40.0;
    }
}

fn capture_frame(
    mut commands: Commands,
    offscreen: Option<Res<Offscreen>>,
    options: Res<Options>,
    frame: Res<ScriptFrame>,
) {
    let Some(offscreen) = offscreen else {
        return;
    };
    // Frames are numbered from 1 in their files.
    let number = frame.0 + 1;
    if number > options.frames {
        return;
    }
    let path = options.out.join(format!("frame_{number:04}.png"));
    commands
        .spawn(Screenshot::image(offscreen.0.clone()))
        .observe(save_to_disk(path));
}
