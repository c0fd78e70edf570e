//! `whiteout`: the demo binary. Logs and progress go to stderr; JSON goes to stdout.
#![deny(unsafe_code)]
mod cli;
mod bake_prt;
mod bench;
mod bench_particles;
mod bench_plot;
mod bench_ice;
mod bench_materials;
mod bench_morph;
mod bench_sh;
mod bench_terrain;
mod bench_ward;
mod commands;
mod sh;
mod tonemap;

use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("warn")).target(env_logger::Target::Stderr).init();
    let cli = cli::Cli::parse();
    match commands::dispatch(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
