//! The sphere planners evaluate four samples at once (`flathand::lanes`; eight at once where the
//! processor has AVX-512): the plans must be the same bit for
//! bit with AVX2 (and AVX-512) and with the portable code, and every row must be, bit for bit, the
//! one-sample evaluation at its time (`kinematics(t)`) — including the last, partial block and the
//! block that straddles the middle of the motion, where the polynomials change expansion. (The
//! integral variables are compared with a sample-by-sample quadrature in `quadrature`'s unit
//! tests, and every field of a block with its one-sample evaluation in the structures' unit tests.)

use flathand::structures::sphere_plane::SpherePlane;
use flathand::structures::sphere_three_planes::SphereThreePlanes;
use flathand::{Hand, Plan, Structure};
use std::sync::Mutex;

fn hand(name: &str, planner: Option<&str>, samples: usize) -> Hand {
    let path = format!("{}/hands/{name}", env!("CARGO_MANIFEST_DIR"));
    let mut text = std::fs::read_to_string(path).unwrap();
    if let Some(planner) = planner {
        text = text.replace("\"no_pivoting\"", &format!("\"{planner}\""));
    }
    let text = text.replace("samples = 1001", &format!("samples = {samples}"));
    Hand::from_toml_str(&text, name).unwrap()
}

/// `set_portable` is process-wide: the tests that switch it take turns.
static PORTABLE_SWITCH: Mutex<()> = Mutex::new(());

/// The plan with the dispatched code and with the portable code.
fn both_ways(structure: &dyn Structure) -> (Plan, Plan) {
    let _turn = PORTABLE_SWITCH.lock().unwrap_or_else(|e| e.into_inner());
    if !flathand::lanes::uses_avx2() {
        eprintln!("no AVX2 on this processor: both plans are the portable code");
    }
    if !flathand::lanes::uses_avx512() {
        eprintln!("no AVX-512 on this processor: the eight-lane loops are compared in unit tests");
    }
    let dispatched = structure.plan().unwrap();
    flathand::lanes::set_portable(true);
    let portable = structure.plan();
    flathand::lanes::set_portable(false);
    (dispatched, portable.unwrap())
}

fn assert_same_bits(a: &Plan, b: &Plan) {
    let (a, b) = (&a.trajectory, &b.trajectory);
    assert_eq!(a.names(), b.names());
    assert_eq!(a.rows(), b.rows());
    for i in 0..a.rows() {
        for (c, (x, y)) in a.row(i).iter().zip(b.row(i)).enumerate() {
            assert_eq!(x.to_bits(), y.to_bits(), "row {i}, column {}", a.names()[c]);
        }
    }
}

/// Asserts that the columns `names` of row `i` hold `values`, bit for bit.
fn assert_row(plan: &Plan, i: usize, names: &[&str], values: &[f64]) {
    let table = &plan.trajectory;
    for (name, value) in names.iter().zip(values) {
        let column = table.index(name).unwrap_or_else(|| panic!("column {name}"));
        let planned = table.row(i)[column];
        assert_eq!(
            planned.to_bits(),
            value.to_bits(),
            "{name} at row {i}: planned {planned:e}, one sample {value:e}"
        );
    }
}

#[test]
fn sphere_on_a_plane_rows_are_the_one_sample_evaluation_with_and_without_avx2() {
    // blocks of four: 1001 samples are 250 full blocks and one of 1; 14 are a partial block of 2
    // and a block across the middle of the motion (samples 4–7, τ from 4/13 to 7/13); blocks of
    // eight (sphere_plane with AVX-512): 125 and one of 1, and one of 8 (across the middle) and one
    // of 6
    for samples in [1001, 14] {
        for (file, planner) in [
            ("sphere_plane.toml", None),
            ("sphere_plane.toml", Some("rest_to_rest")),
            ("sphere_plane_three_inputs.toml", None),
        ] {
            let Hand::SpherePlane(h) = hand(file, planner, samples) else {
                unreachable!()
            };
            let structure = SpherePlane::new(&h).unwrap();
            let (plan, portable) = both_ways(&structure);
            assert_same_bits(&plan, &portable);
            let times = plan.trajectory.times();
            for (i, &t) in times.iter().enumerate() {
                let k = structure.kinematics(t);
                let (a, r, u) = (k.angles, k.rates, k.inputs);
                assert_row(
                    &plan,
                    i,
                    &[
                        "phi",
                        "theta",
                        "psi",
                        "phi_dot",
                        "theta_dot",
                        "psi_dot",
                        "u1",
                        "u2",
                    ],
                    &[a[0], a[1], a[2], r[0], r[1], r[2], u[0], u[1]],
                );
                if file == "sphere_plane_three_inputs.toml" {
                    assert_row(
                        &plan,
                        i,
                        &["x_c", "y_c", "u3"],
                        &[k.contact[0], k.contact[1], u[2]],
                    );
                }
            }
        }
    }
}

#[test]
fn three_planes_rows_are_the_one_sample_evaluation_with_and_without_avx2() {
    for samples in [1001, 14] {
        let Hand::SphereThreePlanes(h) = hand("sphere_three_planes.toml", None, samples) else {
            unreachable!()
        };
        let structure = SphereThreePlanes::new(&h).unwrap();
        let (plan, portable) = both_ways(&structure);
        assert_same_bits(&plan, &portable);
        for (i, &t) in plan.trajectory.times().iter().enumerate() {
            let k = structure.kinematics(t);
            let (p, a, w, u) = (k.centre, k.angles, k.omega, k.inputs);
            assert_row(
                &plan,
                i,
                &[
                    "x_o", "y_o", "z_o", "phi", "theta", "psi", "omega_x", "omega_y", "omega_z",
                    "u1", "u2", "u3",
                ],
                &[
                    p.x, p.y, p.z, a[0], a[1], a[2], w.x, w.y, w.z, u[0], u[1], u[2],
                ],
            );
        }
    }
}
