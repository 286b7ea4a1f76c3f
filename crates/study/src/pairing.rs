//! A condition's `pairing` keys (docs/study-config.md, "Pairing"): which player indices of its games
//! are people and which are robots, how long a participant waits for the rest of their group, and
//! what they get when nobody comes. The waiting room that acts on them is [`crate::lobby`].
//!
//! The group size is not a key of its own: it is the number of `human` seats, so the two cannot
//! disagree.

use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

/// `conditions[i].pairing`: who plays the condition's games, and the waiting room's rules.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Pairing {
    /// One entry per player index: `"human"` for a person, else a robot name (`"greedy"`).
    pub seats: Vec<Seat>,
    /// Seconds a participant waits for a group before [`Pairing::fallback`].
    #[serde(default = "default_wait_s")]
    pub wait_s: u32,
    /// What a participant still without a group after `wait_s` gets.
    #[serde(default = "default_fallback")]
    pub fallback: Fallback,
}

fn default_wait_s() -> u32 {
    120
}

fn default_fallback() -> Fallback {
    Fallback::Robot("greedy".into())
}

impl Pairing {
    /// The player indices people play, in index order.
    pub fn human_seats(&self) -> Vec<usize> {
        (0..self.seats.len())
            .filter(|&i| self.seats[i] == Seat::Human)
            .collect()
    }

    /// How many people one game needs: the number of `human` seats.
    pub fn group_size(&self) -> usize {
        self.human_seats().len()
    }

    /// The wait before the fallback, in milliseconds.
    pub fn wait_ms(&self) -> u64 {
        u64::from(self.wait_s) * 1000
    }
}

/// One player index of a game: a person or a robot.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
pub enum Seat {
    /// A participant.
    Human,
    /// A robot, by its `bots` name.
    Robot(String),
}

impl TryFrom<String> for Seat {
    type Error = String;
    fn try_from(s: String) -> Result<Seat, String> {
        match s.as_str() {
            "human" => Ok(Seat::Human),
            "" => Err("a seat is \"human\" or a robot name, not empty".into()),
            _ => Ok(Seat::Robot(s)),
        }
    }
}

impl From<Seat> for String {
    fn from(s: Seat) -> String {
        match s {
            Seat::Human => "human".into(),
            Seat::Robot(name) => name,
        }
    }
}

/// What a participant with no group gets when the wait is over.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
pub enum Fallback {
    /// `robot:<name>`: the game is played with this robot in the missing people's seats.
    Robot(String),
    /// `retry`: the participant leaves the room and is offered to wait again.
    Retry,
    /// `end:<code>`: the study ends politely, with this completion code.
    End(String),
}

impl FromStr for Fallback {
    type Err = String;
    fn from_str(s: &str) -> Result<Fallback, String> {
        let non_empty = |what: &str, v: &str| {
            if v.trim().is_empty() {
                Err(format!("{s:?}: `{what}:` needs a value after the colon"))
            } else {
                Ok(v.to_string())
            }
        };
        match s.split_once(':') {
            None if s == "retry" => Ok(Fallback::Retry),
            Some(("robot", name)) => non_empty("robot", name).map(Fallback::Robot),
            Some(("end", code)) => non_empty("end", code).map(Fallback::End),
            _ => Err(format!(
                "{s:?} is not a fallback; use \"robot:<bot name>\", \"retry\" or \"end:<completion code>\""
            )),
        }
    }
}

impl TryFrom<String> for Fallback {
    type Error = String;
    fn try_from(s: String) -> Result<Fallback, String> {
        s.parse()
    }
}

impl fmt::Display for Fallback {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Fallback::Robot(name) => write!(f, "robot:{name}"),
            Fallback::Retry => f.write_str("retry"),
            Fallback::End(code) => write!(f, "end:{code}"),
        }
    }
}

impl From<Fallback> for String {
    fn from(f: Fallback) -> String {
        f.to_string()
    }
}

/// A check that a robot name builds: `(field, name)` to `(field path, why)` on failure.
pub(crate) type RobotCheck<'a> = &'a dyn Fn(&str, &str) -> Result<(), (String, String)>;

/// Checks a condition's pairing at `field` (`conditions[1].pairing`) for a layout of `players`
/// players; `robot(field, name)` checks that a robot name builds.
pub(crate) fn check(
    p: &Pairing,
    field: &str,
    players: usize,
    robot: RobotCheck<'_>,
) -> Result<(), (String, String)> {
    let bad = |key: &str, why: String| Err((format!("{field}.{key}"), why));
    if p.seats.len() != players {
        return bad(
            "seats",
            format!(
                "{} seats for a layout of {players} players; name one per player index",
                p.seats.len()
            ),
        );
    }
    if p.group_size() == 0 {
        return bad(
            "seats",
            "no \"human\" seat; a study game needs a participant".into(),
        );
    }
    for (i, s) in p.seats.iter().enumerate() {
        if let Seat::Robot(name) = s {
            robot(&format!("{field}.seats[{i}]"), name)?;
        }
    }
    if p.group_size() >= 2 && !(1..=3600).contains(&p.wait_s) {
        return bad("wait_s", format!("{} seconds; use 1 to 3600", p.wait_s));
    }
    if let Fallback::Robot(name) = &p.fallback {
        robot(&format!("{field}.fallback"), name)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fallbacks_parse_and_print_back() {
        for s in ["robot:greedy", "retry", "end:C0DE42"] {
            assert_eq!(s.parse::<Fallback>().unwrap().to_string(), s);
        }
        for s in ["robot:", "end: ", "wait", "robot"] {
            let e = s.parse::<Fallback>().unwrap_err();
            assert!(e.contains(&format!("{s:?}")), "{e}");
        }
    }

    #[test]
    fn the_group_is_the_human_seats() {
        let p: Pairing =
            toml::from_str("seats = [\"human\", \"greedy\", \"human\"]\nfallback = \"retry\"")
                .unwrap();
        assert_eq!(p.human_seats(), [0, 2]);
        assert_eq!((p.group_size(), p.wait_ms()), (2, 120_000));
    }
}
