//! `whiteout sh`: an equirectangular EXR projected onto SH as it is (design.md: no sun
//! extraction). The EXR is resampled to a cube atlas on the CPU (`sh::project::
//! equirect_to_atlas`), then projected by the frame's `sh_project` passes on the GPU, or by
//! the f64 twin with `--cpu`. Prints conventions.md's JSON with `--json`.
use crate::cli::ShArgs;
use anyhow::{bail, Result};
use whiteout_engine::assets::load_exr_rgb;
use whiteout_engine::context::{Context, ContextDesc};
use whiteout_engine::lighting::equirect::EquirectImage;
use whiteout_engine::sh::project::equirect_to_atlas;
use whiteout_engine::techniques::prt::run::{stored_atlas, upload_atlas, ShRunner};
use whiteout_engine::techniques::prt::sh_project::{sh_project_f64, validate};

pub fn sh_cmd(a: ShArgs) -> Result<()> {
    validate(a.order, a.face_size).map_err(|e| anyhow::anyhow!("--order/--face-size: {e}"))?;
    let img = load_exr_rgb(&a.env)?.require_a_finite_pixel()?;
    if img.width < 2 || img.height < 1 {
        bail!("{}: {}x{} pixels; an equirectangular map needs at least 2x1", a.env.display(), img.width, img.height);
    }
    let env = EquirectImage { width: img.width, height: img.height, data: img.data };
    let face = a.face_size as usize;
    let atlas = equirect_to_atlas(&env, face);
    let (coeffs, path) = if a.cpu {
        (sh_project_f64(a.order, face, &atlas, None), "cpu-f64".to_string())
    } else {
        let (c, device) = gpu(&a, &atlas)?;
        (c, format!("gpu ({device})"))
    };
    if a.json {
        println!("{}", json(a.order, &coeffs));
    } else {
        for (i, c) in coeffs.iter().enumerate() {
            println!("{i:2}  {:+.6e}  {:+.6e}  {:+.6e}", c[0], c[1], c[2]);
        }
    }
    eprintln!("projected {} ({}x{}) to order {} through a {face}² cube on {path}", a.env.display(), env.width, env.height, a.order);
    Ok(())
}

fn gpu(a: &ShArgs, atlas: &[[f64; 3]]) -> Result<(Vec<[f64; 3]>, String)> {
    let ctx = Context::new(&ContextDesc::from_env(a.device.clone()))?;
    let image = upload_atlas(&ctx, a.face_size, &stored_atlas(atlas))?;
    let run = (|| {
        let mut runner = ShRunner::new(&ctx, a.order, a.face_size, None, false)?;
        let run = runner.run(&ctx, &image);
        runner.destroy(&ctx);
        run
    })();
    image.destroy(&ctx);
    let run = run?;
    let device = ctx.device_name.clone();
    crate::commands::finish_validated(ctx)?;
    let coeffs = run.coeffs.iter().map(|c| c.map(|v| v as f64)).collect();
    Ok((coeffs, device))
}

/// conventions.md: `{"order", "convention": "real-cs-dxsh", "coefficients": [[r, g, b], …]}`.
pub fn json(order: usize, coeffs: &[[f64; 3]]) -> String {
    serde_json::json!({ "order": order, "convention": "real-cs-dxsh", "coefficients": coeffs }).to_string()
}
