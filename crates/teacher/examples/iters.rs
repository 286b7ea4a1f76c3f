use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use teacher::map::{MapEstimator, MapOptions, fit_map};
use teacher::Priors;
fn main() {
    let mut world = ChaCha8Rng::seed_from_u64(0);
    let mut st = teacher::sim::Student { theta: vec![-1.5, -1.5], eta: vec![0.03, 0.03], epsilon: 0.2 };
    let mut m = MapEstimator::new(Priors::default(), MapOptions::default());
    for r in 0..100 { let v = st.practise(0, &mut world); m.observe(2.0 * r as f64, v, 5.0); }
    let f = m.fit();
    println!("cold {:?}", f);
    let prev = f.psi;
    for i in 0..5 {
        let v = st.practise(0, &mut world);
        m.observe(200.0 + 2.0 * i as f64, v, 5.0);
        let f2 = fit_map(m.history(), m.practices(), &Priors::default(), MapOptions::default(), Some(prev));
        let shifted = [prev[0] + prev[1], prev[1], prev[2]];
        let f3 = fit_map(m.history(), m.practices(), &Priors::default(), MapOptions::default(), Some(shifted));
        println!("warm iters {} conv {} | shifted iters {} conv {} psi {:?}", f2.iterations, f2.converged, f3.iterations, f3.converged, f3.psi);
        m.fit();
    }
}
