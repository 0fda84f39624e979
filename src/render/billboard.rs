//! Drawing the fire: every volume's particles as camera-facing, instanced billboards in one
//! draw call in Bevy's transparent 3D phase, with a vertex shader (`billboard.wgsl`) that reads
//! positions and temperatures straight from the particle storage buffer.
//!
//! [`FireAppearance`] holds the look: the palette (sampled into the emission table of
//! [`super::palette`] whenever it or the volume's temperatures change), the reaction zones'
//! glow, billboard size, opacity and the soft falloff (computed in the shader, so no texture
//! asset is needed). Billboards are
//! depth-tested against the scene without writing depth, and blend additively, so overlapping
//! particles give the same image in any draw order. On the CPU backend the particles are
//! uploaded each frame and drawn by the same pipeline.

use super::GpuMemoryCounter;
use super::gpu_types::{GpuBillboardParams, GpuParticle, GpuReactionZone, MAX_REACTION_ZONES};
use super::palette::{EmissionTable, FirePalette, PaletteTemperatures};
use super::simulation::{
    Allocator, ExtractedFireFrame, ExtractedFireVolume, GpuFireVolumes, TrackedBuffer,
};
use crate::FireVolume;
use crate::settings::{ConfigError, Rule, check};
use bevy::asset::{AssetServer, load_embedded_asset};
use bevy::camera::primitives::Aabb;
use bevy::core_pipeline::core_3d::{CORE_3D_DEPTH_FORMAT, Transparent3d, TransparentSortingInfo3d};
use bevy::core_pipeline::prepass::{DepthPrepass, ViewPrepassTextures};
use bevy::ecs::query::ROQueryItem;
use bevy::ecs::system::SystemParamItem;
use bevy::ecs::system::lifetimeless::{Read, SRes};
use bevy::platform::collections::HashMap;
use bevy::prelude::*;
use bevy::render::render_phase::{
    AddRenderCommand, DrawFunctions, PhaseItem, PhaseItemExtraIndex, RenderCommand,
    RenderCommandResult, SetItemPipeline, TrackedRenderPass, ViewSortedRenderPhases,
};
use bevy::render::render_resource::{
    BindGroup, BindGroupEntries, BindGroupLayoutDescriptor, BindGroupLayoutEntries, BlendComponent,
    BlendFactor, BlendOperation, BlendState, Buffer, BufferUsages, ColorTargetState, ColorWrites,
    CompareFunction, DepthStencilState, FragmentState, MultisampleState, PipelineCache,
    RenderPipelineDescriptor, ShaderStages, SpecializedRenderPipeline, SpecializedRenderPipelines,
    TextureFormat, VertexState,
    binding_types::{
        storage_buffer_read_only_sized, texture_depth_2d, texture_depth_2d_multisampled,
        uniform_buffer, uniform_buffer_sized,
    },
};
use bevy::render::renderer::{RenderDevice, RenderQueue};
use bevy::render::sync_world::MainEntity;
use bevy::render::view::{
    ExtractedView, Msaa, RenderVisibleEntities, ViewUniform, ViewUniformOffset, ViewUniforms,
};
use std::borrow::Cow;

/// Adds the billboards to an app whose render device can draw them (see
/// [`FireBillboardPlugin`](super::FireBillboardPlugin)): the appearance, the volumes' bounds
/// for culling, and the render world's pipeline, bind groups and draws; on the CPU backend
/// also the buffers its particles are uploaded into.
pub(crate) fn add_billboards(app: &mut App, backend: super::FireBackend) {
    app.init_resource::<FireAppearance>()
        .register_type::<FireAppearance>()
        .register_type::<FirePalette>()
        .add_systems(
            PostUpdate,
            update_fire_volume_bounds
                .after(bevy::transform::TransformSystems::Propagate)
                .before(bevy::camera::visibility::VisibilitySystems::CheckVisibility),
        );
    let render_app = app.sub_app_mut(bevy::render::RenderApp);
    render_app
        .init_resource::<ExtractedFireAppearance>()
        .init_resource::<FireBillboardBindGroups>()
        .init_resource::<QueuedFireDraws>()
        .init_resource::<SpecializedRenderPipelines<FireBillboardPipeline>>()
        .add_render_command::<Transparent3d, DrawFireBillboards>()
        .add_systems(bevy::render::ExtractSchedule, extract_fire_appearance)
        .add_systems(bevy::render::RenderStartup, init_fire_billboard_pipeline)
        .add_systems(
            bevy::render::Render,
            (
                (prepare_fire_billboards, prepare_fire_view_depth)
                    .in_set(bevy::render::RenderSystems::PrepareBindGroups),
                queue_fire_billboards.in_set(bevy::render::RenderSystems::Queue),
            ),
        );
    if backend == super::FireBackend::Cpu {
        render_app
            .init_resource::<CpuParticleBuffers>()
            .add_systems(
                bevy::render::Render,
                prepare_cpu_particle_buffers.in_set(bevy::render::RenderSystems::PrepareResources),
            );
    }
}

/// How the fire looks: a reflected resource, read every frame. Colours are linear and may go
/// above 1 so that, with an HDR camera and bloom, the core glows.
#[derive(Resource, Reflect, Clone, Debug, PartialEq)]
#[reflect(Resource, Debug, PartialEq, Default)]
pub struct FireAppearance {
    /// How temperature becomes colour: blackbody emission (the default) or an artist's ramp.
    pub palette: FirePalette,
    /// The glow of the heat source, the flame's reaction zone where fuel burns in the fresh
    /// air drawn into it: blue, as a candle's base is (CH and C₂ emission), strongest at the
    /// zone's bottom and fading out towards its top, where the hot gas leaves it and glows by
    /// the palette. Linear; black leaves the zone to the palette.
    pub reaction_color: LinearRgba,
    /// Opacity of one flame billboard, `[0, 1]`: every colour is scaled by it.
    pub flame_opacity: f32,
    /// Edge length of a billboard, in rest spacings of the fire's particles
    /// ([`FireSettings::rest_spacing`](crate::FireSettings::rest_spacing)), so that a billboard
    /// covers the same share of the flame at any resolution and scale.
    pub billboard_spacings: f32,
    /// Exponent of the round falloff `(1 − r²)^softness`: higher is softer at the edge.
    pub softness: f32,
    /// Soft particles: the depth, in rest spacings, over which a billboard fades out as it
    /// nears the scene's geometry behind it, so a flat billboard meeting the candle or the
    /// table leaves no hard line. Works in views with a depth prepass (add Bevy's
    /// `DepthPrepass` to the camera); elsewhere billboards are drawn hard-edged against the
    /// scene, as with 0 here.
    pub soft_particle_spacings: f32,
    /// Motion stretch, seconds: a billboard lengthens along its particle's velocity on screen
    /// by the distance the particle covers in this time (at most to
    /// [`MAX_STRETCH`] times its size), so rising air draws as streaks and tongues rather
    /// than round puffs; 0 draws every billboard round. On by default (0.3 s): the candle
    /// room's flame then draws 2.35 times taller than wide instead of 1.90 times, narrowing to
    /// a tip (the render test `the_candle_rooms_flame_draws_twice_as_tall_as_wide_narrowing_to_a_tip`).
    pub velocity_stretch: f32,
}

/// The most a billboard is lengthened by [`FireAppearance::velocity_stretch`], as a multiple of
/// its size.
pub const MAX_STRETCH: f32 = 3.0;

impl Default for FireAppearance {
    fn default() -> Self {
        Self {
            palette: FirePalette::default(),
            reaction_color: LinearRgba::rgb(0.1, 0.25, 1.6),
            flame_opacity: 0.12,
            billboard_spacings: 2.5,
            softness: 2.5,
            soft_particle_spacings: 1.0,
            velocity_stretch: 0.3,
        }
    }
}

impl FireAppearance {
    /// Checks every field: finite, non-negative colours and brightness, opacities in `[0, 1]`,
    /// a positive size and softness.
    pub fn validate(&self) -> Result<(), ConfigError> {
        const OWNER: &str = "FireAppearance";
        let mut colors = vec![("reaction_color", self.reaction_color)];
        match &self.palette {
            FirePalette::Blackbody { brightness } => {
                check(OWNER, "palette.brightness", *brightness, Rule::NonNegative)?;
            }
            FirePalette::Ramp {
                core_color,
                flame_color,
                hot_air_color,
                hot_air_opacity,
            } => {
                colors.extend([
                    ("palette.core_color", *core_color),
                    ("palette.flame_color", *flame_color),
                    ("palette.hot_air_color", *hot_air_color),
                ]);
                check(
                    OWNER,
                    "palette.hot_air_opacity",
                    *hot_air_opacity,
                    Rule::Range(0.0, 1.0),
                )?;
            }
        }
        for (field, color) in colors {
            for v in color.to_f32_array() {
                check(OWNER, field, v, Rule::NonNegative)?;
            }
        }
        check(
            OWNER,
            "flame_opacity",
            self.flame_opacity,
            Rule::Range(0.0, 1.0),
        )?;
        check(
            OWNER,
            "billboard_spacings",
            self.billboard_spacings,
            Rule::Positive,
        )?;
        check(OWNER, "softness", self.softness, Rule::Positive)?;
        check(
            OWNER,
            "soft_particle_spacings",
            self.soft_particle_spacings,
            Rule::NonNegative,
        )?;
        check(
            OWNER,
            "velocity_stretch",
            self.velocity_stretch,
            Rule::NonNegative,
        )
    }
}

/// The appearance the render world draws with: the last valid [`FireAppearance`].
#[derive(Resource, Clone, Debug, Default)]
pub struct ExtractedFireAppearance(pub FireAppearance);

/// Copies [`FireAppearance`] when it changes and is valid; an invalid one is reported and
/// the last good one kept (`ExtractSchedule`).
pub fn extract_fire_appearance(
    appearance: bevy::render::Extract<Option<Res<FireAppearance>>>,
    mut extracted: ResMut<ExtractedFireAppearance>,
) {
    let Some(appearance) = appearance.as_ref() else {
        return;
    };
    if !appearance.is_changed() {
        return;
    }
    match appearance.validate() {
        Ok(()) => extracted.0 = (*appearance).clone(),
        Err(error) => warn!("{error}; the fire keeps its previous appearance"),
    }
}

/// The billboard pipeline's layouts and shader.
#[derive(Resource)]
pub struct FireBillboardPipeline {
    view_layout: BindGroupLayoutDescriptor,
    volume_layout: BindGroupLayoutDescriptor,
    /// The depth prepass's texture, single-sampled and multisampled.
    depth_layouts: [BindGroupLayoutDescriptor; 2],
    shader: Handle<Shader>,
}

/// What the billboard pipeline is specialised on: the view's target, and whether it reads
/// the view's depth prepass (soft particles).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct FireBillboardKey {
    format: TextureFormat,
    samples: u32,
    soft: bool,
}

/// Adds a source's light to what is already there, so order does not matter.
const ADDITIVE: BlendState = BlendState {
    color: BlendComponent {
        src_factor: BlendFactor::One,
        dst_factor: BlendFactor::One,
        operation: BlendOperation::Add,
    },
    alpha: BlendComponent {
        src_factor: BlendFactor::Zero,
        dst_factor: BlendFactor::One,
        operation: BlendOperation::Add,
    },
};

impl SpecializedRenderPipeline for FireBillboardPipeline {
    type Key = FireBillboardKey;

    fn specialize(&self, key: Self::Key) -> RenderPipelineDescriptor {
        let mut layout = vec![self.view_layout.clone(), self.volume_layout.clone()];
        let mut shader_defs = super::pipelines::fire_shader_defs();
        if key.soft {
            let multisampled = key.samples > 1;
            layout.push(self.depth_layouts[usize::from(multisampled)].clone());
            shader_defs.push("SOFT_PARTICLES".into());
            if multisampled {
                shader_defs.push("MULTISAMPLED".into());
            }
        }
        RenderPipelineDescriptor {
            label: Some(Cow::Borrowed("fire_billboards")),
            layout,
            vertex: VertexState {
                shader: self.shader.clone(),
                shader_defs: super::pipelines::fire_shader_defs(),
                entry_point: Some(Cow::Borrowed("vertex")),
                ..default()
            },
            fragment: Some(FragmentState {
                shader: self.shader.clone(),
                shader_defs,
                entry_point: Some(Cow::Borrowed("fragment")),
                targets: vec![Some(ColorTargetState {
                    format: key.format,
                    blend: Some(ADDITIVE),
                    write_mask: ColorWrites::ALL,
                })],
            }),
            // Tested against the scene's depth (reverse-Z), never written: light, not matter.
            depth_stencil: Some(DepthStencilState {
                format: CORE_3D_DEPTH_FORMAT,
                depth_write_enabled: Some(false),
                depth_compare: Some(CompareFunction::GreaterEqual),
                stencil: default(),
                bias: default(),
            }),
            multisample: MultisampleState {
                count: key.samples,
                mask: !0,
                alpha_to_coverage_enabled: false,
            },
            ..default()
        }
    }
}

/// Creates the billboard pipeline's layouts (`RenderStartup`).
pub fn init_fire_billboard_pipeline(mut commands: Commands, asset_server: Res<AssetServer>) {
    commands.insert_resource(FireBillboardPipeline {
        view_layout: BindGroupLayoutDescriptor::new(
            "fire_billboard_view_layout",
            &BindGroupLayoutEntries::single(
                ShaderStages::VERTEX_FRAGMENT,
                uniform_buffer::<ViewUniform>(true),
            ),
        ),
        volume_layout: BindGroupLayoutDescriptor::new(
            "fire_billboard_volume_layout",
            &BindGroupLayoutEntries::sequential(
                ShaderStages::VERTEX_FRAGMENT,
                (
                    uniform_buffer_sized(false, None),
                    storage_buffer_read_only_sized(false, None),
                ),
            ),
        ),
        depth_layouts: [
            BindGroupLayoutDescriptor::new(
                "fire_billboard_depth_layout",
                &BindGroupLayoutEntries::single(ShaderStages::FRAGMENT, texture_depth_2d()),
            ),
            BindGroupLayoutDescriptor::new(
                "fire_billboard_depth_multisampled_layout",
                &BindGroupLayoutEntries::single(
                    ShaderStages::FRAGMENT,
                    texture_depth_2d_multisampled(),
                ),
            ),
        ],
        shader: load_embedded_asset!(asset_server.as_ref(), "billboard.wgsl"),
    });
}

/// The particles of volumes simulated on the CPU, uploaded on the frames they step so the
/// same pipeline draws them.
#[derive(Resource, Default)]
pub struct CpuParticleBuffers {
    buffers: HashMap<Entity, (TrackedBuffer, u32)>,
}

/// Uploads the CPU backend's particles (`PrepareResources`).
pub fn prepare_cpu_particle_buffers(
    frame: Res<ExtractedFireFrame>,
    mut uploads: ResMut<CpuParticleBuffers>,
    device: Res<RenderDevice>,
    queue: Res<RenderQueue>,
    counter: Res<GpuMemoryCounter>,
) {
    let alloc = Allocator::new(&device, &counter);
    let mut live = HashMap::new();
    for (&entity, volume) in &frame.volumes {
        if !volume.cpu_simulated {
            continue;
        }
        let Some(particles) = &volume.cpu_particles else {
            if let Some(kept) = uploads.buffers.remove(&entity) {
                live.insert(entity, kept);
            }
            continue;
        };
        let bytes = (particles.len() * size_of::<GpuParticle>()) as u64;
        let buffer = match uploads.buffers.remove(&entity) {
            Some((buffer, _)) if buffer.size() >= bytes.max(16) => buffer,
            _ => alloc.zeroed(
                "fire_cpu_particles",
                bytes.next_power_of_two(),
                BufferUsages::STORAGE | BufferUsages::COPY_DST,
            ),
        };
        queue.write_buffer(&buffer, 0, bytemuck::cast_slice(particles));
        live.insert(entity, (buffer, particles.len() as u32));
    }
    uploads.buffers = live;
}

/// One volume's billboards, ready to draw.
struct VolumeBillboards {
    bind_group: BindGroup,
    count: u32,
    uniform: TrackedBuffer,
    /// The palette sampled at the volume's temperatures, kept until either changes.
    emission: EmissionTable,
}

/// The bind groups of this frame's draw.
#[derive(Resource, Default)]
pub struct FireBillboardBindGroups {
    view: Option<BindGroup>,
    volumes: HashMap<Entity, VolumeBillboards>,
}

/// A view's depth prepass, bound for soft particles.
#[derive(Component)]
pub struct FireViewDepth(BindGroup);

/// Binds the depth prepass of every view that has one, for soft particles, while they are
/// on ([`FireAppearance::soft_particle_spacings`]) (`PrepareBindGroups`).
pub fn prepare_fire_view_depth(
    mut commands: Commands,
    views: Query<(Entity, Option<&ViewPrepassTextures>, &Msaa)>,
    appearance: Res<ExtractedFireAppearance>,
    pipeline: Res<FireBillboardPipeline>,
    pipeline_cache: Res<PipelineCache>,
    device: Res<RenderDevice>,
) {
    for (view, textures, msaa) in &views {
        let depth = textures.and_then(|t| t.depth_view());
        let Some(depth) = depth.filter(|_| appearance.0.soft_particle_spacings > 0.0) else {
            commands.entity(view).remove::<FireViewDepth>();
            continue;
        };
        let layout = &pipeline.depth_layouts[usize::from(msaa.samples() > 1)];
        commands
            .entity(view)
            .insert(FireViewDepth(device.create_bind_group(
                "fire_billboard_depth_bind_group",
                &pipeline_cache.get_bind_group_layout(layout),
                &BindGroupEntries::single(depth),
            )));
    }
}

/// The temperatures a volume's palette spans: its ambient air, its flame threshold, and its
/// hottest heat source.
fn palette_temperatures(volume: &ExtractedFireVolume) -> PaletteTemperatures {
    PaletteTemperatures {
        ambient: volume.params.ambient_temperature,
        flame_threshold: volume.params.flame_threshold,
        hottest: volume
            .heat
            .iter()
            .map(|heat| heat.temperature)
            .fold(volume.settings.heat_source_temperature, f32::max),
    }
}

/// A volume's billboard uniform: its frame, the look's colours scaled by its opacity, the
/// reaction zones over its heat sources (their up is against its buoyancy), and the
/// billboards' sizes in its spacings.
fn billboard_params(
    volume: &ExtractedFireVolume,
    look: &FireAppearance,
    emission: &EmissionTable,
) -> GpuBillboardParams {
    let opacity = look.flame_opacity;
    let up = -Vec3::from_array(volume.params.buoyancy);
    let up = up.try_normalize().unwrap_or(Vec3::Y);
    let mut reaction_zones = [GpuReactionZone::default(); MAX_REACTION_ZONES];
    for (zone, heat) in reaction_zones.iter_mut().zip(&volume.heat) {
        *zone = GpuReactionZone::new(heat, up);
    }
    GpuBillboardParams {
        world_from_volume: volume.world_from_volume.to_cols_array_2d(),
        reaction_color: (look.reaction_color.to_vec4() * opacity).to_array(),
        emission: emission
            .samples
            .map(|c| (c * opacity).extend(0.0).to_array()),
        reaction_zones,
        ambient_temperature: emission.temperatures.ambient,
        hottest_temperature: emission.temperatures.hottest,
        size: look.billboard_spacings * volume.settings.rest_spacing(),
        softness: look.softness,
        soft_distance: look.soft_particle_spacings * volume.settings.rest_spacing(),
        velocity_stretch: look.velocity_stretch,
        max_stretch: MAX_STRETCH,
        reaction_zone_count: volume.heat.len().min(MAX_REACTION_ZONES) as u32,
    }
}

/// Builds the view bind group and each volume's billboard bind group (`PrepareBindGroups`).
#[allow(clippy::too_many_arguments)]
pub fn prepare_fire_billboards(
    frame: Res<ExtractedFireFrame>,
    appearance: Res<ExtractedFireAppearance>,
    gpu: Option<Res<GpuFireVolumes>>,
    cpu: Option<Res<CpuParticleBuffers>>,
    pipeline: Res<FireBillboardPipeline>,
    pipeline_cache: Res<PipelineCache>,
    view_uniforms: Res<ViewUniforms>,
    device: Res<RenderDevice>,
    queue: Res<RenderQueue>,
    counter: Res<GpuMemoryCounter>,
    mut bind_groups: ResMut<FireBillboardBindGroups>,
) {
    bind_groups.view = view_uniforms.uniforms.binding().map(|binding| {
        device.create_bind_group(
            "fire_billboard_view_bind_group",
            &pipeline_cache.get_bind_group_layout(&pipeline.view_layout),
            &BindGroupEntries::single(binding),
        )
    });
    let alloc = Allocator::new(&device, &counter);
    let layout = pipeline_cache.get_bind_group_layout(&pipeline.volume_layout);
    let look = &appearance.0;
    // Each volume keeps its uniform buffer from frame to frame; only its contents are written.
    let mut previous = std::mem::take(&mut bind_groups.volumes);
    for (&entity, volume) in &frame.volumes {
        let source: Option<(&Buffer, u32)> = gpu
            .as_ref()
            .and_then(|gpu| gpu.volumes.get(&entity))
            .map(|v| (v.particles(), v.particle_count()))
            .or_else(|| {
                cpu.as_ref()
                    .and_then(|cpu| cpu.buffers.get(&entity))
                    .map(|(buffer, count)| (&**buffer, *count))
            });
        let Some((particles, count)) = source else {
            continue;
        };
        let (kept_uniform, kept_emission) = match previous.remove(&entity) {
            Some(kept) => (Some(kept.uniform), Some(kept.emission)),
            None => (None, None),
        };
        let temperatures = palette_temperatures(volume);
        let emission = kept_emission
            .filter(|table| table.temperatures == temperatures && table.palette == look.palette)
            .unwrap_or_else(|| EmissionTable::new(&look.palette, temperatures));
        let params = billboard_params(volume, look, &emission);
        let uniform = match kept_uniform {
            Some(uniform) => {
                queue.write_buffer(&uniform, 0, bytemuck::bytes_of(&params));
                uniform
            }
            None => alloc.uniform("fire_billboard_params", bytemuck::bytes_of(&params)),
        };
        let bind_group = device.create_bind_group(
            "fire_billboard_volume_bind_group",
            &layout,
            &BindGroupEntries::sequential((
                uniform.as_entire_binding(),
                particles.as_entire_binding(),
            )),
        );
        bind_groups.volumes.insert(
            entity,
            VolumeBillboards {
                bind_group,
                count,
                uniform,
                emission,
            },
        );
    }
}

/// Keeps each volume's `Aabb` (in its local space) the box its billboards can cover: the
/// volume's box grown by half a billboard, since hot air anywhere in it may be drawn, not
/// only the flame. Bevy's visibility culls the volume by it, per view (`PostUpdate`, before
/// the visibility check).
#[allow(clippy::type_complexity)]
pub fn update_fire_volume_bounds(
    mut commands: Commands,
    appearance: Res<FireAppearance>,
    global: Res<crate::ActiveFireSettings>,
    volumes: Query<(
        Entity,
        Ref<FireVolume>,
        Ref<GlobalTransform>,
        crate::settings::VolumeSettings,
        Option<&Aabb>,
    )>,
) {
    let everything = appearance.is_changed() || global.is_changed();
    for (entity, volume, transform, own, known) in &volumes {
        let stale = everything
            || known.is_none()
            || own.changed()
            || volume.is_changed()
            || transform.is_changed();
        if !stale {
            continue;
        }
        let Some(settings) = own.get(&global) else {
            continue;
        };
        let billboard = appearance.billboard_spacings.max(0.0) * settings.rest_spacing();
        // The margin is in world units; the box is scaled by the transform.
        let scale = transform.scale().abs().max(Vec3::splat(f32::EPSILON));
        let half = 0.5 * volume.size.abs() + 0.5 * billboard / scale;
        let bounds = Aabb::from_min_max(-half, half);
        if half.is_finite() && known != Some(&bounds) {
            commands.entity(entity).try_insert(bounds);
        }
    }
}

/// Fire draws queued last frame for each camera (its main-world entity): the volumes its
/// view sees, after Bevy's visibility (`Visibility`, `RenderLayers`, frustum culling).
/// A render-world resource, for tools and tests.
#[derive(Resource, Clone, Debug, Default)]
pub struct QueuedFireDraws {
    /// Draws per camera.
    pub per_camera: HashMap<Entity, u32>,
}

/// Queues one billboard draw per volume that a 3D view sees in its transparent phase
/// (`Queue`).
#[allow(clippy::too_many_arguments)]
pub fn queue_fire_billboards(
    draw_functions: Res<DrawFunctions<Transparent3d>>,
    pipeline: Res<FireBillboardPipeline>,
    mut pipelines: ResMut<SpecializedRenderPipelines<FireBillboardPipeline>>,
    pipeline_cache: Res<PipelineCache>,
    mut phases: ResMut<ViewSortedRenderPhases<Transparent3d>>,
    views: Query<(
        &ExtractedView,
        &Msaa,
        &RenderVisibleEntities,
        Has<DepthPrepass>,
    )>,
    frame: Res<ExtractedFireFrame>,
    appearance: Res<ExtractedFireAppearance>,
    mut queued: ResMut<QueuedFireDraws>,
) {
    queued.per_camera.clear();
    let Some(draw) = draw_functions.read().get_id::<DrawFireBillboards>() else {
        return;
    };
    for (view, msaa, visible, depth_prepass) in &views {
        let Some(phase) = phases.get_mut(&view.retained_view_entity) else {
            continue;
        };
        let draws = queued
            .per_camera
            .entry(view.retained_view_entity.main_entity.id())
            .or_default();
        let Some(visible) = visible.get::<FireVolume>() else {
            continue;
        };
        let key = FireBillboardKey {
            format: view.target_format,
            samples: msaa.samples(),
            soft: depth_prepass && appearance.0.soft_particle_spacings > 0.0,
        };
        let id = pipelines.specialize(&pipeline_cache, &pipeline, key);
        for (_, main) in &visible.entities_cpu_culling {
            let entity = main.id();
            let Some(volume) = frame.volumes.get(&entity) else {
                continue;
            };
            *draws += 1;
            phase.add_transient(Transparent3d {
                sorting_info: TransparentSortingInfo3d::Sorted {
                    mesh_center: volume.world_from_volume.w_axis.truncate(),
                    depth_bias: 0.0,
                },
                distance: 0.0,
                pipeline: id,
                // Volumes have no render-world entity: the draw finds its buffers by the
                // main-world one.
                entity: (Entity::PLACEHOLDER, MainEntity::from(entity)),
                draw_function: draw,
                batch_range: 0..1,
                extra_index: PhaseItemExtraIndex::None,
                indexed: false,
            });
        }
    }
}

/// The render commands of one volume's billboards.
pub type DrawFireBillboards = (
    SetItemPipeline,
    SetFireViewBindGroup<0>,
    SetFireViewDepthBindGroup<2>,
    DrawFireParticles<1>,
);

/// Binds the view's depth prepass where soft particles read it (the views whose pipeline is
/// the soft one).
pub struct SetFireViewDepthBindGroup<const I: usize>;

impl<P: PhaseItem, const I: usize> RenderCommand<P> for SetFireViewDepthBindGroup<I> {
    type Param = ();
    type ViewQuery = Option<Read<FireViewDepth>>;
    type ItemQuery = ();

    fn render<'w>(
        _item: &P,
        depth: ROQueryItem<'w, '_, Self::ViewQuery>,
        _entity: Option<()>,
        _param: SystemParamItem<'w, '_, Self::Param>,
        pass: &mut TrackedRenderPass<'w>,
    ) -> RenderCommandResult {
        if let Some(depth) = depth {
            pass.set_bind_group(I, &depth.0, &[]);
        }
        RenderCommandResult::Success
    }
}

/// Binds the view uniform at its dynamic offset.
pub struct SetFireViewBindGroup<const I: usize>;

impl<P: PhaseItem, const I: usize> RenderCommand<P> for SetFireViewBindGroup<I> {
    type Param = SRes<FireBillboardBindGroups>;
    type ViewQuery = Read<ViewUniformOffset>;
    type ItemQuery = ();

    fn render<'w>(
        _item: &P,
        offset: ROQueryItem<'w, '_, Self::ViewQuery>,
        _entity: Option<()>,
        bind_groups: SystemParamItem<'w, '_, Self::Param>,
        pass: &mut TrackedRenderPass<'w>,
    ) -> RenderCommandResult {
        let Some(view) = bind_groups.into_inner().view.as_ref() else {
            return RenderCommandResult::Skip;
        };
        pass.set_bind_group(I, view, &[offset.offset]);
        RenderCommandResult::Success
    }
}

/// Binds a volume's particles and draws six vertices per particle.
pub struct DrawFireParticles<const I: usize>;

impl<P: PhaseItem, const I: usize> RenderCommand<P> for DrawFireParticles<I> {
    type Param = SRes<FireBillboardBindGroups>;
    type ViewQuery = ();
    type ItemQuery = ();

    fn render<'w>(
        item: &P,
        _view: (),
        _entity: Option<()>,
        bind_groups: SystemParamItem<'w, '_, Self::Param>,
        pass: &mut TrackedRenderPass<'w>,
    ) -> RenderCommandResult {
        let Some(volume) = bind_groups
            .into_inner()
            .volumes
            .get(&item.main_entity().id())
        else {
            return RenderCommandResult::Skip;
        };
        pass.set_bind_group(I, &volume.bind_group, &[]);
        pass.draw(0..6, 0..volume.count);
        RenderCommandResult::Success
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ConfigProblem;

    #[test]
    fn the_default_appearance_is_valid_and_bad_fields_are_named() {
        assert_eq!(FireAppearance::default().validate(), Ok(()));
        let error = FireAppearance {
            flame_opacity: 1.5,
            ..default()
        }
        .validate()
        .unwrap_err();
        assert_eq!(
            (error.owner, error.field),
            ("FireAppearance", "flame_opacity")
        );
        let error = FireAppearance {
            palette: FirePalette::Ramp {
                core_color: LinearRgba::rgb(f32::NAN, 1.0, 1.0),
                flame_color: LinearRgba::RED,
                hot_air_color: LinearRgba::RED,
                hot_air_opacity: 0.5,
            },
            ..default()
        }
        .validate()
        .unwrap_err();
        assert_eq!(error.field, "palette.core_color");
        assert_eq!(error.problem, ConfigProblem::NotFinite);
        let error = FireAppearance {
            palette: FirePalette::Blackbody { brightness: -1.0 },
            ..default()
        }
        .validate()
        .unwrap_err();
        assert_eq!(error.field, "palette.brightness");
    }
}
