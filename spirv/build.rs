//! Compiles every shader under `../glsl` with shaderc and embeds both the SPIR-V words and the
//! sources (for run-time permutations). A GLSL error fails the build with
//! `glsl/<file>:<line>: <message>`.
#[path = "src/compile.rs"]
#[allow(dead_code)]
mod compile;

use std::fmt::Write as _;
use std::path::Path;

fn main() {
    // Read the manifest dir at run time, and name the watched directory relative to it: the
    // target directory is shared between clones (CI caches it), and an absolute path baked in
    // by another clone would watch, and embed, that clone's shaders.
    let manifest = std::env::var("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR");
    let root = Path::new(&manifest).join("../glsl");
    println!("cargo:rerun-if-changed=../glsl");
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
