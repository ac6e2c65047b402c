//! `obstacle_forecaster run` (being written).

/// Arguments of `run`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Everything else (placeholder until the command is written).
    #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
    pub rest: Vec<String>,
}

/// Runs `run`.
pub fn main(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`run` is not implemented yet")
}
