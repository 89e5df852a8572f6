//! The identification result: the decision as a text document, and the score, split
//! frequencies and TMD estimates as scalars (static: they describe the whole record).

use rerun::{RecordingStream, Scalars, TextDocument};
use spanlab_identify::{RecordResult, TmdDecision};

use crate::RerunError;

fn fmt_hz(v: Option<f64>) -> String {
    v.map_or_else(|| "–".to_string(), |x| format!("{x:.2} Hz"))
}

/// The per-channel PSD evidence as Markdown: the record's decision (the PSD tests' own,
/// or with `decided` the TMD decision's probability, detailed below it), then one table
/// row per channel.
pub fn markdown(title: &str, f0_hz: f64, r: &RecordResult, decided: bool) -> String {
    let decision = if decided {
        format!(
            "**TMD {}** — probability {:.2} (the decision, below). PSD split evidence \
             per channel, scored against f_s = {f0_hz:.2} Hz:",
            if r.tmd_present {
                "present"
            } else {
                "not found"
            },
            r.score
        )
    } else {
        format!(
            "**TMD {}** — score {:.2} (decision at 0.5); bare-span fundamental f_s = {f0_hz:.2} Hz.",
            if r.tmd_present {
                "present: the fundamental has split"
            } else {
                "not found: one peak near f_s"
            },
            r.score
        )
    };
    let mut md = format!(
        "## {title}\n\n{decision}\n\n| channel | score | f₋ | f₊ | TMD f_t (est.) | μ_m (est.) | peaks |\n\
         |---|---|---|---|---|---|---|\n"
    );
    for c in &r.channels {
        let s = &c.split;
        md.push_str(&format!(
            "| {} | {:.2} | {} | {} | {} | {} | {} |\n",
            c.name,
            s.score,
            fmt_hz(s.f_low_hz),
            fmt_hz(s.f_high_hz),
            fmt_hz(s.f_tmd_est_hz),
            s.mass_ratio_est
                .map_or_else(|| "–".to_string(), |m| format!("{m:.3}")),
            c.peaks_text(4, ", ")
        ));
    }
    md
}

/// The TMD decision (blind, or the model updating's) as Markdown: verdict and probability,
/// the estimates with their 90 % intervals, and each test's log-likelihood ratio.
pub fn decision_markdown(d: &TmdDecision) -> String {
    let mut md = format!(
        "### TMD decision: **{}** (probability {:.2})\n\n{}\n\n",
        d.verdict.text(),
        d.probability,
        d.reason
    );
    let rows = [
        ("f_s (structure)", d.f_structure_hz, 1.0, "Hz"),
        ("f_t (TMD)", d.f_tmd_hz, 1.0, "Hz"),
        ("μ (modal mass ratio)", d.modal_mass_ratio, 1.0, ""),
        ("ξ_t (TMD damping)", d.tmd_damping_ratio, 100.0, "%"),
        ("f_t / f_opt", d.tuning_ratio, 1.0, ""),
        ("ξ_t / ξ_opt", d.damping_over_optimal, 1.0, ""),
    ];
    if rows.iter().any(|r| r.1.is_some()) {
        md.push_str("| estimate | value | 90 % interval |\n|---|---|---|\n");
        for (name, e, k, unit) in rows {
            if let Some(e) = e {
                md.push_str(&format!(
                    "| {name} | {:.3} {unit} | {:.3} – {:.3} |\n",
                    k * e.value,
                    k * e.lo,
                    k * e.hi
                ));
            }
        }
        md.push('\n');
    }
    md.push_str("| test | log-likelihood ratio | what it saw |\n|---|---|---|\n");
    for e in &d.evidence {
        md.push_str(&format!("| {} | {:+.2} | {} |\n", e.test, e.llr, e.says));
    }
    md
}

/// Logs `r` under `{prefix}/identification`: `summary` (Markdown, with the TMD
/// decision when given, and whether it is the record's decision), `score`, `tmd_present`
/// (1 or 0), `f0_hz`, `tmd/probability`, and
/// per channel `{channel}/{score,f_low_hz,f_high_hz,f_tmd_est_hz,mass_ratio_est}` where
/// known.
pub fn log_identification(
    rec: &RecordingStream,
    prefix: &str,
    title: &str,
    f0_hz: f64,
    r: &RecordResult,
    tmd: Option<(&TmdDecision, bool)>,
) -> Result<(), RerunError> {
    let base = format!("{prefix}/identification");
    let psd = markdown(title, f0_hz, r, tmd.is_some_and(|t| t.1));
    let mut md = psd.clone();
    if let Some((d, decides)) = tmd {
        // When the TMD decision is the record's, it comes first, under the title.
        md = if decides {
            let (head, table) = psd.split_once("**TMD").unwrap_or(("", psd.as_str()));
            format!("{head}{}\n**TMD{table}", decision_markdown(d))
        } else {
            format!("{psd}\n{}", decision_markdown(d))
        };
        rec.log_static(
            format!("{base}/tmd/probability"),
            &Scalars::new([d.probability]),
        )?;
    }
    rec.log_static(format!("{base}/summary"), &TextDocument::from_markdown(md))?;
    let scalar = |path: String, v: f64| rec.log_static(path, &Scalars::new([v]));
    scalar(format!("{base}/score"), r.score)?;
    scalar(
        format!("{base}/tmd_present"),
        f64::from(u8::from(r.tmd_present)),
    )?;
    scalar(format!("{base}/f0_hz"), f0_hz)?;
    for c in &r.channels {
        let s = &c.split;
        let cb = format!("{base}/{}", c.name);
        scalar(format!("{cb}/score"), s.score)?;
        for (name, v) in [
            ("f_low_hz", s.f_low_hz),
            ("f_high_hz", s.f_high_hz),
            ("f_tmd_est_hz", s.f_tmd_est_hz),
            ("mass_ratio_est", s.mass_ratio_est),
        ] {
            if let Some(v) = v {
                scalar(format!("{cb}/{name}"), v)?;
            }
        }
    }
    Ok(())
}
