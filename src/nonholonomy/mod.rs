//! The nonholonomy toolkit: Lie brackets, Philip Hall bases, filtrations and growth vectors,
//! derived flags of Pfaffian systems, the Frobenius test, and a catalogue of the seeds' systems.
//!
//! Everything is computed at a point, exactly to rounding: a system is written once generically over
//! [`dual::Scalar`] ([`fields::VectorFields`] or [`pfaffian::PfaffianSystem`]) and differentiated by
//! forward-mode automatic differentiation with truncated Taylor jets ([`dual::Jet`]); no finite
//! differences are used. See `docs/nonholonomy.md` for the tolerance choices and the catalogue's
//! computed growth vectors.
//!
//! ```
//! use flathand::nonholonomy::{catalogue::Unicycle, filtration::{filtration, FiltrationOptions}};
//! let f = filtration(&Unicycle, &[0.0, 0.0, 0.3], &FiltrationOptions::default()).unwrap();
//! assert_eq!(f.growth_vector(), vec![2, 3]);
//! ```

pub mod catalogue;
pub mod cli;
pub mod dual;
pub mod fields;
pub mod filtration;
pub mod hall;
pub mod pfaffian;
pub mod steering;
