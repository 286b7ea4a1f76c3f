//! The training loop: the reference's BC recipe (human_aware_rl `behavior_cloning_tf2.py`).
//!
//! MLP 64-64 ReLU, 6 logits, softmax cross-entropy, Adam at 1e-3, batch 64, at most 100 epochs, the
//! last 15% of the examples held out for validation (Keras `validation_split`), the training part
//! reshuffled every epoch. Two Keras callbacks are reproduced, both watching the **validation** loss
//! (the reference watches the training loss, which never tells when the model starts to overfit):
//! early stopping with patience 20 (Keras `EarlyStopping`, `min_delta` 0), and learning-rate
//! reduction on plateau with the reference's own factor 0.1 and patience 3 (Keras
//! `ReduceLROnPlateau`, `min_delta` 1e-4, no cooldown). The weights of the epoch with the lowest
//! validation loss (the held-out negative log-likelihood per action, natural log) are the result (the reference checkpoints its best epoch by training loss but
//! saves the last epoch's model as its result).
//!
//! Everything is seeded: one ChaCha8 stream draws the initial weights, then every epoch's shuffle.
//! On the CPU, candle's kernels are deterministic, so the same data and seed give the same weights.

use candle_core::{DType, Device, Tensor};
use candle_nn::optim::{AdamW, Optimizer, ParamsAdamW};
use rand::seq::SliceRandom;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::dataset::Dataset;
use crate::model::Mlp;
use crate::BcError;

/// Hyper-parameters of a training run; [`Recipe::default`] is the reference's.
#[derive(Clone, Debug, PartialEq)]
pub struct Recipe {
    /// Hidden layer widths.
    pub hidden: Vec<usize>,
    /// Adam's initial learning rate.
    pub learning_rate: f64,
    /// Examples per gradient step.
    pub batch_size: usize,
    /// Most epochs to run.
    pub max_epochs: usize,
    /// Fraction of the examples (the last ones) held out for validation.
    pub validation_split: f64,
    /// Epochs without a lower validation loss before training stops.
    pub early_stopping_patience: usize,
    /// Epochs without a validation loss lower by `plateau_min_delta` before the rate is cut.
    pub plateau_patience: usize,
    /// What the learning rate is multiplied by on a plateau.
    pub plateau_factor: f64,
    /// The improvement that counts for the plateau rule.
    pub plateau_min_delta: f64,
    /// Decoupled weight decay (AdamW's); 0 is the reference's plain Adam.
    pub weight_decay: f64,
}

impl Default for Recipe {
    fn default() -> Recipe {
        Recipe {
            hidden: vec![64, 64],
            learning_rate: 1e-3,
            batch_size: 64,
            max_epochs: 100,
            validation_split: 0.15,
            early_stopping_patience: 20,
            plateau_patience: 3,
            plateau_factor: 0.1,
            plateau_min_delta: 1e-4,
            weight_decay: 0.0,
        }
    }
}

/// Loss and accuracy after one epoch.
#[derive(Clone, Debug, PartialEq)]
pub struct EpochReport {
    /// 1-based epoch number.
    pub epoch: usize,
    /// Mean cross-entropy over the epoch's training batches (as Keras reports it).
    pub train_loss: f64,
    /// Fraction of training examples whose arg-max logit was the recorded action, during the epoch.
    pub train_accuracy: f64,
    /// Mean cross-entropy over the validation examples at the end of the epoch: their negative
    /// log-likelihood per action (natural log), the figure the best epoch is chosen by.
    pub val_loss: f64,
    /// Validation accuracy at the end of the epoch.
    pub val_accuracy: f64,
    /// The learning rate the epoch trained with.
    pub learning_rate: f64,
}

/// Why training stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stop {
    /// All `max_epochs` ran.
    MaxEpochs,
    /// The validation loss had not improved for `early_stopping_patience` epochs.
    EarlyStopping,
}

/// A trained network and how it got there.
#[derive(Debug)]
pub struct Trained {
    /// The network, holding the weights of the best epoch.
    pub model: Mlp,
    /// One report per epoch run.
    pub history: Vec<EpochReport>,
    /// The epoch (1-based) whose weights were kept: the lowest validation NLL.
    pub best_epoch: usize,
    /// Why the loop ended.
    pub stop: Stop,
    /// Examples trained on.
    pub train_examples: usize,
    /// Examples validated on.
    pub val_examples: usize,
}

impl Trained {
    /// The report of the kept epoch.
    pub fn best(&self) -> &EpochReport {
        &self.history[self.best_epoch - 1]
    }
}

/// Trains an MLP on `data` with `recipe`, every random draw from `seed`; `on_epoch` sees each
/// epoch's report as it finishes.
pub fn train(
    data: &Dataset,
    recipe: &Recipe,
    seed: u64,
    mut on_epoch: impl FnMut(&EpochReport),
) -> Result<Trained, BcError> {
    if recipe.batch_size == 0 || recipe.max_epochs == 0 {
        return Err(BcError::Recipe(
            "batch size and epochs must be at least 1".into(),
        ));
    }
    let (train_set, val_set) = data.split_validation(recipe.validation_split);
    if train_set.is_empty() || val_set.is_empty() {
        return Err(BcError::TooFewExamples {
            examples: data.len(),
            validation_split: recipe.validation_split,
        });
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut widths = vec![data.dim()];
    widths.extend_from_slice(&recipe.hidden);
    widths.push(kitchen::Action::ALL.len());
    let model = Mlp::new(&widths, &mut rng)?;
    let mut opt = AdamW::new(
        model.vars(),
        ParamsAdamW {
            lr: recipe.learning_rate,
            beta1: 0.9,
            beta2: 0.999,
            eps: 1e-7, // Keras's Adam default
            weight_decay: recipe.weight_decay,
        },
    )?;
    let device = model.device().clone();
    let (val_x, val_y) = batch_tensors(&val_set, &(0..val_set.len()).collect::<Vec<_>>(), &device)?;

    let mut order: Vec<usize> = (0..train_set.len()).collect();
    let mut history = Vec::new();
    let (mut best_loss, mut best_epoch, mut best_weights) = (f64::INFINITY, 0, model.snapshot()?);
    let mut stop_wait = 0;
    let (mut plateau_best, mut plateau_wait) = (f64::INFINITY, 0);
    let mut stop = Stop::MaxEpochs;
    for epoch in 1..=recipe.max_epochs {
        order.shuffle(&mut rng);
        let lr = opt.learning_rate();
        let (mut loss_sum, mut correct) = (0.0f64, 0usize);
        for chunk in order.chunks(recipe.batch_size) {
            let (x, y) = batch_tensors(&train_set, chunk, &device)?;
            let logits = model.forward(&x)?;
            let loss = candle_nn::loss::cross_entropy(&logits, &y)?;
            loss_sum += loss.to_scalar::<f32>()? as f64 * chunk.len() as f64;
            correct += count_correct(&logits, &y)?;
            opt.backward_step(&loss)?;
        }
        let logits = model.forward(&val_x)?;
        let val_loss = candle_nn::loss::cross_entropy(&logits, &val_y)?.to_scalar::<f32>()? as f64;
        let report = EpochReport {
            epoch,
            train_loss: loss_sum / train_set.len() as f64,
            train_accuracy: correct as f64 / train_set.len() as f64,
            val_loss,
            val_accuracy: count_correct(&logits, &val_y)? as f64 / val_set.len() as f64,
            learning_rate: lr,
        };
        on_epoch(&report);
        history.push(report);
        if !val_loss.is_finite() {
            return Err(BcError::Diverged { epoch });
        }
        // Early stopping (Keras EarlyStopping, min_delta 0) and the best weights.
        if val_loss < best_loss {
            (best_loss, best_epoch, best_weights) = (val_loss, epoch, model.snapshot()?);
            stop_wait = 0;
        } else {
            stop_wait += 1;
            if stop_wait >= recipe.early_stopping_patience {
                stop = Stop::EarlyStopping;
                break;
            }
        }
        // Learning-rate reduction on plateau (Keras ReduceLROnPlateau, mode min, no cooldown).
        if val_loss < plateau_best - recipe.plateau_min_delta {
            (plateau_best, plateau_wait) = (val_loss, 0);
        } else {
            plateau_wait += 1;
            if plateau_wait >= recipe.plateau_patience {
                opt.set_learning_rate(lr * recipe.plateau_factor);
                plateau_wait = 0;
            }
        }
    }
    model.restore(&best_weights)?;
    Ok(Trained {
        model,
        history,
        best_epoch,
        stop,
        train_examples: train_set.len(),
        val_examples: val_set.len(),
    })
}

/// The rows `idx` of `data` as an input tensor `[n, dim]` and a label tensor `[n]`.
fn batch_tensors(
    data: &Dataset,
    idx: &[usize],
    device: &Device,
) -> Result<(Tensor, Tensor), BcError> {
    let mut xs = Vec::with_capacity(idx.len() * data.dim());
    let mut ys = Vec::with_capacity(idx.len());
    for &i in idx {
        xs.extend_from_slice(data.input(i));
        ys.push(data.label(i));
    }
    Ok((
        Tensor::from_vec(xs, (idx.len(), data.dim()), device)?,
        Tensor::from_vec(ys, idx.len(), device)?,
    ))
}

/// How many rows' arg-max logit (first on ties) equals the label.
fn count_correct(logits: &Tensor, labels: &Tensor) -> Result<usize, BcError> {
    let pred = logits.argmax_keepdim(1)?.flatten_all()?;
    let eq = pred.eq(&labels.to_dtype(pred.dtype())?)?;
    Ok(eq.to_dtype(DType::U32)?.sum_all()?.to_scalar::<u32>()? as usize)
}

/// Fraction of `data`'s examples whose arg-max logit (first on ties) is the recorded action.
pub fn accuracy(model: &Mlp, data: &Dataset) -> Result<f64, BcError> {
    if data.is_empty() {
        return Ok(0.0);
    }
    let logits = model.logits(data.inputs())?;
    let k = model.outputs();
    let correct = (0..data.len())
        .filter(|&i| argmax(&logits[i * k..(i + 1) * k]) == data.label(i) as usize)
        .count();
    Ok(correct as f64 / data.len() as f64)
}

/// Index of the largest value, the first one on ties.
pub fn argmax(xs: &[f32]) -> usize {
    let mut best = 0;
    for (i, &x) in xs.iter().enumerate() {
        if x > xs[best] {
            best = i;
        }
    }
    best
}
