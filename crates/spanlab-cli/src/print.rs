//! What the commands print: tables for people, JSON with `--json`.

use std::path::Path;

use serde_json::Value;
use spanlab_model::validation::Check;
use spanlab_workbench::analyze::AnalyzeReport;
use spanlab_workbench::reports::{DesignReport, EigenReport};
use spanlab_workbench::{Log, Result, WorkspaceConfig};

use crate::args::{FeaturesArgs, SimulateArgs};

/// The exit status after a closed pipe: 128 + SIGPIPE (13).
const BROKEN_PIPE_STATUS: i32 = 141;

/// Prints a line on stdout through [`line`].
macro_rules! out {
    ($($arg:tt)*) => {
        line(format_args!($($arg)*))
    };
}

/// Writes one line on stdout. A reader that closed the pipe early (`spanlab … | head`) ends
/// the program quietly with status 141 (128 + SIGPIPE, as the shell reports a tool the
/// signal ended), instead of a panic; any other write error ends it with a message and
/// status 1.
fn line(args: std::fmt::Arguments) {
    use std::io::Write;
    let mut stdout = std::io::stdout().lock();
    if let Err(e) = stdout
        .write_fmt(args)
        .and_then(|()| stdout.write_all(b"\n"))
    {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            std::process::exit(BROKEN_PIPE_STATUS);
        }
        eprintln!("error: writing to stdout: {e}");
        std::process::exit(1);
    }
}

/// Prints a JSON value on stdout.
pub fn json(v: &Value) -> Result<()> {
    out!("{}", serde_json::to_string_pretty(v)?);
    Ok(())
}

/// `simulate`: runs it and prints its summary (a table, or JSON).
pub fn simulate(cfg: &WorkspaceConfig, a: &SimulateArgs, as_json: bool, log: Log) -> Result<()> {
    use spanlab_signal::energy::{max_abs, sum_sq};
    use spanlab_workbench::recording::{check_streamed, finished_json};
    use spanlab_workbench::simulate::{simulate_command, summary_json};
    let report = simulate_command(
        cfg,
        &a.request(),
        a.out.as_deref(),
        &a.recording.request(),
        log,
    )?;
    let r = &report.simulation.response;
    if as_json {
        json(&summary_json(
            &report.simulation,
            &report.options,
            a.out.as_deref(),
            finished_json(&report.recorded),
        ))?;
    } else {
        out!(
            "{:<10} {:>10} {:>16} {:>16}",
            "channel",
            "x [m]",
            "max|a| [m/s2]",
            "sum a^2"
        );
        let x = |p: Option<f64>| p.map_or("-".to_string(), |x| format!("{x:.3}"));
        for st in &r.stations {
            out!(
                "{:<10} {:>10} {:>16.5e} {:>16.5e}",
                st.name,
                x(st.position_m),
                st.max_abs_acceleration(),
                st.energy_metric()
            );
        }
        for t in &r.tmds {
            let acc = &t.total_acceleration_m_per_s2;
            out!(
                "{:<10} {:>10} {:>16.5e} {:>16.5e}",
                t.name,
                x(t.position_m),
                max_abs(acc),
                sum_sq(acc)
            );
        }
    }
    check_streamed(&report.recorded)
}

/// `eigen`.
pub fn eigen(e: &EigenReport, as_json: bool) -> Result<()> {
    if as_json {
        return json(&serde_json::to_value(e)?);
    }
    match e.mass_at_m {
        Some(x) => out!("frozen system with the {} kg mass at x = {x} m", e.mass_kg),
        None => out!("frozen system without the moving mass"),
    }
    for (label, m) in [("without TMD", &e.without_tmd), ("with TMD", &e.with_tmd)] {
        out!("{label}:");
        for (f, z) in m.frequencies_hz.iter().zip(&m.damping_ratios) {
            out!("  {f:>9.3} Hz   xi = {z:.5}");
        }
    }
    Ok(())
}

/// `design`.
pub fn design(d: &DesignReport, as_json: bool) -> Result<()> {
    if as_json {
        return json(&d.json());
    }
    out!(
        "TMD design for m = {} kg, mu = m/(rho A L) = {:.4} (modal {:.4}), f1 = {:.3} Hz, xi1 = {}",
        d.tmd_mass_kg,
        d.mass_ratio,
        d.modal_mass_ratio,
        d.primary_frequency_hz,
        d.primary_damping_ratio
    );
    out!(
        "{:<22} {:>10} {:>10} {:>12}",
        "method",
        "f [Hz]",
        "xi",
        "k [kN/m]"
    );
    // A rule whose closed form has no real value at this mass ratio prints `-`.
    let cell = |v: f64, digits: usize| {
        if v.is_finite() {
            format!("{v:.digits$}")
        } else {
            "-".to_string()
        }
    };
    let mut undefined = false;
    for r in &d.rows {
        let name = serde_json::to_value(r.method)?;
        undefined |= !(r.frequency_hz.is_finite() && r.damping_ratio.is_finite());
        out!(
            "{:<22} {:>10} {:>10} {:>12}",
            name.as_str().unwrap_or("?"),
            cell(r.frequency_hz, 3),
            cell(r.damping_ratio, 4),
            cell(r.stiffness_n_per_m / 1e3, 2)
        );
    }
    if undefined {
        out!("-: the rule has no real value at this mass ratio (JSON: null)");
    }
    out!(
        "(On the paper's own beam and 27.8 kg TMD, the reference case, den-hartog-paper gives its \
         Table 3: 7.90 Hz, 0.2692, 68.53 kN/m.)"
    );
    Ok(())
}

/// `analyze`: one block per record.
pub fn analyze(report: &AnalyzeReport, as_json: bool) -> Result<()> {
    if as_json {
        return json(&report.json());
    }
    let f = |v: Option<f64>| v.map_or("-".to_string(), |x| format!("{x:.2}"));
    for run in &report.runs {
        let (Some(r), Some(an)) = (&run.identification, &run.analysis) else {
            continue;
        };
        let f0 = run.identify.f0_hz;
        out!(
            "{}  ({:.2} Hz, f_s = {f0:.2} Hz{}): TMD {} (probability {:.2})",
            run.record.source.display(),
            run.record.fs_hz,
            match run.identify.prior {
                Some(_) => " (prior)",
                None => " (from the record)",
            },
            if r.tmd_present {
                "present"
            } else {
                "not found"
            },
            r.score
        );
        if let Some(d) = &run.tmd {
            print_decision(d);
        }
        out!(
            "  {:<22} {:>7} {:>9} {:>9} {:>9} {:>7}  peaks [Hz]",
            "channel",
            "score",
            "f_low",
            "f_high",
            "f_tmd",
            "mu_m"
        );
        for c in &r.channels {
            let s = &c.split;
            out!(
                "  {:<22} {:>7.2} {:>9} {:>9} {:>9} {:>7}  {}",
                c.name,
                s.score,
                f(s.f_low_hz),
                f(s.f_high_hz),
                f(s.f_tmd_est_hz),
                f(s.mass_ratio_est),
                c.peaks_text(4, " ")
            );
            if let Some(a) = an.iter().find(|a| a.name == c.name) {
                let xi = a.fundamental.free_decay.map(|d| d.damping_ratio);
                out!(
                    "  {:<22} fundamental {} Hz, free-decay damping {}",
                    "",
                    f(a.fundamental.frequency_hz),
                    xi.map_or("-".to_string(), |v| format!("{:.2} %", 100.0 * v))
                );
            }
        }
    }
    Ok(())
}

/// The TMD decision (blind, or the model updating's): verdict, reason, estimates with their
/// 90 % intervals, evidence.
fn print_decision(d: &spanlab_identify::TmdDecision) {
    out!(
        "  verdict: {} (p = {:.2}): {}",
        d.verdict.text(),
        d.probability,
        d.reason
    );
    let rows = [
        ("f_structure [Hz]", d.f_structure_hz, 1.0),
        ("f_tmd [Hz]", d.f_tmd_hz, 1.0),
        ("mass ratio mu", d.modal_mass_ratio, 1.0),
        ("TMD damping [%]", d.tmd_damping_ratio, 100.0),
        ("f_t / f_opt", d.tuning_ratio, 1.0),
        ("xi_t / xi_opt", d.damping_over_optimal, 1.0),
    ];
    for (name, e, k) in rows {
        if let Some(e) = e {
            out!(
                "    {name:<18} {:>9.3}   90 % [{:.3}, {:.3}]",
                k * e.value,
                k * e.lo,
                k * e.hi
            );
        }
    }
    for e in &d.evidence {
        out!("    {:<17} {:>+7.2}  {}", e.test, e.llr, e.says);
    }
}

/// `monitor`: a line per record.
pub fn monitor(rows: &[spanlab_workbench::monitor::MonitorRow], as_json: bool) -> Result<()> {
    if as_json {
        return json(&serde_json::json!({ "records": rows }));
    }
    let f = |v: Option<spanlab_identify::Estimate>, k: f64| {
        v.map_or("-".to_string(), |e| format!("{:.3}", k * e.value))
    };
    out!(
        "{:>5} {:>10} {:>6} {:<18} {:>9} {:>9} {:>7} {:>8}  file",
        "#",
        "time",
        "p",
        "verdict",
        "f_s [Hz]",
        "f_t [Hz]",
        "mu",
        "xi_t [%]"
    );
    for r in rows {
        out!(
            "{:>5} {:>10.1} {:>6.2} {:<18} {:>9} {:>9} {:>7} {:>8}  {}",
            r.index,
            r.time,
            r.probability,
            r.verdict,
            f(r.estimates[0], 1.0),
            f(r.estimates[1], 1.0),
            f(r.estimates[2], 1.0),
            f(r.estimates[3], 100.0),
            r.file
        );
    }
    Ok(())
}

/// `detection-set`: draw, decide, report.
pub fn detection_set(
    cfg: &WorkspaceConfig,
    a: &crate::args::DetectionSetArgs,
    as_json: bool,
    log: Log,
) -> Result<()> {
    use spanlab_workbench::detection_set::{DetectionSetSpec, calibrated, report};
    let mut spec = DetectionSetSpec::read(&a.spec)?;
    if let Some(s) = a.seed {
        spec.seed = s;
    }
    if a.prior_error.is_some() {
        spec.prior_error = a.prior_error;
        spec.check_prior()
            .map_err(|m| spanlab_workbench::error::invalid(format!("--prior-error: {m}")))?;
    }
    // The outputs checked before minutes of work: the report not the spec, nor a folder.
    spanlab_io::check_outputs(&[("--out", a.out.as_deref())], &[&a.spec])?;
    if let Some(dir) = a.write_records.as_ref().filter(|d| d.is_file()) {
        return Err(spanlab_workbench::error::invalid(format!(
            "--write-records {}: names a file: give a folder for the records",
            dir.display()
        )));
    }
    let n = a.records.unwrap_or(spec.records);
    if n == 0 {
        return Err(spanlab_workbench::error::invalid(match a.records {
            Some(_) => "--records 0: give at least 1 record".to_string(),
            None => format!("{}: records = 0: give at least 1", a.spec.display()),
        }));
    }
    if let Some(dir) = &a.write_records {
        spec.write_records(cfg, n, dir)?;
    }
    let t0 = std::time::Instant::now();
    let spinner = log.spinner(&format!("drawing and deciding {n} records"));
    let outcomes = spec.evaluate(cfg, n)?;
    spinner.finish_and_clear();
    let criteria = cfg.detection_criteria();
    let criteria = if a.calibrate {
        calibrated(&outcomes, &criteria)
    } else {
        criteria
    };
    let rep = report(&outcomes, &criteria);
    let doc = serde_json::json!({"spec": a.spec, "seed": spec.seed, "prior_error": spec.prior_error, "seconds": t0.elapsed().as_secs_f64(), "report": rep});
    if let Some(out) = &a.out {
        let full = serde_json::json!({"summary": doc, "outcomes": outcomes});
        spanlab_io::write_bytes_atomic(out, serde_json::to_string_pretty(&full)?.as_bytes())?;
    }
    if as_json {
        return json(&doc);
    }
    out!(
        "{} records (seed {}, {}), calibration a = {:.3}, b = {:.3} with 2-3 stations, {:.3}, {:.3} with one, {:.0} s",
        rep.records,
        spec.seed,
        match spec.prior_error {
            Some(e) => format!("with a prior on the bare f1 within ±{:.1} %", 100.0 * e),
            None => "blind".into(),
        },
        rep.calibration.0,
        rep.calibration.1,
        rep.calibration_one_station.0,
        rep.calibration_one_station.1,
        t0.elapsed().as_secs_f64()
    );
    out!(
        "{:<40} {:>8} {:>8} {:>9} {:>10}",
        "group",
        "records",
        "correct",
        "accuracy",
        "undecided"
    );
    for r in &rep.accuracy {
        // A group the draw left empty has no accuracy (not 0 %).
        let accuracy = if r.records == 0 {
            "-".to_string()
        } else {
            format!("{:.1}%", 100.0 * r.correct as f64 / r.records as f64)
        };
        out!(
            "{:<40} {:>8} {:>8} {:>9} {:>10}",
            r.group,
            r.records,
            r.correct,
            accuracy,
            r.undecided
        );
    }
    out!(
        "expected calibration error {:.3}",
        rep.expected_calibration_error
    );
    out!(
        "{:<12} {:>8} {:>10} {:>9}",
        "p",
        "records",
        "mean p",
        "observed"
    );
    for b in &rep.reliability {
        out!(
            "{:.1}-{:.1}      {:>8} {:>10.3} {:>9.3}",
            b.p_range.0,
            b.p_range.1,
            b.records,
            b.mean_probability,
            b.observed
        );
    }
    let pct = |v: Option<f64>| v.map_or("-".to_string(), |x| format!("{:.1} %", 100.0 * x));
    out!(
        "detected TMDs with estimates: {}; median |f_t error| {}, median |mu error| {}",
        rep.estimated,
        pct(rep.f_tmd_median_abs_error),
        pct(rep.mass_ratio_median_abs_error)
    );
    out!(
        "ambient records and hammer tests, 2-3 stations, by the merged-pair statistic on \
         their expected spectrum (ambient: the Welch average; hammer: the free decay's \
         whole-record DFT; > 0: the spectrum's shape shows the TMD; on record: the \
         record's own statistic at that peak > 0):"
    );
    // One format for the header and the rows.
    macro_rules! bound_row {
        ($($cell:expr),+) => {
            out!("{:<10} {:<10} {:>8} {:>9} {:>10} {:>8} {:>9} {:>8} {:>10}", $($cell),+)
        };
    }
    bound_row!(
        "excitation",
        "family",
        "records",
        "stat > 0",
        "on record",
        "correct",
        "stat <= 0",
        "correct",
        "median"
    );
    for b in rep.spectrum_bound.iter().filter(|b| b.records > 0) {
        bound_row!(
            b.excitation,
            b.family,
            b.records,
            b.positive,
            b.positive_on_record,
            b.positive_correct,
            b.not_positive,
            b.not_positive_correct,
            b.median_statistic
                .map_or("-".to_string(), |v| format!("{v:.1}"))
        );
    }
    Ok(())
}

/// `features`: the feature table of records or data sets.
pub fn features(cfg: &WorkspaceConfig, a: &FeaturesArgs, as_json: bool, log: Log) -> Result<()> {
    use spanlab_workbench::analyze::{feature_runs, run_identify};
    let ident = run_identify(cfg, a.input.f0_hz, a.input.f0_tolerance, a.input.tail_s)?;
    let load = a.input.read.load_request();
    let outputs = [
        ("--out", Some(a.out.as_path())),
        ("--record-out", a.record_out.as_deref()),
    ];
    spanlab_workbench::load::check_outputs(&outputs, &load, [])?;
    for (flag, path) in outputs {
        if let Some(p) = path {
            spanlab_workbench::features::check_table_path(p, flag)?;
        }
    }
    if let Some(w) = a
        .window_s
        .filter(|w| !(w.is_finite() && *w >= spanlab_identify::MIN_FEATURE_WINDOW_S))
    {
        spanlab_workbench::bail!(
            "--window-s {w}: give a window of at least {} s (the split features need it)",
            spanlab_identify::MIN_FEATURE_WINDOW_S
        );
    }
    let runs = feature_runs(cfg, &load, ident, a.record_out.is_some(), log)?;
    // Again with the records a manifest listed, now that they are known.
    spanlab_workbench::load::check_outputs(&outputs, &load, runs.iter().map(|r| &r.record))?;
    let refs: Vec<_> = runs.iter().collect();
    let rows = spanlab_workbench::features::rows(cfg, &refs, a.window_s)?;
    spanlab_workbench::features::write(&rows, &a.out)?;
    log.info(format!("wrote {} rows to {}", rows.len(), a.out.display()));
    let record_rows = match &a.record_out {
        Some(out) => {
            let r = runs
                .iter()
                .map(spanlab_workbench::features::record_row)
                .collect::<Result<Vec<_>, _>>()?;
            spanlab_workbench::features::write_records(&r, out)?;
            log.info(format!(
                "wrote {} record rows to {}",
                r.len(),
                out.display()
            ));
            Some(r.len())
        }
        None => None,
    };
    if as_json {
        json(&serde_json::json!({
            "out": a.out,
            "rows": rows.len(),
            "columns": spanlab_identify::COLUMNS.as_slice(),
            "record_out": a.record_out,
            "record_rows": record_rows,
        }))?;
    }
    Ok(())
}

/// `validate`: the checks as a table (or JSON), exit status 1 if any fails.
pub fn validate(checks: &[Check], out: Option<&Path>, as_json: bool, log: Log) -> Result<()> {
    let failed = checks.iter().filter(|c| !c.pass).count();
    if let Some(out) = out {
        let text = serde_json::to_string_pretty(&checks)?;
        spanlab_io::write_atomic(out, |w| writeln!(w, "{text}"))?;
        log.info(format!("wrote {}", out.display()));
    }
    if as_json {
        json(&serde_json::json!({ "checks": checks, "failed": failed }))?;
    } else {
        out!(
            "{:<42} {:>13} {:>13} {:>10} {:<6} {:<5} reference",
            "check",
            "expected",
            "obtained",
            "tolerance",
            "unit",
            "pass"
        );
        for c in checks {
            out!(
                "{:<42} {:>13.6e} {:>13.6e} {:>10.1e} {:<6} {:<5} {}",
                c.name,
                c.expected,
                c.obtained,
                c.tolerance,
                c.unit,
                if c.pass { "pass" } else { "FAIL" },
                c.reference
            );
        }
        out!(
            "{} checks, {} passed, {failed} failed",
            checks.len(),
            checks.len() - failed
        );
    }
    if failed > 0 {
        return Err(spanlab_workbench::error::invalid(format!(
            "{failed} of {} checks failed",
            checks.len()
        )));
    }
    Ok(())
}

/// A report stage's comparison table.
pub fn claims(table: &Value) {
    let Some(rows) = table.as_array() else { return };
    for r in rows {
        if let Some(k) = r.get("mode") {
            let shape: Vec<String> = r["shape"]
                .as_array()
                .map(|a| {
                    a.iter()
                        .map(|v| format!("{:+.2}", v.as_f64().unwrap_or(f64::NAN)))
                        .collect()
                })
                .unwrap_or_default();
            out!(
                "{:<10} mode {:<11} {:>9.3} Hz  damping {:>7}  MPC {:.3}  shape {}",
                r["run"].as_str().unwrap_or(""),
                k,
                r["frequency_hz"].as_f64().unwrap_or(f64::NAN),
                r["damping_ratio"]
                    .as_f64()
                    .map_or("–".to_string(), |z| format!("{:.2} %", 100.0 * z)),
                r["mpc"].as_f64().unwrap_or(f64::NAN),
                shape.join(" ")
            );
        } else if r.get("claim").is_some() {
            out!(
                "[{}] {}\n      paper:   {}\n      spanlab: {}",
                r["agrees"].as_str().unwrap_or(""),
                r["claim"].as_str().unwrap_or(""),
                r["paper"].as_str().unwrap_or(""),
                r["spanlab"].as_str().unwrap_or("")
            );
        } else {
            let f = |k: &str, scale: f64, unit: &str| {
                r[k].as_f64()
                    .map_or("–".to_string(), |v| format!("{:.2}{unit}", v * scale))
            };
            let ridges: Vec<String> = r["ridges"]
                .as_array()
                .map(|a| {
                    a.iter()
                        .map(|g| {
                            format!(
                                "{:.1}→{:.1} Hz over {:.0}–{:.0} s",
                                g["f_min_hz"].as_f64().unwrap_or(f64::NAN),
                                g["f_max_hz"].as_f64().unwrap_or(f64::NAN),
                                g["start_s"].as_f64().unwrap_or(f64::NAN),
                                g["end_s"].as_f64().unwrap_or(f64::NAN)
                            )
                        })
                        .collect()
                })
                .unwrap_or_default();
            out!(
                "{:<10} {:<16} fundamental {:>9}  free-decay damping {:>7}  ridges: {}",
                r["run"].as_str().unwrap_or(""),
                r["channel"].as_str().unwrap_or(""),
                f("fundamental_hz", 1.0, " Hz"),
                f("damping_ratio", 100.0, " %"),
                if ridges.is_empty() {
                    "–".into()
                } else {
                    ridges.join("; ")
                }
            );
        }
    }
}

/// `modes`: a table per record (or JSON).
pub fn modes(report: &spanlab_workbench::modes::ModesReport, as_json: bool) -> Result<()> {
    if as_json {
        return json(&report.json());
    }
    for r in &report.records {
        let res = &r.result;
        out!(
            "{}  ({:.2} Hz{}, {:?}, band {:.2}-{:.2} Hz, {}{}): {} modes",
            r.record.source.display(),
            r.record.fs_hz,
            if res.decimation > 1 {
                format!(" / {} = {:.2} Hz", res.decimation, res.analysis_fs_hz())
            } else {
                String::new()
            },
            res.method,
            res.band_hz.0,
            res.band_hz.1,
            spanlab_workbench::modes::excitation_text(res.excitation),
            res.block_rows.map_or(String::new(), |i| format!(
                "; {i} block rows, orders {}-{}",
                res.orders_tried.0, res.orders_tried.1
            )),
            res.modes.len()
        );
        if res.modes.is_empty() {
            out!("  {}", spanlab_workbench::modes::no_modes_text(res));
            continue;
        }
        out!(
            "  {:>4} {:>10} {:>9} {:>8} {:>8} {:>6} {:>6}  shape ({})",
            "mode",
            "f [Hz]",
            "sd [Hz]",
            "xi [%]",
            "sd [%]",
            "MPC",
            "poles",
            r.record
                .channels
                .iter()
                .map(|c| c.name.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        );
        let pct = |x: Option<f64>| x.map_or("-".to_string(), |v| format!("{:.2}", 100.0 * v));
        for (k, m) in res.modes.iter().enumerate() {
            // FDD and EFDD read one line per mode: no spread, no poles.
            let ssi = res.method == spanlab_workbench::modes::Method::Ssi;
            out!(
                "  {:>4} {:>10.3} {:>9} {:>8} {:>8} {:>6.3} {:>6}  {}",
                k + 1,
                m.frequency_hz,
                if ssi {
                    format!("{:.3}", m.frequency_std_hz)
                } else {
                    "-".into()
                },
                pct(m.damping_ratio),
                pct(m.damping_std),
                m.mpc,
                if ssi {
                    m.n_poles.to_string()
                } else {
                    "-".into()
                },
                m.shape
                    .iter()
                    .map(|v| format!("{v:+.2}"))
                    .collect::<Vec<_>>()
                    .join(" ")
            );
        }
    }
    Ok(())
}
