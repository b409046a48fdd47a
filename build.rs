//! With feature `gcn`, embeds libtorch's library directory (`$LIBTORCH/lib`) as an
//! rpath of the `copath` binary, tests, examples and benches, so they run without `LD_LIBRARY_PATH`.
fn main() {
    println!("cargo:rerun-if-env-changed=LIBTORCH");
    if let Some(dir) =
        std::env::var_os("LIBTORCH").filter(|_| std::env::var_os("CARGO_FEATURE_GCN").is_some())
    {
        let lib = std::path::Path::new(&dir).join("lib");
        println!("cargo:rustc-link-arg=-Wl,-rpath,{}", lib.display());
    }
}
