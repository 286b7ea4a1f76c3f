//! The checks a study file must pass after it has parsed: ranges, cross-field rules, and the names
//! that other crates own (layouts through `layouts::find`, robots through the caller's
//! [`RobotCheck`] on the layout they will play: this module reads no policy file). Errors are
//! (field path, reason); [`crate::StudyConfig::parse`] adds the file.

use crate::config::{RobotCheck, StudyConfig};
use kitchen::Kitchen;
use std::collections::HashMap;
use std::path::PathBuf;

type Check = Result<(), (String, String)>;

fn bad(field: &str, reason: impl Into<String>) -> Check {
    Err((field.to_string(), reason.into()))
}

/// Every check, in file order, stopping at the first problem.
pub(crate) fn check(c: &StudyConfig, layout_dirs: &[PathBuf], robots: &dyn RobotCheck) -> Check {
    check_numbers(c)?;
    check_people(c)?;
    check_conditions(c)?;
    crate::survey::check_items(&c.survey)?;
    check_games(c, layout_dirs, robots)
}

fn check_numbers(c: &StudyConfig) -> Check {
    if c.study.name.trim().is_empty() {
        return bad("study.name", "must not be empty");
    }
    if !(20..=2000).contains(&c.study.tick_ms) {
        return bad(
            "study.tick_ms",
            format!("{} ms; use 20 to 2000", c.study.tick_ms),
        );
    }
    if c.study.max_attempts == 0 {
        return bad(
            "study.max_attempts",
            "must be at least 1 (the first attempt)",
        );
    }
    if !(1..=10_000).contains(&c.study.new_ids_per_ip_per_minute) {
        return bad(
            "study.new_ids_per_ip_per_minute",
            format!("{}; use 1 to 10000", c.study.new_ids_per_ip_per_minute),
        );
    }
    if c.study.target_per_condition == Some(0) {
        return bad(
            "study.target_per_condition",
            "0 would turn everyone away; use at least 1, or leave it out for no limit",
        );
    }
    let t = &c.training;
    if c.study.min_actions > c.tutorial.steps.min(t.round_steps).min(c.evaluation.steps) {
        return bad(
            "study.min_actions",
            format!(
                "{} is more than the shortest game's steps: no game could ever count",
                c.study.min_actions
            ),
        );
    }
    if !(1..=100).contains(&t.games) {
        return bad("training.games", format!("{}; use 1 to 100", t.games));
    }
    if !(1..=50).contains(&t.rounds_per_game) {
        return bad(
            "training.rounds_per_game",
            format!("{}; use 1 to 50", t.rounds_per_game),
        );
    }
    let steps = [
        ("tutorial.steps", c.tutorial.steps, c.tutorial.enabled),
        ("training.round_steps", t.round_steps, true),
        ("evaluation.steps", c.evaluation.steps, true),
    ];
    for (field, n, used) in steps {
        if used && !(1..=100_000).contains(&n) {
            return bad(field, format!("{n} steps; use 1 to 100000"));
        }
    }
    check_tutorial(c)?;
    if !(1..=100).contains(&c.evaluation.games) {
        return bad(
            "evaluation.games",
            format!("{}; use 1 to 100", c.evaluation.games),
        );
    }
    Ok(())
}

/// The practice game's checklist, its skip time and its texts.
fn check_tutorial(c: &StudyConfig) -> Check {
    let t = &c.tutorial;
    if !t.enabled && (!t.tasks.is_empty() || t.skip_after_s.is_some()) {
        let field = if t.tasks.is_empty() {
            "tutorial.skip_after_s"
        } else {
            "tutorial.tasks"
        };
        return bad(
            field,
            "needs tutorial.enabled = true (there is no practice game)",
        );
    }
    for (i, task) in t.tasks.iter().enumerate() {
        if t.tasks[..i].contains(task) {
            return bad(
                &format!("tutorial.tasks[{i}]"),
                format!("{:?} is listed twice", task.id()),
            );
        }
    }
    if let Some(s) = t.skip_after_s.filter(|s| *s > 3600) {
        return bad("tutorial.skip_after_s", format!("{s} s; use 0 to 3600"));
    }
    let ids: Vec<&str> = crate::tutorial::TutorialTask::ALL
        .iter()
        .map(|t| t.id())
        .collect();
    if let Some(k) = c.texts.tasks.keys().find(|k| !ids.contains(&k.as_str())) {
        return bad(
            &format!("texts.tasks.{k}"),
            format!("not a tutorial task; the tasks are {}", ids.join(", ")),
        );
    }
    Ok(())
}

fn check_people(c: &StudyConfig) -> Check {
    let url = &c.completion.redirect_url;
    if !(url.is_empty() || url.starts_with("https://") || url.starts_with("http://")) {
        return bad(
            "completion.redirect_url",
            format!("{url:?} is not an http(s) URL"),
        );
    }
    let full = &c.full.redirect_url;
    if !(full.is_empty() || full.starts_with("https://") || full.starts_with("http://")) {
        return bad(
            "full.redirect_url",
            format!("{full:?} is not an http(s) URL"),
        );
    }
    if c.prolific.required && !c.prolific.enabled {
        return bad("prolific.required", "needs prolific.enabled = true");
    }
    if c.prolific.required && c.completion.code.is_empty() && url.is_empty() {
        return bad(
            "completion",
            "a Prolific study needs completion.code or completion.redirect_url (participants are paid by it)",
        );
    }
    let token = &c.admin.token;
    if !token.is_empty() && token.chars().count() < 16 {
        return bad(
            "admin.token",
            "shorter than 16 characters; prefer admin.token_env",
        );
    }
    let env = &c.admin.token_env;
    if !env
        .chars()
        .all(|ch| ch.is_ascii_alphanumeric() || ch == '_')
    {
        return bad(
            "admin.token_env",
            format!("{env:?} is not an environment variable name"),
        );
    }
    Ok(())
}

fn check_conditions(c: &StudyConfig) -> Check {
    if c.conditions.is_empty() {
        return bad("conditions", "a study needs at least one condition");
    }
    for (i, cond) in c.conditions.iter().enumerate() {
        let name = &cond.name;
        if name.is_empty()
            || !name
                .chars()
                .all(|ch| ch.is_ascii_alphanumeric() || ch == '-' || ch == '_')
        {
            return bad(
                &format!("conditions[{i}].name"),
                format!("{name:?} must be non-empty letters, digits, '-' and '_'"),
            );
        }
        if c.conditions[..i].iter().any(|o| &o.name == name) {
            return bad(
                &format!("conditions[{i}].name"),
                format!("{name:?} is used by an earlier condition"),
            );
        }
        if cond.init_per_skill > 20 {
            return bad(
                &format!("conditions[{i}].init_per_skill"),
                format!("{}; use 0 to 20", cond.init_per_skill),
            );
        }
    }
    Ok(())
}

/// Resolves every layout once and checks every robot on the layout it plays.
fn check_games(c: &StudyConfig, layout_dirs: &[PathBuf], robots: &dyn RobotCheck) -> Check {
    let mut kitchens: HashMap<String, Kitchen> = HashMap::new();
    let mut kitchen = |field: &str, name: &str| -> Result<Kitchen, (String, String)> {
        if let Some(k) = kitchens.get(name) {
            return Ok(k.clone());
        }
        let layout = layouts::find(name, layout_dirs)
            .map_err(|e| (field.to_string(), report::Chain(&e).to_string()))?;
        layouts::check_served_size(&layout).map_err(|e| (field.to_string(), e))?;
        let k = Kitchen::new(layout).map_err(|e| (field.to_string(), e.to_string()))?;
        if k.num_players() != 2 {
            return Err((
                field.to_string(),
                format!("layout {name:?} has {} players; study games are for one participant and one robot", k.num_players()),
            ));
        }
        kitchens.insert(name.to_string(), k.clone());
        Ok(k)
    };
    // With the shell's check, `plan:`/`onnx:` robots are read and checked now, so a bad policy file
    // is refused before the study starts.
    let robot = |field: &str, name: &str, k: &Kitchen| -> Check {
        robots
            .check(name, k)
            .map_err(|why| (field.to_string(), why))
    };
    let human = |field: &str, h: usize| -> Check {
        if h > 1 {
            return bad(
                field,
                format!("player index {h}; a two-player layout has 0 and 1"),
            );
        }
        Ok(())
    };
    if c.tutorial.enabled {
        let k = kitchen("tutorial.layout", &c.tutorial.layout)?;
        human("tutorial.human", c.tutorial.human)?;
        robot("tutorial.robot", &c.tutorial.robot, &k)?;
        for (i, task) in c.tutorial.tasks.iter().enumerate() {
            if let Some(t) = task.needs().iter().find(|t| !k.layout().tiles.contains(t)) {
                return bad(
                    &format!("tutorial.tasks[{i}]"),
                    format!(
                        "{:?} needs a tile of kind {t:?}, and layout {:?} has none",
                        task.id(),
                        c.tutorial.layout
                    ),
                );
            }
        }
    }
    let k = kitchen("training.layout", &c.training.layout)?;
    human("training.human", c.training.human)?;
    for (i, cond) in c.conditions.iter().enumerate() {
        if let Some(p) = &cond.pairing {
            let field = format!("conditions[{i}].pairing");
            let plan = cond.teacher.0.plan();
            let players = k.num_players();
            crate::pairing::check_in_turn(p, &field, plan, players, &|f, r| robot(f, r, &k))?;
        }
    }
    for (i, cond) in c.conditions.iter().enumerate() {
        for r in cond.robots() {
            let field = match cond.teacher.0.plan() {
                teaching::RobotPlan::FullyAssistive => format!("conditions[{i}].assist_robot"),
                teaching::RobotPlan::RandomActions => format!("conditions[{i}].random_robot"),
                teaching::RobotPlan::Practice => format!("conditions[{i}].robot_expert"),
            };
            robot(&field, &r, &k)?;
        }
    }
    let k = kitchen("evaluation.layout", &c.evaluation.layout)?;
    human("evaluation.human", c.evaluation.human)?;
    for (i, p) in c.conditions.iter().enumerate() {
        if let Some(p) = &p.pairing {
            let field = format!("conditions[{i}].pairing");
            crate::pairing::check(p, &field, k.num_players(), &|f, r| robot(f, r, &k))?;
        }
    }
    let partner = &c.evaluation.partner;
    robot("evaluation.partner", partner, &k)?;
    if c.tutorial.enabled && &c.tutorial.robot == partner {
        return bad(
            "evaluation.partner",
            format!(
                "{partner:?} is also the tutorial robot; the evaluation partner must be unseen"
            ),
        );
    }
    if let Some((i, _)) = c
        .conditions
        .iter()
        .enumerate()
        .find(|(_, cond)| cond.robots().contains(partner))
    {
        return bad(
            "evaluation.partner",
            format!("{partner:?} is a training robot of conditions[{i}]; the evaluation partner must be unseen"),
        );
    }
    Ok(())
}

/// A study file's launch placeholders: what is fine for a pilot but not for a paid study (the
/// pilot consent, missing researcher details, the shared default completion code, no redirect to
/// the recruiting platform), as (field, why). `coach study check` prints them as warnings, and
/// `--strict` fails on any.
pub fn launch_warnings(c: &StudyConfig) -> Vec<(String, String)> {
    let mut out = Vec::new();
    let mut warn = |field: &str, why: &str| out.push((field.to_string(), why.to_string()));
    let t = &c.texts;
    if t.consent == crate::texts::TextsSection::default().consent {
        warn(
            "texts.consent",
            "the default pilot consent; use the text your ethics board approved",
        );
    }
    for (field, value, what) in [
        ("texts.researcher", &t.researcher, "who runs the study"),
        ("texts.contact", &t.contact, "how to reach the researchers"),
        ("texts.ethics", &t.ethics, "the ethics approval"),
    ] {
        if value.trim().is_empty() {
            warn(
                field,
                &format!(
                    "not set ({what}): the consent shows a pilot note saying the researchers' details are missing"
                ),
            );
        }
    }
    if c.completion.code == crate::config::CompletionSection::default().code {
        warn(
            "completion.code",
            "the shared default code COACH-DONE; set the code your recruiting platform gave you",
        );
    }
    if c.completion.redirect_url.trim().is_empty() {
        warn(
            "completion.redirect_url",
            "no redirect: participants are not sent back to the recruiting platform",
        );
    }
    out
}
