//! What the event loop hands to observers at every statistics sample.

use glam::DVec3;

/// A read-only view of the synchronised system at one sampling time.
/// All positions are at `time`; SI units.
pub struct Snapshot<'a> {
    /// s since the start of the run.
    pub time: f64,
    /// m, in the box `[0, L)³` up to rounding.
    pub positions: &'a [DVec3],
    /// m/s.
    pub velocities: &'a [DVec3],
    /// particle mass, kg.
    pub mass: f64,
    /// sphere diameter σ = l, m.
    pub diameter: f64,
    /// cube edge L, m.
    pub box_edge: f64,
    /// collisions, events, energy sums so far.
    pub counters: &'a Counters,
    /// smallest pair distance over σ at this time.
    pub min_separation: f64,
}

/// Running totals of the event loop.
#[derive(Clone, Debug, Default)]
pub struct Counters {
    /// pair collisions executed.
    pub collisions: u64,
    /// events popped from the queue (collisions, cell crossings, stale).
    pub events: u64,
    /// cell crossings.
    pub crossings: u64,
    /// stale predictions discarded (partner collided meanwhile).
    pub stale: u64,
    /// kinetic energy dissipated, summed over collisions, J.
    pub energy_dissipated: f64,
    /// collisional virial Σ r_ij·Δp_j over collisions, J·s (= kg m²/s).
    pub virial: f64,
    /// collisions made elastic by the TC model.
    pub tc_collisions: u64,
    /// collisions by eccentricity e = |g_t|/|g|, 20 equal bins on [0, 1).
    pub eccentricity_histogram: [u64; 20],
    /// geometric rule: contacts begun (= collisions), conflicts with a
    /// third particle, direct solver calls outside the table.
    pub contacts: u64,
    pub conflicts: u64,
    pub table_misses: u64,
}

/// Receives a snapshot at every statistics sample (t = 0, …, final).
pub trait Observer {
    /// Look at the system; an error ends the run.
    fn observe(&mut self, snapshot: &Snapshot) -> crate::Result<()>;
}

/// One executed pair collision, as a [`CollisionWatcher`] sees it. SI units.
/// Under a delayed (geometric) rule it is reported when the contact starts,
/// with the rule's outcome for an undisturbed release at t + τ*; a conflict
/// that releases the pair early can change the energy booked then.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CollisionEvent {
    /// s (contact start under a delayed rule).
    pub time: f64,
    /// impact eccentricity e = |g_t| / |g| ∈ [0, 1] (seed paper, Eq. 13).
    pub eccentricity: f64,
    /// impact speed |g|, m/s.
    pub impact_speed: f64,
    /// normal restitution along the initial normal, ε = g′·n0 / (−g·n0)
    /// (Eq. 1; ε_n^HS of Eq. 11 under the geometric rule).
    pub restitution: f64,
    /// whether the TC model made the collision elastic.
    pub tc_elastic: bool,
    /// kinetic energy lost, J: m (|g|² − |g′|²) / 4 for equal masses m
    /// (= m (1 − ε²) v_n² / 4 for an instantaneous rule).
    pub energy_lost: f64,
}

/// Looks at collisions as they happen (e.g. to sample some into a log).
/// [`CollisionWatcher::offer`] is called at every collision and must be
/// cheap; [`CollisionWatcher::record`] only when `offer` said yes.
pub trait CollisionWatcher {
    /// Whether the collision about to be reported is wanted.
    fn offer(&mut self) -> bool;
    /// The collision `offer` accepted.
    fn record(&mut self, event: &CollisionEvent);
    /// The watcher as `Any`, to recover its concrete type after the run.
    fn into_any(self: Box<Self>) -> Box<dyn std::any::Any>;
}
