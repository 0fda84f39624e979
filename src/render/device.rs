//! What the render device can do, as far as the fire goes: whether it runs the compute
//! shaders and draws the billboards, and its class for [`FireQuality::Auto`].

use super::*;

/// Checks that a device can run the fire's shaders, naming the first limit that falls short.
pub fn check_device_limits(limits: &WgpuLimits) -> Result<(), String> {
    let needs: [(&str, u64, u64); 6] = [
        (
            "max_storage_buffers_per_shader_stage",
            limits.max_storage_buffers_per_shader_stage as u64,
            8,
        ),
        (
            "max_uniform_buffers_per_shader_stage",
            limits.max_uniform_buffers_per_shader_stage as u64,
            1,
        ),
        (
            "max_compute_invocations_per_workgroup",
            limits.max_compute_invocations_per_workgroup as u64,
            pipelines::SCAN_BLOCK as u64,
        ),
        (
            "max_compute_workgroup_size_x",
            limits.max_compute_workgroup_size_x as u64,
            pipelines::SCAN_BLOCK as u64,
        ),
        (
            "max_compute_workgroup_storage_size",
            limits.max_compute_workgroup_storage_size as u64,
            (pipelines::STATS_WORKGROUP as usize * size_of::<GpuFlameStats>()) as u64,
        ),
        (
            "max_storage_buffer_binding_size",
            limits.max_storage_buffer_binding_size,
            // One bench-sized volume (Table 1's hold at most 3,000 particles).
            (4096 * size_of::<GpuParticle>()) as u64,
        ),
    ];
    for (name, have, need) in needs {
        if have < need {
            return Err(format!(
                "the GPU's {name} is {have}; the fire's compute shaders need at least {need}"
            ));
        }
    }
    Ok(())
}

/// Why this device cannot draw the billboards, if it cannot: they read the particles from a
/// storage buffer in the vertex stage, which WebGL 2 class devices lack.
pub(crate) fn check_billboard_support(
    limits: &WgpuLimits,
    flags: DownlevelFlags,
) -> Result<(), String> {
    if !flags.contains(DownlevelFlags::VERTEX_STORAGE)
        || limits.max_storage_buffers_per_shader_stage == 0
    {
        return Err(
            "this device cannot read storage buffers in the vertex stage, which the \
                    fire's billboards draw from"
                .into(),
        );
    }
    Ok(())
}

/// The class of the app's render device, for [`FireQuality::Auto`](crate::FireQuality::Auto):
/// software without one. wgpu's device type is read by name, as Bevy does not re-export it.
pub(crate) fn device_class(app: &App) -> DeviceClass {
    let Some(info) = app
        .get_sub_app(RenderApp)
        .and_then(|render| render.world().get_resource::<RenderAdapterInfo>())
    else {
        return DeviceClass::Software;
    };
    match format!("{:?}", info.device_type).as_str() {
        "Cpu" => DeviceClass::Software,
        "DiscreteGpu" => DeviceClass::Discrete,
        _ => DeviceClass::Other,
    }
}

/// The render device's limits, if the app has a render app with a device.
pub(crate) fn render_device_limits(app: &App) -> Option<WgpuLimits> {
    app.get_sub_app(RenderApp)?
        .world()
        .get_resource::<RenderDevice>()
        .map(|device| device.limits())
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn the_device_check_accepts_webgpu_defaults_and_names_what_a_weaker_device_lacks() {
        assert_eq!(check_device_limits(&WgpuLimits::default()), Ok(()));
        // WebGL 2 has no storage buffers at all.
        let error = check_device_limits(&WgpuLimits::downlevel_webgl2_defaults()).unwrap_err();
        assert!(
            error.contains("max_storage_buffers_per_shader_stage is 0"),
            "{error}"
        );
        let small_workgroups = WgpuLimits {
            max_compute_invocations_per_workgroup: 128,
            ..WgpuLimits::default()
        };
        let error = check_device_limits(&small_workgroups).unwrap_err();
        assert!(
            error.contains("max_compute_invocations_per_workgroup is 128") && error.contains("256"),
            "{error}"
        );
    }

    #[test]
    fn billboards_need_storage_buffers_in_the_vertex_stage() {
        assert_eq!(
            check_billboard_support(&WgpuLimits::default(), DownlevelFlags::all()),
            Ok(())
        );
        let webgl2 = WgpuLimits::downlevel_webgl2_defaults();
        let flags = DownlevelFlags::all() - DownlevelFlags::VERTEX_STORAGE;
        let error = check_billboard_support(&webgl2, flags).unwrap_err();
        assert!(error.contains("vertex stage"), "{error}");
        assert!(check_billboard_support(&WgpuLimits::default(), flags).is_err());
    }
}
