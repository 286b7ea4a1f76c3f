use bots::Rng;
use rand::SeedableRng;
use teaching::*;
fn main() {
    let k = kitchen::Kitchen::new(layouts::parse_builtin("teaching_kitchen").unwrap().unwrap()).unwrap();
    let cache = ReferenceCache::new();
    for c in [0.1, 0.3, 0.5, 0.7, 0.9, 1.0] {
        for role in Role::ALL {
            for insight in [false, true] {
                let mut vs = Vec::new();
                for seed in 0..3 {
                    let st = RoleStudent::new(&k, role, insight, 0.9 * (1.0 - c));
                    let spec = TeachingRound { student_seat: natural_seat(&k, role), ..TeachingRound::partially_assistive(role, true, 400) };
                    let out = run_round(&k, &cache, Box::new(st), &spec, &mut Rng::seed_from_u64(seed)).unwrap();
                    vs.push(format!("{:.2}({}/{:.1})", out.v, out.student_output, out.expert_output));
                }
                println!("c={c} {role} insight={insight}: {}", vs.join(" "));
            }
        }
    }
}
