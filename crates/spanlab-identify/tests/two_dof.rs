//! The two-DOF pair and its blind inversion against independent numbers: the Den Hartog
//! optimum's modes quoted in DESIGN.md §3, the paper's Table 1 optimum, and the modes
//! spanlab-model's eigen-solver gives for a one-mode structure carrying a TMD.

use spanlab_identify::two_dof::{PairPoles, TwoDof, den_hartog, invert_pair};
use spanlab_model::{ModalMode, Scenario, Structure, StructureKind, Tmd, frozen_modes};

fn optimal(mu: f64, f_s: f64, xi_s: f64) -> TwoDof {
    let (q, xi) = den_hartog(mu);
    TwoDof {
        f_structure_hz: f_s,
        structure_damping_ratio: xi_s,
        f_tmd_hz: q * f_s,
        tmd_damping_ratio: xi,
        mass_ratio: mu,
    }
}

#[test]
fn den_hartog_matches_the_papers_table_1() {
    // Paper, Table 1 (Den Hartog): f_opt = 7.90 Hz and ξ_opt = 0.2692 for the 9.80 Hz beam
    // at μ = 0.24.
    let (q, xi) = den_hartog(0.24);
    assert!((q * 9.80 - 7.90).abs() < 0.01, "{}", q * 9.80);
    assert!((xi - 0.2692).abs() < 5e-4, "{xi}");
}

#[test]
fn optimal_pairs_match_the_design_notes() {
    // DESIGN.md §3, modes at the optimum with an undamped primary: (μ, f₋/f_s, f₊/f_s, ζ).
    for (mu, lo, hi, zeta) in [
        (0.01, 0.957, 1.035, 0.031),
        (0.05, 0.893, 1.066, 0.068),
        (0.10, 0.841, 1.081, 0.096),
    ] {
        let p = optimal(mu, 1.0, 0.0).poles().expect("an underdamped pair");
        assert!((p.f_low_hz - lo).abs() < 0.003, "μ {mu}: f₋ {}", p.f_low_hz);
        assert!(
            (p.f_high_hz - hi).abs() < 0.003,
            "μ {mu}: f₊ {}",
            p.f_high_hz
        );
        // At the optimum the two modal damping ratios are equal.
        for x in [p.xi_low, p.xi_high] {
            assert!((x - zeta).abs() < 0.003, "μ {mu}: ζ {x}");
        }
    }
}

/// A one-mode modal structure of 1000 kg modal mass at `f_s` with a TMD.
fn scenario(sys: &TwoDof) -> Scenario {
    let mut s = Scenario {
        structure: Structure {
            kind: StructureKind::Modal,
            points: vec!["P".into()],
            positions_m: Vec::new(),
            modes: vec![ModalMode {
                frequency_hz: sys.f_structure_hz,
                damping_ratio: sys.structure_damping_ratio,
                shape: vec![1.0],
                modal_mass_kg: Some(1000.0),
            }],
        },
        tmds: vec![Tmd {
            name: "tmd1".into(),
            position_m: None,
            point: Some("P".into()),
            mass_kg: 1000.0 * sys.mass_ratio,
            stiffness_n_per_m: None,
            frequency_hz: Some(sys.f_tmd_hz),
            damping_ratio: sys.tmd_damping_ratio,
        }],
        ..Scenario::default()
    };
    s.moving_mass.mass_kg = 0.0;
    s.stations.clear();
    s
}

#[test]
fn the_pair_is_the_models_eigen_pair_and_inverts_back() {
    for (mu, q, d, xi_s) in [
        (0.005, 1.0, 1.0, 0.002),
        (0.02, 0.9, 0.5, 0.01),
        (0.05, 1.1, 1.5, 0.02),
        (0.10, 1.0, 0.2, 0.005),
        (0.24, 1.33, 0.03, 0.003),
    ] {
        let (q_opt, xi_opt) = den_hartog(mu);
        let sys = TwoDof {
            f_structure_hz: 9.8,
            structure_damping_ratio: xi_s,
            f_tmd_hz: q * q_opt * 9.8,
            tmd_damping_ratio: d * xi_opt,
            mass_ratio: mu,
        };
        let p = sys.poles().expect("underdamped");
        let eig = frozen_modes(&scenario(&sys), None, true).expect("eigen");
        assert_eq!(eig.frequencies_hz.len(), 2);
        for (f, x, fe, xe) in [
            (
                p.f_low_hz,
                p.xi_low,
                eig.frequencies_hz[0],
                eig.damping_ratios[0],
            ),
            (
                p.f_high_hz,
                p.xi_high,
                eig.frequencies_hz[1],
                eig.damping_ratios[1],
            ),
        ] {
            assert!((f / fe - 1.0).abs() < 1e-9, "μ {mu}: {f} vs model {fe}");
            assert!((x - xe).abs() < 1e-9, "μ {mu}: ξ {x} vs model {xe}");
        }
        let back = invert_pair(&p, xi_s).expect("invertible");
        for (a, b, what) in [
            (back.f_structure_hz, sys.f_structure_hz, "f_s"),
            (back.f_tmd_hz, sys.f_tmd_hz, "f_t"),
            (back.mass_ratio, sys.mass_ratio, "μ"),
            (back.tmd_damping_ratio, sys.tmd_damping_ratio, "ξ_t"),
        ] {
            assert!((a / b - 1.0).abs() < 1e-6, "μ {mu}: {what} {a} vs {b}");
        }
    }
}

#[test]
fn ignoring_structural_damping_inflates_mu_and_xi_t_as_documented() {
    // Optimal TMDs on a structure damped at 1 %, inverted as if undamped: the biases the
    // module documentation states. (μ, ξ_t bias, μ bias): the paper's Den Hartog retune
    // (μ = 0.24) and a light field TMD (μ = 0.01), whose pair is the more biased.
    for (mu, want_xi, want_mu) in [(0.24, 0.028, 0.052), (0.01, 0.162, 0.245)] {
        let sys = optimal(mu, 9.80, 0.01);
        let p = sys.poles().expect("underdamped");
        let naive = invert_pair(&p, 0.0).expect("invertible");
        let bias_xi = naive.tmd_damping_ratio / sys.tmd_damping_ratio - 1.0;
        let bias_mu = naive.mass_ratio / sys.mass_ratio - 1.0;
        println!("μ {mu}: bias ξ_t {bias_xi:+.4}, μ {bias_mu:+.4}");
        assert!(bias_xi > 0.0 && bias_mu > 0.0);
        assert!(
            (bias_xi - want_xi).abs() < 0.005,
            "μ {mu}: ξ_t bias {bias_xi}"
        );
        assert!(
            (bias_mu - want_mu).abs() < 0.005,
            "μ {mu}: μ bias {bias_mu}"
        );
        // With the structural damping given, the inversion is exact.
        let fixed = invert_pair(&p, 0.01).expect("invertible");
        assert!((fixed.mass_ratio / mu - 1.0).abs() < 1e-6);
    }
}

#[test]
fn a_pair_no_tmd_can_make_is_refused() {
    // Equal frequencies cannot come from a TMD; nor an upper mode less damped than possible.
    let p = PairPoles {
        f_low_hz: 10.0,
        xi_low: 0.0,
        f_high_hz: 10.0,
        xi_high: 0.0,
    };
    assert!(invert_pair(&p, 0.0).is_none());
}

#[test]
fn the_structures_accelerance_has_its_anti_resonance_at_f_t() {
    // DESIGN.md §3: the structure's own response vanishes at ω_t (an undamped TMD), and far
    // above both modes it tends to 1/M (here per unit modal mass: 1).
    use spanlab_identify::two_dof::structure_accelerance;
    let sys = TwoDof {
        f_structure_hz: 9.8,
        structure_damping_ratio: 0.005,
        f_tmd_hz: 10.54,
        tmd_damping_ratio: 0.0,
        mass_ratio: 0.47,
    };
    assert!(structure_accelerance(&sys, 10.54) < 1e-9);
    assert!(structure_accelerance(&sys, 10.3) > 1e-3);
    assert!((structure_accelerance(&sys, 1.0e4) - 1.0).abs() < 1e-3);
    // At the pair's frequencies the accelerance peaks (lightly damped TMD): a local maximum
    // well above its level 3 % away.
    let damped = TwoDof {
        tmd_damping_ratio: 0.0075,
        ..sys
    };
    let p = damped.poles().expect("underdamped");
    for f in [p.f_low_hz, p.f_high_hz] {
        let peak = structure_accelerance(&damped, f);
        let near = [0.99, 1.01].map(|k| structure_accelerance(&damped, k * f));
        let off = [0.97, 1.03].map(|k| structure_accelerance(&damped, k * f));
        assert!(
            near.iter().all(|v| peak > *v),
            "{f}: peak {peak}, ±1 % {near:?}"
        );
        assert!(
            off.iter().all(|v| peak > 3.0 * v),
            "{f}: peak {peak}, ±3 % {off:?}"
        );
    }
}

#[test]
fn the_fitted_spectrum_is_the_models_frf_at_the_measured_level() {
    // spanlab-model's closed-form FRF of the same structure + TMD (its own matrices, an LU
    // solve per line) stands for a PSD measured under white force at an arbitrary level:
    // the fitted spectrum puts the pair's shape on it, everywhere, not only in the bands.
    use spanlab_identify::two_dof::fitted_spectrum;
    for sys in [optimal(0.05, 9.8, 0.01), optimal(0.01, 4.0, 0.003)] {
        let system = spanlab_model::System::new(&scenario(&sys)).expect("system");
        let freqs: Vec<f64> = (1..400)
            .map(|k| sys.f_structure_hz * 0.005 * k as f64)
            .collect();
        let psd: Vec<f64> = freqs
            .iter()
            .map(|&f| {
                let h = spanlab_model::frf::accelerance(&system, f, &[1.0], &[1.0]).expect("frf");
                3.7e-4 * h.norm_sqr()
            })
            .collect();
        let f_s = sys.f_structure_hz;
        let bands = [(0.85 * f_s, 0.9 * f_s), (1.1 * f_s, 1.2 * f_s)];
        let fit = fitted_spectrum(&sys, &freqs, &psd, &bands).expect("lines in the bands");
        for ((f, p), q) in freqs.iter().zip(&psd).zip(&fit) {
            assert!((q / p - 1.0).abs() < 1e-9, "{f} Hz: {q} vs {p}");
        }
        assert!(fitted_spectrum(&sys, &freqs, &psd, &[(1e3, 2e3)]).is_none());
    }
}
