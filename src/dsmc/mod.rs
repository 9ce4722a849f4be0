//! Direct simulation Monte Carlo of a homogeneous granular gas
//! (docs/dsmc.md): the Boltzmann–Enskog equation solved by random pair
//! collisions, each with eccentricity drawn from dp/de = 2e and a uniform
//! azimuth, outgoing relative velocity from any collision rule.
//!
//! - [`generator`]: the sampler's random numbers.
//! - [`kernel`]: one collision from plain numbers.
//! - [`sampler`]: pair selection, time, counters.

pub mod generator;
pub mod kernel;
pub mod sampler;

pub use sampler::{Dsmc, DsmcCounters, DsmcGeometry, DsmcRule};
