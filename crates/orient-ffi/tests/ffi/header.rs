//! The checked-in C header `include/orient.h` must be what cbindgen generates from the source
//! now: CI fails when it is stale.

use std::path::Path;

#[test]
fn header_is_current() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let config = cbindgen::Config::from_file(dir.join("cbindgen.toml")).expect("cbindgen.toml");
    let mut generated = Vec::new();
    cbindgen::Builder::new()
        .with_crate(dir)
        .with_config(config)
        .generate()
        .expect("cbindgen could not generate the header")
        .write(&mut generated);
    let path = dir.join("include/orient.h");
    if std::env::var_os("ORIENT_BLESS").is_some() {
        std::fs::write(&path, &generated).expect("cannot write include/orient.h");
        return;
    }
    let current = std::fs::read(&path).unwrap_or_default();
    assert!(
        current == generated,
        "{} is stale (it differs from what cbindgen generates from the source): regenerate it \
         with `ORIENT_BLESS=1 cargo test -p orient-ffi --test ffi header` and commit it",
        path.display()
    );
}
