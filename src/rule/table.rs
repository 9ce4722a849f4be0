//! The collision-rule table: tabulated quantities on the (x(e), ln v) grid
//! and the lookup that turns them into the outgoing state.

use super::grid::{LogLinearAxis, half_angle, weights};
use super::limit::LawScales;
use super::nodes::NodeValues;
use super::rebuild::{Outgoing, rebuild};
use crate::contact::{NormalLaw, Pair};
use crate::{Error, Result};

/// Stencil widths of the tensor-product Lagrange interpolation: 4 (cubic)
/// or 6 (quintic, the default: error ∝ h⁶).
pub const ORDERS: [usize; 2] = [4, 6];

/// Tabulated quantities per node, in this order (see [`super::rebuild`]).
pub const QUANTITIES: [&str; 5] = [
    "sin_phi_over_e",
    "one_minus_cos_phi_over_e2",
    "eps_star",
    "tau_over_scale",
    "eps_n",
];

/// Whether this CPU runs the AVX2 + FMA lookup.
fn simd_available() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// A force law with its parameters, as recorded in a table's provenance.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "model", rename_all = "kebab-case", deny_unknown_fields)]
pub enum LawRecord {
    /// Eq. 21: stiffness k (N/m), damping γ (kg/s).
    LinearDashpot { stiffness: f64, damping: f64 },
    /// Eq. 24–25: Young's modulus Y (Pa), Poisson ratio ν, dissipation A (s).
    Viscoelastic {
        young: f64,
        poisson: f64,
        dissipation: f64,
    },
}

impl LawRecord {
    /// The record of a law.
    pub fn of(law: &NormalLaw) -> LawRecord {
        match *law {
            NormalLaw::LinearDashpot { stiffness, damping } => {
                LawRecord::LinearDashpot { stiffness, damping }
            }
            NormalLaw::Viscoelastic {
                young,
                poisson,
                dissipation,
            } => LawRecord::Viscoelastic {
                young,
                poisson,
                dissipation,
            },
        }
    }

    /// The validated law.
    pub fn law(&self) -> Result<NormalLaw> {
        match *self {
            LawRecord::LinearDashpot { stiffness, damping } => {
                NormalLaw::linear_dashpot(stiffness, damping)
            }
            LawRecord::Viscoelastic {
                young,
                poisson,
                dissipation,
            } => NormalLaw::viscoelastic(young, poisson, dissipation),
        }
    }

    /// The law's name as on the command line.
    pub fn name(&self) -> &'static str {
        match self {
            LawRecord::LinearDashpot { .. } => "linear-dashpot",
            LawRecord::Viscoelastic { .. } => "viscoelastic",
        }
    }
}

/// The two species of the pair (SI units).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpeciesRecord {
    pub radius1: f64,
    pub radius2: f64,
    pub density1: f64,
    pub density2: f64,
}

impl SpeciesRecord {
    /// The record of a pair.
    pub fn of(pair: &Pair) -> SpeciesRecord {
        SpeciesRecord {
            radius1: pair.radius1,
            radius2: pair.radius2,
            density1: pair.density1,
            density2: pair.density2,
        }
    }

    /// The validated pair.
    pub fn pair(&self) -> Result<Pair> {
        Pair::new(self.radius1, self.radius2, self.density1, self.density2)
    }
}

/// Where a table came from and how good it is.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Provenance {
    /// Program and version that built the table.
    pub program: String,
    pub program_version: String,
    /// The force law and its effective parameters.
    pub law: LawRecord,
    /// Material preset the parameters came from, if any (explicit values override it).
    pub preset: Option<String>,
    /// The pair of spheres.
    pub species: SpeciesRecord,
    /// The speed range asked for (m/s); the grid covers it (its lower end
    /// may be lower, to fit whole binades).
    pub requested_speeds: [f64; 2],
    /// Relative tolerance and step limit of the solver runs.
    pub solver_tolerance: f64,
    pub solver_max_steps: u64,
    /// The requested max error of g*/v (the refinement target).
    pub target_max_error: f64,
    /// Measured max |g*_table − g*_solver|/v over the build's check points.
    pub max_error: f64,
    /// Measured root-mean-square of the same over the check points.
    pub rms_error: f64,
    /// Measured max |τ*_table − τ*_solver|/τ_s(v) (relative to the law's time scale).
    pub max_time_error: f64,
    /// Number of off-grid check points (cell centres, edge midpoints, random points).
    pub check_points: usize,
    /// The v → 0 limit used below VMIN.
    pub low_speed_limit: String,
    /// Measured max |g*_limit − g*_solver|/v of that limit at v = VMIN (grid's lower end).
    pub low_speed_limit_error_at_vmin: f64,
}

/// Layout of the grid (see [`super::grid`]).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GridSpec {
    /// Axis of t + b, t = c/(1 + e) ∈ [0, 1]; its base is the crossover b,
    /// and base·2^K = 1 + b.
    pub eccentricity: LogLinearAxis,
    /// Axis of v (m/s); base·2^K = VMAX.
    pub speed: LogLinearAxis,
    /// Stencil width per dimension (4: cubic Lagrange).
    pub order: usize,
    /// τ*/time_unit is tabulated (s).
    pub time_unit: f64,
}

impl GridSpec {
    /// Number of nodes.
    pub fn entries(&self) -> usize {
        self.eccentricity.count() * self.speed.count()
    }

    /// Speed range [VMIN, VMAX] (m/s) of the interpolated part.
    pub fn speed_range(&self) -> (f64, f64) {
        (self.speed.base, self.speed.top())
    }
}

/// One tabulated collision: the geometric rule's outgoing state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Collision {
    /// Release normal n* = (cos φ*, sin φ*) in the (n0, t0) frame.
    pub release_normal: [f64; 2],
    /// Release time τ* (s), from first contact to separation l.
    pub release_time: f64,
    /// Outgoing relative velocity g*/v along n0 and t0.
    pub velocity: [f64; 2],
}

impl Collision {
    /// φ* (rad), positive towards t0.
    pub fn release_rotation(&self) -> f64 {
        self.release_normal[1].atan2(self.release_normal[0])
    }
}

/// Result of a lookup.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Lookup {
    /// In the table's range: interpolated.
    Table(Collision),
    /// Below VMIN: the law's v → 0 limit (see [`super::limit`]); its error
    /// at VMIN is in [`Provenance::low_speed_limit_error_at_vmin`].
    LowSpeedLimit(Collision),
    /// Above VMAX (or not a valid e, v): fall back to the solver and count it.
    OutOfRange,
}

/// Lookup with the diagnostics of `collide`.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Diagnostics {
    /// ε_n^HS = g*·n0/(−g·n0) (Eq. 1, 11).
    pub eps_n_hs: f64,
    /// ε_n at the end of contact (Eq. 2).
    pub eps_n: f64,
    /// |g*|²/v².
    pub energy_ratio: f64,
    /// φ* (rad).
    pub release_rotation: f64,
    /// τ* (s).
    pub release_time: f64,
    /// g*·n0/v.
    pub normal_velocity: f64,
    /// g*·t0/v.
    pub tangential_velocity: f64,
    /// Whether the value came from the table or the v → 0 limit.
    pub source: &'static str,
}

/// A collision-rule table for smooth spheres.
#[derive(Clone, Debug, PartialEq)]
pub struct RuleTable {
    pub provenance: Provenance,
    pub grid: GridSpec,
    /// Per node (eccentricity fastest): p, q, ε*, τ*/time_unit.
    pub(crate) values: NodeValues,
    /// Per node: ε_n (diagnostic only).
    pub(crate) eps_n: Vec<f64>,
    // Derived, for the lookup.
    pub(crate) scales: LawScales,
    pub(crate) elastic: bool,
    /// Whether [`RuleTable::lookup`] may take the AVX2 + FMA path (detected
    /// once, at assembly).
    simd: bool,
    inv_b: f64,
    inv_speed_base: f64,
    nx: usize,
    speed_min: f64,
    speed_max: f64,
}

impl RuleTable {
    /// Assemble a table from its parts; checks their consistency.
    pub fn from_parts(
        provenance: Provenance,
        grid: GridSpec,
        values: Vec<[f64; 4]>,
        eps_n: Vec<f64>,
    ) -> Result<RuleTable> {
        let pair = provenance.species.pair()?;
        let law = provenance.law.law()?;
        let bad = |what: &str| Err(Error::input(what.to_string()));
        if !ORDERS.contains(&grid.order) {
            return bad(&format!(
                "grid order {} is not supported (allowed: 4, 6)",
                grid.order
            ));
        }
        for (name, axis) in [("eccentricity", grid.eccentricity), ("speed", grid.speed)] {
            let sizes_ok = (grid.order..=1 << 16).contains(&axis.per_binade)
                && (1..=64).contains(&axis.binades);
            let base_ok = axis.base.is_finite() && axis.base > 0.0 && axis.top().is_finite();
            if !(sizes_ok && base_ok) {
                return bad(&format!(
                    "grid axis {name} is malformed (need order to 65536 intervals per binade, 1 to 64 binades, a finite base > 0)"
                ));
            }
        }
        let b = grid.eccentricity.base;
        if (grid.eccentricity.top() - (1.0 + b)).abs() > 1e-12 {
            return bad("grid axis eccentricity must end at t = 1 (base·2^binades = 1 + base)");
        }
        if !(grid.time_unit.is_finite() && grid.time_unit > 0.0) {
            return bad("grid time_unit must be finite and > 0");
        }
        let n = grid.entries();
        if values.len() != n || eps_n.len() != n {
            return bad(&format!(
                "table holds {} entries, the grid needs {n} ({} × {})",
                values.len(),
                grid.eccentricity.count(),
                grid.speed.count()
            ));
        }
        if values
            .iter()
            .flatten()
            .chain(eps_n.iter())
            .any(|v| !v.is_finite())
        {
            return bad("table holds a non-finite value");
        }
        let (speed_min, speed_max) = grid.speed_range();
        Ok(RuleTable {
            scales: LawScales::new(&pair, &law),
            elastic: law.is_elastic(),
            simd: simd_available(),
            inv_b: 1.0 / b,
            inv_speed_base: 1.0 / grid.speed.base,
            nx: grid.eccentricity.count(),
            speed_min,
            speed_max,
            provenance,
            grid,
            values: NodeValues::new(values),
            eps_n,
        })
    }

    /// Number of grid nodes.
    pub fn entries(&self) -> usize {
        self.grid.entries()
    }

    /// Speed range [VMIN, VMAX] (m/s) of the interpolated part.
    pub fn speed_range(&self) -> (f64, f64) {
        (self.speed_min, self.speed_max)
    }

    /// The pair and law the table was built for.
    pub fn model(&self) -> Result<(Pair, NormalLaw)> {
        Ok((self.provenance.species.pair()?, self.provenance.law.law()?))
    }

    /// Check that the table was built for `pair` and `law` (exact parameters).
    pub fn matches(&self, pair: &Pair, law: &NormalLaw) -> Result<()> {
        let ours = self.provenance.law;
        let theirs = LawRecord::of(law);
        if ours != theirs {
            return Err(Error::input(format!(
                "the table was built for {ours:?}, not for {theirs:?}"
            )));
        }
        let species = SpeciesRecord::of(pair);
        if self.provenance.species != species {
            return Err(Error::input(format!(
                "the table was built for species {:?}, not for {species:?}",
                self.provenance.species
            )));
        }
        Ok(())
    }

    /// The geometric rule at eccentricity e ∈ [0, 1) and impact speed v (m/s).
    /// Above VMAX, or for e, v outside their domains: [`Lookup::OutOfRange`].
    ///
    /// On x86-64 CPUs with AVX2 and FMA the interpolation runs four
    /// quantities per vector instruction; elsewhere it is
    /// [`RuleTable::lookup_portable`]. The two agree to rounding (they sum
    /// the same products in a different order).
    #[inline]
    pub fn lookup(&self, eccentricity: f64, speed: f64) -> Lookup {
        #[cfg(target_arch = "x86_64")]
        if self.simd {
            // SAFETY: `simd` is set only when the CPU has AVX2 and FMA.
            return unsafe { self.lookup_avx2(eccentricity, speed) };
        }
        self.lookup_portable(eccentricity, speed)
    }

    /// [`RuleTable::lookup`] in portable scalar code (the reference the
    /// vector path is tested against).
    pub fn lookup_portable(&self, eccentricity: f64, speed: f64) -> Lookup {
        self.lookup_with::<false>(eccentricity, speed)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    fn lookup_avx2(&self, eccentricity: f64, speed: f64) -> Lookup {
        self.lookup_with::<true>(eccentricity, speed)
    }

    #[inline(always)]
    fn lookup_with<const SIMD: bool>(&self, eccentricity: f64, speed: f64) -> Lookup {
        let e = eccentricity;
        if !(speed <= self.speed_max && speed > 0.0 && (0.0..1.0).contains(&e)) {
            return Lookup::OutOfRange;
        }
        // The same c as the solver (Eq. 13).
        let c = (1.0 - e * e).sqrt();
        if speed < self.speed_min {
            return Lookup::LowSpeedLimit(self.limit(e, c, speed));
        }
        let acc = match (self.grid.order, SIMD) {
            #[cfg(target_arch = "x86_64")]
            // SAFETY: SIMD is true only inside `lookup_avx2` (AVX2 + FMA enabled).
            (4, true) => unsafe { self.interpolate_avx2::<4>(e, c, speed) },
            #[cfg(target_arch = "x86_64")]
            // SAFETY: as above.
            (_, true) => unsafe { self.interpolate_avx2::<6>(e, c, speed) },
            (4, _) => self.interpolate::<4>(e, c, speed),
            _ => self.interpolate::<6>(e, c, speed),
        };
        let eps_star = if self.elastic { 1.0 } else { acc[2] };
        let out = rebuild(e, c, acc[0], acc[1], eps_star);
        Lookup::Table(Collision {
            release_normal: out.normal,
            release_time: acc[3] * self.grid.time_unit,
            velocity: out.velocity,
        })
    }

    /// Tensor-product P-point Lagrange interpolation of p, q, ε*, τ̂.
    #[inline(always)]
    fn interpolate<const P: usize>(&self, e: f64, c: f64, speed: f64) -> [f64; 4] {
        let (ix, wx, iy, wy) = self.stencils::<P>(e, c, speed);
        let nx = self.nx;
        // Rows iy … iy+P−1 of the stencil are P contiguous nodes each.
        let block = &self.values[iy * nx + ix..(iy + P - 1) * nx + ix + P];
        let mut acc = [0.0; 4];
        for (j, wyj) in wy.iter().enumerate() {
            let row: &[[f64; 4]; P] = block[j * nx..j * nx + P].try_into().expect("stencil row");
            let mut r = [0.0; 4];
            for (node, w) in row.iter().zip(wx.iter()) {
                for k in 0..4 {
                    r[k] += w * node[k];
                }
            }
            for k in 0..4 {
                acc[k] += wyj * r[k];
            }
        }
        acc
    }

    /// [`Self::interpolate`] with one node's four quantities per AVX2
    /// register and fused multiply-adds: P² + P vector FMAs. Each row is
    /// summed in two interleaved chains and the rows pairwise, so that the
    /// dependency chains stay short.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    fn interpolate_avx2<const P: usize>(&self, e: f64, c: f64, speed: f64) -> [f64; 4] {
        use std::arch::x86_64::{
            __m256d, _mm256_add_pd, _mm256_fmadd_pd, _mm256_loadu_pd, _mm256_mul_pd,
            _mm256_set1_pd, _mm256_setzero_pd, _mm256_storeu_pd,
        };
        let (ix, wx, iy, wy) = self.stencils::<P>(e, c, speed);
        let nx = self.nx;
        // The slice bounds every load below: node (i, j) of the stencil is
        // block[j nx + i], i, j < P.
        let block = &self.values[iy * nx + ix..(iy + P - 1) * nx + ix + P];
        let node = |j: usize, i: usize| -> __m256d {
            let index = j * nx + i;
            debug_assert!(index < block.len());
            // SAFETY: index < block.len() (see above); [f64; 4] is 4 contiguous f64.
            unsafe { _mm256_loadu_pd(block.as_ptr().add(index).cast::<f64>()) }
        };
        let mut rows = [_mm256_setzero_pd(); P];
        for (j, row) in rows.iter_mut().enumerate() {
            let mut even = _mm256_mul_pd(_mm256_set1_pd(wx[0]), node(j, 0));
            let mut odd = _mm256_mul_pd(_mm256_set1_pd(wx[1]), node(j, 1));
            let mut i = 2;
            while i + 1 < P {
                even = _mm256_fmadd_pd(_mm256_set1_pd(wx[i]), node(j, i), even);
                odd = _mm256_fmadd_pd(_mm256_set1_pd(wx[i + 1]), node(j, i + 1), odd);
                i += 2;
            }
            *row = _mm256_add_pd(even, odd);
        }
        // Row pairs, summed without a leading zero (one add fewer on the chain).
        let pair = |j: usize| {
            _mm256_fmadd_pd(
                _mm256_set1_pd(wy[j + 1]),
                rows[j + 1],
                _mm256_mul_pd(_mm256_set1_pd(wy[j]), rows[j]),
            )
        };
        let mut acc = pair(0);
        let mut j = 2;
        while j + 1 < P {
            acc = _mm256_add_pd(acc, pair(j));
            j += 2;
        }
        let mut out = [0.0; 4];
        // SAFETY: `out` holds 4 f64.
        unsafe { _mm256_storeu_pd(out.as_mut_ptr(), acc) };
        out
    }

    #[inline(always)]
    fn stencils<const P: usize>(
        &self,
        e: f64,
        c: f64,
        speed: f64,
    ) -> (usize, [f64; P], usize, [f64; P]) {
        let ux = half_angle(e, c) * self.inv_b + 1.0;
        let uy = (speed * self.inv_speed_base).max(1.0);
        let (ix, ax) = self.grid.eccentricity.locate::<P>(ux);
        let (iy, ay) = self.grid.speed.locate::<P>(uy);
        (ix, weights::<P>(ax), iy, weights::<P>(ay))
    }

    fn limit(&self, e: f64, c: f64, speed: f64) -> Collision {
        let (eps_star, release_time, _) = self.scales.low_speed_limit(c, speed);
        let out: Outgoing = rebuild(e, c, 0.0, 0.0, eps_star);
        Collision {
            release_normal: out.normal,
            release_time,
            velocity: out.velocity,
        }
    }

    fn interpolate_eps_n<const P: usize>(&self, e: f64, c: f64, speed: f64) -> f64 {
        let (ix, wx, iy, wy) = self.stencils::<P>(e, c, speed);
        let mut eps_n = 0.0;
        for (j, wyj) in wy.iter().enumerate() {
            for (i, wxi) in wx.iter().enumerate() {
                eps_n += wyj * wxi * self.eps_n[(iy + j) * self.nx + ix + i];
            }
        }
        eps_n
    }

    /// The lookup with the diagnostics of `collide` (ε_n^HS, ε_n, energy
    /// ratio, φ*). Errors name the range when (e, v) is out of it.
    pub fn diagnostics(&self, eccentricity: f64, speed: f64) -> Result<Diagnostics> {
        let e = eccentricity;
        if !(e.is_finite() && (0.0..1.0).contains(&e)) {
            return Err(Error::input(format!(
                "eccentricity = {e} is out of range (allowed: 0 <= e < 1)"
            )));
        }
        let (vmin, vmax) = self.speed_range();
        let c = (1.0 - e * e).sqrt();
        let (collision, eps_n, source) = match self.lookup(e, speed) {
            Lookup::Table(col) => {
                let eps_n = match self.grid.order {
                    4 => self.interpolate_eps_n::<4>(e, c, speed),
                    _ => self.interpolate_eps_n::<6>(e, c, speed),
                };
                (col, if self.elastic { 1.0 } else { eps_n }, "table")
            }
            Lookup::LowSpeedLimit(col) => (
                col,
                self.scales.low_speed_limit(c, speed).2,
                "low-speed-limit",
            ),
            Lookup::OutOfRange => {
                return Err(Error::input(format!(
                    "speed = {speed} m/s is out of the table's range (allowed: 0 < speed <= {vmax} m/s; \
                     interpolated for {vmin} <= speed, the v -> 0 limit below)"
                )));
            }
        };
        let [gn, gt] = collision.velocity;
        Ok(Diagnostics {
            eps_n_hs: gn / c,
            eps_n,
            energy_ratio: gn * gn + gt * gt,
            release_rotation: collision.release_rotation(),
            release_time: collision.release_time,
            normal_velocity: gn,
            tangential_velocity: gt,
            source,
        })
    }
}
