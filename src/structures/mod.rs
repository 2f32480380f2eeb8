//! The hand-object structures (HOS) of seed 003, one module each.
//!
//! A structure is a type built from its hand description; it implements [`crate::plan::Structure`]:
//! `plan` computes every variable from the flat output, `verify` checks the result with the shared
//! harness of [`crate::verification`].

pub mod planar_disc;
pub mod special_hand;
pub mod sphere_plane;
pub mod sphere_three_planes;

use crate::hand::Hand;
use crate::plan::Structure;
use crate::Result;

/// The structure that plans a hand description.
pub fn build(hand: &Hand) -> Result<Box<dyn Structure>> {
    Ok(match hand {
        Hand::PlanarDisc(h) => Box::new(planar_disc::PlanarDisc::new(h)?),
        Hand::SpherePlane(h) => Box::new(sphere_plane::SpherePlane::new(h)?),
        Hand::SphereThreePlanes(h) => Box::new(sphere_three_planes::SphereThreePlanes::new(h)?),
        Hand::SpecialHand(h) => Box::new(special_hand::SpecialHandStructure::new(h)?),
    })
}
