//! One module per subcommand.

pub mod apply;
pub mod bench;
pub mod calibrate;
pub mod common;
pub mod demo;
pub mod device;
pub mod fuse;
pub mod fuse_output;
pub mod paths;
pub mod simulate;
