//! The card's types. Every figure says what it was measured on, so it can be recomputed.
//!
//! Serialized with serde (snake_case field names, enums as lowercase strings, `null` for what does
//! not apply). Unknown fields are refused so a misspelt field is an error, not a silent default.

use serde::{Deserialize, Serialize};

use crate::CardError;

/// The card format's version.
pub const SCHEMA: u32 = 1;

/// What kind of partner a model is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Kind {
    /// Behaviour cloning of recorded play (a human proxy when the play was human).
    Bc,
    /// PPO trained in self-play.
    PpoSp,
    /// PPO trained with a BC model as its partner ("human-aware", Carroll et al. 2019).
    PpoBc,
}

impl Kind {
    /// The name used in cards and on the command line.
    pub const fn name(self) -> &'static str {
        match self {
            Kind::Bc => "bc",
            Kind::PpoSp => "ppo_sp",
            Kind::PpoBc => "ppo_bc",
        }
    }
}

/// The kitchen rules a model was made for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Dynamics {
    /// Cooking starts with an empty-handed interact (the reference's default).
    New,
    /// Cooking starts by itself at three ingredients (`old_dynamics=True`, the 2019 data's).
    Old,
}

/// The observation a model reads (docs/encodings.md).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Encoding {
    /// `featurize_state`, `[N, 96]` for two pots.
    Featurized,
    /// `lossless_state_encoding`, `[N, W, H, 26]`.
    Lossless,
}

/// One file a model was made from or measured on, identified by its hash.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DataFile {
    /// What the hash is of: `converted_csv` (the human-trials CSV coach read) or `source_pickle`.
    pub role: String,
    /// The file's name as it was read (a scratch path; the data is never committed).
    pub name: String,
    /// Lowercase hex sha256 of the file's bytes.
    pub sha256: String,
}

/// The recorded play a model learnt from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Data {
    /// Where the data comes from, in words (e.g. the wheel and the pickle's path in it).
    pub source: String,
    /// Which part: `train` or `test` (the 2019 data's clean splits), or another name.
    pub split: String,
    /// How the source became what coach read (the conversion command), if it was converted.
    pub conversion: Option<String>,
    /// The files, each hashed: the converted CSV coach read, and the source it came from.
    pub files: Vec<DataFile>,
    /// Games of this layout in the data.
    pub games: usize,
    /// (state, action) examples those games gave.
    pub examples: usize,
}

/// The command that made the model, its seed and its budget.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MadeBy {
    /// The exact command line (paths as they were given).
    pub command: String,
    /// The seed every random choice of training came from.
    pub seed: u64,
    /// What training cost: epochs or environment steps, and wall time on the stated machine.
    pub budget: String,
}

/// Held-out prediction of recorded (human) actions: the figure of merit of a human model.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HeldOut {
    /// The held-out games (never trained on), hashed.
    pub data: DataFile,
    /// The data the frequency prior was fitted on (the model's training data), hashed.
    pub prior_data: DataFile,
    /// Held-out games of this layout.
    pub games: usize,
    /// Held-out examples (every step of every human player).
    pub examples: usize,
    /// The model's mean negative log-likelihood per action (natural log), softmax of its logits.
    pub nll: f64,
    /// The action-frequency prior's NLL on the same examples.
    pub prior_nll: f64,
    /// `nll / prior_nll` (below 1 beats the prior).
    pub ratio: f64,
    /// The model's arg-max accuracy (meaningful for BC only; `null` for other kinds).
    pub accuracy: Option<f64>,
    /// Always-stay's accuracy on the same examples (the accuracy to beat).
    pub always_stay_accuracy: f64,
}

/// Mean scores of one pairing over the card's episodes, each seat order and both together.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Pairing {
    /// The partner's agent name as `coach play --agents` takes it.
    pub partner: String,
    /// Mean sparse score with the model as player 0.
    pub model_first: f64,
    /// Mean sparse score with the model as player 1.
    pub model_second: f64,
    /// The mean of both seat orders (the figure quoted).
    pub mean: f64,
    /// Standard error of `mean` over the games (`2 × episodes`; `episodes` for self-play, where
    /// both seats are the model and `model_first` = `model_second` = `mean`).
    pub sem: f64,
}

impl Pairing {
    /// The figures of a pairing from the sparse scores with the model first and second.
    pub fn from_scores(partner: &str, first: &[f64], second: &[f64]) -> Pairing {
        let all: Vec<f64> = first.iter().chain(second).copied().collect();
        Pairing {
            partner: partner.into(),
            model_first: mean(first),
            model_second: mean(second),
            mean: mean(&all),
            sem: sem(&all),
        }
    }

    /// The figures of self-play from its games' scores (both seats the model; counted once).
    pub fn self_play(partner: &str, scores: &[f64]) -> Pairing {
        let m = mean(scores);
        Pairing {
            partner: partner.into(),
            model_first: m,
            model_second: m,
            mean: m,
            sem: sem(scores),
        }
    }
}

/// The mean (0 for none).
fn mean(x: &[f64]) -> f64 {
    if x.is_empty() {
        return 0.0;
    }
    x.iter().sum::<f64>() / x.len() as f64
}

/// The standard error of the mean: sample standard deviation / √n (0 below two values).
fn sem(x: &[f64]) -> f64 {
    if x.len() < 2 {
        return 0.0;
    }
    let m = mean(x);
    let n = x.len() as f64;
    ((x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (n - 1.0)) / n).sqrt()
}

/// Scores in play: `coach play` games of `horizon` steps, seeds `seed + i·0x9E3779B97F4A7C15`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Play {
    /// Games per seat order of each pairing.
    pub episodes: usize,
    /// Steps per game.
    pub horizon: u32,
    /// `coach play --seed` of every pairing.
    pub seed: u64,
    /// The model's agent name (`onnx:FILE` plus options) as played, the file relative to the card.
    pub agent: String,
    /// The model with itself (both seats the same agent).
    pub self_play: Pairing,
    /// The model with the greedy bot.
    pub with_greedy: Pairing,
    /// The model with the held-out human proxy (`null` for the proxy itself).
    pub with_h_proxy: Option<Pairing>,
}

/// How far a recomputed figure may be from the card's and still agree.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Tolerance {
    /// Absolute difference allowed on an NLL, ratio or accuracy.
    pub nll: f64,
    /// Absolute difference allowed on a mean score (points).
    pub score: f64,
    /// Why these values: what can differ between two honest runs.
    pub why: String,
}

/// Every measured figure, with the tolerance a recomputation is held to.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Figures {
    /// Held-out prediction of human actions (`null` when not measured).
    pub held_out: Option<HeldOut>,
    /// Scores in play.
    pub play: Play,
    /// The tolerance the card's test holds recomputations to.
    pub tolerance: Tolerance,
}

/// A model card (`models/<name>.json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelCard {
    /// The card format's version ([`SCHEMA`]).
    pub schema: u32,
    /// The model file, relative to the card's directory.
    pub file: String,
    /// Lowercase hex sha256 of the model file.
    pub sha256: String,
    /// What kind of partner it is.
    pub kind: Kind,
    /// One sentence: what the model is and what it is for.
    pub summary: String,
    /// The layout it plays.
    pub layout: String,
    /// The rules it was made for.
    pub dynamics: Dynamics,
    /// The observation it reads.
    pub encoding: Encoding,
    /// The recorded play it learnt from (`null` for models trained only in simulation).
    pub data: Option<Data>,
    /// The partner model it trained with (`ppo_bc`), relative to the card's directory.
    pub partner: Option<String>,
    /// The command, seed and budget that made it.
    pub made_by: MadeBy,
    /// Its figures.
    pub figures: Figures,
}

impl ModelCard {
    /// Parses a card, naming the field (or line and column) of anything wrong.
    pub fn from_json(text: &str) -> Result<ModelCard, CardError> {
        let de = &mut serde_json::Deserializer::from_str(text);
        let card: ModelCard =
            serde_path_to_error::deserialize(de).map_err(|e| CardError::Json {
                path: e.path().to_string(),
                why: e.inner().to_string(),
            })?;
        if card.schema != crate::SCHEMA {
            return Err(CardError::Schema { got: card.schema });
        }
        Ok(card)
    }

    /// The card as pretty JSON with a final newline (the form committed in `models/`).
    pub fn to_json(&self) -> String {
        let mut s = serde_json::to_string_pretty(self).expect("a card always serializes");
        s.push('\n');
        s
    }

    /// The model's name: its file name without `.onnx`.
    pub fn name(&self) -> &str {
        let base = self.file.rsplit('/').next().unwrap_or(&self.file);
        base.strip_suffix(".onnx").unwrap_or(base)
    }
}
