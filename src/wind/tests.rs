//! [`Wind`](super::Wind), [`WindZone`](super::WindZone) and [`WindGust`](super::WindGust): validation, gusts' envelopes, and which zones reach a volume.

use super::*;

#[test]
fn envelope_rises_holds_and_falls() {
    let gust = WindGust::new(Vec3::X, 10.0).with_envelope(1.0, 2.0, 0.5);
    let at = |t: f32| gust.envelope(t);
    assert_eq!((at(-0.1), at(0.0), at(0.5), at(1.0)), (0.0, 0.0, 0.5, 1.0));
    assert_eq!((at(2.9), at(3.0), at(3.25)), (1.0, 1.0, 0.5));
    assert_eq!((at(3.5), at(10.0)), (0.0, 0.0));
    assert_eq!(gust.acceleration_at(0.5), Vec3::new(5.0, 0.0, 0.0));
    // A zero rise starts at full strength; a zero direction pushes nowhere.
    assert_eq!(
        WindGust::new(Vec3::Z, 3.0)
            .with_envelope(0.0, 1.0, 0.0)
            .envelope(0.0),
        1.0
    );
    assert_eq!(
        WindGust::new(Vec3::ZERO, 3.0).acceleration_at(0.5),
        Vec3::ZERO
    );
}

#[test]
fn wind_sums_base_and_overlapping_gusts_and_forgets_finished_ones() {
    let mut wind = Wind::steady(Vec3::new(0.0, 0.0, 1.0));
    let a = WindGust::new(Vec3::X, 4.0).with_envelope(0.0, 1.0, 0.0);
    let b = WindGust::new(Vec3::NEG_X, 1.0).with_envelope(0.0, 0.25, 0.0);
    wind.advance(0.1, [a, b]);
    assert_eq!(wind.acceleration(), Vec3::new(3.0, 0.0, 1.0));
    wind.advance(0.3, []);
    assert_eq!(wind.acceleration(), Vec3::new(4.0, 0.0, 1.0), "b has ended");
    assert_eq!(wind.active_gusts(), 1);
    wind.advance(1.0, []);
    assert_eq!((wind.acceleration(), wind.active_gusts()), (Vec3::Z, 0));
}

#[test]
fn a_zone_turned_and_scaled_with_its_entity_becomes_a_draught_in_the_volume_frame() {
    let zone =
        WindZone::new(ZoneShape::Box(Vec3::new(2.0, 1.0, 4.0)), Vec3::X, 3.0).with_falloff(0.5);
    // Turned a quarter about y, doubled, at (1, 2, 3); the volume at (1, 0, 0).
    let transform = GlobalTransform::from(
        Transform::from_xyz(1.0, 2.0, 3.0)
            .with_rotation(Quat::from_rotation_y(std::f32::consts::FRAC_PI_2))
            .with_scale(Vec3::splat(2.0)),
    );
    let world_from_sim = Affine3A::from_translation(Vec3::X);
    let (wind_zones, reaching) = wind_zones_reaching(
        [(&zone, &transform)].into_iter(),
        &world_from_sim,
        Vec3::splat(2.0),
    );
    let [in_frame] = wind_zones[..] else {
        panic!("one zone");
    };
    assert_eq!(reaching, 1);
    assert!((in_frame.acceleration - Vec3::new(0.0, 0.0, -3.0)).length() < 1e-5);
    assert!((in_frame.half_extents - Vec3::new(2.0, 1.0, 4.0)).length() < 1e-5);
    // The zone's own frame is unscaled: its centre, (0, 2, 3) in the volume, maps to the
    // origin, and a point 1 m along the zone's x (world −z) to 1 m along x.
    let local = in_frame
        .volume_to_zone
        .transform_point3(Vec3::new(0.0, 2.0, 3.0));
    assert!(local.length() < 1e-5, "{local}");
    let along = in_frame
        .volume_to_zone
        .transform_point3(Vec3::new(0.0, 2.0, 2.0));
    assert!((along - Vec3::X).length() < 1e-5, "{along}");
    // A disabled or invalid zone is left out.
    let off = WindZone {
        enabled: false,
        ..zone.clone()
    };
    let bad = WindZone::new(ZoneShape::Sphere(-1.0), Vec3::X, 3.0);
    assert!(
        wind_zones_reaching(
            [(&off, &transform), (&bad, &transform)].into_iter(),
            &world_from_sim,
            Vec3::splat(2.0),
        )
        .0
        .is_empty()
    );
    let error = bad.validate().unwrap_err();
    assert_eq!(error.field, "shape");
    assert!(error.to_string().starts_with("WindZone.shape"));
}

#[test]
fn a_volume_feels_the_zones_that_reach_it_nearest_first_whatever_else_the_world_holds() {
    let zone = |x: f32| {
        (
            WindZone::new(ZoneShape::Sphere(0.5), Vec3::Y, 1.0 + x).with_falloff(0.5),
            GlobalTransform::from_translation(Vec3::new(x, 0.0, 0.0)),
        )
    };
    // Eight zones far across the world, spawned first, and one at the fire.
    let mut world: Vec<_> = (0..MAX_WIND_ZONES)
        .map(|k| zone(100.0 + k as f32))
        .collect();
    world.push(zone(0.0));
    // A fire volume 2 m across at the origin: only the last zone reaches it.
    let half_size = Vec3::splat(1.0);
    let (wind_zones, reaching) = wind_zones_reaching(
        world.iter().map(|(z, t)| (z, t)),
        &Affine3A::IDENTITY,
        half_size,
    );
    assert_eq!((wind_zones.len(), reaching), (1, 1));
    assert_eq!(wind_zones[0].acceleration, Vec3::Y, "the zone at the fire");
    // Twelve that all reach it: it feels the nearest eight.
    let crowd: Vec<_> = (0..12).map(|k| zone(0.2 * k as f32)).collect();
    let (wind_zones, reaching) = wind_zones_reaching(
        crowd.iter().rev().map(|(z, t)| (z, t)),
        &Affine3A::IDENTITY,
        half_size,
    );
    assert_eq!((wind_zones.len(), reaching), (MAX_WIND_ZONES, 12));
    let farthest = wind_zones
        .iter()
        .map(|d| d.acceleration.y - 1.0)
        .fold(0.0, f32::max);
    assert!(farthest < 0.2 * MAX_WIND_ZONES as f32, "{farthest}");
}

#[test]
fn a_steady_wind_with_an_impossible_base_is_not_put_into_effect() {
    for base in [Vec3::new(f32::NAN, 0.0, 0.0), Vec3::new(0.0, 1.0e30, 0.0)] {
        let wind = Wind::steady(base);
        assert!(wind.validate().is_err());
        assert_eq!(wind.acceleration(), Vec3::ZERO, "{base}");
    }
    assert_eq!(Wind::steady(Vec3::X).acceleration(), Vec3::X);
}

#[test]
fn bad_gusts_name_the_field() {
    let error = WindGust::new(Vec3::X, 1.0)
        .with_envelope(-1.0, 1.0, 1.0)
        .validate()
        .unwrap_err();
    assert_eq!(error.field, "rise");
    assert!(error.to_string().starts_with("WindGust.rise"));
    let error = WindGust::new(Vec3::new(f32::NAN, 0.0, 0.0), 1.0)
        .validate()
        .unwrap_err();
    assert_eq!(error.field, "direction.x");
}
