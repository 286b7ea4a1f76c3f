//! Development probe: a few kitchen sessions per teacher; prints final normalised score and soups.
use teacher::sim::{NoTimer, Scenario};
use teacher::Strategy;
use teaching::*;

fn main() {
    let arg = std::env::args().nth(1).unwrap_or("cramped_room".into());
    let layout = if arg.ends_with(".layout") {
        layouts::load_file(std::path::Path::new(&arg)).unwrap()
    } else {
        layouts::parse_builtin(&arg).unwrap().unwrap()
    };
    let n: u64 = std::env::args().nth(2).map_or(10, |s| s.parse().unwrap());
    let partner = std::env::args().nth(3).unwrap_or("greedy".into());
    let k = kitchen::Kitchen::new(layout).unwrap();
    let cache = ReferenceCache::new();
    let cfg = SessionConfig {
        eval_partner: partner,
        ..SessionConfig::default()
    };
    for sc in [Scenario::Sym, Scenario::Asym] {
        for st in [
            Strategy::Thompson,
            Strategy::RoundRobin,
            Strategy::FullyAssistive,
            Strategy::RandomActions,
        ] {
            let t0 = std::time::Instant::now();
            let (mut fin, mut soups, mut first, mut ing) = (0.0, 0.0, 0.0, 0usize);
            for s in 0..n {
                let r = run_session(&k, &cache, sc, st, &cfg, s, &mut NoTimer).unwrap();
                fin += r.run.curve.last().unwrap();
                first += r.run.curve[0];
                soups += r.eval_soups.last().unwrap();
                ing += r.run.choices.iter().filter(|c| **c == Some(0)).count();
            }
            let nf = n as f64;
            println!("{sc} {st:>16}: first {:.3} final {:.3} soups {:.2} ing-rounds {:.1}  ({:.2}s/session)", first / nf, fin / nf, soups / nf, ing as f64 / nf, t0.elapsed().as_secs_f64() / nf);
        }
    }
}
