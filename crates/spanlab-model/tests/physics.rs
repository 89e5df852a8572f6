//! Physics checks of spanlab-model, each against something independent of the code under
//! test: closed forms, the paper's tables, a conservation law, or another solver.

use std::f64::consts::PI;

use spanlab_model::{
    InitialState, LoadModel, Response, Scenario, SolverKind, SolverOptions, Station, System,
    design_table, frozen_modes, simulate, simulate_from,
};

fn peak(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m, x| m.max(x.abs()))
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).fold(0.0, |m, (x, y)| m.max((x - y).abs()))
}

/// Largest station-acceleration difference between two runs, relative to the first's peak.
fn rel_acc_diff(a: &Response, b: &Response) -> f64 {
    a.stations
        .iter()
        .zip(&b.stations)
        .map(|(p, q)| {
            max_diff(&p.acceleration_m_per_s2, &q.acceleration_m_per_s2)
                / peak(&p.acceleration_m_per_s2)
        })
        .fold(0.0, f64::max)
}

fn paper_case() -> Scenario {
    let mut s = Scenario::default();
    s.time.free_vibration_s = 1.5;
    s
}

/// A bare, undamped beam under a moving force (the classical Frýba problem).
fn moving_force(modes: usize, alpha: f64, dt_s: f64) -> Scenario {
    let mut s = Scenario::default();
    s.tmds.clear();
    s.beam.modes = modes;
    s.beam.damping_ratios = vec![0.0];
    s.moving_mass.model = LoadModel::Force;
    let f1 = frozen_modes(&s, None, false).expect("modes").frequencies_hz[0];
    s.moving_mass.speed_m_per_s = alpha * 2.0 * f1 * s.beam.length_m;
    s.time.dt_s = dt_s;
    s.time.free_vibration_s = 4.0 / f1;
    s.stations = vec![Station {
        name: "mid".into(),
        position_m: s.beam.length_m / 2.0,
    }];
    s
}

fn static_midspan_m(s: &Scenario) -> f64 {
    let p = s.moving_mass.mass_kg * s.moving_mass.gravity_m_per_s2;
    p * s.beam.length_m.powi(3) / (48.0 * s.beam.youngs_modulus_pa * s.beam.second_moment_m4)
}

#[test]
fn bare_beam_frequencies_follow_the_closed_form() {
    let mut s = Scenario::default();
    s.beam.modes = 4;
    let got = frozen_modes(&s, None, false).expect("eigen");
    let b = &s.beam;
    let c = (b.youngs_modulus_pa * b.second_moment_m4 / (b.density_kg_per_m3 * b.area_m2)).sqrt();
    for (i, f) in got.frequencies_hz.iter().enumerate() {
        let want = ((i + 1) as f64 * PI / b.length_m).powi(2) * c / (2.0 * PI);
        assert!(
            (f - want).abs() < 1e-9 * want,
            "mode {}: {f} vs {want}",
            i + 1
        );
    }
    // The paper: f1 = 9.80 Hz, f2 about 39 Hz (spanlab eigen: 9.79 and 39.2).
    assert!((got.frequencies_hz[0] - 9.79).abs() < 0.01);
    assert!((got.frequencies_hz[1] - 39.2).abs() < 0.05);
}

#[test]
fn tmd_splits_the_fundamental_as_the_two_dof_invariants_say() {
    let mut s = Scenario::default();
    s.beam.modes = 1;
    s.beam.damping_ratios = vec![0.0];
    s.tmds[0].damping_ratio = 0.0;
    let bare = frozen_modes(&s, None, false).expect("eigen");
    let with = frozen_modes(&s, None, true).expect("eigen");
    let fs = bare.frequencies_hz[0];
    let t = &s.tmds[0];
    let ft = t.omega_rad_per_s() / (2.0 * PI);
    let beam_mass = s.beam.density_kg_per_m3 * s.beam.area_m2 * s.beam.length_m;
    let mu = t.mass_kg * 2.0 / beam_mass * (PI * t.position_m / s.beam.length_m).sin().powi(2);
    let (lo, hi) = (with.frequencies_hz[0], with.frequencies_hz[1]);
    assert!((lo * hi - fs * ft).abs() < 1e-9 * fs * ft);
    let sum2 = fs * fs + (1.0 + mu) * ft * ft;
    assert!((lo * lo + hi * hi - sum2).abs() < 1e-9 * sum2);
    assert!((mu - 0.47).abs() < 0.01, "modal mass ratio {mu}");
    // The paper's two-mode case: about 7 and 14 Hz (7.1 and 14.4).
    let paper = frozen_modes(&Scenario::default(), None, true).expect("eigen");
    assert!((paper.frequencies_hz[0] - 7.1).abs() < 0.1);
    assert!((paper.frequencies_hz[1] - 14.4).abs() < 0.1);
    assert!((paper.frequencies_hz[2] - 39.2).abs() < 0.1);
}

#[test]
fn heavy_mass_lowers_the_frozen_fundamental_most_at_midspan() {
    let s = Scenario::default();
    let f = |x: f64| {
        frozen_modes(&s, Some(x), false)
            .expect("eigen")
            .frequencies_hz[0]
    };
    let (ends, mid) = (f(0.0), f(s.beam.length_m / 2.0));
    assert!((ends - 9.7938).abs() < 1e-3);
    // Rayleigh quotient of mode 1 with an added point mass M φ₁(L/2)² at midspan.
    let beam_mass = s.beam.density_kg_per_m3 * s.beam.area_m2 * s.beam.length_m;
    let rayleigh = ends / (1.0 + s.moving_mass.mass_kg * 2.0 / beam_mass).sqrt();
    assert!(
        mid < ends && (mid - rayleigh).abs() < 0.02 * rayleigh,
        "{mid} vs {rayleigh}"
    );
}

#[test]
fn slowly_moving_force_traces_the_static_influence_line() {
    let mut s = moving_force(5, 0.0, 1.0 / 64.0);
    s.moving_mass.speed_m_per_s = 0.1;
    s.beam.damping_ratios = vec![0.02];
    let r = simulate(&s, &SolverOptions::default()).expect("simulate");
    let l = s.beam.length_m;
    let ei = s.beam.youngs_modulus_pa * s.beam.second_moment_m4;
    let p = s.moving_mass.mass_kg * s.moving_mass.gravity_m_per_s2;
    let w = &r.stations[0].displacement_m;
    let mut checked = 0;
    for (k, &x) in r.mass_position_m.iter().enumerate() {
        if !(x > 0.5 && x <= l / 2.0) || k % 40 != 0 {
            continue;
        }
        let want = p * x * (3.0 * l * l - 4.0 * x * x) / (48.0 * ei);
        assert!(
            (w[k] - want).abs() < 3e-3 * static_midspan_m(&s),
            "x = {x}: {} vs {want}",
            w[k]
        );
        checked += 1;
    }
    assert!(checked > 10);
}

#[test]
fn moving_force_history_matches_the_one_mode_closed_form() {
    let alpha = 0.62;
    let s = moving_force(1, alpha, 1e-4);
    let r = simulate(&s, &SolverOptions::default()).expect("simulate");
    let sys = System::new(&s).expect("system");
    let omega = sys.modes.omega_rad_per_s()[0];
    let big_omega = alpha * omega;
    let st1 = 2.0 * s.moving_mass.mass_kg * s.moving_mass.gravity_m_per_s2
        / (s.beam.density_kg_per_m3 * s.beam.area_m2 * s.beam.length_m * omega * omega);
    let t_b = s.beam.length_m / s.moving_mass.speed_m_per_s;
    let mut worst: f64 = 0.0;
    for (k, &t) in r.time_s.iter().enumerate() {
        if t > t_b {
            break;
        }
        let want =
            st1 / (1.0 - alpha * alpha) * ((big_omega * t).sin() - alpha * (omega * t).sin());
        worst = worst.max((r.stations[0].displacement_m[k] - want).abs());
    }
    assert!(worst < 1e-8 * st1, "worst {worst} of {st1}");
}

#[test]
fn moving_force_amplification_peaks_near_1_74_at_alpha_0_62() {
    let alphas = [0.45, 0.55, 0.6, 0.62, 0.65, 0.7, 0.8];
    let dafs: Vec<f64> = alphas
        .iter()
        .map(|&a| {
            let s = moving_force(3, a, 2e-5);
            let r = simulate(&s, &SolverOptions::default()).expect("simulate");
            peak(&r.stations[0].displacement_m) / static_midspan_m(&s)
        })
        .collect();
    let (imax, dmax) = dafs
        .iter()
        .enumerate()
        .fold((0, 0.0), |b, (i, &d)| if d > b.1 { (i, d) } else { b });
    assert!((1.72..1.77).contains(&dmax), "peak DAF {dmax} ({dafs:?})");
    assert!(
        (0.55..=0.7).contains(&alphas[imax]),
        "at alpha {}",
        alphas[imax]
    );
}

#[test]
fn at_alpha_one_third_no_free_vibration_is_left() {
    let residual = |alpha: f64| {
        let s = moving_force(1, alpha, 1e-4);
        let r = simulate(&s, &SolverOptions::default()).expect("simulate");
        let t_b = r.crossing_time_s;
        let tail: Vec<f64> = r
            .time_s
            .iter()
            .zip(&r.stations[0].displacement_m)
            .filter(|(t, _)| **t > t_b)
            .map(|(_, w)| *w)
            .collect();
        peak(&tail) / static_midspan_m(&s)
    };
    let cancelled = residual(1.0 / 3.0);
    let other = residual(0.4);
    assert!(cancelled < 1e-5, "residual at 1/3: {cancelled}");
    assert!(other > 0.5, "residual at 0.4: {other}");
}

#[test]
fn undamped_free_system_conserves_energy() {
    let mut s = Scenario::default();
    s.beam.damping_ratios = vec![0.0];
    s.tmds[0].damping_ratio = 0.0;
    s.moving_mass.mass_kg = 0.0;
    s.time.free_vibration_s = 10.0;
    let q0 = vec![1e-3, -4e-4, 2e-3];
    let init = InitialState {
        q: q0.clone(),
        qd: vec![0.05, 0.0, -0.1],
    };
    let sys = System::new(&s).expect("system");
    let mut mats = sys.matrices();
    sys.assemble(None, &mut mats);
    for method in [SolverKind::Default, SolverKind::Zoh, SolverKind::Paper] {
        let r = simulate_from(&s, &SolverOptions::with_method(method), Some(&init)).expect("run");
        let n = r.n_dof;
        let energy = |k: usize| {
            let (q, qd) = (&r.q[k * n..(k + 1) * n], &r.qd[k * n..(k + 1) * n]);
            let mut e = 0.0;
            for i in 0..n {
                for j in 0..n {
                    e += 0.5 * qd[i] * mats.m[i * n + j] * qd[j]
                        + 0.5 * q[i] * mats.k[i * n + j] * q[j];
                }
            }
            e
        };
        let e0 = energy(0);
        let drift = (0..r.time_s.len())
            .map(|k| (energy(k) - e0).abs())
            .fold(0.0, f64::max);
        assert!(drift < 1e-9 * e0, "{method:?}: drift {drift} of {e0}");
    }
}

#[test]
fn tmd_energy_flow_balances_stored_plus_dissipated() {
    let r = simulate(&paper_case(), &SolverOptions::default()).expect("simulate");
    let t = &r.tmds[0];
    let scale = peak(&t.stored_energy_j);
    for k in (0..r.time_s.len()).step_by(50) {
        let absorbed = -t.energy_flow_j[k];
        let held = t.stored_energy_j[k] + t.dissipated_energy_j[k];
        assert!(
            (absorbed - held).abs() < 2e-2 * scale,
            "t = {}: {absorbed} vs {held}",
            r.time_s[k]
        );
    }
    assert!(*t.dissipated_energy_j.last().expect("samples") > 0.0);
}

#[test]
fn zoh_agrees_with_the_papers_talbot_method() {
    let s = paper_case();
    let zoh = simulate(&s, &SolverOptions::with_method(SolverKind::Zoh)).expect("zoh");
    let paper = simulate(&s, &SolverOptions::with_method(SolverKind::Paper)).expect("paper");
    let rel = rel_acc_diff(&zoh, &paper);
    assert!(rel < 1e-9, "zoh vs paper: {rel:e}");
    let q = |r: &Response| r.dof_series(&r.q, 0);
    assert!(max_diff(&q(&zoh), &q(&paper)) < 1e-9 * peak(&q(&zoh)));
}

#[test]
fn default_solver_is_converged_at_its_shipped_accuracy() {
    let s = paper_case();
    let shipped = simulate(&s, &SolverOptions::default()).expect("default");
    let halved = simulate(&s, &SolverOptions::with_substeps(4)).expect("halved");
    let rel = rel_acc_diff(&halved, &shipped);
    assert!(
        rel < 1e-6,
        "halving the step changed accelerations by {rel:e} of peak"
    );
}

#[test]
fn default_solver_matches_a_naive_rk4_reference() {
    // Classical RK4 on M(t) q̈ = F − C q̇ − K q with 256 steps per output step, built from the
    // public assembly only: an independent integrator of the same equations.
    let s = paper_case();
    let sys = System::new(&s).expect("system");
    let n = sys.n_dof();
    let dt = s.time.dt_s;
    let sub = 256;
    let h = dt / sub as f64;
    let mut mats = sys.matrices();
    let mut rhs = |t: f64, y: &[f64], out: &mut [f64]| {
        sys.assemble(sys.mass_position_m(t), &mut mats);
        let m = nalgebra::DMatrix::from_row_slice(n, n, &mats.m);
        let mut b = nalgebra::DVector::from_column_slice(&mats.f);
        for i in 0..n {
            for j in 0..n {
                b[i] -= mats.c[i * n + j] * y[n + j] + mats.k[i * n + j] * y[j];
            }
        }
        let a = m.lu().solve(&b).expect("solve");
        out[..n].copy_from_slice(&y[n..]);
        out[n..].copy_from_slice(a.as_slice());
    };
    let steps = (4.0 / dt) as usize; // the first 4 s, through the entry transient
    let mut y = vec![0.0; 2 * n];
    let mut reference = vec![0.0];
    let phi = sys.modes.phi_at(2.70);
    let (mut k1, mut k2, mut k3, mut k4, mut tmp) = (
        vec![0.0; 2 * n],
        vec![0.0; 2 * n],
        vec![0.0; 2 * n],
        vec![0.0; 2 * n],
        vec![0.0; 2 * n],
    );
    for k in 0..steps {
        for j in 0..sub {
            let t = k as f64 * dt + j as f64 * h;
            rhs(t, &y, &mut k1);
            tmp.iter_mut()
                .zip(&y)
                .zip(&k1)
                .for_each(|((o, a), b)| *o = a + 0.5 * h * b);
            rhs(t + 0.5 * h, &tmp, &mut k2);
            tmp.iter_mut()
                .zip(&y)
                .zip(&k2)
                .for_each(|((o, a), b)| *o = a + 0.5 * h * b);
            rhs(t + 0.5 * h, &tmp, &mut k3);
            tmp.iter_mut()
                .zip(&y)
                .zip(&k3)
                .for_each(|((o, a), b)| *o = a + h * b);
            rhs(t + h, &tmp, &mut k4);
            for i in 0..2 * n {
                y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
        }
        let t = (k + 1) as f64 * dt;
        rhs(t, &y, &mut k1);
        reference.push(phi.iter().zip(&k1[n..]).map(|(p, a)| p * a).sum());
    }
    let r = simulate(&s, &SolverOptions::default()).expect("default");
    let got = &r.stations[0].acceleration_m_per_s2[..reference.len()];
    let rel = max_diff(got, &reference) / peak(&reference);
    assert!(rel < 1e-6, "default vs RK4: {rel:e}");
}

#[test]
fn papers_frozen_scheme_is_first_order_and_far_from_converged() {
    let s = paper_case();
    let converged = simulate(&s, &SolverOptions::with_substeps(4)).expect("converged");
    let zoh = simulate(&s, &SolverOptions::with_method(SolverKind::Zoh)).expect("zoh");
    let err = rel_acc_diff(&converged, &zoh);
    assert!(
        err > 0.1,
        "the paper's scheme at 1/128 s is off by {err:.3} of peak"
    );
    // Halve and quarter the frozen step: the error (at the shared output times) halves.
    let err_at = |factor: usize| {
        let mut fine = s.clone();
        fine.time.dt_s = s.time.dt_s / factor as f64;
        let z = simulate(&fine, &SolverOptions::with_method(SolverKind::Zoh)).expect("zoh");
        let mut fine_ref = simulate(&fine, &SolverOptions::with_substeps(2)).expect("ref");
        fine_ref.stations.truncate(1);
        let a = &z.stations[0].acceleration_m_per_s2;
        let b = &fine_ref.stations[0].acceleration_m_per_s2;
        max_diff(a, b) / peak(b)
    };
    let (e2, e4, e8) = (err_at(2), err_at(4), err_at(8));
    for (coarse, fine) in [(e2, e4), (e4, e8)] {
        let ratio = coarse / fine;
        assert!(
            (1.6..2.5).contains(&ratio),
            "first order expected: {e2:e} {e4:e} {e8:e}"
        );
    }
}

#[test]
fn more_modes_converge_for_the_paper_case() {
    let metric = |modes: usize| {
        let mut s = paper_case();
        s.beam.modes = modes;
        let r = simulate(&s, &SolverOptions::default()).expect("simulate");
        (r.stations[0].energy_metric(), r.stations[1].energy_metric())
    };
    let (m2, m4, m8) = (metric(2), metric(4), metric(8));
    let rel = |a: f64, b: f64| (a - b).abs() / b;
    assert!(rel(m4.0, m8.0) < rel(m2.0, m8.0) + 1e-12);
    assert!(
        rel(m4.0, m8.0) < 0.05 && rel(m4.1, m8.1) < 0.05,
        "{m2:?} {m4:?} {m8:?}"
    );
}

#[test]
fn talbot_refuses_systems_it_cannot_resolve_and_names_the_fix() {
    let mut s = paper_case();
    s.beam.modes = 8;
    let e = simulate(&s, &SolverOptions::with_method(SolverKind::Paper)).expect_err("too stiff");
    assert!(e.to_string().contains("--solver zoh"), "{e}");
}

#[test]
fn den_hartog_as_printed_reproduces_table_3() {
    let s = Scenario::default();
    let beam_mass = s.beam.density_kg_per_m3 * s.beam.area_m2 * s.beam.length_m;
    let f1 = frozen_modes(&s, None, false).expect("eigen").frequencies_hz[0];
    let rows = design_table(s.tmds[0].mass_kg / beam_mass, f1, 0.0021, s.tmds[0].mass_kg);
    let dh = &rows[0];
    let sig3 = |a: f64, b: f64| ((a - b) / b).abs() < 5e-3;
    assert!(sig3(dh.frequency_hz, 7.90) && sig3(dh.damping_ratio, 0.2692));
    assert!(
        sig3(dh.stiffness_n_per_m, 68.53e3),
        "{}",
        dh.stiffness_n_per_m
    );
    // The classical form gives 0.2172.
    assert!((rows[1].damping_ratio - 0.2172).abs() < 5e-4);
}

#[test]
fn invalid_scenarios_name_the_key_and_the_range() {
    let mut s = Scenario::default();
    s.tmds[0].position_m = 7.0;
    let e = s.validate().expect_err("outside");
    assert!(e.to_string().contains("tmds.0.position_m") && e.to_string().contains("0 < x <"));
    let mut s = Scenario::default();
    s.moving_mass.mass_kg = -1.0;
    assert!(
        s.validate()
            .expect_err("neg")
            .to_string()
            .contains("moving_mass.mass_kg")
    );
    let mut s = Scenario::default();
    s.tmds[0].frequency_hz = Some(10.0);
    assert!(
        s.validate()
            .expect_err("both")
            .to_string()
            .contains("not both")
    );
}
