//! `flipcheck SCENE ACTUAL.png [--golden DIR] [--report DIR]`: exit 0 when the capture matches
//! its golden frame, 1 otherwise (with the actual and difference images written).
use clap::Parser;
use std::path::PathBuf;
use std::process::ExitCode;
use whiteout_ci::{check, Outcome, MEAN_LIMIT, P99_LIMIT};

#[derive(Parser)]
#[command(about = "Compare a frame capture against ci/golden/<scene>.png with NVIDIA FLIP")]
struct Args {
    scene: String,
    actual: PathBuf,
    #[arg(long, default_value = "ci/golden")]
    golden: PathBuf,
    #[arg(long, default_value = "target/flip-report")]
    report: PathBuf,
}

fn main() -> ExitCode {
    let a = Args::parse();
    match check(&a.scene, &a.actual, &a.golden, &a.report) {
        Ok(Outcome::Pass(r)) => {
            println!("{}: FLIP mean {:.5} (limit {MEAN_LIMIT}), p99 {:.5} (limit {P99_LIMIT}): pass", a.scene, r.mean, r.p99);
            ExitCode::SUCCESS
        }
        Ok(Outcome::Fail { report: r, actual, difference }) => {
            eprintln!(
                "{}: FLIP mean {:.5} (limit {MEAN_LIMIT}), p99 {:.5} (limit {P99_LIMIT}): FAIL; wrote {} and {}",
                a.scene, r.mean, r.p99, actual.display(), difference.display()
            );
            ExitCode::FAILURE
        }
        Ok(Outcome::MissingGolden { actual }) => {
            eprintln!("{}: no golden at {}/{}.png; wrote {} for review", a.scene, a.golden.display(), a.scene, actual.display());
            ExitCode::FAILURE
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
