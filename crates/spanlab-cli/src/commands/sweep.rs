//! `spanlab sweep`: a labelled scenario set as Hive-partitioned Parquet.

use anyhow::{Context as _, Result, anyhow, bail};
use indicatif::{ProgressBar, ProgressStyle};
use spanlab_data::sweep::{SweepConfig, draw, run as run_cases};
use spanlab_data::table::{feature_frame, record_frame, write_table};

use super::{Context, print_json};
use crate::args::SweepArgs;
use crate::output::Verbosity;

/// Parses `i/n` with 0 ≤ i < n.
fn parse_shard(s: &str) -> Result<(usize, usize)> {
    let (i, n) = s
        .split_once('/')
        .ok_or_else(|| anyhow!("--shard {s}: write it as i/n, e.g. --shard 3/16"))?;
    let (i, n): (usize, usize) = (
        i.trim()
            .parse()
            .map_err(|_| anyhow!("--shard {s}: i must be a whole number"))?,
        n.trim()
            .parse()
            .map_err(|_| anyhow!("--shard {s}: n must be a whole number"))?,
    );
    if n == 0 || i >= n {
        bail!("--shard {s}: need 0 <= i < n");
    }
    Ok((i, n))
}

/// Runs the command.
pub fn run(ctx: &Context, a: &SweepArgs) -> Result<()> {
    run_summary(ctx, a).map(|_| ())
}

/// Runs the sweep and returns its deterministic summary (counts, and the detection against
/// the labels).
pub fn run_summary(ctx: &Context, a: &SweepArgs) -> Result<serde_json::Value> {
    let mut cfg: SweepConfig = match &a.spec {
        Some(p) => {
            let text = std::fs::read_to_string(p)
                .with_context(|| format!("cannot read the sweep spec {}", p.display()))?;
            toml::from_str(&text).map_err(|e| anyhow!("{}: {}", p.display(), e.message()))?
        }
        None => SweepConfig::default(),
    };
    if let Some(n) = a.n {
        cfg.n = n;
    }
    if let Some(s) = a.seed {
        cfg.seed = s;
    }
    let (shard, shards) = match &a.shard {
        Some(s) => parse_shard(s)?,
        None => (0, 1),
    };
    let base = ctx.cfg.scenario();
    let all = draw(&cfg, &base);
    let mine: Vec<_> = all
        .into_iter()
        .filter(|c| c.index % shards == shard)
        .collect();
    let id = ctx.cfg.identify_config()?;
    let bar = if ctx.log.0 == Verbosity::Quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(mine.len() as u64)
    };
    bar.set_style(
        ProgressStyle::with_template(
            "{elapsed_precise} [{bar:40}] {pos}/{len} scenarios ({per_sec}, eta {eta})",
        )
        .map_err(|e| anyhow!("{e}"))?,
    );
    let t0 = std::time::Instant::now();
    let (rows, recs) = run_cases(&mine, &ctx.cfg.sensor, &id, a.records, &|| bar.inc(1))?;
    bar.finish_and_clear();
    let secs = t0.elapsed().as_secs_f64();
    let part = a
        .out
        .join("features")
        .join(format!("shard={shard}"))
        .join("part-0.parquet");
    let mut df = feature_frame(&rows).map_err(|e| anyhow!("{e}"))?;
    write_table(&mut df, &part)?;
    if a.records {
        let dir = a.out.join("records").join(format!("shard={shard}"));
        for (name, rec) in &recs {
            let mut df = record_frame(rec).map_err(|e| anyhow!("{e}"))?;
            write_table(&mut df, &dir.join(format!("{name}.parquet")))?;
        }
    }
    ctx.log.info(format!(
        "{} scenarios ({} rows) in {secs:.1} s, {:.0} scenarios/s; wrote {}",
        mine.len(),
        rows.len(),
        mine.len() as f64 / secs,
        part.display()
    ));
    let points: Vec<spanlab_rerun::SweepPoint> = rows
        .iter()
        .map(|r| spanlab_rerun::SweepPoint {
            case: r
                .record
                .rsplit('-')
                .next()
                .and_then(|s| s.parse().ok())
                .unwrap_or(-1),
            tmd_present: r.labels.tmd_present,
            tmd_detected: r.tmd_detected,
            score: r.split_score,
            f_low_hz: r.f_low_hz,
            f_high_hz: r.f_high_hz,
        })
        .collect();
    let recorded = super::record::record(
        ctx,
        &super::record::sinks(&a.recording),
        &format!("sweep: {} scenarios, seed {}", mine.len(), cfg.seed),
        |rec| {
            spanlab_rerun::log_sweep_summary(rec, &points)?;
            Ok(spanlab_rerun::Layout::Sweep)
        },
    )?;
    if ctx.json {
        print_json(&serde_json::json!({
            "recording": super::record::finished_json(&recorded),
            "scenarios": mine.len(),
            "rows": rows.len(),
            "shard": shard,
            "shards": shards,
            "seconds": secs,
            "scenarios_per_s": mine.len() as f64 / secs,
            "features": part,
            "records": a.records.then(|| a.out.join("records")),
        }))?;
    }
    super::record::check_streamed(&recorded)?;
    let c = spanlab_rerun::Confusion::of(&points);
    Ok(serde_json::json!({
        "scenarios": mine.len(),
        "rows": rows.len(),
        "seed": cfg.seed,
        "shard": shard,
        "shards": shards,
        "detection": {
            "true_positive": c.true_positive,
            "false_positive": c.false_positive,
            "false_negative": c.false_negative,
            "true_negative": c.true_negative,
            "accuracy": c.accuracy(),
        },
    }))
}
