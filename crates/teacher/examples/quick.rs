use teacher::sim::*;
use teacher::Priors;
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let mu_g: f64 = args.get(1).map(|s| s.parse().unwrap()).unwrap_or(0.25);
    let base: u64 = args.get(2).map(|s| s.parse().unwrap()).unwrap_or(0);
    let init: usize = args.get(3).map(|s| s.parse().unwrap()).unwrap_or(2);
    let cfg = SimConfig { init_per_skill: init, rounds: 24, priors: Priors { mu_gamma: mu_g, ..Priors::default() } };
    let teachers = ["round-robin","random","fully-assistive","paper","paper-drift","drift","thompson","drift:map","thompson:map","oracle"];
    for sc in Scenario::ALL {
        println!("== {sc}");
        for t in teachers {
            let who: SimTeacher = t.parse().unwrap();
            let runs: Vec<_> = (0..300).map(|i| run_student(sc, who, &cfg, base + i, &mut NoTimer).unwrap()).collect();
            let s = summarize(&runs);
            println!("{t:16} final {:.3}±{:.3} aulc {:.3} mast {:.1} fast {:?} fast8 {:?} mae {:?}", s.final_reward.mean, s.final_reward.se, s.aulc.mean, s.mastery_rounds.mean, s.fast_share.map(|x| (x*100.0).round()/100.0), s.fast_share_early.map(|x| (x*100.0).round()/100.0), s.mae.map(|x| (x*1000.0).round()/1000.0));
        }
    }
}
