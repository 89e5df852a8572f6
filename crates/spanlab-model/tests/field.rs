//! The field excitations and modal structures: the record lengths and a clear error for
//! each bad input (their closed-form checks, `validation::field`, are asserted with the
//! others in physics.rs).

use spanlab_model::validation::field::{as_modal, field_beam};
use spanlab_model::{
    Ambient, Impulse, ModelError, ResponseFields, Scenario, SolverKind, SolverOptions, simulate,
};

#[test]
fn with_no_mass_crossing_a_record_lasts_its_duration() {
    let mut s = field_beam(true, 7.5);
    s.ambient = Ambient {
        psd_n2_per_hz: 1.0,
        positions_m: vec![2.0],
        ..Ambient::default()
    };
    let r = simulate(&s, &SolverOptions::default()).expect("simulate");
    assert_eq!(r.time_s.len(), (7.5 * 128.0) as usize + 1);
    assert!(r.mass_position_m.iter().all(|x| x.is_nan()));
    // The force is recorded and its level is the PSD's: variance ∫G df over 1–50 Hz.
    let f = &r.forces[0].force_n;
    let var = f.iter().map(|v| v * v).sum::<f64>() / f.len() as f64;
    assert!((var / 49.0 - 1.0).abs() < 0.25, "variance {var}");
}

/// A blow at rest: before it nothing moves, after it the structure rings.
#[test]
fn a_hammer_blow_sets_a_structure_at_rest_ringing() {
    let mut s = field_beam(false, 3.0);
    s.impulses = vec![Impulse {
        position_m: Some(2.0),
        point: None,
        impulse_n_s: 10.0,
        at_s: 1.0,
        duration_s: Some(0.005),
    }];
    let r = simulate(&s, &SolverOptions::default()).expect("simulate");
    let a = &r.stations[0].acceleration_m_per_s2;
    assert!(a[..128].iter().all(|v| *v == 0.0));
    assert!(a[130..].iter().any(|v| v.abs() > 1e-3));
}

/// A blow during a crossing goes through the Magnus path: the response is the crossing's
/// plus the blow's (the system is linear), checked against the same blow's response
/// computed with the mass's inertia off (a moving force) in both runs.
#[test]
fn a_blow_during_a_crossing_adds_to_it() {
    let mut s = Scenario::default();
    s.moving_mass.model = spanlab_model::LoadModel::Force;
    let base = simulate(&s, &SolverOptions::default()).expect("crossing");
    let mut hit = s.clone();
    hit.impulses = vec![Impulse {
        position_m: Some(1.2),
        point: None,
        impulse_n_s: 5.0,
        at_s: 4.003,
        duration_s: None,
    }];
    let both = simulate(&hit, &SolverOptions::default()).expect("crossing and blow");
    // The blow alone on the structure with no mass (a moving force adds no inertia).
    let mut alone = hit.clone();
    alone.moving_mass.mass_kg = 0.0;
    alone.time.duration_s = s.duration_s();
    let blow = simulate(&alone, &SolverOptions::default()).expect("blow");
    let a = &both.stations[0].acceleration_m_per_s2;
    let b = &base.stations[0].acceleration_m_per_s2;
    let c = &blow.stations[0].acceleration_m_per_s2;
    let peak = c.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let worst = (0..a.len().min(c.len()))
        .map(|k| (a[k] - b[k] - c[k]).abs())
        .fold(0.0f64, f64::max);
    assert!(worst < 1e-6 * peak, "{worst} of {peak}");
    // Ambient forces during the crossing likewise.
    let mut amb = s.clone();
    amb.ambient = Ambient {
        psd_n2_per_hz: 1.0,
        positions_m: vec![1.1, 3.3],
        seed: 4,
        ..Ambient::default()
    };
    let both = simulate(&amb, &SolverOptions::default()).expect("crossing and ambient");
    let mut alone = amb.clone();
    alone.moving_mass.mass_kg = 0.0;
    alone.time.duration_s = s.duration_s();
    let forced = simulate(&alone, &SolverOptions::default()).expect("ambient");
    let a = &both.stations[1].acceleration_m_per_s2;
    let b = &base.stations[1].acceleration_m_per_s2;
    let c = &forced.stations[1].acceleration_m_per_s2;
    let peak = c.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let worst = (0..a.len().min(c.len()))
        .map(|k| (a[k] - b[k] - c[k]).abs())
        .fold(0.0f64, f64::max);
    assert!(worst < 1e-6 * peak, "ambient: {worst} of {peak}");
}

fn err(s: &Scenario) -> String {
    match simulate(s, &SolverOptions::default()) {
        Ok(_) => panic!("expected an error"),
        Err(e) => e.to_string(),
    }
}

fn expect(s: &Scenario, words: &[&str]) {
    let e = err(s);
    for w in words {
        assert!(e.contains(w), "`{w}` missing from: {e}");
    }
}

#[test]
fn bad_field_input_names_the_key_and_the_fix() {
    let ambient = |s: &mut Scenario| {
        s.ambient = Ambient {
            psd_n2_per_hz: 1.0,
            positions_m: vec![2.0],
            ..Ambient::default()
        }
    };
    // A modal structure with a moving mass.
    let mut s = as_modal(&field_beam(false, 2.0));
    s.moving_mass.mass_kg = 27.0;
    expect(&s, &["moving_mass.mass_kg", "needs the beam"]);
    // An unknown station name on a modal structure.
    let mut s = as_modal(&field_beam(false, 2.0));
    s.stations[0].name = "nowhere".into();
    expect(&s, &["stations.0.name", "not a point", "L1"]);
    // A shape of the wrong length.
    let mut s = as_modal(&field_beam(false, 2.0));
    s.structure.modes[0].shape.pop();
    expect(&s, &["structure.modes.0.shape", "one value per point"]);
    // A TMD at a position on a modal structure.
    let mut s = as_modal(&field_beam(true, 2.0));
    s.tmds[0].point = None;
    s.tmds[0].position_m = Some(2.0);
    expect(&s, &["tmds.0.position_m", "named points"]);
    // Negative and NaN PSD levels.
    let mut s = field_beam(false, 2.0);
    ambient(&mut s);
    s.ambient.psd_n2_per_hz = -1.0;
    expect(&s, &["ambient.psd_n2_per_hz", ">= 0"]);
    s.ambient.psd_n2_per_hz = f64::NAN;
    expect(&s, &["ambient.psd_n2_per_hz"]);
    // A band outside Nyquist.
    let mut s = field_beam(false, 2.0);
    ambient(&mut s);
    s.ambient.band_hz = [1.0, 80.0];
    expect(&s, &["ambient.band_hz", "Nyquist", "64.0"]);
    // Forces with nowhere to act, off the span, or at an unknown station.
    let mut s = field_beam(false, 2.0);
    ambient(&mut s);
    s.ambient.positions_m.clear();
    expect(&s, &["ambient.positions_m", "say where"]);
    s.ambient.positions_m = vec![9.0];
    expect(&s, &["ambient.positions_m.0", "on the span"]);
    s.ambient.positions_m.clear();
    s.ambient.points = vec!["X9".into()];
    expect(&s, &["ambient.points.0", "not a station", "L1, Q3"]);
    // An impulse outside the record, or of no size.
    let mut s = field_beam(false, 2.0);
    let blow = Impulse {
        position_m: Some(2.0),
        point: None,
        impulse_n_s: 1.0,
        at_s: 5.0,
        duration_s: None,
    };
    s.impulses = vec![blow.clone()];
    expect(&s, &["impulses.0.at_s", "inside the record"]);
    s.impulses[0].at_s = 1.0;
    s.impulses[0].impulse_n_s = 0.0;
    expect(&s, &["impulses.0.impulse_n_s", "non-zero"]);
    s.impulses[0].impulse_n_s = 1.0;
    s.impulses[0].duration_s = Some(-0.01);
    expect(&s, &["impulses.0.duration_s", "> 0"]);
    s.impulses[0].duration_s = None;
    s.impulses[0].point = Some("L1".into());
    expect(&s, &["impulses.0.point", "not both"]);
    // A duration with no samples.
    let mut s = field_beam(false, 0.001);
    s.impulses.clear();
    expect(&s, &["time.duration_s", "no samples"]);
    // The paper's solvers refuse point forces.
    let mut s = field_beam(false, 2.0);
    ambient(&mut s);
    for method in [SolverKind::Zoh, SolverKind::Paper] {
        let e = simulate(&s, &SolverOptions::with_method(method))
            .err()
            .map(|e: ModelError| e.to_string())
            .expect("refused");
        assert!(e.contains("solver.method") && e.contains("default"), "{e}");
    }
}

/// A sweep's response (only the channels formed) measures exactly what the full response
/// does, and carries none of the series it was not asked for.
#[test]
fn a_channels_only_response_has_the_full_responses_channels() {
    let mut s = field_beam(true, 5.0);
    s.ambient = Ambient {
        psd_n2_per_hz: 1.0,
        positions_m: vec![2.0],
        ..Ambient::default()
    };
    let full = simulate(&s, &SolverOptions::default()).expect("simulate");
    let lean = simulate(
        &s,
        &SolverOptions {
            fields: ResponseFields::Channels,
            ..SolverOptions::default()
        },
    )
    .expect("simulate");
    assert!(!full.tmds.is_empty(), "the case carries a TMD");
    let (a, b) = (full.channels(), lean.channels());
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(x.name, y.name);
        assert!(!x.samples.is_empty());
        assert_eq!(x.samples, y.samples, "{}", x.name);
    }
    assert!(lean.stations.iter().all(|st| st.displacement_m.is_empty()));
    assert!(lean.tmds.iter().all(|t| t.energy_flow_j.is_empty()));
    assert!(lean.forces.iter().all(|f| f.force_n.is_empty()));
    assert!(!full.forces[0].force_n.is_empty());
}

#[test]
fn the_stations_cross_spectra_are_the_accelerances_force_by_force() {
    // The matrix assembly (H G_FF Hᴴ, its conjugation and the forces' correlation) against
    // the point-to-point accelerances; the FRF itself against the bare beam's modal sum.
    use spanlab_model::System;
    use spanlab_model::frf::{C64, accelerance, ambient_acceleration_csd};
    use spanlab_model::validation::field::field_ambient;
    // The paper's beam with its TMD, two stations, forces at 1.4 and 4.1 m with ρ = 0.3.
    let mut s = field_beam(true, 10.0);
    s.ambient = field_ambient(3);
    let sys = System::new(&s).expect("system");
    let stations: Vec<Vec<f64>> = [1.2, 2.9].iter().map(|&x| sys.modes.phi_at(x)).collect();
    let outs: Vec<&[f64]> = stations.iter().map(Vec::as_slice).collect();
    let forces: Vec<Vec<f64>> = s
        .ambient
        .positions_m
        .iter()
        .map(|&x| sys.modes.phi_at(x))
        .collect();
    let g = s.ambient.psd_n2_per_hz;
    let rho = s.ambient.correlation;
    for f in [3.0, 7.1, 9.8, 10.5, 14.0, 38.9] {
        let csd = ambient_acceleration_csd(&sys, &s.ambient, f, &outs).expect("csd");
        // The naive sum over force pairs of the point-to-point accelerances.
        for i in 0..2 {
            for j in 0..2 {
                let mut want = C64::new(0.0, 0.0);
                for (p, fp) in forces.iter().enumerate() {
                    for (q, fq) in forces.iter().enumerate() {
                        let hp = accelerance(&sys, f, fp, &stations[i]).expect("H");
                        let hq = accelerance(&sys, f, fq, &stations[j]).expect("H");
                        want += hp * hq.conj() * if p == q { g } else { rho * g };
                    }
                }
                let got = csd[(i, j)];
                assert!(
                    (got - want).norm() <= 1e-9 * want.norm().max(1e-30),
                    "{f} Hz ({i}, {j}): {got} against {want}"
                );
            }
        }
    }
    // The bare beam against the modal sum, independent of the system's matrices and their
    // solve: H(x, p) = −ω² Σ_k φ_k(x) φ_k(p) / (M_k (ω_k² − ω² + 2i ξ_k ω_k ω)), with the
    // beam's sine modes and modal masses M_k = m L / 2.
    let mut bare = field_beam(false, 10.0);
    bare.ambient = field_ambient(3);
    let sys0 = System::new(&bare).expect("system");
    let modal_mass_kg = bare.beam.mass_kg() / 2.0;
    let h = |f: f64, x: f64, p: f64| {
        let w = 2.0 * std::f64::consts::PI * f;
        let l = bare.beam.length_m;
        sys0.modes
            .omega_rad_per_s()
            .iter()
            .zip(sys0.modes.damping_ratios())
            .enumerate()
            .map(|(k, (wk, xk))| {
                let n = (k + 1) as f64 * std::f64::consts::PI / l;
                let num = -w * w * (n * x).sin() * (n * p).sin();
                C64::new(num, 0.0) / (C64::new(wk * wk - w * w, 2.0 * xk * wk * w) * modal_mass_kg)
            })
            .sum::<C64>()
    };
    for f in [4.0, 9.8, 21.0, 39.0] {
        let csd = ambient_acceleration_csd(&sys0, &bare.ambient, f, &outs).expect("csd");
        for (i, xi) in [1.2, 2.9].iter().enumerate() {
            for (j, xj) in [1.2, 2.9].iter().enumerate() {
                let mut want = C64::new(0.0, 0.0);
                for p in &bare.ambient.positions_m {
                    for q in &bare.ambient.positions_m {
                        let gpq = if p == q { g } else { rho * g };
                        want += h(f, *xi, *p) * h(f, *xj, *q).conj() * gpq;
                    }
                }
                let got = csd[(i, j)];
                assert!(
                    (got - want).norm() <= 1e-6 * want.norm(),
                    "bare, {f} Hz ({i}, {j}): {got} against the modal sum {want}"
                );
            }
        }
    }
    // Outside the forces' band (2-40 Hz) nothing moves; with one force the two stations are
    // fully coherent, |G12|² = G11 G22.
    let quiet = ambient_acceleration_csd(&sys, &s.ambient, 45.0, &outs).expect("csd");
    assert!(quiet.iter().all(|v| v.norm() == 0.0));
    let mut one = s.clone();
    one.ambient.positions_m.truncate(1);
    let sys1 = System::new(&one).expect("system");
    let c = ambient_acceleration_csd(&sys1, &one.ambient, 9.0, &outs).expect("csd");
    let coherence = c[(0, 1)].norm_sqr() / (c[(0, 0)].re * c[(1, 1)].re);
    assert!((coherence - 1.0).abs() < 1e-9, "{coherence}");
}

/// The largest |DFT| of `a` (sampled every `dt_s`) over `lo..hi` Hz, scanned every 0.005 Hz:
/// a naive transform, no FFT.
fn spectral_peak_hz(a: &[f64], dt_s: f64, (lo, hi): (f64, f64)) -> f64 {
    let steps = ((hi - lo) / 0.005) as usize;
    (0..=steps)
        .map(|k| lo + 0.005 * k as f64)
        .map(|f| {
            let w = 2.0 * std::f64::consts::PI * f * dt_s;
            let (re, im) = a.iter().enumerate().fold((0.0, 0.0), |(re, im), (n, v)| {
                (re + v * (w * n as f64).cos(), im - v * (w * n as f64).sin())
            });
            (f, re * re + im * im)
        })
        .max_by(|x, y| x.1.total_cmp(&y.1))
        .map(|(f, _)| f)
        .expect("a band")
}

/// A beam whose second mode was measured below the pinned beam's 4 f1 (`frequency_factors`):
/// a blow's free decay rings at (π/L)² √(EI/ρA) / 2π and at 0.7 × 4 times that, found in
/// the simulated record by a naive transform. Bad factors name the key and the fix.
#[test]
fn a_beams_frequency_factors_move_its_modes_and_keep_them_in_order() {
    let mut s = field_beam(false, 12.0);
    s.beam.damping_ratios = vec![0.002];
    s.beam.frequency_factors = vec![1.0, 0.7];
    s.impulses = vec![Impulse {
        position_m: Some(1.7),
        point: None,
        impulse_n_s: 10.0,
        at_s: 0.5,
        duration_s: None,
    }];
    let r = simulate(&s, &SolverOptions::default()).expect("simulate");
    let b = &s.beam;
    let f1_hz = (std::f64::consts::PI / b.length_m).powi(2)
        * (b.youngs_modulus_pa * b.second_moment_m4 / (b.density_kg_per_m3 * b.area_m2)).sqrt()
        / (2.0 * std::f64::consts::PI);
    let a = &r.stations[0].acceleration_m_per_s2[128..];
    let dt_s = s.time.dt_s;
    let got1 = spectral_peak_hz(a, dt_s, (0.5 * f1_hz, 1.5 * f1_hz));
    let got2 = spectral_peak_hz(a, dt_s, (2.0 * f1_hz, 3.5 * f1_hz));
    assert!(
        (got1 / f1_hz - 1.0).abs() < 0.003,
        "{got1} Hz against {f1_hz}"
    );
    assert!(
        (got2 / (2.8 * f1_hz) - 1.0).abs() < 0.003,
        "{got2} Hz against {}",
        2.8 * f1_hz
    );
    // The first mode's damping extends stiffness-proportionally to the moved second mode.
    let modes = spanlab_model::frozen_modes(&s, None, false).expect("eigen");
    assert!(
        (modes.damping_ratios[1] / 0.002 - 2.8).abs() < 0.01,
        "{modes:?}"
    );

    let mut s = field_beam(false, 2.0);
    s.beam.frequency_factors = vec![1.0, 0.2];
    expect(&s, &["beam.frequency_factors.1", "ascending"]);
    s.beam.frequency_factors = vec![1.0, 1.0, 1.0];
    expect(&s, &["beam.frequency_factors", "beam.modes = 2"]);
    s.beam.frequency_factors = vec![-1.0];
    expect(&s, &["beam.frequency_factors.0", "> 0"]);
}
