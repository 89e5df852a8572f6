//! Scenario types: the structure (the beam, or given modes), its TMDs, the excitations (the
//! moving mass, ambient forces, hammer blows), roughness, time grid and stations.
//!
//! All fields are SI and carry their unit in the name. Positions `x` are measured from the
//! support where the moving mass enters, so the mass is at `x = v t`. The defaults are the
//! paper's Table 2 (5.83 m HEB 100 span, 27.8 kg TMD at 2.70 m tuned to 10.54 Hz, 27 kg mass
//! at 0.33 m/s, 128 Hz).

use serde::{Deserialize, Serialize};

use crate::error::ModelError;
use crate::excitation::{Ambient, Impulse};
use crate::structure::{Place, Structure, StructureKind};

/// The heaviest moving mass a crossing takes, in beam masses.
pub const MAX_MOVING_MASS_OVER_BEAM: f64 = 10.0;

/// The most harmonic components a roughness profile takes (each is evaluated at every step).
pub const MAX_ROUGHNESS_COMPONENTS: usize = 4096;

/// A complete simulation scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Scenario {
    /// The structure: the beam of `[beam]` (the default), or given modes.
    pub structure: Structure,
    /// The simply supported Bernoulli–Euler beam.
    pub beam: Beam,
    /// Tuned mass dampers hung on the beam (any number, possibly none).
    pub tmds: Vec<Tmd>,
    /// The heavy point mass sliding across the span.
    pub moving_mass: MovingMass,
    /// Surface roughness under the moving mass.
    pub roughness: Roughness,
    /// Ambient random forces.
    pub ambient: Ambient,
    /// Hammer blows.
    pub impulses: Vec<Impulse>,
    /// Output time grid.
    pub time: TimeGrid,
    /// Named output stations on the beam.
    pub stations: Vec<Station>,
}

impl Default for Scenario {
    fn default() -> Self {
        Self {
            structure: Structure::default(),
            beam: Beam::default(),
            tmds: vec![Tmd::default()],
            moving_mass: MovingMass::default(),
            roughness: Roughness::default(),
            ambient: Ambient::default(),
            impulses: Vec::new(),
            time: TimeGrid::default(),
            stations: vec![
                Station {
                    name: "L1".into(),
                    position_m: Some(2.70),
                },
                Station {
                    name: "Q3".into(),
                    position_m: Some(4.37),
                },
            ],
        }
    }
}

/// Simply supported Bernoulli–Euler beam, represented by its first `modes` sine modes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Beam {
    /// Span length L in metres.
    pub length_m: f64,
    /// Young's modulus E in pascals.
    pub youngs_modulus_pa: f64,
    /// Second moment of area I in m⁴.
    pub second_moment_m4: f64,
    /// Density ρ in kg/m³.
    pub density_kg_per_m3: f64,
    /// Cross-section area A in m².
    pub area_m2: f64,
    /// Number of modes N kept (≥ 1).
    pub modes: usize,
    /// Modal damping ratios ξ_i, one per mode. Modes beyond the list are extended
    /// stiffness-proportionally from the last entry: ξ_i = ξ_last ω_i / ω_last (the paper's
    /// ξ₁ = 0.0021 and ξ₂ = 0.0084 follow exactly this rule).
    pub damping_ratios: Vec<f64>,
    /// Each mode's frequency over the pinned beam's (iπ/L)² √(EI/ρA), one per mode from the
    /// first; modes beyond the list keep 1, and empty (the default) is the Bernoulli–Euler
    /// beam. The sine shapes stay: this is a span whose modes were measured (end restraint,
    /// a deck's stiffness) where the pinned beam's f_i = i² f_1 does not hold. The modes
    /// must stay in ascending order.
    pub frequency_factors: Vec<f64>,
}

impl Beam {
    /// The beam's mass ρAL in kg.
    pub fn mass_kg(&self) -> f64 {
        self.density_kg_per_m3 * self.area_m2 * self.length_m
    }

    /// Mass per unit length ρA in kg/m.
    pub fn mass_per_length_kg_per_m(&self) -> f64 {
        self.density_kg_per_m3 * self.area_m2
    }

    /// The bare beam's natural frequency of mode `i` (1-based) in Hz, closed form:
    /// (iπ/L)² √(EI/ρA) / 2π, times the mode's `frequency_factors` entry (1 beyond the list).
    pub fn mode_frequency_hz(&self, i: usize) -> f64 {
        let k = i as f64 * std::f64::consts::PI / self.length_m;
        k * k
            * (self.youngs_modulus_pa * self.second_moment_m4 / self.mass_per_length_kg_per_m())
                .sqrt()
            / (2.0 * std::f64::consts::PI)
            * self.frequency_factor(i)
    }

    /// Mode `i`'s (1-based) entry of `frequency_factors`, 1 beyond the list.
    pub fn frequency_factor(&self, i: usize) -> f64 {
        i.checked_sub(1)
            .and_then(|k| self.frequency_factors.get(k))
            .copied()
            .unwrap_or(1.0)
    }
}

impl Default for Beam {
    fn default() -> Self {
        Self {
            length_m: 5.83,
            youngs_modulus_pa: 198.5e9,
            second_moment_m4: 450e-8,
            density_kg_per_m3: 7650.0,
            area_m2: 26e-4,
            modes: 2,
            damping_ratios: vec![0.0021, 0.0084],
            frequency_factors: Vec::new(),
        }
    }
}

/// A tuned mass damper: a mass on a spring and dashpot hung from the beam at `position_m`
/// (or from a named `point`: a modal structure's point, or a station of the beam).
///
/// Give exactly one of `frequency_hz` and `stiffness_n_per_m`, and one of `position_m` and
/// `point`; `mass_kg` and `damping_ratio` are required in a configuration file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Tmd {
    /// Name used for output channels (`acc_<name>_m_per_s2`); empty means `tmd<j+1>`.
    #[serde(default)]
    pub name: String,
    /// Attachment point x in metres from the entry support (or `point`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub position_m: Option<f64>,
    /// A named attachment point (or `position_m`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub point: Option<String>,
    /// TMD mass m in kg.
    pub mass_kg: f64,
    /// Spring stiffness k in N/m (alternative to `frequency_hz`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stiffness_n_per_m: Option<f64>,
    /// Natural frequency √(k/m)/2π in Hz (alternative to `stiffness_n_per_m`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub frequency_hz: Option<f64>,
    /// Damping ratio ξ = c / (2 m ω).
    pub damping_ratio: f64,
}

impl Default for Tmd {
    fn default() -> Self {
        Self {
            name: "tmd1".into(),
            position_m: Some(2.70),
            point: None,
            mass_kg: 27.8,
            stiffness_n_per_m: Some(122.0e3),
            frequency_hz: None,
            damping_ratio: 0.0075,
        }
    }
}

impl Tmd {
    /// Stiffness k in N/m, from whichever of stiffness or frequency was given.
    pub fn stiffness(&self) -> f64 {
        match (self.stiffness_n_per_m, self.frequency_hz) {
            (Some(k), _) => k,
            (None, Some(f)) => self.mass_kg * (2.0 * std::f64::consts::PI * f).powi(2),
            (None, None) => 0.0,
        }
    }
    /// Natural circular frequency ω = √(k/m) in rad/s.
    pub fn omega_rad_per_s(&self) -> f64 {
        (self.stiffness() / self.mass_kg).sqrt()
    }
    /// Natural frequency √(k/m)/2π in Hz.
    pub fn tuned_frequency_hz(&self) -> f64 {
        self.omega_rad_per_s() / (2.0 * std::f64::consts::PI)
    }
    /// Viscous coefficient c = 2 ξ m ω in N·s/m.
    pub fn damping_n_s_per_m(&self) -> f64 {
        2.0 * self.damping_ratio * self.mass_kg * self.omega_rad_per_s()
    }
}

/// How the moving load is modelled.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum LoadModel {
    /// A point mass: its inertia, Coriolis and centripetal terms enter M, C and K (the paper).
    #[default]
    Mass,
    /// A moving force Mg only (no inertia): the classical Frýba problem.
    Force,
}

/// Which physical support the mass enters at; positions are measured from that support.
/// This orients drawings only: the physics is the same either way.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum EntrySide {
    /// The mass enters at the left support.
    #[default]
    Left,
    /// The mass enters at the right support (the paper measures from the right end).
    Right,
}

/// The heavy point mass that slides across the span at constant speed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MovingMass {
    /// Mass M in kg (0: no crossing; the record then lasts `time.duration_s`).
    pub mass_kg: f64,
    /// Speed v in m/s (> 0).
    pub speed_m_per_s: f64,
    /// Support where the mass enters.
    pub entry_side: EntrySide,
    /// Gravitational acceleration g in m/s².
    pub gravity_m_per_s2: f64,
    /// Mass (default) or force model.
    pub model: LoadModel,
}

impl Default for MovingMass {
    fn default() -> Self {
        Self {
            mass_kg: 27.0,
            speed_m_per_s: 0.33,
            entry_side: EntrySide::Left,
            gravity_m_per_s2: 9.81,
            model: LoadModel::Mass,
        }
    }
}

/// Band-limited random roughness r(x) of the running surface.
///
/// r(x) = Σ_k a cos(κ_k x + θ_k) with `components` wavenumbers κ_k evenly spaced over
/// [2π/λ_max, 2π/λ_min], equal amplitudes a = rms·√(2/K) (a flat displacement spectrum over
/// the band, i.e. "nearly white" within it) and seeded random phases θ_k. r and r'' are exact.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Roughness {
    /// RMS of r(x) in metres; 0 turns roughness off.
    pub rms_m: f64,
    /// Seed of the random phases.
    pub seed: u64,
    /// Shortest wavelength in metres.
    pub wavelength_min_m: f64,
    /// Longest wavelength in metres.
    pub wavelength_max_m: f64,
    /// Number of sinusoidal components K.
    pub components: usize,
}

impl Default for Roughness {
    fn default() -> Self {
        Self {
            rms_m: 0.0,
            seed: 1,
            wavelength_min_m: 0.02,
            wavelength_max_m: 2.0,
            components: 64,
        }
    }
}

/// The output time grid: from t = 0 (rest) over the crossing L/v and a free-vibration tail,
/// or, with no mass crossing, over `duration_s`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TimeGrid {
    /// Output step Δt in seconds (default 1/128 s).
    pub dt_s: f64,
    /// Free vibration after the mass leaves, in seconds.
    pub free_vibration_s: f64,
    /// The record's length in seconds when no mass crosses (`moving_mass.mass_kg = 0`).
    pub duration_s: f64,
}

impl Default for TimeGrid {
    fn default() -> Self {
        Self {
            dt_s: 1.0 / 128.0,
            free_vibration_s: 3.0,
            duration_s: 60.0,
        }
    }
}

/// A named output station: on the beam at `position_m`, or at the modal structure's point
/// of the same name.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Station {
    /// Station name, used in channel names (`acc_<name>_m_per_s2`); on a modal structure the
    /// name of a point.
    pub name: String,
    /// Position x in metres from the entry support (required on the beam; on a modal
    /// structure taken from `structure.positions_m` when absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub position_m: Option<f64>,
}

fn positive(key: &str, v: f64) -> Result<(), ModelError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(ModelError::field(key, v, "must be a finite number > 0"))
    }
}

fn non_negative(key: &str, v: f64) -> Result<(), ModelError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(ModelError::field(key, v, "must be a finite number >= 0"))
    }
}

impl Scenario {
    /// Checks every field for physical sense; the error names the key and the allowed range.
    pub fn validate(&self) -> Result<(), ModelError> {
        let b = &self.beam;
        positive("beam.length_m", b.length_m)?;
        positive("beam.youngs_modulus_pa", b.youngs_modulus_pa)?;
        positive("beam.second_moment_m4", b.second_moment_m4)?;
        positive("beam.density_kg_per_m3", b.density_kg_per_m3)?;
        positive("beam.area_m2", b.area_m2)?;
        if b.modes == 0 || b.modes > 64 {
            return Err(ModelError::field(
                "beam.modes",
                b.modes,
                "must be between 1 and 64",
            ));
        }
        if b.damping_ratios.is_empty() {
            return Err(ModelError::field(
                "beam.damping_ratios",
                "[]",
                "give at least one modal damping ratio, e.g. [0.0021, 0.0084]",
            ));
        }
        for (i, z) in b.damping_ratios.iter().enumerate() {
            if !(z.is_finite() && (0.0..1.0).contains(z)) {
                return Err(ModelError::field(
                    format!("beam.damping_ratios.{i}"),
                    z,
                    "must be in [0, 1) (underdamped modes)",
                ));
            }
        }
        if b.frequency_factors.len() > b.modes {
            return Err(ModelError::field(
                "beam.frequency_factors",
                b.frequency_factors.len(),
                format!(
                    "gives more entries than beam.modes = {}: one per mode kept at most",
                    b.modes
                ),
            ));
        }
        for (i, q) in b.frequency_factors.iter().enumerate() {
            positive(&format!("beam.frequency_factors.{i}"), *q)?;
        }
        // Each value may be finite and positive while their product overflows (a length of
        // 1e-200 m) or underflows (a density of 1e-320).
        for i in 1..=b.modes {
            let f = b.mode_frequency_hz(i);
            if !(f.is_finite() && f > 0.0) {
                return Err(ModelError::field(
                    "beam",
                    format!("mode {i} at {f} Hz"),
                    "its length_m, area_m2, density_kg_per_m3, youngs_modulus_pa and \
                     second_moment_m4 give no finite, positive frequency: check their values \
                     and units (m, m², kg/m³, Pa, m⁴)",
                ));
            }
        }
        for i in 2..=b.modes {
            let (below, f) = (b.mode_frequency_hz(i - 1), b.mode_frequency_hz(i));
            if f <= below {
                // The entry that puts mode i down, or mode i − 1's up when i has none.
                let k = (i - 1).min(b.frequency_factors.len().saturating_sub(1));
                return Err(ModelError::field(
                    format!("beam.frequency_factors.{k}"),
                    b.frequency_factors[k],
                    format!(
                        "puts mode {i} ({f:.2} Hz) at or below mode {} ({below:.2} Hz): the \
                         modes must stay in ascending order",
                        i - 1
                    ),
                ));
            }
        }
        self.structure.validate()?;
        let modal = self.is_modal();
        for (s, st) in self.stations.iter().enumerate() {
            if st.name.is_empty() {
                return Err(ModelError::field(
                    format!("stations.{s}.name"),
                    "\"\"",
                    "give a name",
                ));
            }
            if modal {
                self.structure
                    .point_index(&format!("stations.{s}.name"), &st.name)?;
                continue;
            }
            let x = st.position_m.ok_or_else(|| {
                ModelError::field(
                    format!("stations.{s}.position_m"),
                    "missing",
                    "a station on the beam needs its position in m from the entry support",
                )
            })?;
            if !(x.is_finite() && (0.0..=b.length_m).contains(&x)) {
                return Err(ModelError::field(
                    format!("stations.{s}.position_m"),
                    x,
                    format!("a station must lie on the span: 0 <= x <= {} m", b.length_m),
                ));
            }
        }
        // Each station and each TMD is a channel of the record, named by its name.
        let names: Vec<(String, &str)> = self
            .stations
            .iter()
            .enumerate()
            .map(|(s, st)| (format!("stations.{s}.name"), st.name.as_str()))
            .chain(
                self.tmds
                    .iter()
                    .enumerate()
                    .map(|(j, t)| (format!("tmds.{j}.name"), t.name.as_str())),
            )
            .collect();
        for (k, (key, name)) in names.iter().enumerate() {
            if let Some((other, _)) = names[..k].iter().find(|(_, n)| n == name) {
                return Err(ModelError::field(
                    key.clone(),
                    format!("\"{name}\""),
                    format!(
                        "{other} has this name too: each station and TMD names its own channel"
                    ),
                ));
            }
        }
        for (j, t) in self.tmds.iter().enumerate() {
            let key = |f: &str| format!("tmds.{j}.{f}");
            let place = Place::from_keys(&format!("tmds.{j}"), t.position_m, t.point.as_deref())?;
            self.resolve_place(&format!("tmds.{j}"), &place, true)?;
            positive(&key("mass_kg"), t.mass_kg)?;
            match (t.stiffness_n_per_m, t.frequency_hz) {
                (Some(_), Some(_)) => {
                    return Err(ModelError::field(
                        key("frequency_hz"),
                        "both given",
                        "give either `frequency_hz` or `stiffness_n_per_m`, not both",
                    ));
                }
                (None, None) => {
                    return Err(ModelError::field(
                        key("frequency_hz"),
                        "missing",
                        "give `frequency_hz` (Hz) or `stiffness_n_per_m` (N/m)",
                    ));
                }
                (Some(k), None) => positive(&key("stiffness_n_per_m"), k)?,
                (None, Some(f)) => positive(&key("frequency_hz"), f)?,
            }
            if !(t.damping_ratio.is_finite() && (0.0..1.0).contains(&t.damping_ratio)) {
                return Err(ModelError::field(
                    key("damping_ratio"),
                    t.damping_ratio,
                    "must be in [0, 1)",
                ));
            }
        }
        let m = &self.moving_mass;
        non_negative("moving_mass.mass_kg", m.mass_kg)?;
        if modal && m.mass_kg > 0.0 {
            return Err(ModelError::field(
                "moving_mass.mass_kg",
                m.mass_kg,
                "a moving mass needs the beam (structure.kind = \"beam\"): its shapes between \
                 a modal structure's points are unknown; set moving_mass.mass_kg = 0",
            ));
        }
        // A vehicle heavier than ten spans is outside what a crossing's model is for (and
        // its stiff contact would need steps without end).
        let beam_kg = self.beam.mass_kg();
        if !modal && m.mass_kg > MAX_MOVING_MASS_OVER_BEAM * beam_kg {
            return Err(ModelError::field(
                "moving_mass.mass_kg",
                m.mass_kg,
                format!(
                    "more than {MAX_MOVING_MASS_OVER_BEAM} times the beam's mass ({beam_kg:.1} \
                     kg): give a vehicle's mass in kg"
                ),
            ));
        }
        positive("moving_mass.speed_m_per_s", m.speed_m_per_s)?;
        non_negative("moving_mass.gravity_m_per_s2", m.gravity_m_per_s2)?;
        let r = &self.roughness;
        non_negative("roughness.rms_m", r.rms_m)?;
        if r.rms_m > 0.0 {
            positive("roughness.wavelength_min_m", r.wavelength_min_m)?;
            positive("roughness.wavelength_max_m", r.wavelength_max_m)?;
            if r.wavelength_max_m <= r.wavelength_min_m {
                return Err(ModelError::field(
                    "roughness.wavelength_max_m",
                    r.wavelength_max_m,
                    "must exceed roughness.wavelength_min_m",
                ));
            }
            if r.components == 0 || r.components > MAX_ROUGHNESS_COMPONENTS {
                return Err(ModelError::field(
                    "roughness.components",
                    r.components,
                    format!("give 1 to {MAX_ROUGHNESS_COMPONENTS} harmonic components"),
                ));
            }
        }
        positive("time.dt_s", self.time.dt_s)?;
        non_negative("time.free_vibration_s", self.time.free_vibration_s)?;
        if !self.crossing() {
            positive("time.duration_s", self.time.duration_s)?;
            if self.time.duration_s < self.time.dt_s {
                return Err(ModelError::field(
                    "time.duration_s",
                    self.time.duration_s,
                    format!(
                        "shorter than one step (time.dt_s = {} s): the record would hold no samples",
                        self.time.dt_s
                    ),
                ));
            }
        }
        let total = self.duration_s();
        if total / self.time.dt_s > 5.0e7 {
            // A crossing's record lasts as long as the mass takes: a crossing (or a free
            // vibration) of over an hour is its key's value, not the step's.
            let crossing = self.crossing_time_s();
            const HOUR_S: f64 = 3600.0;
            let (key, value, fix) = if !self.crossing() {
                (
                    "time.duration_s",
                    self.time.duration_s,
                    "a shorter record or a larger step",
                )
            } else if crossing > HOUR_S {
                (
                    "moving_mass.speed_m_per_s",
                    self.moving_mass.speed_m_per_s,
                    "a faster crossing",
                )
            } else if self.time.free_vibration_s > HOUR_S {
                (
                    "time.free_vibration_s",
                    self.time.free_vibration_s,
                    "a shorter free vibration",
                )
            } else {
                ("time.dt_s", self.time.dt_s, "a larger step")
            };
            // Seconds as a reader takes them: plain within reason, else in exponent form.
            let secs = |x: f64| {
                if (1e-3..1e9).contains(&x.abs()) {
                    format!("{x:.1}")
                } else {
                    format!("{x:.3e}")
                }
            };
            let parts = if self.crossing() {
                format!(
                    " (the crossing {} s, then time.free_vibration_s = {:?} s)",
                    secs(crossing),
                    self.time.free_vibration_s
                )
            } else {
                String::new()
            };
            return Err(ModelError::field(
                key,
                value,
                format!(
                    "{} s of record{parts} at time.dt_s = {:?} s is over 5e7 samples: give \
                     {fix}",
                    secs(total),
                    self.time.dt_s
                ),
            ));
        }
        let a = &self.ambient;
        a.validate(self.time.dt_s)?;
        if a.is_on() {
            for (i, x) in a.positions_m.iter().enumerate() {
                self.resolve_place(&format!("ambient.positions_m.{i}"), &Place::At(*x), false)?;
            }
            for (i, p) in a.points.iter().enumerate() {
                self.resolve_place(
                    &format!("ambient.points.{i}"),
                    &Place::Point(p.clone()),
                    false,
                )?;
            }
            if modal && a.spread_points > 0 {
                return Err(ModelError::field(
                    "ambient.spread_points",
                    a.spread_points,
                    "spreads forces along the beam: on a modal structure name the points (ambient.points)",
                ));
            }
        }
        for (k, imp) in self.impulses.iter().enumerate() {
            imp.validate(k, total)?;
            let place = Place::from_keys(
                &format!("impulses.{k}"),
                imp.position_m,
                imp.point.as_deref(),
            )?;
            self.resolve_place(&format!("impulses.{k}"), &place, false)?;
        }
        Ok(())
    }

    /// Whether the structure is given by its modes.
    pub fn is_modal(&self) -> bool {
        self.structure.kind == StructureKind::Modal
    }

    /// Whether a mass crosses the span (`moving_mass.mass_kg > 0`).
    pub fn crossing(&self) -> bool {
        self.moving_mass.mass_kg > 0.0
    }

    /// `place` as the structure knows it: on the beam a position (a station's name becomes
    /// its position) strictly inside the span when `inside` (a TMD), on it otherwise; on a
    /// modal structure one of its points. Errors name `key`.
    pub fn resolve_place(
        &self,
        key: &str,
        place: &Place,
        inside: bool,
    ) -> Result<Place, ModelError> {
        let l = self.beam.length_m;
        match (self.is_modal(), place) {
            (false, Place::At(x)) => {
                let ok = x.is_finite() && if inside { *x > 0.0 && *x < l } else { (0.0..=l).contains(x) };
                if ok {
                    Ok(Place::At(*x))
                } else {
                    let key = if key.contains("positions_m") { key.to_string() } else { format!("{key}.position_m") };
                    Err(ModelError::field(
                        key,
                        x,
                        if inside {
                            format!("a TMD must hang inside the span: 0 < x < {l} m")
                        } else {
                            format!("must lie on the span: 0 <= x <= {l} m")
                        },
                    ))
                }
            }
            (false, Place::Point(name)) => self
                .stations
                .iter()
                .find(|s| &s.name == name)
                .and_then(|s| s.position_m)
                .map(Place::At)
                .ok_or_else(|| {
                    ModelError::field(
                        if key.contains("points") { key.to_string() } else { format!("{key}.point") },
                        format!("\"{name}\""),
                        format!(
                            "not a station of the beam (stations: {}): give a station's name or a position",
                            self.stations.iter().map(|s| s.name.as_str()).collect::<Vec<_>>().join(", ")
                        ),
                    )
                })
                .and_then(|p| self.resolve_place(key, &p, inside)),
            (true, Place::Point(name)) => {
                let k = if key.contains("points") { key.to_string() } else { format!("{key}.point") };
                self.structure.point_index(&k, name)?;
                Ok(place.clone())
            }
            (true, Place::At(x)) => Err(ModelError::field(
                if key.contains("positions_m") { key.to_string() } else { format!("{key}.position_m") },
                x,
                "a modal structure is known at its named points only: name a point of structure.points",
            )),
        }
    }

    /// The output stations: the configured ones, or on a modal structure with none
    /// configured every point; each with its place and its position (if known).
    pub fn output_stations(&self) -> Vec<(String, Place, Option<f64>)> {
        if self.is_modal() {
            let st = &self.structure;
            let names: Vec<String> = if self.stations.is_empty() {
                st.points.clone()
            } else {
                self.stations.iter().map(|s| s.name.clone()).collect()
            };
            names
                .into_iter()
                .map(|n| {
                    let i = st.points.iter().position(|p| p == &n);
                    let pos = self
                        .stations
                        .iter()
                        .find(|s| s.name == n)
                        .and_then(|s| s.position_m)
                        .or_else(|| i.and_then(|i| st.position_of(i)));
                    (n.clone(), Place::Point(n), pos)
                })
                .collect()
        } else {
            self.stations
                .iter()
                .map(|s| {
                    let x = s.position_m.unwrap_or(f64::NAN);
                    (s.name.clone(), Place::At(x), Some(x))
                })
                .collect()
        }
    }

    /// A position for drawings and channels of something at `place`, if known.
    pub fn position_of(&self, place: &Place) -> Option<f64> {
        match place {
            Place::At(x) => Some(*x),
            Place::Point(n) => self
                .structure
                .points
                .iter()
                .position(|p| p == n)
                .and_then(|i| self.structure.position_of(i)),
        }
    }

    /// Checks that the output grid resolves every mode and TMD kept: each must lie below the
    /// Nyquist frequency 1/(2 Δt), or it aliases in the output. The workbench applies this
    /// rule to every configuration; [`Scenario::validate`] does not, so that convergence
    /// studies may keep modes above the output's Nyquist frequency on purpose.
    pub fn check_output_rate(&self) -> Result<(), ModelError> {
        let dt = self.time.dt_s;
        let nyquist = 0.5 / dt;
        if self.is_modal() {
            for (k, m) in self.structure.modes.iter().enumerate() {
                if m.frequency_hz >= nyquist {
                    return Err(ModelError::field(
                        format!("structure.modes.{k}.frequency_hz"),
                        m.frequency_hz,
                        format!(
                            "at or above the Nyquist frequency {nyquist:.1} Hz of time.dt_s = {dt} s: \
                             use time.dt_s < {:.3e} s or leave the mode out",
                            0.5 / m.frequency_hz
                        ),
                    ));
                }
            }
        }
        let f_top = self.beam.mode_frequency_hz(self.beam.modes);
        if !self.is_modal() && f_top >= nyquist {
            return Err(ModelError::field(
                "time.dt_s",
                format!("{dt} s"),
                format!(
                    "too coarse for beam.modes = {}: the highest mode kept ({f_top:.1} Hz) must lie \
                     below the Nyquist frequency 1/(2 dt_s) = {nyquist:.1} Hz; use time.dt_s < {:.3e} s \
                     or fewer beam.modes",
                    self.beam.modes,
                    0.5 / f_top
                ),
            ));
        }
        for (j, t) in self.tmds.iter().enumerate() {
            let f = t.tuned_frequency_hz();
            if f >= nyquist {
                return Err(ModelError::field(
                    format!("tmds.{j}"),
                    format!("\"{}\"", t.name),
                    format!(
                        "tuned to {f:.1} Hz, at or above the Nyquist frequency {nyquist:.1} Hz of \
                         time.dt_s = {dt} s: use time.dt_s < {:.3e} s",
                        0.5 / f
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Time the mass spends on the span, L/v, in seconds.
    pub fn crossing_time_s(&self) -> f64 {
        self.beam.length_m / self.moving_mass.speed_m_per_s
    }

    /// Total simulated time in seconds: L/v plus the free-vibration tail when a mass
    /// crosses, else `time.duration_s`.
    pub fn duration_s(&self) -> f64 {
        if self.crossing() {
            self.crossing_time_s() + self.time.free_vibration_s
        } else {
            self.time.duration_s
        }
    }
}
