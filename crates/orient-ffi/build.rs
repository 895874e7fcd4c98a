//! With the `header` feature (on by default), generates the C header from the source with
//! cbindgen into `OUT_DIR/orient.h`; the test `tests/ffi/header.rs` compares it with the
//! checked-in `include/orient.h`. Without the feature (firmware builds) it does nothing.

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    #[cfg(feature = "header")]
    header::generate();
}

#[cfg(feature = "header")]
mod header {
    use std::path::PathBuf;

    pub fn generate() {
        let dir =
            PathBuf::from(std::env::var_os("CARGO_MANIFEST_DIR").expect("CARGO_MANIFEST_DIR"));
        println!("cargo:rerun-if-changed=src");
        println!("cargo:rerun-if-changed=cbindgen.toml");
        let out = PathBuf::from(std::env::var_os("OUT_DIR").expect("OUT_DIR")).join("orient.h");
        let config = match cbindgen::Config::from_file(dir.join("cbindgen.toml")) {
            Ok(c) => c,
            Err(e) => panic!("orient-ffi/cbindgen.toml: {e}"),
        };
        match cbindgen::Builder::new()
            .with_crate(&dir)
            .with_config(config)
            .generate()
        {
            Ok(bindings) => {
                bindings.write_to_file(&out);
            }
            Err(e) => panic!("cbindgen could not generate the C header from orient-ffi/src: {e}"),
        }
    }
}
