//! The render-world half of the GPU backend: what is extracted from the main world each
//! frame, the storage buffers each volume owns, and the systems that prepare them, dispatch
//! the substeps and read results back.
//!
//! Per volume the render world keeps a [`GpuFireVolume`] on the volume's render entity: the
//! particles (in cell order after
//! every substep), a second particle buffer the sort scatters into, the grid's cell starts and
//! prefix-sum levels, and the stats reduction's buffers. Only the settings, heat boxes and
//! wind cross from the main world (a few hundred bytes a frame); particles never do, except
//! when a game uploads them ([`FireParticleUpload`]) or asks for them
//! ([`ReadbackFireParticles`]).

mod buffers;
mod dispatch;
mod extract;
mod prepare;
mod readback;
mod state;

pub(crate) use buffers::Allocator;
pub use buffers::TrackedBuffer;
pub use dispatch::{FIRE_GPU_STAGES, simulate_fire};
pub use extract::{ExtractedFireVolume, extract_fire_volumes};
pub use prepare::prepare_fire_buffers;
pub use readback::map_fire_readbacks;
pub use state::{
    GpuFireVolume, MAX_NEIGHBOR_LIST, MIN_NEIGHBOR_LIST, NeighborTable, VolumeRejection,
};
#[allow(unused_imports)]
use {buffers::*, dispatch::*, prepare::*, state::*};

use super::gpu_types::{
    GpuColliders, GpuFlameStats, GpuParticle, GpuScanLevel, GpuSimParams, GpuSourceBox,
    GpuWindZone, GpuWindZones, boundary_particles,
};
use super::pipelines::{
    CELLS_PER_SUPPORT, FirePasses, FirePipelines, PARTICLE_WORKGROUP, SCAN_BLOCK, STATS_BLOCK,
    SimBinding,
};
use super::{
    FireParticleUpload, FireParticlesReadback, FireVolumeRenderState, GpuFireOutbox,
    GpuMemoryCounter, GpuStatsReport, ReadbackFireParticles,
};
use crate::clock::FireClock;
use crate::cpu::CpuSimulation;
use crate::inputs::FireVolumeInputs;
use crate::settings::{ActiveFireSettings, FireSettings, VolumeSettings, VolumeSettingsItem};
use crate::sim::boundary::SolidBoundary;
use crate::sim::fill_around_solids;
use crate::sim::grid::{Domain, UniformGrid};
use crate::status::{DeviceLimit, FireVolumeStatus, VolumeRefusal, next_generation};
use crate::volume::FireVolume;
use bevy::prelude::*;
use bevy::render::Extract;
use bevy::render::diagnostic::{DiagnosticsRecorder, RecordDiagnostics};
use bevy::render::render_resource::{
    BindGroup, BindGroupEntries, BindGroupEntry, Buffer, BufferDescriptor, BufferInitDescriptor,
    BufferUsages, ComputePass, ComputePassDescriptor, ComputePipeline, MapMode, PipelineCache,
    PollType, WgpuLimits,
};
use bevy::render::renderer::{RenderContext, RenderDevice, RenderQueue};
use bevy::render::sync_world::{MainEntity, RenderEntity};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

#[cfg(test)]
mod tests {
    use super::*;

    fn binding_of(bytes: u64) -> WgpuLimits {
        WgpuLimits {
            max_storage_buffer_binding_size: bytes,
            ..WgpuLimits::default()
        }
    }

    #[test]
    fn boundary_particles_that_would_outgrow_the_sorted_binding_refuse_the_volume() {
        let particle = size_of::<GpuParticle>() as u64;
        let cells = UVec3::splat(10);
        // Room for 2,000 particles in a binding: 1,000 of the volume's own and 1,024 boundary
        // particles (the buffer grows to the next power of two) do not fit.
        let limits = binding_of(2_000 * particle);
        assert_eq!(check_volume_fits(1_000, 512, cells, &limits), Ok(()));
        let refused = check_volume_fits(1_000, 1_024, cells, &limits).unwrap_err();
        assert_eq!(refused.limit_name, "max_storage_buffer_binding_size");
        assert_eq!(refused.needed, 2_024 * particle);
        assert!(
            refused.to_string().contains("boundary particles"),
            "{refused}"
        );
    }

    #[test]
    fn neighbour_lists_are_as_long_as_two_pages_the_device_binds_hold_or_not_kept_at_all() {
        // WebGPU's default 128 MiB holds the longest lists for 300,000 particles in one page.
        let table = |n, limits: &WgpuLimits| NeighborTable::new(n, limits);
        assert_eq!(
            table(300_000, &WgpuLimits::default()),
            NeighborTable {
                capacity: MAX_NEIGHBOR_LIST,
                first_page_rows: 1 + MAX_NEIGHBOR_LIST
            }
        );
        // Bindings of 30 rows for 1,000 particles: counts and 29 entries in the first page,
        // 30 more in the second.
        let paged = table(1_000, &binding_of(30 * 4 * 1_000));
        assert_eq!(
            paged,
            NeighborTable {
                capacity: 59,
                first_page_rows: 30
            }
        );
        assert_eq!(paged.page_bytes(1_000), [30 * 4 * 1_000, 30 * 4 * 1_000]);
        // A million particles in lavapipe's 128 MiB: 33 rows a page, lists of 65.
        assert_eq!(table(1_000_000, &binding_of(128 << 20)).capacity, 65);
        // Lists of 39 would overflow nearly everywhere: none.
        let none = table(1_000, &binding_of(20 * 4 * 1_000));
        assert_eq!(
            none,
            NeighborTable {
                capacity: 0,
                first_page_rows: 1
            }
        );
        assert_eq!(none.page_bytes(1_000), [4 * 1_000, 4]);
        assert_eq!(table(0, &WgpuLimits::default()).capacity, MAX_NEIGHBOR_LIST);
    }
}
