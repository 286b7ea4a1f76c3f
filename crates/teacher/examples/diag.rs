use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use teacher::filter::FilterEstimator;
use teacher::map::{MapEstimator, MapOptions};
use teacher::numerics::{sigmoid, std_normal};
use teacher::Priors;
fn main() {
    let priors = Priors::default();
    for ll in [true, false] {
    let mut worst: (f64, u64, u32, usize) = (0.0, 0, 0, 0);
    let mut sum = 0.0; let mut cnt = 0.0;
    for seed in 0..20u64 {
        let mut rng = ChaCha8Rng::seed_from_u64(100 + seed);
        let mut theta = [-1.5 + 0.5 * std_normal(&mut rng), -1.5 + 0.5 * std_normal(&mut rng)];
        let eta = [0.3 * (0.2 * std_normal(&mut rng)).exp(), 0.15 * (0.2 * std_normal(&mut rng)).exp()];
        let mut filt = [FilterEstimator::new(&priors), FilterEstimator::new(&priors)];
        let o = MapOptions { drift: true, learn_lambda: ll };
        let mut map = [MapEstimator::new(priors, o), MapEstimator::new(priors, o)];
        let mut ef=0.0; let mut em=0.0;
        for r in 0..30u32 {
            let k = if rng.gen::<f64>() < 0.5 { 0 } else { 1 };
            let v = (0..5).filter(|_| rng.gen::<f64>() < sigmoid(theta[k])).count() as f64 / 5.0;
            theta[k] += eta[k] + 0.05 * std_normal(&mut rng);
            filt[k].observe(v, priors.weight); filt[k].learn();
            for f in &mut filt { f.diffuse(1.0); }
            map[k].observe(f64::from(r), v, priors.weight);
            let now = f64::from(r + 1);
            for j in 0..2 {
                let bf = filt[j].belief(); let bm = map[j].belief(now);
                let d = (bf.proficiency(0.0) - bm.proficiency(0.0)).abs();
                sum += d; cnt += 1.0; ef += (bf.proficiency(0.0)-sigmoid(theta[j])).abs(); em += (bm.proficiency(0.0)-sigmoid(theta[j])).abs();
                if d > worst.0 { worst = (d, seed, r, j); if d > 0.05 { println!("ll={ll} seed {seed} r {r} j {j} true {:.3} n={} d={d:.3} filt {:?} map {:?} lam {:.4}", theta[j], map[j].practices(), (bf.m_alpha, bf.m_gamma, bf.s_aa), (bm.m_alpha, bm.m_gamma, bm.s_aa), bm.lambda); } }
            }
        }
        if !ll { println!("seed {seed} mae filter {:.3} map {:.3}", ef/60.0, em/60.0); }
    }
    println!("ll={ll} worst {worst:?} mean {}", sum / cnt);
    }
}
