//! Building agents whose names point at files: `plan:FILE` and `onnx:PATH?...`.
//!
//! This crate does no I/O, so the caller passes [`Resources`], which reads a file's bytes; plain
//! names go to [`crate::build`]. [`Cached`] wraps a reader and keeps each parsed policy in an `Arc`,
//! so a server that starts many games with the same model parses it once (a changed file is parsed
//! again: the cache compares the bytes).

#[cfg(feature = "onnx")]
use crate::onnx::{self, OnnxAgent, OnnxPolicy};
use crate::{Agent, BotError, FixedPlan, Greedy, MotionPlanner};
use kitchen::Kitchen;
#[cfg(feature = "onnx")]
use std::collections::HashMap;
use std::sync::Arc;
#[cfg(feature = "onnx")]
use std::sync::Mutex;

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

/// A reader whose parsed policies are kept, keyed by path and checked against the bytes.
pub struct Cached<R> {
    inner: R,
    #[cfg(feature = "onnx")]
    policies: Mutex<PolicyMap>,
}

impl<R: Resources> Cached<R> {
    /// Caches what `inner` reads.
    pub fn new(inner: R) -> Cached<R> {
        Cached {
            inner,
            #[cfg(feature = "onnx")]
            policies: Mutex::new(HashMap::new()),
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
    crate::build(name, kitchen)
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

/// `n` agents called `name` for `kitchen`, as `n` calls of [`build_with`] build them, except that
/// `greedy` agents share one planner (a planner per agent made thousands of games of one layout
/// fall out of the cache) and an `onnx:` file is parsed once (its policy is shared through
/// [`Resources::policy`] when `res` is [`Cached`]).
pub fn build_many(
    name: &str,
    kitchen: &Kitchen,
    horizon: u32,
    res: &dyn Resources,
    n: usize,
) -> Result<Vec<Box<dyn Agent>>, BotError> {
    let (base, params) = name.split_once(':').unwrap_or((name, ""));
    if base == "greedy" {
        let params: Vec<&str> = params.split(',').filter(|p| !p.is_empty()).collect();
        let opts = crate::factory::greedy_options(base, &params)?;
        let planner = Arc::new(MotionPlanner::new(kitchen.layout(), &[]));
        return Ok((0..n)
            .map(|_| {
                let g = Greedy::with_planner(kitchen, Arc::clone(&planner), opts.clone());
                Box::new(g) as Box<dyn Agent>
            })
            .collect());
    }
    (0..n)
        .map(|_| build_with(name, kitchen, horizon, res))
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
        for name in ["greedy", "greedy:backoff=false,hl_temp=2", "expert"] {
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
        Greedy::with_planner(&cramped, planner, crate::GreedyOptions::default());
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
