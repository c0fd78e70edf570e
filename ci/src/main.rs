//! `flipcheck SCENE ACTUAL.png --driver INFO --device NAME [--golden DIR] [--report DIR]`: exit
//! 0 when the capture matches its golden frame under the rule for its build (exact on the
//! build recorded in `DIR/MESA_VERSION`, no visible pixel on another), 1 otherwise (with the
//! actual and difference images written). `--driver` and `--device` are `stats.json`'s
//! `driver` and `device`. It never writes a golden: that is `ci/update-goldens.sh`.
use clap::Parser;
use std::path::PathBuf;
use std::process::ExitCode;
use whiteout_ci::{check, Build, Outcome};

#[derive(Parser)]
#[command(about = "Compare a frame capture against ci/golden/<scene>.png (exact on the recorded build, FLIP on another)")]
struct Args {
    scene: String,
    actual: PathBuf,
    /// The running driver's `driverInfo` (stats.json `driver`).
    #[arg(long)]
    driver: String,
    /// The running device's name (stats.json `device`).
    #[arg(long)]
    device: String,
    #[arg(long, default_value = "ci/golden")]
    golden: PathBuf,
    #[arg(long, default_value = "target/golden-report")]
    report: PathBuf,
}

fn main() -> ExitCode {
    let a = Args::parse();
    let running = Build { driver: a.driver, device: a.device };
    match check(&a.scene, &a.actual, &a.golden, &a.report, &running, false) {
        Ok(Outcome::Pass(r)) => {
            println!("{}: {r}: pass", a.scene);
            ExitCode::SUCCESS
        }
        Ok(Outcome::Fail { report, golden_build, actual, difference }) => {
            eprintln!("{}: {report}: FAIL (golden from {golden_build}, this is {running}); wrote {} and {}", a.scene, actual.display(), difference.display());
            ExitCode::FAILURE
        }
        Ok(Outcome::MissingGolden { actual }) => {
            eprintln!("{}: no golden at {}/{}.png; wrote {} for review", a.scene, a.golden.display(), a.scene, actual.display());
            ExitCode::FAILURE
        }
        Ok(Outcome::Updated { .. }) => unreachable!("check without update writes no golden"),
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
