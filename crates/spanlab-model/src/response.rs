//! Simulation outputs: modal trajectories, station and TMD channels, energy.

use serde::Serialize;

use crate::beam::Modes;
use crate::channel::{Channel, ChannelKind};
use crate::scenario::Scenario;
use crate::solver::{ResponseFields, SolverKind, SolverOptions, Trajectory};
use crate::system::System;

/// Response of the beam at one station.
#[derive(Debug, Clone, Serialize)]
pub struct StationResponse {
    /// Station name.
    pub name: String,
    /// Position x in metres (None: a modal structure's point of unknown position).
    pub position_m: Option<f64>,
    /// w(x, t) in metres (positive downwards).
    pub displacement_m: Vec<f64>,
    /// ẇ(x, t) in m/s.
    pub velocity_m_per_s: Vec<f64>,
    /// ẅ(x, t) in m/s².
    pub acceleration_m_per_s2: Vec<f64>,
}

impl StationResponse {
    /// The paper's energy metric Σ a² over the record, in (m/s²)².
    pub fn energy_metric(&self) -> f64 {
        self.acceleration_m_per_s2.iter().map(|a| a * a).sum()
    }
    /// Peak |a| in m/s².
    pub fn max_abs_acceleration(&self) -> f64 {
        max_abs(&self.acceleration_m_per_s2)
    }
}

/// Response of one TMD.
#[derive(Debug, Clone, Default, Serialize)]
pub struct TmdResponse {
    /// TMD name.
    pub name: String,
    /// Attachment point x in metres (None: a modal structure's point of unknown position).
    pub position_m: Option<f64>,
    /// u_r, displacement relative to the beam, in metres.
    pub relative_displacement_m: Vec<f64>,
    /// u̇_r in m/s.
    pub relative_velocity_m_per_s: Vec<f64>,
    /// ü_r in m/s².
    pub relative_acceleration_m_per_s2: Vec<f64>,
    /// Total displacement u = u_r + w(x_j) in metres.
    pub total_displacement_m: Vec<f64>,
    /// Total velocity u̇ = u̇_r + ẇ(x_j) in m/s.
    pub total_velocity_m_per_s: Vec<f64>,
    /// Total acceleration ü = ü_r + ẅ(x_j) in m/s² (what a sensor on the TMD reads).
    pub total_acceleration_m_per_s2: Vec<f64>,
    /// Contact force F_TMD = c u̇_r + k u_r in newtons (eq. 13).
    pub contact_force_n: Vec<f64>,
    /// E(t) = ∫₀ᵗ F_TMD ẇ(x_j) dτ in joules (eq. 12), trapezoidal on the output grid.
    /// With w and u_r positive downwards, −E(t) is the energy the TMD has taken from the beam.
    pub energy_flow_j: Vec<f64>,
    /// Mechanical energy held by the TMD, ½ m u̇² + ½ k u_r², in joules.
    pub stored_energy_j: Vec<f64>,
    /// Energy dissipated in the TMD's dashpot, ∫ c u̇_r² dτ, in joules (trapezoidal).
    pub dissipated_energy_j: Vec<f64>,
}

/// A point force acting on the structure (ambient, or a half-sine blow; ideal impulses are
/// instants and show as zero).
#[derive(Debug, Clone, Serialize)]
pub struct ForceResponse {
    /// Name, e.g. `ambient1`, `impulse1`.
    pub name: String,
    /// Position x in metres, if known.
    pub position_m: Option<f64>,
    /// The named point it acts at, if it was given by name.
    pub point: Option<String>,
    /// The force in N on the output grid (positive downwards).
    pub force_n: Vec<f64>,
}

/// Everything a simulation produces, on the output grid.
#[derive(Debug, Clone, Serialize)]
pub struct Response {
    /// Solver that produced the response.
    pub solver: SolverKind,
    /// Output times in seconds (t₀ = 0).
    pub time_s: Vec<f64>,
    /// Number of beam modes N.
    pub n_modes: usize,
    /// Generalised displacements `[time][dof]`, dof = [q_1 … q_N, u_r1 … u_rJ].
    pub q: Vec<f64>,
    /// Generalised velocities, same layout.
    pub qd: Vec<f64>,
    /// Generalised accelerations, same layout.
    pub qdd: Vec<f64>,
    /// Number of degrees of freedom N + J.
    pub n_dof: usize,
    /// Mass position x = v t in metres while it is on the span, NaN after.
    pub mass_position_m: Vec<f64>,
    /// Crossing time L/v in seconds.
    pub crossing_time_s: f64,
    /// Beam response per configured station.
    pub stations: Vec<StationResponse>,
    /// Response per TMD.
    pub tmds: Vec<TmdResponse>,
    /// The point forces, on the output grid.
    pub forces: Vec<ForceResponse>,
    /// The beam's modes, for the deflected shape anywhere on the span.
    #[serde(skip)]
    modes: Modes,
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m, x| m.max(x.abs()))
}

fn cumulative_trapezoid(y: &[f64], dt: f64) -> Vec<f64> {
    let mut out = Vec::with_capacity(y.len());
    let mut acc = 0.0;
    for (i, v) in y.iter().enumerate() {
        if i > 0 {
            acc += 0.5 * dt * (v + y[i - 1]);
        }
        out.push(acc);
    }
    out
}

impl Response {
    pub(crate) fn from_trajectory(
        scenario: &Scenario,
        system: &System,
        options: &SolverOptions,
        traj: Trajectory,
    ) -> Self {
        let solver = options.method;
        let all = options.fields == ResponseFields::All;
        let n = system.n_dof();
        let nm = system.n_modes();
        let n_t = traj.time_s.len();
        let field = |phi: &[f64], data: &[f64]| -> Vec<f64> {
            (0..n_t)
                .map(|k| system.beam_field(phi, &data[k * n..k * n + nm]))
                .collect()
        };
        // A series the caller did not ask for is left empty.
        let maybe = |phi: &[f64], data: &[f64]| if all { field(phi, data) } else { Vec::new() };
        let stations = scenario
            .output_stations()
            .into_iter()
            .map(|(name, place, position_m)| {
                // Validated places: a station's φ always resolves.
                let phi = system
                    .modes
                    .phi_of("stations", &place)
                    .unwrap_or_else(|_| vec![0.0; nm]);
                StationResponse {
                    name,
                    position_m,
                    displacement_m: maybe(&phi, &traj.q),
                    velocity_m_per_s: maybe(&phi, &traj.qd),
                    acceleration_m_per_s2: field(&phi, &traj.qdd),
                }
            })
            .collect();
        let np = system.forcing.points.len();
        let mut u = vec![0.0; np];
        let mut series = vec![Vec::with_capacity(n_t); np];
        if all && system.forcing.is_active() {
            for &t in &traj.time_s {
                system.forcing.forces_at(t, &mut u);
                for (s, v) in series.iter_mut().zip(&u) {
                    s.push(*v);
                }
            }
        }
        let forces = system
            .forcing
            .points
            .iter()
            .zip(series)
            .map(|(p, force_n)| ForceResponse {
                name: p.name.clone(),
                position_m: p.position_m,
                point: match &p.place {
                    crate::structure::Place::Point(n) => Some(n.clone()),
                    crate::structure::Place::At(_) => None,
                },
                force_n,
            })
            .collect();
        let dt = scenario.time.dt_s;
        let tmds = system
            .tmds
            .iter()
            .enumerate()
            .map(|(j, t)| {
                let col = |d: &[f64]| -> Vec<f64> { (0..n_t).map(|k| d[k * n + nm + j]).collect() };
                if !all {
                    // Only the total acceleration ü = ü_r + ẅ(x_j), what a sensor reads.
                    let wdd = field(&t.phi, &traj.qdd);
                    return TmdResponse {
                        name: t.name.clone(),
                        position_m: t.position_m,
                        total_acceleration_m_per_s2: (0..n_t)
                            .map(|k| traj.qdd[k * n + nm + j] + wdd[k])
                            .collect(),
                        ..TmdResponse::default()
                    };
                }
                let ur = col(&traj.q);
                let urd = col(&traj.qd);
                let urdd = col(&traj.qdd);
                let w = field(&t.phi, &traj.q);
                let wd = field(&t.phi, &traj.qd);
                let wdd = field(&t.phi, &traj.qdd);
                let force: Vec<f64> = ur
                    .iter()
                    .zip(&urd)
                    .map(|(u, ud)| t.damping_n_s_per_m * ud + t.stiffness_n_per_m * u)
                    .collect();
                let power: Vec<f64> = force.iter().zip(&wd).map(|(f, v)| f * v).collect();
                let total_v: Vec<f64> = urd.iter().zip(&wd).map(|(a, b)| a + b).collect();
                let stored = (0..n_t)
                    .map(|k| {
                        let v = total_v[k];
                        0.5 * t.mass_kg * v * v + 0.5 * t.stiffness_n_per_m * ur[k] * ur[k]
                    })
                    .collect();
                let diss_rate: Vec<f64> = urd.iter().map(|v| t.damping_n_s_per_m * v * v).collect();
                TmdResponse {
                    name: t.name.clone(),
                    position_m: t.position_m,
                    total_displacement_m: ur.iter().zip(&w).map(|(a, b)| a + b).collect(),
                    total_velocity_m_per_s: total_v,
                    total_acceleration_m_per_s2: urdd
                        .iter()
                        .zip(&wdd)
                        .map(|(a, b)| a + b)
                        .collect(),
                    relative_displacement_m: ur,
                    relative_velocity_m_per_s: urd,
                    relative_acceleration_m_per_s2: urdd,
                    contact_force_n: force,
                    energy_flow_j: cumulative_trapezoid(&power, dt),
                    stored_energy_j: stored,
                    dissipated_energy_j: cumulative_trapezoid(&diss_rate, dt),
                }
            })
            .collect();
        let t_b = system.crossing_time_s();
        let crossing = scenario.crossing();
        let mass_position_m = traj
            .time_s
            .iter()
            .map(|&t| {
                if crossing && t <= t_b {
                    system.load.speed_m_per_s * t
                } else {
                    f64::NAN
                }
            })
            .collect();
        Self {
            solver,
            time_s: traj.time_s,
            n_modes: nm,
            q: traj.q,
            qd: traj.qd,
            qdd: traj.qdd,
            n_dof: n,
            mass_position_m,
            crossing_time_s: t_b,
            stations,
            tmds,
            forces,
            modes: system.modes.clone(),
        }
    }

    /// Whether the structure is the beam (its deflected shape is then known anywhere on the
    /// span, for drawings).
    pub fn is_beam(&self) -> bool {
        self.modes.is_beam()
    }

    /// The beam's deflection w(x, t_k) = Σ φ_i(x) q_i(t_k) in metres (positive downwards) at
    /// `x_m` and output sample `frame`.
    pub fn deflection_at(&self, x_m: f64, frame: usize) -> f64 {
        let row = &self.q[frame * self.n_dof..frame * self.n_dof + self.n_modes];
        self.modes
            .phi_at(x_m)
            .iter()
            .zip(row)
            .map(|(p, q)| p * q)
            .sum()
    }

    /// The beam's deflected shape at `xs_m` for output sample `frame` (the mode shapes at
    /// the points given once, as `phis[point][mode]` from [`Response::shapes_at`]).
    pub fn deflected_shape(&self, phis: &[Vec<f64>], frame: usize) -> Vec<f64> {
        let row = &self.q[frame * self.n_dof..frame * self.n_dof + self.n_modes];
        phis.iter()
            .map(|p| p.iter().zip(row).map(|(a, b)| a * b).sum())
            .collect()
    }

    /// The mode shapes φ_i(x) at each of `xs_m`, for [`Response::deflected_shape`].
    pub fn shapes_at(&self, xs_m: &[f64]) -> Vec<Vec<f64>> {
        xs_m.iter().map(|x| self.modes.phi_at(*x)).collect()
    }

    /// One generalised coordinate over time (`dof` < N + J) from `q`, `qd` or `qdd`.
    pub fn dof_series(&self, data: &[f64], dof: usize) -> Vec<f64> {
        data.iter().skip(dof).step_by(self.n_dof).copied().collect()
    }

    /// The acceleration channels in output order: each station's, then each TMD's total
    /// acceleration ü = ü_r + ẅ(x_j), typed with their kind and position.
    pub fn channels(&self) -> Vec<Channel> {
        let stations = self.stations.iter().map(|s| {
            (
                ChannelKind::Station,
                &s.name,
                s.position_m,
                &s.acceleration_m_per_s2,
            )
        });
        let tmds = self.tmds.iter().map(|t| {
            (
                ChannelKind::TmdMass,
                &t.name,
                t.position_m,
                &t.total_acceleration_m_per_s2,
            )
        });
        stations
            .chain(tmds)
            .map(|(kind, name, x, a)| Channel::new(name, kind, x, a.clone()))
            .collect()
    }
}
