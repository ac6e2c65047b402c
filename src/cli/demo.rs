//! `obstacle_forecaster demo` (being written).

/// Arguments of `demo`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Everything else (placeholder until the command is written).
    #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
    pub rest: Vec<String>,
}

/// Runs `demo`.
pub fn main(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`demo` is not implemented yet")
}
