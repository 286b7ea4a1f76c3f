//! Recomputed figures against a card's: what differs by more than the card's tolerance.

use crate::card::{HeldOut, Pairing, Play, Tolerance};

/// One figure that a recomputation did not reproduce.
#[derive(Clone, Debug, PartialEq)]
pub struct Mismatch {
    /// Which figure (e.g. `figures.play.with_greedy.model_first`).
    pub field: String,
    /// The card's value.
    pub card: String,
    /// The recomputed value.
    pub recomputed: String,
}

impl std::fmt::Display for Mismatch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{}: the card says {}, recomputed {}",
            self.field, self.card, self.recomputed
        )
    }
}

/// Collects the differences between two sets of figures.
struct Diff<'a> {
    tol: &'a Tolerance,
    out: Vec<Mismatch>,
}

impl Diff<'_> {
    fn num(&mut self, field: &str, card: f64, got: f64, tol: f64) {
        let same = card == got || (card - got).abs() <= tol;
        if !same {
            self.out.push(Mismatch {
                field: field.into(),
                card: card.to_string(),
                recomputed: got.to_string(),
            });
        }
    }

    fn exact<T: PartialEq + std::fmt::Debug>(&mut self, field: &str, card: &T, got: &T) {
        if card != got {
            self.out.push(Mismatch {
                field: field.into(),
                card: format!("{card:?}"),
                recomputed: format!("{got:?}"),
            });
        }
    }

    fn pairing(&mut self, field: &str, card: &Pairing, got: &Pairing) {
        let t = self.tol.score;
        self.exact(&format!("{field}.partner"), &card.partner, &got.partner);
        self.num(
            &format!("{field}.model_first"),
            card.model_first,
            got.model_first,
            t,
        );
        self.num(
            &format!("{field}.model_second"),
            card.model_second,
            got.model_second,
            t,
        );
        self.num(&format!("{field}.mean"), card.mean, got.mean, t);
        self.num(&format!("{field}.sem"), card.sem, got.sem, t);
    }
}

/// The figures of `got` that differ from `card`'s beyond `tol`: play settings must be equal,
/// scores within `tol.score`, held-out figures within `tol.nll` (`held_out` is compared only when
/// both are given: the data may be unavailable to the checker).
pub fn compare(
    tol: &Tolerance,
    card: (&Play, Option<&HeldOut>),
    got: (&Play, Option<&HeldOut>),
) -> Vec<Mismatch> {
    let mut d = Diff {
        tol,
        out: Vec::new(),
    };
    let (cp, gp) = (card.0, got.0);
    let f = "figures.play";
    d.exact(&format!("{f}.episodes"), &cp.episodes, &gp.episodes);
    d.exact(&format!("{f}.horizon"), &cp.horizon, &gp.horizon);
    d.exact(&format!("{f}.seed"), &cp.seed, &gp.seed);
    d.exact(&format!("{f}.agent"), &cp.agent, &gp.agent);
    d.pairing(&format!("{f}.self_play"), &cp.self_play, &gp.self_play);
    d.pairing(
        &format!("{f}.with_greedy"),
        &cp.with_greedy,
        &gp.with_greedy,
    );
    match (&cp.with_h_proxy, &gp.with_h_proxy) {
        (Some(c), Some(g)) => d.pairing(&format!("{f}.with_h_proxy"), c, g),
        (None, None) => {}
        (c, g) => d.exact(
            &format!("{f}.with_h_proxy"),
            &c.as_ref().map(|p| &p.partner),
            &g.as_ref().map(|p| &p.partner),
        ),
    }
    if let (Some(c), Some(g)) = (card.1, got.1) {
        let f = "figures.held_out";
        let t = tol.nll;
        d.exact(&format!("{f}.data.sha256"), &c.data.sha256, &g.data.sha256);
        d.exact(
            &format!("{f}.prior_data.sha256"),
            &c.prior_data.sha256,
            &g.prior_data.sha256,
        );
        d.exact(&format!("{f}.games"), &c.games, &g.games);
        d.exact(&format!("{f}.examples"), &c.examples, &g.examples);
        d.num(&format!("{f}.nll"), c.nll, g.nll, t);
        d.num(&format!("{f}.prior_nll"), c.prior_nll, g.prior_nll, t);
        d.num(&format!("{f}.ratio"), c.ratio, g.ratio, t);
        d.num(
            &format!("{f}.always_stay_accuracy"),
            c.always_stay_accuracy,
            g.always_stay_accuracy,
            t,
        );
        match (c.accuracy, g.accuracy) {
            (Some(a), Some(b)) => d.num(&format!("{f}.accuracy"), a, b, t),
            (a, b) => d.exact(&format!("{f}.accuracy"), &a, &b),
        }
    }
    d.out
}
