//! Singular sets checked between samples (issue 16, item 3): a singular function of time that
//! changes sign, or comes within its tolerance of zero, between two samples is refused with exit
//! code 2 naming the finger, the quantity and the crossing time. The crossing is checked here
//! independently of the planner's search: the singular function is recomputed from the object
//! state and the contact formula (77), and must change sign around the reported time.

mod common;

use common::*;
use flathand::structures::special_hand::SpecialHandStructure;
use flathand::{Error, Hand};
use nalgebra::Vector3;
use std::f64::consts::{FRAC_PI_2, PI};
use std::process::Command;

fn example_6_text() -> String {
    std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/hands/special_hand.toml"
    ))
    .unwrap()
}

/// Example 6 with the goal orientation (π/6, 3π/4, −π/8) of the issue.
fn example_6_turned() -> String {
    example_6_text().replace(
        "orientation = [\"pi/6\", \"pi/8\", \"-pi/8\"]",
        "orientation = [\"pi/6\", \"3pi/4\", \"-pi/8\"]",
    )
}

fn structure(text: &str) -> SpecialHandStructure {
    let Hand::SpecialHand(hand) = hand(text) else {
        panic!("a special hand")
    };
    SpecialHandStructure::new(&hand).unwrap()
}

/// The inward normal of a contact at (σ1, σ2) of the object frame in K_b at time t, from the
/// object's orientation (77): n = −Ω (cos σ1 cos σ2, cos σ1 sin σ2, sin σ1).
fn inward_normal(structure: &SpecialHandStructure, t: f64, sigma: (f64, f64)) -> Vector3<f64> {
    let object = structure.object_state(t).unwrap();
    let (s1, s2) = sigma;
    -(object.rotation * Vector3::new(s1.cos() * s2.cos(), s1.cos() * s2.sin(), s1.sin()))
}

/// The refusal of a plan, which must be a singular set between samples.
fn refusal(structure: &SpecialHandStructure) -> (f64, usize, String, f64, String) {
    match flathand::Structure::plan(structure) {
        Err(
            ref e @ Error::SingularSet {
                time,
                finger,
                ref quantity,
                value,
                ref reason,
            },
        ) => {
            assert_eq!(e.exit_code(), 2);
            let message = e.to_string();
            assert!(!message.contains('\n'), "{message}");
            (time, finger, quantity.clone(), value, reason.clone())
        }
        other => panic!(
            "expected a singular set between samples, got {:?}",
            other.map(|_| ())
        ),
    }
}

/// Example 6 turned by 3π/4 in pitch: finger 1's inward normal crosses the roller plane (n_z = 0
/// for a = e_x, b = e_y) between the samples at 0.476 s and 0.477 s. Before: exit 1, "integration
/// failed … non-finite state". Now exit 2 naming finger 1, n·(a×b) and the crossing time, where
/// the independently computed n_z changes sign.
#[test]
fn example_6_turned_by_three_quarters_pi_is_refused_at_the_roller_plane_crossing() {
    let s = structure(&example_6_turned());
    let (time, finger, quantity, value, reason) = refusal(&s);
    assert_eq!(finger, 1);
    assert_eq!(quantity, "n·(a×b)");
    assert!(value.abs() < 1e-6, "{value}");
    assert!(time > 0.476 && time < 0.477, "{time}");
    assert!(
        reason.contains("finger 1") && reason.contains("(69)") && reason.contains("changes sign"),
        "{reason}"
    );
    // finger 1: σ1 = 7π/6 fixed, σ2 from −π/4 to −π/2 along s(t) = (x_o − 0.1)/0.05
    let normal_z = |t: f64| {
        let x = s.object_state(t).unwrap().position[0].x;
        let progress = (x - 0.1) / 0.05;
        let sigma2 = -PI / 4.0 + (-PI / 2.0 + PI / 4.0) * progress;
        inward_normal(&s, t, (7.0 * PI / 6.0, sigma2)).z
    };
    let (before, after) = (normal_z(time - 1e-6), normal_z(time + 1e-6));
    assert!(before * after < 0.0, "{before} {after}");
    assert!(before.abs() < 1e-5 && after.abs() < 1e-5);
    // the samples on either side are regular: the crossing is strictly between them
    assert!(normal_z(0.476).abs() > 1e-4 && normal_z(0.477).abs() > 1e-4);
}

/// The same reproducer through the command line: exit code 2, one line naming finger 1, the
/// quantity and the time, and no plan directory written.
#[test]
fn the_command_line_exits_2_on_the_turned_example_6() {
    let dir = std::env::temp_dir().join(format!("flathand-singular-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("turned.toml");
    std::fs::write(&file, example_6_turned()).unwrap();
    let out = dir.join("plan");
    let output = Command::new(env!("CARGO_BIN_EXE_flathand"))
        .arg("plan")
        .arg(&file)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(2), "{stderr}");
    assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
    assert!(
        stderr.contains("finger 1")
            && stderr.contains("n·(a×b)")
            && stderr.contains("t = 0.4763")
            && !stderr.contains("integration failed"),
        "{stderr}"
    );
    assert!(!out.exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A generic hand of `m` fingers with default rollers (a = e_x, b = e_y, so n·(a×b) = n_z), the
/// contacts fixed on the object at latitude −0.4 and spread in longitude (offset 0.3), the ball
/// rolled by 1 rad about x: contacts with sin σ2 > 0.42 cross the roller plane.
fn generic_hand(m: usize, samples: usize) -> (String, Vec<(f64, f64)>) {
    let mut text = format!(
        "structure = \"special_hand\"\n[motion]\nduration = 1.0\nsamples = {samples}\n\
         [object]\nmass = 0.2\nradius = 0.1\n"
    );
    for _ in 0..m {
        text += "[[fingers]]\nbase = [0.0, 0.0, 0.0]\ntip_radius = 0.02\n\
                 segment_masses = [0.3, 0.2, 0.1]\ntip_mass = 0.05\n";
    }
    let contacts: Vec<(f64, f64)> = (0..m)
        .map(|k| (-0.4, 2.0 * PI * k as f64 / m as f64 + 0.3))
        .collect();
    let list = contacts
        .iter()
        .map(|(a, b)| format!("[{a:?}, {b:?}]"))
        .collect::<Vec<_>>()
        .join(", ");
    text += &format!(
        "[start]\nposition = [0.1, 0.1, 0.1]\norientation = [0.0, 0.0, 0.0]\ncontacts = [{list}]\n\
         [goal]\nposition = [0.12, 0.1, 0.15]\norientation = [0.0, 0.0, 1.0]\ncontacts = [{list}]\n"
    );
    (text, contacts)
}

/// Generic 3–10-finger hands whose contacts at latitude −0.4 cross the roller plane between
/// samples: refused naming the first finger to cross and the crossing time, which does not depend
/// on the sample grid (101 or 1001 samples) and where n_z of that finger, recomputed here, changes
/// sign; no finger crosses earlier.
#[test]
fn generic_hands_crossing_the_roller_plane_between_samples_are_refused() {
    for m in 3..=10 {
        let mut times = Vec::new();
        for samples in [101, 1001] {
            let (text, contacts) = generic_hand(m, samples);
            let s = structure(&text);
            let (time, finger, quantity, value, reason) = refusal(&s);
            assert_eq!(quantity, "n·(a×b)");
            assert!(value.abs() < 1e-6);
            assert!((1..=m).contains(&finger), "{finger}");
            assert!(reason.contains(&format!("finger {finger}:")), "{reason}");
            let nz = |i: usize, t: f64| inward_normal(&s, t, contacts[i]).z;
            let (before, after) = (nz(finger - 1, time - 1e-7), nz(finger - 1, time + 1e-7));
            assert!(before * after < 0.0, "m = {m}: {before} {after} at {time}");
            // no finger is near the roller plane earlier (on a fine grid)
            for i in 0..m {
                for k in 0..1000 {
                    let t = time * k as f64 / 1000.0;
                    assert!(nz(i, t) > 1e-6, "m = {m}: finger {} at {t}", i + 1);
                }
            }
            // the crossing is strictly between samples (none within 1e-6 of the plane)
            let h = 1.0 / (samples - 1) as f64;
            let k = (time / h).floor();
            assert!(
                nz(finger - 1, k * h).abs() > 1e-6 && nz(finger - 1, (k + 1.0) * h).abs() > 1e-6
            );
            times.push(time);
        }
        assert!((times[0] - times[1]).abs() < 1e-12, "m = {m}: {times:?}");
    }
}

/// A hand whose pitch passes π/2 between samples while nothing else is singular: fingers 1 and 2
/// hold the ball at ±y (invariant under the pitch, rollers about x and z), finger 3 stays under
/// the ball (its contact moves over the object by the pitch). With the goal pitch 3π/4 the RPY
/// chart is singular (cos θ = 0) at the time θ = π/2; the docs say the plan is refused — before,
/// it was accepted. The same hand with the goal pitch π/3 plans and verifies.
fn pitching_hand(goal_pitch: &str, goal_contact: &str) -> String {
    format!(
        r#"
structure = "special_hand"
[motion]
duration = 1.0
samples = 1001
[object]
mass = 0.2
radius = 0.1
[[fingers]]
base = [0.0, 0.3, 0.0]
tip_radius = 0.02
segment_masses = [0.3, 0.2, 0.1]
tip_mass = 0.05
roller_axes = [[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]
[[fingers]]
base = [0.0, -0.1, 0.0]
tip_radius = 0.02
segment_masses = [0.3, 0.2, 0.1]
tip_mass = 0.05
roller_axes = [[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]
[[fingers]]
base = [0.1, 0.1, -0.1]
tip_radius = 0.02
segment_masses = [0.3, 0.2, 0.1]
tip_mass = 0.05
[start]
position = [0.1, 0.1, 0.1]
orientation = [0.0, 0.0, 0.0]
contacts = [[0.0, "pi/2"], [0.0, "-pi/2"], ["-pi/2", 0.0]]
[goal]
position = [0.12, 0.1, 0.15]
orientation = [0.0, "{goal_pitch}", 0.0]
contacts = [[0.0, "pi/2"], [0.0, "-pi/2"], ["{goal_contact}", 0.0]]
"#
    )
}

#[test]
fn a_pitch_through_half_pi_between_samples_is_refused_naming_cos_theta() {
    let s = structure(&pitching_hand("3pi/4", "pi/4"));
    let (time, finger, quantity, value, reason) = refusal(&s);
    assert_eq!(finger, 0);
    assert_eq!(quantity, "cos θ");
    assert!(value.abs() < 1e-6);
    assert!(
        reason.contains("cos θ") && reason.contains("θ passes"),
        "{reason}"
    );
    // θ(t) recomputed: below π/2 just before, above just after, and no sample within the tolerance
    let theta = |t: f64| s.object_state(t).unwrap().angles[0][1];
    assert!(theta(time - 1e-6) < FRAC_PI_2 && theta(time + 1e-6) > FRAC_PI_2);
    let k = (time * 1000.0).floor();
    assert!(theta(k / 1000.0).cos().abs() > 1e-6 && theta((k + 1.0) / 1000.0).cos().abs() > 1e-6);
    // the roller planes are far: the refusal is the chart's
    for i in 0..3 {
        for t in [0.0, time - 1e-3, time + 1e-3, 1.0] {
            assert!(s.roller_plane_value(i, t).abs() > 0.99);
        }
    }
    // the same hand with the pitch kept below π/2 plans and verifies
    let (_, _, report) = plan_and_report(&hand(&pitching_hand("pi/3", "-pi/6")));
    assert_checks(&report, DYNAMIC_CHECKS);
}

/// Kept: a pure translation whose contacts slide from latitude −0.4 to +0.4, so that the sample at
/// the midpoint lies exactly on the roller plane (n_z = 0): refused at that sample, naming finger 1
/// and the sample time, by the check of the samples themselves.
#[test]
fn a_sample_exactly_on_the_roller_plane_is_refused_at_that_sample() {
    let (text, _) = generic_hand(3, 1001);
    let at = text.find("[goal]").unwrap();
    let text = format!(
        "{}{}",
        &text[..at],
        text[at..].replace("[-0.4,", "[0.4,").replace(
            "orientation = [0.0, 0.0, 1.0]",
            "orientation = [0.0, 0.0, 0.0]"
        )
    );
    let s = structure(&text);
    match flathand::Structure::plan(&s) {
        Err(e @ Error::Singular { time, .. }) => {
            assert_eq!(time, 0.5);
            assert_eq!(e.exit_code(), 2);
            let message = e.to_string();
            assert!(
                message.contains("finger 1") && message.contains("(69)"),
                "{message}"
            );
        }
        other => panic!("expected the sample's refusal, got {:?}", other.map(|_| ())),
    }
}

/// The shipped special hands are not refused (their |n·(a×b)| stays ≥ 0.44, |θ| ≤ π/8).
#[test]
fn the_shipped_special_hands_plan() {
    for name in [
        "special_hand.toml",
        "special_hand_four_fingers.toml",
        "special_hand_friction.toml",
    ] {
        let structure = flathand::structures::build(&hand_file(name)).unwrap();
        assert!(structure.plan().is_ok(), "{name}");
    }
}

/// Generic 3-finger hand rolled by 1 rad about x with finger 1's rollers chosen so that its
/// n·(a×b) touches zero without changing sign at the pitch ψ* (a double zero): with n(ψ) = R_x(ψ) n₀
/// and a×b ∥ e_x − (n*·e_x) n*, n*= n(ψ*), f(ψ) = n₀ₓ(1 − n₀ₓ²)(1 − cos(ψ − ψ*)) up to the norm.
/// ψ* is ψ at t* = 0.305 s, midway between the samples at 0.30 and 0.31 (101 samples), where
/// |f| ≈ 4e-6 > 1e-6: no sample sees the touch. Fingers 2 and 3 roll about y and z, so their
/// n·(a×b) = n_x is constant. Refused naming finger 1 at a time where |ψ − ψ*| < 5e-3; with
/// a×b tilted by 1e-4 along ±n* (minimum about 1e-4, no sign change) the plan is not refused.
fn touching_hand(lift: f64) -> String {
    let (text, contacts) = generic_hand(3, 101);
    // ψ at t* from the planner's profile, read through a regular structure
    let psi_star = structure(&text).object_state(0.305).unwrap().angles[0][2];
    let (s1, s2) = contacts[0];
    let n0 = -Vector3::new(s1.cos() * s2.cos(), s1.cos() * s2.sin(), s1.sin());
    let rotation = nalgebra::Rotation3::from_axis_angle(&Vector3::x_axis(), psi_star);
    let n_star = rotation * n0;
    // lifted towards the side f already has away from the touch (the sign of n₀ₓ), so that the
    // lifted f keeps its sign
    let c = (Vector3::x() - n_star * n_star.x).normalize() + lift * n0.x.signum() * n_star;
    let c = c.normalize();
    let a = c.cross(&Vector3::z()).normalize();
    let b = c.cross(&a);
    assert!((a.cross(&b) - c).norm() < 1e-15);
    let axes = |a: Vector3<f64>, b: Vector3<f64>| {
        format!(
            "roller_axes = [[{:?}, {:?}, {:?}], [{:?}, {:?}, {:?}]]\n",
            a.x, a.y, a.z, b.x, b.y, b.z
        )
    };
    let mut fingers = 0;
    text.lines()
        .map(|line| {
            let mut line = format!("{line}\n");
            if line.starts_with("tip_mass") {
                fingers += 1;
                line += &if fingers == 1 {
                    axes(a, b)
                } else {
                    axes(Vector3::y(), Vector3::z())
                };
            }
            line
        })
        .collect::<String>()
}

#[test]
fn a_touch_of_the_roller_plane_between_samples_is_refused_and_a_near_miss_is_not() {
    let s = structure(&touching_hand(0.0));
    let psi = |t: f64| s.object_state(t).unwrap().angles[0][2];
    let psi_star = psi(0.305);
    // the samples around the touch are regular
    for t in [0.30, 0.31] {
        assert!(s.roller_plane_value(0, t).abs() > 1e-6, "{t}");
    }
    let (time, finger, quantity, value, reason) = refusal(&s);
    assert_eq!((finger, quantity.as_str()), (1, "n·(a×b)"));
    assert!(value.abs() < 1e-6, "{value}");
    assert!(time > 0.30 && time < 0.31, "{time}");
    assert!((psi(time) - psi_star).abs() < 5e-3, "{time}");
    assert!(reason.contains("comes within"), "{reason}");
    // tilted away: the minimum of |n·(a×b)| is about 1e-4, above the tolerance
    let near_miss = structure(&touching_hand(1e-4));
    let smallest = (0..=1000)
        .map(|k| near_miss.roller_plane_value(0, k as f64 / 1000.0).abs())
        .fold(f64::INFINITY, f64::min);
    assert!(smallest > 1e-5 && smallest < 1e-3, "{smallest}");
    assert!(flathand::Structure::plan(&near_miss).is_ok());
}
