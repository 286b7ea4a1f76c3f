//! `render_ascii`: the exact frame for a known state.

use crate::common;

use kitchen::{render_ascii, Direction, Item, Object, Pos, Soup};

#[test]
fn frames_show_players_items_and_pots() {
    let Some(k) = common::reference_kitchen("cramped_room", false) else {
        return;
    };
    let mut s = k.start_state();
    assert_eq!(
        render_ascii(&k, &s),
        "X  X  P  X  X  \n\
         O        ↑2 O  \n\
         X  ↑1       X  \n\
         X  D  X  S  X  \n\
         timestep 0\n\
         player 1 at (1, 2) facing North, holding nothing\n\
         player 2 at (3, 1) facing North, holding nothing\n"
    );
    let mut soup = Soup::empty();
    soup.len = 2;
    soup.cooking_tick = 3;
    s.objects.push(Object {
        pos: Pos::new(2, 0),
        item: Item::Soup(soup),
    });
    s.objects.push(Object {
        pos: Pos::new(0, 2),
        item: Item::Dish,
    });
    s.players[1].held = Some(Item::Onion);
    s.players[1].facing = Direction::East;
    let frame = render_ascii(&k, &s);
    assert!(
        frame.starts_with("X  X  P2~X  X  \nO        →2oO  \nXd ↑1       X  \n"),
        "{frame}"
    );
    assert!(
        frame.contains("player 2 at (3, 1) facing East, holding onion\n"),
        "{frame}"
    );
    assert!(
        frame.ends_with("pot (2, 0): soup [onion, onion] cooking 3/20\n"),
        "{frame}"
    );
}
