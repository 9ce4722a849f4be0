//! `edgas collide` and `edgas sweep`: parse, call the contact solver, print
//! and write. No physics here beyond choosing which closed form to compare.

use super::model_args::{Model, ModelArgs, ModelName, SolverArgs};
use edgas::contact::{Outcome, eps_hs_zero_crossing, hertz_constant, solve};
use edgas::observe::write_atomically;
use edgas::report::restitution_plot::{RestitutionCurve, restitution_svg};
use edgas::theory::collision::{rotation_estimate_dashpot, rotation_estimate_hertz, zero_crossing};
use edgas::{Error, Result};
use rayon::prelude::*;
use std::path::{Path, PathBuf};

/// `edgas collide`: one collision.
#[derive(clap::Args)]
pub struct CollideArgs {
    #[command(flatten)]
    pub model: ModelArgs,
    #[command(flatten)]
    pub solver: SolverArgs,
    /// Impact speed v = |g| (m/s), > 0.
    #[arg(long, allow_hyphen_values = true)]
    pub speed: Option<f64>,
    /// Eccentricity e = d/l, in [0, 1).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub eccentricity: f64,
    /// Print one JSON object instead of a readable summary.
    #[arg(long)]
    pub json: bool,
}

/// `edgas sweep`: many collisions over eccentricity and speed.
#[derive(clap::Args)]
pub struct SweepArgs {
    #[command(flatten)]
    pub model: ModelArgs,
    #[command(flatten)]
    pub solver: SolverArgs,
    /// Eccentricity grid `start:end:count`, 0 <= start < end < 1, count >= 2.
    #[arg(long, default_value = "0:0.999:200", allow_hyphen_values = true)]
    pub eccentricities: String,
    /// Impact speeds (m/s), comma separated, each > 0.
    #[arg(long, default_value = "10", allow_hyphen_values = true)]
    pub speeds: String,
    /// CSV output, one row per collision.
    #[arg(short = 'o', long)]
    pub output: Option<PathBuf>,
    /// SVG plot of ε_n^HS(e) and ε_n(e) with the zero crossings.
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Print only a JSON summary.
    #[arg(long)]
    pub json: bool,
}

#[derive(serde::Serialize)]
struct CollisionRecord<'a> {
    model: &'a str,
    friction_cap: Option<edgas::contact::FrictionCap>,
    speed: f64,
    eccentricity: f64,
    #[serde(flatten)]
    outcome: Outcome,
}

fn model_name(model: &Model) -> &'static str {
    match model.model {
        ModelName::LinearDashpot => "linear-dashpot",
        ModelName::Viscoelastic => "viscoelastic",
    }
}

pub fn collide(args: CollideArgs) -> Result<()> {
    let model = args.model.build()?;
    let options = args.solver.build()?;
    let speed = args
        .speed
        .ok_or_else(|| Error::input("missing --speed (allowed: finite, > 0 m/s)"))?;
    check_speed(speed)?;
    check_eccentricity(args.eccentricity)?;
    let out = solve(
        &model.pair,
        &model.law,
        model.friction.as_ref(),
        speed,
        args.eccentricity,
        &options,
    )?;
    if args.json {
        let record = CollisionRecord {
            model: model_name(&model),
            friction_cap: model.friction.map(|f| f.cap),
            speed,
            eccentricity: args.eccentricity,
            outcome: out,
        };
        let text =
            serde_json::to_string(&record).map_err(|e| Error::internal(format!("JSON: {e}")))?;
        println!("{text}");
    } else {
        println!(
            "collision ({}, v = {speed} m/s, e = {})",
            model_name(&model),
            args.eccentricity
        );
        println!("  contact time τ        {:.10e} s", out.contact_time);
        println!("  rotation φ′           {:.10e} rad", out.rotation);
        println!("  ε_n (Eq. 2)           {:.10}", out.eps_n);
        println!("  ε_n^HS (Eq. 1)        {:.10}", out.eps_n_hs);
        println!("  r′/l                  {:.12}", out.separation);
        println!("  energy after/before   {:.10}", out.energy_ratio);
        println!("  release rotation φ*   {:.10e} rad", out.release_rotation);
        println!("  release time τ*       {:.10e} s", out.release_time);
        if let Some(f) = model.friction {
            println!(
                "  spins ω·ê_L           {:.6e}, {:.6e} rad/s ({:?} cap)",
                out.spin1, out.spin2, f.cap
            );
            println!(
                "  lost in the spring    {:.6e} of the energy",
                out.spring_energy_fraction
            );
            println!("  friction switches     {}", out.friction_switches);
        }
        println!(
            "  work                  {} steps, {} rhs evaluations",
            out.steps, out.rhs_evaluations
        );
    }
    Ok(())
}

fn check_speed(speed: f64) -> Result<()> {
    if speed.is_finite() && speed > 0.0 {
        Ok(())
    } else {
        Err(Error::input(format!(
            "--speed {speed} is out of range (allowed: finite, > 0 m/s)"
        )))
    }
}

fn check_eccentricity(e: f64) -> Result<()> {
    if e.is_finite() && (0.0..1.0).contains(&e) {
        Ok(())
    } else {
        Err(Error::input(format!(
            "--eccentricity {e} is out of range (allowed: 0 <= e < 1)"
        )))
    }
}

/// Parse `start:end:count` into `count` evenly spaced eccentricities.
fn parse_grid(spec: &str) -> Result<Vec<f64>> {
    let bad = || {
        Error::input(format!(
            "--eccentricities '{spec}' is malformed (allowed: start:end:count with 0 <= start < end < 1, 2 <= count <= 1000000)"
        ))
    };
    let parts: Vec<&str> = spec.split(':').collect();
    if parts.len() != 3 {
        return Err(bad());
    }
    let start: f64 = parts[0].trim().parse().map_err(|_| bad())?;
    let end: f64 = parts[1].trim().parse().map_err(|_| bad())?;
    let count: usize = parts[2].trim().parse().map_err(|_| bad())?;
    if !(start.is_finite()
        && end.is_finite()
        && 0.0 <= start
        && start < end
        && end < 1.0
        && (2..=1_000_000).contains(&count))
    {
        return Err(bad());
    }
    Ok((0..count)
        .map(|i| start + (end - start) * i as f64 / (count - 1) as f64)
        .collect())
}

fn parse_speeds(spec: &str) -> Result<Vec<f64>> {
    let mut speeds = Vec::new();
    for part in spec.split(',') {
        let v: f64 = part.trim().parse().map_err(|_| {
            Error::input(format!("--speeds '{spec}': '{part}' is not a number (allowed: comma-separated speeds > 0 m/s)"))
        })?;
        if !(v.is_finite() && v > 0.0) {
            return Err(Error::input(format!(
                "--speeds: {v} is out of range (allowed: finite, > 0 m/s)"
            )));
        }
        speeds.push(v);
    }
    Ok(speeds)
}

/// The output's folder must exist before any work starts.
fn check_output_path(flag: &str, path: &Path) -> Result<()> {
    let parent = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    if !parent.is_dir() {
        return Err(Error::input(format!(
            "{flag} {}: folder {} does not exist",
            path.display(),
            parent.display()
        )));
    }
    if path.is_dir() {
        return Err(Error::input(format!(
            "{flag} {}: is a folder, not a file",
            path.display()
        )));
    }
    Ok(())
}

/// The zero crossing of ε_n^HS at one speed: bracketed on the grid, refined
/// by the Illinois method on e with the solver.
#[derive(serde::Serialize, Clone, Copy)]
struct Crossing {
    speed: f64,
    /// Eccentricity where ε_n^HS = 0 (refined), if the grid brackets one.
    eccentricity: Option<f64>,
    /// The seed's estimate, Eq. 20 with Eq. 23 (dashpot) or Eq. 27 (Hertz,
    /// bracket corrected); exact only for elastic small deformations.
    eq20_estimate: Option<f64>,
}

fn eq20_estimate(model: &Model, speed: f64) -> Option<f64> {
    let (pair, l) = (model.pair, model.pair.l);
    match model.law {
        edgas::contact::NormalLaw::LinearDashpot { stiffness, .. } => {
            zero_crossing(|e| rotation_estimate_dashpot(e, speed, l, pair.m_eff, stiffness))
        }
        edgas::contact::NormalLaw::Viscoelastic { young, poisson, .. } => {
            let rho = hertz_constant(young, poisson, pair.r_eff);
            zero_crossing(|e| rotation_estimate_hertz(e, speed, l, pair.m_eff, rho))
        }
    }
}

pub fn sweep(args: SweepArgs) -> Result<()> {
    let model = args.model.build()?;
    let options = args.solver.build()?;
    let grid = parse_grid(&args.eccentricities)?;
    let speeds = parse_speeds(&args.speeds)?;
    if let Some(p) = &args.output {
        check_output_path("-o/--output", p)?;
    }
    if let Some(p) = &args.plot {
        check_output_path("--plot", p)?;
    }
    let jobs: Vec<(f64, f64)> = speeds
        .iter()
        .flat_map(|&v| grid.iter().map(move |&e| (v, e)))
        .collect();
    let started = std::time::Instant::now();
    let outcomes: Vec<Outcome> = jobs
        .par_iter()
        .map(|&(v, e)| {
            solve(
                &model.pair,
                &model.law,
                model.friction.as_ref(),
                v,
                e,
                &options,
            )
        })
        .collect::<Result<Vec<_>>>()?;
    let mut crossings = Vec::new();
    for (s, &speed) in speeds.iter().enumerate() {
        let rows = &outcomes[s * grid.len()..(s + 1) * grid.len()];
        let bracket =
            (1..grid.len()).find(|&i| rows[i - 1].eps_n_hs > 0.0 && rows[i].eps_n_hs <= 0.0);
        let eccentricity = match bracket {
            Some(i) => Some(eps_hs_zero_crossing(
                &model.pair,
                &model.law,
                model.friction.as_ref(),
                &options,
                speed,
                (grid[i - 1], grid[i]),
            )?),
            None => None,
        };
        crossings.push(Crossing {
            speed,
            eccentricity,
            eq20_estimate: eq20_estimate(&model, speed),
        });
    }
    let solve_seconds = started.elapsed().as_secs_f64();

    if let Some(path) = &args.output {
        write_atomically(path, csv(&jobs, &outcomes).as_bytes())?;
    }
    if let Some(path) = &args.plot {
        let curves: Vec<RestitutionCurve> = speeds
            .iter()
            .zip(outcomes.chunks(grid.len()))
            .zip(&crossings)
            .map(|((&speed, rows), c)| RestitutionCurve {
                label: format!("v = {speed} m/s"),
                eccentricity: grid.clone(),
                eps_n_hs: rows.iter().map(|o| o.eps_n_hs).collect(),
                eps_n: rows.iter().map(|o| o.eps_n).collect(),
                zero_crossing: c.eccentricity,
                estimate: c.eq20_estimate,
            })
            .collect();
        let title = format!(
            "coefficients of normal restitution ({})",
            model_name(&model)
        );
        let svg = restitution_svg(&title, &curves)?;
        write_atomically(path, svg.as_bytes())?;
    }
    let summary = serde_json::json!({
        "model": model_name(&model),
        "friction_cap": model.friction.map(|f| f.cap),
        "rows": outcomes.len(),
        "zero_crossings": crossings,
        "solve_seconds": solve_seconds,
        "threads": rayon::current_num_threads(),
        "output": args.output.as_ref().map(|p| p.display().to_string()),
        "plot": args.plot.as_ref().map(|p| p.display().to_string()),
    });
    if args.json {
        println!("{summary}");
    } else {
        println!(
            "sweep: {} collisions on {} threads in {solve_seconds:.3} s",
            outcomes.len(),
            rayon::current_num_threads()
        );
        for c in &crossings {
            let fmt = |x: Option<f64>| x.map_or("none".to_string(), |e| format!("{e:.10}"));
            println!(
                "  v = {} m/s: ε_n^HS = 0 at e = {} (Eq. 20 estimate {})",
                c.speed,
                fmt(c.eccentricity),
                fmt(c.eq20_estimate)
            );
        }
    }
    Ok(())
}

/// CSV with one row per collision; columns named like the JSON keys.
fn csv(jobs: &[(f64, f64)], outcomes: &[Outcome]) -> String {
    let mut s = String::from(
        "eccentricity,speed,contact_time,rotation,eps_n,eps_n_hs,separation,energy_ratio,\
         release_rotation,release_time,out_normal,out_tangential,spin1,spin2,\
         spring_energy_fraction,steps,rhs_evaluations\n",
    );
    for (&(v, e), o) in jobs.iter().zip(outcomes) {
        s.push_str(&format!(
            "{e},{v},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n",
            o.contact_time,
            o.rotation,
            o.eps_n,
            o.eps_n_hs,
            o.separation,
            o.energy_ratio,
            o.release_rotation,
            o.release_time,
            o.out_normal,
            o.out_tangential,
            o.spin1,
            o.spin2,
            o.spring_energy_fraction,
            o.steps,
            o.rhs_evaluations
        ));
    }
    s
}
