//! Compiles every shader under `../glsl` with shaderc and embeds both the SPIR-V words and the
//! sources (for run-time permutations). A GLSL error fails the build with
//! `glsl/<file>:<line>: <message>`.
#[path = "src/compile.rs"]
#[allow(dead_code)]
mod compile;

use std::fmt::Write as _;
use std::path::Path;

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../glsl");
    println!("cargo:rerun-if-changed={}", root.display());
    let tree = match compile::SourceTree::read_dir(&root, "glsl") {
        Ok(t) => t,
        Err(e) => fail(&[e]),
    };
    let compiled = compile::compile_all(&tree).unwrap_or_else(|errors| fail(&errors));
    let mut out = String::new();
    out.push_str("/// Every shader under glsl/, compiled at build time: (path relative to glsl/, SPIR-V words).\n");
    out.push_str("pub static SHADERS: &[(&str, &[u32])] = &[\n");
    for (name, words) in &compiled {
        write!(out, "    ({name:?}, &[").unwrap();
        for w in words {
            write!(out, "{w:#x},").unwrap();
        }
        out.push_str("]),\n");
    }
    out.push_str("];\n/// Every file under glsl/ (shaders and includes) as text.\n");
    out.push_str("pub static SOURCES: &[(&str, &str)] = &[\n");
    for (name, text) in tree.files() {
        writeln!(out, "    ({name:?}, {text:?}),").unwrap();
    }
    out.push_str("];\n");
    let dest = Path::new(&std::env::var("OUT_DIR").unwrap()).join("shaders.rs");
    std::fs::write(dest, out).expect("write shaders.rs");
}

fn fail(errors: &[compile::ShaderError]) -> ! {
    for e in errors {
        eprintln!("{e}");
    }
    eprintln!("error: {} shader(s) failed to compile", errors.len());
    std::process::exit(1);
}
