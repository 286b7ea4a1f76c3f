//! Building agents whose names point at files: `plan:FILE` and `onnx:PATH?...`, and what agents of
//! one layout share.
//!
//! This crate does no I/O, so the caller passes [`Resources`], which reads a file's bytes; plain
//! names go to [`crate::build`]'s rules. [`Cached`] wraps a reader and keeps each parsed policy in an
//! `Arc`, so a server that starts many games with the same model parses it once (a changed file is
//! parsed again: the cache compares the bytes). It shares motion planners the same way: every
//! planning robot (`greedy`, the role bots, the experts) asks [`Resources::planner`] for its
//! layout's planner, and [`Cached`] hands out one per layout and kind while any agent holds it;
//! greedy agents share their terrain's tables ([`Resources::greedy`], the kept choices with them)
//! the same way.

#[cfg(feature = "onnx")]
use crate::onnx::{self, OnnxAgent, OnnxPolicy};
use crate::{backoff, Agent, BotError, FixedPlan, GreedyShared, MotionPlanner};
use kitchen::{Kitchen, Layout, Tile};
use std::collections::HashMap;
use std::sync::{Arc, Mutex, Weak};

/// Which motion planner of a layout a robot plans with.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash)]
pub enum PlannerKind {
    /// No counters as goals: the reference's default (`greedy`).
    Reference,
    /// Every counter may be faced as a goal (the role bots and experts pass items across them).
    AllCounters,
}

impl PlannerKind {
    /// Builds this kind of planner for `layout`.
    pub fn build(self, layout: &Layout) -> MotionPlanner {
        match self {
            PlannerKind::Reference => MotionPlanner::new(layout, &[]),
            PlannerKind::AllCounters => MotionPlanner::with_all_counters(layout),
        }
    }
}

/// Where the bytes of files named in agent names come from.
pub trait Resources: Sync {
    /// The bytes of `path`, or why they cannot be read.
    fn read(&self, path: &str) -> Result<Vec<u8>, String>;

    /// The policy in `path`, parsed and checked.
    #[cfg(feature = "onnx")]
    fn policy(&self, path: &str) -> Result<Arc<OnnxPolicy>, BotError> {
        let bytes = read(self, path)?;
        OnnxPolicy::from_bytes(path, &bytes).map(Arc::new)
    }

    /// The `kind` planner of `layout`'s terrain (a new one unless the reader shares them, as
    /// [`Cached`] does).
    fn planner(&self, layout: &Layout, kind: PlannerKind) -> Arc<MotionPlanner> {
        Arc::new(kind.build(layout))
    }

    /// What the back-off's searches know of `kitchen`'s terrain, for every planning robot (task
    /// bots hold it, greedy's tables hold it): a new one unless the reader shares them, as
    /// [`Cached`] does.
    fn backoff(&self, kitchen: &Kitchen) -> Arc<backoff::Terrain> {
        Arc::new(backoff::Terrain::new(kitchen))
    }

    /// The tables the greedy agents of `kitchen`'s terrain share, its planner from
    /// [`Resources::planner`] (new ones unless the reader shares them, as [`Cached`] does).
    fn greedy(&self, kitchen: &Kitchen) -> Arc<GreedyShared> {
        let planner = self.planner(kitchen.layout(), PlannerKind::Reference);
        Arc::new(GreedyShared::new(kitchen, planner, self.backoff(kitchen)))
    }
}

/// What a planner depends on: its kind and the terrain (not the layout's name, starts or recipes).
type PlannerKey = (PlannerKind, usize, Vec<Tile>);

/// What agents share by kind and terrain (planners, greedy's tables), held weakly: one lives as
/// long as an agent plans with it, so a long-running server keeps only those of the games it is
/// playing.
struct Shared<T>(Mutex<HashMap<PlannerKey, Weak<T>>>);

impl<T> Default for Shared<T> {
    fn default() -> Shared<T> {
        Shared(Mutex::new(HashMap::new()))
    }
}

/// Planners by kind and terrain.
type Planners = Shared<MotionPlanner>;

/// Greedy's tables by terrain (the kind is always [`PlannerKind::Reference`], greedy's planner).
type GreedyTables = Shared<GreedyShared>;

/// The back-off's terrains (a terrain's depends on its tiles alone: the kind in the key is always
/// [`PlannerKind::Reference`]).
type BackOffTerrains = Shared<backoff::Terrain>;

impl<T> Shared<T> {
    /// The one for `layout` and `kind`, shared if one is alive, else built by `build`.
    fn get(&self, layout: &Layout, kind: PlannerKind, build: impl FnOnce() -> Arc<T>) -> Arc<T> {
        let key = (kind, layout.width, layout.tiles.clone());
        let Ok(mut map) = self.0.lock() else {
            return build();
        };
        if let Some(p) = map.get(&key).and_then(Weak::upgrade) {
            return p;
        }
        let p = build();
        map.retain(|_, w| w.strong_count() > 0);
        map.insert(key, Arc::downgrade(&p));
        p
    }
}

#[cfg(feature = "onnx")]
fn read<R: Resources + ?Sized>(r: &R, path: &str) -> Result<Vec<u8>, BotError> {
    r.read(path).map_err(|why| BotError::Read {
        path: path.to_string(),
        why,
    })
}

impl<F: Fn(&str) -> Result<Vec<u8>, String> + Sync> Resources for F {
    fn read(&self, path: &str) -> Result<Vec<u8>, String> {
        self(path)
    }
}

/// A plain function that reads a file (the shell's `std::fs::read`, say): `Cached<FileReader>` is the
/// usual reader of a process.
pub type FileReader = fn(&str) -> Result<Vec<u8>, String>;

/// Reads nothing: every file-backed name fails (for contexts with no files, like tests).
pub struct NoFiles;

impl Resources for NoFiles {
    fn read(&self, _: &str) -> Result<Vec<u8>, String> {
        Err("no files can be read here".into())
    }
}

/// Parsed policies by path, with the bytes they were parsed from.
#[cfg(feature = "onnx")]
type PolicyMap = HashMap<String, (Vec<u8>, Arc<OnnxPolicy>)>;

/// A reader whose parsed policies are kept, keyed by path and checked against the bytes, and whose
/// planners are shared by layout (see the module docs).
pub struct Cached<R> {
    inner: R,
    #[cfg(feature = "onnx")]
    policies: Mutex<PolicyMap>,
    planners: Planners,
    greedy: GreedyTables,
    backoff: BackOffTerrains,
}

impl<R: Resources> Cached<R> {
    /// Caches what `inner` reads.
    pub fn new(inner: R) -> Cached<R> {
        Cached {
            inner,
            #[cfg(feature = "onnx")]
            policies: Mutex::new(HashMap::new()),
            planners: Planners::default(),
            greedy: GreedyTables::default(),
            backoff: BackOffTerrains::default(),
        }
    }
}

impl<R: Resources> Resources for Cached<R> {
    fn read(&self, path: &str) -> Result<Vec<u8>, String> {
        self.inner.read(path)
    }

    #[cfg(feature = "onnx")]
    fn policy(&self, path: &str) -> Result<Arc<OnnxPolicy>, BotError> {
        let bytes = read(&self.inner, path)?;
        if let Some((b, p)) = self.policies.lock().ok().and_then(|m| m.get(path).cloned()) {
            if b == bytes {
                return Ok(p);
            }
        }
        let p = Arc::new(OnnxPolicy::from_bytes(path, &bytes)?);
        if let Ok(mut m) = self.policies.lock() {
            m.insert(path.to_string(), (bytes, Arc::clone(&p)));
        }
        Ok(p)
    }

    fn planner(&self, layout: &Layout, kind: PlannerKind) -> Arc<MotionPlanner> {
        self.planners
            .get(layout, kind, || self.inner.planner(layout, kind))
    }

    fn backoff(&self, kitchen: &Kitchen) -> Arc<backoff::Terrain> {
        self.backoff
            .get(kitchen.layout(), PlannerKind::Reference, || {
                self.inner.backoff(kitchen)
            })
    }

    fn greedy(&self, kitchen: &Kitchen) -> Arc<GreedyShared> {
        let reference = PlannerKind::Reference;
        self.greedy.get(kitchen.layout(), reference, || {
            let planner = self.planner(kitchen.layout(), reference);
            Arc::new(GreedyShared::new(kitchen, planner, self.backoff(kitchen)))
        })
    }
}

/// A reader for one batch of builds: reads and policies go to `inner`, and planners are shared
/// within the batch (through `inner`'s if it shares them too).
struct Batch<'a> {
    inner: &'a dyn Resources,
    /// Weak, like [`Cached`]'s: the agents built so far keep theirs alive for the next build.
    planners: Planners,
    greedy: GreedyTables,
    backoff: BackOffTerrains,
}

impl Resources for Batch<'_> {
    fn read(&self, path: &str) -> Result<Vec<u8>, String> {
        self.inner.read(path)
    }

    #[cfg(feature = "onnx")]
    fn policy(&self, path: &str) -> Result<Arc<OnnxPolicy>, BotError> {
        self.inner.policy(path)
    }

    fn planner(&self, layout: &Layout, kind: PlannerKind) -> Arc<MotionPlanner> {
        self.planners
            .get(layout, kind, || self.inner.planner(layout, kind))
    }

    fn backoff(&self, kitchen: &Kitchen) -> Arc<backoff::Terrain> {
        self.backoff
            .get(kitchen.layout(), PlannerKind::Reference, || {
                self.inner.backoff(kitchen)
            })
    }

    fn greedy(&self, kitchen: &Kitchen) -> Arc<GreedyShared> {
        self.greedy
            .get(kitchen.layout(), PlannerKind::Reference, || {
                self.inner.greedy(kitchen)
            })
    }
}

/// Builds any agent: `plan:FILE`, `onnx:PATH?options` (files read through `res`), or a name for
/// [`crate::build`]. `horizon` is the game's length (the lossless encoding's urgency channel needs it).
pub fn build_with(
    name: &str,
    kitchen: &Kitchen,
    horizon: u32,
    res: &dyn Resources,
) -> Result<Box<dyn Agent>, BotError> {
    if let Some(path) = name.strip_prefix("plan:") {
        let bytes = res.read(path).map_err(|why| BotError::BadPlan {
            why: format!("reading plan file {path}: {why}"),
        })?;
        let text = String::from_utf8(bytes).map_err(|_| BotError::BadPlan {
            why: format!("{path}: not UTF-8 text"),
        })?;
        let plan = crate::parse_plan(&text).map_err(|e| match e {
            BotError::BadPlan { why } => BotError::BadPlan {
                why: format!("{path}: {why}"),
            },
            other => other,
        })?;
        return Ok(Box::new(FixedPlan::new(plan)));
    }
    if let Some(rest) = name.strip_prefix("onnx:") {
        return build_onnx(rest, kitchen, horizon, res);
    }
    crate::factory::build_in(name, kitchen, res)
}

/// An `onnx:` robot: its options parsed, its policy read through `res`.
#[cfg(feature = "onnx")]
fn build_onnx(
    rest: &str,
    kitchen: &Kitchen,
    horizon: u32,
    res: &dyn Resources,
) -> Result<Box<dyn Agent>, BotError> {
    let spec = onnx::options::parse(rest)?;
    let policy = res.policy(&spec.path)?;
    Ok(Box::new(OnnxAgent::new(policy, spec, kitchen, horizon)?))
}

/// Without the `onnx` feature there are no learned partners: the name is refused, naming the file.
#[cfg(not(feature = "onnx"))]
fn build_onnx(
    rest: &str,
    _: &Kitchen,
    _: u32,
    _: &dyn Resources,
) -> Result<Box<dyn Agent>, BotError> {
    let file = rest.split_once('?').map_or(rest, |(path, _)| path);
    Err(BotError::Policy {
        file: file.to_string(),
        why: "this build has no ONNX robots (crate bots without its `onnx` feature)".into(),
    })
}

/// `n` agents called `name` for `kitchen`: `n` calls of [`build_with`] through a reader that shares
/// planners among them even when `res` does not (a planner per agent made thousands of games of one
/// layout fall out of the cache). An `onnx:` file is parsed once when `res` is [`Cached`].
pub fn build_many(
    name: &str,
    kitchen: &Kitchen,
    horizon: u32,
    res: &dyn Resources,
    n: usize,
) -> Result<Vec<Box<dyn Agent>>, BotError> {
    let batch = Batch {
        inner: res,
        planners: Planners::default(),
        greedy: GreedyTables::default(),
        backoff: BackOffTerrains::default(),
    };
    (0..n)
        .map(|_| build_with(name, kitchen, horizon, &batch))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::AgentRng;
    use kitchen::Action;
    use rand::{Rng as _, SeedableRng};

    /// Agents from `build_many` act as agents from `build_with` do, step for step, beside a random
    /// partner, in every seat of every game (greedy with and without parameters, and a role bot).
    #[test]
    fn build_many_agents_act_as_build_with_agents() {
        let kitchen =
            Kitchen::new(layouts::parse_builtin("cramped_room").unwrap().unwrap()).unwrap();
        for name in [
            "greedy",
            "greedy:backoff=false,hl_temp=2",
            "ingredients",
            "expert-delivery",
            "expert",
        ] {
            let mut many = build_many(name, &kitchen, 400, &NoFiles, 3).unwrap();
            assert_eq!(many.len(), 3);
            for (g, agent) in many.iter_mut().enumerate() {
                let mut one = build_with(name, &kitchen, 400, &NoFiles).unwrap();
                let mut state = kitchen.start_state();
                let mut info = kitchen::StepInfo::default();
                let (mut r1, mut r2) = (
                    AgentRng::seed_from_u64(g as u64),
                    AgentRng::seed_from_u64(g as u64),
                );
                let mut moves = AgentRng::seed_from_u64(100 + g as u64);
                let me = g % 2;
                for t in 0..400 {
                    let a = agent.act(&kitchen, &state, me, &mut r1);
                    let b = one.act(&kitchen, &state, me, &mut r2);
                    assert_eq!(a, b, "{name}: game {g}, step {t}");
                    let mut joint = [Action::Stay; 2];
                    joint[me] = a;
                    joint[1 - me] = Action::ALL[moves.gen_range(0..6)];
                    kitchen.step(&mut state, &joint, &mut info);
                }
            }
        }
    }

    /// The planning robots and the kind of planner each asks for.
    const PLANNING: [(&str, PlannerKind); 8] = [
        ("greedy", PlannerKind::Reference),
        ("greedy:backoff=false", PlannerKind::Reference),
        ("ingredients", PlannerKind::AllCounters),
        ("delivery", PlannerKind::AllCounters),
        ("expert-ingredients", PlannerKind::AllCounters),
        ("expert-delivery", PlannerKind::AllCounters),
        ("expert", PlannerKind::AllCounters),
        ("greedy:hl_temp=1", PlannerKind::Reference),
    ];

    /// A reader that counts the planners it builds (and shares none).
    #[derive(Default)]
    struct Counting(std::sync::atomic::AtomicUsize);

    impl Resources for Counting {
        fn read(&self, _: &str) -> Result<Vec<u8>, String> {
            Err("no files".into())
        }

        fn planner(&self, layout: &Layout, kind: PlannerKind) -> Arc<MotionPlanner> {
            self.0.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            Arc::new(kind.build(layout))
        }
    }

    fn built(c: &Counting) -> usize {
        c.0.load(std::sync::atomic::Ordering::Relaxed)
    }

    /// Every planning robot gets its planner from the reader: a reader that does not share builds
    /// one per agent, `build_many` builds one per batch, and [`Cached`] hands every agent of a
    /// layout the same one (its count of holders grows by one per agent; for greedy, the count of
    /// its terrain's tables, which hold the planner).
    #[test]
    fn every_planning_robot_shares_one_planner_per_layout() {
        let kitchen =
            Kitchen::new(layouts::parse_builtin("cramped_room").unwrap().unwrap()).unwrap();
        let layout = kitchen.layout();
        for (name, kind) in PLANNING {
            let counting = Counting::default();
            let _one: Vec<_> = (0..3)
                .map(|_| build_with(name, &kitchen, 400, &counting).unwrap())
                .collect();
            assert_eq!(
                built(&counting),
                3,
                "{name}: build_with asks the reader each time"
            );
            let _many = build_many(name, &kitchen, 400, &counting, 5).unwrap();
            assert_eq!(
                built(&counting),
                4,
                "{name}: build_many builds one planner for 5"
            );

            let cached = Cached::new(NoFiles);
            let agents: Vec<_> = (0..3)
                .map(|_| build_with(name, &kitchen, 400, &cached).unwrap())
                .collect();
            let shared = cached.planner(layout, kind);
            // Greedies hold their terrain's tables, which hold the planner; the others hold
            // the planner.
            let holders = match kind {
                PlannerKind::Reference => {
                    let tables = cached.greedy(&kitchen);
                    assert!(Arc::ptr_eq(tables.planner(), &shared), "{name}");
                    assert_eq!(
                        Arc::strong_count(&shared),
                        2,
                        "{name}: the tables, this handle"
                    );
                    // The tables back off on the terrain the task bots get.
                    assert!(
                        Arc::ptr_eq(&tables.backoff, &cached.backoff(&kitchen)),
                        "{name}: one back-off terrain"
                    );
                    Arc::strong_count(&tables)
                }
                PlannerKind::AllCounters => {
                    // And the back-off's terrain, one for the three.
                    let terrain = cached.backoff(&kitchen);
                    assert_eq!(
                        Arc::strong_count(&terrain),
                        4,
                        "{name}: the back-off's terrain"
                    );
                    Arc::strong_count(&shared)
                }
            };
            assert_eq!(holders, 4, "{name}: 3 agents and this handle");
            let other = match kind {
                PlannerKind::Reference => PlannerKind::AllCounters,
                PlannerKind::AllCounters => PlannerKind::Reference,
            };
            assert_eq!(
                Arc::strong_count(&cached.planner(layout, other)),
                1,
                "{name}"
            );
            drop(agents);
            assert_eq!(
                Arc::strong_count(&shared),
                1,
                "{name}: the cache holds it weakly"
            );
        }
    }

    /// The cache keys planners by terrain and kind: a layout with the same grid under another name
    /// shares, another grid or kind does not, and a dropped planner is built afresh.
    #[test]
    fn cached_planners_are_keyed_by_terrain_and_kind() {
        let cramped = layouts::parse_builtin("cramped_room").unwrap().unwrap();
        let mut renamed = cramped.clone();
        renamed.name = "my_room".into();
        let ring = layouts::parse_builtin("coordination_ring")
            .unwrap()
            .unwrap();
        let cached = Cached::new(NoFiles);
        let a = cached.planner(&cramped, PlannerKind::Reference);
        assert!(Arc::ptr_eq(
            &a,
            &cached.planner(&renamed, PlannerKind::Reference)
        ));
        let b = cached.planner(&cramped, PlannerKind::AllCounters);
        assert!(!Arc::ptr_eq(&a, &b));
        assert!(b.plans_for(&cramped, &MotionPlanner::all_counters(&cramped)));
        let c = cached.planner(&ring, PlannerKind::Reference);
        assert!(c.plans_for(&ring, &[]) && !c.plans_for(&cramped, &[]));
        let weak = Arc::downgrade(&a);
        drop(a);
        assert!(weak.upgrade().is_none(), "the cache keeps no planner alive");
        assert!(cached
            .planner(&cramped, PlannerKind::Reference)
            .plans_for(&cramped, &[]));
    }

    #[test]
    #[should_panic(expected = "the planner was built for another layout")]
    fn greedy_refuses_a_planner_of_another_layout() {
        let cramped =
            Kitchen::new(layouts::parse_builtin("cramped_room").unwrap().unwrap()).unwrap();
        let ring = Kitchen::new(
            layouts::parse_builtin("coordination_ring")
                .unwrap()
                .unwrap(),
        )
        .unwrap();
        let planner = Arc::new(MotionPlanner::new(ring.layout(), &[]));
        crate::Greedy::with_planner(&cramped, planner, crate::GreedyOptions::default());
    }

    #[test]
    #[should_panic(expected = "the planner was built for another layout or other counter goals")]
    fn a_task_bot_refuses_the_reference_planner() {
        let kitchen =
            Kitchen::new(layouts::parse_builtin("cramped_room").unwrap().unwrap()).unwrap();
        let planner = Arc::new(MotionPlanner::new(kitchen.layout(), &[]));
        crate::TaskBot::with_planner(&kitchen, planner, crate::TaskRole::All, true);
    }

    #[test]
    fn build_many_refuses_what_build_with_refuses() {
        let kitchen =
            Kitchen::new(layouts::parse_builtin("cramped_room").unwrap().unwrap()).unwrap();
        for name in ["greedy:speed=3", "nobody", "onnx:missing.onnx"] {
            let one = build_with(name, &kitchen, 400, &NoFiles).err();
            let many = build_many(name, &kitchen, 400, &NoFiles, 2).err();
            assert!(one.is_some(), "{name}");
            assert_eq!(one, many, "{name}");
        }
    }
}
