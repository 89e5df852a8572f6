//! The `spanlab` binary. Data goes to stdout or files, logs to stderr; exit status 2 for a
//! usage error (clap), 1 for a failure.

mod args;
mod commands;
mod config;
mod output;

use clap::Parser;

use args::{Cli, Command};
use output::{Log, Verbosity};

fn main() -> std::process::ExitCode {
    let cli = Cli::parse();
    let log = Log(if cli.global.quiet {
        Verbosity::Quiet
    } else if cli.global.verbose {
        Verbosity::Verbose
    } else {
        Verbosity::Normal
    });
    let result = (|| -> anyhow::Result<()> {
        let (cfg, source) = config::load(cli.global.config.as_deref(), &cli.global.sets)?;
        log.debug(format!("configuration: {source}"));
        let ctx = commands::Context {
            cfg,
            json: cli.global.json,
            log,
        };
        match &cli.command {
            Command::Simulate(a) => commands::simulate::run(&ctx, a),
            Command::Eigen(a) => commands::eigen::run(&ctx, a),
            Command::Design => commands::design::run(&ctx),
            Command::Analyze(a) => commands::analyze::run(&ctx, a),
            Command::Features(a) => commands::features::run(&ctx, a),
            Command::Sweep(a) => commands::sweep::run(&ctx, a),
            Command::Dataset(a) => commands::dataset::run(&ctx, a),
            Command::Run(a) => commands::pipeline::run(&ctx, a),
            Command::Validate(a) => commands::validate::run(&ctx, a),
        }
    })();
    match result {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::ExitCode::from(1)
        }
    }
}
