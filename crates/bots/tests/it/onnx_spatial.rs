//! Dynamic spatial axes: a fully convolutional lossless policy (`[N, W, H, 26]`, W and H symbolic)
//! loads unbound, is bound to each layout's size when an agent is built, plays on every built-in
//! layout, gives the logits of the same network declared with that fixed grid, and compiles each
//! size once.
#![cfg(feature = "onnx")] // the learned partners are behind bots' default feature `onnx`

use bots::{build_with, run_episode, Agent, AgentRng, OnnxPolicy};
use encodings::Lossless;
use kitchen::Kitchen;
use policyfile::pb;
use policyfile::{Conv2d, Dim};
use prost::Message;
use rand::SeedableRng;
use std::sync::Arc;

fn kitchen(name: &str) -> Kitchen {
    Kitchen::new(layouts::parse_builtin(name).unwrap().unwrap()).unwrap()
}

/// A seeded fully convolutional policy: 3×3 conv (8 filters), global average pool, 8-16-6 head.
fn fully_conv() -> Vec<u8> {
    let mut r = AgentRng::seed_from_u64(5);
    let c = Conv2d::random(0, 0, 8, 3, &mut r);
    let head = policyfile::random_mlp(&[8, 16, 6], &mut r);
    policyfile::fully_conv(&c, &head, &[]).unwrap()
}

/// The same model with its input declared `dims` (W, H) instead.
fn redeclared(bytes: &[u8], w: Dim, h: Dim, c: Dim) -> Vec<u8> {
    let mut m = pb::ModelProto::decode(bytes).unwrap();
    let g = m.graph.as_mut().unwrap();
    g.input[0] = policyfile::value_info("obs", &[Dim::Batch, w, h, c]);
    m.encode_to_vec()
}

const LAYOUTS: &[&str] = &[
    "cramped_room",
    "asymmetric_advantages",
    "coordination_ring",
    "forced_coordination",
    "counter_circuit_o_1order",
    "teaching_kitchen",
];

#[test]
fn a_fully_convolutional_policy_plays_on_every_layout() {
    let bytes = fully_conv();
    let p = OnnxPolicy::from_bytes("fc.onnx", &bytes).unwrap();
    assert!(p.is_unbound());
    assert!(p.logits(&[0.0; 26]).unwrap_err().contains("for_grid"));
    let files = |path: &str| -> Result<Vec<u8>, String> {
        (path == "fc.onnx")
            .then(|| bytes.clone())
            .ok_or_else(|| "no such file".into())
    };
    let mut sizes = std::collections::HashSet::new();
    for name in LAYOUTS {
        let k = kitchen(name);
        sizes.insert((k.width(), k.height()));
        let mut agents: Vec<Box<dyn Agent>> = ["onnx:fc.onnx", "greedy"]
            .iter()
            .map(|n| build_with(n, &k, 50, &files).unwrap_or_else(|e| panic!("{name}: {e}")))
            .collect();
        let mut rng = AgentRng::seed_from_u64(1);
        let mut moves = std::collections::HashSet::new();
        run_episode(
            &k,
            &mut agents,
            k.start_state(),
            50,
            &mut rng,
            |_, _, joint, _, _| {
                moves.insert(joint[0]);
            },
        );
        assert_eq!(agents[0].take_failure(), None, "{name}");
        assert!(moves.len() > 1, "{name}: sampled moves vary: {moves:?}");
    }
    assert!(
        sizes.len() >= 4,
        "the layouts have different sizes: {sizes:?}"
    );
}

#[test]
fn a_bound_policy_gives_the_logits_of_the_network_declared_for_that_grid() {
    let bytes = fully_conv();
    let dynamic = Arc::new(OnnxPolicy::from_bytes("fc.onnx", &bytes).unwrap());
    for name in ["cramped_room", "asymmetric_advantages"] {
        let k = kitchen(name);
        let (w, h) = (k.width(), k.height());
        let bound = dynamic.for_grid(w, h).unwrap();
        assert!(!bound.is_unbound());
        assert_eq!(bound.obs_shape(), [w, h, 26]);
        let fixed_bytes = redeclared(&bytes, Dim::Fixed(w), Dim::Fixed(h), Dim::Fixed(26));
        let fixed = OnnxPolicy::from_bytes("fixed.onnx", &fixed_bytes).unwrap();
        let enc = Lossless::new(&k, 400).unwrap();
        let mut obs = vec![0f32; enc.len()];
        let mut s = k.start_state();
        let mut info = kitchen::StepInfo::default();
        for t in 0..20 {
            for me in 0..2 {
                enc.encode_player(&s, me, &mut obs).unwrap();
                assert_eq!(
                    bound.logits(&obs).unwrap(),
                    fixed.logits(&obs).unwrap(),
                    "{name} step {t}"
                );
            }
            let a = kitchen::Action::ALL[t % 6];
            k.step(&mut s, &[a, kitchen::Action::ALL[(t + 2) % 6]], &mut info);
        }
        // Each size is compiled once and shared.
        assert!(Arc::ptr_eq(&bound, &dynamic.for_grid(w, h).unwrap()));
    }
}

#[test]
fn only_w_and_h_may_be_symbolic_and_a_fixed_axis_must_fit() {
    let bytes = fully_conv();
    // A symbolic channel axis is refused at load.
    let e = OnnxPolicy::from_bytes(
        "c.onnx",
        &redeclared(&bytes, Dim::Named("W"), Dim::Named("H"), Dim::Named("C")),
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("c.onnx") && e.contains("axis 3 is not fixed"),
        "{e}"
    );
    // W fixed at 5, H symbolic: plays on cramped_room (5×4), refused on a 9-wide layout.
    let half = Arc::new(
        OnnxPolicy::from_bytes(
            "half.onnx",
            &redeclared(&bytes, Dim::Fixed(5), Dim::Named("H"), Dim::Fixed(26)),
        )
        .unwrap(),
    );
    assert!(half.is_unbound());
    assert_eq!(half.for_grid(5, 4).unwrap().obs_shape(), [5, 4, 26]);
    let e = half.for_grid(9, 5).unwrap_err().to_string();
    assert!(
        e.contains("half.onnx") && e.contains("5×H grid but the layout is 9×5"),
        "{e}"
    );
    let files = |_: &str| -> Result<Vec<u8>, String> {
        Ok(redeclared(
            &bytes,
            Dim::Fixed(5),
            Dim::Named("H"),
            Dim::Fixed(26),
        ))
    };
    let e = build_with(
        "onnx:half.onnx",
        &kitchen("asymmetric_advantages"),
        400,
        &files,
    )
    .err()
    .unwrap()
    .to_string();
    assert!(
        e.contains("half.onnx") && e.contains("grid but layout"),
        "{e}"
    );
}
