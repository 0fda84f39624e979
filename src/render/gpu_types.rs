//! The Rust side of every struct the fire shaders share with the CPU: `#[repr(C)]` and
//! [`Pod`], field for field the WGSL declarations in `common.wgsl`, `scan.wgsl` and
//! `stats.wgsl` (a test parses those files and compares sizes and offsets).

use super::palette::EMISSION_SAMPLES;
use super::simulation::NeighborTable;
use crate::collider::MAX_FIRE_COLLIDERS;
use crate::settings::FireSettings;
use crate::sim::boundary::{SolidBoundary, SolidCollider};
use crate::sim::combustion::Composition;
use crate::sim::grid::Domain;
use crate::sim::{
    FlameSummary, MEASURED_SOURCES, Particles, SourceBox, SourceGas, SphParams, VolumeWindZone,
};
use crate::wind::MAX_WIND_ZONES;
use bevy::math::{Mat4, UVec3, Vec3};
use bytemuck::{Pod, Zeroable};

/// One particle as the GPU stores it (64 bytes): the state the simulation steps and the
/// billboards draw, plus the density, pressure and acceleration of the last step, what it is
/// made of and the heat its burning released.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuParticle {
    /// Volume-local position.
    pub position: [f32; 3],
    /// Temperature, °C.
    pub temperature: f32,
    /// Velocity.
    pub velocity: [f32; 3],
    /// Density of the last step, eq. (8).
    pub density: f32,
    /// Acceleration of the last step, eq. (14).
    pub acceleration: [f32; 3],
    /// Pressure of the last step, eq. (9).
    pub pressure: f32,
    /// Mass fractions of fuel, oxygen and smoke ([`Composition`]).
    pub composition: [f32; 3],
    /// Heat its burning released, W per kg of it, over the last
    /// [`HEAT_RELEASE_TIME`](crate::sim::combustion::HEAT_RELEASE_TIME).
    pub heat_release: f32,
}

impl GpuParticle {
    /// A particle of fresh air at rest.
    pub fn at_rest(position: Vec3, temperature: f32) -> Self {
        Self {
            position: position.to_array(),
            temperature,
            composition: Composition::AIR.to_vec3().to_array(),
            ..Self::default()
        }
    }

    /// What it is made of.
    pub fn composition(&self) -> Composition {
        Composition::from_vec3(Vec3::from_array(self.composition))
    }

    /// The position as a vector.
    pub fn position(&self) -> Vec3 {
        Vec3::from_array(self.position)
    }

    /// The velocity as a vector.
    pub fn velocity(&self) -> Vec3 {
        Vec3::from_array(self.velocity)
    }

    /// The CPU solver's particles in the GPU layout.
    pub fn from_particles(particles: &Particles) -> Vec<Self> {
        (0..particles.len())
            .map(|i| Self {
                position: particles.positions[i].to_array(),
                temperature: particles.temperatures[i],
                velocity: particles.velocities[i].to_array(),
                density: particles.densities[i],
                acceleration: particles.accelerations[i].to_array(),
                pressure: particles.pressures[i],
                composition: particles.compositions[i].to_vec3().to_array(),
                heat_release: particles.heat_releases[i],
            })
            .collect()
    }

    /// The solver's particles these GPU particles hold (the inverse of
    /// [`from_particles`](Self::from_particles)).
    pub fn to_particles(particles: &[GpuParticle]) -> Particles {
        Particles {
            positions: particles.iter().map(|p| p.position()).collect(),
            velocities: particles.iter().map(|p| p.velocity()).collect(),
            temperatures: particles.iter().map(|p| p.temperature).collect(),
            densities: particles.iter().map(|p| p.density).collect(),
            pressures: particles.iter().map(|p| p.pressure).collect(),
            accelerations: particles
                .iter()
                .map(|p| Vec3::from_array(p.acceleration))
                .collect(),
            compositions: particles.iter().map(GpuParticle::composition).collect(),
            heat_releases: particles.iter().map(|p| p.heat_release).collect(),
        }
    }

    /// The acceleration as a vector.
    pub fn acceleration(&self) -> Vec3 {
        Vec3::from_array(self.acceleration)
    }
}

/// The constants of one substep (the uniform every simulation pass reads).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuSimParams {
    /// Full extents of the periodic box.
    pub domain_size: [f32; 3],
    /// Particles in the volume.
    pub particle_count: u32,
    /// Grid cells per axis.
    pub cells: [u32; 3],
    /// Total grid cells.
    pub cell_count: u32,
    /// Edge lengths of one cell (at least the kernel support).
    pub cell_size: [f32; 3],
    /// Smoothing length `s`.
    pub smoothing_length: f32,
    /// Gravity times the buoyancy scale, in the volume's frame: what the buoyancy
    /// `(T_0 − T)/T` multiplies.
    pub buoyancy: [f32; 3],
    /// Particle mass.
    pub mass: f32,
    /// Wind and constant external acceleration in the volume's frame.
    pub external_acceleration: [f32; 3],
    /// Reference density `ρ_0`.
    pub rest_density: f32,
    /// Velocity of the surrounding air in the volume's frame, which drag relaxes to.
    pub air_velocity: [f32; 3],
    /// Air drag, 1/s.
    pub air_drag: f32,
    /// Pressure stiffness `k`.
    pub stiffness: f32,
    /// Kinematic viscosity `ν`.
    pub viscosity: f32,
    /// Thermal diffusivity `κ`, m²/s.
    pub thermal_diffusivity: f32,
    /// Ambient temperature, °C.
    pub ambient_temperature: f32,
    /// This frame's step length ([`FireClock::step_length`](crate::FireClock::step_length), at
    /// most [`FireSettings::solver_step`]).
    pub time_step: f32,
    /// CFL speed limit.
    pub max_speed: f32,
    /// Pressure added everywhere.
    pub background_pressure: f32,
    /// Cooling rate, 1/s.
    pub cooling_rate: f32,
    /// The hot gas's Planck-mean absorption coefficient, 1/m (radiative cooling).
    pub radiative_absorption: f32,
    /// How far hot gas expands, 0 to 1 (the rest density at each particle's temperature).
    pub thermal_expansion: f32,
    /// Entries of the heat-box buffer in use.
    pub source_box_count: u32,
    /// Temperature above which a particle is flame.
    pub flame_threshold: f32,
    /// The cubic spline's `1/(π s³)`.
    pub kernel_norm: f32,
    /// Vorticity confinement strength `ε`, 1/s (0: the vorticity pass is skipped).
    pub vorticity_confinement: f32,
    /// Entries of the wind-zone buffer in use.
    pub wind_zone_count: u32,
    /// The open axes, one bit each (x 1, y 2, z 4): air that wraps through their faces comes
    /// back in at ambient temperature.
    pub open_faces: u32,
    /// Entries of the collider uniform in use; with any, the sorted particle buffer holds
    /// the volume's boundary particles after its own and the cell-start buffer their cells'
    /// starts after its own (see `sph.wgsl`).
    pub collider_count: u32,
    /// Neighbours each particle's list in the neighbour table holds (see
    /// [`NeighborTable`]); a particle with more searches its cells again instead.
    pub neighbor_capacity: u32,
    /// Rows of the neighbour table in its first page (see [`NeighborTable`]).
    pub neighbor_page_rows: u32,
    /// The temperature rise of burning all of a particle, `ΔH_c / c_p`, K.
    pub combustion_heat: f32,
    /// Kilograms of oxygen a kilogram of fuel burns with.
    pub stoichiometric_oxygen: f32,
    /// Temperature above which fuel burns, °C.
    pub ignition_temperature: f32,
    /// Rate at which hot gas burns its limiting reactant, 1/s.
    pub burn_rate: f32,
    /// Share of the fuel hot gas short of air cannot burn that turns to soot per burn time.
    pub soot_yield: f32,
    /// Temperature below which unburnt vapour condenses into smoke, °C.
    pub condensation_temperature: f32,
    /// Rate at which cooled vapour condenses, 1/s.
    pub condensation_rate: f32,
    /// The heat of combustion, J/kg: what the heat release is counted in.
    pub heat_of_combustion: f32,
    /// The critical flame temperature, °C.
    pub critical_flame_temperature: f32,
    /// The fuel vapour's Lewis number: it diffuses at `κ/Le`.
    pub fuel_lewis_number: f32,
    /// Uniforms are padded to 16 bytes.
    pub _padding_a: u32,
    /// Uniforms are padded to 16 bytes.
    pub _padding_b: u32,
    /// Uniforms are padded to 16 bytes.
    pub _padding_c: u32,
}

impl GpuSimParams {
    /// The uniform of a volume over `domain`, with the particle count, grid and heat-box
    /// count left for the render world to fill in ([`GpuSimParams::for_buffers`]).
    pub fn new(params: &SphParams, settings: &FireSettings, domain: &Domain) -> Self {
        let s = settings.smoothing_length;
        let domain_size = domain.size;
        Self {
            domain_size: domain_size.to_array(),
            particle_count: 0,
            cells: [1; 3],
            cell_count: 1,
            cell_size: domain_size.to_array(),
            smoothing_length: s,
            buoyancy: (params.gravity * params.buoyancy_scale).to_array(),
            mass: params.mass,
            external_acceleration: params.external_acceleration.to_array(),
            rest_density: params.rest_density,
            air_velocity: params.air_velocity.to_array(),
            air_drag: params.air_drag,
            stiffness: params.stiffness,
            viscosity: params.viscosity,
            thermal_diffusivity: params.thermal_diffusivity,
            ambient_temperature: params.ambient_temperature,
            time_step: params.time_step,
            max_speed: params.max_speed,
            background_pressure: params.background_pressure,
            cooling_rate: params.cooling_rate,
            radiative_absorption: params.radiative_absorption,
            thermal_expansion: params.thermal_expansion,
            source_box_count: 0,
            flame_threshold: settings.flame_threshold,
            kernel_norm: 1.0 / (std::f32::consts::PI * s * s * s),
            vorticity_confinement: params.vorticity_confinement,
            wind_zone_count: 0,
            open_faces: domain.open.bitmask(),
            collider_count: 0,
            neighbor_capacity: 0,
            neighbor_page_rows: 1,
            combustion_heat: params.combustion.temperature_rise(1.0),
            stoichiometric_oxygen: params.combustion.stoichiometric_oxygen,
            ignition_temperature: params.combustion.ignition_temperature,
            burn_rate: params.combustion.burn_rate,
            soot_yield: params.combustion.soot_yield,
            condensation_temperature: params.combustion.condensation_temperature,
            condensation_rate: params.combustion.condensation_rate,
            heat_of_combustion: params.combustion.heat_of_combustion,
            critical_flame_temperature: params.combustion.critical_flame_temperature,
            fuel_lewis_number: params.combustion.fuel_lewis_number,
            _padding_a: 0,
            _padding_b: 0,
            _padding_c: 0,
        }
    }

    /// These constants for `particle_count` particles on a grid of `cells`, with these many
    /// heat boxes, wind zones and colliders, and a neighbour table laid out as `table`.
    pub fn for_buffers(
        self,
        particle_count: u32,
        cells: UVec3,
        [source_box_count, wind_zone_count, collider_count]: [u32; 3],
        table: NeighborTable,
    ) -> Self {
        let domain_size = Vec3::from_array(self.domain_size);
        Self {
            particle_count,
            cells: cells.to_array(),
            cell_count: cells.element_product(),
            cell_size: (domain_size / cells.as_vec3()).to_array(),
            source_box_count,
            wind_zone_count,
            collider_count,
            neighbor_capacity: table.capacity,
            neighbor_page_rows: table.first_page_rows,
            ..self
        }
    }
}

/// A box heat or fuel source in a volume's frame ([`SourceBox`]).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuSourceBox {
    /// Volume-local positions to the box's frame (column-major).
    pub volume_to_box: [[f32; 4]; 4],
    /// Half the box's extents.
    pub half_extents: [f32; 3],
    /// The temperature it holds the air at, °C, where `holds_temperature` is 1.
    pub temperature: f32,
    /// Fuel vapour released into each particle inside, kg/s.
    pub fuel_release: f32,
    /// The vapour's temperature, °C.
    pub vapour_temperature: f32,
    /// 1 for a source that heats the air inside towards `temperature`; 0 for one that heats none.
    pub holds_temperature: u32,
    /// How fast the air takes `temperature`, 1/s; 0 at once (a heat source holds it).
    pub heating_rate: f32,
}

impl GpuSourceBox {
    /// Whether it is a heat source: it holds its air at its temperature at once (not a wick,
    /// which heats it at a rate, nor a burner, which heats none).
    pub fn is_heat_source(&self) -> bool {
        self.holds_temperature == 1 && self.heating_rate == 0.0
    }

    /// Whether it is a fuel source: it releases fuel, or heats its air at a rate (a wick that
    /// has gone out). A wick being lit is both.
    pub fn is_fuel_source(&self) -> bool {
        self.fuel_release > 0.0 || self.heating_rate > 0.0
    }
}

impl From<&SourceBox> for GpuSourceBox {
    fn from(source: &SourceBox) -> Self {
        Self {
            volume_to_box: Mat4::from(source.volume_to_box).to_cols_array_2d(),
            half_extents: source.half_extents.to_array(),
            temperature: source.temperature.unwrap_or(0.0),
            fuel_release: source.fuel_release,
            vapour_temperature: source.vapour_temperature,
            holds_temperature: source.temperature.is_some() as u32,
            heating_rate: source.heating_rate.unwrap_or(0.0),
        }
    }
}

/// A local draught in a volume's frame ([`VolumeWindZone`]).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuWindZone {
    /// Volume-local positions to the zone's frame (column-major).
    pub volume_to_zone: [[f32; 4]; 4],
    /// Half the extents of the shape's box.
    pub half_extents: [f32; 3],
    /// How far the box is rounded out.
    pub radius: f32,
    /// The push inside, in the volume's frame.
    pub acceleration: [f32; 3],
    /// Distance beyond the surface over which the push fades.
    pub falloff: f32,
    /// The air's velocity inside, in the volume's frame.
    pub velocity: [f32; 3],
    /// Pads the zone to its WGSL size (the struct's 16-byte alignment).
    pub padding: u32,
}

impl From<&VolumeWindZone> for GpuWindZone {
    fn from(zone: &VolumeWindZone) -> Self {
        Self {
            volume_to_zone: Mat4::from(zone.volume_to_zone).to_cols_array_2d(),
            half_extents: zone.half_extents.to_array(),
            radius: zone.radius,
            acceleration: zone.acceleration.to_array(),
            falloff: zone.falloff,
            velocity: zone.velocity.to_array(),
            padding: 0,
        }
    }
}

/// Every wind zone a volume feels (the uniform at binding 9), the first
/// [`GpuSimParams::wind_zone_count`] in use.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuWindZones {
    /// The zones.
    pub zones: [GpuWindZone; MAX_WIND_ZONES],
}

impl GpuWindZones {
    /// `zones` (at most [`MAX_WIND_ZONES`] of them) and the rest zeroed.
    pub fn new(zones: &[GpuWindZone]) -> Self {
        let mut all = Self::default();
        for (slot, zone) in all.zones.iter_mut().zip(zones) {
            *slot = *zone;
        }
        all
    }
}

/// A rigid solid in a volume's frame ([`SolidCollider`]): what the force pass needs to move
/// air out of it.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuCollider {
    /// Volume-local positions to the solid's frame (column-major).
    pub volume_to_collider: [[f32; 4]; 4],
    /// Half the extents of the shape's box.
    pub half_extents: [f32; 3],
    /// How far the box is rounded out.
    pub radius: f32,
    /// Velocity of its centre, in the volume's frame.
    pub velocity: [f32; 3],
    /// Uniform members are 16-byte aligned.
    pub _padding_a: f32,
    /// Angular velocity about its centre, in the volume's frame.
    pub angular_velocity: [f32; 3],
    /// Uniform members are 16-byte aligned.
    pub _padding_b: f32,
    /// Its centre, in the volume's frame.
    pub centre: [f32; 3],
    /// Uniform members are 16-byte aligned.
    pub _padding_c: f32,
}

impl From<&SolidCollider> for GpuCollider {
    fn from(solid: &SolidCollider) -> Self {
        Self {
            volume_to_collider: Mat4::from(solid.volume_to_collider).to_cols_array_2d(),
            half_extents: solid.half_extents.to_array(),
            radius: solid.radius,
            velocity: solid.velocity.to_array(),
            angular_velocity: solid.angular_velocity.to_array(),
            centre: solid.centre().to_array(),
            ..Self::default()
        }
    }
}

/// Every collider a volume holds (the uniform at binding 10), the first
/// [`GpuSimParams::collider_count`] in use.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuColliders {
    /// The colliders.
    pub colliders: [GpuCollider; MAX_FIRE_COLLIDERS],
}

impl GpuColliders {
    /// `colliders` (at most [`MAX_FIRE_COLLIDERS`] of them) and the rest zeroed.
    pub fn new(colliders: &[SolidCollider]) -> Self {
        let mut all = Self::default();
        for (slot, solid) in all.colliders.iter_mut().zip(colliders) {
            *slot = solid.into();
        }
        all
    }
}

/// A boundary particle as the GPU stores it, in a [`GpuParticle`]: its solid's temperature,
/// its velocity, and in `pressure` 1 where heat conducts between it and the air (0 where not).
pub fn boundary_particles(boundary: &SolidBoundary) -> Vec<GpuParticle> {
    (0..boundary.len())
        .map(|b| GpuParticle {
            temperature: boundary.temperatures[b],
            velocity: boundary.velocities[b].to_array(),
            pressure: if boundary.conducts[b] { 1.0 } else { 0.0 },
            ..GpuParticle::at_rest(boundary.positions[b], 0.0)
        })
        .collect()
}

/// The element count of one level of the prefix sum.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuScanLevel {
    /// Entries in this level.
    pub count: u32,
    /// Uniforms are padded to 16 bytes.
    pub _padding: [u32; 3],
}

/// What the stats reduction leaves for the CPU: the hottest particle and the sums over the
/// flame particles, in the volume's frame.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuFlameStats {
    /// Position of the hottest particle.
    pub anchor: [f32; 3],
    /// Its temperature, °C.
    pub max_temperature: f32,
    /// Sum of the flame particles' unwrapped positions.
    pub position_sum: [f32; 3],
    /// Number of flame particles.
    pub flame_count: u32,
    /// Lower corner of their bounding box.
    pub min: [f32; 3],
    /// Sum over all particles of their neighbour counts.
    pub neighbor_total: u32,
    /// Upper corner of their bounding box.
    pub max: [f32; 3],
    /// Particles reduced whose position, velocity and temperature are all finite.
    pub particle_count: u32,
    /// Heat their burning released, W, over the last
    /// [`HEAT_RELEASE_TIME`](crate::sim::combustion::HEAT_RELEASE_TIME).
    pub heat_release: f32,
    /// Fuel vapour in them, kg.
    pub fuel_mass: f32,
    /// Smoke in them, kg.
    pub smoke_mass: f32,
    /// The fastest two neighbours close on each other, m/s
    /// ([`flow_extremes`](crate::sim::flow_extremes)).
    pub max_closing_speed: f32,
    /// The largest acceleration of any particle, m/s².
    pub max_acceleration: f32,
    /// Pads the row to 16 bytes.
    pub padding: [u32; 3],
    /// Sum of the temperatures of the particles inside each of the first source boxes, °C
    /// (a `vec4` in WGSL, one lane per source).
    pub source_temperature_sum: [f32; MEASURED_SOURCES],
    /// How many particles are inside each of them.
    pub source_particles: [u32; MEASURED_SOURCES],
    /// The hottest of the particles inside each of them, °C.
    pub source_max_temperature: [f32; MEASURED_SOURCES],
    /// Heat released by the burning of the particles within a kernel support of each, W.
    pub source_heat_release: [f32; MEASURED_SOURCES],
}

// The WGSL holds the measured sources' sums in `vec4`s.
const _: () = assert!(MEASURED_SOURCES == 4);

impl GpuFlameStats {
    /// The same summary [`summarize_flame`](crate::sim::summarize_flame) makes on the CPU (an
    /// empty volume's is the default, as there).
    pub fn summary(&self) -> FlameSummary {
        if self.particle_count == 0 {
            return FlameSummary::default();
        }
        let count = self.flame_count;
        let (centroid, min, max) = if count == 0 {
            (Vec3::ZERO, Vec3::ZERO, Vec3::ZERO)
        } else {
            (
                Vec3::from_array(self.position_sum) / count as f32,
                Vec3::from_array(self.min),
                Vec3::from_array(self.max),
            )
        };
        FlameSummary {
            count,
            centroid,
            min,
            max,
            max_temperature: self.max_temperature,
            heat_release: self.heat_release,
            fuel_mass: self.fuel_mass,
            smoke_mass: self.smoke_mass,
            max_closing_speed: self.max_closing_speed,
            max_acceleration: self.max_acceleration,
            sources: std::array::from_fn(|k| SourceGas {
                temperature_sum: self.source_temperature_sum[k],
                particles: self.source_particles[k],
                max_temperature: self.source_max_temperature[k],
                heat_release: self.source_heat_release[k],
            }),
        }
    }

    /// Mean neighbours per particle, the particle itself not counted.
    pub fn mean_neighbors(&self) -> f32 {
        if self.particle_count == 0 {
            0.0
        } else {
            self.neighbor_total as f32 / self.particle_count as f32
        }
    }
}

/// Heat sources whose reaction zone a volume's billboards draw (the first ones in the volume).
pub const MAX_REACTION_ZONES: usize = 4;

/// A heat source as the billboards draw it: the flame's reaction zone, glowing
/// [`FireAppearance::reaction_color`](crate::FireAppearance) at its bottom.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuReactionZone {
    /// Volume-local positions to the box's frame (column-major).
    pub volume_to_box: [[f32; 4]; 4],
    /// Half the box's extents.
    pub half_extents: [f32; 3],
    /// 1 where only burning gas glows (a wick's flame base: nothing once it is out), 0 where
    /// all of the box's bottom does (a heat source's).
    pub burning_only: u32,
    /// Up (against gravity) in the box's frame, unit length: the zone glows at its bottom.
    pub up: [f32; 3],
    /// Uniforms are padded to 16 bytes.
    pub padding_b: f32,
}

impl GpuReactionZone {
    /// The zone of `heat`, with `up` the volume's up: a heat source's whole bottom, or a
    /// fuel source's burning gas there.
    pub fn new(heat: &GpuSourceBox, up: Vec3) -> Self {
        let volume_to_box = Mat4::from_cols_array_2d(&heat.volume_to_box);
        Self {
            volume_to_box: heat.volume_to_box,
            half_extents: heat.half_extents,
            burning_only: u32::from(!heat.is_heat_source()),
            up: volume_to_box
                .transform_vector3(up)
                .try_normalize()
                .unwrap_or(Vec3::Y)
                .to_array(),
            ..Self::default()
        }
    }
}

/// Point lights that light a volume's smoke: the brightest at the volume.
pub const MAX_SMOKE_LIGHTS: usize = 4;

/// A point light as the smoke sees it (Bevy's `PointLight`): where it is and how bright.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuSmokeLight {
    /// World position.
    pub position: [f32; 3],
    /// `1 / range²`: the light fades to nothing at its range, as Bevy's lights do.
    pub inverse_range_squared: f32,
    /// Linear colour times luminous intensity, candela (the light's lumens over 4π).
    pub intensity: [f32; 3],
    /// Uniforms are padded to 16 bytes.
    pub padding: f32,
}

/// How one volume's billboards are drawn (the uniform of `billboard.wgsl`).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct GpuBillboardParams {
    /// The volume's simulation frame to world space (column-major).
    pub world_from_volume: [[f32; 4]; 4],
    /// Colour of a reaction zone's bottom, times the flame's opacity.
    pub reaction_color: [f32; 4],
    /// The share of the light falling on smoke that it scatters towards the camera, per
    /// channel ([`FireAppearance::smoke_color`](crate::FireAppearance)).
    pub smoke_color: [f32; 4],
    /// Light falling on smoke from everywhere at once, as the radiance a white diffuse surface
    /// would send back, cd/m²: the global ambient light's, plus each directional light's
    /// illuminance over π.
    pub smoke_uniform_light: [f32; 4],
    /// The palette's [`EmissionTable`](super::palette::EmissionTable), times the flame's
    /// opacity.
    pub emission: [[f32; 4]; EMISSION_SAMPLES],
    /// The reaction zones; the first `reaction_zone_count` are in use.
    pub reaction_zones: [GpuReactionZone; MAX_REACTION_ZONES],
    /// The point lights that light the smoke; the first `smoke_light_count` are in use.
    pub smoke_lights: [GpuSmokeLight; MAX_SMOKE_LIGHTS],
    /// Temperature of the table's first sample (the still air's).
    pub ambient_temperature: f32,
    /// Temperature of its last (the hottest heat source's).
    pub hottest_temperature: f32,
    /// Billboard edge length in world units.
    pub size: f32,
    /// Exponent of the round falloff.
    pub softness: f32,
    /// View-space distance over which a billboard fades as it nears the scene's geometry
    /// (soft particles; 0 turns the fade off).
    pub soft_distance: f32,
    /// Motion stretch, seconds ([`FireAppearance::velocity_stretch`](crate::FireAppearance)).
    pub velocity_stretch: f32,
    /// The most a billboard is lengthened, times its size.
    pub max_stretch: f32,
    /// Reaction zones in use.
    pub reaction_zone_count: u32,
    /// Smoke's opacity per unit of a particle's smoke fraction: a billboard of gas with
    /// smoke fraction `Y` is `1 − e^(−smoke_absorption·Y)` opaque.
    pub smoke_absorption: f32,
    /// The heat release, W/kg, at which burning gas glows the reaction colour in full (its
    /// reaction zone: blue, where the fuel meets the air).
    pub full_glow_heat_release: f32,
    /// Point lights in use.
    pub smoke_light_count: u32,
    /// Pads the uniform to its WGSL size.
    pub padding: f32,
}

#[cfg(test)]
mod tests;
