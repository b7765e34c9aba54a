//! The viewer (`web/`) and the example scenarios (`api/examples/`) are built into the binary with
//! `include_dir!`, which cannot tell cargo to rebuild when those files change: say it here.
fn main() {
    println!("cargo:rerun-if-changed=web");
    println!("cargo:rerun-if-changed=api/examples");
    println!("cargo:rerun-if-changed=build.rs");
}
