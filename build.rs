//! Compiles src/cpu.c, the start-up CPU check, for the x86-64 baseline whatever `-C target-cpu`
//! the Rust code gets (src/cpu.rs says why), and tells it which features the Rust code may use.

fn main() {
    println!("cargo::rerun-if-changed=src/cpu.c");
    if std::env::var("CARGO_CFG_TARGET_ARCH").as_deref() != Ok("x86_64") {
        return;
    }
    // The target features rustc enables for this build (from RUSTFLAGS / .cargo/config.toml).
    let features = std::env::var("CARGO_CFG_TARGET_FEATURE").unwrap_or_default();
    cc::Build::new()
        .file("src/cpu.c")
        // Last on the command line, so they win over any -march the environment's CFLAGS carry.
        .flag("-march=x86-64")
        .flag("-mtune=generic")
        .define("FTQL_COMPILED_FEATURES", format!("\"{features}\"").as_str())
        .warnings(true)
        .compile("ftql_cpu");
}
