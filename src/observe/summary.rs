//! The run summary (`summary.json`), from plain numbers.

use serde::Serialize;

/// Everything `summary.json` reports. Field names are part of the
/// interface (docs/scenarios.md); SI units.
#[derive(Clone, Debug, Serialize)]
pub struct Summary {
    /// program version.
    pub edgas_version: String,
    /// "completed", "event_storm" or "interrupted".
    pub stop_reason: String,
    pub particles: usize,
    /// m.
    pub box_edge: f64,
    pub packing_fraction: f64,
    pub seed: u64,
    /// pair collisions.
    pub collisions: u64,
    /// C = 2 × collisions / N.
    pub collisions_per_particle: f64,
    /// events popped (collisions, cell crossings, stale predictions).
    pub events: u64,
    pub cell_crossings: u64,
    pub stale_events: u64,
    /// s.
    pub simulated_time: f64,
    /// wall-clock seconds of the whole run (setup and output excluded).
    pub wall_seconds: f64,
    /// collisions per wall-clock second of the event loop alone.
    pub collisions_per_second: f64,
    /// J.
    pub temperature_initial: f64,
    pub temperature_final: f64,
    /// J.
    pub kinetic_energy_initial: f64,
    pub kinetic_energy_final: f64,
    /// J, summed over collisions.
    pub energy_dissipated: f64,
    /// |Σ m v| / (N m v_rms) at the end.
    pub momentum_error: f64,
    /// smallest pair distance over σ seen at the samples that took it (the
    /// full ones: the last, and every sample some observer wanted the
    /// particles at; event engine only).
    pub min_separation: f64,
    /// Pa: kinetic (mean over samples) plus collisional virial, over the run.
    pub pressure: f64,
    /// Sonine coefficient from ⟨c⁴⟩ at the end.
    pub a2: f64,
    /// collisions made elastic by the TC model.
    pub tc_collisions: u64,
    /// collisions by eccentricity, 20 equal bins on [0, 1).
    pub eccentricity_histogram: Vec<u64>,
    /// engine memory per particle, bytes.
    pub bytes_per_particle: f64,
    /// the effective collision rule: kind and resolved values.
    pub rule: serde_json::Value,
    /// geometric rule only: contacts begun, conflicts with a third particle
    /// (docs/geometric-rule.md), their ratio, direct solver calls outside the table.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub contacts: Option<u64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub conflicts: Option<u64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub conflict_fraction: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub table_misses: Option<u64>,
    /// the effective material (preset values made explicit), if any.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub material: Option<serde_json::Value>,
}

/// C = 2 × collisions / N: collisions per particle, each collision counting
/// for both partners (N taken as at least 1).
pub fn collisions_per_particle(collisions: u64, particles: usize) -> f64 {
    2.0 * collisions as f64 / particles.max(1) as f64
}

/// Collisions per second over `seconds` of measured time; 0 when no time
/// was measured.
pub fn per_second(collisions: u64, seconds: f64) -> f64 {
    if seconds > 0.0 {
        collisions as f64 / seconds
    } else {
        0.0
    }
}

/// The pressure of a hard-sphere system over a run, Pa:
/// p = (N ⟨T⟩ + Σ r_ij·Δp_j / (3 t)) / V, with ⟨T⟩ the mean sampled
/// temperature (J), `virial` = Σ r_ij·Δp_j over the collisions of the run
/// (kg m²/s), `duration` = t (s), `volume` = V (m³). The virial theorem for
/// impulsive forces (e.g. Allen & Tildesley, Computer Simulation of Liquids, §5).
pub fn pressure(
    particles: usize,
    mean_temperature: f64,
    virial: f64,
    duration: f64,
    volume: f64,
) -> f64 {
    let collisional = if duration > 0.0 {
        virial / (3.0 * duration)
    } else {
        0.0
    };
    (particles as f64 * mean_temperature + collisional) / volume
}

impl Summary {
    /// The summary of a run of `particles` in a cube of edge `box_edge` (m)
    /// at `packing_fraction` from `seed`, with nothing measured yet: "completed",
    /// every count and energy 0, the quantities not every method measures
    /// NaN (momentum error, smallest separation, pressure, a2, bytes per
    /// particle), no eccentricity histogram, rule, material or contact
    /// keys. Each method's runner fills in what it measures.
    pub fn of_scene(particles: usize, box_edge: f64, packing_fraction: f64, seed: u64) -> Summary {
        Summary {
            edgas_version: env!("CARGO_PKG_VERSION").to_string(),
            stop_reason: "completed".to_string(),
            particles,
            box_edge,
            packing_fraction,
            seed,
            collisions: 0,
            collisions_per_particle: 0.0,
            events: 0,
            cell_crossings: 0,
            stale_events: 0,
            simulated_time: 0.0,
            wall_seconds: 0.0,
            collisions_per_second: 0.0,
            temperature_initial: 0.0,
            temperature_final: 0.0,
            kinetic_energy_initial: 0.0,
            kinetic_energy_final: 0.0,
            energy_dissipated: 0.0,
            momentum_error: f64::NAN,
            min_separation: f64::NAN,
            pressure: f64::NAN,
            a2: f64::NAN,
            tc_collisions: 0,
            eccentricity_histogram: Vec::new(),
            bytes_per_particle: f64::NAN,
            rule: serde_json::Value::Null,
            material: None,
            contacts: None,
            conflicts: None,
            conflict_fraction: None,
            table_misses: None,
        }
    }

    /// Pretty JSON with every f64 digit, ending with `"interrupted"`: true
    /// when a signal stopped the run (`stop_reason` = "interrupted").
    pub fn to_json(&self) -> String {
        #[derive(Serialize)]
        struct Written<'a> {
            #[serde(flatten)]
            summary: &'a Summary,
            interrupted: bool,
        }
        let written = Written {
            summary: self,
            interrupted: self.stop_reason == "interrupted",
        };
        serde_json::to_string_pretty(&written).expect("a summary always serialises") + "\n"
    }
}
