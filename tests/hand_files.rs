//! Malformed and inconsistent hand files: each is refused with an error that names the field and the
//! reason, and none panics.

use flathand::{Error, Hand};

fn base() -> String {
    std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/hands/planar_disc.toml"
    ))
    .unwrap()
}

/// Replaces the first line starting with `key` by `line` (or appends `line` when `key` is empty).
fn edit(key: &str, line: &str) -> String {
    let text = base();
    if key.is_empty() {
        return format!("{text}\n{line}\n");
    }
    let mut done = false;
    text.lines()
        .map(|l| {
            if !done && l.trim_start().starts_with(key) {
                done = true;
                line.to_string()
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// Parses and expects an error whose message contains every fragment.
fn refused(text: &str, fragments: &[&str]) -> Error {
    let error = match std::panic::catch_unwind(|| Hand::from_toml_str(text, "hand.toml")) {
        Ok(Ok(_)) => panic!("accepted, but should be refused for {fragments:?}"),
        Ok(Err(e)) => e,
        Err(_) => panic!("panicked on {fragments:?}"),
    };
    let message = error.to_string();
    for fragment in fragments {
        assert!(message.contains(fragment), "`{message}` lacks `{fragment}`");
    }
    assert!(!message.contains('\n'), "one line: {message}");
    assert_eq!(error.exit_code(), 2);
    error
}

#[test]
fn the_default_hand_is_accepted() {
    Hand::from_toml_str(&base(), "hand.toml").unwrap();
}

#[test]
fn unknown_top_level_field() {
    refused(
        &format!("colour = \"red\"\n{}", base()),
        &["unknown field", "colour", "line 1"],
    );
}

#[test]
fn unknown_field_in_the_forces_table() {
    refused(&edit("", "colour = \"red\""), &["unknown field", "colour"]);
}

#[test]
fn unknown_field_in_a_table() {
    refused(&edit("radius", "radius = 0.05\nradios = 0.05"), &["radios"]);
}

#[test]
fn unknown_structure() {
    refused(
        &edit("structure", "structure = \"planar_dsc\""),
        &["planar_dsc"],
    );
}

#[test]
fn missing_structure() {
    refused(&edit("structure", ""), &["structure"]);
}

#[test]
fn missing_duration() {
    refused(&edit("duration", ""), &["duration"]);
}

#[test]
fn wrong_type() {
    refused(
        &edit("samples", "samples = \"many\""),
        &["samples = \"many\"", "line 19"],
    );
}

#[test]
fn negative_mass() {
    let e = refused(&edit("mass", "mass = -0.2"), &["object.mass", "positive"]);
    assert!(matches!(e, Error::InvalidField { ref field, .. } if field == "object.mass"));
}

#[test]
fn zero_radius() {
    refused(
        &edit("radius", "radius = 0.0"),
        &["object.radius", "positive"],
    );
}

#[test]
fn zero_inertia() {
    refused(
        &edit("# inertia", "inertia = 0.0"),
        &["object.inertia", "positive"],
    );
}

#[test]
fn not_a_number() {
    refused(&edit("x_o", "x_o = nan"), &["start.x_o", "finite"]);
}

#[test]
fn infinite_goal() {
    let text = base().replace("x_o = 0.12", "x_o = inf");
    refused(&text, &["goal.x_o", "finite"]);
}

#[test]
fn too_few_samples() {
    // one sample has no motion; fewer than nine leave the finite-difference stencils of the
    // derivative check nothing to stand on
    for samples in [1, 2, 8] {
        refused(
            &edit("samples", &format!("samples = {samples}")),
            &["motion.samples", "at least 9"],
        );
    }
}

#[test]
fn zero_duration() {
    refused(
        &edit("duration", "duration = 0.0"),
        &["motion.duration", "positive"],
    );
}

#[test]
fn negative_duration() {
    refused(
        &edit("duration", "duration = -1.0"),
        &["motion.duration", "positive"],
    );
}

#[test]
fn kappa_too_large() {
    refused(&edit("kappa", "kappa = 50"), &["motion.kappa", "at most"]);
}

#[test]
fn negative_tip_radius() {
    refused(
        &edit("tip_radius", "tip_radius = -0.01"),
        &["fingers[0].tip_radius"],
    );
}

#[test]
fn zero_segment_mass() {
    refused(
        &edit("segment_masses", "segment_masses = [0.3, 0.0]"),
        &["fingers[0].segment_masses[1]", "positive"],
    );
}

#[test]
fn three_fingers() {
    refused(
        &edit(
            "",
            "[[fingers]]\ntip_radius = 0.01\nsegment_masses = [0.3, 0.15]",
        ),
        &["fingers", "exactly two"],
    );
}

#[test]
fn unreadable_angle() {
    refused(
        &edit("contact_angles", "contact_angles = [\"5pie/4\", \"7pi/4\"]"),
        &["5pie/4", "angle"],
    );
}

#[test]
fn no_contact_description() {
    refused(
        &edit("contact_angles", ""),
        &["start", "contact_angles", "joints"],
    );
}

#[test]
fn overlapping_fingertips() {
    refused(
        &edit("contact_angles", "contact_angles = [\"3pi/2\", \"3pi/2\"]"),
        &["start.contact_angles", "overlap"],
    );
}

/// Joints that put finger 1's tip centre at the disc's centre: inside the object.
#[test]
fn fingertip_inside_the_object() {
    let text = edit(
        "contact_angles",
        "joints = [[0.10, 0.10], [0.06464466094067263, 0.06464466094067263]]",
    );
    refused(&text, &["start.joints[0]", "inside the object"]);
}

#[test]
fn fingertip_off_the_object() {
    let text = edit(
        "contact_angles",
        "joints = [[0.0, 0.0], [0.06464466094067263, 0.06464466094067263]]",
    );
    refused(&text, &["start.joints[0]", "off the object"]);
}

#[test]
fn inconsistent_contact_angles_and_joints() {
    let text = edit(
        "contact_angles",
        "contact_angles = [\"5pi/4\", \"7pi/4\"]\njoints = [[0.05757359312880715, 0.05757359312880715], [0.05757359312880715, 0.06]]",
    );
    let e = Hand::from_toml_str(&text, "hand.toml").unwrap_err();
    assert!(matches!(e, Error::InvalidField { .. }), "{e}");
}

#[test]
fn unknown_force_method() {
    refused(&edit("method", "method = \"max_norm\""), &["max_norm"]);
}

#[test]
fn missing_file_is_a_read_error() {
    let e = Hand::from_file("no/such/hand.toml").unwrap_err();
    assert!(matches!(e, Error::Read { .. }));
    assert!(e.to_string().contains("no/such/hand.toml"));
}
