//! Closed forms of kinetic theory and of single collisions.
//!
//! [`collision`]: the seed paper's approximations (Eqs. 16–27) and the exact
//! central-collision results used as test references; [`gas`]: the kinetic
//! theory of the homogeneous cooling state (Enskog collision frequency,
//! Carnahan–Starling g2, Haff's law, Sonine a2).

pub mod collision;
pub mod cooling;
pub mod gas;
