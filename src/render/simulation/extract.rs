//! What crosses from the main world each frame: every volume's [`FireVolumeInputs`] in the
//! GPU's layout, when it changed, and its steps, onto the volume's render entity.

use super::*;

/// One volume's inputs: its [`FireVolumeInputs`] in the GPU's layout, and this frame's steps.
/// A component of the volume's render entity, updated in place by `extract_fire_volumes`
/// with what changed; the render world's other state of the volume lives beside it
/// ([`FireVolumeRenderState`]).
#[derive(Component)]
pub struct ExtractedFireVolume {
    /// Whether the inputs below were copied this frame (they changed, or the volume is new),
    /// so the render world rewrites its uniforms.
    pub inputs_changed: bool,
    /// How many times its inputs have been copied: once when it was first extracted, and once
    /// each frame they changed since.
    pub copies: u64,
    /// Solver steps it runs this frame ([`FireClock::steps_this_frame`]).
    pub steps: u32,
    /// How long each is ([`FireClock::step_length`]).
    pub step_length: f32,
    /// The settings it runs with (its own, or the global ones).
    pub settings: FireSettings,
    /// The volume as simulated, its size in world units ([`FireVolume::in_world`]); a change
    /// refills it.
    pub volume: FireVolume,
    /// The uniform of this frame, less the particle count and grid the render world knows.
    pub params: GpuSimParams,
    /// The enabled heat sources in the volume's frame.
    pub sources: Vec<GpuSourceBox>,
    /// The wind zones that reach the volume, in its frame.
    pub wind_zones: Vec<GpuWindZone>,
    /// Its solids, sampled into boundary particles ([`VolumeSolids`](crate::VolumeSolids)).
    pub solids: Option<Arc<SolidBoundary>>,
    /// Particles the game uploaded, if any.
    pub upload: Option<Arc<Vec<GpuParticle>>>,
    /// Whether the game asked for the particles this frame.
    pub readback: bool,
    /// The volume's [`simulation_frame`](crate::volume::simulation_frame): its rotation and
    /// translation.
    pub world_from_volume: Mat4,
    /// Whether the CPU backend simulates this volume.
    pub cpu_simulated: bool,
    /// Its particles, on frames where the CPU backend stepped or refilled it (for drawing;
    /// the last ones sent are drawn until then).
    pub cpu_particles: Option<Vec<GpuParticle>>,
}

/// Copies what changed of the fire's inputs out of the main world onto each volume's render
/// entity (`ExtractSchedule`): its step count every frame; its [`FireVolumeInputs`] and upload
/// when they changed. A volume that is gone, refused in its [`FireVolumeStatus`], or whose own
/// settings have never been valid loses its [`FireVolumeRenderState`], which frees its
/// buffers. Particles cross only where the game uploads them, or where the CPU backend
/// simulates them (to be drawn).
#[allow(clippy::type_complexity)]
pub fn extract_fire_volumes(
    mut commands: Commands,
    mut known: Query<(Entity, &MainEntity, &mut ExtractedFireVolume)>,
    global: Extract<Res<ActiveFireSettings>>,
    volumes: Extract<
        Query<
            (
                RenderEntity,
                Ref<FireVolumeInputs>,
                Option<Ref<FireParticleUpload>>,
                Has<ReadbackFireParticles>,
                Option<Ref<CpuSimulation>>,
                &FireClock,
                VolumeSettings,
                &FireVolumeStatus,
            ),
            With<FireVolume>,
        >,
    >,
) {
    for (render_entity, main, _) in &known {
        let live = volumes
            .get(main.id())
            .is_ok_and(|(.., own, status)| is_live(&own, status, &global));
        if !live {
            commands
                .entity(render_entity)
                .remove::<FireVolumeRenderState>();
        }
    }
    for volume in &volumes {
        if !is_live(&volume.6, volume.7, &global) {
            continue;
        }
        let (render_entity, inputs, upload, readback, cpu, clock, ..) = volume;
        // A CPU simulation changes when it steps or is refilled: only then are its particles
        // worth sending to be drawn.
        let cpu_particles = cpu
            .as_ref()
            .filter(|cpu| cpu.is_changed())
            .map(|cpu| GpuParticle::from_particles(cpu.solver().particles()));
        let changed = inputs.is_changed() || upload.as_ref().is_some_and(|u| u.is_changed());
        let known = known.get_mut(render_entity).ok().map(|(.., known)| known);
        let copies = match known {
            Some(mut known) if !changed => {
                known.inputs_changed = false;
                known.steps = clock.steps_this_frame();
                known.step_length = clock.step_length();
                known.readback = readback;
                known.cpu_simulated = cpu.is_some();
                known.cpu_particles = cpu_particles;
                continue;
            }
            Some(known) => known.copies + 1,
            None => 1,
        };
        let volume = &inputs.volume;
        let domain = volume.boundary.domain(volume.size);
        commands.entity(render_entity).insert(ExtractedFireVolume {
            inputs_changed: true,
            copies,
            steps: clock.steps_this_frame(),
            step_length: clock.step_length(),
            settings: inputs.settings.clone(),
            params: GpuSimParams::new(&inputs.params, &inputs.settings, &domain),
            volume: volume.clone(),
            sources: inputs.sources.iter().map(GpuSourceBox::from).collect(),
            wind_zones: inputs.wind_zones.iter().map(GpuWindZone::from).collect(),
            solids: inputs.solids.clone(),
            upload: upload.map(|u| u.particles.clone()),
            readback,
            world_from_volume: Mat4::from(inputs.world_from_sim),
            cpu_simulated: cpu.is_some(),
            cpu_particles,
        });
    }
}

/// Whether a volume is simulated: its settings (its own, or the global ones) are valid and its
/// status refuses nothing of its configuration.
fn is_live(
    own: &VolumeSettingsItem,
    status: &FireVolumeStatus,
    global: &ActiveFireSettings,
) -> bool {
    own.get(global).is_some() && status.config_refusal().is_none()
}
