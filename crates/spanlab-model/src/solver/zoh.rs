//! The paper's frozen-step scheme solved exactly with a matrix exponential.

use crate::error::ModelError;
use crate::linalg::{self, ExpScratch};
use crate::system::{StateWork, System};

use super::Trajectory;

/// Mass position under Algorithm A1's rule: on the span (at x = v t) only while t < L/v.
pub(crate) fn frozen_position(system: &System, t: f64) -> Option<f64> {
    (system.load.mass_kg > 0.0 && t < system.crossing_time_s())
        .then_some(system.load.speed_m_per_s * t)
}

pub(crate) fn run(
    system: &System,
    dt: f64,
    steps: usize,
    traj: &mut Trajectory,
) -> Result<(), ModelError> {
    let n = system.n_dof();
    let dim = 2 * n + 1;
    let mut mats = system.matrices();
    let mut state = StateWork::new(n);
    let mut acc_state = StateWork::new(n);
    let ns = 2 * n;
    let (mut a, mut g) = (vec![0.0; ns * ns], vec![0.0; ns]);
    // Δt [[Ã, g], [0, 0]]: the constant load rides in the last column.
    let mut aug = vec![0.0; dim * dim];
    let mut exp = ExpScratch::new(dim);
    let mut frozen =
        |mats: &crate::system::Matrices, aug: &mut [f64], t: f64| -> Result<(), ModelError> {
            system.state_matrix(mats, &mut a, &mut g, &mut state, t)?;
            for i in 0..ns {
                for j in 0..ns {
                    aug[i * dim + j] = dt * a[i * ns + j];
                }
                aug[i * dim + ns] = dt * g[i];
            }
            Ok(())
        };

    system.assemble(None, &mut mats);
    frozen(&mats, &mut aug, 0.0)?;
    let free_prop = linalg::expm(&aug, dim);

    let mut y = vec![0.0; dim];
    system.balance(&traj.q[..n], &traj.qd[..n], &mut y);
    y[2 * n] = 1.0;
    let mut tmp = vec![0.0; dim];
    let mut qdd = vec![0.0; n];
    for k in 0..steps {
        let t = (k + 1) as f64 * dt;
        let x = frozen_position(system, t);
        system.assemble(x, &mut mats);
        if x.is_some() {
            frozen(&mats, &mut aug, t)?;
            linalg::expm_action(&aug, dim, &mut y, &mut exp);
        } else {
            linalg::matvec(&free_prop, &y, &mut tmp, dim);
            y.copy_from_slice(&tmp);
        }
        let row = (k + 1) * n;
        let (q, qd) = (&mut traj.q[row..row + n], &mut traj.qd[row..row + n]);
        system.unbalance(&y, q, qd);
        system.acceleration(
            &mats,
            &traj.q[row..row + n],
            &traj.qd[row..row + n],
            &mut qdd,
            &mut acc_state,
            t,
        )?;
        traj.qdd[row..row + n].copy_from_slice(&qdd);
    }
    Ok(())
}
