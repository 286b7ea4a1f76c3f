//! The reference's 25 event types, logged per agent per step.

/// One event type; `name()` is the reference's string.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[repr(u8)]
pub enum Event {
    /// `tomato_pickup`
    TomatoPickup,
    /// `useful_tomato_pickup`
    UsefulTomatoPickup,
    /// `tomato_drop`
    TomatoDrop,
    /// `useful_tomato_drop`
    UsefulTomatoDrop,
    /// `potting_tomato`
    PottingTomato,
    /// `onion_pickup`
    OnionPickup,
    /// `useful_onion_pickup`
    UsefulOnionPickup,
    /// `onion_drop`
    OnionDrop,
    /// `useful_onion_drop`
    UsefulOnionDrop,
    /// `potting_onion`
    PottingOnion,
    /// `dish_pickup`
    DishPickup,
    /// `useful_dish_pickup`
    UsefulDishPickup,
    /// `dish_drop`
    DishDrop,
    /// `useful_dish_drop`
    UsefulDishDrop,
    /// `soup_pickup`
    SoupPickup,
    /// `soup_delivery`
    SoupDelivery,
    /// `soup_drop`
    SoupDrop,
    /// `optimal_onion_potting`
    OptimalOnionPotting,
    /// `optimal_tomato_potting`
    OptimalTomatoPotting,
    /// `viable_onion_potting`
    ViableOnionPotting,
    /// `viable_tomato_potting`
    ViableTomatoPotting,
    /// `catastrophic_onion_potting`
    CatastrophicOnionPotting,
    /// `catastrophic_tomato_potting`
    CatastrophicTomatoPotting,
    /// `useless_onion_potting`
    UselessOnionPotting,
    /// `useless_tomato_potting`
    UselessTomatoPotting,
}

impl Event {
    /// All 25, in the reference's `EVENT_TYPES` order.
    pub const ALL: [Event; 25] = [
        Event::TomatoPickup,
        Event::UsefulTomatoPickup,
        Event::TomatoDrop,
        Event::UsefulTomatoDrop,
        Event::PottingTomato,
        Event::OnionPickup,
        Event::UsefulOnionPickup,
        Event::OnionDrop,
        Event::UsefulOnionDrop,
        Event::PottingOnion,
        Event::DishPickup,
        Event::UsefulDishPickup,
        Event::DishDrop,
        Event::UsefulDishDrop,
        Event::SoupPickup,
        Event::SoupDelivery,
        Event::SoupDrop,
        Event::OptimalOnionPotting,
        Event::OptimalTomatoPotting,
        Event::ViableOnionPotting,
        Event::ViableTomatoPotting,
        Event::CatastrophicOnionPotting,
        Event::CatastrophicTomatoPotting,
        Event::UselessOnionPotting,
        Event::UselessTomatoPotting,
    ];

    /// The reference's name, e.g. `"onion_pickup"`.
    pub const fn name(self) -> &'static str {
        match self {
            Event::TomatoPickup => "tomato_pickup",
            Event::UsefulTomatoPickup => "useful_tomato_pickup",
            Event::TomatoDrop => "tomato_drop",
            Event::UsefulTomatoDrop => "useful_tomato_drop",
            Event::PottingTomato => "potting_tomato",
            Event::OnionPickup => "onion_pickup",
            Event::UsefulOnionPickup => "useful_onion_pickup",
            Event::OnionDrop => "onion_drop",
            Event::UsefulOnionDrop => "useful_onion_drop",
            Event::PottingOnion => "potting_onion",
            Event::DishPickup => "dish_pickup",
            Event::UsefulDishPickup => "useful_dish_pickup",
            Event::DishDrop => "dish_drop",
            Event::UsefulDishDrop => "useful_dish_drop",
            Event::SoupPickup => "soup_pickup",
            Event::SoupDelivery => "soup_delivery",
            Event::SoupDrop => "soup_drop",
            Event::OptimalOnionPotting => "optimal_onion_potting",
            Event::OptimalTomatoPotting => "optimal_tomato_potting",
            Event::ViableOnionPotting => "viable_onion_potting",
            Event::ViableTomatoPotting => "viable_tomato_potting",
            Event::CatastrophicOnionPotting => "catastrophic_onion_potting",
            Event::CatastrophicTomatoPotting => "catastrophic_tomato_potting",
            Event::UselessOnionPotting => "useless_onion_potting",
            Event::UselessTomatoPotting => "useless_tomato_potting",
        }
    }

    /// The event with the reference name `s`.
    pub fn from_name(s: &str) -> Option<Event> {
        Event::ALL.iter().copied().find(|e| e.name() == s)
    }
}

/// A set of events for one agent in one step (a bitset, no allocation).
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, Default)]
pub struct EventSet(pub u32);

impl EventSet {
    /// Adds an event.
    pub fn insert(&mut self, e: Event) {
        self.0 |= 1 << (e as u32);
    }

    /// Whether the set holds `e`.
    pub fn contains(self, e: Event) -> bool {
        self.0 & (1 << (e as u32)) != 0
    }

    /// Whether no event fired.
    pub fn is_empty(self) -> bool {
        self.0 == 0
    }

    /// The events in the set, in `Event::ALL` order.
    pub fn iter(self) -> impl Iterator<Item = Event> {
        Event::ALL.into_iter().filter(move |e| self.contains(*e))
    }
}
