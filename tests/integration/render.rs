//! Rendered frames (lavapipe on CI): flame-coloured pixels appear above the heat source and
//! nowhere else, move downwind in a gust, and are hidden by a wall; the CPU backend draws
//! through the same pipeline.

use crate::common::{
    Scene, bench_scene_in, gpu_or_skip, gpu_plugin, headless_app, mean, set_frame_time,
};
use bevy::camera::{RenderTarget, ScalingMode};
use bevy::prelude::*;
use bevy::render::view::screenshot::{Screenshot, ScreenshotCaptured};
use bevy_sph_fire::paper::TestBench;
use bevy_sph_fire::prelude::*;
use std::sync::{Arc, Mutex};

/// Image size; the orthographic camera shows `VIEW` world units, 20 pixels to the unit.
const WIDTH: u32 = 120;
const HEIGHT: u32 = 200;
const VIEW: Vec2 = Vec2::new(6.0, 10.0);

/// Bench 2's scene in a rendering app, with an orthographic camera looking along −z at the
/// volume and drawing into an image.
fn rendered_scene(backend: FireBackend) -> Option<(Scene, Handle<Image>)> {
    let settings = FireSettings::default();
    let dt = settings.time_step;
    let plugin = FirePlugin::default()
        .with_settings(settings)
        .with_backend(backend);
    let app = gpu_or_skip(headless_app(plugin, dt))?;
    assert_eq!(*app.world().resource::<FireBackend>(), backend);
    let mut scene = bench_scene_in(app, TestBench::Bench2);
    let world = scene.app.world_mut();
    world.insert_resource(ClearColor(Color::BLACK));
    let target = add_camera(world, Vec3::new(0.0, 0.0, 10.0), ());
    Some((scene, target))
}

/// A camera like [`rendered_scene`]'s, looking at the volume from `from`, into a new image.
fn add_camera(world: &mut World, from: Vec3, extra: impl Bundle) -> Handle<Image> {
    add_camera_looking(world, from, Vec3::ZERO, extra).0
}

/// A new `width` × `height` sRGB image for a camera to draw into.
fn add_target(world: &mut World, width: u32, height: u32) -> Handle<Image> {
    let image = Image::new_target_texture(
        width,
        height,
        bevy::render::render_resource::TextureFormat::Rgba8UnormSrgb,
        None,
    );
    world.resource_mut::<Assets<Image>>().add(image)
}

/// A camera at `from` looking at `at`, into a new image: the image and the camera.
fn add_camera_looking(
    world: &mut World,
    from: Vec3,
    at: Vec3,
    extra: impl Bundle,
) -> (Handle<Image>, Entity) {
    let target = add_target(world, WIDTH, HEIGHT);
    let camera = world.spawn((
        Camera3d::default(),
        RenderTarget::from(target.clone()),
        orthographic(VIEW),
        Transform::from_translation(from).looking_at(at, Vec3::Y),
        extra,
    ));
    (target, camera.id())
}

/// An orthographic projection showing `view` world units.
fn orthographic(view: Vec2) -> Projection {
    Projection::Orthographic(OrthographicProjection {
        scaling_mode: ScalingMode::Fixed {
            width: view.x,
            height: view.y,
        },
        ..OrthographicProjection::default_3d()
    })
}

/// Captures the next frame of `target`.
fn capture(app: &mut App, target: &Handle<Image>) -> Image {
    let [image] = capture_all(app, [target]);
    image
}

/// Captures one frame of every target, the same frame for all.
fn capture_all<const N: usize>(app: &mut App, targets: [&Handle<Image>; N]) -> [Image; N] {
    let slots: [Arc<Mutex<Option<Image>>>; N] = std::array::from_fn(|_| Arc::default());
    for (target, slot) in targets.iter().zip(&slots) {
        let sink = slot.clone();
        app.world_mut()
            .spawn(Screenshot::image((*target).clone()))
            .observe(move |captured: On<ScreenshotCaptured>| {
                *sink.lock().unwrap() = Some(captured.image.clone());
            });
    }
    for _ in 0..30 {
        app.update();
        if slots.iter().all(|slot| slot.lock().unwrap().is_some()) {
            return slots.map(|slot| {
                let image = slot.lock().unwrap().take().unwrap();
                save_for_inspection(&image);
                image
            });
        }
    }
    panic!("no screenshots after 30 frames");
}

/// Writes each captured frame to `$FIRE_TEST_FRAMES/frame_N.png` when that is set, to look at.
fn save_for_inspection(image: &Image) {
    static COUNT: std::sync::atomic::AtomicU32 = std::sync::atomic::AtomicU32::new(0);
    if let Some(dir) = std::env::var_os("FIRE_TEST_FRAMES") {
        let n = COUNT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let path = std::path::Path::new(&dir).join(format!("frame_{n}.png"));
        let dynamic = image.clone().try_into_dynamic().expect("an RGBA8 image");
        dynamic.to_rgb8().save(&path).expect("PNG written");
    }
}

/// Where the flame-coloured pixels are: their count, world-space centroid, and how many lie
/// outside the box `[x ± half_width, y_min..y_max]`.
struct FlamePixels {
    count: usize,
    centroid: Vec2,
    outside: usize,
    /// Pixels more than half a unit to the left and right of `x`.
    left: usize,
    right: usize,
}

fn flame_pixels(image: &Image, x: f32, half_width: f32, y_min: f32, y_max: f32) -> FlamePixels {
    let mut count = 0;
    let mut sum = Vec2::ZERO;
    let mut outside = 0;
    let (mut left, mut right) = (0, 0);
    for py in 0..HEIGHT {
        for px in 0..WIDTH {
            let c = image.get_color_at(px, py).unwrap().to_srgba();
            // Flame: bright and warm (red well above blue).
            if c.red > 0.35 && c.red > 1.5 * c.blue + 0.1 {
                let world = Vec2::new(
                    (px as f32 + 0.5) / WIDTH as f32 * VIEW.x - VIEW.x / 2.0,
                    VIEW.y / 2.0 - (py as f32 + 0.5) / HEIGHT as f32 * VIEW.y,
                );
                count += 1;
                sum += world;
                left += usize::from(world.x < x - 0.5);
                right += usize::from(world.x > x + 0.5);
                if (world.x - x).abs() > half_width || world.y < y_min || world.y > y_max {
                    outside += 1;
                }
            }
        }
    }
    FlamePixels {
        count,
        centroid: sum / count.max(1) as f32,
        outside,
        left,
        right,
    }
}

fn check_upright_flame(scene: &Scene, image: &Image, label: &str) -> FlamePixels {
    let wick = scene.wick;
    // Flame particles lie within the source (0.6 across each way from the wick) or above it;
    // their billboards reach half a billboard further.
    let spacing = FireSettings::default().rest_spacing();
    let reach = 0.5 * FireAppearance::default().billboard_spacings * spacing + 0.1;
    let pixels = flame_pixels(
        image,
        wick.x,
        0.7 + reach,
        wick.y - 0.6 - reach,
        wick.y + 4.5,
    );
    println!(
        "{label}: {} flame pixels, centroid ({:.2}, {:.2}) with the wick at ({:.2}, {:.2}), {} \
         outside the region above the wick",
        pixels.count, pixels.centroid.x, pixels.centroid.y, wick.x, wick.y, pixels.outside
    );
    assert!(
        pixels.count > 100,
        "{label}: only {} flame pixels",
        pixels.count
    );
    assert!(
        pixels.centroid.y > wick.y + 0.2,
        "{label}: centroid {}",
        pixels.centroid
    );
    assert!(
        pixels.outside * 50 <= pixels.count,
        "{label}: {} of {} flame pixels outside the flame's region",
        pixels.outside,
        pixels.count
    );
    pixels
}

#[test]
fn a_rendered_flame_sits_above_its_source_bends_downwind_and_hides_behind_a_wall() {
    let Some((mut scene, target)) = rendered_scene(FireBackend::Gpu) else {
        return;
    };
    scene.run_seconds(3.0);
    let upright = capture(&mut scene.app, &target);
    let still = check_upright_flame(&scene, &upright, "upright");

    // A wall between the camera and the flame.
    let world = scene.app.world_mut();
    let mesh = world
        .resource_mut::<Assets<Mesh>>()
        .add(Cuboid::new(6.0, 10.0, 0.2));
    let material = world
        .resource_mut::<Assets<StandardMaterial>>()
        .add(StandardMaterial::from(Color::srgb(0.2, 0.2, 0.2)));
    let wall = world
        .spawn((
            Mesh3d(mesh),
            MeshMaterial3d(material),
            Transform::from_xyz(0.0, 0.0, 4.0),
        ))
        .id();
    scene.app.update();
    let hidden = capture(&mut scene.app, &target);
    let behind = flame_pixels(&hidden, 0.0, 10.0, -10.0, 10.0);
    println!("behind a wall: {} flame pixels", behind.count);
    assert!(
        behind.count * 50 <= still.count,
        "{} flame pixels behind a wall",
        behind.count
    );
    scene.app.world_mut().despawn(wall);

    // A gust to +x, gentle enough that the flame bends without reaching the box's face.
    scene
        .app
        .world_mut()
        .write_message(WindGust::new(Vec3::X, 6.0).with_envelope(0.3, 2.0, 0.5));
    scene.run_seconds(0.9);
    let bent = capture(&mut scene.app, &target);
    let bent = flame_pixels(&bent, scene.wick.x, 10.0, -10.0, 10.0);
    // The box is periodic: flame carried out of its +x face comes back in at −x, so compare
    // how much lies downwind and upwind of the wick rather than a centroid the wrap drags back.
    println!(
        "in a gust to +x: {} flame pixels, {} downwind and {} upwind of the wick (upright: {} \
         and {}); centroid x {:.2} (upright {:.2})",
        bent.count,
        bent.right,
        bent.left,
        still.right,
        still.left,
        bent.centroid.x,
        still.centroid.x
    );
    assert!(bent.count > 50, "{} flame pixels in the gust", bent.count);
    assert!(
        bent.right > 2 * bent.left && bent.right > 2 * still.right,
        "downwind {} / upwind {} (upright {} / {})",
        bent.right,
        bent.left,
        still.right,
        still.left
    );
}

#[test]
fn the_cpu_backend_draws_through_the_same_pipeline() {
    let Some((mut scene, target)) = rendered_scene(FireBackend::Cpu) else {
        return;
    };
    scene.run_seconds(3.0);
    let image = capture(&mut scene.app, &target);
    check_upright_flame(&scene, &image, "CPU backend");
}

#[test]
fn two_cameras_one_hdr_with_msaa_each_draw_the_flame_where_they_look() {
    let Some((mut scene, front)) = rendered_scene(FireBackend::Gpu) else {
        return;
    };
    // From the side (+x, so the flame's x is the image's −z), HDR with 4× MSAA and no
    // tone mapping, so the colour test reads the same values.
    let side = add_camera(
        scene.app.world_mut(),
        Vec3::new(10.0, 0.0, 0.0),
        (
            bevy::camera::Hdr,
            Msaa::Sample4,
            bevy::core_pipeline::tonemapping::Tonemapping::None,
        ),
    );
    scene.run_seconds(3.0);
    let front_image = capture(&mut scene.app, &front);
    let side_image = capture(&mut scene.app, &side);
    check_upright_flame(&scene, &front_image, "front camera, LDR");
    // The wick is on the axis both cameras look along, so the same region holds.
    check_upright_flame(&scene, &side_image, "side camera, HDR, 4× MSAA");
}

/// The fire draws queued for `camera` in the last rendered frame.
fn queued_draws(app: &App, camera: Entity) -> u32 {
    let draws = app
        .sub_app(bevy::render::RenderApp)
        .world()
        .resource::<bevy_sph_fire::render_world::QueuedFireDraws>();
    draws.per_camera.get(&camera).copied().unwrap_or(0)
}

/// A fire is drawn only by the cameras that see it: not by one looking away from it, not by
/// one of another render layer, and by none while it is hidden; it is still simulated.
#[test]
fn a_fire_is_drawn_only_in_the_views_whose_frustum_and_layers_take_it_in() {
    use bevy::camera::visibility::RenderLayers;
    let Some((mut scene, front)) = rendered_scene(FireBackend::Gpu) else {
        return;
    };
    let world = scene.app.world_mut();
    // The scene's own camera, the only one so far.
    let front_camera = world
        .query_filtered::<Entity, With<Camera3d>>()
        .single(world)
        .unwrap();
    // Beside the front camera, looking along +x: its view, 6 units across, is 7 to 13 units
    // from the fire's axis.
    let (_, away) = add_camera_looking(
        world,
        Vec3::new(0.0, 0.0, 10.0),
        Vec3::new(10.0, 0.0, 10.0),
        (),
    );
    let (_, layer_one) = add_camera_looking(
        world,
        Vec3::new(0.0, 0.0, 10.0),
        Vec3::ZERO,
        RenderLayers::layer(1),
    );
    scene.run_seconds(2.0);
    let draws = |scene: &Scene| {
        [front_camera, away, layer_one].map(|camera| queued_draws(&scene.app, camera))
    };
    assert_eq!(draws(&scene), [1, 0, 0], "front, looking away, layer 1");
    let seen = capture(&mut scene.app, &front);
    assert!(check_upright_flame(&scene, &seen, "seen").count > 0);
    // Moved to layer 1, it is drawn by that camera alone.
    scene
        .app
        .world_mut()
        .entity_mut(scene.volume)
        .insert(RenderLayers::layer(1));
    scene.run_seconds(0.1);
    assert_eq!(draws(&scene), [0, 0, 1], "on layer 1");
    let unseen = capture(&mut scene.app, &front);
    assert_eq!(
        flame_pixels(&unseen, 0.0, 3.0, -5.0, 5.0).count,
        0,
        "not drawn by the front camera"
    );
    // Hidden, by none; the flame still burns.
    scene
        .app
        .world_mut()
        .entity_mut(scene.volume)
        .insert(Visibility::Hidden);
    scene.run_seconds(0.1);
    assert_eq!(draws(&scene), [0, 0, 0], "hidden");
    assert!(scene.stats().is_lit());
}

/// Spawns `shape` at `transform` in unlit black: a solid that hides what is behind it and
/// adds no light of its own.
fn spawn_black_solid(world: &mut World, shape: impl Into<Mesh>, transform: Transform) {
    let mesh = world.resource_mut::<Assets<Mesh>>().add(shape);
    let black = world
        .resource_mut::<Assets<StandardMaterial>>()
        .add(StandardMaterial {
            base_color: Color::BLACK,
            unlit: true,
            ..default()
        });
    world.spawn((Mesh3d(mesh), MeshMaterial3d(black), transform));
}

/// Sum of the red channel over the pixels whose world position (in [`rendered_scene`]'s
/// view) lies in `x_range` × `y_range`.
fn red_in(image: &Image, x_range: (f32, f32), y_range: (f32, f32)) -> f32 {
    let mut sum = 0.0;
    for py in 0..HEIGHT {
        for px in 0..WIDTH {
            let x = (px as f32 + 0.5) / WIDTH as f32 * VIEW.x - VIEW.x / 2.0;
            let y = VIEW.y / 2.0 - (py as f32 + 0.5) / HEIGHT as f32 * VIEW.y;
            if (x_range.0..x_range.1).contains(&x) && (y_range.0..y_range.1).contains(&y) {
                sum += image.get_color_at(px, py).unwrap().to_srgba().red;
            }
        }
    }
    sum
}

/// Soft particles: a camera with a depth prepass draws the flame faded where it meets an
/// opaque block standing in it, and exactly as a camera without one everywhere else.
#[test]
fn with_a_depth_prepass_the_flame_fades_where_it_meets_a_solid_and_nowhere_else() {
    let Some((mut scene, hard)) = rendered_scene(FireBackend::Gpu) else {
        return;
    };
    let wick = scene.wick;
    // A black block 1.2 wide and 0.6 deep round the flame's axis, up to 1 unit above the
    // wick: the air in front of it is drawn over it.
    let block_top = wick.y + 1.0;
    let world = scene.app.world_mut();
    spawn_black_solid(
        world,
        Cuboid::new(1.2, 4.0, 0.6),
        Transform::from_xyz(wick.x, block_top - 2.0, 0.0),
    );
    let soft = add_camera(
        world,
        Vec3::new(0.0, 0.0, 10.0),
        bevy::core_pipeline::prepass::DepthPrepass,
    );
    // The same with HDR and 4× MSAA, whose depth prepass is multisampled.
    let soft_msaa = add_camera(
        world,
        Vec3::new(0.0, 0.0, 10.0),
        (
            bevy::core_pipeline::prepass::DepthPrepass,
            bevy::camera::Hdr,
            Msaa::Sample4,
            bevy::core_pipeline::tonemapping::Tonemapping::None,
        ),
    );
    scene.run_seconds(3.0);
    let [hard_image, soft_image, msaa_image] =
        capture_all(&mut scene.app, [&hard, &soft, &soft_msaa]);
    let over_block = (
        (wick.x - 0.5, wick.x + 0.5),
        (wick.y - 0.5, block_top - 0.1),
    );
    let above = (
        (wick.x - 1.5, wick.x + 1.5),
        (block_top + 0.2, block_top + 2.5),
    );
    let [hard_over, soft_over] =
        [&hard_image, &soft_image].map(|i| red_in(i, over_block.0, over_block.1));
    let [hard_above, soft_above] = [&hard_image, &soft_image].map(|i| red_in(i, above.0, above.1));
    println!(
        "flame over the block: {soft_over:.1} with soft particles, {hard_over:.1} without; above \
         it: {soft_above:.1} and {hard_above:.1}"
    );
    assert!(
        hard_over > 5.0,
        "the flame is drawn over the block: {hard_over}"
    );
    assert!(
        soft_over < 0.8 * hard_over,
        "soft particles fade where they meet the block: {soft_over} against {hard_over}"
    );
    assert!(
        (soft_above / hard_above - 1.0).abs() < 0.02,
        "and nowhere else: {soft_above} against {hard_above}"
    );
    let msaa_over = red_in(&msaa_image, over_block.0, over_block.1);
    let msaa_above = red_in(&msaa_image, above.0, above.1);
    println!("HDR with 4× MSAA: {msaa_over:.1} over the block, {msaa_above:.1} above it");
    assert!(
        msaa_over < 0.8 * hard_over && (msaa_above / hard_above - 1.0).abs() < 0.1,
        "soft particles work the same on a multisampled HDR view: {msaa_over}, {msaa_above}"
    );
}

/// The drawn flame's outline in a frame: rows and columns (pixels) of the glowing region, the
/// pixels whose luminance (of the sRGB-encoded frame) is at least 0.35; and its colours.
#[derive(Debug)]
struct DrawnFlame {
    /// Rows from its top to its bottom.
    height: u32,
    /// Its widest row, first to last glowing pixel.
    width: u32,
    /// Its width half, 70 % and 90 % of the way up from its bottom row, as shares of `width`.
    narrowing: [f32; 3],
    /// How far up the outline (0 at its bottom row, 1 at its top) each blue pixel is, below it
    /// negative: its blue above 0.15 and [`BLUE_MARGIN`] above its red and its green.
    blue: Vec<f32>,
    /// The brightest pixel's colour.
    core: Vec3,
    /// The mean colour of the glowing pixels in the outline's top 15 % of rows.
    tip: Vec3,
}

/// How much bluer than red and green a pixel must be to count as the reaction zone's blue:
/// five steps of an 8-bit channel. The candle's smoke over black draws a grey a step bluer
/// than neutral (0.161, 0.161, 0.165): counted as blue, it put the 95th percentile of a
/// frame's blue pixels 1.7 to 1.8 times the flame's height up in two of five runs, where the
/// reaction zone's own blue is 0.008 to 0.047 above red and green at its 5th percentile and
/// 0.08 to 0.22 at its median.
const BLUE_MARGIN: f32 = 0.02;

impl DrawnFlame {
    /// Its height over its width.
    fn aspect(&self) -> f32 {
        self.height as f32 / self.width as f32
    }
}

fn drawn_flame(image: &Image) -> DrawnFlame {
    let size = image.size();
    let rgb = |px: u32, py: u32| {
        let c = image.get_color_at(px, py).unwrap().to_srgba();
        Vec3::new(c.red, c.green, c.blue)
    };
    let luminance = |c: Vec3| c.dot(Vec3::new(0.2126, 0.7152, 0.0722));
    let glows = |px: u32, py: u32| luminance(rgb(px, py)) >= 0.35;
    // The width of each row, from the top.
    let widths: Vec<Option<u32>> = (0..size.y)
        .map(|py| {
            let glowing: Vec<u32> = (0..size.x).filter(|&px| glows(px, py)).collect();
            Some(glowing.last()? - glowing.first()? + 1)
        })
        .collect();
    let top = widths
        .iter()
        .position(Option::is_some)
        .expect("a flame is drawn");
    let bottom = widths.iter().rposition(Option::is_some).unwrap();
    let height = (bottom - top + 1) as u32;
    let width = widths.iter().flatten().copied().max().unwrap();
    let narrowing = [0.5, 0.7, 0.9].map(|up: f32| {
        let row = bottom - (up * (height - 1) as f32).round() as usize;
        widths[row].unwrap_or(0) as f32 / width as f32
    });
    let pixels = || (0..size.y).flat_map(move |py| (0..size.x).map(move |px| (px, py)));
    let blue = pixels()
        .filter(|&(px, py)| {
            let c = rgb(px, py);
            c.z > 0.15 && c.z > c.x.max(c.y) + BLUE_MARGIN
        })
        .map(|(_, py)| (bottom as f32 - py as f32) / height as f32)
        .collect();
    let core = pixels()
        .map(|(px, py)| rgb(px, py))
        .max_by(|a, b| luminance(*a).total_cmp(&luminance(*b)))
        .unwrap();
    let tip_rows = top as u32..top as u32 + (0.15 * height as f32).ceil() as u32;
    let tip: Vec<Vec3> = pixels()
        .filter(|&(px, py)| tip_rows.contains(&py) && glows(px, py))
        .map(|(px, py)| rgb(px, py))
        .collect();
    DrawnFlame {
        height,
        width,
        narrowing,
        blue,
        core,
        tip: tip.iter().sum::<Vec3>() / tip.len() as f32,
    }
}

/// `frames` pairs of frames of `target` a sixth of a second apart (five frames of
/// `frame_time`), each pair the same gas drawn with round billboards and with the default
/// look's motion stretch: the fire is held still (frames of no simulated time) while the two
/// are captured, so the pair differs in the drawing alone, and the captures take no simulated
/// time from the flame.
fn measure_drawn_flame(
    app: &mut App,
    target: &Handle<Image>,
    frames: usize,
    frame_time: f32,
) -> Vec<[DrawnFlame; 2]> {
    let stretch = FireAppearance::default().velocity_stretch;
    (0..frames)
        .map(|_| {
            for _ in 0..5 {
                app.update();
            }
            set_frame_time(app, 0.0);
            let pair = [(0.0, "round billboards"), (stretch, "the default look")].map(
                |(velocity_stretch, label)| {
                    app.world_mut()
                        .resource_mut::<FireAppearance>()
                        .velocity_stretch = velocity_stretch;
                    let flame = drawn_flame(&capture(app, target));
                    println!(
                        "{label}: drawn flame {} px tall, {} px wide ({:.2} : 1); half, 70 % \
                         and 90 % of the way up {:.2?} of that; {} blue pixels, core {:.2}, \
                         tip {:.2}",
                        flame.height,
                        flame.width,
                        flame.aspect(),
                        flame.narrowing,
                        flame.blue.len(),
                        flame.core,
                        flame.tip
                    );
                    flame
                },
            );
            set_frame_time(app, frame_time);
            pair
        })
        .collect()
}

/// The candle room's fire, burning on its wick, at the quality CI draws (low, the one lavapipe
/// gets), its room's solids, its candle and its camera: the drawn flame is at least twice as
/// tall as it is wide and narrows to a tip (over ten frames), its width falling with height
/// to under 75 % of its widest 90 % of the way up. Motion stretch (on by default) draws it
/// taller for its width than round billboards do. Its colours are the palette's: a yellow
/// core, an orange-red tip, and a blue base (where its fuel burns, glowing by its heat
/// release) in its bottom quarter (95 % of the blue pixels of its frames). Ten frames a sixth
/// of a second apart once the flame has formed (1 s), each drawn with round billboards too
/// from the same gas. (Before that pairing, the round billboards were five frames of their own
/// before the ten, 40 % of the test's simulated time.)
///
/// The bound was 70 % over five frames until the candle room's box was raised clear of the
/// candle's dome. Its flame is narrower since (5.6 mm wide, against 6.2 mm), its tip a larger
/// share of that: three runs of five frames gave 0.65, 0.66 and 0.70, each frame from 0.53 to
/// 0.81, so a five-frame mean passed 70 % about one run in five. Over ten frames the mean
/// spreads by about 0.025, and 75 % is three of those above it.
#[test]
fn the_candle_rooms_flame_draws_twice_as_tall_as_wide_narrowing_to_a_tip() {
    use crate::candle::candle_fire::{
        CANDLE_CENTRE, CANDLE_HEIGHT, CANDLE_RADIUS, candle_camera, candle_settings,
        spawn_candle_fire, spawn_room_colliders,
    };
    let settings = FireQuality::Low
        .apply(&candle_settings())
        .expect("the low quality candle is valid");
    let frame_time = 1.0 / 30.0;
    let Some(mut app) = gpu_or_skip(headless_app(gpu_plugin(settings), frame_time)) else {
        return;
    };
    let world = app.world_mut();
    world.insert_resource(ClearColor(Color::BLACK));
    spawn_room_colliders(world);
    spawn_candle_fire(world);
    // The candle's body, black, so it hides the flame's foot as it does in the room.
    spawn_black_solid(
        world,
        Cylinder::new(CANDLE_RADIUS, CANDLE_HEIGHT),
        Transform::from_translation(CANDLE_CENTRE),
    );
    let target = add_target(world, 640, 400);
    world.spawn((candle_camera(), RenderTarget::from(target.clone())));
    for _ in 0..30 {
        app.update();
    }
    let pairs = measure_drawn_flame(&mut app, &target, 10, frame_time);
    let round = mean(pairs.iter().map(|[round, _]| round.aspect()));
    let flames: Vec<DrawnFlame> = pairs.into_iter().map(|[_, drawn]| drawn).collect();
    let aspect = mean(flames.iter().map(DrawnFlame::aspect));
    let tip = mean(flames.iter().map(|f| f.narrowing[2]));
    println!(
        "mean {aspect:.2} : 1 ({round:.2} : 1 with round billboards), 90 % of the way up \
         {tip:.2} of its width"
    );
    assert!(
        aspect > 1.1 * round,
        "motion stretch draws the flame taller for its width: {aspect:.2} against {round:.2}"
    );
    assert!(
        aspect >= 2.0,
        "the flame draws {aspect:.2} times taller than wide"
    );
    assert!(
        tip < 0.75,
        "90 % of the way up it is still {tip:.2} of its width"
    );
    // Narrowing as it rises, over the ten frames: a frame in which a tongue breaks off the
    // tip is wider above than below. Widths are whole pixels, so two heights can be as wide
    // as each other; their means then differ only by rounding (0.9694235 against 0.9694236
    // in one run), which is no widening.
    let narrowing: Vec<f32> = (0..3)
        .map(|k| mean(flames.iter().map(|f| f.narrowing[k])))
        .collect();
    let rounding = 1e-5;
    assert!(
        narrowing[0] + rounding >= narrowing[1] && narrowing[1] + rounding >= narrowing[2],
        "the flame narrows as it rises: {narrowing:?} of its width half, 70 % and 90 % of the \
         way up"
    );
    // The palette: an overexposed yellow core (over the ten frames: in one run of seven, one
    // frame's brightest pixel was not), an orange-red tip.
    let core = flames.iter().map(|f| f.core).sum::<Vec3>() / flames.len() as f32;
    assert!(core.x > 0.95 && core.y > 0.7, "the core is yellow: {core}");
    for flame in &flames {
        assert!(
            flame.tip.y < 0.6 * flame.tip.x && flame.tip.z < 0.4 * flame.tip.x,
            "the tip is orange-red: {}",
            flame.tip
        );
    }
    // The reaction zone: blue only at the flame's base. Judged by the 95th percentile of the
    // ten frames' blue pixels together: one frame's, which a few stray pixels decide, has
    // been 0.27 of the way up while the flame's blue was otherwise all at its base.
    let mut blue: Vec<f32> = flames.iter().flat_map(|f| f.blue.iter().copied()).collect();
    assert!(
        blue.len() > 100,
        "a blue base is drawn: {} blue pixels in ten frames",
        blue.len()
    );
    blue.sort_by(f32::total_cmp);
    let high_blue = blue[(0.95 * blue.len() as f32) as usize];
    println!(
        "95 % of the blue up to {high_blue:.2} of the way up (the highest {:.2})",
        blue[blue.len() - 1]
    );
    assert!(
        high_blue <= 0.25,
        "blue only in the flame's bottom quarter: 95 % of it up to {high_blue:.2} of the way up"
    );
}

/// The candle preset burning on its own wick, seen from the side against black at the quality
/// CI draws, a white lamp beside it: lit, its flame draws; blown out by a 2 m/s gust, two
/// thirds of a second later the frame shows grey smoke (the wick's vapour condensing as it
/// cools) above the wick and no flame. The smoke is lit by the scene's lights: with the white
/// lamp swapped for a red one, the same smoke draws red.
#[test]
fn a_blown_out_candle_draws_smoke_above_its_wick_and_no_flame() {
    let preset = FirePreset::Candle;
    let settings = FireQuality::Low
        .apply(&preset.settings())
        .expect("the low quality candle is valid");
    let frame_time = 1.0 / 30.0;
    let Some(mut app) = gpu_or_skip(headless_app(gpu_plugin(settings), frame_time)) else {
        return;
    };
    let (wick, _) = preset.heat_source();
    let world = app.world_mut();
    world.insert_resource(ClearColor(Color::BLACK));
    world.spawn(preset.volume());
    world.spawn((
        FuelSource::candle_wick(bevy_sph_fire::Wick::CANDLE_BOX),
        FuelSourceState::lit(),
        Transform::from_translation(wick),
    ));
    let lamp_at = Transform::from_translation(wick + Vec3::new(-0.1, 0.05, 0.1));
    let lamp = |color: Color| PointLight {
        color,
        intensity: 200.0,
        range: 2.0,
        ..default()
    };
    let white_lamp = world.spawn((lamp(Color::WHITE), lamp_at)).id();
    let target = add_target(world, 240, 240);
    // Level with the wick, so that the image's middle row is the wick's height.
    world.spawn((
        Camera3d::default(),
        Transform::from_translation(wick + Vec3::Z * 0.15).looking_at(wick, Vec3::Y),
        RenderTarget::from(target.clone()),
    ));
    // What a frame shows: flame pixels (bright and coloured), and grey pixels of smoke (no
    // channel far from the others) with how far above the wick's row they are on average, as
    // a share of the image's height.
    let look = |image: &Image| {
        let size = image.size();
        let (mut flame, mut smoke, mut height) = (0, 0, 0.0);
        for py in 0..size.y {
            for px in 0..size.x {
                let c = image.get_color_at(px, py).unwrap().to_srgba();
                let (lo, hi) = (
                    c.red.min(c.green).min(c.blue),
                    c.red.max(c.green).max(c.blue),
                );
                let luminance = 0.2126 * c.red + 0.7152 * c.green + 0.0722 * c.blue;
                if luminance >= 0.35 && hi - lo >= 0.5 * hi {
                    flame += 1;
                } else if lo > 0.04 && hi - lo < 0.25 * hi {
                    smoke += 1;
                    height += (size.y as f32 / 2.0 - py as f32) / size.y as f32;
                }
            }
        }
        (flame, smoke, height / smoke.max(1) as f32)
    };
    for _ in 0..27 {
        app.update();
    }
    let lit = look(&capture(&mut app, &target));

    app.insert_resource(Wind::blowing(Vec3::X * 2.0));
    for _ in 0..15 {
        app.update();
    }
    app.insert_resource(Wind::default());
    for _ in 0..20 {
        app.update();
    }
    let smoked = capture(&mut app, &target);
    let out = look(&smoked);
    app.world_mut().despawn(white_lamp);
    app.world_mut()
        .spawn((lamp(Color::srgb(1.0, 0.1, 0.05)), lamp_at));
    let red_lit = capture(&mut app, &target);
    // Red over blue summed over the image: the smoke's colour under each lamp.
    let redness = |image: &Image| {
        let (mut red, mut blue) = (0.0, 0.0);
        for py in 0..image.size().y {
            for px in 0..image.size().x {
                let c = image.get_color_at(px, py).unwrap().to_linear();
                red += c.red;
                blue += c.blue;
            }
        }
        red / blue.max(1e-6)
    };
    let (white, red) = (redness(&smoked), redness(&red_lit));
    println!(
        "the smoke's red over blue: {white:.2} under the white lamp, {red:.2} under the red one"
    );
    println!(
        "lit: {} flame pixels, {} grey pixels {:.2} of the image above the wick on average; \
         blown out: {} flame pixels, {} grey pixels {:.2} above the wick",
        lit.0, lit.1, lit.2, out.0, out.1, out.2
    );
    assert!(lit.0 > 50, "the lit candle draws a flame: {} pixels", lit.0);
    assert_eq!(out.0, 0, "the blown-out candle draws no flame");
    assert!(
        out.1 > 200,
        "the blown-out candle smokes: {} grey pixels",
        out.1
    );
    assert!(
        out.2 > 0.1,
        "its smoke rises above the wick: on average {:.2} of the image above it",
        out.2
    );
    assert!(
        (0.7..1.4).contains(&white),
        "grey smoke under a white lamp: red over blue {white}"
    );
    assert!(
        red > 3.0 * white,
        "the smoke is lit by the red lamp: red over blue {red} against {white}"
    );
}

/// Bench 2's fire at low quality and at medium (0.7 of its spacing, 2.9 times the particles),
/// side by side in one frame, drawn dim enough that no pixel saturates and with no tone
/// mapping: the medium fire's drawn light is within a fifth of the low one's, over four frames
/// from the fourth on, while the hot gas is still in and just above its heat source, so the
/// two draw the same gas rather than two flames that have had time to differ. A finer fire's
/// billboards overlap 1/0.7 times as deep along a line of sight; each particle draws its share
/// of a tuned one's light ([`FireSettings::tuned_spacing`]). One run: 1.11 of the low fire's
/// light; with the medium fire's tuned spacing set to its own spacing (each billboard a tuned
/// one's light, the drawing before), 1.57. The candle preset gave 1.12 and 1.60, in 26 s
/// where the bench takes 2.
#[test]
fn a_fire_draws_as_bright_at_medium_quality_as_at_low() {
    const FRAMES: usize = 4;
    let bench = FireSettings::default();
    let qualities = [FireQuality::Low, FireQuality::Medium];
    let frame_time = bench.time_step;
    let Some(mut app) = gpu_or_skip(headless_app(gpu_plugin(bench.clone()), frame_time)) else {
        return;
    };
    let world = app.world_mut();
    world.insert_resource(ClearColor(Color::BLACK));
    // A fifteenth of the default opacity: the core stays below white, so pixels add up as
    // light.
    world.resource_mut::<FireAppearance>().flame_opacity /= 15.0;
    let (wick, wick_size) = TestBench::Bench2.heat_source();
    let apart = 1.5 * TestBench::Bench2.volume_size().x;
    for (k, quality) in qualities.iter().enumerate() {
        let settings = quality
            .apply(&bench)
            .expect("bench 2 is valid at every quality");
        let at = Vec3::new((k as f32 - 0.5) * apart, 0.0, 0.0);
        world.spawn((
            FireVolume {
                particle_budget: settings.particle_count,
                ..FireVolume::for_bench(TestBench::Bench2)
            },
            VolumeFireSettings(settings),
            Transform::from_translation(at),
        ));
        world.spawn((
            HeatSource::new(wick_size),
            Transform::from_translation(at + wick),
        ));
    }
    let (width, height) = (240, 160);
    let view = Vec2::new(2.0 * apart, 2.0 * apart * height as f32 / width as f32);
    let target = add_target(world, width, height);
    world.spawn((
        Camera3d::default(),
        bevy::core_pipeline::tonemapping::Tonemapping::None,
        RenderTarget::from(target.clone()),
        orthographic(view),
        Transform::from_xyz(0.0, wick.y + 0.2 * view.y, 1.0).looking_to(-Vec3::Z, Vec3::Y),
    ));
    for _ in 0..3 {
        app.update();
    }
    let mut light = [0.0_f32; 2];
    let mut brightest = 0.0_f32;
    for _ in 0..FRAMES {
        let image = capture(&mut app, &target);
        for py in 0..height {
            for px in 0..width {
                let c = image.get_color_at(px, py).unwrap().to_linear();
                brightest = brightest.max(c.red.max(c.green).max(c.blue));
                light[usize::from(px >= width / 2)] += c.red + c.green + c.blue;
            }
        }
    }
    let ratio = light[1] / light[0];
    println!(
        "drawn light over {FRAMES} frames: low {:.1}, medium {:.1} ({ratio:.3} of low); the \
         brightest channel {brightest:.2}",
        light[0], light[1]
    );
    assert!(light[0] > 50.0, "the low fire draws: {}", light[0]);
    assert!(
        brightest < 0.95,
        "a pixel saturates ({brightest:.2}): the sums are not light"
    );
    assert!(
        (0.8..1.25).contains(&ratio),
        "the medium fire draws {ratio:.3} times the low one's light"
    );
}
