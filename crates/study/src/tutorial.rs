//! The practice game's checklist (`[tutorial] tasks`): the actions a participant must show they can
//! do before training ("pick up an onion", "put it in the pot", ...), and the check of which were
//! done, from the kitchen events of the game's log, on the server (never the page's word).
//!
//! Tasks count in order: a task is done at the first step the participant's events contain it
//! after the task before it was done, so serving a soup the robot cooked does not tick "put an
//! onion in the pot". A practice game that leaves a task undone is offered again (see
//! `journey`), until the tasks are done or, if `tutorial.skip_after_s` allows, the participant
//! skips it.

use kitchen::{Event, EventSet, Tile};
use serde::{Deserialize, Serialize};

/// One action of the practice game's checklist.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TutorialTask {
    /// Pick up an onion (`onion_pickup`).
    PickUpOnion,
    /// Put an onion in a pot (`potting_onion`).
    PutOnionInPot,
    /// Pick up a dish (`dish_pickup`).
    PickUpDish,
    /// Put a cooked soup on a dish (`soup_pickup`).
    PickUpSoup,
    /// Deliver a soup at the serving counter (`soup_delivery`).
    ServeSoup,
}

impl TutorialTask {
    /// Every task, in the order a soup is made.
    pub const ALL: [TutorialTask; 5] = [
        TutorialTask::PickUpOnion,
        TutorialTask::PutOnionInPot,
        TutorialTask::PickUpDish,
        TutorialTask::PickUpSoup,
        TutorialTask::ServeSoup,
    ];

    /// The task's id in the study file (`pick-up-onion`).
    pub fn id(self) -> &'static str {
        match self {
            TutorialTask::PickUpOnion => "pick-up-onion",
            TutorialTask::PutOnionInPot => "put-onion-in-pot",
            TutorialTask::PickUpDish => "pick-up-dish",
            TutorialTask::PickUpSoup => "pick-up-soup",
            TutorialTask::ServeSoup => "serve-soup",
        }
    }

    /// The kitchen event that shows the task was done.
    pub fn event(self) -> Event {
        match self {
            TutorialTask::PickUpOnion => Event::OnionPickup,
            TutorialTask::PutOnionInPot => Event::PottingOnion,
            TutorialTask::PickUpDish => Event::DishPickup,
            TutorialTask::PickUpSoup => Event::SoupPickup,
            TutorialTask::ServeSoup => Event::SoupDelivery,
        }
    }

    /// The tiles a layout needs for the task to be possible.
    pub fn needs(self) -> &'static [Tile] {
        match self {
            TutorialTask::PickUpOnion => &[Tile::OnionDispenser],
            TutorialTask::PutOnionInPot => &[Tile::OnionDispenser, Tile::Pot],
            TutorialTask::PickUpDish => &[Tile::DishDispenser],
            TutorialTask::PickUpSoup => &[Tile::OnionDispenser, Tile::Pot, Tile::DishDispenser],
            TutorialTask::ServeSoup => &[
                Tile::OnionDispenser,
                Tile::Pot,
                Tile::DishDispenser,
                Tile::Serving,
            ],
        }
    }

    /// What the page says when the study file's `[texts.tasks]` does not.
    pub fn default_label(self) -> &'static str {
        match self {
            TutorialTask::PickUpOnion => "Pick up an onion (walk to the onion pile, press Space).",
            TutorialTask::PutOnionInPot => "Put it in the pot (face the pot, press Space).",
            TutorialTask::PickUpDish => "Pick up a dish from the dish pile.",
            TutorialTask::PickUpSoup => {
                "When the pot has three onions and has cooked, put the soup on your dish."
            }
            TutorialTask::ServeSoup => "Serve the soup at the serving counter.",
        }
    }
}

/// The tasks of `tasks` that `human` did in `steps` (each step's events by agent), in order: the
/// longest prefix of `tasks` done one after another.
pub fn tasks_done<'a>(
    tasks: &[TutorialTask],
    steps: impl IntoIterator<Item = &'a [EventSet]>,
    human: usize,
) -> Vec<TutorialTask> {
    let mut next = 0;
    for events in steps {
        let Some(mine) = events.get(human) else {
            continue;
        };
        // One step can show several tasks (never in practice: one interaction a step).
        while next < tasks.len() && mine.contains(tasks[next].event()) {
            next += 1;
        }
        if next == tasks.len() {
            break;
        }
    }
    tasks[..next].to_vec()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn step(human: &[Event], robot: &[Event]) -> Vec<EventSet> {
        let set = |es: &[Event]| {
            let mut s = EventSet::default();
            for e in es {
                s.insert(*e);
            }
            s
        };
        vec![set(human), set(robot)]
    }

    #[test]
    fn tasks_count_in_order_and_only_the_participants() {
        let tasks = [
            TutorialTask::PickUpOnion,
            TutorialTask::PutOnionInPot,
            TutorialTask::ServeSoup,
        ];
        let log = [
            step(&[Event::PottingOnion], &[]), // before picking one up: not yet
            step(&[], &[Event::OnionPickup]),  // the robot's
            step(&[Event::OnionPickup], &[]),
            step(&[], &[Event::SoupDelivery]), // the robot's again
            step(&[Event::PottingOnion], &[]),
        ];
        let steps = log.iter().map(Vec::as_slice);
        assert_eq!(
            tasks_done(&tasks, steps, 0),
            [TutorialTask::PickUpOnion, TutorialTask::PutOnionInPot]
        );
        let steps = log.iter().map(Vec::as_slice);
        assert_eq!(tasks_done(&tasks, steps, 1), [TutorialTask::PickUpOnion]);
        assert!(tasks_done(&[], log.iter().map(Vec::as_slice), 0).is_empty());
    }

    #[test]
    fn ids_are_the_serde_names() {
        for t in TutorialTask::ALL {
            let s = serde_json::to_string(&t).unwrap();
            assert_eq!(s, format!("\"{}\"", t.id()));
        }
    }
}
