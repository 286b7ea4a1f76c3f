//! Held-out figures of merit for a behaviour-cloned policy.
//!
//! Accuracy is the wrong figure for a human model: people press nothing on most steps, so
//! "always stay" scores about as well as any model. The right figure is the negative
//! log-likelihood per action (natural log) of held-out play, set beside that of the baseline that
//! knows only how often each action is taken ([`FrequencyPrior`], fitted on the training data).

use kitchen::Action;

use crate::dataset::Dataset;
use crate::model::Mlp;
use crate::BcError;

/// Mean negative log-likelihood (natural log) of `data`'s recorded actions under `model`'s softmax;
/// 0 for no examples. Computed in `f64` with the log-sum-exp shift.
pub fn nll(model: &Mlp, data: &Dataset) -> Result<f64, BcError> {
    if data.is_empty() {
        return Ok(0.0);
    }
    let logits = model.logits(data.inputs())?;
    let k = model.outputs();
    let total: f64 = (0..data.len())
        .map(|i| nll_of_logits(&logits[i * k..(i + 1) * k], data.label(i) as usize))
        .sum();
    Ok(total / data.len() as f64)
}

/// `-log softmax(logits)[label]`, in `f64`.
pub fn nll_of_logits(logits: &[f32], label: usize) -> f64 {
    let max = logits
        .iter()
        .fold(f64::NEG_INFINITY, |m, &x| m.max(x as f64));
    let lse = max
        + logits
            .iter()
            .map(|&x| (x as f64 - max).exp())
            .sum::<f64>()
            .ln();
    lse - logits[label] as f64
}

/// The action-frequency baseline: every state gets the training data's action frequencies.
#[derive(Clone, Debug, PartialEq)]
pub struct FrequencyPrior {
    /// Probability of each action, in [`Action::ALL`] order (the maximum-likelihood frequencies).
    pub probs: [f64; 6],
}

impl FrequencyPrior {
    /// The frequencies of `data`'s actions (unsmoothed; all zero for no examples).
    pub fn fit(data: &Dataset) -> FrequencyPrior {
        let counts = data.action_counts();
        let n = data.len().max(1) as f64;
        FrequencyPrior {
            probs: counts.map(|c| c as f64 / n),
        }
    }

    /// Mean negative log-likelihood of `data`'s actions (natural log); infinite when an action
    /// the training data never took appears, 0 for no examples.
    pub fn nll(&self, data: &Dataset) -> f64 {
        if data.is_empty() {
            return 0.0;
        }
        let counts = data.action_counts();
        let total: f64 = counts
            .iter()
            .zip(self.probs)
            .filter(|(&c, _)| c > 0)
            .map(|(&c, p)| -(c as f64) * p.ln())
            .sum();
        total / data.len() as f64
    }
}

/// Fraction of `data`'s actions that are "stay": the accuracy of always predicting it.
pub fn always_stay_accuracy(data: &Dataset) -> f64 {
    if data.is_empty() {
        return 0.0;
    }
    data.action_counts()[Action::Stay.index()] as f64 / data.len() as f64
}

/// The figures of merit of a model on one held-out set.
#[derive(Clone, Debug, PartialEq)]
pub struct HeldOut {
    /// Examples evaluated.
    pub examples: usize,
    /// The model's mean NLL per action.
    pub nll: f64,
    /// The frequency prior's mean NLL on the same examples.
    pub prior_nll: f64,
    /// The model's arg-max accuracy.
    pub accuracy: f64,
    /// Always-stay's accuracy on the same examples.
    pub always_stay_accuracy: f64,
}

impl HeldOut {
    /// `model` and `prior` evaluated on `data`.
    pub fn evaluate(
        model: &Mlp,
        prior: &FrequencyPrior,
        data: &Dataset,
    ) -> Result<HeldOut, BcError> {
        Ok(HeldOut {
            examples: data.len(),
            nll: nll(model, data)?,
            prior_nll: prior.nll(data),
            accuracy: crate::train::accuracy(model, data)?,
            always_stay_accuracy: always_stay_accuracy(data),
        })
    }

    /// The model's NLL as a fraction of the prior's (below 1 beats the prior).
    pub fn ratio(&self) -> f64 {
        self.nll / self.prior_nll
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn data(actions: &[Action]) -> Dataset {
        let mut d = Dataset::new(1);
        for &a in actions {
            d.push(&[0.0], a).unwrap();
        }
        d
    }

    #[test]
    fn the_nll_of_logits_is_minus_the_log_softmax() {
        // Uniform logits: log 6 whatever the label.
        assert!((nll_of_logits(&[0.0; 6], 3) - 6f64.ln()).abs() < 1e-12);
        // Large logits do not overflow (the log-sum-exp shift).
        let l = [1000.0, 1000.0 + 2f32.ln(), 1000.0, 1000.0, 1000.0, 1000.0];
        assert!((nll_of_logits(&l, 1) - (7f64 / 2.0).ln()).abs() < 1e-4);
    }

    #[test]
    fn the_prior_is_the_training_frequencies_and_always_stay_counts_stays() {
        use Action::*;
        let train = data(&[Stay, Stay, Stay, North]);
        let p = FrequencyPrior::fit(&train);
        assert_eq!(p.probs[Stay.index()], 0.75);
        assert_eq!(p.probs[North.index()], 0.25);
        let test = data(&[Stay, North]);
        let want = -(0.75f64.ln() + 0.25f64.ln()) / 2.0;
        assert!((p.nll(&test) - want).abs() < 1e-12);
        assert_eq!(always_stay_accuracy(&test), 0.5);
        // An action the training data never took has probability 0 under the prior.
        assert!(p.nll(&data(&[Interact])).is_infinite());
    }
}
