//! `obstacle_forecaster simulate` (being written).

/// Arguments of `simulate`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Everything else (placeholder until the command is written).
    #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
    pub rest: Vec<String>,
}

/// Runs `simulate`.
pub fn main(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`simulate` is not implemented yet")
}
