//! The fire's colours: the light a particle gives off at its temperature, from blackbody
//! emission or an artist's ramp ([`FirePalette`]), sampled into the [`EmissionTable`] that the
//! billboard shader looks each particle's temperature up in.
//!
//! Blackbody emission is Planck's law integrated against the CIE 1931 colour-matching
//! functions (in the analytic fit of Wyman, Sloan & Shirley 2013) and converted to linear
//! sRGB. Its luminance spans orders of magnitude between a flame's tip and its core, so it is
//! tone-mapped logarithmically, with the flame threshold as the curve's knee: the core reaches
//! the palette's brightness, flame at the threshold about 6 % of it, and hot air below the
//! threshold fades out as fast as its emission does.

use crate::sim::equations::ABSOLUTE_ZERO_CELSIUS;
use bevy::prelude::*;

/// Temperatures the [`EmissionTable`] holds, evenly spaced from ambient to the hottest source.
pub const EMISSION_SAMPLES: usize = 48;

/// How a particle's temperature becomes colour. Colours are linear and may exceed 1, so that
/// overlapping billboards of the hot core add up to a yellow-white glow (and bloom, with an
/// HDR camera).
#[derive(Reflect, Clone, Debug, PartialEq)]
#[reflect(Debug, PartialEq, Default)]
pub enum FirePalette {
    /// The glow of hot soot: blackbody emission at each particle's temperature, tone-mapped.
    /// Flame is yellow-white at the core, orange-red towards the tip, and hot air below
    /// the flame threshold fades to invisible as it cools.
    Blackbody {
        /// Luminance of the core (a particle at the hottest source's temperature) before
        /// [`FireAppearance::flame_opacity`](crate::FireAppearance), linear.
        brightness: f32,
    },
    /// An artist's ramp: flame from `flame_color` at the threshold to `core_color` at the
    /// hottest source's temperature, hot air below the threshold in `hot_air_color`, fading
    /// out towards ambient.
    Ramp {
        /// Colour of the hottest flame.
        core_color: LinearRgba,
        /// Colour of flame just above the flame threshold.
        flame_color: LinearRgba,
        /// Colour of hot air just below the threshold.
        hot_air_color: LinearRgba,
        /// Opacity of hot air just below the threshold relative to flame, `[0, 1]`; 0 hides
        /// hot air.
        hot_air_opacity: f32,
    },
}

impl Default for FirePalette {
    fn default() -> Self {
        Self::Blackbody { brightness: 5.0 }
    }
}

/// The temperatures a volume's palette is laid over, °C.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PaletteTemperatures {
    /// The still air's: invisible.
    pub ambient: f32,
    /// The flame threshold: where flame begins.
    pub flame_threshold: f32,
    /// The hottest heat source's: the core.
    pub hottest: f32,
}

/// A palette sampled at [`EMISSION_SAMPLES`] temperatures evenly spaced from
/// [`PaletteTemperatures::ambient`] to [`PaletteTemperatures::hottest`]: linear RGB (alpha
/// unused), before the flame's opacity. The shader interpolates linearly between samples and
/// holds the last one above the hottest.
#[derive(Clone, Debug, PartialEq)]
pub struct EmissionTable {
    /// The palette sampled.
    pub palette: FirePalette,
    /// The samples, coolest first.
    pub samples: [Vec3; EMISSION_SAMPLES],
    /// The temperatures they span.
    pub temperatures: PaletteTemperatures,
}

impl EmissionTable {
    /// `palette` over `temperatures`. Temperatures out of order (a threshold above the
    /// hottest source, say) give a table that is still finite.
    pub fn new(palette: &FirePalette, temperatures: PaletteTemperatures) -> Self {
        let PaletteTemperatures {
            ambient,
            flame_threshold,
            hottest,
        } = temperatures;
        let span = (hottest - ambient).max(1e-3);
        let at = |k: usize| ambient + span * k as f32 / (EMISSION_SAMPLES - 1) as f32;
        let samples: [Vec3; EMISSION_SAMPLES] = match palette {
            FirePalette::Blackbody { brightness } => {
                let tone = BlackbodyToneMap::new(flame_threshold, hottest);
                std::array::from_fn(|k| *brightness * tone.emission(at(k)))
            }
            FirePalette::Ramp {
                core_color,
                flame_color,
                hot_air_color,
                hot_air_opacity,
            } => {
                let rgb = |c: &LinearRgba| Vec3::new(c.red, c.green, c.blue);
                std::array::from_fn(|k| {
                    let t = at(k);
                    if t > flame_threshold {
                        let heat = smoothstep(
                            ((t - flame_threshold) / (hottest - flame_threshold).max(1e-3))
                                .clamp(0.0, 1.0),
                        );
                        rgb(flame_color).lerp(rgb(core_color), heat)
                    } else {
                        let warmth =
                            ((t - ambient) / (flame_threshold - ambient).max(1e-3)).clamp(0.0, 1.0);
                        rgb(hot_air_color) * (*hot_air_opacity * warmth * warmth)
                    }
                })
            }
        };
        Self {
            palette: palette.clone(),
            samples,
            temperatures,
        }
    }

    /// The emission at temperature `t`, interpolated as the shader does.
    pub fn lookup(&self, t: f32) -> Vec3 {
        let PaletteTemperatures {
            ambient, hottest, ..
        } = self.temperatures;
        let u = ((t - ambient) / (hottest - ambient).max(1e-3)).clamp(0.0, 1.0)
            * (EMISSION_SAMPLES - 1) as f32;
        let below = (u.floor() as usize).min(EMISSION_SAMPLES - 2);
        self.samples[below].lerp(self.samples[below + 1], u - below as f32)
    }
}

fn smoothstep(x: f32) -> f32 {
    x * x * (3.0 - 2.0 * x)
}

/// Blackbody emission tone-mapped as `ln(1 + Y/Y_threshold) / ln(1 + Y_hottest/Y_threshold)`
/// in luminance `Y`, keeping each temperature's chromaticity.
struct BlackbodyToneMap {
    threshold_luminance: f64,
    normalisation: f64,
}

impl BlackbodyToneMap {
    fn new(flame_threshold: f32, hottest: f32) -> Self {
        let threshold_luminance = luminance(blackbody_rgb(flame_threshold)).max(f64::MIN_POSITIVE);
        let hottest_luminance = luminance(blackbody_rgb(hottest.max(flame_threshold)));
        Self {
            threshold_luminance,
            normalisation: (1.0 + hottest_luminance / threshold_luminance)
                .ln()
                .max(f64::EPSILON),
        }
    }

    /// Linear RGB of luminance in `[0, 1]` (1 at the hottest) at `celsius`.
    fn emission(&self, celsius: f32) -> Vec3 {
        let rgb = blackbody_rgb(celsius);
        let y = luminance(rgb);
        if y <= 0.0 {
            return Vec3::ZERO;
        }
        let toned = (1.0 + y / self.threshold_luminance).ln() / self.normalisation;
        let scale = toned / y;
        Vec3::new(
            (rgb[0] * scale) as f32,
            (rgb[1] * scale) as f32,
            (rgb[2] * scale) as f32,
        )
    }
}

/// Planck's law: spectral radiance of a blackbody at `kelvin`, W·sr⁻¹·m⁻³, at wavelength
/// `metres`.
pub fn planck_radiance(metres: f64, kelvin: f64) -> f64 {
    const H: f64 = 6.626_070_15e-34;
    const C: f64 = 299_792_458.0;
    const K: f64 = 1.380_649e-23;
    let exponent = H * C / (metres * K * kelvin);
    2.0 * H * C * C / metres.powi(5) / exponent.exp_m1()
}

/// The CIE 1931 2° colour-matching functions `(x̄, ȳ, z̄)` at `nanometres`, in Wyman, Sloan &
/// Shirley's multi-lobe Gaussian fit (2013).
pub fn cie_1931(nanometres: f64) -> [f64; 3] {
    let g = |mean: f64, below: f64, above: f64| {
        let sigma = if nanometres < mean { below } else { above };
        let x = (nanometres - mean) / sigma;
        (-0.5 * x * x).exp()
    };
    [
        1.056 * g(599.8, 37.9, 31.0) + 0.362 * g(442.0, 16.0, 26.7) - 0.065 * g(501.1, 20.4, 26.2),
        0.821 * g(568.8, 46.9, 40.5) + 0.286 * g(530.9, 16.3, 31.1),
        1.217 * g(437.0, 11.8, 36.0) + 0.681 * g(459.0, 26.0, 13.8),
    ]
}

/// CIE XYZ of a blackbody at `celsius` (the visible spectrum, 380–780 nm, in 5 nm steps),
/// in W·sr⁻¹·m⁻² (`ȳ` unscaled).
pub fn blackbody_xyz(celsius: f32) -> [f64; 3] {
    let kelvin = f64::from(celsius) - f64::from(ABSOLUTE_ZERO_CELSIUS);
    if kelvin <= 0.0 {
        return [0.0; 3];
    }
    let mut xyz = [0.0; 3];
    let step = 5.0;
    let mut nm = 380.0;
    while nm <= 780.0 {
        let radiance = planck_radiance(nm * 1e-9, kelvin) * step * 1e-9;
        for (sum, weight) in xyz.iter_mut().zip(cie_1931(nm)) {
            *sum += radiance * weight;
        }
        nm += step;
    }
    xyz
}

/// Linear sRGB of a blackbody at `celsius` ([`blackbody_xyz`] through the sRGB primaries,
/// D65 white), negative components (outside the sRGB gamut) clipped to 0.
pub fn blackbody_rgb(celsius: f32) -> [f64; 3] {
    let [x, y, z] = blackbody_xyz(celsius);
    [
        3.2406 * x - 1.5372 * y - 0.4986 * z,
        -0.9689 * x + 1.8758 * y + 0.0415 * z,
        0.0557 * x - 0.2040 * y + 1.0570 * z,
    ]
    .map(|c| c.max(0.0))
}

/// Luminance of linear sRGB.
fn luminance(rgb: [f64; 3]) -> f64 {
    0.2126 * rgb[0] + 0.7152 * rgb[1] + 0.0722 * rgb[2]
}

#[cfg(test)]
mod tests {
    use super::*;

    const CANDLE: PaletteTemperatures = PaletteTemperatures {
        ambient: 25.0,
        flame_threshold: 800.0,
        hottest: 2000.0,
    };

    /// Stefan–Boltzmann: π ∫ B dλ over all wavelengths is σ T⁴.
    #[test]
    fn planck_radiance_integrates_to_stefan_boltzmann() {
        let kelvin = 2000.0;
        let (mut sum, step) = (0.0, 1e-9);
        let mut metres = 50e-9;
        while metres < 200e-6 {
            sum += planck_radiance(metres, kelvin) * step;
            metres += step;
        }
        let sigma = 5.670_374_419e-8;
        let expected = sigma * kelvin.powi(4) / std::f64::consts::PI;
        assert!(
            (sum / expected - 1.0).abs() < 1e-3,
            "{sum} against {expected}"
        );
    }

    /// Wien's displacement law: the peak lies at b / T.
    #[test]
    fn planck_radiance_peaks_where_wien_says() {
        let kelvin = 3000.0;
        let peak = (500..3000)
            .map(|nm| nm as f64 * 1e-9)
            .max_by(|a, b| planck_radiance(*a, kelvin).total_cmp(&planck_radiance(*b, kelvin)))
            .unwrap();
        let wien = 2.897_771_955e-3 / kelvin;
        assert!((peak - wien).abs() < 1.5e-9, "{peak} against {wien}");
    }

    /// The fitted colour-matching functions peak where CIE 1931's do, at about their heights,
    /// and give the equal-energy spectrum its white point x = y = 1/3.
    #[test]
    fn the_colour_matching_fit_is_cie_1931() {
        let [_, y555, _] = cie_1931(555.0);
        assert!((y555 - 1.0).abs() < 0.03, "ȳ(555) = {y555}");
        let [x600, _, _] = cie_1931(600.0);
        assert!((x600 - 1.062).abs() < 0.03, "x̄(600) = {x600}");
        let [_, _, z445] = cie_1931(445.0);
        assert!((z445 - 1.78).abs() < 0.06, "z̄(445) = {z445}");
        let mut sums = [0.0; 3];
        for nm in 380..=780 {
            for (s, v) in sums.iter_mut().zip(cie_1931(nm as f64)) {
                *s += v;
            }
        }
        let total: f64 = sums.iter().sum();
        for s in &sums[..2] {
            assert!((s / total - 1.0 / 3.0).abs() < 0.01, "{sums:?}");
        }
    }

    /// Chromaticity of the Planckian locus at known points: 6500 K is near D65's white, 2000 K
    /// the locus's (0.527, 0.413).
    #[test]
    fn blackbody_chromaticity_follows_the_planckian_locus() {
        let xy = |celsius: f32| {
            let [x, y, z] = blackbody_xyz(celsius);
            (x / (x + y + z), y / (x + y + z))
        };
        let (x, y) = xy(6500.0 + ABSOLUTE_ZERO_CELSIUS);
        assert!(
            (x - 0.3135).abs() < 0.005 && (y - 0.3237).abs() < 0.005,
            "{x} {y}"
        );
        let (x, y) = xy(2000.0 + ABSOLUTE_ZERO_CELSIUS);
        assert!(
            (x - 0.5267).abs() < 0.005 && (y - 0.4133).abs() < 0.005,
            "{x} {y}"
        );
        let [r, g, b] = blackbody_rgb(6504.0 + ABSOLUTE_ZERO_CELSIUS);
        assert!(
            (r / g - 1.0).abs() < 0.1 && (b / g - 1.0).abs() < 0.1,
            "{r} {g} {b}"
        );
    }

    /// The blackbody palette: dark at ambient, brighter and whiter with every degree, the core
    /// at the palette's brightness and overexposed, the tip at the threshold orange-red
    /// (green under a fifth of red, almost no blue) at a few hundredths to a few tenths of it.
    #[test]
    fn the_blackbody_palette_runs_from_invisible_through_orange_red_to_yellow_white() {
        let brightness = 3.0;
        let table = EmissionTable::new(&FirePalette::Blackbody { brightness }, CANDLE);
        let lum = |c: Vec3| 0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z;
        assert!(lum(table.lookup(25.0)) < 1e-6);
        assert!(lum(table.lookup(400.0)) < 1e-3 * brightness);
        // Brighter with every sample; whiter with every one above the Draper point (525 °C),
        // where a hot body starts to glow visibly (below it the colour is of a negligible
        // light).
        let mut last = (0.0, 0.0);
        for k in 1..EMISSION_SAMPLES {
            let c = table.samples[k];
            let hot = CANDLE.ambient + (CANDLE.hottest - CANDLE.ambient) * k as f32 / 47.0 > 525.0;
            let (l, whiteness) = (lum(c), c.y / c.x.max(1e-30));
            assert!(l >= last.0, "sample {k}: {c}");
            assert!(!hot || whiteness >= last.1, "sample {k}: {c}");
            last = (l, if hot { whiteness } else { 0.0 });
        }
        let core = table.lookup(2000.0);
        assert!((lum(core) - brightness).abs() < 1e-3 * brightness, "{core}");
        // 2273 K is orange in linear light (green a third of red); the core is yellow-white
        // because it is overexposed: red and green past 1, where the display or the camera's
        // tone mapper saturates them.
        assert!((0.25..0.5).contains(&(core.y / core.x)), "core {core}");
        assert!(
            core.x > 1.0 && core.y > 1.0 && core.z > 0.02 * core.x,
            "core {core}"
        );
        let tip = table.lookup(800.0);
        assert!(tip.y < 0.2 * tip.x && tip.z < 0.01 * tip.x, "tip {tip}");
        let share = lum(tip) / brightness;
        assert!(
            (0.03..0.3).contains(&share),
            "the tip at {share} of the core"
        );
    }

    /// The artist's ramp reproduces its colours at its ends.
    #[test]
    fn the_ramp_palette_reaches_its_colours() {
        let core = LinearRgba::rgb(4.0, 2.6, 0.9);
        let flame = LinearRgba::rgb(1.6, 0.25, 0.02);
        let hot = LinearRgba::rgb(0.25, 0.08, 0.02);
        let palette = FirePalette::Ramp {
            core_color: core,
            flame_color: flame,
            hot_air_color: hot,
            hot_air_opacity: 0.5,
        };
        let table = EmissionTable::new(&palette, CANDLE);
        assert!(
            table
                .lookup(2000.0)
                .abs_diff_eq(Vec3::new(4.0, 2.6, 0.9), 1e-4)
        );
        assert!(table.lookup(25.0).abs_diff_eq(Vec3::ZERO, 1e-6));
        let just_above = table.lookup(870.0);
        assert!(
            just_above.abs_diff_eq(Vec3::new(1.6, 0.25, 0.02), 0.1),
            "{just_above}"
        );
    }

    /// Temperatures out of order do not make the table non-finite.
    #[test]
    fn degenerate_temperatures_give_a_finite_table() {
        for temperatures in [
            PaletteTemperatures {
                ambient: 25.0,
                flame_threshold: 3000.0,
                hottest: 2000.0,
            },
            PaletteTemperatures {
                ambient: 25.0,
                flame_threshold: 25.0,
                hottest: 25.0,
            },
            PaletteTemperatures {
                ambient: -300.0,
                flame_threshold: -280.0,
                hottest: -273.0,
            },
        ] {
            let table = EmissionTable::new(&FirePalette::default(), temperatures);
            assert!(
                table.samples.iter().all(|c| c.is_finite()),
                "{temperatures:?}"
            );
        }
    }
}
