//! Building agents by name, and reading fixed plans from JSON.
//!
//! Names (see [`NAMES`]) may carry parameters after a colon, comma-separated `key=value`:
//! - `greedy:hl_temp=T` / `greedy:ll_temp=T`: the reference's Boltzmann options (probability
//!   ∝ exp(-plan cost × T), so a larger T is greedier); `greedy:unstuck=false` turns `auto_unstuck` off;
//!   `greedy:backoff=false` turns off stepping aside for a blocking chef ([`crate::backoff`]), which
//!   makes `greedy` the reference's model exactly.
//!
//! `plan:FILE` and `onnx:PATH` name files: [`crate::build_with`] builds them from bytes the caller
//! reads.

use crate::greedy::{Greedy, GreedyOptions};
use crate::resolve::{NoFiles, PlannerKind, Resources};
use crate::simple::{RandomAgent, Stay};
use crate::task::{TaskBot, TaskRole};
use crate::Agent;
use kitchen::{Action, Kitchen};

/// Every agent name [`build`] accepts.
pub const NAMES: [&str; 9] = [
    "stay",
    "random",
    "random6",
    "greedy",
    "ingredients",
    "delivery",
    "expert-ingredients",
    "expert-delivery",
    "expert",
];

/// Why an agent could not be built or a plan not read.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum BotError {
    /// The name is not one of [`NAMES`].
    #[error("unknown agent `{name}` (known: {known})")]
    UnknownAgent {
        /// The name given.
        name: String,
        /// The known names, comma-separated.
        known: String,
    },
    /// A parameter is unknown or its value does not parse.
    #[error("agent `{agent}`: bad parameter `{param}`: {why}")]
    BadParam {
        /// The agent name.
        agent: String,
        /// The offending `key=value`.
        param: String,
        /// What is wrong.
        why: String,
    },
    /// A policy file breaks the contract (docs/policies.md) or does not fit the layout.
    #[error("policy file `{file}`: {why}")]
    Policy {
        /// The file as named.
        file: String,
        /// What is wrong.
        why: String,
    },
    /// A file named in an agent name could not be read.
    #[error("reading `{path}`: {why}")]
    Read {
        /// The path as named.
        path: String,
        /// The reader's reason.
        why: String,
    },
    /// A fixed plan is not a JSON list of actions.
    #[error("plan: {why}")]
    BadPlan {
        /// What is wrong, naming the entry.
        why: String,
    },
}

/// Builds the agent called `name` (optionally `name:key=value,...`) for `kitchen`.
pub fn build(name: &str, kitchen: &Kitchen) -> Result<Box<dyn Agent>, BotError> {
    build_in(name, kitchen, &NoFiles)
}

/// [`build`] with the planners of planning robots from [`Resources::planner`] and greedy's tables
/// from [`Resources::greedy`] (shared when `res` caches them).
pub(crate) fn build_in(
    name: &str,
    kitchen: &Kitchen,
    res: &dyn Resources,
) -> Result<Box<dyn Agent>, BotError> {
    let (base, params) = match name.split_once(':') {
        Some((b, p)) => (b, p),
        None => (name, ""),
    };
    let params: Vec<&str> = params.split(',').filter(|p| !p.is_empty()).collect();
    let no_params = || -> Result<(), BotError> {
        match params.first() {
            Some(p) => Err(BotError::BadParam {
                agent: base.to_string(),
                param: p.to_string(),
                why: "this agent takes no parameters".into(),
            }),
            None => Ok(()),
        }
    };
    Ok(match base {
        "stay" => {
            no_params()?;
            Box::new(Stay)
        }
        "random" => {
            no_params()?;
            Box::new(RandomAgent::new(false))
        }
        "random6" => {
            no_params()?;
            Box::new(RandomAgent::new(true))
        }
        "greedy" => {
            let opts = greedy_options(base, &params)?;
            Box::new(Greedy::with_shared(kitchen, res.greedy(kitchen), opts))
        }
        "ingredients" | "delivery" | "expert-ingredients" | "expert-delivery" | "expert" => {
            no_params()?;
            let (role, expert) = match base {
                "ingredients" => (TaskRole::Ingredients, false),
                "delivery" => (TaskRole::Delivery, false),
                "expert-ingredients" => (TaskRole::Ingredients, true),
                "expert-delivery" => (TaskRole::Delivery, true),
                _ => (TaskRole::All, true),
            };
            let planner = res.planner(kitchen.layout(), PlannerKind::AllCounters);
            let bot = TaskBot::with_planner(kitchen, planner, role, expert);
            Box::new(bot.sharing(res.backoff(kitchen)))
        }
        _ => {
            return Err(BotError::UnknownAgent {
                name: name.to_string(),
                known: NAMES.join(", "),
            })
        }
    })
}

/// The options of greedy's `key=value` parameters.
pub(crate) fn greedy_options(agent: &str, params: &[&str]) -> Result<GreedyOptions, BotError> {
    let mut opts = GreedyOptions::default();
    for p in params {
        let bad = |why: &str| BotError::BadParam {
            agent: agent.to_string(),
            param: p.to_string(),
            why: why.to_string(),
        };
        let (k, v) = p.split_once('=').ok_or_else(|| bad("expected key=value"))?;
        let temp = || -> Result<f64, BotError> {
            let t: f64 = v.parse().map_err(|_| bad("not a number"))?;
            if t.is_finite() && t >= 0.0 {
                Ok(t)
            } else {
                Err(bad("must be a finite number >= 0"))
            }
        };
        match k {
            "hl_temp" => opts.hl_temp = Some(temp()?),
            "ll_temp" => opts.ll_temp = Some(temp()?),
            "unstuck" => {
                opts.auto_unstuck = v.parse().map_err(|_| bad("expected true or false"))?;
            }
            "backoff" => {
                opts.backoff = v.parse().map_err(|_| bad("expected true or false"))?;
            }
            _ => return Err(bad("known keys: hl_temp, ll_temp, unstuck, backoff")),
        }
    }
    Ok(opts)
}

/// Reads a fixed plan: a JSON list whose entries are `[dx, dy]` unit moves, `[0, 0]` (STAY) or
/// `"interact"` (the reference's action JSON, decoded by [`kitchen::action_from_json`]).
pub fn parse_plan(json_text: &str) -> Result<Vec<Action>, BotError> {
    let value: serde_json::Value =
        serde_json::from_str(json_text).map_err(|e| BotError::BadPlan {
            why: format!("not JSON: {e}"),
        })?;
    let list = value.as_array().ok_or_else(|| BotError::BadPlan {
        why: "expected a JSON list of actions".into(),
    })?;
    list.iter()
        .enumerate()
        .map(|(i, v)| {
            kitchen::action_from_json(v).map_err(|_| BotError::BadPlan {
                why: format!(
                    "entry {i}: expected [dx, dy] with a unit or zero vector, or \"interact\"; got {v}"
                ),
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_reference_action_json() {
        let plan = parse_plan(r#"[[0,-1],[0,1],[1,0],[-1,0],[0,0],"interact"]"#).unwrap();
        assert_eq!(plan, Action::ALL.to_vec());
    }

    #[test]
    fn rejects_bad_entries_by_index() {
        let err = parse_plan(r#"[[0,1],[2,0]]"#).unwrap_err();
        assert!(err.to_string().contains("entry 1"), "{err}");
        assert!(parse_plan(r#"{"a":1}"#).is_err());
        assert!(parse_plan(r#"["jump"]"#).is_err());
    }
}
