//! `edgas export lammps`: the LAMMPS input script (`in.lammps`) and data
//! file (`data.lammps`) of a scenario's gas. `lmp -in in.lammps` run in
//! the folder needs nothing else.
//!
//! Settings and why (docs/dem.md):
//! - `units si`, `atom_style sphere`, periodic cube [0, L)³, the engine's
//!   initial positions and velocities for the scenario's seed, no spin;
//! - `pair_style granular` with the scenario's normal law:
//!   linear dashpot (seed Eq. 21) `hooke k γ damping velocity`;
//!   viscoelastic Hertz (Eq. 24–25) `hertz/material Y η ν damping
//!   viscoelastic` with η = A·Y/((1 − ν²)·m_eff), m_eff = m/2, so that
//!   LAMMPS's damping η·m_eff·√(R_eff ξ)·ξ̇ equals (3/2)·A·ρ_el·√ξ·ξ̇;
//! - `tangential linear_nohistory 0 0`: no tangential force, no torque
//!   (smooth spheres);
//! - `limit_damping`: the normal force is clamped at 0, so the contact
//!   ends at F_n = 0 (Eq. 8) and not at ξ = 0;
//! - `fix nve/sphere` (velocity Verlet), timestep τ_c/`steps_per_contact`,
//!   τ_c the solver's central contact time at the thermal normal speed
//!   2√(T0/m);
//! - output: the kinetic energy every sample (`ke.dat`), and every step
//!   the pairs in contact with their distance (`contacts.dump`), from
//!   which edgas counts contact onsets and the elastic energy;
//! - the run in chunks of one sample interval (a `label`/`next`/`jump`
//!   loop), at most the planned upper bound; with `-var handshake 1`
//!   (what `method = "dem"` passes) LAMMPS reads `control.fifo` after
//!   each chunk, where edgas, which counts the onsets, answers whether the
//!   requested C is reached, and the loop ends there. Run by hand
//!   (`lmp -in in.lammps`) the loop runs to the bound.

use std::fmt::Write as _;
use std::path::Path;

use glam::DVec3;

use crate::contact::{NormalLaw, SolverOptions, solve};
use crate::scenario::{RunLength, Scenario};
use crate::study::theory::{central_contact_time, enskog_frequency};
use crate::{Error, Result};

/// The input script's name in the export folder.
pub const INPUT_NAME: &str = "in.lammps";
/// The data file's name in the export folder.
pub const DATA_NAME: &str = "data.lammps";
/// The kinetic-energy file LAMMPS writes (step, Σ m v²/2 in J).
pub const KE_NAME: &str = "ke.dat";
/// The default contact dump (the script's `contacts` variable).
pub const CONTACTS_NAME: &str = "contacts.dump";
/// The FIFO the script reads after each chunk under `-var handshake 1`:
/// edgas writes `variable done equal 1` there once the counted C has
/// reached the requested C (else `variable done equal 0`).
pub const CONTROL_NAME: &str = "control.fifo";
/// DEM counts at least this fraction of Enskog's collisions at φ ≤ 0.2
/// (measured: 0.93, 0.88, 0.80 at φ = 0.05, 0.1, 0.2): the run length is
/// planned with it.
pub const DEM_FREQUENCY_FLOOR: f64 = 0.8;
/// Extra run time on top of the planned one.
pub const RUN_MARGIN: f64 = 1.1;
/// Neighbor skin over σ.
pub const SKIN: f64 = 0.1;

/// How long LAMMPS runs and how often it samples.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DemPlan {
    /// central contact time at 2√(T0/m), s.
    pub contact_time: f64,
    /// τ_c / steps_per_contact, s.
    pub timestep: f64,
    /// steps of the run at most (the upper bound: a run to C stops at the
    /// first chunk's end where the counted C reaches the target).
    pub steps: u64,
    /// a sample (kinetic energy, elastic energy, collisions) every this
    /// many steps; also the chunk the run is made of (steps is a multiple).
    pub sample_every: u64,
    /// the requested C, if the run length is given that way.
    pub target_collisions_per_particle: Option<f64>,
    /// the time at which Enskog's frequency and the central ε reach the
    /// requested C (or the requested time), s.
    pub planned_time: f64,
}

/// The normal law's `pair_coeff` arguments and a comment on each.
fn normal_model(scenario: &Scenario) -> Result<(String, String)> {
    let model = scenario
        .material
        .as_ref()
        .ok_or_else(|| Error::input(format!("{}: DEM needs [material]", scenario.file)))?;
    Ok(match model.law {
        NormalLaw::LinearDashpot { stiffness, damping } => (
            format!(
                "hooke {stiffness:e} {damping:e} tangential linear_nohistory 0 0 damping velocity limit_damping"
            ),
            format!(
                "seed Eq. 21: F_n = k xi - gamma rdot, k = {stiffness:e} N/m, gamma = {damping:e} kg/s"
            ),
        ),
        NormalLaw::Viscoelastic {
            young,
            poisson,
            dissipation,
        } => {
            let eta = viscoelastic_eta(young, poisson, dissipation, model.pair.m_eff);
            (
                format!(
                    "hertz/material {young:e} {eta:e} {poisson:e} tangential linear_nohistory 0 0 damping viscoelastic limit_damping"
                ),
                format!(
                    "seed Eq. 24-25: Y = {young:e} Pa, nu = {poisson:e}, A = {dissipation:e} s as eta = A Y/((1-nu^2) m_eff) = {eta:e} 1/(s m)"
                ),
            )
        }
    })
}

/// LAMMPS's `damping viscoelastic` η_n0 (1/(s·m)) for the seed's A (s):
/// η = A·Y/((1 − ν²)·m_eff). LAMMPS's damping force η·m_eff·a·ξ̇ with
/// contact radius a = √(R_eff ξ) is then (3/2)·A·ρ_el·√ξ·ξ̇ with
/// ρ_el = 2Y√R_eff/(3(1 − ν²)) (Eq. 25).
pub fn viscoelastic_eta(young: f64, poisson: f64, dissipation: f64, m_eff: f64) -> f64 {
    dissipation * young / ((1.0 - poisson * poisson) * m_eff)
}

/// Elastic energy (J) of a pair at overlap ξ (m): k ξ²/2 (Eq. 21) or
/// (2/5) ρ_el ξ^{5/2} (Eq. 24–25); 0 for ξ ≤ 0.
pub fn elastic_energy(law: &NormalLaw, r_eff: f64, overlap: f64) -> f64 {
    if overlap <= 0.0 {
        return 0.0;
    }
    match *law {
        NormalLaw::LinearDashpot { stiffness, .. } => 0.5 * stiffness * overlap * overlap,
        NormalLaw::Viscoelastic { young, poisson, .. } => {
            0.4 * crate::contact::hertz_constant(young, poisson, r_eff) * overlap.powf(2.5)
        }
    }
}

/// The run plan of a scenario: timestep from the central contact time,
/// length to the requested time, or to the requested C planned with
/// Enskog's frequency × [`DEM_FREQUENCY_FLOOR`] and the central ε
/// (T/T0 = e^{−ζC}, ζ = (1 − ε²)/3), times [`RUN_MARGIN`]; about
/// `scenario.samples` samples up to the planned time.
pub fn plan(scenario: &Scenario) -> Result<DemPlan> {
    let steps_per_contact = scenario.dem.steps_per_contact;
    super::check_supported(scenario)?;
    let model = scenario.material.as_ref().expect("checked above");
    let t0 = scenario.initial_temperature();
    let contact_time = central_contact_time(scenario, t0)?
        .ok_or_else(|| Error::internal("no contact time with a material"))?;
    let timestep = contact_time / steps_per_contact as f64;
    let nu0 = enskog_frequency(scenario, t0);
    let (planned_time, run_time, target) = match scenario.length {
        RunLength::Time(t) => (t, t, None),
        RunLength::CollisionsPerParticle(c) => {
            let v = 2.0 * (t0 / scenario.mass()).sqrt();
            let eps = solve(
                &model.pair,
                &model.law,
                None,
                v,
                0.0,
                &SolverOptions::default(),
            )
            .map(|o| o.eps_n_hs)
            .map_err(|e| Error::internal(format!("central collision at {v} m/s: {e}")))?;
            let zeta = (1.0 - eps * eps) / 3.0;
            let at = |nu: f64| {
                if zeta > 1e-12 {
                    2.0 * ((zeta * c / 2.0).exp() - 1.0) / (zeta * nu)
                } else {
                    c / nu
                }
            };
            (at(nu0), RUN_MARGIN * at(nu0 * DEM_FREQUENCY_FLOOR), Some(c))
        }
    };
    if !(planned_time.is_finite() && planned_time > 0.0) {
        return Err(Error::input(format!(
            "{}: run: the DEM run length {planned_time} s is not positive and finite",
            scenario.file
        )));
    }
    let planned_steps = (planned_time / timestep).ceil().max(1.0);
    let sample_every =
        ((planned_steps / (scenario.samples.max(2) - 1) as f64).floor() as u64).max(1);
    let steps = ((run_time / timestep).ceil() as u64).div_ceil(sample_every) * sample_every;
    const MAX_STEPS: u64 = 2_000_000_000;
    if steps > MAX_STEPS {
        return Err(Error::input(format!(
            "{}: run: the DEM run would take {steps} steps of {timestep:e} s (allowed ≤ {MAX_STEPS}): shorten the run or lower dem.steps_per_contact",
            scenario.file
        )));
    }
    Ok(DemPlan {
        contact_time,
        timestep,
        steps,
        sample_every,
        target_collisions_per_particle: target,
        planned_time,
    })
}

/// The input script; `data` is the data file's name as the script reads
/// it. Every line has a comment saying what it reproduces.
pub fn input_script(scenario: &Scenario, plan: &DemPlan) -> Result<String> {
    let (coeff, law) = normal_model(scenario)?;
    let sigma = scenario.diameter();
    let mut s = String::new();
    let mut line = |text: &str, comment: &str| {
        if comment.is_empty() {
            let _ = writeln!(s, "{text}");
        } else {
            let _ = writeln!(s, "{text:<40} # {comment}");
        }
    };
    line(
        &format!(
            "# LAMMPS input written by edgas {} from {}",
            env!("CARGO_PKG_VERSION"),
            scenario.file
        ),
        "",
    );
    line(
        &format!(
            "# N = {}, L = {:e} m, phi = {}, R = {:e} m, rho = {:e} kg/m^3, seed {}",
            scenario.particles,
            scenario.box_edge,
            scenario.packing_fraction,
            scenario.radius,
            scenario.density,
            scenario.seed
        ),
        "",
    );
    line(
        "# run inside this folder: lmp -in in.lammps (docs/dem.md)",
        "",
    );
    line("units si", "SI units, as the scenario");
    line("atom_style sphere", "spheres with radius, density and spin");
    line("dimension 3", "");
    line("boundary p p p", "periodic cube, as the engine");
    line(
        "comm_modify vel yes",
        "ghost atoms carry velocities (the dashpot needs them)",
    );
    line(
        &format!("read_data {DATA_NAME}"),
        "box, the engine's positions and velocities for the seed, no spin",
    );
    line("pair_style granular", "soft-sphere contact forces");
    line(
        &format!("pair_coeff * * {coeff}"),
        &format!(
            "{law}; no tangential force or torque (smooth spheres); limit_damping: the contact ends at F_n = 0 (Eq. 8), not at xi = 0"
        ),
    );
    line(
        &format!("neighbor {:e} bin", SKIN * sigma),
        "neighbor skin 0.1 sigma",
    );
    line(
        "neigh_modify delay 0 every 1 check yes",
        "rebuild whenever an atom moved half the skin",
    );
    line(
        "fix integrate all nve/sphere",
        "velocity Verlet for translation and rotation",
    );
    line(
        &format!("timestep {:e}", plan.timestep),
        &format!(
            "tau_c/{}, tau_c = {:e} s: the contact solver's central contact time at 2 sqrt(T0/m)",
            (plan.contact_time / plan.timestep).round(),
            plan.contact_time
        ),
    );
    line(
        "compute ke all ke",
        "translational kinetic energy sum m v^2/2, J",
    );
    line(
        "compute pairs all property/local patom1 patom2 cutoff radius",
        "pairs in contact (distance < R_i + R_j)",
    );
    line(
        "compute dist all pair/local dist cutoff radius",
        "their distance, m: overlap and elastic energy",
    );
    line(
        &format!("variable contacts index {CONTACTS_NAME}"),
        "contact file (edgas sets it with -var contacts)",
    );
    line(
        &format!(
            "fix ke all ave/time {every} 1 {every} c_ke file {KE_NAME} format \" %.17g\"",
            every = plan.sample_every
        ),
        "kinetic energy every sample, all digits",
    );
    line(
        "dump contacts all local 1 ${contacts} c_pairs[1] c_pairs[2] c_dist",
        "every step: contact onsets are counted (a pair in contact at step n and not at n - 1)",
    );
    line(
        "dump_modify contacts format line \"%.0f %.0f %.17g\"",
        "all digits of the distance",
    );
    line(&format!("thermo {}", plan.sample_every), "progress");
    line("thermo_style custom step time c_ke cpuremain", "");
    let chunks = plan.steps / plan.sample_every;
    let length = match plan.target_collisions_per_particle {
        Some(c) => format!(
            "at most to t = {:e} s: C = {c} is planned at {:e} s (Enskog, central epsilon), x {} / {DEM_FREQUENCY_FLOOR} (DEM collides 0.8-1 x Enskog)",
            plan.steps as f64 * plan.timestep,
            plan.planned_time,
            RUN_MARGIN
        ),
        None => format!(
            "to t = {:e} s as requested",
            plan.steps as f64 * plan.timestep
        ),
    };
    line(
        "variable handshake index 0",
        &format!(
            "1 (edgas: -var handshake 1): after each chunk read {CONTROL_NAME}, where edgas, counting the onsets, says whether C is reached"
        ),
    );
    line(
        "variable done equal 0",
        &format!("set to 1 through {CONTROL_NAME} once the counted C reaches the requested C"),
    );
    line(
        &format!("variable chunk loop {chunks}"),
        &format!("{chunks} chunks of {} steps, {length}", plan.sample_every),
    );
    line("label chunk", "one chunk = one sample interval");
    line(
        &format!("run {} pre no post no", plan.sample_every),
        "continue the same run (no setup between chunks: the same trajectory as one run)",
    );
    line(
        &format!("if \"${{handshake}} == 1\" then \"include {CONTROL_NAME}\""),
        "edgas answers: variable done equal 0 or 1",
    );
    line(
        "if \"${done} == 1\" then \"jump SELF end\"",
        "the counted C has reached the requested C: stop here",
    );
    line(
        "next chunk",
        "the last chunk ends the loop (the next jump is skipped)",
    );
    line("jump SELF chunk", "the next chunk");
    line("label end", "end of the run");
    Ok(s)
}

/// The data file: box [0, L)³, one atom type, each atom's diameter σ,
/// density, position, velocity and zero spin (all digits).
pub fn data_file(scenario: &Scenario, positions: &[DVec3], velocities: &[DVec3]) -> String {
    let l = scenario.box_edge;
    let mut s = format!(
        "LAMMPS data file written by edgas {} from {} (seed {})\n\n{} atoms\n1 atom types\n\n0 {l:e} xlo xhi\n0 {l:e} ylo yhi\n0 {l:e} zlo zhi\n\nAtoms # sphere\n\n",
        env!("CARGO_PKG_VERSION"),
        scenario.file,
        scenario.seed,
        positions.len()
    );
    let sigma = scenario.diameter();
    for (i, p) in positions.iter().enumerate() {
        let p = wrap(*p, l);
        let _ = writeln!(
            s,
            "{} 1 {sigma:e} {:e} {:e} {:e} {:e}",
            i + 1,
            scenario.density,
            p.x,
            p.y,
            p.z
        );
    }
    s.push_str("\nVelocities\n\n");
    for (i, v) in velocities.iter().enumerate() {
        let _ = writeln!(s, "{} {:e} {:e} {:e} 0 0 0", i + 1, v.x, v.y, v.z);
    }
    s
}

/// A position wrapped into [0, L)³.
fn wrap(p: DVec3, l: f64) -> DVec3 {
    let w = |x: f64| {
        let y = x.rem_euclid(l);
        if y >= l { 0.0 } else { y }
    };
    DVec3::new(w(p.x), w(p.y), w(p.z))
}

/// Write `dir/in.lammps` and `dir/data.lammps` for the scenario's gas and
/// return the plan. Refuses (bad input) what DEM cannot do the same way
/// ([`super::unsupported`]).
pub fn write(scenario: &Scenario, dir: &Path) -> Result<DemPlan> {
    let plan = plan(scenario)?;
    let script = input_script(scenario, &plan)?;
    let (positions, velocities) = crate::run::engine::initial_state(scenario)?;
    let data = data_file(scenario, &positions, &velocities);
    std::fs::create_dir_all(dir)
        .map_err(|e| Error::input(format!("{}: cannot create the folder: {e}", dir.display())))?;
    crate::observe::write_atomically(&dir.join(INPUT_NAME), script.as_bytes())?;
    crate::observe::write_atomically(&dir.join(DATA_NAME), data.as_bytes())?;
    Ok(plan)
}
