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
//! [`solver_steps_per_step`](FireSettings::solver_steps_per_step)); buoyancy is the acceleration `g (T_0 − T)/T`,
//! independent of the particle mass; gravity and wind are in m/s², in world space, and a
//! volume's rotation turns them into its frame while its scale only sizes the box. The same
//! fire at a finer spacing is [`FireSettings::with_spacing`]; the same fire at another size
//! is [`FireSettings::at_length_scale`]. The paper's Table 1 benches ([`paper::TestBench`]) map onto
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
//! let torch = FirePreset::Torch;
//! let (wick, wick_size) = torch.heat_source();
//! app.world_mut()
//!     .spawn((torch.volume(), VolumeFireSettings(torch.settings())));
//! app.world_mut().spawn((HeatSource::new(wick_size), Transform::from_translation(wick)));
//! // A window opens: a gust to the right that builds over half a second.
//! app.world_mut()
//!     .write_message(WindGust::new(Vec3::X, 5.0).with_envelope(0.5, 1.0, 1.0));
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
//! let torch = FirePreset::Torch;
//! let (wick, wick_size) = torch.heat_source();
//! app.world_mut().spawn((
//!     torch.volume().with_boundary(VolumeBoundary::Open),
//!     VolumeFireSettings(torch.settings()),
//! ));
//! app.world_mut().spawn((HeatSource::new(wick_size), Transform::from_translation(wick)));
//! // A cold slab hanging 10 cm over the flame: the hot air spreads along it.
//! app.world_mut().spawn((
//!     FireCollider::cuboid(Vec3::new(0.15, 0.025, 0.15)).with_temperature(10.0),
//!     Transform::from_translation(wick + Vec3::Y * 0.1),
//! ));
//! app.update();
//! ```
//!
//! # What runs where
//!
//! The simulation runs in the systems of [`FireSystems`], in `PostUpdate` after transform
//! propagation by default, on one of two backends ([`FireBackend`]):
//!
//! - **GPU** ([`FireGpuSimulationPlugin`]): with a render sub-app (`DefaultPlugins`) whose device can run the
//!   shaders, every volume is stepped in compute shaders on storage buffers owned by the
//!   render world; only settings, heat sources, wind, wind zones and colliders' boundary
//!   particles cross to it when they change, and [`FireStats`] come back asynchronously. Add `FirePlugin` after
//!   `DefaultPlugins`, so that the device exists when it looks for it.
//! - **CPU** ([`CpuSimulation`]): otherwise (`MinimalPlugins`, servers, a device without what the shaders
//!   need, and a software renderer such as lavapipe unless the game asks for the GPU with
//!   [`FirePlugin::with_backend`]) the reference solver of [`sim`] runs in the main world.
//!
//! Both read one set of inputs: each frame [`FireSystems::Configure`] checks every volume into
//! its [`FireVolumeStatus`] (running, or refused with the reason, and how often it had to be
//! refilled) and computes what its steps read (settings, step constants, heat boxes, wind
//! zones, solids) into its [`FireVolumeInputs`], which the CPU step reads and the GPU extract
//! copies when it changed. Both run the same equations; the GPU tests step one scene on each
//! and compare. Whenever
//! there is a renderer, the particles are drawn as temperature-coloured billboards in the
//! transparent 3D phase ([`FireBillboardPlugin`], styled by [`FireAppearance`]): from the GPU
//! buffers directly, or uploaded from the CPU solver on each frame that stepped.

#![warn(missing_docs)]

// The README's code is compiled with the doctests, so its quick start cannot rot.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;

pub mod clock;
pub mod collider;
mod cpu;
pub mod description;
pub mod flammable;
pub mod fuel;
pub mod heat;
pub mod inputs;
pub mod motion;
pub mod paper;
pub mod presets;
pub mod quality;
mod render;
pub mod settings;
pub mod sim;
pub mod status;
pub mod validation;
pub mod volume;
pub mod wind;

pub use clock::FireClock;
pub use collider::{ColliderShape, FireCollider, MAX_FIRE_COLLIDERS, VolumeSolids};
pub use cpu::{CpuSimulation, FireCpuThreads};
pub use description::{CANDLE_ABSORPTION, FireDescription, FireResolution, LOOK_PARTICLES_ACROSS};
pub use flammable::{Flammable, FlammableBurntOut, FlammableState};
pub use fuel::{
    Combustion, FLAME_SHARE, FuelIgnited, FuelRelease, FuelSource, FuelSourceState, FuelWentOut,
    GUTTER_TIME, SurfaceGas, Wick,
};
pub use heat::HeatSource;
pub use inputs::FireVolumeInputs;
pub use motion::{FireMotion, MAX_MOTION_SPEED};
pub use presets::WOOD_FIRE_ABSORPTION;
pub use quality::{ActiveFireQuality, FireQuality};
pub use render::simulation::FIRE_GPU_STAGES;
pub use render::{
    FireAppearance, FireBackend, FireBillboardPlugin, FireGpuMemory, FireGpuSimulationPlugin,
    FirePalette, FireParticleUpload, FireParticlesReadback, GpuFireStatus, GpuParticle,
    ReadbackFireParticles, SMOKE_REFERENCE_FRACTION,
};

/// The render world's side of the fire, for tools and tests that look into it: the GPU
/// structs, what is extracted each frame, each volume's buffers, the billboards' draws.
/// Nothing here is needed to use the plugin.
pub mod render_world {
    pub use crate::render::billboard::MAX_STRETCH;
    pub use crate::render::billboard::QueuedFireDraws;
    pub use crate::render::gpu_types::*;
    pub use crate::render::palette::{EMISSION_SAMPLES, EmissionTable, PaletteTemperatures};
    pub use crate::render::pipelines::{
        CELLS_PER_SUPPORT, PARTICLE_WORKGROUP, SCAN_BLOCK, STATS_WORKGROUP, SimBinding,
        fire_shader_defs,
    };
    pub use crate::render::simulation::{
        ExtractedFireVolume, GpuFireVolume, MAX_NEIGHBOR_LIST, MIN_NEIGHBOR_LIST, NeighborTable,
        VolumeRejection,
    };
    pub use crate::render::{
        FireVolumeRenderState, GpuFireOutbox, GpuMemoryCounter, GpuStatsReport, check_device_limits,
    };
}
pub use settings::{
    ActiveFireSettings, ActiveVolumeFireSettings, ConfigError, ConfigProblem, FirePreset,
    FireSettings, MIN_FLOW_STEP_SHARE, TimeStepControl, VolumeFireSettings,
};
pub use status::{DeviceLimit, FireVolumeStatus, UploadError, VolumeRefusal};
pub use volume::{FaceKind, FireStats, FireVolume, VolumeBoundary};
pub use wind::{
    MAX_WIND_SPEED, MAX_WIND_ZONES, SurroundingAir, Wind, WindGust, WindZone, ZoneShape,
};

use bevy::app::PostUpdate;
use bevy::ecs::schedule::{InternedScheduleLabel, ScheduleLabel};
use bevy::prelude::*;
use bevy::transform::TransformSystems;

/// The types a game needs, for `use bevy_sph_fire::prelude::*`.
pub mod prelude {
    pub use crate::{
        ActiveFireQuality, ColliderShape, FaceKind, FireAppearance, FireBackend, FireClock,
        FireCollider, FireCpuThreads, FireDescription, FirePalette, FirePlugin, FirePreset,
        FireQuality, FireSettings, FireStats, FireSystems, FireVolume, FireVolumeStatus, Flammable,
        FlammableBurntOut, FlammableState, FuelIgnited, FuelSource, FuelSourceState, FuelWentOut,
        HeatSource, VolumeBoundary, VolumeFireSettings, Wind, WindGust, WindZone, ZoneShape,
    };
}

/// The phases of the fire simulation, run in order each frame in [`FirePlugin`]'s schedule
/// (`PostUpdate` by default, after transform propagation). Order game systems against them:
/// write [`WindGust`]s and move heat sources before [`FireSystems::Configure`], read
/// [`FireStats`] after [`FireSystems::Stats`].
#[derive(SystemSet, Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum FireSystems {
    /// Validates changed [`FireSettings`], checks every volume into its [`FireVolumeStatus`],
    /// folds [`WindGust`]s into [`Wind`], samples colliders, advances the [`FireClock`], keeps
    /// every [`FuelSource`]'s state (sending [`FuelIgnited`] and [`FuelWentOut`]) and every
    /// [`Flammable`]'s load (sending [`FlammableBurntOut`]), and computes each volume's
    /// [`FireVolumeInputs`].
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
/// let plugin = FirePlugin::default().with_settings(FirePreset::Torch.settings());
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
        app.add_plugins((
            FireSimulationPlugin {
                settings: self.settings.clone(),
                schedule: self.schedule,
            },
            render::FireGpuSimulationPlugin {
                backend: self.backend,
            },
            render::FireBillboardPlugin,
        ));
    }
}

/// The main-world half of the fire, usable alone (a server, a test): the reflected types and
/// resources, and the systems of [`FireSystems`] that validate the settings, check every
/// volume, compute its inputs and, on the CPU backend, step it. [`FirePlugin`] adds it with
/// the GPU simulation and the billboards.
#[derive(Clone, Debug)]
pub struct FireSimulationPlugin {
    settings: FireSettings,
    schedule: InternedScheduleLabel,
}

impl Default for FireSimulationPlugin {
    fn default() -> Self {
        Self {
            settings: FireSettings::default(),
            schedule: PostUpdate.intern(),
        }
    }
}

impl FireSimulationPlugin {
    /// Starts with these settings (see [`FirePlugin::with_settings`]).
    pub fn with_settings(mut self, settings: FireSettings) -> Self {
        self.settings = settings;
        self
    }

    /// Runs the simulation in another schedule (see [`FirePlugin::in_schedule`]).
    pub fn in_schedule(mut self, schedule: impl ScheduleLabel) -> Self {
        self.schedule = schedule.intern();
        self
    }
}

impl Plugin for FireSimulationPlugin {
    fn build(&self, app: &mut App) {
        register_fire_types(app);
        app.init_resource::<FireBackend>()
            .init_resource::<FireCpuThreads>()
            // The CPU until the GPU plugin's `finish` has looked at the render device (an
            // app pumped with `update()` alone never finishes, and runs on the CPU).
            .insert_resource(render::ActiveFireBackend(FireBackend::Cpu))
            .add_message::<WindGust>()
            .add_message::<FuelIgnited>()
            .add_message::<FuelWentOut>()
            .add_message::<FlammableBurntOut>()
            .init_resource::<Wind>()
            .init_resource::<ActiveFireSettings>();
        if !app.world().contains_resource::<FireSettings>() {
            app.insert_resource(self.settings.clone());
        }
        // Without a renderer there is nothing to look at the device: resolved as for a
        // software one, until the GPU plugin finds a render device.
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
        .configure_sets(
            self.schedule,
            RestoredResources.in_set(FireSystems::Configure),
        );
        add_configure_systems(app, self.schedule);
        add_simulate_systems(app, self.schedule);
    }
}

/// Registers every reflected type of the fire.
fn register_fire_types(app: &mut App) {
    app.register_type::<FireSettings>()
        .register_type::<FirePreset>()
        .register_type::<TimeStepControl>()
        .register_type::<VolumeFireSettings>()
        .register_type::<FireVolume>()
        .register_type::<FireStats>()
        .register_type::<HeatSource>()
        .register_type::<FuelSource>()
        .register_type::<FuelSourceState>()
        .register_type::<Flammable>()
        .register_type::<FlammableState>()
        .register_type::<Wind>()
        .register_type::<WindZone>()
        .register_type::<FireQuality>()
        .register_type::<ActiveFireQuality>()
        .register_type::<FireCollider>()
        .register_type::<FaceKind>()
        .register_type::<FireMotion>()
        .register_type::<FireBackend>()
        .register_type::<FireCpuThreads>();
}

/// [`FireSystems::Configure`]: the settings, every volume's status and inputs, the wind, the
/// colliders and the clocks.
fn add_configure_systems(app: &mut App, schedule: InternedScheduleLabel) {
    app.add_systems(
        schedule,
        restore_removed_resources
            .in_set(FireSystems::Configure)
            .before(RestoredResources),
    )
    .add_systems(
        schedule,
        (
            (
                settings::apply_fire_settings,
                settings::apply_volume_fire_settings,
                status::check_fire_volumes,
                clock::advance_fire_clocks,
            )
                .chain(),
            wind::update_wind,
            (
                motion::track_fire_motion,
                collider::update_volume_solids,
                fuel::update_fuel_sources,
                flammable::update_flammables,
                inputs::update_volume_inputs,
            )
                .chain()
                .after(clock::advance_fire_clocks)
                .after(wind::update_wind),
            collider::warn_invalid_fire_colliders,
            heat::warn_invalid_heat_sources,
            fuel::warn_invalid_fuel_sources,
            flammable::warn_invalid_flammables,
            wind::warn_invalid_wind_zones,
            render::restore_fire_backend,
        )
            .in_set(RestoredResources),
    );
}

/// [`FireSystems::Simulate`] and [`FireSystems::Stats`]: the CPU backend's steps and stats, and
/// the GPU backend's results.
fn add_simulate_systems(app: &mut App, schedule: InternedScheduleLabel) {
    app.add_systems(
        schedule,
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
        schedule,
        (
            (cpu::update_fire_stats, cpu::read_back_cpu_particles)
                .run_if(render::runs_on(FireBackend::Cpu)),
            render::receive_gpu_results.run_if(render::runs_on(FireBackend::Gpu)),
        )
            .in_set(FireSystems::Stats),
    );
}

/// The fire's systems that read the resources [`restore_removed_resources`] puts back.
#[derive(SystemSet, Clone, Copy, Debug, PartialEq, Eq, Hash)]
struct RestoredResources;

/// Puts back, with an error, a [`FireSettings`], [`Wind`] or [`FireBackend`] resource that
/// game code removed: the fire's systems read them every frame. The settings come back as the
/// ones running ([`ActiveFireSettings`]), the wind as still air, the backend as the one the
/// app was built with, so the fire burns on as it was.
fn restore_removed_resources(world: &mut World) {
    if !world.contains_resource::<FireSettings>() {
        error!("the FireSettings resource was removed; the settings running are put back");
        let running = world.resource::<ActiveFireSettings>().settings().clone();
        world.insert_resource(running);
    }
    if !world.contains_resource::<Wind>() {
        error!("the Wind resource was removed; still air is put back");
        world.init_resource::<Wind>();
    }
    if !world.contains_resource::<FireBackend>() {
        let running = world.resource::<render::ActiveFireBackend>().0;
        error!(
            "the FireBackend resource was removed; {running:?}, where the fire runs, is put back"
        );
        world.insert_resource(running);
    }
}
