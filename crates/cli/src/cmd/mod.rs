//! One module per subcommand; each exposes `Args` (clap) and `run(Args) -> anyhow::Result<()>`.

pub mod bench;
pub mod demo;
pub mod rollout;
