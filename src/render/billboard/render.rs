//! The billboards in the render world: the pipeline, each volume's bind groups and uniform
//! (`PrepareBindGroups`), the CPU backend's particle uploads, the draws queued into the
//! transparent 3D phase and the render commands that issue them.

use super::*;

/// The billboard pipeline's layouts and shader.
#[derive(Resource)]
pub struct FireBillboardPipeline {
    view_layout: BindGroupLayoutDescriptor,
    volume_layout: BindGroupLayoutDescriptor,
    /// The depth prepass's texture, single-sampled and multisampled.
    depth_layouts: [BindGroupLayoutDescriptor; 2],
    shader: Handle<Shader>,
}

/// What the billboard pipeline is specialised on: the view's target, whether it reads the
/// view's depth prepass (soft particles), and whether it draws the smoke.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct FireBillboardKey {
    format: TextureFormat,
    samples: u32,
    soft: bool,
    smoke: bool,
}

/// Draws smoke over what is behind it: premultiplied colour over the scene, by its opacity.
pub(super) const SMOKE_OVER: BlendState = BlendState {
    color: BlendComponent {
        src_factor: BlendFactor::One,
        dst_factor: BlendFactor::OneMinusSrcAlpha,
        operation: BlendOperation::Add,
    },
    alpha: BlendComponent {
        src_factor: BlendFactor::Zero,
        dst_factor: BlendFactor::One,
        operation: BlendOperation::Add,
    },
};

/// Adds a source's light to what is already there, so order does not matter.
pub(super) const ADDITIVE: BlendState = BlendState {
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
        let mut vertex_defs = crate::render::pipelines::fire_shader_defs();
        if key.smoke {
            vertex_defs.push("SMOKE".into());
        }
        let mut shader_defs = vertex_defs.clone();
        if key.soft {
            let multisampled = key.samples > 1;
            layout.push(self.depth_layouts[usize::from(multisampled)].clone());
            shader_defs.push("SOFT_PARTICLES".into());
            if multisampled {
                shader_defs.push("MULTISAMPLED".into());
            }
        }
        RenderPipelineDescriptor {
            label: Some(Cow::Borrowed(if key.smoke {
                "fire_smoke_billboards"
            } else {
                "fire_billboards"
            })),
            layout,
            vertex: VertexState {
                shader: self.shader.clone(),
                shader_defs: vertex_defs,
                entry_point: Some(Cow::Borrowed("vertex")),
                ..default()
            },
            fragment: Some(FragmentState {
                shader: self.shader.clone(),
                shader_defs,
                entry_point: Some(Cow::Borrowed("fragment")),
                targets: vec![Some(ColorTargetState {
                    format: key.format,
                    blend: Some(if key.smoke { SMOKE_OVER } else { ADDITIVE }),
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
impl FromWorld for FireBillboardPipeline {
    fn from_world(world: &mut World) -> Self {
        let asset_server = world.resource::<AssetServer>();
        FireBillboardPipeline {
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
            shader: load_embedded_asset!(asset_server, "billboard.wgsl"),
        }
    }
}

/// The particles of a volume simulated on the CPU, uploaded on the frames it steps so the
/// same pipeline draws them: a component of its render entity.
#[derive(Component)]
pub struct CpuParticleBuffer {
    buffer: TrackedBuffer,
    count: u32,
}

/// Uploads the CPU backend's particles (`PrepareResources`).
pub fn prepare_cpu_particle_buffers(
    mut commands: Commands,
    mut volumes: Query<(Entity, &ExtractedFireVolume, Option<&mut CpuParticleBuffer>)>,
    device: Res<RenderDevice>,
    queue: Res<RenderQueue>,
    counter: Res<GpuMemoryCounter>,
) {
    let alloc = Allocator::new(&device, &counter);
    for (entity, volume, mut uploaded) in &mut volumes {
        if !volume.cpu_simulated {
            if uploaded.is_some() {
                commands.entity(entity).remove::<CpuParticleBuffer>();
            }
            continue;
        }
        // The last particles sent are drawn until the volume steps again.
        let Some(particles) = &volume.cpu_particles else {
            continue;
        };
        let bytes = (particles.len() * size_of::<GpuParticle>()) as u64;
        let count = particles.len() as u32;
        match uploaded.as_deref_mut() {
            Some(uploaded) if uploaded.buffer.size() >= bytes.max(16) => {
                queue.write_buffer(&uploaded.buffer, 0, bytemuck::cast_slice(particles));
                uploaded.count = count;
            }
            _ => {
                let buffer = alloc.zeroed(
                    "fire_cpu_particles",
                    bytes.next_power_of_two(),
                    BufferUsages::STORAGE | BufferUsages::COPY_DST,
                );
                queue.write_buffer(&buffer, 0, bytemuck::cast_slice(particles));
                commands
                    .entity(entity)
                    .insert(CpuParticleBuffer { buffer, count });
            }
        }
    }
}

/// One volume's billboards, ready to draw: a component of its render entity.
#[derive(Component)]
pub struct VolumeBillboards {
    bind_group: BindGroup,
    count: u32,
    uniform: TrackedBuffer,
    /// The palette sampled at the volume's temperatures, kept until either changes.
    emission: EmissionTable,
}

/// The view's bind group of this frame's draw.
#[derive(Resource, Default)]
pub struct FireBillboardBindGroups {
    view: Option<BindGroup>,
}

/// A view's depth prepass, bound for soft particles.
#[derive(Component)]
pub struct FireViewDepth(pub(super) BindGroup);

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

/// The burn rate, 1/s (the share of a particle's mass burnt a second), at which burning gas
/// glows the reaction colour in full: a candle's burning gas is past it at its base.
const FULL_GLOW_BURN_RATE: f32 = 10.0;

/// A volume's heat sources: the source boxes that hold the air at a temperature (not the
/// wicks, which heat it at a rate).
fn heat_sources(volume: &ExtractedFireVolume) -> impl Iterator<Item = &GpuSourceBox> {
    volume
        .sources
        .iter()
        .filter(|source| source.is_heat_source())
}

/// The temperatures a volume's palette spans: its ambient air, its flame threshold, and its
/// hottest heat source, and at least its settings' heat source temperature or, in a volume
/// with fuel sources, its fuel's
/// [`flame_temperature`](crate::sim::combustion::Combustion::flame_temperature) (a match held
/// to a wick does not change the palette).
pub(super) fn palette_temperatures(volume: &ExtractedFireVolume) -> PaletteTemperatures {
    let base = if volume.sources.iter().any(GpuSourceBox::is_fuel_source) {
        volume.settings.combustion.flame_temperature
    } else {
        volume.settings.heat_source_temperature
    };
    PaletteTemperatures {
        ambient: volume.params.ambient_temperature,
        flame_threshold: volume.params.flame_threshold,
        hottest: heat_sources(volume)
            .map(|heat| heat.temperature)
            .fold(base, f32::max),
    }
}

/// A volume's billboard uniform: its frame, the look's colours scaled by its opacity and its
/// share of a tuned particle's light ([`FireSettings::tuned_spacing`]), the
/// reaction zones over its heat sources (their up is against its buoyancy), the lights on its
/// smoke, and the billboards' sizes in its spacings.
pub(super) fn billboard_params(
    volume: &ExtractedFireVolume,
    look: &FireAppearance,
    emission: &EmissionTable,
    lights: &ExtractedSmokeLights,
) -> GpuBillboardParams {
    let (smoke_lights, smoke_light_count) =
        lights.brightest_at(volume.world_from_volume.transform_point3(Vec3::ZERO));
    // A finer fire's billboards overlap more deeply: each draws its share of a tuned one.
    let depth_share = volume.settings.rest_spacing() / volume.settings.tuned_spacing;
    let opacity = look.flame_opacity * depth_share;
    let up = -Vec3::from_array(volume.params.buoyancy);
    let up = up.try_normalize().unwrap_or(Vec3::Y);
    let mut reaction_zones = [GpuReactionZone::default(); MAX_REACTION_ZONES];
    let mut count = 0;
    for (zone, heat) in reaction_zones.iter_mut().zip(&volume.sources) {
        *zone = GpuReactionZone::new(heat, up);
        count += 1;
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
        reaction_zone_count: count,
        smoke_color: look.smoke_color.to_f32_array(),
        smoke_uniform_light: lights.uniform.extend(0.0).to_array(),
        smoke_lights,
        smoke_light_count,
        smoke_absorption: look.smoke_absorption() * depth_share,
        full_glow_heat_release: volume.settings.combustion.heat_of_combustion * FULL_GLOW_BURN_RATE,
        padding: 0.0,
    }
}

/// Builds the view bind group and each volume's billboard bind group (`PrepareBindGroups`).
#[allow(clippy::too_many_arguments, clippy::type_complexity)]
pub fn prepare_fire_billboards(
    mut commands: Commands,
    mut volumes: Query<(
        Entity,
        &ExtractedFireVolume,
        Option<&GpuFireVolume>,
        Option<&CpuParticleBuffer>,
        Option<&mut VolumeBillboards>,
    )>,
    appearance: Res<ExtractedFireAppearance>,
    lights: Res<ExtractedSmokeLights>,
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
    for (entity, volume, gpu, cpu, mut billboards) in &mut volumes {
        let source = gpu
            .map(|v| (v.particles(), v.particle_count()))
            .or_else(|| cpu.map(|cpu| (&*cpu.buffer, cpu.count)));
        let Some((particles, count)) = source else {
            if billboards.is_some() {
                commands.entity(entity).remove::<VolumeBillboards>();
            }
            continue;
        };
        let temperatures = palette_temperatures(volume);
        let bind_group = |uniform: &Buffer| {
            device.create_bind_group(
                "fire_billboard_volume_bind_group",
                &layout,
                &BindGroupEntries::sequential((
                    uniform.as_entire_binding(),
                    particles.as_entire_binding(),
                )),
            )
        };
        let Some(kept) = billboards.as_deref_mut() else {
            let emission = EmissionTable::new(&look.palette, temperatures);
            let params = billboard_params(volume, look, &emission, &lights);
            let uniform = alloc.uniform("fire_billboard_params", bytemuck::bytes_of(&params));
            commands.entity(entity).insert(VolumeBillboards {
                bind_group: bind_group(&uniform),
                count,
                uniform,
                emission,
            });
            continue;
        };
        // The uniform buffer and the sampled palette are kept from frame to frame; the
        // palette is sampled again only when it or the volume's temperatures change.
        if kept.emission.temperatures != temperatures || kept.emission.palette != look.palette {
            kept.emission = EmissionTable::new(&look.palette, temperatures);
        }
        let params = billboard_params(volume, look, &kept.emission, &lights);
        queue.write_buffer(&kept.uniform, 0, bytemuck::bytes_of(&params));
        kept.bind_group = bind_group(&kept.uniform);
        kept.count = count;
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
        Entity,
        &ExtractedView,
        &Msaa,
        &RenderVisibleEntities,
        Has<DepthPrepass>,
    )>,
    volumes: Query<&ExtractedFireVolume>,
    appearance: Res<ExtractedFireAppearance>,
    mut queued: ResMut<QueuedFireDraws>,
    mut commands: Commands,
) {
    queued.per_camera.clear();
    let Some(draw) = draw_functions.read().get_id::<DrawFireBillboards>() else {
        return;
    };
    for (view_entity, view, msaa, visible, depth_prepass) in &views {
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
        let key = |smoke| FireBillboardKey {
            format: view.target_format,
            samples: msaa.samples(),
            soft: depth_prepass && appearance.0.soft_particle_spacings > 0.0,
            smoke,
        };
        let id = pipelines.specialize(&pipeline_cache, &pipeline, key(false));
        // The smoke is drawn by the same item, in its own pipeline, before the flame: a sorted
        // phase keeps one item an entity.
        let smoke = (appearance.0.smoke_opacity > 0.0)
            .then(|| pipelines.specialize(&pipeline_cache, &pipeline, key(true)));
        commands
            .entity(view_entity)
            .insert(FireSmokePipeline(smoke));
        for &(entity, main) in &visible.entities_cpu_culling {
            let Ok(volume) = volumes.get(entity) else {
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
                entity: (entity, main),
                draw_function: draw,
                batch_range: 0..1,
                extra_index: PhaseItemExtraIndex::None,
                indexed: false,
            });
        }
    }
}

/// The smoke pipeline of a view's billboards (`None` while smoke is not drawn): a component
/// of the view.
#[derive(Component)]
pub struct FireSmokePipeline(Option<CachedRenderPipelineId>);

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

impl<P: CachedRenderPipelinePhaseItem, const I: usize> RenderCommand<P> for DrawFireParticles<I> {
    type Param = SRes<PipelineCache>;
    type ViewQuery = Option<Read<FireSmokePipeline>>;
    type ItemQuery = Read<VolumeBillboards>;

    fn render<'w>(
        item: &P,
        smoke: Option<&'w FireSmokePipeline>,
        volume: Option<&'w VolumeBillboards>,
        cache: SystemParamItem<'w, '_, Self::Param>,
        pass: &mut TrackedRenderPass<'w>,
    ) -> RenderCommandResult {
        let Some(volume) = volume else {
            return RenderCommandResult::Skip;
        };
        pass.set_bind_group(I, &volume.bind_group, &[]);
        let cache = cache.into_inner();
        let smoke = smoke
            .and_then(|smoke| smoke.0)
            .and_then(|id| cache.get_render_pipeline(id));
        // The smoke over what is behind it, then the flame's light over both (the pipelines
        // share their layouts, so the bind groups stay bound).
        if let (Some(smoke), Some(flame)) =
            (smoke, cache.get_render_pipeline(item.cached_pipeline()))
        {
            pass.set_render_pipeline(smoke);
            pass.draw(0..6, 0..volume.count);
            pass.set_render_pipeline(flame);
        }
        pass.draw(0..6, 0..volume.count);
        RenderCommandResult::Success
    }
}
