//! The `spanlab` binary: clap's command line mapped to the workbench's requests, and the
//! results printed. Data goes to stdout or files, logs to stderr; exit status 2 for a usage
//! error (clap), 1 for a failure.

mod args;
mod print;

use clap::Parser;
use spanlab_workbench::error::Context;
use spanlab_workbench::{Log, Source, Verbosity, WorkspaceConfig, load_config};

use args::{Cli, Command};

fn main() -> std::process::ExitCode {
    let cli = Cli::parse();
    let log = Log(if cli.global.quiet {
        Verbosity::Quiet
    } else if cli.global.verbose {
        Verbosity::Verbose
    } else {
        Verbosity::Normal
    });
    // The files read as inputs: no output of this run may replace one (spanlab_io refuses).
    for p in cli.command.inputs() {
        spanlab_io::register_input(p);
    }
    let result =
        load_config(cli.global.config.as_deref(), &cli.global.sets).and_then(|(cfg, source)| {
            if let Source::File(p) = &source {
                spanlab_io::register_input(p);
            }
            log.debug(format!("configuration: {source}"));
            dispatch(&cfg, &cli.command, cli.global.json, log)
        });
    match result {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            std::process::ExitCode::from(1)
        }
    }
}

fn dispatch(
    cfg: &WorkspaceConfig,
    command: &Command,
    json: bool,
    log: Log,
) -> spanlab_workbench::Result<()> {
    use spanlab_workbench::{analyze, dataset, pipeline, reports, sweep};
    match command {
        Command::Simulate(a) => print::simulate(cfg, a, json, log),
        Command::Eigen(a) => {
            let report = match a.mass_at_m {
                Some(x) => {
                    reports::eigen(cfg, Some(x)).with_context(|| format!("--mass-at-m {x}"))?
                }
                None => reports::eigen(cfg, None)?,
            };
            print::eigen(&report, json)
        }
        Command::Design => print::design(&reports::design(cfg)?, json),
        Command::Analyze(a) => {
            let report = analyze::analyze(cfg, &a.request(), log)?;
            print::analyze(&report, json)?;
            report.check_streamed()
        }
        Command::Features(a) => print::features(cfg, a, json, log),
        Command::Sweep(a) => {
            let req = sweep::SweepRequest {
                out: a.out.clone(),
                spec: a.spec.clone(),
                n: a.n,
                seed: a.seed,
                shard: match &a.shard {
                    Some(s) => sweep::parse_shard(s)?,
                    None => (0, 1),
                },
                records: a.records,
                recording: a.recording.request(),
            };
            let report = sweep::sweep(cfg, &req, log)?;
            if json {
                print::json(&report.json(&req))?;
            }
            report.check_streamed()
        }
        Command::Dataset(a) => {
            let args::DatasetName::PaperReference = a.name;
            let manifest = dataset::paper_reference(cfg, &a.out, log)?;
            if json {
                print::json(&serde_json::json!({
                    "out": a.out,
                    "manifest": a.out.join("manifest.toml"),
                    "dataset": manifest,
                }))?;
            }
            Ok(())
        }
        Command::Run(a) => {
            let req = pipeline::PipelineRequest {
                pipeline: a.pipeline.clone(),
                out: a.out.clone(),
                recording: a.recording.request(),
            };
            let report = pipeline::run(cfg, &req, log)?;
            if json {
                print::json(&report.summary)?;
            } else if let Some(claims) = &report.claims {
                print::claims(claims);
            }
            report.check_streamed()
        }
        Command::Modes(a) => {
            let report = spanlab_workbench::modes::modes(cfg, &a.request()?, log)?;
            print::modes(&report, json)?;
            report.check_streamed()
        }
        Command::DetectionSet(a) => print::detection_set(cfg, a, json, log),
        Command::Monitor(a) => {
            let req = spanlab_workbench::monitor::MonitorRequest {
                load: a.read.load_request(),
                f0_hz: a.f0_hz,
                out: a.out.clone(),
                figure: a.figure.clone(),
            };
            let rows = spanlab_workbench::monitor::monitor(cfg, &req, log)?;
            print::monitor(&rows, json)
        }
        Command::Validate(a) => {
            spanlab_io::check_outputs(&[("--out", a.out.as_deref())], &[])?;
            let spinner = log.spinner("running the closed-form checks");
            let checks = reports::validate();
            spinner.finish_and_clear();
            print::validate(&checks?, a.out.as_deref(), json, log)
        }
    }
}
