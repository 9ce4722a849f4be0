//! `edgas table {build, check, show, lookup, plot}`: the collision-rule
//! table on the command line. Parse, call `edgas::rule`, print. No physics.

use super::model_args::{ModelArgs, SolverArgs};
use edgas::report::restitution_plot::{RestitutionCurve, restitution_svg};
use edgas::rule::{BuildOptions, Diagnostics, check, file};
use edgas::scenario::material_section::from_scenario_file;
use edgas::{Error, Result};
use std::path::{Path, PathBuf};

/// `edgas table`: build, check and inspect collision-rule tables.
#[derive(clap::Args)]
pub struct TableArgs {
    #[command(subcommand)]
    pub command: TableCommand,
}

// Parsed once per process: the size difference of the variants costs nothing.
#[allow(clippy::large_enum_variant)]
#[derive(clap::Subcommand)]
pub enum TableCommand {
    /// Build a table for a force law and pair of smooth spheres.
    Build(BuildArgs),
    /// Compare a table with fresh solver runs at random off-grid points.
    Check(CheckArgs),
    /// Print a table's provenance and ranges.
    Show(ShowArgs),
    /// Look up one collision (or dump a slice over e with --csv).
    Lookup(LookupArgs),
    /// Plot ε_n^HS(e) from the table at a few speeds (SVG).
    Plot(PlotArgs),
}

#[derive(clap::Args)]
pub struct BuildArgs {
    #[command(flatten)]
    pub model: ModelArgs,
    #[command(flatten)]
    pub solver: SolverArgs,
    /// Take the model from the [material] and [species] sections of this
    /// scenario file instead of the model flags.
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// Speed range VMIN:VMAX (m/s), 0 < VMIN < VMAX.
    #[arg(long)]
    pub speeds: String,
    /// Target max |g*_table − g*_solver|/v, in [1e-12, 1e-2]; the grid is
    /// refined until the off-grid check meets it.
    #[arg(long, default_value_t = 1e-8, allow_hyphen_values = true)]
    pub max_error: f64,
    /// Fixed resolution NE:NV (intervals per binade of the eccentricity and
    /// speed axes) instead of refining to --max-error.
    #[arg(long)]
    pub resolution: Option<String>,
    /// Stencil width: 4 (cubic) or 6 (quintic).
    #[arg(long, default_value_t = 6)]
    pub order: usize,
    /// Output table file (JSON).
    #[arg(short = 'o', long)]
    pub output: PathBuf,
    /// Print a JSON summary instead of a readable one.
    #[arg(long)]
    pub json: bool,
}

#[derive(clap::Args)]
pub struct CheckArgs {
    /// Table file.
    pub file: PathBuf,
    /// Random off-grid points, 1 to 10^7.
    #[arg(long, default_value_t = 10_000)]
    pub samples: usize,
    /// Seed of the random points.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

#[derive(clap::Args)]
pub struct ShowArgs {
    /// Table file.
    pub file: PathBuf,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

#[derive(clap::Args)]
pub struct LookupArgs {
    /// Table file.
    pub file: PathBuf,
    /// Eccentricity e in [0, 1).
    #[arg(long, allow_hyphen_values = true)]
    pub eccentricity: Option<f64>,
    /// Impact speed v (m/s), 0 < v <= VMAX of the table.
    #[arg(long, allow_hyphen_values = true)]
    pub speed: f64,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
    /// Print CSV of a slice over e ∈ [0, 1) at --speed instead.
    #[arg(long, conflicts_with_all = ["eccentricity", "json"])]
    pub csv: bool,
    /// Points of the --csv slice, 2 to 10^6.
    #[arg(long, default_value_t = 201)]
    pub points: usize,
}

#[derive(clap::Args)]
pub struct PlotArgs {
    /// Table file.
    pub file: PathBuf,
    /// Output SVG.
    #[arg(short = 'o', long)]
    pub output: PathBuf,
}

pub fn table(args: TableArgs) -> Result<()> {
    match args.command {
        TableCommand::Build(a) => build(a),
        TableCommand::Check(a) => check_table(a),
        TableCommand::Show(a) => show(a),
        TableCommand::Lookup(a) => lookup(a),
        TableCommand::Plot(a) => plot(a),
    }
}

fn parse_pair<T: std::str::FromStr>(flag: &str, spec: &str, allowed: &str) -> Result<(T, T)> {
    let bad = || {
        Error::input(format!(
            "--{flag} '{spec}' is malformed (allowed: {allowed})"
        ))
    };
    let (a, b) = spec.split_once(':').ok_or_else(bad)?;
    Ok((
        a.trim().parse().map_err(|_| bad())?,
        b.trim().parse().map_err(|_| bad())?,
    ))
}

fn any_model_flag(m: &ModelArgs) -> bool {
    m.model.is_some()
        || m.stiffness.is_some()
        || m.damping.is_some()
        || m.material.is_some()
        || m.young.is_some()
        || m.poisson.is_some()
        || m.dissipation.is_some()
        || m.radius.is_some()
        || m.radius2.is_some()
        || m.density.is_some()
        || m.density2.is_some()
}

/// The output's folder must exist before any work starts.
fn check_output(path: &Path, flag: &str) -> Result<()> {
    let parent = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    if !parent.is_dir() {
        return Err(Error::input(format!(
            "{flag} {}: folder {} does not exist",
            path.display(),
            parent.display()
        )));
    }
    Ok(())
}

fn build(args: BuildArgs) -> Result<()> {
    if args.model.friction_stiffness.is_some() || args.model.friction_coefficient.is_some() {
        return Err(Error::input(
            "friction is not supported by tables: a frictional collision depends on the spins, \
             which the (eccentricity, speed) grid does not have (spin dimensions); use `edgas collide` instead",
        ));
    }
    let (speed_min, speed_max): (f64, f64) =
        parse_pair("speeds", &args.speeds, "VMIN:VMAX in m/s, 0 < VMIN < VMAX")?;
    let solver = args.solver.build()?;
    let (pair, law, preset) = match &args.scenario {
        Some(path) => {
            if any_model_flag(&args.model) {
                return Err(Error::input(
                    "give either --scenario or the model flags (--model, --radius, ...), not both",
                ));
            }
            let resolved = from_scenario_file(path)?;
            (resolved.pair, resolved.law, resolved.preset)
        }
        None => {
            let model = args.model.build()?;
            (model.pair, model.law, args.model.material.clone())
        }
    };
    let mut options = BuildOptions::new(speed_min, speed_max);
    options.max_error = args.max_error;
    options.solver = solver;
    options.preset = preset;
    options.order = args.order;
    if let Some(spec) = &args.resolution {
        options.resolution = Some(parse_pair(
            "resolution",
            spec,
            "NE:NV, intervals per binade",
        )?);
    }
    options
        .validate()
        .map_err(|e| Error::input(format!("--{e}")))?;
    check_output(&args.output, "-o")?;

    let progress = super::progress::table_build_bar();
    let started = std::time::Instant::now();
    let table = edgas::rule::build(&pair, &law, &options, Some(&progress));
    progress(edgas::rule::build::BuildProgress::Finished);
    let table = table?;
    let seconds = started.elapsed().as_secs_f64();
    file::save(&table, &args.output)?;
    let p = &table.provenance;
    if args.json {
        let summary = serde_json::json!({
            "output": args.output.display().to_string(),
            "entries": table.entries(),
            "eccentricity_nodes": table.grid.eccentricity.count(),
            "speed_nodes": table.grid.speed.count(),
            "speed_range": table.speed_range(),
            "max_error": p.max_error,
            "rms_error": p.rms_error,
            "max_time_error": p.max_time_error,
            "check_points": p.check_points,
            "build_seconds": seconds,
        });
        println!("{summary}");
    } else {
        println!(
            "wrote {} ({} entries: {} x {}) in {seconds:.2} s; max error {:.3e}, rms {:.3e}, max tau* error {:.3e} ({} check points)",
            args.output.display(),
            table.entries(),
            table.grid.eccentricity.count(),
            table.grid.speed.count(),
            p.max_error,
            p.rms_error,
            p.max_time_error,
            p.check_points
        );
    }
    Ok(())
}

fn check_table(args: CheckArgs) -> Result<()> {
    if !(1..=10_000_000).contains(&args.samples) {
        return Err(Error::input(format!(
            "--samples {} is out of range (allowed: 1 to 10000000)",
            args.samples
        )));
    }
    let table = file::load(&args.file)?;
    let report = check::check(&table, args.samples, args.seed)?;
    if args.json {
        println!(
            "{}",
            serde_json::to_string(&report).map_err(|e| Error::internal(format!("JSON: {e}")))?
        );
    } else {
        println!(
            "check of {} against the solver ({} samples, seed {})",
            args.file.display(),
            report.samples,
            report.seed
        );
        println!(
            "  max error |dg*|/v     {:.3e} (stored: {:.3e})",
            report.max_error, report.stored_max_error
        );
        println!("  rms error             {:.3e}", report.rms_error);
        println!(
            "  max tau* error        {:.3e} (of the law's time scale)",
            report.max_time_error
        );
        println!(
            "  lookup                {:.1} ns (median, one thread)",
            report.lookup_ns
        );
        println!(
            "  solver call           {:.2} us (median, one thread)",
            report.solve_us
        );
        println!("  entries               {}", report.entries);
    }
    Ok(())
}

fn show(args: ShowArgs) -> Result<()> {
    let table = file::load(&args.file)?;
    let (vmin, vmax) = table.speed_range();
    let p = &table.provenance;
    if args.json {
        let summary = serde_json::json!({
            "provenance": p,
            "grid": table.grid,
            "entries": table.entries(),
            "speed_range": [vmin, vmax],
            "eccentricity_range": [0.0, 1.0],
        });
        println!("{summary}");
        return Ok(());
    }
    println!("table {}", args.file.display());
    println!(
        "  built by              {} {}",
        p.program, p.program_version
    );
    println!("  law                   {} {:?}", p.law.name(), p.law);
    if let Some(preset) = &p.preset {
        println!("  preset                {preset} (explicit values override it)");
    }
    println!("  species               {:?}", p.species);
    println!(
        "  speeds                {vmin} .. {vmax} m/s interpolated (asked for {} .. {})",
        p.requested_speeds[0], p.requested_speeds[1]
    );
    println!("  below                 {}", p.low_speed_limit);
    println!(
        "  limit error at VMIN   {:.3e}",
        p.low_speed_limit_error_at_vmin
    );
    println!(
        "  eccentricity          0 <= e < 1 (crossover b = {:.4e})",
        table.grid.eccentricity.base
    );
    println!(
        "  grid                  {} x {} = {} entries, order {}",
        table.grid.eccentricity.count(),
        table.grid.speed.count(),
        table.entries(),
        table.grid.order
    );
    println!("  solver tolerance      {:e}", p.solver_tolerance);
    println!(
        "  max error (measured)  {:.3e} (target {:e}), rms {:.3e}, {} points",
        p.max_error, p.target_max_error, p.rms_error, p.check_points
    );
    println!("  max tau* error        {:.3e}", p.max_time_error);
    Ok(())
}

fn lookup(args: LookupArgs) -> Result<()> {
    if !(args.speed.is_finite() && args.speed > 0.0) {
        return Err(Error::input(format!(
            "--speed {} is out of range (allowed: finite, > 0 m/s)",
            args.speed
        )));
    }
    if args.csv && !(2..=1_000_000).contains(&args.points) {
        return Err(Error::input(format!(
            "--points {} is out of range (allowed: 2 to 1000000)",
            args.points
        )));
    }
    let table = file::load(&args.file)?;
    let (_, vmax) = table.speed_range();
    if args.speed > vmax {
        return Err(Error::input(format!(
            "--speed {} is above the table's range (allowed: 0 < speed <= {vmax} m/s)",
            args.speed
        )));
    }
    if args.csv {
        let mut out = String::from(
            "eccentricity,eps_n_hs,eps_n,energy_ratio,release_rotation,release_time,normal_velocity,tangential_velocity,source\n",
        );
        for k in 0..args.points {
            let e = k as f64 / args.points as f64;
            let d = table.diagnostics(e, args.speed)?;
            out.push_str(&format!(
                "{e},{},{},{},{},{},{},{},{}\n",
                d.eps_n_hs,
                d.eps_n,
                d.energy_ratio,
                d.release_rotation,
                d.release_time,
                d.normal_velocity,
                d.tangential_velocity,
                d.source
            ));
        }
        print!("{out}");
        return Ok(());
    }
    let e = args.eccentricity.ok_or_else(|| {
        Error::input("missing --eccentricity (allowed: 0 <= e < 1), or give --csv for a slice")
    })?;
    if !(e.is_finite() && (0.0..1.0).contains(&e)) {
        return Err(Error::input(format!(
            "--eccentricity {e} is out of range (allowed: 0 <= e < 1)"
        )));
    }
    let d: Diagnostics = table.diagnostics(e, args.speed)?;
    if args.json {
        println!(
            "{}",
            serde_json::to_string(&d).map_err(|e| Error::internal(format!("JSON: {e}")))?
        );
    } else {
        println!(
            "lookup (e = {e}, v = {} m/s, from the {})",
            args.speed, d.source
        );
        println!("  ε_n^HS (Eq. 1)        {:.10}", d.eps_n_hs);
        println!("  ε_n (Eq. 2)           {:.10}", d.eps_n);
        println!("  energy after/before   {:.12}", d.energy_ratio);
        println!("  release rotation φ*   {:.10e} rad", d.release_rotation);
        println!("  release time τ*       {:.10e} s", d.release_time);
        println!(
            "  g*·n0/v, g*·t0/v      {:.12}, {:.12}",
            d.normal_velocity, d.tangential_velocity
        );
    }
    Ok(())
}

/// `edgas table plot`: ε_n^HS(e) from the table at four speeds spaced
/// evenly in log v over its range, 401 eccentricities from 0 to 0.9999.
fn plot(args: PlotArgs) -> Result<()> {
    check_output(&args.output, "-o")?;
    let table = file::load(&args.file)?;
    let (vmin, vmax) = table.speed_range();
    let mut curves = Vec::new();
    for k in 0..4 {
        let v = (vmin * (vmax / vmin).powf(k as f64 / 3.0)).min(vmax);
        let eccentricity: Vec<f64> = (0..=400).map(|i| 0.9999 * i as f64 / 400.0).collect();
        let eps_n_hs = eccentricity
            .iter()
            .map(|&e| Ok(table.diagnostics(e, v)?.eps_n_hs))
            .collect::<Result<Vec<f64>>>()?;
        curves.push(RestitutionCurve {
            label: format!("v = {} m/s", edgas::format::significant(v, 3)),
            eccentricity,
            eps_n_hs,
            ..RestitutionCurve::default()
        });
    }
    let title = format!(
        "ε_n^HS(e) from the rule table ({})",
        table.provenance.law.name()
    );
    let svg = restitution_svg(&title, &curves)?;
    file::write_atomically(&args.output, svg.as_bytes())
}
