//! Every model card in `models/` tells the truth: the model file has the card's sha256 and loads,
//! `coach play` with the card's settings reproduces every score within the card's tolerance, the
//! held-out NLL is recomputed from the 2019 data (when the reference venv is there: skipped with a
//! reason on a laptop, a failure under CI), `models/README.md` shows the cards' table, and a card
//! that lies is refused.

use crate::common;

use common::{coach, ok, scratch, stderr};
use modelcard::{Dynamics, ModelCard, Pairing, Play};
use std::path::{Path, PathBuf};

fn models() -> PathBuf {
    testdata::repo_root().join("models")
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Every card in `models/`, sorted by path.
fn cards() -> Vec<(PathBuf, ModelCard)> {
    let mut paths: Vec<PathBuf> = std::fs::read_dir(models())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .collect();
    paths.sort();
    paths
        .into_iter()
        .map(|p| {
            let card = ModelCard::from_json(&std::fs::read_to_string(&p).unwrap())
                .unwrap_or_else(|e| panic!("{}: {e}", p.display()));
            (p, card)
        })
        .collect()
}

/// A card's agent name (`onnx:FILE?opts`, FILE relative to models/) as a path `coach play` finds.
fn resolve(agent: &str) -> String {
    match agent.strip_prefix("onnx:") {
        Some(rest) => format!("onnx:{}", models().join(rest).display()),
        None => agent.to_string(),
    }
}

/// The sparse scores `coach play` prints for `episodes` games of `a` and `b` with the card's settings.
fn play(card: &ModelCard, a: &str, b: &str, out: &Path) -> Vec<f64> {
    let p = &card.figures.play;
    let (episodes, horizon, seed) = (
        p.episodes.to_string(),
        p.horizon.to_string(),
        p.seed.to_string(),
    );
    let agents = format!("{},{}", resolve(a), resolve(b));
    let mut args = vec![
        "play",
        "--layout",
        &card.layout,
        "--agents",
        &agents,
        "--episodes",
        &episodes,
        "--horizon",
        &horizon,
        "--seed",
        &seed,
        "--state-every",
        &horizon,
        "--out",
        s(out),
    ];
    if card.dynamics == Dynamics::Old {
        args.push("--old-dynamics");
    }
    let text = ok(&args);
    let scores: Vec<f64> = text
        .lines()
        .map(|l| {
            let score = l.split(": score ").nth(1).expect("a score line");
            score.split(',').next().unwrap().parse().unwrap()
        })
        .collect();
    assert_eq!(scores.len(), p.episodes, "{text}");
    scores
}

/// A pairing played both ways with `coach play`.
fn both(card: &ModelCard, partner: &str, dir: &Path) -> Pairing {
    let agent = &card.figures.play.agent;
    let first = play(card, agent, partner, &dir.join("first"));
    let second = play(card, partner, agent, &dir.join("second"));
    Pairing::from_scores(partner, &first, &second)
}

#[test]
fn every_model_has_a_card_with_its_sha256_and_coach_play_reproduces_the_scores() {
    let cards = cards();
    assert!(cards.len() >= 10, "{} cards", cards.len());
    for e in std::fs::read_dir(models()).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "onnx") {
            assert!(
                p.with_extension("json").is_file(),
                "{} has no model card",
                p.display()
            );
        }
    }
    let d = scratch("model_cards", "play");
    for (path, card) in &cards {
        let bytes = std::fs::read(models().join(&card.file)).unwrap();
        assert_eq!(
            modelcard::sha256_hex(&bytes),
            card.sha256,
            "{}: the model file's sha256",
            path.display()
        );
        let p = &card.figures.play;
        let dir = d.join(card.name());
        let sp = play(card, &p.agent, &p.agent, &dir.join("self"));
        let got = Play {
            self_play: Pairing::self_play(&p.agent, &sp),
            with_greedy: both(card, "greedy", &dir.join("greedy")),
            with_h_proxy: p
                .with_h_proxy
                .as_ref()
                .map(|h| both(card, &h.partner, &dir.join("h_proxy"))),
            ..p.clone()
        };
        let wrong = modelcard::compare(&card.figures.tolerance, (p, None), (&got, None));
        assert!(
            wrong.is_empty(),
            "{}: {}",
            path.display(),
            wrong
                .iter()
                .map(|m| m.to_string())
                .collect::<Vec<_>>()
                .join("; ")
        );
    }
}

/// The interpreter with pandas and the overcooked-ai wheel's human data dir, or None (skip) outside CI.
fn pandas_python() -> Option<(String, PathBuf)> {
    testdata::python_probe(
        "import pandas, os, overcooked_ai_py as o; print(os.path.join(os.path.dirname(o.__file__), 'data', 'human_data'))",
        "the card test recomputes held-out NLL on the 2019 human data shipped in the overcooked-ai wheel",
    )
    .map(|(py, dir)| (py, PathBuf::from(dir)))
}

#[test]
fn every_cards_held_out_nll_is_recomputed_from_the_converted_2019_data() {
    let Some((py, data)) = pandas_python() else {
        return;
    };
    let d = scratch("model_cards", "data");
    let script = testdata::repo_root().join("tests/python/human_pickle_to_csv.py");
    // Both splits at once (two processes).
    let convert = |split: &str| {
        std::process::Command::new(&py)
            .arg(&script)
            .arg(data.join(format!("clean_{split}_trials.pickle")))
            .arg(d.join(format!("clean_{split}_trials.csv")))
            .spawn()
            .unwrap()
    };
    let children = [convert("train"), convert("test")];
    for mut c in children {
        assert!(c.wait().unwrap().success());
    }
    let with_held_out: Vec<String> = cards()
        .into_iter()
        .filter(|(_, c)| c.figures.held_out.is_some())
        .map(|(p, _)| p.display().to_string())
        .collect();
    assert!(!with_held_out.is_empty());
    let mut args = vec![
        "model-card",
        "check",
        "--held-out-only",
        "--data-dir",
        s(&d),
    ];
    args.extend(with_held_out.iter().map(String::as_str));
    let out = coach(&args);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{text}{}", stderr(&out));
    // Every card's data was found by its hash (the conversion is byte-for-byte reproducible).
    assert!(!text.contains("not recomputed"), "{text}");
    assert_eq!(
        text.matches(": ok (").count(),
        with_held_out.len(),
        "{text}"
    );
}

#[test]
fn models_readme_shows_the_table_of_every_card() {
    let readme = models().join("README.md");
    ok(&["model-card", "table", s(&models()), "--check", s(&readme)]);
}

#[test]
fn a_card_that_lies_is_refused_naming_the_figure() {
    let (path, card) = cards()
        .into_iter()
        .find(|(_, c)| c.figures.play.with_h_proxy.is_none())
        .expect("a card without an H_proxy pairing (the cheapest to replay)");
    let d = scratch("model_cards", "lies");
    std::fs::copy(models().join(&card.file), d.join(&card.file)).unwrap();
    let write = |c: &ModelCard| {
        let p = d.join(path.file_name().unwrap());
        std::fs::write(&p, c.to_json()).unwrap();
        p
    };
    // The honest copy passes.
    let honest = write(&card);
    ok(&["model-card", "check", s(&honest)]);
    // One soup more with greedy than was scored.
    let mut lie = card.clone();
    lie.figures.play.with_greedy.model_first += 20.0;
    let p = write(&lie);
    let out = coach(&["model-card", "check", s(&p)]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(!out.status.success(), "{text}");
    assert!(
        text.contains("figures.play.with_greedy.model_first: the card says"),
        "{text}"
    );
    // Another model's hash.
    let mut lie = card.clone();
    lie.sha256 = "0".repeat(64);
    let p = write(&lie);
    let out = coach(&["model-card", "check", s(&p)]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stdout).contains("sha256: the card says 000"));
    // A misspelt field is an error naming it, not a default.
    let text = card.to_json().replace("\"summary\"", "\"sumary\"");
    std::fs::write(&p, text).unwrap();
    let out = coach(&["model-card", "check", s(&p)]);
    assert!(!out.status.success());
    assert!(stderr(&out).contains("sumary"), "{}", stderr(&out));
}

#[test]
fn study_check_prints_the_card_of_an_onnx_evaluation_partner() {
    let d = scratch("model_cards", "study");
    let model = models().join("bc_cramped_room_human2019.onnx");
    let toml = testdata::repo_root().join("crates/study/default-study.toml");
    let text = std::fs::read_to_string(toml).unwrap().replacen(
        "partner = \"greedy\"",
        &format!("partner = \"onnx:{}?unstick=true\"", model.display()),
        1,
    );
    let study = d.join("study.toml");
    std::fs::write(&study, text).unwrap();
    let out = ok(&["study", "check", s(&study)]);
    assert!(
        out.contains("evaluation partner's model card")
            && out.contains("bc_cramped_room_human2019 (bc, cramped_room, old dynamics)")
            && out.contains("held-out NLL 0.796"),
        "{out}"
    );
}

/// A copy of the default study with `partner` as its evaluation partner, and `coach study check`'s
/// (status, stdout, stderr) on it.
fn check_with_partner(d: &Path, partner: &str) -> (bool, String, String) {
    let toml = testdata::repo_root().join("crates/study/default-study.toml");
    let text = std::fs::read_to_string(toml).unwrap().replacen(
        "partner = \"greedy\"",
        &format!("partner = \"{partner}\""),
        1,
    );
    let study = d.join("study.toml");
    std::fs::write(&study, text).unwrap();
    let out = coach(&["study", "check", s(&study)]);
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        stderr(&out),
    )
}

#[test]
fn study_check_warns_when_a_partners_card_or_training_is_under_the_other_dynamics() {
    let d = scratch("model_cards", "dynamics");
    // The default study plays teaching_kitchen under the new dynamics; the 2019 proxy's card and
    // training are old dynamics: two warnings naming the field, the dynamics and the layout.
    let old = models().join("bc_cramped_room_human2019.onnx");
    let (ok, out, err) = check_with_partner(&d, &format!("onnx:{}?unstick=true", old.display()));
    assert!(ok, "{out}{err}");
    let warnings: Vec<&str> = err
        .lines()
        .filter(|l| l.starts_with("warning:") && l.contains("evaluation.partner"))
        .collect();
    assert_eq!(warnings.len(), 2, "{err}");
    assert!(
        warnings[0].contains("model card")
            && warnings[0].contains("says old dynamics")
            && warnings[0].contains("on teaching_kitchen under the new dynamics"),
        "{err}"
    );
    assert!(
        warnings[1].contains("trained under the old dynamics"),
        "{err}"
    );
    // A card that says new dynamics, on a model whose metadata says nothing: no warning.
    let card = modelcard::ModelCard::from_json(
        &std::fs::read_to_string(old.with_extension("json")).unwrap(),
    )
    .unwrap();
    let plain = d.join("plain.onnx");
    let bytes = policyfile_bytes();
    std::fs::write(&plain, &bytes).unwrap();
    let mut new_card = card.clone();
    new_card.dynamics = Dynamics::New;
    new_card.sha256 = modelcard::sha256_hex(&bytes);
    std::fs::write(d.join("plain.json"), new_card.to_json()).unwrap();
    let (ok, out, err) = check_with_partner(&d, &format!("onnx:{}", plain.display()));
    assert!(ok, "{out}{err}");
    assert!(out.contains("evaluation partner's model card"), "{out}");
    assert!(!err.contains("evaluation.partner:"), "{err}");
    // The same card saying old: one warning (the card's), none from metadata.
    let mut old_card = new_card;
    old_card.dynamics = Dynamics::Old;
    std::fs::write(d.join("plain.json"), old_card.to_json()).unwrap();
    let (_, _, err) = check_with_partner(&d, &format!("onnx:{}", plain.display()));
    assert_eq!(err.matches("evaluation.partner:").count(), 1, "{err}");
    assert_eq!(err.matches("says old dynamics").count(), 1, "{err}");
    // The zoo's teaching_kitchen partner: new dynamics on both counts, no warning.
    let tk = models().join("ppo_sp_teaching_kitchen.onnx");
    let (ok, out, err) = check_with_partner(&d, &format!("onnx:{}", tk.display()));
    assert!(ok, "{out}{err}");
    assert!(
        out.contains("ppo_sp_teaching_kitchen (ppo_sp, teaching_kitchen, new dynamics)"),
        "{out}"
    );
    assert!(!err.contains("evaluation.partner:"), "{err}");
}

/// A small featurized ONNX policy with no `coach.dynamics` metadata.
fn policyfile_bytes() -> Vec<u8> {
    use rand::SeedableRng;
    let mut rng = rand::rngs::StdRng::seed_from_u64(7);
    let layers = policyfile::random_mlp(&[96, 8, 6], &mut rng);
    policyfile::mlp(&layers, policyfile::Encoding::Featurized, &[]).unwrap()
}
