//! `obstacle_forecaster convert` (being written).

/// Arguments of `convert`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Everything else (placeholder until the command is written).
    #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
    pub rest: Vec<String>,
}

/// Runs `convert`.
pub fn main(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`convert` is not implemented yet")
}
