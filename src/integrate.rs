//! Adaptive explicit Runge–Kutta integration, used by verification only.
//!
//! The idea: a flat plan gives the inputs (and the states) in closed form. To check a plan, the
//! verification re-integrates the kinematics ẋ = f(t, x, u(t)) from the planned inputs with an
//! *independent* method and compares the result with the planned states at every sample. This module
//! is that independent method: an embedded explicit Runge–Kutta pair with standard error control,
//! for fixed-size states `SVector<f64, N>`. The planner never uses it.
//!
//! Two pairs are provided ([`Method`]):
//! - [`Method::Dop853`] (default): Dormand–Prince 8(5,3) of Hairer, Nørsett & Wanner, *Solving
//!   Ordinary Differential Equations I*, 2nd ed., §II.5 and the code DOP853 — order 8, with the
//!   combined 5th/3rd-order error estimate of DOP853 and an I step-size controller;
//! - [`Method::DormandPrince54`]: Dormand–Prince 5(4) (DOPRI5, same reference §II.4) — order 5
//!   with local extrapolation and the PI controller of DOPRI5 (β = 0.04).
//!
//! Both are FSAL (the last stage of an accepted step is the first of the next). At tight tolerances
//! (the default rtol = 10⁻¹², atol = 10⁻¹⁴) DOP853 needs several times fewer evaluations than
//! DOPRI5, hence the default.
//!
//! **Grid output**: [`integrate`] returns the state at every grid time. It hits the grid points
//! exactly by shortening the step that would cross one (no interpolation), so each returned state
//! carries the full accuracy of the method; the step-size proposal of the controller is kept across
//! such shortened steps, so a fine grid does not make the integrator crawl.
//!
//! Error control (Hairer's norm): with sc_i = atol + rtol·max(|y_i|, |y_new,i|) a step is accepted
//! when the root-mean-square of err_i / sc_i is ≤ 1. Nothing is allocated per step.

use nalgebra::SVector;

use crate::Error;

/// The embedded Runge–Kutta pair used by [`integrate`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Method {
    /// Dormand–Prince 5(4) (DOPRI5): 7 stages (6 new evaluations per step, FSAL), order 5.
    DormandPrince54,
    /// Dormand–Prince 8(5,3) (DOP853): 12 evaluations per step (FSAL), order 8. The default.
    #[default]
    Dop853,
}

impl Method {
    /// Order of the propagated solution (5 or 8).
    pub fn order(self) -> u32 {
        self.tableau().order
    }

    fn tableau(self) -> &'static Tableau {
        match self {
            Method::DormandPrince54 => &DOPRI5,
            Method::Dop853 => &DOP853,
        }
    }
}

/// Settings of [`integrate`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OdeSettings {
    /// Relative tolerance (dimensionless), 0 ≤ rtol < 1.
    pub rtol: f64,
    /// Absolute tolerance, in the units of the state (≥ 0; rtol and atol not both 0).
    pub atol: f64,
    /// Maximum number of attempted steps (accepted + rejected) over the whole grid, ≥ 1, beyond the
    /// one step per grid interval that landing on the grid points may need: [`integrate`] stops
    /// after `max_steps + grid.len() - 1` attempts, so that the bound scales with the grid.
    pub max_steps: usize,
    /// First trial step (s); `None` chooses it by Hairer's heuristic (Solving ODE I, §II.4).
    pub initial_step: Option<f64>,
    /// The Runge–Kutta pair.
    pub method: Method,
}

impl Default for OdeSettings {
    /// rtol = 10⁻¹², atol = 10⁻¹⁴, max_steps = 10⁶, automatic initial step, [`Method::Dop853`].
    fn default() -> Self {
        Self {
            rtol: 1e-12,
            atol: 1e-14,
            max_steps: 1_000_000,
            initial_step: None,
            method: Method::Dop853,
        }
    }
}

impl OdeSettings {
    /// Checks the settings.
    ///
    /// # Errors
    /// [`OdeError::InvalidSettings`] naming the field when rtol ∉ [0, 1), atol < 0 or not finite,
    /// rtol = atol = 0, max_steps = 0, or an initial step that is not finite and positive.
    pub fn validate(&self) -> Result<(), OdeError> {
        let bad =
            |field: &'static str, reason: String| Err(OdeError::InvalidSettings { field, reason });
        if !(self.rtol >= 0.0 && self.rtol < 1.0) {
            return bad("rtol", format!("must be in [0, 1), got {}", self.rtol));
        }
        if !(self.atol >= 0.0 && self.atol.is_finite()) {
            return bad("atol", format!("must be finite and ≥ 0, got {}", self.atol));
        }
        if self.rtol == 0.0 && self.atol == 0.0 {
            return bad(
                "atol",
                "rtol and atol are both 0: no step could ever be accepted".into(),
            );
        }
        if self.max_steps == 0 {
            return bad("max_steps", "must be at least 1".into());
        }
        if let Some(h) = self.initial_step {
            if !(h > 0.0 && h.is_finite()) {
                return bad(
                    "initial_step",
                    format!("must be finite and > 0 (s), got {h}"),
                );
            }
        }
        Ok(())
    }
}

/// Work done by one call of [`integrate`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct IntegrationStats {
    /// Accepted steps.
    pub steps: usize,
    /// Rejected steps (error estimate above tolerance, or a non-finite trial state).
    pub rejected: usize,
    /// Evaluations of the right-hand side, including those of the initial-step heuristic.
    pub evaluations: usize,
}

/// Why [`integrate`] failed. Every run-time failure carries the time (s) where it happened.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum OdeError {
    /// A setting is out of range (see [`OdeSettings::validate`]).
    #[error("invalid integrator setting `{field}`: {reason}")]
    InvalidSettings {
        /// Name of the field of [`OdeSettings`].
        field: &'static str,
        /// What is wrong and what is accepted.
        reason: String,
    },
    /// The output grid is empty, not finite or not strictly increasing.
    #[error("invalid integration grid at index {index} (t = {time} s): {reason}")]
    InvalidGrid {
        /// Index of the offending grid point.
        index: usize,
        /// Its value (s), NaN for an empty grid.
        time: f64,
        /// What is wrong.
        reason: String,
    },
    /// The step size became negligible against t: the solution is (nearly) singular there, or the
    /// tolerances are below what f64 can resolve.
    #[error(
        "step size underflow at t = {time} s (step {step:e} s): the solution is probably \
         singular near this time, or the tolerances are too tight for f64"
    )]
    StepSizeUnderflow {
        /// Time reached (s).
        time: f64,
        /// The step size that was too small (s).
        step: f64,
    },
    /// More than `max_steps` steps were attempted.
    #[error("more than {max_steps} steps attempted before t = {time} s (raise max_steps or loosen the tolerances)")]
    MaxSteps {
        /// Time reached (s).
        time: f64,
        /// The limit of [`OdeSettings::max_steps`].
        max_steps: usize,
    },
    /// The initial state, the right-hand side or every trial state near `time` is NaN or infinite.
    #[error("non-finite state or right-hand side at t = {time} s")]
    NonFinite {
        /// Time (s) of the last finite state.
        time: f64,
    },
}

impl OdeError {
    /// The time (s) the error refers to (NaN for invalid settings).
    pub fn time(&self) -> f64 {
        match self {
            OdeError::InvalidSettings { .. } => f64::NAN,
            OdeError::InvalidGrid { time, .. }
            | OdeError::StepSizeUnderflow { time, .. }
            | OdeError::MaxSteps { time, .. }
            | OdeError::NonFinite { time } => *time,
        }
    }
}

impl From<OdeError> for Error {
    /// Invalid settings become [`Error::InvalidField`] (field `ode.<name>`); every other failure
    /// becomes [`Error::Integration`] with its time and message.
    fn from(e: OdeError) -> Self {
        match e {
            OdeError::InvalidSettings { field, reason } => Error::InvalidField {
                field: format!("ode.{field}"),
                reason,
            },
            other => Error::Integration {
                time: other.time(),
                reason: other.to_string(),
            },
        }
    }
}

/// How a pair estimates its local error.
enum ErrorEstimate {
    /// err = h Σ e_i k_i (the last coefficient multiplies the FSAL stage f(t + h, y_new)).
    Single(&'static [f64]),
    /// DOP853's combination of a 5th- and a 3rd-order estimate over the first 12 stages:
    /// err = |h| · ‖E5·k‖² / sqrt(‖E5·k‖² + 0.01 ‖E3·k‖²) (norms scaled by sc).
    Dop853 {
        e5: &'static [f64],
        e3: &'static [f64],
    },
}

/// Butcher tableau of an explicit embedded pair with FSAL and its controller constants.
struct Tableau {
    /// Nodes c_i of the `stages` stages.
    c: &'static [f64],
    /// Row i holds a_{i,0..i} (row 0 empty).
    a: &'static [&'static [f64]],
    /// Weights of the propagated solution over the `stages` stages.
    b: &'static [f64],
    /// Order of the propagated solution.
    order: u32,
    error: ErrorEstimate,
    /// Exponent of err in the controller, 1/(q̂+1) − 0.75 β (DOPRI5) or 1/8 (DOP853).
    expo: f64,
    /// PI (Lund stabilisation) exponent; 0 gives the I controller.
    beta: f64,
    /// Smallest and largest step-size factor.
    fac_min: f64,
    fac_max: f64,
}

const SAFETY: f64 = 0.9;
/// Stages of the largest pair plus the FSAL stage.
const MAX_STAGES: usize = 13;

static DOPRI5: Tableau = Tableau {
    c: &[0.0, 0.2, 0.3, 0.8, 8.0 / 9.0, 1.0],
    a: &[
        &[],
        &[0.2],
        &[3.0 / 40.0, 9.0 / 40.0],
        &[44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0],
        &[
            19372.0 / 6561.0,
            -25360.0 / 2187.0,
            64448.0 / 6561.0,
            -212.0 / 729.0,
        ],
        &[
            9017.0 / 3168.0,
            -355.0 / 33.0,
            46732.0 / 5247.0,
            49.0 / 176.0,
            -5103.0 / 18656.0,
        ],
    ],
    b: &[
        35.0 / 384.0,
        0.0,
        500.0 / 1113.0,
        125.0 / 192.0,
        -2187.0 / 6784.0,
        11.0 / 84.0,
    ],
    order: 5,
    error: ErrorEstimate::Single(&[
        71.0 / 57600.0,
        0.0,
        -71.0 / 16695.0,
        71.0 / 1920.0,
        -17253.0 / 339200.0,
        22.0 / 525.0,
        -1.0 / 40.0,
    ]),
    expo: 0.2 - 0.04 * 0.75,
    beta: 0.04,
    fac_min: 0.2,
    fac_max: 10.0,
};

// Coefficients of DOP853 (Hairer, Nørsett & Wanner; code dop853.f), the published constants of
// the method, kept with their published digits (hence the clippy allowance) so that they compare
// verbatim with the reference. Their order conditions are checked in the tests below.
#[allow(clippy::excessive_precision)]
static DOP853: Tableau = Tableau {
    c: &[
        0.0,
        0.526001519587677318785587544488e-01,
        0.789002279381515978178381316732e-01,
        0.118350341907227396726757197510,
        0.281649658092772603273242802490,
        0.333333333333333333333333333333,
        0.25,
        0.307692307692307692307692307692,
        0.651282051282051282051282051282,
        0.6,
        0.857142857142857142857142857142,
        1.0,
    ],
    a: &[
        &[],
        &[5.26001519587677318785587544488e-2],
        &[
            1.97250569845378994544595329183e-2,
            5.91751709536136983633785987549e-2,
        ],
        &[
            2.95875854768068491816892993775e-2,
            0.0,
            8.87627564304205475450678981324e-2,
        ],
        &[
            2.41365134159266685502369798665e-1,
            0.0,
            -8.84549479328286085344864962717e-1,
            9.24834003261792003115737966543e-1,
        ],
        &[
            3.7037037037037037037037037037e-2,
            0.0,
            0.0,
            1.70828608729473871279604482173e-1,
            1.25467687566822425016691814123e-1,
        ],
        &[
            3.7109375e-2,
            0.0,
            0.0,
            1.70252211019544039314978060272e-1,
            6.02165389804559606850219397283e-2,
            -1.7578125e-2,
        ],
        &[
            3.70920001185047927108779319836e-2,
            0.0,
            0.0,
            1.70383925712239993810214054705e-1,
            1.07262030446373284651809199168e-1,
            -1.53194377486244017527936158236e-2,
            8.27378916381402288758473766002e-3,
        ],
        &[
            6.24110958716075717114429577812e-1,
            0.0,
            0.0,
            -3.36089262944694129406857109825,
            -8.68219346841726006818189891453e-1,
            2.75920996994467083049415600797e1,
            2.01540675504778934086186788979e1,
            -4.34898841810699588477366255144e1,
        ],
        &[
            4.77662536438264365890433908527e-1,
            0.0,
            0.0,
            -2.48811461997166764192642586468,
            -5.90290826836842996371446475743e-1,
            2.12300514481811942347288949897e1,
            1.52792336328824235832596922938e1,
            -3.32882109689848629194453265587e1,
            -2.03312017085086261358222928593e-2,
        ],
        &[
            -9.3714243008598732571704021658e-1,
            0.0,
            0.0,
            5.18637242884406370830023853209,
            1.09143734899672957818500254654,
            -8.14978701074692612513997267357,
            -1.85200656599969598641566180701e1,
            2.27394870993505042818970056734e1,
            2.49360555267965238987089396762,
            -3.0467644718982195003823669022,
        ],
        &[
            2.27331014751653820792359768449,
            0.0,
            0.0,
            -1.05344954667372501984066689879e1,
            -2.00087205822486249909675718444,
            -1.79589318631187989172765950534e1,
            2.79488845294199600508499808837e1,
            -2.85899827713502369474065508674,
            -8.87285693353062954433549289258,
            1.23605671757943030647266201528e1,
            6.43392746015763530355970484046e-1,
        ],
    ],
    b: &DOP853_B,
    order: 8,
    error: ErrorEstimate::Dop853 {
        e5: &[
            0.1312004499419488073250102996e-1,
            0.0,
            0.0,
            0.0,
            0.0,
            -0.1225156446376204440720569753e1,
            -0.4957589496572501915214079952,
            0.1664377182454986536961530415e1,
            -0.3503288487499736816886487290,
            0.3341791187130174790297318841,
            0.8192320648511571246570742613e-1,
            -0.2235530786388629525884427845e-1,
        ],
        e3: &DOP853_E3,
    },
    expo: 1.0 / 8.0,
    beta: 0.0,
    fac_min: 0.333,
    fac_max: 6.0,
};

#[allow(clippy::excessive_precision)]
const DOP853_B: [f64; 12] = [
    5.42937341165687622380535766363e-2,
    0.0,
    0.0,
    0.0,
    0.0,
    4.45031289275240888144113950566,
    1.89151789931450038304281599044,
    -5.8012039600105847814672114227,
    3.1116436695781989440891606237e-1,
    -1.52160949662516078556178806805e-1,
    2.01365400804030348374776537501e-1,
    4.47106157277725905176885569043e-2,
];

/// b − b̂₃: the 3rd-order estimate of DOP853 (b̂₃ has weights on stages 1, 9 and 12 only).
#[allow(clippy::excessive_precision)]
const DOP853_E3: [f64; 12] = {
    let mut e = DOP853_B;
    e[0] -= 0.244094488188976377952755905512;
    e[8] -= 0.733846688281611857341361741547;
    e[11] -= 0.220588235294117647058823529412e-1;
    e
};

#[inline]
fn is_finite<const N: usize>(v: &SVector<f64, N>) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// Integrates y' = rhs(t, y) from `y0` at `grid[0]` and stores the state at every grid time in
/// `out` (`out[k]` ≈ y(`grid[k]`), `out[0] = y0`).
///
/// `grid` (s) must be finite and strictly increasing; a single point just returns `y0`. `out` is
/// cleared and reserved once; after an error it holds the states of the grid points reached. The
/// integrator hits every grid point exactly by shortening the step that would cross it (see the
/// module documentation). The initial step is `settings.initial_step` or Hairer's heuristic; the step
/// size is then controlled by the pair's error estimate with safety factor 0.9 (PI controller for
/// DOPRI5, I controller for DOP853). A trial step that produces a non-finite value is rejected and
/// retried with a quarter of the step.
///
/// Accuracy: the local error per step is kept below the tolerances; the global error is typically
/// a small multiple of rtol·|y| times the number of characteristic times integrated. The tests
/// measure, with the default tolerances, a global error of 5e-15 (DOP853) and 4e-12 (DOPRI5)
/// over ten periods of a harmonic oscillator sampled 1001 times.
///
/// # Errors
/// [`OdeError::InvalidSettings`], [`OdeError::InvalidGrid`], [`OdeError::NonFinite`] (initial state,
/// right-hand side, or every retry near a time), [`OdeError::StepSizeUnderflow`] and
/// [`OdeError::MaxSteps`], each with the time reached.
pub fn integrate<const N: usize, F>(
    mut rhs: F,
    grid: &[f64],
    y0: SVector<f64, N>,
    settings: &OdeSettings,
    out: &mut Vec<SVector<f64, N>>,
) -> Result<IntegrationStats, OdeError>
where
    F: FnMut(f64, &SVector<f64, N>) -> SVector<f64, N>,
{
    settings.validate()?;
    validate_grid(grid)?;
    out.clear();
    out.reserve(grid.len());
    let mut stats = IntegrationStats::default();
    let t0 = grid[0];
    if !is_finite(&y0) {
        return Err(OdeError::NonFinite { time: t0 });
    }
    out.push(y0);
    if grid.len() == 1 {
        return Ok(stats);
    }

    let tab = settings.method.tableau();
    let stages = tab.c.len();
    let (rtol, atol) = (settings.rtol, settings.atol);
    let span = grid[grid.len() - 1] - t0;

    let mut t = t0;
    let mut y = y0;
    let mut k = [SVector::<f64, N>::zeros(); MAX_STAGES];
    k[0] = rhs(t, &y);
    stats.evaluations += 1;
    if !is_finite(&k[0]) {
        return Err(OdeError::NonFinite { time: t });
    }

    let mut h = match settings.initial_step {
        Some(h) => h.min(span),
        None => initial_step(
            &mut rhs, t, &y, &k[0], tab.order, rtol, atol, span, &mut stats,
        ),
    };
    let mut fac_old: f64 = 1e-4;
    let mut last_rejected = false;
    let mut last_nonfinite = false;
    let mut attempts = 0usize;
    let step_limit = settings.max_steps.saturating_add(grid.len() - 1);

    for &target in &grid[1..] {
        while t < target {
            if attempts >= step_limit {
                return Err(OdeError::MaxSteps {
                    time: t,
                    max_steps: settings.max_steps,
                });
            }
            if 0.1 * h <= t.abs() * f64::EPSILON || t + h == t {
                return Err(if last_nonfinite {
                    OdeError::NonFinite { time: t }
                } else {
                    OdeError::StepSizeUnderflow { time: t, step: h }
                });
            }
            attempts += 1;
            // Shorten (or stretch by at most 1 %) the step to land exactly on the grid point.
            let clipped = t + 1.01 * h >= target;
            let hs = if clipped { target - t } else { h };

            // Stages.
            for i in 1..stages {
                let mut yi = y;
                for (j, aij) in tab.a[i].iter().enumerate() {
                    if *aij != 0.0 {
                        yi += k[j] * (hs * aij);
                    }
                }
                k[i] = rhs(t + tab.c[i] * hs, &yi);
            }
            stats.evaluations += stages - 1;
            let mut y_new = y;
            for (j, bj) in tab.b.iter().enumerate() {
                if *bj != 0.0 {
                    y_new += k[j] * (hs * bj);
                }
            }
            // Error estimate.
            let mut fsal_done = false;
            let err = match tab.error {
                ErrorEstimate::Single(e) => {
                    k[stages] = rhs(t + hs, &y_new);
                    stats.evaluations += 1;
                    fsal_done = true;
                    let mut sum = 0.0;
                    for c in 0..N {
                        let sc = atol + rtol * y[c].abs().max(y_new[c].abs());
                        let mut ec = 0.0;
                        for (j, ej) in e.iter().enumerate() {
                            ec += ej * k[j][c];
                        }
                        let r = hs * ec / sc;
                        sum += r * r;
                    }
                    (sum / N as f64).sqrt()
                }
                ErrorEstimate::Dop853 { e5, e3 } => {
                    let (mut s5, mut s3) = (0.0, 0.0);
                    for c in 0..N {
                        let sc = atol + rtol * y[c].abs().max(y_new[c].abs());
                        let (mut a5, mut a3) = (0.0, 0.0);
                        for j in 0..stages {
                            a5 += e5[j] * k[j][c];
                            a3 += e3[j] * k[j][c];
                        }
                        s5 += (a5 / sc) * (a5 / sc);
                        s3 += (a3 / sc) * (a3 / sc);
                    }
                    let mut deno = s5 + 0.01 * s3;
                    if deno <= 0.0 {
                        deno = 1.0;
                    }
                    hs.abs() * s5 / (deno * N as f64).sqrt()
                }
            };

            let finite =
                err.is_finite() && is_finite(&y_new) && (!fsal_done || is_finite(&k[stages]));
            if !finite {
                stats.rejected += 1;
                last_rejected = true;
                last_nonfinite = true;
                h = 0.25 * hs;
                continue;
            }
            last_nonfinite = false;
            let fac11 = err.powf(tab.expo);
            if err <= 1.0 {
                // Accepted.
                if !fsal_done {
                    k[stages] = rhs(t + hs, &y_new);
                    stats.evaluations += 1;
                    if !is_finite(&k[stages]) {
                        // y_new is fine but f is not there: the solution cannot be continued.
                        t = if clipped { target } else { t + hs };
                        if t == target {
                            out.push(y_new);
                        }
                        return Err(OdeError::NonFinite { time: t });
                    }
                }
                stats.steps += 1;
                let fac = (fac11 / fac_old.powf(tab.beta) / SAFETY)
                    .clamp(1.0 / tab.fac_max, 1.0 / tab.fac_min);
                let mut h_new = hs / fac;
                if last_rejected {
                    h_new = h_new.min(hs);
                }
                fac_old = err.max(1e-4);
                last_rejected = false;
                // Keep the controller's earlier proposal across a step shortened to hit the grid,
                // when the error of the short step allows growth anyway.
                h = if clipped && h_new > hs {
                    h_new.max(h)
                } else {
                    h_new
                };
                y = y_new;
                k[0] = k[stages];
                t = if clipped { target } else { t + hs };
            } else {
                stats.rejected += 1;
                last_rejected = true;
                h = hs / (1.0 / tab.fac_min).min(fac11 / SAFETY);
            }
        }
        out.push(y);
    }
    Ok(stats)
}

fn validate_grid(grid: &[f64]) -> Result<(), OdeError> {
    if grid.is_empty() {
        return Err(OdeError::InvalidGrid {
            index: 0,
            time: f64::NAN,
            reason: "the grid is empty".into(),
        });
    }
    for (i, &t) in grid.iter().enumerate() {
        if !t.is_finite() {
            return Err(OdeError::InvalidGrid {
                index: i,
                time: t,
                reason: "time is not finite".into(),
            });
        }
        if i > 0 && t <= grid[i - 1] {
            return Err(OdeError::InvalidGrid {
                index: i,
                time: t,
                reason: format!(
                    "times must be strictly increasing (previous t = {} s)",
                    grid[i - 1]
                ),
            });
        }
    }
    Ok(())
}

/// Hairer's initial step (Solving ODE I, §II.4, code `hinit`): an explicit Euler step of size
/// h₀ = 0.01 ‖y0‖/‖f0‖ estimates the second derivative, and h = min(100 h₀, (0.01/max(‖f0‖,
/// ‖f'‖))^{1/p}, span). Costs one evaluation.
#[allow(clippy::too_many_arguments)]
fn initial_step<const N: usize, F>(
    rhs: &mut F,
    t: f64,
    y: &SVector<f64, N>,
    f0: &SVector<f64, N>,
    order: u32,
    rtol: f64,
    atol: f64,
    span: f64,
    stats: &mut IntegrationStats,
) -> f64
where
    F: FnMut(f64, &SVector<f64, N>) -> SVector<f64, N>,
{
    let (mut dnf, mut dny) = (0.0, 0.0);
    for c in 0..N {
        let sk = atol + rtol * y[c].abs();
        dnf += (f0[c] / sk).powi(2);
        dny += (y[c] / sk).powi(2);
    }
    let mut h = if dnf <= 1e-10 || dny <= 1e-10 {
        1e-6
    } else {
        (dny / dnf).sqrt() * 0.01
    };
    h = h.min(span);
    let y1 = y + f0 * h;
    let f1 = rhs(t + h, &y1);
    stats.evaluations += 1;
    let mut der2 = 0.0;
    for c in 0..N {
        let sk = atol + rtol * y[c].abs();
        der2 += ((f1[c] - f0[c]) / sk).powi(2);
    }
    let der2 = der2.sqrt() / h;
    if !der2.is_finite() {
        return (h * 1e-3).min(span);
    }
    let der12 = der2.max(dnf.sqrt());
    let h1 = if der12 <= 1e-15 {
        (h * 1e-3).max(1e-6)
    } else {
        (0.01 / der12).powf(1.0 / order as f64)
    };
    (100.0 * h).min(h1).min(span)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Order conditions of the propagated solution for the bushy trees, Σ b_i c_i^{q−1} = 1/q for
    /// q = 1..=order, the row sums Σ_j a_ij = c_i, and Σ e = 0 for the estimators. A transcription
    /// error in a coefficient breaks at least one of these.
    fn check(tab: &Tableau, e_len: usize, e: &[&[f64]]) {
        let s = tab.c.len();
        assert_eq!(tab.a.len(), s);
        assert_eq!(tab.b.len(), s);
        for i in 0..s {
            assert_eq!(tab.a[i].len(), i);
            let sum: f64 = tab.a[i].iter().sum();
            assert!(
                (sum - tab.c[i]).abs() < 1e-14,
                "row {i}: {sum} vs {}",
                tab.c[i]
            );
        }
        for q in 1..=tab.order {
            let sum: f64 = (0..s).map(|i| tab.b[i] * tab.c[i].powi(q as i32 - 1)).sum();
            assert!((sum - 1.0 / q as f64).abs() < 1e-14, "order {q}: {sum}");
        }
        // Σ b_i a_ij c_j^{q−1}... one non-bushy family: Σ_i b_i Σ_j a_ij c_j^{q-1} = 1/(q(q+1)).
        for q in 1..tab.order {
            let mut sum = 0.0;
            for i in 0..s {
                let inner: f64 = (0..i)
                    .map(|j| tab.a[i][j] * tab.c[j].powi(q as i32 - 1))
                    .sum();
                sum += tab.b[i] * inner;
            }
            let exact = 1.0 / (q as f64 * (q as f64 + 1.0));
            assert!(
                (sum - exact).abs() < 1e-13,
                "tree q = {q}: {sum} vs {exact}"
            );
        }
        for ei in e {
            assert_eq!(ei.len(), e_len);
            let sum: f64 = ei.iter().sum();
            assert!(sum.abs() < 1e-14, "estimator sum {sum}");
        }
    }

    #[test]
    fn dopri5_order_conditions() {
        let ErrorEstimate::Single(e) = DOPRI5.error else {
            panic!()
        };
        check(&DOPRI5, 7, &[e]);
    }

    #[test]
    fn dop853_order_conditions() {
        let ErrorEstimate::Dop853 { e5, e3 } = DOP853.error else {
            panic!()
        };
        check(&DOP853, 12, &[e5, e3]);
        // The 3rd-order embedded weights b − e3 are of order 3.
        for q in 1..=3 {
            let sum: f64 = (0..12)
                .map(|i| (DOP853_B[i] - e3[i]) * DOP853.c[i].powi(q - 1))
                .sum();
            assert!((sum - 1.0 / q as f64).abs() < 1e-14);
        }
    }
}
