//! The outcome of one collision: what the contact did, from the state at
//! the end of contact (Eq. 8) plus the force-free flight back to r = l.

/// Outcome of one soft-sphere collision. Angles in rad, times in s,
/// velocities relative to the impact speed v.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Outcome {
    /// Contact time τ (s): first contact to F_n = 0 with ṙ > 0 (Eq. 8).
    pub contact_time: f64,
    /// Rotation φ′ of the normal during contact (Eq. 3), signed, positive
    /// towards the incoming tangential velocity t0 (equals Eq. 3's arccos for
    /// 0 ≤ φ′ ≤ π).
    pub rotation: f64,
    /// ε_n = ṙ′ / (v √(1−e²)), the normal restitution along the final normal (Eq. 2).
    pub eps_n: f64,
    /// ε_n^HS, the normal restitution along the initial normal (Eq. 1, 11).
    pub eps_n_hs: f64,
    /// r′/l at the end of contact (< 1 for damped laws).
    pub separation: f64,
    /// Relative translational kinetic energy after / before, |g′|²/v².
    pub energy_ratio: f64,
    /// φ*: angle from n0 to the inter-centre vector when its length is back
    /// to l after the contact (includes φ′), positive towards t0.
    pub release_rotation: f64,
    /// τ*: time from first contact to that moment (τ plus the free flight) (s).
    pub release_time: f64,
    /// Outgoing relative velocity g′ · n0 / v.
    pub out_normal: f64,
    /// Outgoing relative velocity g′ · t0 / v (incoming: (−√(1−e²), e)).
    pub out_tangential: f64,
    /// Final spin of sphere 1, ω1 · ê_L (rad/s); 0 for smooth spheres.
    pub spin1: f64,
    /// Final spin of sphere 2, ω2 · ê_L (rad/s); 0 for smooth spheres.
    pub spin2: f64,
    /// Energy left in the tangential spring at the end of contact, F_t²/(2 k_t),
    /// over the incoming relative energy m_eff v²/2; it is lost.
    pub spring_energy_fraction: f64,
    /// Accepted integration steps.
    pub steps: u64,
    /// Rejected integration steps.
    pub rejected_steps: u64,
    /// Right-hand-side evaluations, events included.
    pub rhs_evaluations: u64,
    /// Stick/slip (or spring/cap) switches of the friction law.
    pub friction_switches: u64,
}

/// The end-of-contact state in plain numbers.
#[derive(Clone, Copy, Debug)]
pub struct EndState {
    /// τ (s), r′ (m), ṙ′ (m/s), φ′ (rad), φ̇′ (rad/s).
    pub time: f64,
    pub r: f64,
    pub r_dot: f64,
    pub phi: f64,
    pub phi_dot: f64,
}

/// Force-free flight from the end state until |r| = l (straight line).
/// Returns (flight time s, rotation during the flight rad).
pub fn free_flight(end: &EndState, l: f64) -> (f64, f64) {
    let gap = (l - end.r) * (l + end.r);
    if gap <= 0.0 {
        return (0.0, 0.0);
    }
    let radial = end.r * end.r_dot;
    let tangential = end.r * end.phi_dot;
    let speed2 = end.r_dot * end.r_dot + tangential * tangential;
    // |r′ + g s|² = l²: s = gap / (r′ṙ′ + √((r′ṙ′)² + g² gap)), the stable root.
    let s = gap / (radial + (radial * radial + speed2 * gap).sqrt());
    let turn = (tangential * s).atan2(end.r + end.r_dot * s);
    (s, turn)
}
