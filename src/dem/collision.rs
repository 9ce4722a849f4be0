//! One binary collision through LAMMPS, to check the export on one pair
//! against the contact solver: two equal smooth spheres in a large
//! non-periodic box, touching at t = 0 along n0 = x̂ with relative
//! velocity g = v(−√(1−e²), e, 0), integrated with the export's settings
//! (`pair_style granular`, `limit_damping`, `nve/sphere`) until well after
//! they separate. ε_n^HS (seed Eq. 1) = −(g′·n0)/(g·n0).

use std::fmt::Write as _;
use std::path::Path;

use super::DemSettings;
use crate::contact::{NormalLaw, Pair};
use crate::{Error, Result};

/// A LAMMPS binary collision's outcome.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DemCollision {
    /// ε_n^HS = −(g′·n0)/(g·n0) (Eq. 1), g′ after separation.
    pub eps_n_hs: f64,
    /// g′·t0 / v, t0 = ŷ (1: smooth spheres keep the tangential velocity).
    pub out_tangential: f64,
    /// the largest spin after the collision, rad/s (0 for smooth spheres).
    pub spin: f64,
    /// steps run.
    pub steps: u64,
}

/// The `pair_coeff` model words of `law` for equal spheres of `pair`
/// (as the export writes them).
pub fn pair_coeff(law: &NormalLaw, pair: &Pair) -> String {
    match *law {
        NormalLaw::LinearDashpot { stiffness, damping } => format!(
            "hooke {stiffness:e} {damping:e} tangential linear_nohistory 0 0 damping velocity limit_damping"
        ),
        NormalLaw::Viscoelastic {
            young,
            poisson,
            dissipation,
        } => format!(
            "hertz/material {young:e} {:e} {poisson:e} tangential linear_nohistory 0 0 damping viscoelastic limit_damping",
            super::export::viscoelastic_eta(young, poisson, dissipation, pair.m_eff)
        ),
    }
}

/// What one binary collision is run with.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CollisionSetup {
    /// impact speed v = |g|, m/s.
    pub speed: f64,
    /// e = d/l in [0, 1).
    pub eccentricity: f64,
    /// s.
    pub timestep: f64,
    /// simulated time from first contact, s (several contact times: the
    /// spheres must have separated).
    pub duration: f64,
}

/// Run one collision of `setup` in folder `dir` (created). Equal spheres
/// only.
pub fn binary_collision(
    settings: &DemSettings,
    pair: &Pair,
    law: &NormalLaw,
    setup: &CollisionSetup,
    dir: &Path,
) -> Result<DemCollision> {
    let CollisionSetup {
        speed,
        eccentricity,
        timestep,
        duration,
    } = *setup;
    if pair.radius1 != pair.radius2 || pair.density1 != pair.density2 {
        return Err(Error::input(
            "the LAMMPS binary collision takes equal spheres",
        ));
    }
    if !(speed > 0.0 && speed.is_finite() && (0.0..1.0).contains(&eccentricity)) {
        return Err(Error::input(format!(
            "speed {speed} m/s (allowed > 0), eccentricity {eccentricity} (allowed [0, 1))"
        )));
    }
    std::fs::create_dir_all(dir).map_err(|e| Error::internal(format!("{}: {e}", dir.display())))?;
    let l = pair.l;
    let sigma = 2.0 * pair.radius1;
    let g = [
        -speed * (1.0 - eccentricity * eccentricity).sqrt(),
        speed * eccentricity,
    ];
    let steps = (duration / timestep).ceil() as u64;
    let half = 2.0 * l + speed * duration;
    let mut data = format!(
        "two spheres of edgas's binary collision\n\n2 atoms\n1 atom types\n\n{lo:e} {half:e} xlo xhi\n{lo:e} {half:e} ylo yhi\n{lo:e} {half:e} zlo zhi\n\nAtoms # sphere\n\n",
        lo = -half
    );
    let _ = writeln!(data, "1 1 {sigma:e} {:e} {:e} 0 0", pair.density1, -l / 2.0);
    let _ = writeln!(data, "2 1 {sigma:e} {:e} {:e} 0 0", pair.density1, l / 2.0);
    let _ = writeln!(data, "\nVelocities\n");
    let _ = writeln!(data, "1 {:e} {:e} 0 0 0 0", -g[0] / 2.0, -g[1] / 2.0);
    let _ = writeln!(data, "2 {:e} {:e} 0 0 0 0", g[0] / 2.0, g[1] / 2.0);
    let script = format!(
        "# one binary collision, edgas {version}\n\
         units si\natom_style sphere\ndimension 3\nboundary f f f\ncomm_modify vel yes\n\
         read_data data.lammps\npair_style granular\npair_coeff * * {coeff}\n\
         neighbor {skin:e} bin\nneigh_modify delay 0 every 1 check yes\n\
         fix integrate all nve/sphere\ntimestep {timestep:e}\nthermo {steps}\nrun {steps}\n\
         write_dump all custom final.dump id vx vy vz omegax omegay omegaz modify format float %.17g\n",
        version = env!("CARGO_PKG_VERSION"),
        coeff = pair_coeff(law, pair),
        skin = 0.1 * sigma,
    );
    crate::observe::write_atomically(&dir.join("data.lammps"), data.as_bytes())?;
    crate::observe::write_atomically(&dir.join("in.lammps"), script.as_bytes())?;
    super::lammps::run(settings, dir, "in.lammps", &[], &mut |_| {})?;
    let path = dir.join("final.dump");
    let text = std::fs::read_to_string(&path)
        .map_err(|e| Error::internal(format!("{}: {e}", path.display())))?;
    let mut v = [[0.0f64; 6]; 2];
    let mut found = [false; 2];
    let atoms = text
        .lines()
        .skip_while(|l| !l.starts_with("ITEM: ATOMS"))
        .skip(1);
    for line in atoms {
        let x: Vec<f64> = line
            .split_whitespace()
            .map(|w| w.parse::<f64>())
            .collect::<std::result::Result<_, _>>()
            .map_err(|e| Error::internal(format!("{}: {line}: {e}", path.display())))?;
        if x.len() != 7 || !(x[0] == 1.0 || x[0] == 2.0) {
            return Err(Error::internal(format!(
                "{}: bad row {line}",
                path.display()
            )));
        }
        let i = x[0] as usize - 1;
        v[i].copy_from_slice(&x[1..7]);
        found[i] = true;
    }
    if found != [true, true] {
        return Err(Error::internal(format!(
            "{}: missing atoms",
            path.display()
        )));
    }
    let out = [v[1][0] - v[0][0], v[1][1] - v[0][1]];
    let spin = v
        .iter()
        .flat_map(|a| a[3..6].iter())
        .fold(0.0f64, |m, w| m.max(w.abs()));
    Ok(DemCollision {
        eps_n_hs: -out[0] / g[0],
        out_tangential: out[1] / speed,
        spin,
        steps,
    })
}
