//! The GPU structs against the WGSL declarations they mirror, and the shader defs read back
//! from the composed sources.

use super::*;
use std::mem::{offset_of, size_of};

/// `source` without the preprocessor lines naga does not know (`#import` blocks included),
/// with the plugin's shader defs put in for their `#{NAME}`s, as naga_oil composes it.
fn strip_preprocessor(source: &str) -> String {
    use bevy::shader::ShaderDefVal;
    let mut source = source.to_string();
    for def in crate::render::pipelines::fire_shader_defs() {
        let (name, value) = match def {
            ShaderDefVal::UInt(name, v) => (name, v.to_string()),
            ShaderDefVal::Int(name, v) => (name, v.to_string()),
            ShaderDefVal::Bool(name, v) => (name, v.to_string()),
        };
        source = source.replace(&format!("#{{{name}}}"), &value);
    }
    assert!(
        !source.contains("#{"),
        "a shader def the plugin does not set"
    );
    let mut out = String::new();
    let mut in_import = false;
    for line in source.lines() {
        let t = line.trim_start();
        if t.starts_with("#import") {
            in_import = !t.ends_with('}') && t.contains('{');
            continue;
        }
        if in_import {
            in_import = !t.ends_with('}');
            continue;
        }
        if !t.starts_with('#') {
            out.push_str(line);
            out.push('\n');
        }
    }
    out
}

/// `common.wgsl` followed by `source`, parsed.
fn parse_with_common(source: &str) -> naga::Module {
    let text = format!(
        "{}\n{}",
        strip_preprocessor(include_str!("../common.wgsl")),
        strip_preprocessor(source)
    );
    naga::front::wgsl::parse_str(&text).expect("WGSL parses")
}

/// Parses `common.wgsl` followed by `source` and returns `(size, [(member, offset)])` of
/// the named struct.
fn wgsl_layout(source: &str, name: &str) -> (u32, Vec<(String, u32)>) {
    let module = parse_with_common(source);
    let mut layouter = naga::proc::Layouter::default();
    layouter.update(module.to_ctx()).unwrap();
    let (handle, ty) = module
        .types
        .iter()
        .find(|(_, t)| t.name.as_deref() == Some(name))
        .unwrap_or_else(|| panic!("struct {name} not found"));
    let naga::TypeInner::Struct { members, span } = &ty.inner else {
        panic!("{name} is not a struct");
    };
    assert_eq!(layouter[handle].size, *span);
    (
        *span,
        members
            .iter()
            .map(|m| (m.name.clone().unwrap(), m.offset))
            .collect(),
    )
}

/// The value of the WGSL constant `name` in `common.wgsl` followed by `source`.
fn wgsl_constant(source: &str, name: &str) -> f64 {
    let module = parse_with_common(source);
    let (_, constant) = module
        .constants
        .iter()
        .find(|(_, c)| c.name.as_deref() == Some(name))
        .unwrap_or_else(|| panic!("const {name} not found"));
    match module.global_expressions[constant.init] {
        naga::Expression::Literal(naga::Literal::U32(v)) => v as f64,
        naga::Expression::Literal(naga::Literal::F32(v)) => v as f64,
        naga::Expression::Literal(naga::Literal::I32(v)) => v as f64,
        ref other => panic!("const {name} is {other:?}"),
    }
}

#[test]
fn every_compute_shader_parses_and_validates() {
    for (name, source) in [
        ("grid.wgsl", include_str!("../grid.wgsl")),
        ("scan.wgsl", include_str!("../scan.wgsl")),
        ("sph.wgsl", include_str!("../sph.wgsl")),
        ("stats.wgsl", include_str!("../stats.wgsl")),
    ] {
        let module = parse_with_common(source);
        naga::valid::Validator::new(
            naga::valid::ValidationFlags::all(),
            naga::valid::Capabilities::all(),
        )
        .validate(&module)
        .unwrap_or_else(|error| panic!("{name}: {error:?}"));
    }
}

#[test]
fn shared_constants_and_bindings_reach_the_wgsl_from_rust_alone() {
    use crate::render::pipelines::{SimBinding, fire_shader_defs};
    let names: Vec<String> = fire_shader_defs()
        .into_iter()
        .map(|def| match def {
            bevy::shader::ShaderDefVal::UInt(name, _)
            | bevy::shader::ShaderDefVal::Int(name, _)
            | bevy::shader::ShaderDefVal::Bool(name, _) => name,
        })
        .collect();
    let compute = [
        ("grid.wgsl", include_str!("../grid.wgsl")),
        ("sph.wgsl", include_str!("../sph.wgsl")),
        ("stats.wgsl", include_str!("../stats.wgsl")),
    ];
    let all = compute.iter().copied().chain([
        ("common.wgsl", include_str!("../common.wgsl")),
        ("scan.wgsl", include_str!("../scan.wgsl")),
        (
            "billboard.wgsl",
            include_str!("../billboard/billboard.wgsl"),
        ),
    ]);
    // No shader writes a shared constant as a literal of its own.
    for (file, source) in all {
        for name in &names {
            for line in source
                .lines()
                .filter(|l| l.trim_start().starts_with(&format!("const {name}:")))
            {
                assert!(line.contains(&format!("#{{{name}}}")), "{file}: {line}");
            }
        }
    }
    // Every simulation binding, composed, is the number its SimBinding gives it.
    let by_name = |var: &str| {
        SimBinding::ALL.into_iter().find(|b| {
            b.shader_def()
                .strip_prefix("BINDING_")
                .is_some_and(|n| n.eq_ignore_ascii_case(var))
        })
    };
    for (file, source) in compute {
        let module = parse_with_common(source);
        let mut bound = 0;
        for (_, var) in module.global_variables.iter() {
            let (Some(name), Some(binding)) = (&var.name, &var.binding) else {
                continue;
            };
            let expected = by_name(name).unwrap_or_else(|| panic!("{file}: {name} unlisted"));
            assert_eq!(
                (binding.group, binding.binding),
                (0, expected.index()),
                "{file}: {name}"
            );
            bound += 1;
        }
        assert!(bound >= 4, "{file} binds {bound}");
    }
}

#[test]
fn wgsl_constants_are_the_rust_ones() {
    use crate::render::pipelines::{
        CELLS_PER_SUPPORT, PARTICLE_WORKGROUP, SCAN_BLOCK, STATS_PARTICLES_PER_LANE,
        STATS_WORKGROUP,
    };
    use crate::sim::equations::ABSOLUTE_ZERO_CELSIUS;
    use crate::sim::kernel::LAPLACIAN_SOFTENING;
    let scan = include_str!("../scan.wgsl");
    let stats = include_str!("../stats.wgsl");
    assert_eq!(
        wgsl_constant("", "PARTICLE_WORKGROUP"),
        PARTICLE_WORKGROUP as f64
    );
    assert_eq!(
        wgsl_constant("", "LAPLACIAN_SOFTENING"),
        LAPLACIAN_SOFTENING as f64
    );
    assert_eq!(
        wgsl_constant("", "ABSOLUTE_ZERO_CELSIUS"),
        ABSOLUTE_ZERO_CELSIUS as f64
    );
    assert_eq!(
        wgsl_constant("", "STEFAN_BOLTZMANN"),
        crate::sim::equations::STEFAN_BOLTZMANN as f64
    );
    assert_eq!(
        wgsl_constant("", "AIR_HEAT_CAPACITY_KELVIN"),
        crate::sim::equations::AIR_HEAT_CAPACITY_KELVIN as f64
    );
    assert_eq!(
        wgsl_constant("", "AIR_OXYGEN"),
        crate::sim::combustion::AIR_OXYGEN as f64
    );
    assert_eq!(
        wgsl_constant("", "NEIGHBOR_REACH"),
        CELLS_PER_SUPPORT as f64
    );
    assert_eq!(
        wgsl_constant("", "MAX_WIND_ZONES"),
        crate::wind::MAX_WIND_ZONES as f64
    );
    assert_eq!(
        wgsl_constant("", "MAX_FIRE_COLLIDERS"),
        MAX_FIRE_COLLIDERS as f64
    );
    let span = 2 * CELLS_PER_SUPPORT + 1;
    assert_eq!(wgsl_constant("", "NEIGHBOR_ROWS"), (span * span) as f64);
    assert_eq!(wgsl_constant(scan, "SCAN_BLOCK"), SCAN_BLOCK as f64);
    assert_eq!(
        wgsl_constant(stats, "STATS_WORKGROUP"),
        STATS_WORKGROUP as f64
    );
    assert_eq!(
        wgsl_constant(stats, "STATS_PARTICLES_PER_LANE"),
        STATS_PARTICLES_PER_LANE as f64
    );
}

macro_rules! assert_layout {
    ($source:expr, $ty:ty, [$($field:ident),* $(,)?]) => {{
        let (size, members) = wgsl_layout($source, stringify!($ty));
        assert_eq!(size as usize, size_of::<$ty>(), "size of {}", stringify!($ty));
        let rust: Vec<(String, u32)> = vec![
            $((stringify!($field).to_string(), offset_of!($ty, $field) as u32)),*
        ];
        let wgsl: Vec<(String, u32)> = members
            .into_iter()
            .filter(|(name, _)| !name.starts_with('_') && !name.starts_with("padding"))
            .collect();
        assert_eq!(rust, wgsl, "members of {}", stringify!($ty));
    }};
}

#[test]
fn rust_structs_match_their_wgsl_layout() {
    // The common library is prepended to every source; an empty one reads it alone.
    let common = "";
    assert_layout!(
        common,
        GpuParticle,
        [
            position,
            temperature,
            velocity,
            density,
            acceleration,
            pressure,
            composition,
            heat_release
        ]
    );
    assert_layout!(
        common,
        GpuSimParams,
        [
            domain_size,
            particle_count,
            cells,
            cell_count,
            cell_size,
            smoothing_length,
            buoyancy,
            mass,
            external_acceleration,
            rest_density,
            air_velocity,
            air_drag,
            stiffness,
            viscosity,
            thermal_diffusivity,
            ambient_temperature,
            time_step,
            max_speed,
            background_pressure,
            cooling_rate,
            radiative_absorption,
            thermal_expansion,
            source_box_count,
            flame_threshold,
            kernel_norm,
            vorticity_confinement,
            wind_zone_count,
            open_faces,
            collider_count,
            neighbor_capacity,
            neighbor_page_rows,
            combustion_heat,
            stoichiometric_oxygen,
            ignition_temperature,
            burn_rate,
            soot_yield,
            condensation_temperature,
            condensation_rate,
            heat_of_combustion,
            critical_flame_temperature,
            fuel_lewis_number,
        ]
    );
    assert_layout!(
        common,
        GpuSourceBox,
        [
            volume_to_box,
            half_extents,
            temperature,
            fuel_release,
            vapour_temperature,
            holds_temperature,
            heating_rate
        ]
    );
    assert_layout!(
        common,
        GpuWindZone,
        [
            volume_to_zone,
            half_extents,
            radius,
            acceleration,
            falloff,
            velocity
        ]
    );
    assert_layout!(common, GpuWindZones, [zones]);
    assert_layout!(
        common,
        GpuCollider,
        [
            volume_to_collider,
            half_extents,
            radius,
            velocity,
            angular_velocity,
            centre
        ]
    );
    assert_layout!(common, GpuColliders, [colliders]);
    assert_layout!(include_str!("../scan.wgsl"), GpuScanLevel, [count]);
    // The billboard shader imports Bevy's view, which naga cannot see here: check its
    // struct on its own.
    let billboard = include_str!("../billboard/billboard.wgsl");
    let struct_only = &billboard
        [billboard.find("const EMISSION_SAMPLES").unwrap()..billboard.find("@group(0)").unwrap()];
    assert_layout!(
        struct_only,
        GpuReactionZone,
        [volume_to_box, half_extents, burning_only, up]
    );
    assert_layout!(
        struct_only,
        GpuSmokeLight,
        [position, inverse_range_squared, intensity]
    );
    assert_layout!(
        struct_only,
        GpuBillboardParams,
        [
            world_from_volume,
            reaction_color,
            smoke_color,
            smoke_uniform_light,
            emission,
            reaction_zones,
            smoke_lights,
            ambient_temperature,
            hottest_temperature,
            size,
            softness,
            soft_distance,
            velocity_stretch,
            max_stretch,
            reaction_zone_count,
            smoke_absorption,
            full_glow_heat_release,
            smoke_light_count,
        ]
    );
    assert_eq!(
        wgsl_constant(struct_only, "EMISSION_SAMPLES"),
        EMISSION_SAMPLES as f64
    );
    assert_eq!(
        wgsl_constant(struct_only, "MAX_REACTION_ZONES"),
        MAX_REACTION_ZONES as f64
    );
    assert_eq!(
        wgsl_constant(struct_only, "MAX_SMOKE_LIGHTS"),
        MAX_SMOKE_LIGHTS as f64
    );
    assert_layout!(
        include_str!("../stats.wgsl"),
        GpuFlameStats,
        [
            anchor,
            max_temperature,
            position_sum,
            flame_count,
            min,
            neighbor_total,
            max,
            particle_count,
            heat_release,
            fuel_mass,
            smoke_mass,
            max_closing_speed,
            max_acceleration,
            source_temperature_sum,
            source_particles,
            source_max_temperature,
            source_heat_release,
        ]
    );
}
