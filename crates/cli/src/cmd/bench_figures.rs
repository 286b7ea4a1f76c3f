//! How every `coach bench` prints its result: the figures as one JSON line with `--json`, else a
//! sentence. Its own module, used by `bench.rs` and each `bench_*.rs`, so the benchmarks import
//! nothing from the dispatcher that imports them. Quantiles are `report::quantile`'s, the one
//! nearest-rank rule of every figure coach prints.

/// Prints a benchmark's result: the figures as one JSON line with `--json`, else the sentence.
pub fn print_figures(json: bool, figures: serde_json::Value, sentence: impl FnOnce() -> String) {
    if json {
        println!("{figures}");
    } else {
        println!("{}", sentence());
    }
}
