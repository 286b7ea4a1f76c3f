//! CPython's iteration order for a small `set` of `(x, y)` tuples.
//!
//! The reference builds its partially-full-pot list as `list(set().union(...))` (kitchen-rules.md 7.13),
//! so on layouts with two partially filled pots the greedy agent's tie-break follows CPython's hash
//! table order, not row-major order. This reproduces that order for sets of up to four positions
//! (CPython's minimum table of 8 slots never resizes below five entries); larger sets keep insertion
//! order, which no shipped layout reaches.

use kitchen::Pos;

const XXPRIME_1: u64 = 11400714785074694791;
const XXPRIME_2: u64 = 14029467366897019727;
const XXPRIME_5: u64 = 2870177450012600261;

/// CPython 3.8+ `hash((x, y))` for small non-negative ints, as an unsigned word.
fn tuple_hash(items: [u64; 2]) -> u64 {
    let mut acc = XXPRIME_5;
    for lane in items {
        acc = acc.wrapping_add(lane.wrapping_mul(XXPRIME_2));
        acc = acc.rotate_left(31);
        acc = acc.wrapping_mul(XXPRIME_1);
    }
    acc = acc.wrapping_add(2 ^ (XXPRIME_5 ^ 3527539));
    if acc == u64::MAX {
        1546275796
    } else {
        acc
    }
}

/// The order `list(set(positions))` yields in CPython, for positions inserted in the given order.
pub fn set_order(positions: &[Pos]) -> Vec<Pos> {
    let mut out = Vec::new();
    set_order_into(positions, &mut out);
    out
}

/// [`set_order`] appended to `out` (a caller's reused buffer: no allocation once it has room).
pub fn set_order_into(positions: &[Pos], out: &mut Vec<Pos>) {
    if positions.len() <= 1 {
        // A set of one is that one, whatever its hash.
        out.extend_from_slice(positions);
        return;
    }
    if positions.len() > 4 {
        let start = out.len();
        for p in positions {
            if !out[start..].contains(p) {
                out.push(*p);
            }
        }
        return;
    }
    const MASK: u64 = 7;
    let mut table: [Option<Pos>; 8] = [None; 8];
    for &p in positions {
        let hash = tuple_hash([p.x as u64, p.y as u64]);
        let mut i = hash & MASK;
        let mut perturb = hash;
        loop {
            match table[i as usize] {
                None => {
                    table[i as usize] = Some(p);
                    break;
                }
                Some(q) if q == p => break,
                Some(_) => {
                    // With an 8-slot table CPython skips linear probing and perturbs at once.
                    perturb >>= 5;
                    i = (i.wrapping_mul(5).wrapping_add(1).wrapping_add(perturb)) & MASK;
                }
            }
        }
    }
    out.extend(table.into_iter().flatten());
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(x: u8, y: u8) -> Pos {
        Pos::new(x, y)
    }

    /// Expected orders were printed by CPython 3.11 (`list(set().union(s))`).
    #[test]
    fn matches_cpython_for_classic_pot_pairs() {
        let cases: &[(&[Pos], &[Pos])] = &[
            (&[p(3, 0), p(4, 0)], &[p(4, 0), p(3, 0)]),
            (&[p(4, 0), p(3, 0)], &[p(4, 0), p(3, 0)]),
            (&[p(4, 2), p(4, 3)], &[p(4, 2), p(4, 3)]),
            (&[p(4, 3), p(4, 2)], &[p(4, 2), p(4, 3)]),
            (&[p(3, 0), p(4, 1)], &[p(4, 1), p(3, 0)]),
            (&[p(2, 0), p(2, 3), p(5, 1)], &[p(2, 3), p(2, 0), p(5, 1)]),
            (&[p(0, 0), p(0, 1), p(1, 0)], &[p(0, 1), p(1, 0), p(0, 0)]),
            (&[p(0, 0), p(0, 1), p(1, 5)], &[p(0, 1), p(1, 5), p(0, 0)]),
            (&[p(0, 0), p(0, 1), p(2, 3)], &[p(0, 1), p(2, 3), p(0, 0)]),
        ];
        for (input, expected) in cases {
            assert_eq!(set_order(input), expected.to_vec(), "input {input:?}");
        }
    }
}
