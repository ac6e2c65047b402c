//! `obstacle_forecaster replay` (being written).

/// Arguments of `replay`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Everything else (placeholder until the command is written).
    #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
    pub rest: Vec<String>,
}

/// Runs `replay`.
pub fn main(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`replay` is not implemented yet")
}
