//! The command-line front: one file per subcommand, each with a `clap::Args` struct and a `main`.
//! This is the binary's edge: `anyhow` is used here and nowhere below.

pub mod convert;
pub mod demo;
pub mod eval;
pub mod interfaces;
pub mod replay;
pub mod run;
pub mod simulate;
