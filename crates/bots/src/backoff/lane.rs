//! The other chef's way, guessed as a person would: they are heading through our cell, so their
//! lane runs from the cell they come from through ours, straight on in their direction, round the
//! corridor's bends, up to the first junction. The back-off picks its refuge off this lane.

use super::{floor, LANE_LEN};
use kitchen::{Direction, Kitchen, Pos};

/// Up to [`LANE_LEN`] cells in order, kept on the stack (a lane is guessed on every back-off).
#[derive(Copy, Clone, Debug)]
pub(super) struct Lane {
    cells: [Pos; LANE_LEN],
    len: usize,
}

impl Lane {
    pub(super) fn of(first: &[Pos]) -> Lane {
        let mut lane = Lane {
            cells: [Pos::new(0, 0); LANE_LEN],
            len: 0,
        };
        for p in first {
            lane.push(*p);
        }
        lane
    }

    pub(super) fn len(&self) -> usize {
        self.len
    }

    pub(super) fn push(&mut self, p: Pos) {
        self.cells[self.len] = p;
        self.len += 1;
    }

    pub(super) fn contains(&self, p: &Pos) -> bool {
        self.cells[..self.len].contains(p)
    }

    pub(super) fn iter(&self) -> std::slice::Iter<'_, Pos> {
        self.cells[..self.len].iter()
    }
}

/// The other chef's lane: from the cell `from` next to ours through our cell on in their direction
/// of travel, round bends of the corridor, up to and including the first junction.
pub(super) fn lane(kitchen: &Kitchen, from: Pos, mine: Pos) -> Lane {
    lane_on(|p| floor(kitchen, p), from, mine)
}

/// [`lane`] with `floor` telling floor cells (what [`floor`] answers).
#[inline]
pub(super) fn lane_on(floor: impl Fn(Pos) -> bool, from: Pos, mine: Pos) -> Lane {
    let Some(mut d) = Direction::ALL.into_iter().find(|d| from.step(*d) == mine) else {
        return Lane::of(&[mine]);
    };
    let (mut prev, mut cur) = (from, mine);
    let mut out = Lane::of(&[from, cur]);
    while out.len() < LANE_LEN {
        let ahead = cur.step(d);
        let mut exits = Direction::ALL.into_iter().filter(|e| {
            let q = cur.step(*e);
            q != prev && floor(q)
        });
        let (first, more) = (exits.next(), exits.next().is_some());
        // With one exit the lane follows it: straight on if it can, else round the bend.
        let next = if let (Some(e), false) = (first, more) {
            e
        } else {
            // A junction: the lane goes on straight if it can, and we stop guessing.
            if floor(ahead) {
                out.push(ahead);
            }
            break;
        };
        d = next;
        prev = cur;
        cur = cur.step(d);
        if out.contains(&cur) {
            break;
        }
        out.push(cur);
    }
    out
}
