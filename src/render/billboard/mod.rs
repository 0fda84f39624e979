//! Drawing the fire: every volume's particles as camera-facing, instanced billboards in one
//! draw call in Bevy's transparent 3D phase, with a vertex shader (`billboard.wgsl`) that reads
//! positions and temperatures straight from the particle storage buffer.
//!
//! [`FireAppearance`] holds the look: the palette (sampled into the emission table of
//! [`super::palette`] whenever it or the volume's temperatures change), the reaction zones'
//! glow, billboard size, opacity and the soft falloff (computed in the shader, so no texture
//! asset is needed); [`smoke_lights`] the scene's lights that light the smoke. Billboards are
//! depth-tested against the scene without writing depth, and blend additively, so overlapping
//! particles give the same image in any draw order. On the CPU backend the particles are
//! uploaded each frame and drawn by the same pipeline.

mod render;
mod smoke_lights;

pub use render::*;
pub use smoke_lights::*;

use super::GpuMemoryCounter;
use super::gpu_types::{
    GpuBillboardParams, GpuParticle, GpuReactionZone, GpuSourceBox, MAX_REACTION_ZONES,
};
use super::palette::{EmissionTable, FirePalette, PaletteTemperatures};
use super::simulation::{Allocator, ExtractedFireVolume, GpuFireVolume, TrackedBuffer};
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
use bevy::render::GpuResourceAppExt;
use bevy::render::render_phase::{
    AddRenderCommand, CachedRenderPipelinePhaseItem, DrawFunctions, PhaseItem, PhaseItemExtraIndex,
    RenderCommand, RenderCommandResult, SetItemPipeline, TrackedRenderPass, ViewSortedRenderPhases,
};
use bevy::render::render_resource::{
    BindGroup, BindGroupEntries, BindGroupLayoutDescriptor, BindGroupLayoutEntries, BlendComponent,
    BlendFactor, BlendOperation, BlendState, Buffer, BufferUsages, CachedRenderPipelineId,
    ColorTargetState, ColorWrites, CompareFunction, DepthStencilState, FragmentState,
    MultisampleState, PipelineCache, RenderPipelineDescriptor, ShaderStages,
    SpecializedRenderPipeline, SpecializedRenderPipelines, TextureFormat, VertexState,
    binding_types::{
        storage_buffer_read_only_sized, texture_depth_2d, texture_depth_2d_multisampled,
        uniform_buffer, uniform_buffer_sized,
    },
};
use bevy::render::renderer::{RenderDevice, RenderQueue};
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
        .init_resource::<ExtractedSmokeLights>()
        .init_gpu_resource::<FireBillboardPipeline>()
        .init_gpu_resource::<FireBillboardBindGroups>()
        .init_resource::<QueuedFireDraws>()
        .init_resource::<SpecializedRenderPipelines<FireBillboardPipeline>>()
        .add_render_command::<Transparent3d, DrawFireBillboards>()
        .add_systems(
            bevy::render::ExtractSchedule,
            (extract_fire_appearance, extract_smoke_lights),
        )
        .add_systems(
            bevy::render::Render,
            (
                (prepare_fire_billboards, prepare_fire_view_depth)
                    .in_set(bevy::render::RenderSystems::PrepareBindGroups),
                queue_fire_billboards.in_set(bevy::render::RenderSystems::Queue),
            ),
        );
    if backend == super::FireBackend::Cpu {
        render_app.add_systems(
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
    /// Opacity of one flame billboard at the fire's tuned spacing, `[0, 1]`: every colour is
    /// scaled by it (and a billboard of a fire refined past its tuned spacing by its share,
    /// [`FireSettings::tuned_spacing`](crate::FireSettings::tuned_spacing)).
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
    /// The smoke's colour, linear: the share of the light falling on it that it scatters
    /// towards the camera, per channel (its albedo). Smoke is lit by the scene's global
    /// ambient light, its directional lights and its brightest point lights at the volume
    /// (up to [`MAX_SMOKE_LIGHTS`](super::gpu_types::MAX_SMOKE_LIGHTS)), as a diffuse surface
    /// facing each light would be, so it looks orange beside a candle and vanishes in the dark.
    /// The default is a pale grey: the trail of a blown-out candle is mostly condensed wax.
    pub smoke_color: LinearRgba,
    /// Opacity of one billboard, at the fire's tuned spacing, of gas that is
    /// [`SMOKE_REFERENCE_FRACTION`] smoke, `[0, 1)`:
    /// gas of smoke fraction `Y` is `1 − (1 − opacity)^(Y / 1 %)` opaque (Beer–Lambert), and 0
    /// draws no smoke.
    pub smoke_opacity: f32,
}

/// The smoke fraction at which a billboard is [`FireAppearance::smoke_opacity`] opaque: 1 %, a
/// blown-out candle's trail.
pub const SMOKE_REFERENCE_FRACTION: f32 = 0.01;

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
            smoke_color: LinearRgba::rgb(0.6, 0.6, 0.6),
            smoke_opacity: 0.15,
        }
    }
}

impl FireAppearance {
    /// Checks every field: finite, non-negative colours and brightness, opacities in `[0, 1]`,
    /// a positive size and softness.
    pub fn validate(&self) -> Result<(), ConfigError> {
        const OWNER: &str = "FireAppearance";
        let mut colors = vec![
            ("reaction_color", self.reaction_color),
            ("smoke_color", self.smoke_color),
        ];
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
        )?;
        check(
            OWNER,
            "smoke_opacity",
            self.smoke_opacity,
            Rule::Range(0.0, 0.999),
        )
    }

    /// [`smoke_opacity`](Self::smoke_opacity) per unit of smoke fraction: the absorption a
    /// billboard's opacity `1 − e^(−absorption·Y)` takes.
    pub fn smoke_absorption(&self) -> f32 {
        -(1.0 - self.smoke_opacity.clamp(0.0, 0.999)).ln() / SMOKE_REFERENCE_FRACTION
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
