//! Scenario files with defaults ([`Scenario`]): the tests write the few
//! keys they vary and take the rest from here.

use std::path::{Path, PathBuf};

/// The `[material]` lines of the seed's Fig. 4 linear dashpot (k = 1.5e5
/// N/m) with damping γ (kg/s).
pub fn fig4_material(damping: f64) -> String {
    format!("model = \"linear-dashpot\"\nstiffness = 1.5e5\ndamping = {damping:?}")
}

/// A scenario file's text. Defaults: an event-driven scene, seed 7, of the
/// seed's Fig. 4 spheres (`[species]` R = 0.1 m, ρ = 1140 kg/m³) at
/// T0 = 60 J, no `[material]`, the constant rule ε = 0.9, 5 collisions per
/// particle with 11 samples, outputs in `DIR/out` (`DIR` the folder the file
/// is written to).
///
/// Each section is given as its lines without the header; `extra` is
/// appended after `[output]` (more output keys, or whole sections).
#[derive(Clone, Debug)]
pub struct Scenario {
    /// `[scene] kind`.
    pub kind: String,
    /// `[scene] particles`.
    pub particles: usize,
    /// `[scene] packing_fraction`.
    pub packing_fraction: f64,
    /// `[scene] seed`.
    pub seed: u64,
    /// The `[species]` lines.
    pub species: String,
    /// The `[material]` lines; empty: no such section.
    pub material: String,
    /// The `[initial]` lines.
    pub initial: String,
    /// The `[rule]` lines.
    pub rule: String,
    /// The `[run]` lines.
    pub run: String,
    /// Lines after `dir = ...` in `[output]`.
    pub output: String,
}

impl Scenario {
    /// `particles` spheres at `packing_fraction`, with the defaults.
    pub fn new(particles: usize, packing_fraction: f64) -> Self {
        Scenario {
            kind: "event-driven".to_string(),
            particles,
            packing_fraction,
            seed: 7,
            species: "radius = 0.1\ndensity = 1140.0".to_string(),
            material: String::new(),
            initial: "temperature = 60.0".to_string(),
            rule: "kind = \"constant\"\nrestitution = 0.9".to_string(),
            run: "collisions_per_particle = 5.0\nsamples = 11".to_string(),
            output: String::new(),
        }
    }

    /// `[scene] seed`.
    pub fn seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }

    /// `[scene] kind`.
    pub fn kind(mut self, kind: &str) -> Self {
        self.kind = kind.to_string();
        self
    }

    /// The `[species]` lines.
    pub fn species(mut self, lines: &str) -> Self {
        self.species = lines.to_string();
        self
    }

    /// The `[material]` lines.
    pub fn material(mut self, lines: &str) -> Self {
        self.material = lines.to_string();
        self
    }

    /// The `[initial]` lines.
    pub fn initial(mut self, lines: &str) -> Self {
        self.initial = lines.to_string();
        self
    }

    /// The `[rule]` lines.
    pub fn rule(mut self, lines: &str) -> Self {
        self.rule = lines.to_string();
        self
    }

    /// The `[run]` lines.
    pub fn run(mut self, lines: &str) -> Self {
        self.run = lines.to_string();
        self
    }

    /// The lines after `dir = ...` in `[output]`.
    pub fn output(mut self, lines: &str) -> Self {
        self.output = lines.to_string();
        self
    }

    /// The file's text, its outputs in `out` (a folder path).
    pub fn text(&self, out: &Path) -> String {
        let material = if self.material.is_empty() {
            String::new()
        } else {
            format!("[material]\n{}\n", self.material)
        };
        format!(
            "version = 1\n[scene]\nkind = \"{}\"\nparticles = {}\npacking_fraction = {:?}\nseed = {}\n\
             [species]\n{}\n{material}[initial]\n{}\n[rule]\n{}\n[run]\n{}\n[output]\ndir = \"{}\"\n{}\n",
            self.kind,
            self.particles,
            self.packing_fraction,
            self.seed,
            self.species,
            self.initial,
            self.rule,
            self.run,
            out.display(),
            self.output,
        )
    }

    /// Write the file as `dir/scenario.toml`, its outputs in `dir/out`: the
    /// file's path.
    pub fn write(&self, dir: &Path) -> PathBuf {
        let path = dir.join("scenario.toml");
        std::fs::write(&path, self.text(&dir.join("out"))).unwrap();
        path
    }
}
