//! Tests of the verification integrator against closed-form solutions.

use flathand::integrate::{integrate, Method, OdeError, OdeSettings};
use flathand::Error;
use nalgebra::{SVector, Vector1, Vector2, Vector3};

const METHODS: [Method; 2] = [Method::Dop853, Method::DormandPrince54];

fn linspace(a: f64, b: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|k| a + (b - a) * k as f64 / (n - 1) as f64)
        .collect()
}

fn with(method: Method) -> OdeSettings {
    OdeSettings {
        method,
        ..OdeSettings::default()
    }
}

/// y' = A y with A = diag(−1, −10): error at every grid time ≤ 1e-12 absolute and 1e-10 relative
/// (while the component is above atol).
#[test]
fn exponential_decay() {
    for m in METHODS {
        let grid = linspace(0.0, 5.0, 51);
        let mut out = Vec::new();
        let y0 = Vector2::new(1.0, 2.0);
        let stats = integrate(
            |_, y: &Vector2<f64>| Vector2::new(-y[0], -10.0 * y[1]),
            &grid,
            y0,
            &with(m),
            &mut out,
        )
        .unwrap();
        assert_eq!(out.len(), grid.len());
        let (mut worst_abs, mut worst_rel): (f64, f64) = (0.0, 0.0);
        for (t, y) in grid.iter().zip(&out) {
            let exact = Vector2::new((-t).exp(), 2.0 * (-10.0 * t).exp());
            worst_abs = worst_abs.max((y - exact).abs().max());
            worst_rel = worst_rel.max((y[0] - exact[0]).abs() / exact[0]);
        }
        println!("{m:?} exp decay: abs {worst_abs:.2e}, rel(y1) {worst_rel:.2e}, {stats:?}");
        assert!(worst_abs <= 1e-12, "{m:?}: {worst_abs:e}");
        assert!(worst_rel <= 1e-10, "{m:?}: {worst_rel:e}");
        assert!(stats.steps > 0 && stats.evaluations > stats.steps);
    }
}

/// Harmonic oscillator x'' = −x over 10 periods, 1001 samples: global error ≤ 1e-10 at every grid
/// time with the default settings (and with DOPRI5 at the same tolerances).
#[test]
fn harmonic_oscillator_ten_periods() {
    let t_end = 20.0 * std::f64::consts::PI;
    let grid = linspace(0.0, t_end, 1001);
    for m in METHODS {
        let mut out = Vec::new();
        let stats = integrate(
            |_, y: &Vector2<f64>| Vector2::new(y[1], -y[0]),
            &grid,
            Vector2::new(1.0, 0.0),
            &with(m),
            &mut out,
        )
        .unwrap();
        let mut worst: f64 = 0.0;
        for (t, y) in grid.iter().zip(&out) {
            worst = worst.max((y - Vector2::new(t.cos(), -t.sin())).abs().max());
        }
        println!("{m:?} oscillator 10 periods: worst global error {worst:.2e}, {stats:?}");
        assert!(worst <= 1e-10, "{m:?}: {worst:e}");
    }
    // The default is DOP853.
    assert_eq!(OdeSettings::default().method, Method::Dop853);
}

/// y' = y², y(0) = 1: y = 1/(1 − t), integrated up to t = 0.9 (y = 10); relative error ≤ 1e-10.
#[test]
fn riccati_known_solution() {
    let grid = linspace(0.0, 0.9, 91);
    for m in METHODS {
        let mut out = Vec::new();
        integrate(
            |_, y: &Vector1<f64>| Vector1::new(y[0] * y[0]),
            &grid,
            Vector1::new(1.0),
            &with(m),
            &mut out,
        )
        .unwrap();
        let mut worst: f64 = 0.0;
        for (t, y) in grid.iter().zip(&out) {
            let exact = 1.0 / (1.0 - t);
            worst = worst.max((y[0] - exact).abs() / exact);
        }
        println!("{m:?} y' = y²: worst relative error {worst:.2e}");
        assert!(worst <= 1e-10, "{m:?}: {worst:e}");
    }
}

/// Euler's equations of a free rigid body, I ω̇ = (I ω) × ω: the kinetic energy ½ ωᵀIω and
/// |Iω|² are conserved to ≤ 1e-10 relative over 50 s (many tumbling periods about the
/// intermediate axis neighbourhood).
#[test]
fn rigid_body_conserves_energy_and_momentum() {
    let inertia = Vector3::new(1.0, 2.0, 3.0);
    let rhs = |_: f64, w: &Vector3<f64>| {
        let l = inertia.component_mul(w);
        l.cross(w).component_div(&inertia)
    };
    let energy = |w: &Vector3<f64>| 0.5 * inertia.component_mul(w).dot(w);
    let momentum = |w: &Vector3<f64>| inertia.component_mul(w).norm_squared();
    let grid = linspace(0.0, 50.0, 501);
    let w0 = Vector3::new(1.0, 0.9, 0.5);
    for m in METHODS {
        let mut out = Vec::new();
        integrate(rhs, &grid, w0, &with(m), &mut out).unwrap();
        let (e0, l0) = (energy(&w0), momentum(&w0));
        let mut worst: f64 = 0.0;
        for w in &out {
            worst = worst
                .max((energy(w) - e0).abs() / e0)
                .max((momentum(w) - l0).abs() / l0);
        }
        println!("{m:?} rigid body: worst relative drift {worst:.2e}");
        assert!(worst <= 1e-10, "{m:?}: {worst:e}");
        // It really tumbles: ω changes by O(1).
        assert!(out.iter().any(|w| (w - w0).norm() > 0.5));
    }
}

/// Order of convergence: with tolerances so loose that every step is accepted and an initial step
/// equal to the grid spacing, the integrator takes exactly one step per grid interval, i.e. it is a
/// fixed-step method. Halving the step must divide the global error by ≈ 2^p: the observed order
/// log2(e(h)/e(h/2)) is within ±0.35 of 5 (DOPRI5) and 8 (DOP853).
#[test]
fn order_of_convergence() {
    let cases = [
        (Method::DormandPrince54, [0.2f64, 0.1, 0.05], 5.0),
        (Method::Dop853, [0.5, 0.25, 0.125], 8.0),
    ];
    let t_end: f64 = 10.0;
    for (m, steps, p) in cases {
        let mut errors = Vec::new();
        for h in steps {
            let n = (t_end / h).round() as usize + 1;
            let grid = linspace(0.0, t_end, n);
            let settings = OdeSettings {
                rtol: 0.5,
                atol: 1e6,
                initial_step: Some(h),
                method: m,
                ..OdeSettings::default()
            };
            let mut out = Vec::new();
            let stats = integrate(
                |_, y: &Vector2<f64>| Vector2::new(y[1], -y[0]),
                &grid,
                Vector2::new(1.0, 0.0),
                &settings,
                &mut out,
            )
            .unwrap();
            assert_eq!(stats.steps, n - 1, "{m:?}: not one step per interval");
            assert_eq!(stats.rejected, 0);
            let y = out[n - 1];
            errors.push((y - Vector2::new(t_end.cos(), -t_end.sin())).norm());
        }
        for w in errors.windows(2) {
            let observed = (w[0] / w[1]).log2();
            println!(
                "{m:?}: errors {:.2e} -> {:.2e}, observed order {observed:.3}",
                w[0], w[1]
            );
            assert!(
                (observed - p).abs() < 0.35,
                "{m:?}: observed order {observed}"
            );
        }
    }
}

/// Tolerance proportionality: shrinking rtol and atol by 100 shrinks the global error by at least
/// 10 (ideal: 100), for both pairs, over ten periods of the oscillator. The grid has only its two
/// end points, so the steps are chosen by the error control alone.
#[test]
fn error_shrinks_with_tolerance() {
    let grid = [0.0, 20.0 * std::f64::consts::PI];
    for m in METHODS {
        let mut errs = Vec::new();
        for tol in [1e-6, 1e-8, 1e-10] {
            let settings = OdeSettings {
                rtol: tol,
                atol: tol,
                method: m,
                ..OdeSettings::default()
            };
            let mut out = Vec::new();
            integrate(
                |_, y: &Vector2<f64>| Vector2::new(y[1], -y[0]),
                &grid,
                Vector2::new(1.0, 0.0),
                &settings,
                &mut out,
            )
            .unwrap();
            let worst = grid
                .iter()
                .zip(&out)
                .map(|(t, y)| (y - Vector2::new(t.cos(), -t.sin())).abs().max())
                .fold(0.0, f64::max);
            errs.push(worst);
        }
        println!("{m:?}: global errors at tol 1e-6, 1e-8, 1e-10: {errs:?}");
        for w in errs.windows(2) {
            assert!(w[0] / w[1] >= 10.0, "{m:?}: {errs:?}");
        }
    }
}

/// A non-uniform grid with very close points is hit exactly and matches the solution everywhere;
/// a grid of one point returns y0; the stats add up.
#[test]
fn grid_output_is_exact_on_irregular_grids() {
    let mut grid = vec![0.0, 1e-9, 2e-9, 0.3, 0.30000001, 1.0, 7.5, 7.6];
    grid.extend(linspace(8.0, 9.0, 200));
    let mut out = Vec::new();
    let stats = integrate(
        |t, y: &Vector2<f64>| Vector2::new(t.cos(), y[1] * y[0] * t.cos()),
        &grid,
        Vector2::new(0.0, 1.0),
        &OdeSettings::default(),
        &mut out,
    )
    .unwrap();
    // y1 = sin t, y2 = exp(sin² t / 2)
    for (t, y) in grid.iter().zip(&out) {
        let exact = Vector2::new(t.sin(), (0.5 * t.sin().powi(2)).exp());
        assert!((y - exact).abs().max() <= 1e-12, "t = {t}: {y} vs {exact}");
    }
    assert!(stats.steps >= grid.len() - 1);
    // DOP853: 11 stage evaluations per attempted step, the FSAL stage once per accepted step,
    // plus the initial f(t0, y0) and the one of the initial-step heuristic.
    assert_eq!(
        stats.evaluations,
        11 * (stats.steps + stats.rejected) + stats.steps + 2
    );

    let mut single = Vec::new();
    let s = integrate(
        |_, y: &Vector1<f64>| *y,
        &[3.0],
        Vector1::new(2.0),
        &OdeSettings::default(),
        &mut single,
    )
    .unwrap();
    assert_eq!(single, vec![Vector1::new(2.0)]);
    assert_eq!(s.evaluations, 0);
}

/// y' = y² from y(0) = 1 blows up at t = 1: the integrator refuses, at a time within 1e-6 of 1,
/// and converts into a crate error naming the time.
#[test]
fn blow_up_is_reported_with_time() {
    for m in METHODS {
        let mut out = Vec::new();
        let err = integrate(
            |_, y: &Vector1<f64>| Vector1::new(y[0] * y[0]),
            &linspace(0.0, 2.0, 21),
            Vector1::new(1.0),
            &with(m),
            &mut out,
        )
        .unwrap_err();
        println!("{m:?} blow-up: {err}");
        assert!(
            matches!(
                err,
                OdeError::StepSizeUnderflow { .. } | OdeError::NonFinite { .. }
            ),
            "{err:?}"
        );
        assert!((err.time() - 1.0).abs() < 1e-6, "{err}");
        // The states before the singularity were delivered, accurately (the state at t = 1 itself
        // may be a huge finite value: f64 cannot resolve t closer to 1 than 1e-16).
        assert!(out.len() >= 10 && out.len() <= 11, "{}", out.len());
        for (k, y) in out.iter().take(10).enumerate() {
            let exact = 1.0 / (1.0 - 0.1 * k as f64);
            assert!((y[0] - exact).abs() / exact < 1e-10, "k = {k}: {}", y[0]);
        }
        let e: Error = err.into();
        assert!(matches!(e, Error::Integration { time, .. } if (time - 1.0).abs() < 1e-6));
        assert!(e.to_string().contains("t = 1.000000 s") || e.to_string().contains("t = 0.999999"));
        assert_eq!(e.exit_code(), 1);
    }
}

#[test]
fn non_finite_rhs_is_reported() {
    let mut out = Vec::new();
    let err = integrate(
        |t, y: &Vector1<f64>| {
            if t > 0.5 {
                Vector1::new(f64::NAN)
            } else {
                -*y
            }
        },
        &linspace(0.0, 1.0, 11),
        Vector1::new(1.0),
        &OdeSettings::default(),
        &mut out,
    )
    .unwrap_err();
    assert!(
        matches!(err, OdeError::NonFinite { time } if (time - 0.5).abs() < 1e-6),
        "{err:?}"
    );
    // Non-finite initial state.
    let err = integrate(
        |_, y: &Vector1<f64>| *y,
        &[0.0, 1.0],
        Vector1::new(f64::INFINITY),
        &OdeSettings::default(),
        &mut out,
    )
    .unwrap_err();
    assert_eq!(err, OdeError::NonFinite { time: 0.0 });
}

#[test]
fn max_steps_is_enforced() {
    let settings = OdeSettings {
        max_steps: 10,
        ..OdeSettings::default()
    };
    let mut out = Vec::new();
    let err = integrate(
        |_, y: &Vector2<f64>| Vector2::new(y[1], -y[0]),
        &linspace(0.0, 100.0, 3),
        Vector2::new(1.0, 0.0),
        &settings,
        &mut out,
    )
    .unwrap_err();
    match err {
        OdeError::MaxSteps { time, max_steps } => {
            assert_eq!(max_steps, 10);
            assert!(time > 0.0 && time < 100.0);
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn settings_and_grid_are_validated() {
    assert!(OdeSettings::default().validate().is_ok());
    let bad = [
        OdeSettings {
            rtol: -1.0,
            ..Default::default()
        },
        OdeSettings {
            rtol: 1.0,
            ..Default::default()
        },
        OdeSettings {
            atol: f64::NAN,
            ..Default::default()
        },
        OdeSettings {
            rtol: 0.0,
            atol: 0.0,
            ..Default::default()
        },
        OdeSettings {
            max_steps: 0,
            ..Default::default()
        },
        OdeSettings {
            initial_step: Some(0.0),
            ..Default::default()
        },
    ];
    let fields = ["rtol", "rtol", "atol", "atol", "max_steps", "initial_step"];
    for (s, f) in bad.iter().zip(fields) {
        match s.validate() {
            Err(OdeError::InvalidSettings { field, .. }) => assert_eq!(field, f),
            other => panic!("{s:?}: {other:?}"),
        }
        let e: Error = s.validate().unwrap_err().into();
        assert!(matches!(e, Error::InvalidField { ref field, .. } if *field == format!("ode.{f}")));
    }
    let rhs = |_: f64, y: &SVector<f64, 1>| *y;
    let mut out = Vec::new();
    for (grid, index) in [
        (vec![], 0),
        (vec![0.0, 1.0, 1.0], 2),
        (vec![0.0, f64::NAN], 1),
        (vec![1.0, 0.0], 1),
    ] {
        let err = integrate(
            rhs,
            &grid,
            Vector1::new(1.0),
            &OdeSettings::default(),
            &mut out,
        )
        .unwrap_err();
        assert!(
            matches!(err, OdeError::InvalidGrid { index: i, .. } if i == index),
            "{grid:?}: {err:?}"
        );
    }
}
