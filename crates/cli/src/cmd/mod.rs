//! One module per subcommand; each exposes `Args` (clap) and `run(Args) -> anyhow::Result<()>`.

pub mod bench;
pub mod bench_bots;
pub mod bench_encode;
pub mod bench_figures;
pub mod bench_teacher;
pub mod crossplay;
pub mod demo;
pub mod encode;
pub mod export;
pub mod layout_args;
pub mod loadtest;
pub mod model_card;
pub mod play;
pub mod policy;
pub mod pool;
pub mod replay;
pub mod rollout;
pub mod serve;
pub mod simulate;
pub mod study;
pub mod teach_sim;
pub mod teacher;
pub mod train_bc;
