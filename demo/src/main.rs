//! `whiteout`: the demo binary. Logs and progress go to stderr; JSON goes to stdout.
#![deny(unsafe_code)]
mod cli;
mod bake_prt;
mod bench;
mod commands;
mod gpu_model;
mod progress;
mod sh;
mod shaders;
mod test_hooks;
mod tonemap;

use clap::Parser as _;
use std::process::ExitCode;

fn main() -> ExitCode {
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("warn")).target(env_logger::Target::Stderr).init();
    let cli = match cli::Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => return usage_error(e),
    };
    match commands::dispatch(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

/// Help and version print as clap writes them; a usage mistake is one line on stderr (clap's
/// message, which names the argument) and exit status 2.
fn usage_error(e: clap::Error) -> ExitCode {
    use clap::error::ErrorKind;
    if matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand) {
        let _ = e.print();
        return if e.use_stderr() { ExitCode::from(2) } else { ExitCode::SUCCESS };
    }
    let text = e.render().to_string();
    // The message's lines before the usage (a missing argument's name is on its own line).
    let message: Vec<&str> = text.lines().map(str::trim).take_while(|l| !l.is_empty() && !l.starts_with("Usage:")).collect();
    let line = if message.is_empty() { "error: bad command line".to_string() } else { message.join(" ") };
    eprintln!("{line} (see `whiteout --help`)");
    ExitCode::from(2)
}
