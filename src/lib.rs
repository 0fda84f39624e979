//! Real-time fire for [Bevy](https://bevy.org), simulated with Smoothed Particle Hydrodynamics.
//!
//! The method is that of "Interactive Particle-Based Fire Simulation in Real-Time" (Bookout):
//! air is a set of SPH particles with position, velocity and temperature; heat sources set the
//! temperature of the air inside them, hot air rises by thermal buoyancy, heat diffuses to the
//! neighbours, and particles above a temperature threshold are the flame. This crate follows
//! that paper and goes past it where its conclusion asks: a uniform-grid neighbour search
//! with periodic support across the faces, a pluggable kernel, absolute-temperature buoyancy,
//! and cooling and drag so a closed box reaches a steady flame.
//!
//! # Units
//!
//! Everything is in world units: metres, seconds, °C, and [`FireSettings`] says what each
//! term means physically, at any time step and spacing. Viscosity `ν` and thermal
//! diffusivity `κ` are in m²/s (a step past their explicit limit is split into
//! [`substeps`](FireSettings::substeps)); buoyancy is the acceleration `g (T_0 − T)/T`,
//! independent of the particle mass; gravity and wind are in m/s², in world space, and a
//! volume's rotation turns them into its frame while its scale only sizes the box. The same
//! fire at a finer spacing is [`FireSettings::with_spacing`]; the same fire at another size
//! is [`FireSettings::at_length_scale`]. The paper's Table 1 benches ([`TestBench`]) map onto
//! this description line by line; the default fire is bench 2's row with a wider kernel than
//! the benches' (see [`settings::TABLE_1_SMOOTHING_PER_SPACING`]).
//!
//! A game designer need not set those terms: a [`FireDescription`] says what the designer
//! knows (the heat source's size and temperature, the air's temperature, viscosity and
//! diffusivity, gravity, the flow speed to expect) and one resolution knob
//! ([`FireResolution`]), and derives the mass, smoothing length, pressure stiffness, time step
//! and speed limit from them, as its docs show:
//!
//! ```
//! use bevy::prelude::*;
//! use bevy_sph_fire::prelude::*;
//!
//! let candle = FireDescription::default();
//! let settings = candle.settings().expect("the default candle is valid");
//! let mut app = App::new();
//! app.add_plugins((MinimalPlugins, TransformPlugin, FirePlugin::default()));
//! app.world_mut().spawn((candle.volume(), VolumeFireSettings(settings)));
//! app.world_mut().spawn((
//!     candle.heat_source(),
//!     Transform::from_translation(candle.heat_source_position()),
//! ));
//! app.update();
//! ```
//!
//! # Quick start
//!
//! ```
//! use bevy::prelude::*;
//! use bevy_sph_fire::prelude::*;
//!
//! let mut app = App::new();
//! app.add_plugins((MinimalPlugins, TransformPlugin, FirePlugin::default()));
//! let bench = TestBench::Bench2;
//! let (wick, wick_size) = bench.heat_source();
//! app.world_mut().spawn(FireVolume::for_bench(bench));
//! app.world_mut().spawn((HeatSource::new(wick_size), Transform::from_translation(wick)));
//! // A window opens: a gust to the right that builds over half a second.
//! app.world_mut()
//!     .write_message(WindGust::new(Vec3::X, 20.0).with_envelope(0.5, 1.0, 1.0));
//! app.update();
//! ```
//!
//! Wind is global ([`Wind`], with passing [`WindGust`]s) or local: a [`WindZone`] is a draught
//! where it is, a box or sphere that pushes the air inside it and less beyond, such as the air
//! that comes in at an open window.
//!
//! # The world around the fire
//!
//! A volume's faces are periodic, open or walls ([`VolumeBoundary`], [`FaceKind`]). A
//! [`FireCollider`] (a box, a sphere or a capsule, following its entity) is a solid the air
//! flows around and never enters: its skin is sampled with boundary particles
//! ([`sim::boundary`]) that add to the density of the air beside it and push it away, it
//! pushes the air as it moves, and it may conduct heat. Colliders come and go while the fire
//! burns; each volume's are sampled into its [`VolumeSolids`].
//!
//! ```
//! use bevy::prelude::*;
//! use bevy_sph_fire::prelude::*;
//!
//! let mut app = App::new();
//! app.add_plugins((MinimalPlugins, TransformPlugin, FirePlugin::default()));
//! let bench = TestBench::Bench2;
//! let (wick, wick_size) = bench.heat_source();
//! app.world_mut()
//!     .spawn(FireVolume::for_bench(bench).with_boundary(VolumeBoundary::Open));
//! app.world_mut().spawn((HeatSource::new(wick_size), Transform::from_translation(wick)));
//! // A cold slab hanging over the flame: the hot air spreads along it.
//! app.world_mut().spawn((
//!     FireCollider::cuboid(Vec3::new(3.0, 0.5, 3.0)).with_temperature(10.0),
//!     Transform::from_translation(wick + Vec3::Y * 2.0),
//! ));
//! app.update();
//! ```
//!
//! # What runs where
//!
//! The simulation runs in the systems of [`FireSystems`], in `PostUpdate` after transform
//! propagation by default, on one of two backends ([`FireBackend`]):
//!
//! - **GPU** ([`render`]): with a render sub-app (`DefaultPlugins`) whose device can run the
//!   shaders, every volume is stepped in compute shaders on storage buffers owned by the
//!   render world; only settings, heat sources, wind, wind zones and colliders' boundary
//!   particles cross to it when they change, and [`FireStats`] come back asynchronously. Add `FirePlugin` after
//!   `DefaultPlugins`, so that the device exists when it looks for it.
//! - **CPU** ([`cpu`]): otherwise (`MinimalPlugins`, servers, a device without what the shaders
//!   need, and a software renderer such as lavapipe unless the game asks for the GPU with
//!   [`FirePlugin::with_backend`]) the reference solver of [`sim`] runs in the main world.
//!
//! Both run the same equations; the GPU tests step one scene on each and compare. Whenever
//! there is a renderer, the particles are drawn as temperature-coloured billboards in the
//! transparent 3D phase ([`render::billboard`], styled by [`FireAppearance`]): from the GPU
//! buffers directly, or uploaded from the CPU solver on each frame that stepped.

#![warn(missing_docs)]

pub mod clock;
pub mod collider;
pub mod cpu;
pub mod description;
pub mod heat;
pub mod quality;
pub mod render;
pub mod settings;
pub mod sim;
pub mod volume;
pub mod wind;

pub use clock::FireClock;
pub use collider::{ColliderMotion, ColliderShape, FireCollider, MAX_FIRE_COLLIDERS, VolumeSolids};
pub use description::{FireDescription, FireResolution};
pub use heat::HeatSource;
pub use quality::{ActiveFireQuality, FireQuality};
pub use render::{FireAppearance, FireBackend, FireGpuMemory, FirePalette, GpuFireStatus};
pub use settings::{
    ActiveFireSettings, ActiveVolumeFireSettings, ConfigError, ConfigProblem, FirePreset,
    FireSettings, TestBench, VolumeFireSettings,
};
pub use volume::{FaceKind, FireStats, FireVolume, VolumeBoundary};
pub use wind::{MAX_WIND_ZONES, Wind, WindGust, WindZone, ZoneShape};

use bevy::app::PostUpdate;
use bevy::ecs::schedule::{InternedScheduleLabel, ScheduleLabel};
use bevy::prelude::*;
use bevy::transform::TransformSystems;

/// The types a game needs, for `use bevy_sph_fire::prelude::*`.
pub mod prelude {
    pub use crate::{
        ActiveFireQuality, ColliderShape, FaceKind, FireAppearance, FireBackend, FireClock,
        FireCollider, FireDescription, FirePalette, FirePlugin, FirePreset, FireQuality,
        FireSettings, FireStats, FireSystems, FireVolume, HeatSource, TestBench, VolumeBoundary,
        VolumeFireSettings, Wind, WindGust, WindZone, ZoneShape,
    };
}

/// The phases of the fire simulation, run in order each frame in [`FirePlugin`]'s schedule
/// (`PostUpdate` by default, after transform propagation). Order game systems against them:
/// write [`WindGust`]s and move heat sources before [`FireSystems::Configure`], read
/// [`FireStats`] after [`FireSystems::Stats`].
#[derive(SystemSet, Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum FireSystems {
    /// Validates changed [`FireSettings`], folds [`WindGust`]s into [`Wind`] and advances the
    /// [`FireClock`].
    Configure,
    /// Creates and frees volumes' particles and steps the simulation.
    Simulate,
    /// Writes every volume's [`FireStats`].
    Stats,
}

/// Adds SPH fire to an app. See the [crate docs](crate) for an example.
///
/// ```
/// # use bevy::prelude::*;
/// # use bevy_sph_fire::prelude::*;
/// let plugin = FirePlugin::default().with_settings(TestBench::Bench1.settings());
/// ```
#[derive(Clone, Debug)]
pub struct FirePlugin {
    settings: FireSettings,
    schedule: InternedScheduleLabel,
    /// The backend asked for with [`with_backend`](Self::with_backend); `None` chooses it from
    /// the device.
    backend: Option<FireBackend>,
}

impl Default for FirePlugin {
    fn default() -> Self {
        Self {
            settings: FireSettings::default(),
            schedule: PostUpdate.intern(),
            backend: None,
        }
    }
}

impl FirePlugin {
    /// Starts with these settings (inserted as the [`FireSettings`] resource unless the app
    /// already has one). They are validated on the first frame like any later change.
    pub fn with_settings(mut self, settings: FireSettings) -> Self {
        self.settings = settings;
        self
    }

    /// Chooses the backend: [`FireBackend::Gpu`] runs on the GPU whenever the app has a
    /// renderer whose device can, and on the CPU otherwise; [`FireBackend::Cpu`] always runs
    /// the CPU solver (the particles are still drawn when there is a renderer).
    ///
    /// Without this call the plugin chooses: the GPU, unless the device is a software
    /// renderer (Mesa's lavapipe, SwiftShader, WARP), whose compute shaders run on the same
    /// CPU cores as the CPU solver, which also draw the scene, and no faster (on Mesa 22.3's
    /// lavapipe below one CPU thread's rate, on Mesa 25's about two threads'), so there the
    /// CPU solver runs and the GPU only draws.
    pub fn with_backend(mut self, backend: FireBackend) -> Self {
        self.backend = Some(backend);
        self
    }

    /// Runs the simulation in another schedule. It must run after transform propagation for
    /// heat sources to follow their entities without a frame's lag.
    pub fn in_schedule(mut self, schedule: impl ScheduleLabel) -> Self {
        self.schedule = schedule.intern();
        self
    }
}

impl Plugin for FirePlugin {
    fn build(&self, app: &mut App) {
        app.register_type::<FireSettings>()
            .register_type::<FirePreset>()
            .register_type::<VolumeFireSettings>()
            .register_type::<FireVolume>()
            .register_type::<FireStats>()
            .register_type::<HeatSource>()
            .register_type::<Wind>()
            .register_type::<WindZone>()
            .register_type::<FireQuality>()
            .register_type::<ActiveFireQuality>()
            .register_type::<FireCollider>()
            .register_type::<FaceKind>()
            .register_type::<ColliderMotion>()
            .register_type::<FireBackend>()
            .init_resource::<FireBackend>()
            // The CPU until `finish` has looked at the render device (an app pumped with
            // `update()` alone never finishes, and runs on the CPU).
            .insert_resource(render::ActiveFireBackend(FireBackend::Cpu))
            .add_message::<WindGust>()
            .init_resource::<Wind>()
            .init_resource::<ActiveFireSettings>();
        if !app.world().contains_resource::<FireSettings>() {
            app.insert_resource(self.settings.clone());
        }
        // Without a renderer there is nothing to look at the device: resolved as for a
        // software one, until `finish` finds a render device.
        let quality = *app.world_mut().get_resource_or_init::<FireQuality>();
        app.insert_resource(ActiveFireQuality(
            quality.resolve(quality::DeviceClass::Software),
        ));
        app.configure_sets(
            self.schedule,
            (
                FireSystems::Configure,
                FireSystems::Simulate,
                FireSystems::Stats,
            )
                .chain()
                .after(TransformSystems::Propagate),
        )
        .add_systems(
            self.schedule,
            (
                (
                    settings::apply_fire_settings,
                    settings::apply_volume_fire_settings,
                    clock::advance_fire_clocks,
                )
                    .chain(),
                wind::update_wind,
                (
                    collider::track_collider_motion,
                    collider::update_volume_solids,
                )
                    .chain()
                    .after(settings::apply_volume_fire_settings),
                collider::warn_invalid_fire_colliders,
                heat::warn_invalid_heat_sources,
                wind::warn_invalid_wind_zones,
                render::restore_fire_backend,
            )
                .in_set(FireSystems::Configure),
        )
        .add_systems(
            self.schedule,
            (
                cpu::remove_cpu_simulations,
                cpu::create_cpu_simulations,
                cpu::step_cpu_simulations,
            )
                .chain()
                .in_set(FireSystems::Simulate)
                .run_if(render::runs_on(FireBackend::Cpu)),
        )
        .add_systems(
            self.schedule,
            (
                cpu::update_fire_stats.run_if(render::runs_on(FireBackend::Cpu)),
                render::receive_gpu_results.run_if(render::runs_on(FireBackend::Gpu)),
            )
                .in_set(FireSystems::Stats),
        );
    }

    fn finish(&self, app: &mut App) {
        let class = render::device_class(app);
        let quality = app.world().resource::<FireQuality>().resolve(class);
        app.insert_resource(ActiveFireQuality(quality));
        let preferred = self
            .backend
            .unwrap_or_else(|| FireBackend::for_device(class));
        if self.backend.is_none()
            && preferred == FireBackend::Cpu
            && app.get_sub_app(bevy::render::RenderApp).is_some()
        {
            info!(
                "the render device is a software renderer, so the fire runs on the CPU solver, \
                 which is as fast or faster on the same cores; \
                 FirePlugin::with_backend(FireBackend::Gpu) runs it in compute shaders anyway"
            );
        }
        let backend = render::setup_render(app, preferred);
        app.insert_resource(backend)
            .insert_resource(render::ActiveFireBackend(backend));
    }
}
