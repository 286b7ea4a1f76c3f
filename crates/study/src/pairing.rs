//! A condition's `pairing` keys (docs/study-config.md, "Pairing"): which player indices of its games
//! are people and which are robots, how long a participant waits for the rest of their group, and
//! what they get when nobody comes. The waiting room that acts on them is [`crate::lobby`].
//!
//! The group size is not a key of its own: it is the number of `human` seats, so the two cannot
//! disagree. With `training = "in-turn"` the group also plays the training rounds together, and
//! [`student_of`] says whom the robot teacher teaches in each round.

use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

/// `conditions[i].pairing`: who plays the condition's games, and the waiting room's rules.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Pairing {
    /// One entry per player index: `"human"` for a person, else a robot name (`"greedy"`).
    pub seats: Vec<Occupant>,
    /// Seconds a participant waits for a group before [`Pairing::fallback`].
    #[serde(default = "default_wait_s")]
    pub wait_s: u32,
    /// What a participant still without a group after `wait_s` gets.
    #[serde(default = "default_fallback")]
    pub fallback: Fallback,
    /// How the condition's training rounds are played: alone beside the robot, or together with
    /// the teacher teaching the members in turn.
    #[serde(default)]
    pub training: Training,
}

/// `pairing.training`: who plays the condition's training rounds.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Training {
    /// Each participant trains alone beside the robot teacher's robot (only the evaluation is
    /// played with people).
    #[default]
    Alone,
    /// The group trains together, human with human, and the robot teacher teaches the members
    /// in turn (see [`student_of`]); the group forms at the first training round.
    InTurn,
}

impl Training {
    /// The key's value as written in the study file.
    pub fn name(self) -> &'static str {
        match self {
            Training::Alone => "alone",
            Training::InTurn => "in-turn",
        }
    }
}

/// The member (0-based, in seat order) the teacher teaches in training round `round` (1-based over
/// all rounds) of a group of `size`: member `(round - 1) % size`.
pub fn student_of(round: u32, size: usize) -> usize {
    (round.saturating_sub(1) as usize) % size.max(1)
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
            .filter(|&i| self.seats[i] == Occupant::Human)
            .collect()
    }

    /// Whether the group trains together, the teacher teaching its members in turn.
    pub fn in_turn(&self) -> bool {
        self.training == Training::InTurn && self.group_size() >= 2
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
pub enum Occupant {
    /// A participant.
    Human,
    /// A robot, by its `bots` name.
    Robot(String),
}

impl TryFrom<String> for Occupant {
    type Error = String;
    fn try_from(s: String) -> Result<Occupant, String> {
        match s.as_str() {
            "human" => Ok(Occupant::Human),
            "" => Err("a seat is \"human\" or a robot name, not empty".into()),
            _ => Ok(Occupant::Robot(s)),
        }
    }
}

impl From<Occupant> for String {
    fn from(s: Occupant) -> String {
        match s {
            Occupant::Human => "human".into(),
            Occupant::Robot(name) => name,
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
        if let Occupant::Robot(name) = s {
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

/// Checks `training = "in-turn"` at `field` (`conditions[1].pairing`): the condition's teacher must
/// choose roles (`plan` is practice, not a baseline), the group must be two or more people, and the
/// seats must fit the training layout's `players`; `robot(field, name)` checks a robot seat builds
/// on that layout.
pub(crate) fn check_in_turn(
    p: &Pairing,
    field: &str,
    plan: teaching::RobotPlan,
    players: usize,
    robot: RobotCheck<'_>,
) -> Result<(), (String, String)> {
    if p.training != Training::InTurn {
        return Ok(());
    }
    let bad = |key: &str, why: String| Err((format!("{field}.{key}"), why));
    if plan != teaching::RobotPlan::Practice {
        return bad(
            "training",
            format!(
                "\"in-turn\" needs a teacher that chooses each student's role; the baseline {:?} \
                 has no roles to teach in turn (use training = \"alone\")",
                plan.name()
            ),
        );
    }
    if p.group_size() < 2 {
        return bad(
            "training",
            format!(
                "\"in-turn\" needs two or more \"human\" seats to take turns; the seats have {}",
                p.group_size()
            ),
        );
    }
    if p.seats.len() != players {
        return bad(
            "seats",
            format!(
                "{} seats, but the training layout has {players} players; \"in-turn\" plays the \
                 training rounds with these seats",
                p.seats.len()
            ),
        );
    }
    for (i, s) in p.seats.iter().enumerate() {
        if let Occupant::Robot(name) = s {
            robot(&format!("{field}.seats[{i}]"), name)?;
        }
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
        assert_eq!(p.training, Training::Alone);
        assert!(!p.in_turn());
    }

    #[test]
    fn members_are_taught_in_turn() {
        let two: Vec<usize> = (1..=5).map(|r| student_of(r, 2)).collect();
        assert_eq!(two, [0, 1, 0, 1, 0]);
        let three: Vec<usize> = (1..=7).map(|r| student_of(r, 3)).collect();
        assert_eq!(three, [0, 1, 2, 0, 1, 2, 0]);
        let p: Pairing =
            toml::from_str("seats = [\"human\", \"human\"]\ntraining = \"in-turn\"").unwrap();
        assert!(p.in_turn());
        let e = toml::from_str::<Pairing>("seats = [\"human\"]\ntraining = \"turns\"").unwrap_err();
        assert!(e.to_string().contains("turns"), "{e}");
    }
}
