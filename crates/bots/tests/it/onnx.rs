//! ONNX policies as robots: files written by `policyfile` load, play deterministically, and every
//! breach of the contract (docs/policies.md) is refused at load with the file and the problem named.
#![cfg(feature = "onnx")] // the learned partners are behind bots' default feature `onnx`

use bots::{build_with, run_episode, Agent, AgentRng, BotError, Cached, OnnxPolicy, Resources};
use kitchen::{Action, Kitchen};
use policyfile::pb;
use policyfile::{Conv2d, Dense, Dim, Encoding};
use rand::SeedableRng;
use std::collections::HashMap;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

fn kitchen() -> Kitchen {
    Kitchen::new(layouts::parse_builtin("cramped_room").unwrap().unwrap()).unwrap()
}

fn seeded() -> AgentRng {
    AgentRng::seed_from_u64(11)
}

fn mlp_bytes() -> Vec<u8> {
    let layers = policyfile::random_mlp(&[96, 64, 64, 6], &mut seeded());
    policyfile::mlp(&layers, Encoding::Featurized, &[]).unwrap()
}

/// A policy whose logits ignore the input: zero weights and these biases.
fn constant_policy(bias: [f32; 6]) -> Vec<u8> {
    let layer = Dense {
        inputs: 96,
        outputs: 6,
        weights: vec![0.0; 96 * 6],
        bias: bias.to_vec(),
    };
    policyfile::mlp(&[layer], Encoding::Featurized, &[]).unwrap()
}

/// In-memory files that count reads.
struct Files(Arc<Mutex<HashMap<String, Vec<u8>>>>, AtomicUsize);

impl Files {
    fn new(files: &[(&str, Vec<u8>)]) -> Files {
        Files(
            Arc::new(Mutex::new(
                files
                    .iter()
                    .map(|(k, v)| (k.to_string(), v.clone()))
                    .collect(),
            )),
            AtomicUsize::new(0),
        )
    }
}

impl Resources for Files {
    fn read(&self, path: &str) -> Result<Vec<u8>, String> {
        self.1.fetch_add(1, Ordering::SeqCst);
        self.0
            .lock()
            .unwrap()
            .get(path)
            .cloned()
            .ok_or_else(|| "no such file".to_string())
    }
}

fn play(names: [&str; 2], res: &dyn Resources, seed: u64, steps: usize) -> Vec<Vec<Action>> {
    let k = kitchen();
    let mut agents: Vec<Box<dyn Agent>> = names
        .iter()
        .map(|n| build_with(n, &k, steps as u32, res).unwrap())
        .collect();
    let mut rng = AgentRng::seed_from_u64(seed);
    let mut out = Vec::new();
    run_episode(
        &k,
        &mut agents,
        k.start_state(),
        steps,
        &mut rng,
        |_, _, joint, _, _| out.push(joint.to_vec()),
    );
    for a in agents.iter_mut() {
        assert_eq!(a.take_failure(), None);
    }
    out
}

#[test]
fn an_mlp_policy_plays_and_the_same_seed_gives_the_same_game() {
    let files = Files::new(&[("m.onnx", mlp_bytes())]);
    let a = play(["onnx:m.onnx", "greedy"], &files, 3, 100);
    let b = play(["onnx:m.onnx", "greedy"], &files, 3, 100);
    assert_eq!(a, b);
    let c = play(["onnx:m.onnx", "greedy"], &files, 4, 100);
    assert_ne!(
        a, c,
        "a different seed should give a different softmax game"
    );
    let moves: std::collections::HashSet<Action> = a.iter().map(|j| j[0]).collect();
    assert!(
        moves.len() > 2,
        "a random MLP sampled by softmax varies: {moves:?}"
    );
}

#[test]
fn a_conv_policy_over_the_lossless_grid_plays() {
    let k = kitchen();
    let mut r = seeded();
    let c = Conv2d::random(k.width(), k.height(), 4, 3, &mut r);
    let head = policyfile::random_mlp(&[c.flat_len(), 6], &mut r);
    let files = Files::new(&[("c.onnx", policyfile::conv(&c, &head, &[]).unwrap())]);
    // Argmax draws nothing, so against `stay` the seed does not matter.
    let a = play(["stay", "onnx:c.onnx?sample=argmax"], &files, 1, 60);
    assert_eq!(
        a,
        play(["stay", "onnx:c.onnx?sample=argmax"], &files, 9, 60)
    );
    let b = play(["stay", "onnx:c.onnx"], &files, 1, 60);
    assert_eq!(b, play(["stay", "onnx:c.onnx"], &files, 1, 60));
}

#[test]
fn argmax_follows_the_largest_logit_and_temp_sharpens() {
    let files = Files::new(&[("east.onnx", constant_policy([0., 0., 3., 0., 0., 0.]))]);
    let a = play(["onnx:east.onnx?sample=argmax", "stay"], &files, 1, 30);
    assert!(a.iter().all(|j| j[0] == Action::East));
    // At temp 0.01 the softmax is all but argmax.
    let a = play(["onnx:east.onnx?temp=0.01", "stay"], &files, 1, 30);
    assert!(a.iter().all(|j| j[0] == Action::East));
    // At temp 100 it is all but uniform.
    let a = play(["onnx:east.onnx?temp=100", "stay"], &files, 1, 300);
    let east = a.iter().filter(|j| j[0] == Action::East).count();
    assert!(east < 100, "{east} of 300 east at temp 100");
}

#[test]
fn unstick_rules_out_the_actions_that_kept_it_in_place() {
    // Always north: in cramped_room player 0 soon faces the counter above and stays put.
    let files = Files::new(&[("n.onnx", constant_policy([9., 0., 0., 0., 5., 0.]))]);
    let stuck = play(["onnx:n.onnx?sample=argmax", "stay"], &files, 1, 20);
    assert!(stuck.iter().all(|j| j[0] == Action::North));
    let k = kitchen();
    let mut agent = build_with("onnx:n.onnx?sample=argmax&unstick=true", &k, 20, &files).unwrap();
    let mut rng = seeded();
    let mut state = k.start_state();
    let mut info = kitchen::StepInfo::default();
    let mut seen = Vec::new();
    for _ in 0..20 {
        let here = (state.players[0].pos, state.players[0].facing);
        let a = agent.act(&k, &state, 0, &mut rng);
        seen.push((here, a));
        k.step(&mut state, &[a, Action::Stay], &mut info);
    }
    // Whenever the last three decisions and this one were in the same place, this action differs
    // from those three.
    let mut checked = 0;
    for i in 4..seen.len() {
        let same = seen[i - 3..=i].iter().all(|(h, _)| *h == seen[i].0);
        if same {
            checked += 1;
            assert!(
                seen[i - 3..i].iter().all(|(_, a)| *a != seen[i].1),
                "step {i}: {seen:?}"
            );
        }
    }
    assert!(checked > 0, "never stuck: {seen:?}");
    assert!(seen.iter().any(|(_, a)| *a != Action::North), "{seen:?}");
}

#[test]
fn a_cached_policy_is_parsed_once_and_reparsed_when_the_file_changes() {
    let files = Files::new(&[("m.onnx", mlp_bytes())]);
    let disk = Arc::clone(&files.0);
    let cached = Cached::new(files);
    let a = cached.policy("m.onnx").unwrap();
    let b = cached.policy("m.onnx").unwrap();
    assert!(Arc::ptr_eq(&a, &b));
    // Replace the file behind the cache: the next lookup parses the new bytes.
    let other = constant_policy([1., 0., 0., 0., 0., 0.]);
    disk.lock().unwrap().insert("m.onnx".into(), other);
    let c = cached.policy("m.onnx").unwrap();
    assert!(!Arc::ptr_eq(&a, &c));
    assert_eq!(c.logits(&[0.0; 96]).unwrap(), [1., 0., 0., 0., 0., 0.]);
}

fn refusal(bytes: Vec<u8>) -> String {
    match OnnxPolicy::from_bytes("dir/bad.onnx", &bytes) {
        Ok(_) => panic!("accepted a bad file"),
        Err(e) => {
            let s = e.to_string();
            assert!(matches!(e, BotError::Policy { .. }), "{s}");
            assert!(s.contains("dir/bad.onnx"), "{s}");
            s
        }
    }
}

fn with_graph(edit: impl FnOnce(&mut pb::GraphProto)) -> Vec<u8> {
    let layers = policyfile::random_mlp(&[96, 6], &mut seeded());
    let mut g = policyfile::mlp_graph(&layers, &[Dim::Batch, Dim::Fixed(96)], false);
    edit(&mut g);
    policyfile::model(g, Encoding::Featurized, &[]).unwrap()
}

fn shaped(widths: &[usize], input: &[Dim], encoding: Encoding) -> Vec<u8> {
    let layers = policyfile::random_mlp(widths, &mut seeded());
    policyfile::model(policyfile::mlp_graph(&layers, input, false), encoding, &[]).unwrap()
}

#[test]
fn not_onnx_is_refused() {
    let s = refusal(b"this is a text file, not a model\n".to_vec());
    assert!(s.contains("not an ONNX model"), "{s}");
    let s = refusal(Vec::new());
    assert!(s.contains("not an ONNX model"), "{s}");
}

#[test]
fn wrong_input_shapes_rank_and_dtype_are_refused() {
    let s = refusal(shaped(
        &[95, 6],
        &[Dim::Batch, Dim::Fixed(95)],
        Encoding::Featurized,
    ));
    assert!(
        s.contains("not a featurized width") && s.contains("[?, 95]"),
        "{s}"
    );
    let s = refusal(shaped(
        &[96, 6],
        &[Dim::Batch, Dim::Fixed(96), Dim::Fixed(1)],
        Encoding::Featurized,
    ));
    assert!(s.contains("rank 3"), "{s}");
    let s = refusal(shaped(
        &[96, 6],
        &[Dim::Batch, Dim::Fixed(5), Dim::Fixed(4), Dim::Fixed(20)],
        Encoding::Lossless,
    ));
    assert!(s.contains("20 channels"), "{s}");
    let s = refusal(shaped(
        &[96, 6],
        &[Dim::Fixed(8), Dim::Fixed(96)],
        Encoding::Featurized,
    ));
    assert!(s.contains("batch axis"), "{s}");
    let s = refusal(shaped(
        &[96, 6],
        &[Dim::Batch, Dim::Batch],
        Encoding::Featurized,
    ));
    assert!(s.contains("axis 1 is not fixed"), "{s}");
    let s = refusal(with_graph(|g| {
        g.input[0] = policyfile::value_info("obs", &[Dim::Batch, Dim::Fixed(96)]);
        if let Some(pb::type_proto::Value::TensorType(t)) =
            g.input[0].r#type.as_mut().and_then(|t| t.value.as_mut())
        {
            t.elem_type = pb::tensor_proto::DataType::Int64 as i32;
        }
    }));
    assert!(s.contains("int64") && s.contains("float32"), "{s}");
    // The metadata and the shape disagree.
    let s = refusal(shaped(
        &[96, 6],
        &[Dim::Batch, Dim::Fixed(96)],
        Encoding::Lossless,
    ));
    assert!(s.contains("coach.encoding says lossless"), "{s}");
}

#[test]
fn wrong_outputs_are_refused() {
    let s = refusal(shaped(
        &[96, 5],
        &[Dim::Batch, Dim::Fixed(96)],
        Encoding::Featurized,
    ));
    assert!(s.contains("[N, 6]") && s.contains("[?, 5]"), "{s}");
    let s = refusal(with_graph(|g| {
        let extra = g.output[0].clone();
        g.output.push(extra);
    }));
    assert!(s.contains("2 outputs"), "{s}");
    let s = refusal(with_graph(|g| g.output.clear()));
    assert!(s.contains("0 outputs"), "{s}");
    // Undeclared output shape, caught by the test inference.
    let s = refusal(with_graph(|g| {
        g.output[0] = policyfile::value_info("logits", &[Dim::Batch, Dim::Batch]);
        g.output[0].r#type = None;
        g.initializer[0].dims = vec![5, 96];
        g.initializer[0].float_data.truncate(5 * 96);
        g.initializer[1].dims = vec![5];
        g.initializer[1].float_data.truncate(5);
    }));
    assert!(s.contains("[1, 5]") || s.contains("cannot be run"), "{s}");
}

#[test]
fn a_missing_input_is_refused() {
    let s = refusal(with_graph(|g| g.input.clear()));
    assert!(s.contains("no input"), "{s}");
    let s = refusal(with_graph(|g| {
        let mut second = g.input[0].clone();
        second.name = "hidden_state".into();
        g.input.push(second);
    }));
    assert!(s.contains("2 inputs") && s.contains("hidden_state"), "{s}");
    // A node reading a tensor nobody makes.
    let s = refusal(with_graph(|g| g.node[0].input[0] = "nowhere".into()));
    assert!(s.contains("cannot be run"), "{s}");
}

#[test]
fn agent_level_refusals_name_the_file_and_the_problem() {
    let k = kitchen();
    let mut r = seeded();
    let c = Conv2d::random(9, 9, 2, 3, &mut r);
    let head = policyfile::random_mlp(&[c.flat_len(), 6], &mut r);
    let files = Files::new(&[
        ("big.onnx", policyfile::conv(&c, &head, &[]).unwrap()),
        ("m.onnx", mlp_bytes()),
    ]);
    let e = build_with("onnx:big.onnx", &k, 400, &files)
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("big.onnx") && e.contains("9×9 grid"), "{e}");
    let e = build_with("onnx:gone.onnx", &k, 400, &files)
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("gone.onnx") && e.contains("no such file"), "{e}");
    let e = build_with("onnx:m.onnx?temp=-1", &k, 400, &files)
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("m.onnx") && e.contains("temp=-1"), "{e}");
    let e = build_with("onnx:m.onnx?sample=best", &k, 400, &files)
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("softmax or argmax"), "{e}");
}

#[test]
fn plan_files_resolve_through_the_same_reader() {
    let files = Files::new(&[("p.json", br#"[[0,-1],"interact"]"#.to_vec())]);
    let a = play(["plan:p.json", "stay"], &files, 1, 3);
    assert_eq!(
        a.iter().map(|j| j[0]).collect::<Vec<_>>(),
        [Action::North, Action::Interact, Action::Stay]
    );
}

#[test]
fn a_failure_mid_game_plays_stay_and_is_reported_once() {
    let files = Files::new(&[("m.onnx", mlp_bytes())]);
    let k = kitchen();
    let mut agent = build_with("onnx:m.onnx", &k, 400, &files).unwrap();
    let mut rng = seeded();
    let good = k.start_state();
    agent.act(&k, &good, 0, &mut rng);
    assert_eq!(agent.take_failure(), None);
    // A state the encoder refuses: a player standing on the counter in the corner.
    let mut bad = good.clone();
    bad.players[1].pos = kitchen::Pos { x: 0, y: 0 };
    assert_eq!(agent.act(&k, &bad, 0, &mut rng), Action::Stay);
    let why = agent.take_failure().expect("the failure is kept");
    assert!(why.contains("m.onnx") && why.contains("encoding"), "{why}");
    assert_eq!(agent.take_failure(), None);
}

#[test]
fn a_learned_policy_says_it_is_not_cheap_and_the_built_in_agents_say_they_are() {
    let k = kitchen();
    let files = Files::new(&[("m.onnx", mlp_bytes())]);
    let learned = build_with("onnx:m.onnx", &k, 20, &files).unwrap();
    assert!(!learned.cheap());
    for name in ["greedy", "expert", "stay", "random"] {
        assert!(build_with(name, &k, 20, &files).unwrap().cheap(), "{name}");
    }
}
