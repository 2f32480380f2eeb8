//! The hand-object structures (HOS) of seed 003, one module each, and the registry that names them.
//!
//! A structure is a hand description type (what a hand file's tables hold) and a planner type built
//! from it. The description implements two small traits:
//!
//! * [`Description`] — what flathand does with a description of any structure: check it, plan it
//!   ([`crate::plan::Structure`]), verify a table of its columns, its timing and force method;
//! * [`Registered`] — what makes it a structure of the hand-file format: its `structure` name, its
//!   figures and its animation.
//!
//! [`REGISTRY`] lists every registered structure once; the hand-file reader, `plan.json` reader,
//! `plot` and `animate` find a structure by its name there and nowhere else. Adding a structure is
//! a variant of [`crate::Hand`], its two trait implementations (in this file) and its entry in
//! [`REGISTRY`] (docs/adding-a-structure.md); the compiler asks for each.

pub mod planar_disc;
pub mod special_hand;
pub mod sphere_plane;
pub mod sphere_three_planes;

use crate::figures::animate::Animation;
use crate::figures::{Figure, PlanFiles};
use crate::hand::{ForceMethod, Hand, Motion};
use crate::plan::{Structure, Table};
use crate::verification::Report;
use crate::Result;
use planar_disc::PlanarDiscHand;
use serde::de::DeserializeOwned;
use special_hand::SpecialHand;
use sphere_plane::SpherePlaneHand;
use sphere_three_planes::SphereThreePlanesHand;

/// What the verification harness needs of a structure's description: its name, its timing and
/// the checks of a table of its columns. A structure defined outside flathand implements this to
/// get [`crate::verification::verify_description`] and [`crate::verification::directory::verify_dir_with`]
/// (`examples/custom_structure.rs`).
pub trait Description: std::fmt::Debug {
    /// The structure's name, the `structure` key of its `plan.json` (`planar_disc`, …).
    fn name(&self) -> &'static str;

    /// The timing of the plan: the `[motion]` table.
    fn motion(&self) -> &Motion;

    /// Every check of the structure on a table of its columns, from the columns and this
    /// description alone (the structure's part of [`crate::verification::verify`]).
    fn verify_table(&self, table: &Table) -> Result<Report>;

    /// How the contact forces are chosen, for structures with dynamics.
    fn force_method(&self) -> Option<&ForceMethod> {
        None
    }
}

/// A description flathand can check and plan.
pub trait Plannable: Description {
    /// Checks every value against the physics ([`crate::Error::InvalidField`] naming the field);
    /// the description itself is not changed.
    fn validate(&self) -> Result<()>;

    /// The planner of this description.
    fn build(&self) -> Result<Box<dyn Structure>>;
}

/// A structure of the hand-file format: its name and its pictures.
pub trait Registered: Plannable + DeserializeOwned + Into<Hand> {
    /// The `structure` key of its hand files and `plan.json`.
    const NAME: &'static str;

    /// The figures `flathand plot` draws of a plan of this structure (the torques are added to
    /// every structure that has `tau…` columns).
    fn figures(plan: &PlanFiles) -> Vec<Figure>;

    /// The scenes of `flathand animate` for the given frame rows.
    fn animation(plan: &PlanFiles, frames: &[usize]) -> Result<Animation>;
}

/// A structure of the registry: its name and what reads, draws and animates it.
#[derive(Debug, Clone, Copy)]
pub struct Entry {
    /// The `structure` key.
    pub name: &'static str,
    /// Parses the structure's tables of a hand file (TOML text without the `structure` key).
    pub parse_toml: fn(&str) -> std::result::Result<Hand, toml::de::Error>,
    /// Parses the structure's part of a `plan.json` (the object without the `structure` key).
    pub parse_json: fn(serde_json::Value) -> std::result::Result<Hand, serde_json::Error>,
    /// [`Registered::figures`].
    pub figures: fn(&PlanFiles) -> Vec<Figure>,
    /// [`Registered::animation`].
    pub animation: fn(&PlanFiles, &[usize]) -> Result<Animation>,
}

impl Entry {
    /// The entry of a registered structure.
    pub const fn of<T: Registered>() -> Entry {
        Entry {
            name: T::NAME,
            parse_toml: parse_toml::<T>,
            parse_json: parse_json::<T>,
            figures: T::figures,
            animation: T::animation,
        }
    }
}

fn parse_toml<T: Registered>(text: &str) -> std::result::Result<Hand, toml::de::Error> {
    toml::from_str::<T>(text).map(Into::into)
}

fn parse_json<T: Registered>(
    value: serde_json::Value,
) -> std::result::Result<Hand, serde_json::Error> {
    T::deserialize(value).map(Into::into)
}

/// Every structure flathand knows, in the order the docs list them.
pub const REGISTRY: [Entry; 4] = [
    Entry::of::<PlanarDiscHand>(),
    Entry::of::<SpherePlaneHand>(),
    Entry::of::<SphereThreePlanesHand>(),
    Entry::of::<SpecialHand>(),
];

/// The registered structure called `name`.
pub fn find(name: &str) -> Option<&'static Entry> {
    REGISTRY.iter().find(|entry| entry.name == name)
}

/// The registered names, comma-separated (for messages).
pub fn names() -> String {
    REGISTRY
        .iter()
        .map(|entry| entry.name)
        .collect::<Vec<_>>()
        .join(", ")
}

/// The structure that plans a hand description.
pub fn build(hand: &Hand) -> Result<Box<dyn Structure>> {
    hand.description().build()
}

impl Description for PlanarDiscHand {
    fn name(&self) -> &'static str {
        Self::NAME
    }
    fn motion(&self) -> &Motion {
        &self.motion
    }
    fn verify_table(&self, table: &Table) -> Result<Report> {
        planar_disc::verify_table(self, table)
    }
    fn force_method(&self) -> Option<&ForceMethod> {
        Some(&self.forces)
    }
}

impl Plannable for PlanarDiscHand {
    fn validate(&self) -> Result<()> {
        PlanarDiscHand::validate(self)
    }
    fn build(&self) -> Result<Box<dyn Structure>> {
        Ok(Box::new(planar_disc::PlanarDisc::new(self)?))
    }
}

impl Registered for PlanarDiscHand {
    const NAME: &'static str = "planar_disc";
    fn figures(plan: &PlanFiles) -> Vec<Figure> {
        crate::figures::planar_disc_figures(plan)
    }
    fn animation(plan: &PlanFiles, frames: &[usize]) -> Result<Animation> {
        crate::figures::animate::planar_disc_animation(plan, frames)
    }
}

impl Description for SpherePlaneHand {
    fn name(&self) -> &'static str {
        Self::NAME
    }
    fn motion(&self) -> &Motion {
        &self.motion
    }
    fn verify_table(&self, table: &Table) -> Result<Report> {
        sphere_plane::verify_table(self, table)
    }
}

impl Plannable for SpherePlaneHand {
    fn validate(&self) -> Result<()> {
        SpherePlaneHand::validate(self)
    }
    fn build(&self) -> Result<Box<dyn Structure>> {
        Ok(Box::new(sphere_plane::SpherePlane::new(self)?))
    }
}

impl Registered for SpherePlaneHand {
    const NAME: &'static str = "sphere_plane";
    fn figures(plan: &PlanFiles) -> Vec<Figure> {
        crate::figures::sphere_plane_figures(plan)
    }
    fn animation(plan: &PlanFiles, frames: &[usize]) -> Result<Animation> {
        crate::figures::animate::sphere_plane_animation(plan, frames)
    }
}

impl Description for SphereThreePlanesHand {
    fn name(&self) -> &'static str {
        Self::NAME
    }
    fn motion(&self) -> &Motion {
        &self.motion
    }
    fn verify_table(&self, table: &Table) -> Result<Report> {
        sphere_three_planes::verify_table(self, table)
    }
}

impl Plannable for SphereThreePlanesHand {
    fn validate(&self) -> Result<()> {
        SphereThreePlanesHand::validate(self)
    }
    fn build(&self) -> Result<Box<dyn Structure>> {
        Ok(Box::new(sphere_three_planes::SphereThreePlanes::new(self)?))
    }
}

impl Registered for SphereThreePlanesHand {
    const NAME: &'static str = "sphere_three_planes";
    fn figures(plan: &PlanFiles) -> Vec<Figure> {
        crate::figures::sphere_three_planes_figures(plan)
    }
    fn animation(plan: &PlanFiles, frames: &[usize]) -> Result<Animation> {
        crate::figures::animate::sphere_three_planes_animation(plan, frames)
    }
}

impl Description for SpecialHand {
    fn name(&self) -> &'static str {
        Self::NAME
    }
    fn motion(&self) -> &Motion {
        &self.motion
    }
    fn verify_table(&self, table: &Table) -> Result<Report> {
        special_hand::verify_table(self, table)
    }
    fn force_method(&self) -> Option<&ForceMethod> {
        Some(&self.forces)
    }
}

impl Plannable for SpecialHand {
    fn validate(&self) -> Result<()> {
        SpecialHand::validate(self)
    }
    fn build(&self) -> Result<Box<dyn Structure>> {
        Ok(Box::new(special_hand::SpecialHandStructure::new(self)?))
    }
}

impl Registered for SpecialHand {
    const NAME: &'static str = "special_hand";
    fn figures(plan: &PlanFiles) -> Vec<Figure> {
        crate::figures::special_hand_figures(plan)
    }
    fn animation(plan: &PlanFiles, frames: &[usize]) -> Result<Animation> {
        crate::figures::animate::special_hand_animation(plan, frames)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The registry's names are those the `Hand` enum serialises as its `structure` key.
    #[test]
    fn registry_names_are_the_serialised_structure_keys() {
        for entry in REGISTRY {
            let text = std::fs::read_to_string(format!(
                "{}/hands/{}.toml",
                env!("CARGO_MANIFEST_DIR"),
                entry.name
            ))
            .unwrap();
            let hand = Hand::from_toml_str(&text, entry.name).unwrap();
            assert_eq!(hand.structure_name(), entry.name);
            let json: serde_json::Value = serde_json::from_str(&hand.to_json()).unwrap();
            assert_eq!(json["structure"], entry.name);
            assert_eq!(find(entry.name).unwrap().name, entry.name);
        }
        assert!(find("cylinder").is_none());
    }
}
