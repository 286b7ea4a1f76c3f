//! The questionnaire after the evaluation: items as the study file declares them, and the check of
//! a participant's answers against them (so a record never holds an answer off the scale).

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// What kind of answer an item takes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ItemKind {
    /// A point on a 1..=scale Likert scale.
    Likert,
    /// Free text.
    Text,
}

/// One `[[survey]]` item.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SurveyItem {
    /// Stable identifier (letters, digits, `_`), the column value in the export.
    pub id: String,
    /// `likert` or `text`.
    pub kind: ItemKind,
    /// The question or statement shown.
    pub text: String,
    /// Likert only: number of points (2..=11); answers are 1..=scale.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scale: Option<u8>,
    /// Likert only: labels of the lowest and highest point.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub anchors: Option<[String; 2]>,
    /// Text only: longest accepted answer in characters (default 2000).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_chars: Option<usize>,
    /// Whether the item must be answered (default true).
    #[serde(default = "yes")]
    pub required: bool,
}

fn yes() -> bool {
    true
}

/// Longest free-text answer when an item does not say.
pub const DEFAULT_MAX_CHARS: usize = 2000;

/// One answer: a Likert point or a text (JSON `5` or `"..."`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Answer {
    /// A Likert point, 1-based.
    Point(u32),
    /// Free text.
    Text(String),
}

impl Answer {
    /// The answer as a table cell.
    pub fn as_cell(&self) -> String {
        match self {
            Answer::Point(p) => p.to_string(),
            Answer::Text(t) => t.clone(),
        }
    }
}

/// Checks the file's items; the error is (field path, reason).
pub(crate) fn check_items(items: &[SurveyItem]) -> Result<(), (String, String)> {
    let mut seen = std::collections::HashSet::new();
    for (i, item) in items.iter().enumerate() {
        let at = |f: &str| format!("survey[{i}].{f}");
        if item.id.is_empty()
            || !item
                .id
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_')
        {
            return Err((
                at("id"),
                format!("{:?} must be non-empty letters, digits and '_'", item.id),
            ));
        }
        if !seen.insert(item.id.as_str()) {
            return Err((
                at("id"),
                format!("{:?} is used by an earlier item", item.id),
            ));
        }
        if item.text.trim().is_empty() {
            return Err((at("text"), "must not be empty".into()));
        }
        match item.kind {
            ItemKind::Likert => {
                match item.scale {
                    None => {
                        return Err((at("scale"), "a likert item needs a scale (e.g. 7)".into()))
                    }
                    Some(s) if !(2..=11).contains(&s) => {
                        return Err((at("scale"), format!("{s} points; use 2 to 11")))
                    }
                    Some(_) => {}
                }
                if item.max_chars.is_some() {
                    return Err((at("max_chars"), "only text items take max_chars".into()));
                }
            }
            ItemKind::Text => {
                if item.scale.is_some() {
                    return Err((at("scale"), "only likert items take a scale".into()));
                }
                if item.anchors.is_some() {
                    return Err((at("anchors"), "only likert items take anchors".into()));
                }
                if item.max_chars == Some(0) {
                    return Err((at("max_chars"), "must be at least 1".into()));
                }
            }
        }
    }
    Ok(())
}

/// Why a set of answers is refused: the item and the reason.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("survey item {item:?}: {reason}")]
pub struct AnswerError {
    /// The item id (or the unknown key).
    pub item: String,
    /// What is wrong.
    pub reason: String,
}

/// Checks answers against the items: every required item answered, every answer of the right kind
/// and in range, no unknown keys. Empty text counts as unanswered.
pub fn check_answers(
    items: &[SurveyItem],
    answers: &BTreeMap<String, Answer>,
) -> Result<(), AnswerError> {
    let err = |item: &str, reason: String| AnswerError {
        item: item.to_string(),
        reason,
    };
    for key in answers.keys() {
        if !items.iter().any(|i| &i.id == key) {
            return Err(err(key, "no such item in this study".into()));
        }
    }
    for item in items {
        let answer = answers
            .get(&item.id)
            .filter(|a| !matches!(a, Answer::Text(t) if t.trim().is_empty()));
        match (item.kind, answer) {
            (_, None) if item.required => return Err(err(&item.id, "required".into())),
            (_, None) => {}
            (ItemKind::Likert, Some(Answer::Point(p))) => {
                let scale = u32::from(item.scale.unwrap_or(0));
                if *p < 1 || *p > scale {
                    return Err(err(&item.id, format!("{p} is off the scale 1..={scale}")));
                }
            }
            (ItemKind::Likert, Some(Answer::Text(_))) => {
                return Err(err(
                    &item.id,
                    "expected a point on the scale, got text".into(),
                ))
            }
            (ItemKind::Text, Some(Answer::Text(t))) => {
                let max = item.max_chars.unwrap_or(DEFAULT_MAX_CHARS);
                let n = t.chars().count();
                if n > max {
                    return Err(err(&item.id, format!("{n} characters; at most {max}")));
                }
            }
            (ItemKind::Text, Some(Answer::Point(_))) => {
                return Err(err(&item.id, "expected text, got a number".into()))
            }
        }
    }
    Ok(())
}
