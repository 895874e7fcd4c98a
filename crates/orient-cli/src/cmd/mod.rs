//! One module per subcommand.

pub mod apply;
pub mod bench;
pub mod calibrate;
pub mod common;
pub mod demo;
pub mod device;
pub mod fuse;
pub mod paths;
pub mod replay;
pub mod simulate;
