//! The two sub-skills of the kitchen task and how a player's output in each is counted from the
//! per-agent events of a game, live or logged.
//!
//! Output counts events, not reward: an ingredients player's work is the ingredients it put into
//! pots (`potting_onion`, `potting_tomato`), a delivery player's the soups it served
//! (`soup_delivery`). Rewards would credit only the server of a soup, so they cannot tell the roles
//! apart.

use kitchen::{Event, EventSet};
use std::fmt;
use std::str::FromStr;

/// A role the teacher can assign; its index is the teacher's skill index.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Role {
    /// Fetch ingredients, fill pots, start cooking (skill 0).
    Ingredients,
    /// Fetch dishes, take soups from pots, serve (skill 1).
    Delivery,
}

impl Role {
    /// Both roles, in skill-index order.
    pub const ALL: [Role; 2] = [Role::Ingredients, Role::Delivery];

    /// The teacher's skill index (0 = ingredients, 1 = delivery).
    pub fn index(self) -> usize {
        match self {
            Role::Ingredients => 0,
            Role::Delivery => 1,
        }
    }

    /// The role with skill index `k`, if there is one.
    pub fn from_index(k: usize) -> Option<Role> {
        Role::ALL.get(k).copied()
    }

    /// The other role.
    pub fn other(self) -> Role {
        match self {
            Role::Ingredients => Role::Delivery,
            Role::Delivery => Role::Ingredients,
        }
    }

    /// The command-line name.
    pub fn name(self) -> &'static str {
        match self {
            Role::Ingredients => "ingredients",
            Role::Delivery => "delivery",
        }
    }

    /// The `bots` name of the plain role bot.
    pub fn bot_name(self) -> &'static str {
        self.name()
    }

    /// The `bots` name of the role's expert (the denominator of v).
    pub fn expert_name(self) -> &'static str {
        match self {
            Role::Ingredients => "expert-ingredients",
            Role::Delivery => "expert-delivery",
        }
    }

    /// The `bots` role.
    pub fn to_bots(self) -> bots::TaskRole {
        match self {
            Role::Ingredients => bots::TaskRole::Ingredients,
            Role::Delivery => bots::TaskRole::Delivery,
        }
    }

    /// Whether one agent's events of one step hold a unit of output in this role, and how many.
    pub fn output_in(self, events: EventSet) -> u32 {
        match self {
            Role::Ingredients => {
                u32::from(events.contains(Event::PottingOnion))
                    + u32::from(events.contains(Event::PottingTomato))
            }
            Role::Delivery => u32::from(events.contains(Event::SoupDelivery)),
        }
    }
}

impl fmt::Display for Role {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Role {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Role::ALL
            .into_iter()
            .find(|r| r.name() == s)
            .ok_or_else(|| format!("unknown role {s:?} (known: ingredients, delivery)"))
    }
}

/// Output of `agent` in `role` over a game: `events_by_step[t][agent]` are the agent's events at
/// step t (as in a session log's `events_by_agent`). Steps without an entry for `agent` count 0.
pub fn role_output<'a, I>(role: Role, events_by_step: I, agent: usize) -> u32
where
    I: IntoIterator<Item = &'a [EventSet]>,
{
    events_by_step
        .into_iter()
        .filter_map(|step| step.get(agent))
        .map(|e| role.output_in(*e))
        .sum()
}
