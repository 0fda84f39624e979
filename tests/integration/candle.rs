//! The candle room's fire (`examples/candle_room.rs`, shared through
//! `tests/support/candle_fire.rs`) headless on the CPU solver: with the window open the flame
//! leans away from it and its edge on the window side draws back; a hand passed over it
//! drags it along; it burns the same flame at any frame rate; blown out, its wick smokes
//! (a report).
//!
//! `cargo test --test integration candle -- --nocapture` prints the figures.

#[path = "../support/candle_fire.rs"]
pub(crate) mod candle_fire;

use crate::common::{create_app, mean, set_frame_time};
use bevy::prelude::*;
use bevy_sph_fire::prelude::*;
use candle_fire::{
    CandleFire, GUST_OPEN_FOR, GUST_TIME, WICK, candle_settings, candle_wick_size,
    spawn_candle_fire, spawn_room_colliders, window_air_speed, window_draught,
};

/// What the flame does with the window shut and then open.
struct Outcome {
    /// Mean flame width (x) with the window shut.
    upright_width: f32,
    /// How far the mean flame centroid moved along x once the window opened.
    shift: f32,
    /// The farthest any flame particle got on the window side (+x) of the wick while open.
    farthest_towards_window: f32,
    /// The same with the window shut.
    upright_reach: f32,
}

fn burn() -> Outcome {
    let mut app = create_app(candle_settings());
    set_frame_time(&mut app, 1.0 / 60.0);
    let CandleFire {
        volume,
        window_zone,
        ..
    } = spawn_candle_fire(app.world_mut());
    spawn_room_colliders(app.world_mut());
    let sample = |app: &mut App, frames: u32| -> Vec<FireStats> {
        (0..frames)
            .map(|_| {
                app.update();
                *app.world().get::<FireStats>(volume).unwrap()
            })
            .collect()
    };
    // The flame forms in about half a second.
    sample(&mut app, 36);
    let upright = sample(&mut app, 24);
    let upright_reach = upright
        .iter()
        .map(|s| s.max.x - WICK.x)
        .fold(f32::MIN, f32::max);
    let (air_speed, gust) = (
        window_air_speed(true, None),
        window_draught(true, window_zone),
    );
    app.world_mut()
        .get_mut::<WindZone>(window_zone)
        .unwrap()
        .air_speed = air_speed;
    app.world_mut().write_message(gust);
    sample(&mut app, 24);
    let open = sample(&mut app, 36);
    assert!(open.iter().all(|s| s.is_lit()), "the flame stays lit");
    // Of the room's solids only the candle's body (its domed top) reaches the fire's box,
    // whose floor is 2 mm above it (`FLOOR_CLEARANCE`); none of the air is inside it.
    let solver = app
        .world()
        .get::<bevy_sph_fire::CpuSimulation>(volume)
        .unwrap()
        .solver();
    let solids = solver
        .boundary()
        .expect("the candle's body is a solid of the fire");
    assert_eq!(solids.colliders.len(), 1);
    let deepest = solver
        .particles()
        .positions
        .iter()
        .map(|&p| -solids.colliders[0].signed_distance(p))
        .fold(f32::MIN, f32::max);
    assert!(deepest <= 1e-5, "air {deepest} m inside the candle");
    let centroid = |s: &[FireStats]| mean(s.iter().map(|s| s.centroid.x));
    Outcome {
        upright_width: mean(upright.iter().map(|s| s.size().x)),
        upright_reach,
        shift: centroid(&open) - centroid(&upright),
        farthest_towards_window: open
            .iter()
            .map(|s| s.max.x - WICK.x)
            .fold(f32::MIN, f32::max),
    }
}

/// With the window open the flame leans away from it by a third of its width or more (its
/// base stays on the wick, which holds it; its body leans), and its edge on the window side
/// draws back to less than half as far from the wick as with the window shut.
#[test]
fn with_the_window_open_the_candle_leans_away_and_its_window_side_draws_back() {
    let open = burn();
    println!(
        "upright width {:.1} mm, reaching {:.1} mm towards the window; the window opens: \
         centroid moves {:+.1} mm, flame reaches {:.1} mm towards the window (the wick is \
         {:.1} mm wide)",
        open.upright_width * 1e3,
        open.upright_reach * 1e3,
        open.shift * 1e3,
        open.farthest_towards_window * 1e3,
        candle_wick_size().x * 1e3
    );
    assert!(
        open.farthest_towards_window < 0.5 * open.upright_reach,
        "the flame's window side draws back: {} m against {} m upright",
        open.farthest_towards_window,
        open.upright_reach
    );
    assert!(
        open.shift <= -open.upright_width / 3.0,
        "the flame leans away from the window: {} m against a {} m wide flame",
        open.shift,
        open.upright_width
    );
}

/// A hand passed over the candle is a moving collider inside the fire's box: no air gets into
/// it, and the flame under it is dragged along the way it moves.
#[test]
fn a_hand_passed_over_the_candle_drags_the_flame_and_no_air_gets_into_it() {
    use candle_fire::{HAND_SPEED, HAND_START, hand_at, hand_collider};
    let mut app = create_app(candle_settings());
    let frame = 1.0 / 60.0;
    set_frame_time(&mut app, frame);
    let volume = spawn_candle_fire(app.world_mut()).volume;
    spawn_room_colliders(app.world_mut());
    for _ in 0..36 {
        app.update();
    }
    let settled: Vec<FireStats> = (0..24)
        .map(|_| {
            app.update();
            *app.world().get::<FireStats>(volume).unwrap()
        })
        .collect();
    let hand = app.world_mut().spawn((hand_collider(), hand_at(0.0))).id();
    let (mut over, mut deepest) = (Vec::new(), f32::MIN);
    // It is over the wick 0.3 to 0.5 s into its pass.
    for k in 1..=30 {
        let t = k as f32 * frame;
        *app.world_mut().get_mut::<Transform>(hand).unwrap() = hand_at(t);
        app.update();
        let stats = *app.world().get::<FireStats>(volume).unwrap();
        let x = HAND_START + HAND_SPEED * t;
        if (x - WICK.x).abs() < 0.015 {
            over.push(stats);
        }
        let solver = app
            .world()
            .get::<bevy_sph_fire::CpuSimulation>(volume)
            .unwrap()
            .solver();
        if let Some(solids) = solver.boundary() {
            for c in &solids.colliders {
                for &p in &solver.particles().positions {
                    deepest = deepest.max(-c.signed_distance(p));
                }
            }
        }
    }
    let centroid = |s: &[FireStats]| mean(s.iter().map(|s| s.centroid.x - WICK.x));
    let top = |s: &[FireStats]| mean(s.iter().map(|s| s.max.y - WICK.y));
    println!(
        "a hand over the candle at {HAND_SPEED} m/s: flame centroid {:+.1} mm off the wick \
         while it passes ({:+.1} mm before), top {:.1} mm above the wick ({:.1} mm before); \
         deepest air inside a solid {deepest:.2e} m",
        centroid(&over) * 1e3,
        centroid(&settled) * 1e3,
        top(&over) * 1e3,
        top(&settled) * 1e3
    );
    assert!(!over.is_empty());
    assert!(
        deepest <= 1e-5,
        "air {deepest} m inside the hand or the candle"
    );
    // Dragged: while the hand passes, the flame's centroid moves the way the hand does, by
    // more than the flame's own wander at rest.
    let dragged = (centroid(&over) - centroid(&settled)) * HAND_SPEED.signum();
    let wander = settled
        .iter()
        .map(|s| (s.centroid.x - WICK.x - centroid(&settled)).abs())
        .fold(0.0, f32::max);
    assert!(
        dragged > wander.max(0.5e-3),
        "the flame is dragged with the hand: {:.2} mm its way, against a wander of {:.2} mm",
        dragged * 1e3,
        wander * 1e3
    );
}

/// The candle room's fire (window shut) at `fps` frames a second: its mean flame height and
/// flame particle count over 1.5 s after 0.5 s, once the flame has formed.
fn candle_at(fps: f32) -> (f32, f32) {
    let mut app = create_app(candle_settings());
    set_frame_time(&mut app, 1.0 / fps);
    let volume = spawn_candle_fire(app.world_mut()).volume;
    spawn_room_colliders(app.world_mut());
    let frames = |seconds: f32| (seconds * fps).round() as u32;
    for _ in 0..frames(0.5) {
        app.update();
    }
    let samples: Vec<FireStats> = (0..frames(1.5))
        .map(|_| {
            app.update();
            *app.world().get::<FireStats>(volume).unwrap()
        })
        .collect();
    assert!(samples.iter().all(|s| s.is_lit()), "at {fps} fps");
    (
        mean(samples.iter().map(|s| s.size().y)),
        mean(samples.iter().map(|s| s.flame_particles as f32)),
    )
}

#[test]
fn the_candle_burns_the_same_flame_at_30_60_and_144_frames_a_second() {
    let rates = [30.0, 60.0, 144.0];
    // Three apps that share nothing, each on a thread of its own: the test's longest part
    // would otherwise run on one core at the end of the suite.
    let flames = std::thread::scope(|scope| {
        rates
            .map(|fps| scope.spawn(move || candle_at(fps)))
            .map(|run| run.join().expect("a rate's run panicked"))
    });
    for (fps, (height, count)) in rates.iter().zip(&flames) {
        println!(
            "{fps} fps: mean flame height {:.2} mm, {count:.1} flame particles",
            height * 1e3
        );
    }
    // Against the three rates' mean: no rate is the reference.
    let height = mean(flames.iter().map(|f| f.0));
    let count = mean(flames.iter().map(|f| f.1));
    for (fps, (h, c)) in rates.iter().zip(&flames) {
        assert!(
            (h / height - 1.0).abs() < 0.05,
            "{fps} fps: height {h} against {height}"
        );
        assert!(
            (c / count - 1.0).abs() < 0.05,
            "{fps} fps: {c} flame particles against {count}"
        );
    }
}

/// The example's blow-out at 30 fps: a gust bursts the window open at 1.5 s (8 m/s at the
/// window for half a second) and it shuts again `GUST_OPEN_FOR` later. Every 0.1 s it prints
/// whether the candle burns, its wick's temperature and release, the smoke and vapour in the
/// fire's box and the most smoke any particle holds: what the README's animation draws.
/// `cargo test --test integration blown_out_candle_rooms -- --ignored --nocapture` (a minute).
#[test]
#[ignore = "a report: about a minute; run with --ignored --nocapture"]
fn the_blown_out_candle_rooms_smoke_rises_in_still_air() {
    let fps = 30.0;
    let mut app = create_app(candle_settings());
    set_frame_time(&mut app, 1.0 / fps);
    let CandleFire {
        volume,
        window_zone,
        wick,
    } = spawn_candle_fire(app.world_mut());
    spawn_room_colliders(app.world_mut());
    let (gust, shut) = (1.5, 1.5 + GUST_OPEN_FOR);
    let mut most_smoke_after_shutting = 0.0f32;
    for frame in 0..(3.5 * fps) as u32 {
        let t = frame as f32 / fps;
        let open = (gust..shut).contains(&t);
        if (t - gust).abs() < 0.5 / fps || (t - shut).abs() < 0.5 / fps {
            app.world_mut()
                .write_message(window_draught(open, window_zone));
        }
        let air = window_air_speed(open, (t >= gust).then_some(t - gust));
        app.world_mut()
            .get_mut::<WindZone>(window_zone)
            .unwrap()
            .air_speed = air;
        app.update();
        let stats = app.world().get::<FireStats>(volume).unwrap();
        let state = app.world().get::<FuelSourceState>(wick).unwrap();
        let most = app
            .world()
            .get::<bevy_sph_fire::CpuSimulation>(volume)
            .unwrap()
            .solver()
            .particles()
            .compositions
            .iter()
            .map(|c| c.smoke)
            .fold(0.0, f32::max);
        if t >= shut {
            most_smoke_after_shutting = most_smoke_after_shutting.max(most);
        }
        if frame % 3 == 0 {
            println!(
                "{t:.1} s: window air {air} m/s, burning {}, wick {:.0} °C releasing {:.2e} \
                 kg/s; smoke {:.2e} kg, vapour {:.2e} kg, at most {:.2} % smoke in a particle",
                state.is_burning(),
                state.wick_temperature().unwrap_or(f32::NAN),
                state.release_rate(),
                stats.smoke_mass,
                stats.fuel_mass,
                100.0 * most
            );
        }
        if t > gust + GUST_TIME + 0.2 {
            assert!(
                !state.is_burning(),
                "the gust left the candle burning at {t:.2} s"
            );
        }
    }
    assert!(
        most_smoke_after_shutting > 0.01,
        "once the window shut no particle held 1 % smoke: at most {most_smoke_after_shutting}"
    );
}
