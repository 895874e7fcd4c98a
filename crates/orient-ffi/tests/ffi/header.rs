//! The checked-in C header `include/orient.h` must be what cbindgen generates from the source
//! now (the build script writes it into `OUT_DIR` with the `header` feature): CI fails when it
//! is stale.

#[cfg(feature = "header")]
#[test]
fn header_is_current() {
    use std::path::Path;
    let generated: &[u8] = include_bytes!(concat!(env!("OUT_DIR"), "/orient.h"));
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("include/orient.h");
    if std::env::var_os("ORIENT_BLESS").is_some() {
        std::fs::write(&path, generated).expect("cannot write include/orient.h");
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
