use teacher::sim::*;
use teacher::Priors;
fn main() {
    let base = 1_000_000u64;
    for init in [2usize] {
    for mg in [0.1, 0.2, 0.25, 0.3, 0.35, 0.4, 0.45, 0.5, 0.6, 0.8, 1.0] {
        let cfg = SimConfig { init_per_skill: init, rounds: 24, priors: Priors { mu_gamma: mg, ..Priors::default() } };
        let mut line = format!("init {init} mu_g {mg}:");
        let mut tot = 0.0; let mut mn: f64 = 1.0; let mut mae = 0.0; let mut f8 = 0.0;
        for sc in Scenario::ALL {
            let who: SimTeacher = "thompson".parse().unwrap();
            let rr: SimTeacher = "round-robin".parse().unwrap();
            let runs: Vec<_> = (0..300).map(|i| run_student(sc, who, &cfg, base + i, &mut NoTimer).unwrap()).collect();
            let rrr: Vec<_> = (0..300).map(|i| run_student(sc, rr, &cfg, base + i, &mut NoTimer).unwrap()).collect();
            let s = summarize(&runs);
            let d = s.final_reward.mean - summarize(&rrr).final_reward.mean;
            tot += d; mn = mn.min(d); mae += s.mae.unwrap() / 5.0;
            if sc == Scenario::Asym { f8 = s.fast_share_early.unwrap(); }
            line += &format!(" {sc} {:+.3}", d);
        }
        println!("{line}  mean {:+.4} min {mn:+.3} asym-fast8 {f8:.3} mae {mae:.3}", tot / 5.0);
    }}
}
