//! A study's training robot may be an ONNX policy: the reference games that v is measured against
//! build it through the cache's file reader, and without one the name is refused, not misread.

use kitchen::Kitchen;
use rand::SeedableRng;
use std::sync::Arc;
use teaching::{ReferenceCache, Role};

fn kitchen() -> Kitchen {
    Kitchen::new(layouts::parse_builtin("cramped_room").unwrap().unwrap()).unwrap()
}

fn policy() -> Vec<u8> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let layers = policyfile::random_mlp(&[96, 16, 6], &mut rng);
    policyfile::mlp(&layers, policyfile::Encoding::Featurized, &[]).unwrap()
}

#[test]
fn reference_games_against_an_onnx_robot_use_the_cache_files() {
    let k = kitchen();
    let bytes = policy();
    let read = move |path: &str| {
        if path == "robot.onnx" {
            Ok(bytes.clone())
        } else {
            Err(format!("no file {path}"))
        }
    };
    let cache = ReferenceCache::with_files(Arc::new(read));
    let robot = "onnx:robot.onnx?sample=argmax";
    let a = cache
        .mean_output(
            &k,
            games(Role::Ingredients.expert_name(), robot, 2),
            Role::Ingredients,
        )
        .unwrap();
    let b = cache
        .mean_output(
            &k,
            games(Role::Ingredients.expert_name(), robot, 2),
            Role::Ingredients,
        )
        .unwrap();
    assert_eq!(a, b);
    assert!(a.is_finite());

    let err = cache
        .mean_output(&k, games("expert", "onnx:gone.onnx", 1), Role::Ingredients)
        .unwrap_err()
        .to_string();
    assert!(err.contains("gone.onnx"), "{err}");
    let err = ReferenceCache::new()
        .mean_output(&k, games("expert", robot, 1), Role::Ingredients)
        .unwrap_err()
        .to_string();
    assert!(err.contains("robot.onnx"), "{err}");
}

/// Reference games of `agent` in seat 0 beside `partner`, 100 steps, `seeds` seeds.
fn games<'a>(agent: &'a str, partner: &'a str, seeds: u32) -> teaching::Reference<'a> {
    teaching::Reference {
        agent,
        partner,
        seat: 0,
        horizon: 100,
        seeds,
    }
}
