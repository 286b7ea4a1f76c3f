//! Development probe: reference outputs and a few students on a layout (prints figures).
use bots::Rng;
use rand::SeedableRng;
use teaching::*;

fn main() {
    let arg = std::env::args().nth(1).unwrap_or("cramped_room".into());
    let layout = if arg.ends_with(".layout") {
        layouts::load_file(std::path::Path::new(&arg)).unwrap()
    } else {
        layouts::parse_builtin(&arg).unwrap().unwrap()
    };
    let k = kitchen::Kitchen::new(layout).unwrap();
    let h: usize = std::env::args().nth(2).map_or(400, |s| s.parse().unwrap());
    let cache = ReferenceCache::new();
    for a in [
        "ingredients",
        "expert-ingredients",
        "delivery",
        "expert-delivery",
        "expert",
        "greedy",
        "random6",
        "stay",
    ] {
        for b in [
            "ingredients",
            "delivery",
            "expert-ingredients",
            "expert-delivery",
            "expert",
            "greedy",
            "random6",
        ] {
            let mut s = String::new();
            for seed in 0..3 {
                let g = cache.game(&k, [a, b], h, seed).unwrap();
                s += &format!(" {:?}/{}", g.outputs, g.soups);
            }
            println!("{a:>18} + {b:<18}: {s}");
        }
    }
    for c in [0.1, 0.3, 0.5, 0.7, 0.9, 1.0] {
        for role in Role::ALL {
            for insight in [false, true] {
                let mut vs = Vec::new();
                for seed in 0..4 {
                    let st = RoleStudent::new(&k, role, insight, 0.9 * (1.0 - c));
                    let spec = TeachingRound {
                        student_seat: natural_seat(&k, role),
                        ..TeachingRound::partially_assistive(role, true, h)
                    };
                    let out = run_round(
                        &k,
                        &cache,
                        Box::new(st),
                        &spec,
                        &mut Rng::seed_from_u64(seed),
                    )
                    .unwrap();
                    vs.push(format!(
                        "{:.2}({}/{:.1})",
                        out.v, out.student_output, out.expert_output
                    ));
                }
                println!("c={c} {role} insight={insight}: {}", vs.join(" "));
            }
        }
    }
}
