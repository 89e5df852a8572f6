//! The measured USC footbridge records (CC BY-SA 4.0, ARTS Lab, University of South
//! Carolina), read from `../shared/datasets/real/` beside the clone, never copied in. Without
//! that folder the tests print a notice and pass, except under CI (`CI=true`), where they fail.

use spanlab_data::{ReadOptions, read_record};
use spanlab_identify::{AnalysisConfig, Fundamental};
use spanlab_modal::{Excitation, Method, ModalOptions, mac};
use spanlab_model::Unit;
use spanlab_signal::{PeakOptions, RidgeOptions, SpectrogramConfig, Stft, track_ridges};
use spanlab_workbench::WorkspaceConfig;
use spanlab_workbench::modes::record_modes;

use spanlab_e2e::real_record as real;

#[test]
fn hammer_record_gives_the_fundamental_and_its_free_decay_damping() {
    let Some(path) = real("usc-footbridge-a-hammer/VI0.txt") else {
        return;
    };
    let r = read_record(&path, &ReadOptions::default()).expect("LVM");
    assert_eq!(r.channels.len(), 3);
    assert_eq!(r.channels[0].unit, Unit::G);
    // 51200/7 Hz, from the whole time span (the header's Delta_X is rounded).
    assert!(
        (r.fs_hz / (51200.0 / 7.0) - 1.0).abs() < 1e-4,
        "{}",
        r.fs_hz
    );
    for c in &r.channels {
        let an = AnalysisConfig::default();
        let psd = an.psd(&c.samples, r.fs_hz).expect("psd");
        let resolution_hz = an.resolution_hz(r.fs_hz, c.samples.len());
        let fund = Fundamental::of(&c.samples, r.fs_hz, &psd, resolution_hz).expect("fundamental");
        let f1 = fund.frequency_hz.expect("peak");
        assert!((11.5..12.5).contains(&f1), "{}: fundamental {f1}", c.name);
        let d = fund.free_decay.expect("fit");
        assert!(
            (0.005..0.03).contains(&d.damping_ratio),
            "{}: {d:?}",
            c.name
        );
        assert!(d.r_squared > 0.9, "{}: {d:?}", c.name);
    }
}

#[test]
fn shaker_record_shows_a_ridge_that_steps_with_the_drive() {
    let Some(path) = real("usc-footbridge-b-shaker/A0_000.CSV") else {
        return;
    };
    let r = shaker_record(&path);
    assert!((r.fs_hz - 400.0).abs() < 0.1, "{}", r.fs_hz);
    let x = &r.channels[0].samples;
    let s = Stft::new(&SpectrogramConfig::default(), r.fs_hz)
        .expect("plan")
        .spectrogram(x)
        .expect("stft");
    let ridges = track_ridges(
        &s,
        &RidgeOptions {
            peaks: PeakOptions {
                f_min_hz: 1.0,
                f_max_hz: 100.0,
                min_prominence_db: 10.0,
                max_peaks: 3,
            },
            max_jump_hz: 1.5,
            min_frames: 16,
            ..RidgeOptions::default()
        },
    );
    // A long ridge whose frequency moves by steps: a drive stepped over time.
    let stepping = ridges.iter().find(|r| {
        let (lo, hi) = r.freq_range_hz();
        r.end_s() - r.start_s() > 30.0 && hi - lo > 2.0
    });
    assert!(
        stepping.is_some(),
        "no stepping ridge among {}",
        ridges.len()
    );
}

/// The mode of `r` nearest `f_hz`, if one lies within `tol_hz`.
fn mode_near(
    r: &spanlab_modal::ModalResult,
    f_hz: f64,
    tol_hz: f64,
) -> Option<&spanlab_modal::Mode> {
    r.nearest(f_hz)
        .filter(|m| (m.frequency_hz - f_hz).abs() <= tol_hz)
}

/// Footbridge B's shaker record: no header, time and one channel in g.
fn shaker_record(path: &std::path::Path) -> spanlab_data::Record {
    let opts = ReadOptions {
        columns: Some(vec!["time_s".into(), "a0".into()]),
        unit: Some(Unit::G),
        ..ReadOptions::default()
    };
    read_record(path, &opts).expect("CSV without header")
}

#[test]
fn footbridge_a_has_two_modes_of_different_shape_near_11_9_and_17_3_hz() {
    let Some(path) = real("usc-footbridge-a-hammer/VI0.txt") else {
        return;
    };
    let r = read_record(&path, &ReadOptions::default()).expect("LVM");
    let cfg = WorkspaceConfig::default();
    let options = cfg.modal.options().expect("the [modal] defaults");
    let ssi = record_modes(&cfg, &r, &options, &[]).expect("SSI");
    assert_eq!(ssi.excitation, Excitation::FreeDecay, "a hammer test");
    let summary = format!(
        "{:?}",
        ssi.modes
            .iter()
            .map(|m| (m.frequency_hz, m.damping_ratio, m.shape.clone()))
            .collect::<Vec<_>>()
    );
    // The README's numbers: 11.90 Hz, 1.31 %, shape (+1.00, +0.40, -0.30); 17.26 Hz,
    // 1.91 %, shape (+0.52, +0.21, +1.00); the MAC between them 0.06.
    let m1 = mode_near(&ssi, 11.9, 0.15).unwrap_or_else(|| panic!("no 11.9 Hz mode: {summary}"));
    let m2 = mode_near(&ssi, 17.3, 0.3).unwrap_or_else(|| panic!("no 17.3 Hz mode: {summary}"));
    let z1 = m1.damping_ratio.expect("damping 1");
    let z2 = m2.damping_ratio.expect("damping 2");
    assert!((0.011..0.015).contains(&z1), "{summary}");
    assert!((0.015..0.024).contains(&z2), "{summary}");
    let within = |v: f64, lo: f64, hi: f64| (lo..=hi).contains(&v);
    assert!(
        within(m1.shape[0], 0.99, 1.0)
            && within(m1.shape[1], 0.3, 0.5)
            && within(m1.shape[2], -0.4, -0.2),
        "mode 1 moves channels 0 and 1 together, channel 2 against them: {:?}",
        m1.shape
    );
    assert!(
        within(m2.shape[2], 0.99, 1.0)
            && within(m2.shape[0], 0.4, 0.65)
            && within(m2.shape[1], 0.1, 0.35),
        "mode 2 is largest at channel 2, all in phase: {:?}",
        m2.shape
    );
    let mac12 = mac(&m1.shape_c64(), &m2.shape_c64());
    assert!(mac12 < 0.2, "two modes, not one: MAC {mac12}");
    assert!(m1.mpc > 0.95 && m2.mpc > 0.95);

    // Independent check of the fundamental: the PSD peak and the envelope fit of its free
    // decay on each channel (spanlab-signal, one channel at a time). The two dampings read
    // different parts of the decay, and this bridge's damping falls with its amplitude
    // (its envelope: 1.28–1.30 % over the first 2 s after the blow, 1.05–1.19 % over the
    // next 2 s, where the envelope fit mostly reads; SSI 1.43 %), hence 20 %.
    for c in &r.channels {
        let an = AnalysisConfig::default();
        let psd = an.psd(&c.samples, r.fs_hz).expect("psd");
        let resolution_hz = an.resolution_hz(r.fs_hz, c.samples.len());
        let fund = Fundamental::of(&c.samples, r.fs_hz, &psd, resolution_hz).expect("fundamental");
        let fit = fund.free_decay.expect("fit");
        assert!(
            (fund.frequency_hz.expect("f") - m1.frequency_hz).abs() < 0.15,
            "{}",
            c.name
        );
        assert!(
            (fit.damping_ratio / z1 - 1.0).abs() < 0.2,
            "{}: decay fit {:.4} against SSI {z1:.4}",
            c.name,
            fit.damping_ratio
        );
    }
    // And another method on the same samples: FDD's peaks and first singular vectors (the
    // same mode by the usual cross-method criterion, MAC > 0.95; measured 0.99 and 0.98).
    let fdd = record_modes(
        &cfg,
        &r,
        &ModalOptions {
            method: Method::Fdd,
            ..options
        },
        &[],
    )
    .expect("FDD");
    for m in [m1, m2] {
        let p = mode_near(&fdd, m.frequency_hz, 0.02 * m.frequency_hz)
            .unwrap_or_else(|| panic!("FDD has no peak near {:.3} Hz", m.frequency_hz));
        let agree = mac(&p.shape_c64(), &m.shape_c64());
        assert!(
            agree > 0.95,
            "{:.3} Hz: MAC FDD-SSI {agree}",
            m.frequency_hz
        );
    }
}

#[test]
fn shaker_record_modes_include_the_drive_as_an_almost_undamped_pole() {
    let Some(path) = real("usc-footbridge-b-shaker/A0_000.CSV") else {
        return;
    };
    let r = shaker_record(&path);
    let cfg = WorkspaceConfig::default();
    let res = record_modes(&cfg, &r, &cfg.modal.options().expect("defaults"), &[]).expect("SSI");
    let summary = format!(
        "{:?}",
        res.modes
            .iter()
            .map(|m| (m.frequency_hz, m.damping_ratio))
            .collect::<Vec<_>>()
    );
    // The README's numbers: 8.74 Hz (5.0 %), 10.68 Hz (0.09 %), 12.33 Hz (0.83 %). The drive
    // steps up to about 10.8 Hz (the ridge of `shaker_record_shows_a_ridge...`) and stays
    // there: SSI takes that sinusoid for a mode with next to no damping.
    assert_eq!(res.modes.len(), 3, "{summary}");
    let drive = mode_near(&res, 10.7, 0.2).unwrap_or_else(|| panic!("{summary}"));
    assert!(drive.damping_ratio.expect("xi") < 0.003, "{summary}");
    let low = mode_near(&res, 8.74, 0.2).unwrap_or_else(|| panic!("{summary}"));
    assert!(
        (0.03..0.07).contains(&low.damping_ratio.expect("xi")),
        "{summary}"
    );
    let high = mode_near(&res, 12.33, 0.2).unwrap_or_else(|| panic!("{summary}"));
    assert!(
        (0.004..0.012).contains(&high.damping_ratio.expect("xi")),
        "{summary}"
    );
}
