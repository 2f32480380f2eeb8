//! The seeds' nonholonomic systems and flathand's own rolling kinematics, each a small documented
//! type, plus a registry by name for the command line ([`names`], [`build`]).
//!
//! Sources: MLS = Murray, Li, Sastry, *A Mathematical Introduction to Robotic Manipulation*, ch. 7–8
//! (seed 002); Oriolo = *Controllo dei robot mobili* (seed 001); Bona = *Nonholonomic constraints
//! examples* (seed 000); the paper = Kiss, Lévine, Lantos 2002 (seed 003), with the corrections of
//! `docs/output-contract.md`.

use super::dual::Scalar;
use super::fields::{DynVectorFields, VectorFields};
use super::pfaffian::{DynPfaffian, NullSpace, PfaffianSystem};
use crate::{Error, Result};

fn k<S: Scalar>(c: f64) -> S {
    S::constant(c)
}

fn names_of(list: &[&str]) -> Vec<String> {
    list.iter().map(|s| s.to_string()).collect()
}

/// Below this $|\cos|$ a model's $\tan$ or $\sec$ is treated as undefined: the fields are returned as
/// NaN so that the analysis reports the singularity instead of computing with numbers of size
/// $10^{16}$ (`tan(π/2)` in floating point).
pub const SINGULAR_COSINE: f64 = 1e-9;

/// `fields`, or NaN fields if one of `angles` has $|\cos| <$ [`SINGULAR_COSINE`].
fn guarded<S: Scalar>(fields: Vec<Vec<S>>, angles: &[&S]) -> Vec<Vec<S>> {
    if angles
        .iter()
        .any(|a| a.value().cos().abs() < SINGULAR_COSINE)
    {
        fields
            .iter()
            .map(|f| vec![S::constant(f64::NAN); f.len()])
            .collect()
    } else {
        fields
    }
}

/// Unicycle (Oriolo, kinematic models; Bona, "Example: the unicycle"): $q = (x, y, \theta)$,
/// $g_1 = (\cos\theta, \sin\theta, 0)$ (driving), $g_2 = (0, 0, 1)$ (steering). Growth vector (2, 3).
#[derive(Clone, Debug, Default)]
pub struct Unicycle;

impl VectorFields for Unicycle {
    fn dim(&self) -> usize {
        3
    }
    fn count(&self) -> usize {
        2
    }
    fn eval<S: Scalar>(&self, q: &[S]) -> Vec<Vec<S>> {
        vec![
            vec![q[2].cos(), q[2].sin(), k(0.0)],
            vec![k(0.0), k(0.0), k(1.0)],
        ]
    }
    fn coordinate_names(&self) -> Vec<String> {
        names_of(&["x", "y", "theta"])
    }
}

/// Car-like robot with rear-wheel drive (MLS Example 7.5, (7.14); Oriolo "(RD)"):
/// $q = (x, y, \theta, \varphi)$, $g_1 = (\cos\theta, \sin\theta, \tan\varphi / \ell, 0)$,
/// $g_2 = (0, 0, 0, 1)$. Singular at $\varphi = \pm\pi/2$. Growth vector (2, 3, 4) (MLS Example 7.10).
#[derive(Clone, Debug)]
pub struct CarRearDrive {
    /// Wheelbase $\ell$ (m).
    pub length: f64,
}

impl VectorFields for CarRearDrive {
    fn dim(&self) -> usize {
        4
    }
    fn count(&self) -> usize {
        2
    }
    fn eval<S: Scalar>(&self, q: &[S]) -> Vec<Vec<S>> {
        let fields = vec![
            vec![q[2].cos(), q[2].sin(), q[3].tan() / self.length, k(0.0)],
            vec![k(0.0), k(0.0), k(0.0), k(1.0)],
        ];
        guarded(fields, &[&q[3]])
    }
    fn coordinate_names(&self) -> Vec<String> {
        names_of(&["x", "y", "theta", "phi"])
    }
}

/// Car-like robot with front-wheel drive (Oriolo "(FD)"): $q = (x, y, \theta, \varphi)$,
/// $g_1 = (\cos\theta\cos\varphi, \sin\theta\cos\varphi, \sin\varphi/\ell, 0)$, $g_2 = (0, 0, 0, 1)$.
/// No singularity; growth vector (2, 3, 4) everywhere.
#[derive(Clone, Debug)]
pub struct CarFrontDrive {
    /// Wheelbase $\ell$ (m).
    pub length: f64,
}

impl VectorFields for CarFrontDrive {
    fn dim(&self) -> usize {
        4
    }
    fn count(&self) -> usize {
        2
    }
    fn eval<S: Scalar>(&self, q: &[S]) -> Vec<Vec<S>> {
        let c = q[3].cos();
        vec![
            vec![
                q[2].cos() * c.clone(),
                q[2].sin() * c,
                q[3].sin() / self.length,
                k(0.0),
            ],
            vec![k(0.0), k(0.0), k(0.0), k(1.0)],
        ]
    }
    fn coordinate_names(&self) -> Vec<String> {
        names_of(&["x", "y", "theta", "phi"])
    }
}

/// Bicycle as Pfaffian constraints (Bona, "Example: the bicycle"): $q = (x, y, \theta, \varphi)$,
/// $A(q) = \begin{bmatrix} \sin\theta & -\cos\theta & 0 & 0 \\ \sin(\theta+\varphi) &
/// -\cos(\theta+\varphi) & -\ell\cos\varphi & 0 \end{bmatrix}$ (rear and front wheels do not slip).
/// Its null space is the car's distribution; derived flag {2, 1, 0}.
#[derive(Clone, Debug)]
pub struct Bicycle {
    /// Distance $\ell$ between the wheel contact points (m).
    pub length: f64,
}

impl PfaffianSystem for Bicycle {
    fn dim(&self) -> usize {
        4
    }
    fn constraints(&self) -> usize {
        2
    }
    fn eval<S: Scalar>(&self, q: &[S]) -> Vec<Vec<S>> {
        let heading = q[2].clone() + q[3].clone();
        vec![
            vec![q[2].sin(), -q[2].cos(), k(0.0), k(0.0)],
            vec![
                heading.sin(),
                -heading.cos(),
                -(q[3].cos() * self.length),
                k(0.0),
            ],
        ]
    }
    fn coordinate_names(&self) -> Vec<String> {
        names_of(&["x", "y", "theta", "phi"])
    }
}

/// Car (rear drive) with $N$ trailers, each hitched at the rear-axle midpoint of the previous one
/// (MLS Chapter 7 Exercise 6; Oriolo "N-trailer system"): $q = (x, y, \varphi, \theta_0, \theta_1,
/// \dots, \theta_N) \in \mathbb R^{N+4}$, $g_2 = \partial/\partial\varphi$ and
/// $g_1 = (\cos\theta_0, \sin\theta_0, 0, \tan\varphi/\ell, \dots, \dot\theta_i, \dots)$ with
/// $\dot\theta_i = \frac{1}{d}\left(\prod_{j=1}^{i-1}\cos(\theta_{j-1}-\theta_j)\right)
/// \sin(\theta_{i-1}-\theta_i)$. All trailers have the same hitch length $d$.
/// Computed growth vector $(2, 3, \dots, N+4)$: degree $N + 3$ (see `docs/nonholonomy.md`).
#[derive(Clone, Debug)]
pub struct NTrailer {
    /// Number of trailers $N$.
    pub trailers: usize,
    /// Car wheelbase $\ell$ (m).
    pub length: f64,
    /// Hitch-to-axle length $d$ of every trailer (m).
    pub hitch: f64,
}

impl VectorFields for NTrailer {
    fn dim(&self) -> usize {
        self.trailers + 4
    }
    fn count(&self) -> usize {
        2
    }
    fn eval<S: Scalar>(&self, q: &[S]) -> Vec<Vec<S>> {
        let n = self.trailers + 4;
        let mut g1 = vec![k(0.0); n];
        g1[0] = q[3].cos();
        g1[1] = q[3].sin();
        g1[3] = q[2].tan() / self.length;
        let mut product: S = k(1.0);
        for i in 1..=self.trailers {
            let difference = q[2 + i].clone() - q[3 + i].clone();
            g1[3 + i] = product.clone() * difference.sin() / self.hitch;
            product = product * difference.cos();
        }
        let mut g2 = vec![k(0.0); n];
        g2[2] = k(1.0);
        guarded(vec![g1, g2], &[&q[2]])
    }
    fn coordinate_names(&self) -> Vec<String> {
        let mut names = names_of(&["x", "y", "phi", "theta0"]);
        names.extend((1..=self.trailers).map(|i| format!("theta{i}")));
        names
    }
}

/// Firetruck (MLS Chapter 7 Exercise 7; Oriolo "firetruck"): a car pulling one trailer whose rear
/// wheels are steerable. $q = (x, y, \varphi_0, \theta_0, \varphi_1, \theta_1)$, $(x, y)$ the cab's rear
/// axle (the hitch). Inputs: driving $u_1$, cab steering rate $u_2$, trailer steering rate $u_3$:
/// $g_1 = (\cos\theta_0, \sin\theta_0, 0, \tan\varphi_0/\ell_0, 0,
/// -\sin(\theta_1 + \varphi_1 - \theta_0)/(\ell_1\cos\varphi_1))$, $g_2 = \partial_{\varphi_0}$,
/// $g_3 = \partial_{\varphi_1}$. The last component follows from the no-slip constraint of the trailer
/// wheels at $(x - \ell_1\cos\theta_1, y - \ell_1\sin\theta_1)$ heading $\theta_1 + \varphi_1$
/// (derived here; the exercise leaves it to the reader). Singular at $\varphi_i = \pm\pi/2$.
#[derive(Clone, Debug)]
pub struct Firetruck {
    /// Cab wheelbase $\ell_0$ (m).
    pub cab_length: f64,
    /// Hitch-to-rear-axle length $\ell_1$ of the trailer (m).
    pub trailer_length: f64,
}

impl VectorFields for Firetruck {
    fn dim(&self) -> usize {
        6
    }
    fn count(&self) -> usize {
        3
    }
    fn eval<S: Scalar>(&self, q: &[S]) -> Vec<Vec<S>> {
        let trailer_rate = -((q[5].clone() + q[4].clone() - q[3].clone()).sin()
            / (q[4].cos() * self.trailer_length));
        let fields = vec![
            vec![
                q[3].cos(),
                q[3].sin(),
                k(0.0),
                q[2].tan() / self.cab_length,
                k(0.0),
                trailer_rate,
            ],
            vec![k(0.0), k(0.0), k(1.0), k(0.0), k(0.0), k(0.0)],
            vec![k(0.0), k(0.0), k(0.0), k(0.0), k(1.0), k(0.0)],
        ];
        guarded(fields, &[&q[2], &q[4]])
    }
    fn coordinate_names(&self) -> Vec<String> {
        names_of(&["x", "y", "phi0", "theta0", "phi1", "theta1"])
    }
}

/// Disk rolling on a plane (MLS Example 7.4, (7.13); Bona Example 3): $q = (x, y, \theta, \varphi)$,
/// $g_1 = (\rho\cos\theta, \rho\sin\theta, 0, 1)$ (rolling, $u_1 = \dot\varphi$),
/// $g_2 = (0, 0, 1, 0)$ (turning, $u_2 = \dot\theta$). Growth vector (2, 3, 4) (MLS Example 7.9).
#[derive(Clone, Debug)]
pub struct RollingDisk {
    /// Disk radius $\rho$ (m).
    pub radius: f64,
}

impl VectorFields for RollingDisk {
    fn dim(&self) -> usize {
        4
    }
    fn count(&self) -> usize {
        2
    }
    fn eval<S: Scalar>(&self, q: &[S]) -> Vec<Vec<S>> {
        vec![
            vec![
                q[2].cos() * self.radius,
                q[2].sin() * self.radius,
                k(0.0),
                k(1.0),
            ],
            vec![k(0.0), k(0.0), k(1.0), k(0.0)],
        ]
    }
    fn coordinate_names(&self) -> Vec<String> {
        names_of(&["x", "y", "theta", "phi"])
    }
}

/// Hopping robot in flight (MLS Examples 7.2, 7.7): $q = (\psi, l, \theta)$ (leg angle, leg
/// extension, body angle), zero angular momentum $I\dot\theta + m(l+d)^2(\dot\theta + \dot\psi) = 0$
/// (7.11): $g_1 = (1, 0, -m(l+d)^2/(I + m(l+d)^2))$, $g_2 = (0, 1, 0)$. Growth vector (2, 3) near
/// $l = 0$. (MLS Example 7.7 prints the denominator as $I + (l+d)^2$; Example 7.2 has the $m$.)
#[derive(Clone, Debug)]
pub struct HoppingRobot {
    /// Body inertia $I$ (kg m²).
    pub inertia: f64,
    /// Leg (foot) mass $m$ (kg).
    pub mass: f64,
    /// Upper leg length $d$ (m).
    pub upper_leg: f64,
}

impl VectorFields for HoppingRobot {
    fn dim(&self) -> usize {
        3
    }
    fn count(&self) -> usize {
        2
    }
    fn eval<S: Scalar>(&self, q: &[S]) -> Vec<Vec<S>> {
        let reach = q[1].clone() + self.upper_leg;
        let leg = reach.clone() * reach * self.mass;
        vec![
            vec![k(1.0), k(0.0), -(leg.clone() / (leg + self.inertia))],
            vec![k(0.0), k(1.0), k(0.0)],
        ]
    }
    fn coordinate_names(&self) -> Vec<String> {
        names_of(&["psi", "l", "theta"])
    }
}

/// Planar space robot with zero angular momentum (MLS Examples 7.3, 7.8; Bona "planar space
/// robot"): $q = (\psi_1, \psi_2, \theta)$, $a_{13}\dot\psi_1 + a_{23}\dot\psi_2 + a_{33}\dot\theta = 0$
/// (7.12), $g_1 = (1, 0, -a_{13}/a_{33})$, $g_2 = (0, 1, -a_{23}/a_{33})$ with
/// $a_{13} = m l^2 + m r l\cos\psi_1$, $a_{23} = m l^2 + m r l\cos\psi_2$,
/// $a_{33} = I + 2ml^2 + 2mr^2 + 2mrl(\cos\psi_1 + \cos\psi_2)$.
/// (MLS and Bona print $a_{13} = ml^2 + mr\cos\psi_1$; the factor $l$ follows from the kinetic
/// energy and is the one that reproduces MLS's own $[g_1, g_2]$ of Example 7.8.)
#[derive(Clone, Debug)]
pub struct SpaceRobot {
    /// Central body inertia $I$ (kg m²).
    pub inertia: f64,
    /// Mass $m$ of each arm, concentrated at its tip (kg).
    pub arm_mass: f64,
    /// Distance $r$ of the joints from the body centre (m).
    pub joint_offset: f64,
    /// Arm length $l$ (m).
    pub arm_length: f64,
}

impl SpaceRobot {
    fn coefficients<S: Scalar>(&self, q: &[S]) -> (S, S, S) {
        let (m, r, l) = (self.arm_mass, self.joint_offset, self.arm_length);
        let a13 = q[0].cos() * (m * r * l) + m * l * l;
        let a23 = q[1].cos() * (m * r * l) + m * l * l;
        let a33 = (q[0].cos() + q[1].cos()) * (2.0 * m * r * l)
            + (self.inertia + 2.0 * m * l * l + 2.0 * m * r * r);
        (a13, a23, a33)
    }
}

impl VectorFields for SpaceRobot {
    fn dim(&self) -> usize {
        3
    }
    fn count(&self) -> usize {
        2
    }
    fn eval<S: Scalar>(&self, q: &[S]) -> Vec<Vec<S>> {
        let (a13, a23, a33) = self.coefficients(q);
        vec![
            vec![k(1.0), k(0.0), -(a13 / a33.clone())],
            vec![k(0.0), k(1.0), -(a23 / a33)],
        ]
    }
    fn coordinate_names(&self) -> Vec<String> {
        names_of(&["psi1", "psi2", "theta"])
    }
}

/// Spherical fingertip of radius 1 rolling on a plane (MLS Example 7.6, (7.19), Example 7.11):
/// $q = (\alpha_f, \alpha_o, \psi) \in \mathbb R^5$, inputs the rolling rates $u_1 = \omega_x$,
/// $u_2 = \omega_y$: $g_1 = (0, \sec q_1, -\sin q_5, -\cos q_5, -\tan q_1)$,
/// $g_2 = (-1, 0, -\cos q_5, \sin q_5, 0)$ (signs checked against the constraints of (7.17),
/// see [`FingertipConstraints`]). Growth vector (2, 3, 5) near $q = 0$.
#[derive(Clone, Debug, Default)]
pub struct FingertipPlane;

impl VectorFields for FingertipPlane {
    fn dim(&self) -> usize {
        5
    }
    fn count(&self) -> usize {
        2
    }
    fn eval<S: Scalar>(&self, q: &[S]) -> Vec<Vec<S>> {
        let fields = vec![
            vec![k(0.0), q[0].sec(), -q[4].sin(), -q[4].cos(), -q[0].tan()],
            vec![k(-1.0), k(0.0), -q[4].cos(), q[4].sin(), k(0.0)],
        ];
        guarded(fields, &[&q[0]])
    }
    fn coordinate_names(&self) -> Vec<String> {
        names_of(&["q1", "q2", "q3", "q4", "q5"])
    }
}

/// The three rolling constraints of the unit spherical fingertip on a plane (MLS Example 7.6, the
/// matrix before (7.19)): $\dot q_1 - \cos q_5\,\dot q_3 + \sin q_5\,\dot q_4 = 0$,
/// $\cos q_1\,\dot q_2 + \sin q_5\,\dot q_3 + \cos q_5\,\dot q_4 = 0$,
/// $\sin q_1\,\dot q_2 + \dot q_5 = 0$.
#[derive(Clone, Debug, Default)]
pub struct FingertipConstraints;

impl PfaffianSystem for FingertipConstraints {
    fn dim(&self) -> usize {
        5
    }
    fn constraints(&self) -> usize {
        3
    }
    fn eval<S: Scalar>(&self, q: &[S]) -> Vec<Vec<S>> {
        vec![
            vec![k(1.0), k(0.0), -q[4].cos(), q[4].sin(), k(0.0)],
            vec![k(0.0), q[0].cos(), q[4].sin(), q[4].cos(), k(0.0)],
            vec![k(0.0), q[0].sin(), k(0.0), k(0.0), k(1.0)],
        ]
    }
}

/// Brockett's system (MLS Section 8.2.1): $g_1 = (1, 0, -q_2)$, $g_2 = (0, 1, q_1)$,
/// $[g_1, g_2] = (0, 0, 2)$. Growth vector (2, 3).
#[derive(Clone, Debug, Default)]
pub struct Brockett;

impl VectorFields for Brockett {
    fn dim(&self) -> usize {
        3
    }
    fn count(&self) -> usize {
        2
    }
    fn eval<S: Scalar>(&self, q: &[S]) -> Vec<Vec<S>> {
        vec![
            vec![k(1.0), k(0.0), -q[1].clone()],
            vec![k(0.0), k(1.0), q[0].clone()],
        ]
    }
}

/// Engel's system (MLS Example 8.4): $\dot q_1 = u_1$, $\dot q_2 = u_2$, $\dot q_3 = q_1u_2 - q_2u_1$,
/// $\dot q_4 = q_1^2 u_2$. Growth vector (2, 3, 4).
#[derive(Clone, Debug, Default)]
pub struct Engel;

impl VectorFields for Engel {
    fn dim(&self) -> usize {
        4
    }
    fn count(&self) -> usize {
        2
    }
    fn eval<S: Scalar>(&self, q: &[S]) -> Vec<Vec<S>> {
        vec![
            vec![k(1.0), k(0.0), -q[1].clone(), k(0.0)],
            vec![k(0.0), k(1.0), q[0].clone(), q[0].clone() * q[0].clone()],
        ]
    }
}

/// The (2, n) chained form (MLS Section 8.2.2, (8.9); Oriolo "chained form"): $\dot z_1 = v_1$,
/// $\dot z_2 = v_2$, $\dot z_i = z_{i-1} v_1$ for $i = 3..n$, i.e. $g_1 = (1, 0, z_2, \dots, z_{n-1})$,
/// $g_2 = (0, 1, 0, \dots, 0)$. Growth vector $(2, 3, \dots, n)$.
#[derive(Clone, Debug)]
pub struct ChainedForm {
    /// Dimension $n \ge 2$.
    pub dimension: usize,
}

impl VectorFields for ChainedForm {
    fn dim(&self) -> usize {
        self.dimension
    }
    fn count(&self) -> usize {
        2
    }
    fn eval<S: Scalar>(&self, q: &[S]) -> Vec<Vec<S>> {
        let n = self.dimension;
        let mut g1 = vec![k(0.0); n];
        g1[0] = k(1.0);
        g1[2..n].clone_from_slice(&q[1..n - 1]);
        let mut g2 = vec![k(0.0); n];
        g2[1] = k(1.0);
        vec![g1, g2]
    }
    fn coordinate_names(&self) -> Vec<String> {
        (1..=self.dimension).map(|i| format!("z{i}")).collect()
    }
}

/// Sphere of radius $R$ on a plane with three inputs (paper (63), with $\dot x^d_C = u_1$,
/// $\dot y^d_C = u_2$): $q = (\varphi, \theta, \psi, x^d_C, y^d_C)$,
/// $\dot\varphi = \frac{u_1}{R}\sin\varphi\tan\theta - \frac{u_2}{R}\cos\varphi\tan\theta + u_3$,
/// $\dot\theta = \frac{u_1}{R}\cos\varphi + \frac{u_2}{R}\sin\varphi$,
/// $\dot\psi = \frac{u_1}{R}\frac{\sin\varphi}{\cos\theta} - \frac{u_2}{R}\frac{\cos\varphi}{\cos\theta}$
/// ($u_3 = \omega^o_z$; inputs as corrected in docs/output-contract.md misprint 3). Singular at $\cos\theta = 0$.
#[derive(Clone, Debug)]
pub struct SpherePlaneThreeInputs {
    /// Sphere radius $R$ (m).
    pub radius: f64,
}

fn sphere_plane_rolling_fields<S: Scalar>(radius: f64, q: &[S]) -> [Vec<S>; 2] {
    let (s, c) = (q[0].sin(), q[0].cos());
    let (t, sec) = (q[1].tan(), q[1].sec());
    [
        vec![
            s.clone() * t.clone() / radius,
            c.clone() / radius,
            s.clone() * sec.clone() / radius,
            k(1.0),
            k(0.0),
        ],
        vec![
            -(c.clone() * t / radius),
            s / radius,
            -(c * sec / radius),
            k(0.0),
            k(1.0),
        ],
    ]
}

impl VectorFields for SpherePlaneThreeInputs {
    fn dim(&self) -> usize {
        5
    }
    fn count(&self) -> usize {
        3
    }
    fn eval<S: Scalar>(&self, q: &[S]) -> Vec<Vec<S>> {
        let [g1, g2] = sphere_plane_rolling_fields(self.radius, q);
        guarded(
            vec![g1, g2, vec![k(1.0), k(0.0), k(0.0), k(0.0), k(0.0)]],
            &[&q[1]],
        )
    }
    fn coordinate_names(&self) -> Vec<String> {
        names_of(&["phi", "theta", "psi", "x_c", "y_c"])
    }
}

/// Sphere of radius $R$ on a plane without pivoting, two inputs (paper (64)): the fields $g_1, g_2$
/// of [`SpherePlaneThreeInputs`] ($u_3 = \omega^o_z = 0$).
#[derive(Clone, Debug)]
pub struct SpherePlaneTwoInputs {
    /// Sphere radius $R$ (m).
    pub radius: f64,
}

impl VectorFields for SpherePlaneTwoInputs {
    fn dim(&self) -> usize {
        5
    }
    fn count(&self) -> usize {
        2
    }
    fn eval<S: Scalar>(&self, q: &[S]) -> Vec<Vec<S>> {
        guarded(
            sphere_plane_rolling_fields(self.radius, q).to_vec(),
            &[&q[1]],
        )
    }
    fn coordinate_names(&self) -> Vec<String> {
        names_of(&["phi", "theta", "psi", "x_c", "y_c"])
    }
}

/// Sphere of radius $R$ between three planes (paper (65) as corrected in docs/output-contract.md misprint 2):
/// $q = (\varphi, \theta, \psi, y^d_{C1}, z^d_{C1}, z^d_{C2})$,
/// $\dot\varphi = u_1 - \tan\theta\,(u_2\sin\varphi + u_3\cos\varphi)$,
/// $\dot\theta = -u_2\cos\varphi + u_3\sin\varphi$,
/// $\dot\psi = -(u_2\sin\varphi + u_3\cos\varphi)/\cos\theta$,
/// $\dot y^d_{C1} = Ru_1$, $\dot z^d_{C1} = Ru_2$, $\dot z^d_{C2} = Ru_3$.
#[derive(Clone, Debug)]
pub struct SphereThreePlanes {
    /// Sphere radius $R$ (m).
    pub radius: f64,
}

impl VectorFields for SphereThreePlanes {
    fn dim(&self) -> usize {
        6
    }
    fn count(&self) -> usize {
        3
    }
    fn eval<S: Scalar>(&self, q: &[S]) -> Vec<Vec<S>> {
        let (s, c) = (q[0].sin(), q[0].cos());
        let (t, sec) = (q[1].tan(), q[1].sec());
        let r = self.radius;
        let fields = vec![
            vec![k(1.0), k(0.0), k(0.0), k(r), k(0.0), k(0.0)],
            vec![
                -(t.clone() * s.clone()),
                -c.clone(),
                -(s.clone() * sec.clone()),
                k(0.0),
                k(r),
                k(0.0),
            ],
            vec![-(t * c.clone()), s, -(c * sec), k(0.0), k(0.0), k(r)],
        ];
        guarded(fields, &[&q[1]])
    }
    fn coordinate_names(&self) -> Vec<String> {
        names_of(&["phi", "theta", "psi", "y_c1", "z_c1", "z_c2"])
    }
}

/// The rolling constraints of the sphere on a plane (paper (11), Lemma 1) on the seven-dimensional
/// manifold $q = (x^d_C, y^d_C, x^d, y^d, \varphi, \theta, \psi)$:
/// $\varpi_1 = dx^d_C - R(\cos\varphi\,d\theta + \sin\varphi\cos\theta\,d\psi)$,
/// $\varpi_2 = dy^d_C - R(\sin\varphi\,d\theta - \cos\varphi\cos\theta\,d\psi)$, and with
/// `nonpivoting` also $\varpi_3 = d\varphi - \sin\theta\,d\psi$ (12). The plane position
/// $(x^d, y^d)$ does not enter. Lemma 1: derived flags {2, 0} and {3, 2, 0}.
#[derive(Clone, Debug)]
pub struct SpherePlaneConstraints {
    /// Sphere radius $R$ (m).
    pub radius: f64,
    /// Add the non-pivoting constraint $\varpi_3$.
    pub nonpivoting: bool,
}

impl PfaffianSystem for SpherePlaneConstraints {
    fn dim(&self) -> usize {
        7
    }
    fn constraints(&self) -> usize {
        if self.nonpivoting {
            3
        } else {
            2
        }
    }
    fn eval<S: Scalar>(&self, q: &[S]) -> Vec<Vec<S>> {
        let r = self.radius;
        let (s, c) = (q[4].sin(), q[4].cos());
        let ct = q[5].cos();
        let mut rows = vec![
            vec![
                k(1.0),
                k(0.0),
                k(0.0),
                k(0.0),
                k(0.0),
                -(c.clone() * r),
                -(s.clone() * ct.clone() * r),
            ],
            vec![k(0.0), k(1.0), k(0.0), k(0.0), k(0.0), -(s * r), c * ct * r],
        ];
        if self.nonpivoting {
            rows.push(vec![
                k(0.0),
                k(0.0),
                k(0.0),
                k(0.0),
                k(1.0),
                k(0.0),
                -q[5].sin(),
            ]);
        }
        rows
    }
    fn coordinate_names(&self) -> Vec<String> {
        names_of(&["x_c", "y_c", "x_d", "y_d", "phi", "theta", "psi"])
    }
}

/// The rolling constraints of the sphere between three planes (paper (20), Lemma 2) on the
/// nine-dimensional manifold $q = (y^d_{C1}, z^d_{C1}, z^d_{C2}, x^d_1, y^d_2, z^d_3, \varphi, \theta,
/// \psi)$: $\varpi_1 = -R\,d\varphi + R\sin\theta\,d\psi + dy^d_{C1}$,
/// $\varpi_2 = R\cos\varphi\,d\theta + R\sin\varphi\cos\theta\,d\psi + dz^d_{C1}$,
/// $\varpi_3 = -R\sin\varphi\,d\theta + R\cos\varphi\cos\theta\,d\psi + dz^d_{C2}$.
/// Lemma 2: derived flag {3, 0}.
#[derive(Clone, Debug)]
pub struct SphereThreePlanesConstraints {
    /// Sphere radius $R$ (m).
    pub radius: f64,
}

impl PfaffianSystem for SphereThreePlanesConstraints {
    fn dim(&self) -> usize {
        9
    }
    fn constraints(&self) -> usize {
        3
    }
    fn eval<S: Scalar>(&self, q: &[S]) -> Vec<Vec<S>> {
        let r = self.radius;
        let (s, c) = (q[6].sin(), q[6].cos());
        let (st, ct) = (q[7].sin(), q[7].cos());
        let z = || k::<S>(0.0);
        vec![
            vec![k(1.0), z(), z(), z(), z(), z(), k(-r), z(), st * r],
            vec![
                z(),
                k(1.0),
                z(),
                z(),
                z(),
                z(),
                z(),
                c.clone() * r,
                s.clone() * ct.clone() * r,
            ],
            vec![z(), z(), k(1.0), z(), z(), z(), z(), -(s * r), c * ct * r],
        ]
    }
    fn coordinate_names(&self) -> Vec<String> {
        names_of(&[
            "y_c1", "z_c1", "z_c2", "x_d1", "y_d2", "z_d3", "phi", "theta", "psi",
        ])
    }
}

/// Bona's Example 1: the form $(2x + \sin y - y e^{-x})\,dx + (x\cos y + \cos y + e^{-x})\,dy$ on
/// $q = (x, y)$. It is exact, $= dh$ with $h = x^2 + x\sin y + y e^{-x} + \sin y$ (the slide prints
/// "$x\sin x$", a misprint: $\partial h/\partial y$ must give $x\cos y$).
#[derive(Clone, Debug, Default)]
pub struct BonaExample1;

impl BonaExample1 {
    /// The integral $h(x, y) = x^2 + x\sin y + y e^{-x} + \sin y$.
    pub fn integral(x: f64, y: f64) -> f64 {
        x * x + x * y.sin() + y * (-x).exp() + y.sin()
    }
}

impl PfaffianSystem for BonaExample1 {
    fn dim(&self) -> usize {
        2
    }
    fn constraints(&self) -> usize {
        1
    }
    fn eval<S: Scalar>(&self, q: &[S]) -> Vec<Vec<S>> {
        let (x, y) = (q[0].clone(), q[1].clone());
        let e = (-x.clone()).exp();
        vec![vec![
            x.clone() * 2.0 + y.sin() - y.clone() * e.clone(),
            x * y.cos() + y.cos() + e,
        ]]
    }
    fn coordinate_names(&self) -> Vec<String> {
        names_of(&["x", "y"])
    }
}

/// Bona's Example 2: the form $\sin\theta\,dx - \cos\theta\,dy$ on $q = (x, y, \theta)$ (the
/// unicycle's no-slip constraint), nonholonomic.
#[derive(Clone, Debug, Default)]
pub struct BonaExample2;

impl PfaffianSystem for BonaExample2 {
    fn dim(&self) -> usize {
        3
    }
    fn constraints(&self) -> usize {
        1
    }
    fn eval<S: Scalar>(&self, q: &[S]) -> Vec<Vec<S>> {
        vec![vec![q[2].sin(), -q[2].cos(), k(0.0)]]
    }
    fn coordinate_names(&self) -> Vec<String> {
        names_of(&["x", "y", "theta"])
    }
}

/// A catalogue system, ready for analysis.
pub enum Model {
    /// Given by its vector fields.
    Fields(Box<dyn DynVectorFields>),
    /// Given by Pfaffian constraints; `fields` is their null-space basis ([`NullSpace`]).
    Pfaffian {
        /// The constraints $A(q)$.
        constraints: Box<dyn DynPfaffian>,
        /// Their null-space basis $G(q)$.
        fields: Box<dyn DynVectorFields>,
    },
}

impl Model {
    /// The driftless system to analyse (the null-space basis for constraints).
    pub fn fields(&self) -> &dyn DynVectorFields {
        match self {
            Model::Fields(fields) => fields.as_ref(),
            Model::Pfaffian { fields, .. } => fields.as_ref(),
        }
    }
}

fn pfaffian<P: PfaffianSystem + Clone + 'static>(system: P) -> Model {
    Model::Pfaffian {
        constraints: Box::new(system.clone()),
        fields: Box::new(NullSpace(system)),
    }
}

/// A parameter of a catalogue system.
#[derive(Clone, Copy, Debug)]
pub struct Parameter {
    /// Name used by `--param name=value`.
    pub name: &'static str,
    /// Default value.
    pub default: f64,
    /// What it is, with its unit and admissible values.
    pub description: &'static str,
}

/// A catalogue entry.
#[derive(Clone, Copy, Debug)]
pub struct Entry {
    /// Name used on the command line.
    pub name: &'static str,
    /// One line: what the system is and where it comes from.
    pub summary: &'static str,
    /// Its parameters.
    pub parameters: &'static [Parameter],
}

const fn parameter(name: &'static str, default: f64, description: &'static str) -> Parameter {
    Parameter {
        name,
        default,
        description,
    }
}

const LENGTH: &[Parameter] = &[parameter("length", 1.0, "wheelbase l (m), > 0")];
const RADIUS: &[Parameter] = &[parameter("radius", 1.0, "radius (m), > 0")];

/// Every catalogue entry, in the order of [`names`].
pub const ENTRIES: &[Entry] = &[
    Entry {
        name: "unicycle",
        summary: "unicycle (Oriolo; Bona)",
        parameters: &[],
    },
    Entry {
        name: "car_rear_drive",
        summary: "car-like robot, rear-wheel drive (MLS Example 7.5, (7.14); Oriolo RD)",
        parameters: LENGTH,
    },
    Entry {
        name: "car_front_drive",
        summary: "car-like robot, front-wheel drive (Oriolo FD)",
        parameters: LENGTH,
    },
    Entry {
        name: "bicycle",
        summary: "bicycle as Pfaffian constraints A(q) (Bona)",
        parameters: LENGTH,
    },
    Entry {
        name: "n_trailer",
        summary: "car with N trailers (MLS Chapter 7 Exercise 6; Oriolo N-trailer)",
        parameters: &[
            parameter("trailers", 2.0, "number of trailers N, integer 0..=6"),
            parameter("length", 1.0, "car wheelbase l (m), > 0"),
            parameter("hitch", 1.0, "hitch length d of every trailer (m), > 0"),
        ],
    },
    Entry {
        name: "firetruck",
        summary: "firetruck: car and steerable trailer (MLS Chapter 7 Exercise 7; Oriolo)",
        parameters: &[
            parameter("cab_length", 1.0, "cab wheelbase l0 (m), > 0"),
            parameter("trailer_length", 1.0, "trailer length l1 (m), > 0"),
        ],
    },
    Entry {
        name: "rolling_disk",
        summary: "disk rolling on a plane (MLS Example 7.4, (7.13))",
        parameters: RADIUS,
    },
    Entry {
        name: "hopping_robot",
        summary: "hopping robot in flight (MLS Examples 7.2, 7.7)",
        parameters: &[
            parameter("inertia", 1.0, "body inertia I (kg m^2), > 0"),
            parameter("mass", 1.0, "leg mass m (kg), > 0"),
            parameter("upper_leg", 1.0, "upper leg length d (m), > 0"),
        ],
    },
    Entry {
        name: "space_robot",
        summary: "planar space robot, zero angular momentum (MLS Examples 7.3, 7.8; Bona)",
        parameters: &[
            parameter("inertia", 1.0, "central body inertia I (kg m^2), > 0"),
            parameter("arm_mass", 1.0, "arm tip mass m (kg), > 0"),
            parameter(
                "joint_offset",
                1.0,
                "joint distance r from the centre (m), > 0",
            ),
            parameter("arm_length", 1.0, "arm length l (m), > 0"),
        ],
    },
    Entry {
        name: "fingertip_plane",
        summary: "unit spherical fingertip rolling on a plane (MLS (7.19), Example 7.11)",
        parameters: &[],
    },
    Entry {
        name: "fingertip_constraints",
        summary: "the fingertip's three rolling constraints (MLS Example 7.6)",
        parameters: &[],
    },
    Entry {
        name: "brockett",
        summary: "Brockett's system (MLS Section 8.2.1)",
        parameters: &[],
    },
    Entry {
        name: "engel",
        summary: "Engel's system (MLS Example 8.4)",
        parameters: &[],
    },
    Entry {
        name: "chained_form",
        summary: "(2, n) chained form (MLS Section 8.2.2; Oriolo)",
        parameters: &[parameter("n", 4.0, "dimension n, integer 2..=10")],
    },
    Entry {
        name: "sphere_plane_3",
        summary: "sphere on a plane, three inputs (paper (63))",
        parameters: RADIUS,
    },
    Entry {
        name: "sphere_plane_2",
        summary: "sphere on a plane without pivoting, two inputs (paper (64))",
        parameters: RADIUS,
    },
    Entry {
        name: "sphere_three_planes",
        summary: "sphere between three planes (paper (65), docs/output-contract.md misprint 2)",
        parameters: RADIUS,
    },
    Entry {
        name: "sphere_plane_constraints",
        summary: "sphere on a plane, rolling forms {w1, w2} (paper (11), Lemma 1)",
        parameters: RADIUS,
    },
    Entry {
        name: "sphere_plane_nonpivoting",
        summary:
            "sphere on a plane, forms {w1, w2, w3} with non-pivoting (paper (11)-(12), Lemma 1)",
        parameters: RADIUS,
    },
    Entry {
        name: "sphere_three_planes_constraints",
        summary: "sphere between three planes, forms (20) (paper Lemma 2)",
        parameters: RADIUS,
    },
    Entry {
        name: "bona_example_1",
        summary: "Bona Example 1: an exact (holonomic) form on (x, y)",
        parameters: &[],
    },
    Entry {
        name: "bona_example_2",
        summary: "Bona Example 2: sin(theta) dx - cos(theta) dy, nonholonomic",
        parameters: &[],
    },
];

const NAMES: &[&str] = &[
    "unicycle",
    "car_rear_drive",
    "car_front_drive",
    "bicycle",
    "n_trailer",
    "firetruck",
    "rolling_disk",
    "hopping_robot",
    "space_robot",
    "fingertip_plane",
    "fingertip_constraints",
    "brockett",
    "engel",
    "chained_form",
    "sphere_plane_3",
    "sphere_plane_2",
    "sphere_three_planes",
    "sphere_plane_constraints",
    "sphere_plane_nonpivoting",
    "sphere_three_planes_constraints",
    "bona_example_1",
    "bona_example_2",
];

/// Names of the catalogue systems, as accepted by [`build`] and `flathand analyze`.
pub fn names() -> &'static [&'static str] {
    NAMES
}

/// The catalogue entry called `name`.
pub fn entry(name: &str) -> Result<&'static Entry> {
    ENTRIES.iter().find(|e| e.name == name).ok_or_else(|| {
        Error::field(
            "SYSTEM",
            format!("unknown system `{name}`; available: {}", names().join(", ")),
        )
    })
}

/// Builds the catalogue system `name` with the parameters `params` (name, value); parameters not
/// given take their defaults. Unknown names, unknown parameters and inadmissible values are
/// [`Error::InvalidField`] naming `SYSTEM` or `--param NAME`.
pub fn build(name: &str, params: &[(String, f64)]) -> Result<Model> {
    let entry = entry(name)?;
    for (key, value) in params {
        if !entry.parameters.iter().any(|p| p.name == key) {
            let known: Vec<&str> = entry.parameters.iter().map(|p| p.name).collect();
            return Err(Error::field(
                format!("--param {key}"),
                format!(
                    "is not a parameter of `{name}`; its parameters: {}",
                    if known.is_empty() {
                        "none".to_string()
                    } else {
                        known.join(", ")
                    }
                ),
            ));
        }
        if !value.is_finite() {
            return Err(Error::field(format!("--param {key}"), "must be finite"));
        }
    }
    let get = |key: &str| -> f64 {
        params
            .iter()
            .rev()
            .find(|(k, _)| k == key)
            .map(|(_, v)| *v)
            .unwrap_or_else(|| {
                entry
                    .parameters
                    .iter()
                    .find(|p| p.name == key)
                    .map_or(f64::NAN, |p| p.default)
            })
    };
    let positive = |key: &str| -> Result<f64> {
        let v = get(key);
        if v > 0.0 {
            Ok(v)
        } else {
            Err(Error::field(
                format!("--param {key}"),
                format!("must be > 0, got {v}"),
            ))
        }
    };
    let integer = |key: &str, low: usize, high: usize| -> Result<usize> {
        let v = get(key);
        if v.fract() == 0.0 && v >= low as f64 && v <= high as f64 {
            Ok(v as usize)
        } else {
            Err(Error::field(
                format!("--param {key}"),
                format!("must be an integer in {low}..={high}, got {v}"),
            ))
        }
    };
    Ok(match name {
        "unicycle" => Model::Fields(Box::new(Unicycle)),
        "car_rear_drive" => Model::Fields(Box::new(CarRearDrive {
            length: positive("length")?,
        })),
        "car_front_drive" => Model::Fields(Box::new(CarFrontDrive {
            length: positive("length")?,
        })),
        "bicycle" => pfaffian(Bicycle {
            length: positive("length")?,
        }),
        "n_trailer" => Model::Fields(Box::new(NTrailer {
            trailers: integer("trailers", 0, 6)?,
            length: positive("length")?,
            hitch: positive("hitch")?,
        })),
        "firetruck" => Model::Fields(Box::new(Firetruck {
            cab_length: positive("cab_length")?,
            trailer_length: positive("trailer_length")?,
        })),
        "rolling_disk" => Model::Fields(Box::new(RollingDisk {
            radius: positive("radius")?,
        })),
        "hopping_robot" => Model::Fields(Box::new(HoppingRobot {
            inertia: positive("inertia")?,
            mass: positive("mass")?,
            upper_leg: positive("upper_leg")?,
        })),
        "space_robot" => Model::Fields(Box::new(SpaceRobot {
            inertia: positive("inertia")?,
            arm_mass: positive("arm_mass")?,
            joint_offset: positive("joint_offset")?,
            arm_length: positive("arm_length")?,
        })),
        "fingertip_plane" => Model::Fields(Box::new(FingertipPlane)),
        "fingertip_constraints" => pfaffian(FingertipConstraints),
        "brockett" => Model::Fields(Box::new(Brockett)),
        "engel" => Model::Fields(Box::new(Engel)),
        "chained_form" => Model::Fields(Box::new(ChainedForm {
            dimension: integer("n", 2, 12)?,
        })),
        "sphere_plane_3" => Model::Fields(Box::new(SpherePlaneThreeInputs {
            radius: positive("radius")?,
        })),
        "sphere_plane_2" => Model::Fields(Box::new(SpherePlaneTwoInputs {
            radius: positive("radius")?,
        })),
        "sphere_three_planes" => Model::Fields(Box::new(SphereThreePlanes {
            radius: positive("radius")?,
        })),
        "sphere_plane_constraints" => pfaffian(SpherePlaneConstraints {
            radius: positive("radius")?,
            nonpivoting: false,
        }),
        "sphere_plane_nonpivoting" => pfaffian(SpherePlaneConstraints {
            radius: positive("radius")?,
            nonpivoting: true,
        }),
        "sphere_three_planes_constraints" => pfaffian(SphereThreePlanesConstraints {
            radius: positive("radius")?,
        }),
        "bona_example_1" => pfaffian(BonaExample1),
        "bona_example_2" => pfaffian(BonaExample2),
        _ => {
            return Err(Error::field(
                "SYSTEM",
                format!(
                    "`{name}` is listed but has no model; available: {}",
                    names().join(", ")
                ),
            ))
        }
    })
}
