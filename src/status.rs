//! [`FireVolumeStatus`]: whether a volume is simulated, why not, and how often it had to be
//! refilled. It owns the one lifecycle policy both backends follow: a volume is checked
//! against its settings in [`FireSystems::Configure`](crate::FireSystems::Configure)
//! ([`check_fire_volumes`]), refused with the reason a game can read (and logged once per
//! reason, as a warning), filled when it is new or its value changes, and refilled, with an
//! error and a count, when its particles went non-finite.

use crate::settings::{ActiveFireSettings, ConfigError, VolumeFireSettings, VolumeSettings};
use crate::volume::{FireVolume, check_volume_transform};
use bevy::prelude::*;
use std::fmt;
use std::sync::atomic::{AtomicU64, Ordering};

/// A number for each filling of a volume's particles, on either backend, larger than every
/// one before, so that results taken from particles since replaced can be told apart.
pub(crate) fn next_generation() -> u64 {
    static NEXT: AtomicU64 = AtomicU64::new(0);
    NEXT.fetch_add(1, Ordering::Relaxed)
}

/// Why a [`FireVolume`] is not simulated.
#[derive(Clone, Debug, PartialEq)]
pub enum VolumeRefusal {
    /// Its size, budget or transform, or its own [`VolumeFireSettings`], are impossible (on
    /// every backend).
    Config(ConfigError),
    /// It needs more of the device than the device has (the GPU backend).
    Device(DeviceLimit),
    /// A particle of its [`FireParticleUpload`](crate::FireParticleUpload) is
    /// impossible; the upload is not applied.
    Upload(UploadError),
}

impl fmt::Display for VolumeRefusal {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            VolumeRefusal::Config(error) => error.fmt(f),
            VolumeRefusal::Device(limit) => limit.fmt(f),
            VolumeRefusal::Upload(error) => error.fmt(f),
        }
    }
}

impl std::error::Error for VolumeRefusal {}

/// A device limit a volume would pass: what it needs, how much, and how much the device has.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct DeviceLimit {
    /// What it needs, e.g. `"bytes in the particle buffer's binding"`.
    pub what: &'static str,
    /// The wgpu limit it is held to, e.g. `"max_storage_buffer_binding_size"`.
    pub limit_name: &'static str,
    /// How much it needs.
    pub needed: u64,
    /// The most the device allows.
    pub limit: u64,
}

impl fmt::Display for DeviceLimit {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "the volume needs {} {}, more than this device's {} of {}",
            self.needed, self.what, self.limit_name, self.limit
        )
    }
}

impl std::error::Error for DeviceLimit {}

/// An impossible particle in an upload: which one, and what is wrong with it.
#[derive(Clone, Debug, PartialEq)]
pub struct UploadError {
    /// Its index in the upload.
    pub particle: usize,
    /// The field and why.
    pub error: ConfigError,
}

impl fmt::Display for UploadError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} (particle {})", self.error, self.particle)
    }
}

impl std::error::Error for UploadError {}

/// What became of a [`FireVolume`]: whether it is simulated, why not, and how many times its
/// particles went non-finite and it was refilled at rest. Added with every volume and kept by
/// the plugin on either backend; games read it (a refill is a fire that went out and
/// restarted, which a player sees), and so do tests.
#[derive(Component, Clone, Debug, Default, PartialEq)]
pub struct FireVolumeStatus {
    /// Why its settings, size or transform refuse it ([`check_fire_volumes`]).
    config: Option<ConfigError>,
    /// Why the backend running it refuses it (the device, an upload).
    backend: Option<VolumeRefusal>,
    refills: u32,
    /// The GPU buffers' generation whose corruption was last counted, so a second report
    /// from the same buffers is not a second refill.
    refilled_generation: Option<u64>,
}

impl FireVolumeStatus {
    /// Whether the volume is simulated (it may still be waiting for its first step).
    pub fn is_running(&self) -> bool {
        self.config.is_none() && self.backend.is_none()
    }

    /// Why the volume is not simulated, if it is not.
    pub fn refusal(&self) -> Option<VolumeRefusal> {
        self.config
            .clone()
            .map(VolumeRefusal::Config)
            .or_else(|| self.backend.clone())
    }

    /// How many times its particles went non-finite and it was refilled at rest. Every input
    /// is checked, so anything but 0 is a bug worth reporting.
    pub fn refills(&self) -> u32 {
        self.refills
    }

    /// The refusal from its settings, size or transform, if any.
    pub(crate) fn config_refusal(&self) -> Option<&ConfigError> {
        self.config.as_ref()
    }

    /// Counts a refill of the volume's particles (`generation` names the GPU buffers that went
    /// bad, so that two reports of them count once), with an error: only a bug gets here.
    pub(crate) fn record_refill(&mut self, entity: Entity, generation: Option<u64>) {
        if generation.is_some() && generation == self.refilled_generation {
            return;
        }
        self.refilled_generation = generation;
        self.refills += 1;
        error!(
            "a particle of {entity} became non-finite; the volume is refilled at rest \
             (refill {})",
            self.refills
        );
    }
}

/// Records the verdict of the backend running `entity` in its `status`, warning once each
/// time it changes to a refusal; an unchanged verdict leaves the component unchanged.
pub(crate) fn set_backend_refusal(
    status: &mut Mut<FireVolumeStatus>,
    entity: Entity,
    refusal: Option<VolumeRefusal>,
) {
    if same_reason(status.backend.as_ref(), refusal.as_ref()) {
        return;
    }
    if let Some(refusal) = &refusal {
        warn!("{refusal} on {entity}; the volume is not simulated");
    }
    status.backend = refusal;
}

/// Whether two refusals are the same reason, comparing as they read (so that a NaN value,
/// which never equals itself, is the same reason as the last NaN).
fn same_reason(a: Option<&impl fmt::Display>, b: Option<&impl fmt::Display>) -> bool {
    match (a, b) {
        (None, None) => true,
        (Some(a), Some(b)) => a.to_string() == b.to_string(),
        _ => false,
    }
}

/// Checks every volume against the settings it runs with, its transform and its own
/// settings, into its [`FireVolumeStatus`] (`FireSystems::Configure`, once the settings are
/// applied): a refusal is warned of once per reason, and a volume refused here is simulated by
/// neither backend.
#[allow(clippy::type_complexity)]
pub fn check_fire_volumes(
    global: Res<ActiveFireSettings>,
    mut volumes: Query<(
        Entity,
        &FireVolume,
        &GlobalTransform,
        VolumeSettings,
        Option<&VolumeFireSettings>,
        &mut FireVolumeStatus,
    )>,
) {
    for (entity, volume, transform, own, own_settings, mut status) in &mut volumes {
        let settings = own.get(&global);
        let verdict = match (settings, own_settings) {
            (Some(settings), _) => check_volume_transform(transform)
                .and_then(|()| volume.in_world(transform).validate(settings))
                .err(),
            // Its own settings have never been valid: the reason is theirs (and
            // `apply_volume_fire_settings` has reported it).
            (None, Some(own_settings)) => own_settings.validate().err(),
            (None, None) => None,
        };
        if same_reason(status.config.as_ref(), verdict.as_ref()) {
            continue;
        }
        if let (Some(error), Some(_)) = (&verdict, settings) {
            warn!("{error} on {entity}; the volume is not simulated");
        }
        status.config = verdict;
    }
}
