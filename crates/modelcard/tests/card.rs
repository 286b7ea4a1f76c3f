//! A card survives a JSON round trip, the committed cards parse, a wrong schema or field is refused
//! with its path, and `compare` names each figure outside the tolerance and only those.

use modelcard::{compare, ModelCard, Pairing};

fn committed() -> ModelCard {
    let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../models/bc_cramped_room_human2019.json");
    ModelCard::from_json(&std::fs::read_to_string(p).unwrap()).unwrap()
}

#[test]
fn a_card_round_trips_through_json_and_keeps_its_bytes() {
    let c = committed();
    let text = c.to_json();
    assert_eq!(ModelCard::from_json(&text).unwrap(), c);
    assert_eq!(c.name(), "bc_cramped_room_human2019");
}

#[test]
fn an_unknown_schema_or_field_is_refused_with_its_path() {
    let c = committed();
    let e = ModelCard::from_json(&c.to_json().replacen("\"schema\": 1", "\"schema\": 2", 1))
        .unwrap_err()
        .to_string();
    assert!(e.contains("schema 2"), "{e}");
    let e = ModelCard::from_json(&c.to_json().replacen("\"episodes\"", "\"episode\"", 1))
        .unwrap_err()
        .to_string();
    assert!(e.contains("figures.play") && e.contains("episode"), "{e}");
}

#[test]
fn compare_names_each_figure_beyond_the_tolerance() {
    let c = committed();
    let p = &c.figures.play;
    let h = c.figures.held_out.as_ref();
    assert!(compare(&c.figures.tolerance, (p, h), (p, h)).is_empty());
    let mut q = p.clone();
    q.with_greedy.model_first += c.figures.tolerance.score / 2.0; // within
    q.self_play.mean += 1.0; // beyond
    let mut g = h.unwrap().clone();
    g.nll += 0.01;
    let wrong = compare(&c.figures.tolerance, (p, h), (&q, Some(&g)));
    let fields: Vec<&str> = wrong.iter().map(|m| m.field.as_str()).collect();
    assert_eq!(
        fields,
        ["figures.play.self_play.mean", "figures.held_out.nll"],
        "{wrong:?}"
    );
}

#[test]
fn pairing_figures_are_the_mean_and_its_standard_error() {
    let p = Pairing::from_scores("greedy", &[0.0, 40.0], &[20.0, 20.0]);
    assert_eq!((p.model_first, p.model_second, p.mean), (20.0, 20.0, 20.0));
    // sd of [0, 40, 20, 20] = sqrt(800 / 3); sem = sd / 2.
    assert!((p.sem - (800.0f64 / 3.0).sqrt() / 2.0).abs() < 1e-12);
    let s = Pairing::self_play("x", &[10.0, 30.0]);
    assert_eq!((s.model_first, s.model_second, s.mean), (20.0, 20.0, 20.0));
    assert!((s.sem - 10.0).abs() < 1e-12);
}
