//! Time integration of M(t) q̈ + C(t) q̇ + K(t) q = F(t) behind one interface.
//!
//! Three methods share the system assembly ([`crate::system`]) and the output grid
//! t_k = k Δt, k = 0 … ⌈(L/v + t_free)/Δt⌉, starting from rest (or a given state) at t = 0:
//!
//! - [`SolverKind::Default`]: a fourth-order Magnus integrator of the true, continuously
//!   time-varying system (two Gauss–Legendre points per sub-step, the exponential applied by
//!   a scaled Taylor series), with the mass leaving exactly at t = L/v. It integrates
//!   e = q − z_s, the departure from the quasi-static deflection z_s = K₀⁻¹ M g φ(v t), whose
//!   forcing is tiny and smooth; that forcing is integrated exactly against the step's
//!   exponential (φ-functions). Its accuracy is set by [`SolverOptions::substeps`]: at the
//!   automatic ⌈ω_max Δt⌉ sub-steps (2 for the paper case), halving the step changes the
//!   accelerations by about 1.5e-7 of their peak. Systems of up to six degrees of freedom
//!   run on fixed-size arrays (`magnus_fixed`), larger ones on the general path; a test
//!   holds the two together.
//! - [`SolverKind::Zoh`]: the paper's frozen-step physics (Algorithm A1: advance t, evaluate
//!   M, C, K, F with the mass at x = v t, no mass once t ≥ L/v, hold them over the step),
//!   solved exactly by a matrix exponential.
//! - [`SolverKind::Paper`]: the same frozen steps solved as the paper does: the Laplace-domain
//!   system (eq. 11) inverted at t = Δt by Talbot's method, in f64 complex arithmetic.
//!
//! With no mass crossing (`moving_mass.mass_kg = 0`) the structure is time-invariant and the
//! default solver steps it exactly under its point forces (`forced`: ambient forces linearly
//! interpolated between their samples, blows as velocity jumps or half-sines); with a mass
//! crossing, the forces join the Magnus integrator's load. The `zoh` and `paper` solvers
//! reproduce the paper's crossing alone: they refuse point forces.

mod forced;
mod magnus;
mod magnus_fixed;
mod talbot;
mod zoh;

use serde::{Deserialize, Serialize};

use crate::error::ModelError;
use crate::response::Response;
use crate::scenario::Scenario;
use crate::system::System;

/// Which integration method to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum SolverKind {
    /// Converged Magnus-4 integrator of the continuously time-varying system.
    #[default]
    Default,
    /// Frozen-step (zero-order-hold) matrix exponential: the paper's scheme, solved exactly.
    Zoh,
    /// The paper's own method: frozen steps, Laplace domain, Talbot inversion.
    Paper,
}

/// Solver settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SolverOptions {
    /// Method.
    pub method: SolverKind,
    /// Magnus sub-steps per output step for the default solver; 0 picks ⌈ω_max Δt⌉ (at most
    /// one radian of the fastest mode per sub-step). Error falls as substeps⁻⁴, cost rises
    /// linearly: for the paper case 1 sub-step changes by 3e-6 of peak on halving, 2 by
    /// 1.5e-7, 4 by 9e-9.
    pub substeps: usize,
    /// Talbot contour nodes for the `paper` solver; 0 picks 20 (more for stiff systems, up to
    /// 28, past which double precision cannot hold 1e-9).
    pub talbot_nodes: usize,
    /// Which series the response carries (not a configuration key: a caller's choice).
    #[serde(skip)]
    pub fields: ResponseFields,
}

/// The series a [`Response`] carries besides the generalised coordinates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ResponseFields {
    /// Every series: the stations' displacement, velocity and acceleration, each TMD's
    /// relative and total motion, force and energies, the point forces.
    #[default]
    All,
    /// Only what [`Response::channels`] reads: the stations' and the TMDs' total
    /// accelerations. The other series are left empty (a sweep that only measures).
    Channels,
}

impl Default for SolverOptions {
    fn default() -> Self {
        Self {
            method: SolverKind::Default,
            substeps: 0,
            talbot_nodes: 0,
            fields: ResponseFields::All,
        }
    }
}

impl SolverOptions {
    /// The default solver with `substeps` Magnus sub-steps per output step.
    pub fn with_substeps(substeps: usize) -> Self {
        Self {
            substeps,
            ..Self::default()
        }
    }

    /// Options for one method with its automatic accuracy settings.
    pub fn with_method(method: SolverKind) -> Self {
        Self {
            method,
            ..Self::default()
        }
    }
}

/// A state to start from instead of rest: q and q̇ for all N + J degrees of freedom.
#[derive(Debug, Clone, PartialEq)]
pub struct InitialState {
    /// Generalised displacements [q_1 … q_N, u_r1 … u_rJ].
    pub q: Vec<f64>,
    /// Generalised velocities.
    pub qd: Vec<f64>,
}

/// Raw trajectories on the output grid, row-major `[time][dof]`.
#[derive(Debug, Clone)]
pub(crate) struct Trajectory {
    pub time_s: Vec<f64>,
    pub q: Vec<f64>,
    pub qd: Vec<f64>,
    pub qdd: Vec<f64>,
}

impl Trajectory {
    fn new(n_t: usize, n: usize, dt: f64) -> Self {
        Self {
            time_s: (0..n_t).map(|k| k as f64 * dt).collect(),
            q: vec![0.0; n_t * n],
            qd: vec![0.0; n_t * n],
            qdd: vec![0.0; n_t * n],
        }
    }
}

/// Number of steps after t = 0: the paper's `while t < t_b + t_f: t += dt`.
pub(crate) fn step_count(duration_s: f64, dt_s: f64) -> usize {
    ((duration_s / dt_s) - 1e-9).ceil().max(0.0) as usize
}

/// Simulates the scenario from rest.
pub fn simulate(scenario: &Scenario, options: &SolverOptions) -> Result<Response, ModelError> {
    simulate_from(scenario, options, None)
}

/// Simulates the scenario from `initial` (rest when None).
pub fn simulate_from(
    scenario: &Scenario,
    options: &SolverOptions,
    initial: Option<&InitialState>,
) -> Result<Response, ModelError> {
    let mut system = System::new(scenario)?;
    system.synthesise_ambient(scenario);
    let n = system.n_dof();
    let (q0, qd0) = match initial {
        Some(s) => {
            if s.q.len() != n || s.qd.len() != n {
                return Err(ModelError::InitialState {
                    expected: n,
                    got: s.q.len().min(s.qd.len()),
                });
            }
            (s.q.clone(), s.qd.clone())
        }
        None => (vec![0.0; n], vec![0.0; n]),
    };
    let dt = scenario.time.dt_s;
    let steps = step_count(scenario.duration_s(), dt);
    let mut traj = Trajectory::new(steps + 1, n, dt);
    traj.q[..n].copy_from_slice(&q0);
    traj.qd[..n].copy_from_slice(&qd0);
    if system.forcing.is_active() && options.method != SolverKind::Default {
        return Err(ModelError::field(
            "solver.method",
            format!("{:?}", options.method).to_lowercase(),
            "the zoh and paper solvers reproduce the paper's crossing alone: ambient forces and \
             blows need solver.method = \"default\"",
        ));
    }
    if !scenario.crossing() && options.method == SolverKind::Default {
        forced::run(&system, dt, steps, &mut traj)?;
        return Ok(Response::from_trajectory(scenario, &system, options, traj));
    }
    start_blows(&system, &mut traj);
    initial_acceleration(&system, &mut traj)?;
    match options.method {
        SolverKind::Default => magnus::run(&system, dt, steps, options.substeps, &mut traj)?,
        SolverKind::Zoh => zoh::run(&system, dt, steps, &mut traj)?,
        SolverKind::Paper => talbot::run(&system, dt, steps, options.talbot_nodes, &mut traj)?,
    }
    Ok(Response::from_trajectory(scenario, &system, options, traj))
}

/// Ideal impulses at t = 0: the initial velocities jump by M(0)⁻¹ B I.
fn start_blows(system: &System, traj: &mut Trajectory) {
    let n = system.n_dof();
    let np = system.forcing.points.len();
    let (mut bcol, mut dq) = (vec![0.0; n], vec![0.0; n]);
    let h = system.forcing.input.dt_s;
    for (col, imp) in system.forcing.input.jumps_near(0.0, h) {
        for i in 0..n {
            bcol[i] = system.forcing.b[i * np + col] * imp;
        }
        system.solve_mass(system.mass_position_m(0.0), &bcol, &mut dq);
        for i in 0..n {
            traj.qd[i] += dq[i];
        }
    }
}

/// Acceleration at t = 0, the mass at x = 0 (the same for every solver: at t = 0 the
/// continuous model and Algorithm A1's rule agree), with the point forces at t = 0.
fn initial_acceleration(system: &System, traj: &mut Trajectory) -> Result<(), ModelError> {
    let n = system.n_dof();
    let mut mats = system.matrices();
    system.assemble(system.mass_position_m(0.0), &mut mats);
    if system.forcing.is_active() {
        let mut u = vec![0.0; system.forcing.points.len()];
        let mut fu = vec![0.0; n];
        system.forcing.generalised(0.0, &mut u, &mut fu);
        mats.f.iter_mut().zip(&fu).for_each(|(f, e)| *f += e);
    }
    let mut ws = crate::system::StateWork::new(n);
    let (q, rest) = (&traj.q[..n], &traj.qd[..n]);
    let mut qdd = vec![0.0; n];
    system.acceleration(&mats, q, rest, &mut qdd, &mut ws, 0.0)?;
    traj.qdd[..n].copy_from_slice(&qdd);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::LoadModel;

    /// The fixed-size Magnus path and the general-size one compute the same trajectory.
    #[test]
    fn fixed_size_magnus_matches_the_general_path() {
        for (model, rough, forced) in [
            (LoadModel::Mass, 0.0, false),
            (LoadModel::Mass, 2e-6, false),
            (LoadModel::Force, 0.0, false),
            (LoadModel::Mass, 0.0, true),
        ] {
            let mut s = Scenario::default();
            s.moving_mass.model = model;
            s.roughness.rms_m = rough;
            s.moving_mass.speed_m_per_s = 2.0;
            if forced {
                // Ambient forces and a blow during the crossing: M(t)⁻¹ B u(t) both ways.
                s.ambient = crate::Ambient {
                    psd_n2_per_hz: 5.0,
                    positions_m: vec![1.0, 4.0],
                    ..crate::Ambient::default()
                };
                s.impulses = vec![crate::Impulse {
                    position_m: Some(2.0),
                    point: None,
                    impulse_n_s: 3.0,
                    at_s: 1.2345,
                    duration_s: None,
                }];
            }
            let mut system = System::new(&s).expect("system");
            system.synthesise_ambient(&s);
            let n = system.n_dof();
            let dt = s.time.dt_s;
            let steps = step_count(s.duration_s(), dt);
            let run = |general: bool| {
                let mut traj = Trajectory::new(steps + 1, n, dt);
                initial_acceleration(&system, &mut traj).expect("init");
                if general {
                    magnus::run_general(&system, dt, steps, 0, &mut traj).expect("general");
                } else {
                    magnus::run(&system, dt, steps, 0, &mut traj).expect("fixed");
                }
                traj
            };
            let (a, b) = (run(false), run(true));
            for (x, y) in [(&a.q, &b.q), (&a.qd, &b.qd), (&a.qdd, &b.qdd)] {
                let scale = y.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                let diff = x
                    .iter()
                    .zip(y.iter())
                    .fold(0.0f64, |m, (p, q)| m.max((p - q).abs()));
                assert!(
                    diff <= 1e-11 * scale,
                    "{model:?} {rough}: {diff} of {scale}"
                );
            }
        }
    }
}
