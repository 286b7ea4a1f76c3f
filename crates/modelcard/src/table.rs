//! The markdown table of every card, as `models/README.md` shows it.

use crate::card::{ModelCard, Pairing};

/// Numbers as the table prints them: fixed decimals, `-` for what does not apply.
fn num(x: Option<f64>, decimals: usize) -> String {
    x.map_or("-".into(), |v| format!("{v:.decimals$}"))
}

fn score(p: Option<&Pairing>) -> String {
    p.map_or("-".into(), |p| format!("{:.1} ± {:.1}", p.mean, p.sem))
}

/// The table of `cards` (in the order given): one row per model with its kind, layout, dynamics,
/// held-out figures and scores. The same cards always give the same text.
pub fn table(cards: &[ModelCard]) -> String {
    let mut s = String::from(
        "| model | kind | layout | dynamics | held-out NLL | prior NLL | ratio | accuracy | always stay | \
         self-play | with greedy | with H_proxy | games per seat order |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for c in cards {
        let h = c.figures.held_out.as_ref();
        let p = &c.figures.play;
        let dynamics = match c.dynamics {
            crate::Dynamics::Old => "old",
            crate::Dynamics::New => "new",
        };
        s.push_str(&format!(
            "| [`{}`]({}) | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
            c.name(),
            card_file(c),
            c.kind.name(),
            c.layout,
            dynamics,
            num(h.map(|h| h.nll), 3),
            num(h.map(|h| h.prior_nll), 3),
            num(h.map(|h| h.ratio), 3),
            num(h.and_then(|h| h.accuracy), 3),
            num(h.map(|h| h.always_stay_accuracy), 3),
            score(Some(&p.self_play)),
            score(Some(&p.with_greedy)),
            score(p.with_h_proxy.as_ref()),
            p.episodes,
        ));
    }
    s
}

/// The card's own file name (`<name>.json`).
fn card_file(c: &ModelCard) -> String {
    format!("{}.json", c.name())
}
