//! The scene's lights as the fire's smoke sees them: Bevy's global ambient light, its
//! directional lights and its point lights, extracted each frame, and for each volume the
//! point lights that light its smoke most.
//!
//! Smoke is lit per billboard in `billboard.wgsl` (lit billboards rather than Bevy's
//! volumetric fog: the smoke is already on the particles, and a fog volume would need a
//! density texture filled from them every frame and a fog pass per view). The light is what
//! a white diffuse surface facing each light would send back, in Bevy's photometric units,
//! so smoke beside a wall in the same light looks as bright as the wall would in its colour.
//! It takes no shadows; spot lights and light probes do not light it.

use crate::render::gpu_types::{GpuSmokeLight, MAX_SMOKE_LIGHTS};
use bevy::light::{DirectionalLight, GlobalAmbientLight, PointLight};
use bevy::prelude::*;
use bevy::render::Extract;
use std::f32::consts::PI;

/// The scene's lights for the smoke (the render world's copy, `ExtractSchedule`).
#[derive(Resource, Clone, Debug, Default, PartialEq)]
pub struct ExtractedSmokeLights {
    /// Light from everywhere at once, as a white diffuse surface's radiance (cd/m², linear
    /// RGB): the global ambient light, plus every directional light's illuminance over π.
    pub uniform: Vec3,
    /// Every visible point light with some light.
    pub points: Vec<GpuSmokeLight>,
}

impl ExtractedSmokeLights {
    /// The point lights that light smoke at `at` (world space) most, brightest first: at most
    /// [`MAX_SMOKE_LIGHTS`], and how many.
    pub fn brightest_at(&self, at: Vec3) -> ([GpuSmokeLight; MAX_SMOKE_LIGHTS], u32) {
        let mut ranked: Vec<(f32, &GpuSmokeLight)> = self
            .points
            .iter()
            .map(|light| (illuminance(light, at).max_element(), light))
            .filter(|(lux, _)| *lux > 0.0)
            .collect();
        ranked.sort_by(|a, b| b.0.total_cmp(&a.0));
        let mut chosen = [GpuSmokeLight::default(); MAX_SMOKE_LIGHTS];
        for (slot, (_, light)) in chosen.iter_mut().zip(&ranked) {
            *slot = **light;
        }
        (chosen, ranked.len().min(MAX_SMOKE_LIGHTS) as u32)
    }
}

/// The illuminance (lux, linear RGB) a point light casts at `at`, with Bevy's falloff: the
/// inverse square, no nearer than 1 cm, windowed to nothing at the light's range (as
/// `billboard.wgsl`'s `smoke_light` computes it).
pub fn illuminance(light: &GpuSmokeLight, at: Vec3) -> Vec3 {
    let distance_squared = Vec3::from_array(light.position).distance_squared(at);
    let range = (1.0 - (distance_squared * light.inverse_range_squared).powi(2)).clamp(0.0, 1.0);
    Vec3::from_array(light.intensity) * range * range / distance_squared.max(1e-4)
}

/// A point light of `color`, `lumens` and `range` at `position`, as the smoke sees it.
pub fn smoke_light(position: Vec3, color: Color, lumens: f32, range: f32) -> GpuSmokeLight {
    GpuSmokeLight {
        position: position.to_array(),
        inverse_range_squared: 1.0 / (range * range).max(f32::MIN_POSITIVE),
        intensity: (linear(color) * lumens / (4.0 * PI)).to_array(),
        padding: 0.0,
    }
}

fn linear(color: Color) -> Vec3 {
    let c = color.to_linear();
    Vec3::new(c.red, c.green, c.blue)
}

/// Copies the scene's lights for the smoke (`ExtractSchedule`): lights that are hidden or
/// give no light (or a light that is not finite) are left out.
pub fn extract_smoke_lights(
    ambient: Extract<Option<Res<GlobalAmbientLight>>>,
    directional: Extract<Query<(&DirectionalLight, &InheritedVisibility)>>,
    points: Extract<Query<(&PointLight, &GlobalTransform, &InheritedVisibility)>>,
    mut extracted: ResMut<ExtractedSmokeLights>,
) {
    let sun: Vec3 = directional
        .iter()
        .filter(|(_, visible)| visible.get())
        .map(|(light, _)| linear(light.color) * light.illuminance / PI)
        .sum();
    let ambient = ambient
        .as_ref()
        .map_or(Vec3::ZERO, |a| linear(a.color) * a.brightness);
    let uniform = ambient + sun;
    extracted.uniform = if uniform.is_finite() {
        uniform.max(Vec3::ZERO)
    } else {
        Vec3::ZERO
    };
    extracted.points.clear();
    extracted.points.extend(
        points
            .iter()
            .filter(|(light, _, visible)| visible.get() && light.intensity > 0.0)
            .map(|(light, transform, _)| {
                smoke_light(
                    transform.translation(),
                    light.color,
                    light.intensity,
                    light.range,
                )
            })
            .filter(|light| {
                Vec3::from_array(light.intensity).is_finite()
                    && Vec3::from_array(light.position).is_finite()
            }),
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_point_light_casts_its_lumens_over_four_pi_over_the_distance_squared() {
        // 1,000 lm, white, 2 m away, well inside its 20 m range: 1000 / (4π · 4) lux, less
        // the window (1 − (4/400)²)².
        let light = smoke_light(Vec3::ZERO, Color::WHITE, 1_000.0, 20.0);
        let lux = illuminance(&light, Vec3::new(0.0, 2.0, 0.0));
        let expected = 1_000.0 / (4.0 * PI * 4.0) * (1.0f32 - 1e-4).powi(2);
        assert!(
            (lux.x / expected - 1.0).abs() < 1e-5,
            "{lux} against {expected}"
        );
        assert_eq!(lux.x, lux.z);
        // At its range and past it, nothing.
        assert_eq!(illuminance(&light, Vec3::new(0.0, 20.0, 0.0)), Vec3::ZERO);
        assert_eq!(illuminance(&light, Vec3::new(0.0, 30.0, 0.0)), Vec3::ZERO);
    }

    #[test]
    fn the_smoke_takes_the_brightest_point_lights_at_the_volume() {
        // Six lights of 100 lm at 1..=6 m: the four nearest, nearest first; the sixth is out
        // of its 5.5 m range and is not counted.
        let lights = ExtractedSmokeLights {
            uniform: Vec3::ZERO,
            points: (1..=6)
                .rev()
                .map(|d| smoke_light(Vec3::X * d as f32, Color::WHITE, 100.0, 5.5))
                .collect(),
        };
        let (chosen, count) = lights.brightest_at(Vec3::ZERO);
        assert_eq!(count, 4);
        let distances: Vec<f32> = chosen.iter().map(|l| l.position[0]).collect();
        assert_eq!(distances, [1.0, 2.0, 3.0, 4.0]);
        let few = ExtractedSmokeLights {
            uniform: Vec3::ZERO,
            points: lights.points[..2].to_vec(),
        };
        let (chosen, count) = few.brightest_at(Vec3::ZERO);
        assert_eq!(count, 1, "the light 6 m away is past its range");
        assert_eq!(chosen[0].position[0], 5.0);
        assert_eq!(chosen[1], GpuSmokeLight::default());
    }
}
