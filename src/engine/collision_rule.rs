//! Collision rules: what happens to a pair at contact.
//!
//! The engine is generic over [`CollisionRule`] and monomorphised for each
//! rule, so the constant-ε gas pays no dynamic dispatch and no bookkeeping of
//! held pairs. [`ConstantRestitution`] is the classic constant ε (with the
//! TC model); [`CentralRule`] is ε(v_n) of a central collision, another
//! [`CollisionRule::restitution`]; [`GeometricRule`] holds a touching pair
//! for τ* ([`CollisionRule::DELAYED`]) and gives a second kind of outcome,
//! [`CollisionRule::delayed_outcome`], whose delayed release the event loop
//! schedules (src/engine/event_loop/delayed/; docs/geometric-rule.md,
//! docs/engine.md).

/// A collision rule for equal smooth spheres, applied at contact.
pub trait CollisionRule {
    /// Normal restitution for the pair `(i, j)` colliding at time `t` with
    /// normal approach speed `v_n = −g·n > 0` (m/s). Returns ε ∈ [0, 1] and
    /// whether the collision was made elastic by the TC model.
    fn restitution(&mut self, i: usize, j: usize, t: f64, normal_speed: f64) -> (f64, bool);

    /// Bytes this rule keeps per particle.
    fn bytes_per_particle(&self) -> usize {
        0
    }

    /// The first internal failure of the rule during a run, if any.
    fn failure(&self) -> Option<&crate::Error> {
        None
    }

    /// True for rules that hold a touching pair for τ* and release it
    /// later (the geometric rule); the engine then calls
    /// [`Self::delayed_outcome`] instead of [`Self::restitution`]. A constant, so the instantaneous
    /// rules compile to the classic loop.
    const DELAYED: bool = false;

    /// The delayed rule at eccentricity e and impact speed v (m/s).
    fn delayed_outcome(&mut self, _e: f64, _v: f64) -> RuleOutcome {
        RuleOutcome::instantaneous(1.0, 0.0, 1.0)
    }
}

use crate::rule::RuleTable;
use crate::rule::resolved::{Fallback, RuleOutcome, geometric};
use std::sync::Arc;

/// The geometric rule (docs/geometric-rule.md): the table's isolated-collision map,
/// the solver outside it (counted).
pub struct GeometricRule {
    table: Arc<RuleTable>,
    fallback: Fallback,
    /// direct solver calls.
    pub misses: u64,
    error: Option<crate::Error>,
}

impl GeometricRule {
    pub fn new(table: Arc<RuleTable>, fallback: Fallback) -> Self {
        GeometricRule {
            table,
            fallback,
            misses: 0,
            error: None,
        }
    }
}

impl CollisionRule for GeometricRule {
    fn restitution(&mut self, _i: usize, _j: usize, _t: f64, _v: f64) -> (f64, bool) {
        (1.0, false)
    }

    fn failure(&self) -> Option<&crate::Error> {
        self.error.as_ref()
    }

    const DELAYED: bool = true;

    #[inline]
    fn delayed_outcome(&mut self, e: f64, v: f64) -> RuleOutcome {
        match geometric(&self.table, &self.fallback, e, v) {
            Ok(o) => {
                self.misses += o.table_miss as u64;
                o
            }
            Err(err) => {
                // Keep the run consistent (an elastic specular rule) and
                // report the failure after the run.
                self.error.get_or_insert(err);
                let c = (1.0 - e * e).sqrt();
                RuleOutcome::instantaneous(1.0, e, c)
            }
        }
    }
}

/// The classic rule: constant ε with the optional TC model (Luding &
/// McNamara, Granular Matter 1, 113 (1998)): a collision is elastic if
/// either partner collided less than `tc` seconds before.
pub struct ConstantRestitution {
    restitution: f64,
    tc: f64,
    /// time of each particle's last collision (empty when tc = 0).
    last_collision: Vec<f64>,
}

impl ConstantRestitution {
    /// ε ∈ [0, 1], TC time `tc` ≥ 0 s (0 = off) for `particles` particles.
    pub fn new(restitution: f64, tc: f64, particles: usize) -> Self {
        let last_collision = if tc > 0.0 {
            vec![f64::NEG_INFINITY; particles]
        } else {
            Vec::new()
        };
        ConstantRestitution {
            restitution,
            tc,
            last_collision,
        }
    }
}

impl CollisionRule for ConstantRestitution {
    #[inline(always)]
    fn restitution(&mut self, i: usize, j: usize, t: f64, _normal_speed: f64) -> (f64, bool) {
        if self.tc > 0.0 {
            let recent =
                t - self.last_collision[i] < self.tc || t - self.last_collision[j] < self.tc;
            self.last_collision[i] = t;
            self.last_collision[j] = t;
            if recent && self.restitution < 1.0 {
                return (1.0, true);
            }
        }
        (self.restitution, false)
    }

    fn bytes_per_particle(&self) -> usize {
        if self.last_collision.is_empty() { 0 } else { 8 }
    }
}

/// The central rule: ε(v_n) of a central collision at each collision's own
/// normal impact speed (`restitution = "central"`), with the optional TC
/// model.
pub struct CentralRule {
    curve: std::sync::Arc<crate::rule::central::CentralRestitution>,
    clock: ConstantRestitution,
    /// the first failure of a direct solver call above the curve's grid.
    error: Option<crate::Error>,
}

impl CentralRule {
    /// ε(v_n) from `curve`, TC time `tc` ≥ 0 s (0 = off) for `particles` particles.
    pub fn new(
        curve: std::sync::Arc<crate::rule::central::CentralRestitution>,
        tc: f64,
        particles: usize,
    ) -> Self {
        CentralRule {
            curve,
            clock: ConstantRestitution::new(0.0, tc, particles),
            error: None,
        }
    }
}

impl CollisionRule for CentralRule {
    #[inline]
    fn restitution(&mut self, i: usize, j: usize, t: f64, normal_speed: f64) -> (f64, bool) {
        // The TC bookkeeping of the constant rule with ε = 0 (< 1): elastic if recent.
        if self.clock.restitution(i, j, t, normal_speed).1 {
            return (1.0, true);
        }
        match self.curve.at(normal_speed) {
            Ok(eps) => (eps, false),
            Err(e) => {
                self.error.get_or_insert(e);
                (1.0, false)
            }
        }
    }

    fn bytes_per_particle(&self) -> usize {
        self.clock.bytes_per_particle()
    }

    fn failure(&self) -> Option<&crate::Error> {
        self.error.as_ref()
    }
}
