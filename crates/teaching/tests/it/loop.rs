//! The kitchen teaching loop: v, determinism, role assignment, learning, and a short end-to-end run.
//!
//! Everything runs on the lesson's kitchen, the embedded `teaching_kitchen` layout.

use bots::{Agent, AgentRng};
use kitchen::{EventSet, Kitchen};
use rand::SeedableRng;
use teacher::sim::{NoTimer, Scenario};
use teacher::Strategy;
use teaching::*;
use teaching::{Curriculum, RobotPlan};

fn kitchen() -> Kitchen {
    let layout = layouts::parse_builtin("teaching_kitchen")
        .expect("layouts/teaching_kitchen.layout is embedded")
        .expect("it parses");
    Kitchen::new(layout).expect("it compiles")
}

const H: usize = 200;

#[test]
fn v_is_one_for_the_role_expert_and_in_range_otherwise() {
    let k = kitchen();
    let cache = ReferenceCache::new();
    for role in Role::ALL {
        let spec = TeachingRound {
            student_seat: natural_seat(&k, role),
            ..TeachingRound::partially_assistive(role, true, 400)
        };
        // The expert itself on the reference seed: exactly the denominator's game, so v = 1.
        let one = TeachingRound {
            reference_seeds: 1,
            ..spec.clone()
        };
        let expert = bots::build(role.expert_name(), &k).unwrap();
        let out = run_round(&k, &cache, expert, &one, &mut AgentRng::seed_from_u64(0)).unwrap();
        assert!(
            out.expert_output > 0.0,
            "{role}: the expert achieves something on this kitchen"
        );
        assert_eq!(out.v, 1.0, "{role}: {out:?}");
        assert_eq!(f64::from(out.student_output), out.expert_output, "{role}");
        // On other seeds the expert stays close to its own mean.
        for seed in 1..4 {
            let expert = bots::build(role.expert_name(), &k).unwrap();
            let out = run_round(
                &k,
                &cache,
                expert,
                &spec,
                &mut AgentRng::seed_from_u64(seed),
            )
            .unwrap();
            assert!(out.v >= 0.8, "{role} seed {seed}: {out:?}");
        }
        for noise in [0.0, 0.5, 0.9, 1.0] {
            let st = RoleStudent::new(&k, role, false, noise);
            let out = run_round(
                &k,
                &cache,
                Box::new(st),
                &spec,
                &mut AgentRng::seed_from_u64(3),
            )
            .unwrap();
            assert!(
                (0.0..=1.0).contains(&out.v),
                "{role} noise {noise}: v = {}",
                out.v
            );
        }
    }
    // A student that only stands still produces nothing: v = 0.
    let spec = TeachingRound::partially_assistive(Role::Delivery, true, H);
    let out = run_round(
        &k,
        &cache,
        Box::new(bots::Stay),
        &spec,
        &mut AgentRng::seed_from_u64(1),
    )
    .unwrap();
    assert_eq!((out.student_output, out.v), (0, 0.0));
}

#[test]
fn the_lesson_kitchen_seats_ingredients_on_the_onion_side() {
    let k = kitchen();
    assert_eq!(natural_seat(&k, Role::Ingredients), 0);
    assert_eq!(natural_seat(&k, Role::Delivery), 1);
}

#[test]
fn observation_v_clips_and_guards_zero() {
    assert_eq!(observation_v(3.0, 6.0), 0.5);
    assert_eq!(observation_v(9.0, 6.0), 1.0);
    assert_eq!(observation_v(0.0, 0.0), 0.0);
    assert_eq!(observation_v(2.0, 0.0), 1.0);
    assert_eq!(observation_v(f64::NAN, 3.0), 0.0);
}

#[test]
fn rounds_are_deterministic() {
    let k = kitchen();
    let cache = ReferenceCache::new();
    let spec = TeachingRound::partially_assistive(Role::Ingredients, true, H);
    let play = |seed| {
        let st = RoleStudent::new(&k, Role::Ingredients, false, 0.5);
        run_round(
            &k,
            &cache,
            Box::new(st),
            &spec,
            &mut AgentRng::seed_from_u64(seed),
        )
        .unwrap()
    };
    assert_eq!(play(7), play(7));
    let a = run_session(
        &k,
        &cache,
        Scenario::Sym,
        Curriculum::Teach(Strategy::Thompson),
        &short(),
        5,
        &mut NoTimer,
    )
    .unwrap();
    let b = run_session(
        &k,
        &ReferenceCache::new(),
        Scenario::Sym,
        Curriculum::Teach(Strategy::Thompson),
        &short(),
        5,
        &mut NoTimer,
    )
    .unwrap();
    assert_eq!(a, b);
}

#[test]
fn the_robot_never_does_the_students_role() {
    let k = kitchen();
    let cache = ReferenceCache::new();
    for role in Role::ALL {
        for (seat, robot_expert, noise) in [
            (0, true, 0.0),
            (1, true, 0.4),
            (natural_seat(&k, role), false, 0.2),
        ] {
            let spec = TeachingRound {
                student_seat: seat,
                ..TeachingRound::partially_assistive(role, robot_expert, 300)
            };
            let robot = 1 - seat;
            let st = RoleStudent::new(&k, role, true, noise);
            let out = run_round(
                &k,
                &cache,
                Box::new(st),
                &spec,
                &mut AgentRng::seed_from_u64(11),
            )
            .unwrap();
            let case = format!("{role}, seat {seat}, expert robot {robot_expert}: {out:?}");
            assert_eq!(
                out.game.output(robot, role),
                0,
                "the robot did the student's role: {case}"
            );
            assert_eq!(
                out.game.output(seat, role.other()),
                0,
                "the student did the robot's role: {case}"
            );
            assert!(
                out.game.output(robot, role.other()) > 0,
                "the robot did nothing: {case}"
            );
        }
    }
}

#[test]
fn role_output_counts_logged_events() {
    let mut pot = EventSet::default();
    pot.insert(kitchen::Event::PottingOnion);
    pot.insert(kitchen::Event::OnionDrop);
    let mut serve = EventSet::default();
    serve.insert(kitchen::Event::SoupDelivery);
    let log: Vec<Vec<EventSet>> = vec![
        vec![pot, serve],
        vec![pot, EventSet::default()],
        vec![serve],
    ];
    let steps = || log.iter().map(|s| s.as_slice());
    assert_eq!(role_output(Role::Ingredients, steps(), 0), 2);
    assert_eq!(role_output(Role::Delivery, steps(), 0), 1);
    assert_eq!(role_output(Role::Delivery, steps(), 1), 1);
    assert_eq!(role_output(Role::Ingredients, steps(), 1), 0);
}

#[test]
fn students_improve_with_practice() {
    let k = kitchen();
    let cache = ReferenceCache::new();
    for role in Role::ALL {
        let (mut before, mut after) = (0.0, 0.0);
        for seed in 0..4u64 {
            let mut world = AgentRng::seed_from_u64(100 + seed);
            let mut s = KitchenStudent::new([-1.5, -1.5], [0.3, 0.3]);
            let spec = TeachingRound::partially_assistive(role, true, H);
            let v = |s: &KitchenStudent, seed: u64| {
                let a: Box<dyn Agent> = Box::new(s.role_agent(&k, role));
                run_round(&k, &cache, a, &spec, &mut AgentRng::seed_from_u64(seed))
                    .unwrap()
                    .v
            };
            before += v(&s, 50 + seed);
            for _ in 0..10 {
                s.learn(Practice::Role(role), &mut world);
            }
            assert!(s.competence(role) > 0.6, "{role}: {s:?}");
            after += v(&s, 50 + seed);
        }
        assert!(
            after > before + 0.4,
            "{role}: mean v before {} after {}",
            before / 4.0,
            after / 4.0
        );
    }
}

#[test]
fn lazy_students_learn_less_when_assisted() {
    let mut rng = AgentRng::seed_from_u64(0);
    let mut a = KitchenStudent::new([-1.5, -1.5], [0.3, 0.3]);
    let mut b = a.clone();
    for _ in 0..10 {
        a.learn(Practice::Assisted, &mut rng);
        b.learn(Practice::Role(Role::Ingredients), &mut rng);
    }
    assert!(a.theta[0] < b.theta[0] - 1.5, "{a:?} vs {b:?}");
}

fn short() -> SessionConfig {
    SessionConfig {
        init_per_skill: 1,
        rounds: 3,
        horizon: 120,
        reference_seeds: 2,
        ..SessionConfig::default()
    }
}

#[test]
fn a_short_teaching_loop_runs_end_to_end() {
    let k = kitchen();
    let cache = ReferenceCache::new();
    for strategy in Curriculum::all() {
        let run = run_session(
            &k,
            &cache,
            Scenario::Asym,
            strategy,
            &short(),
            1,
            &mut NoTimer,
        )
        .unwrap();
        assert_eq!(run.run.curve.len(), 6, "{strategy}");
        assert_eq!(run.v.len(), 5);
        assert!(run.v.iter().all(|v| (0.0..=1.0).contains(v)));
        let practised = run.run.choices.iter().flatten().count();
        match strategy.plan() {
            RobotPlan::FullyAssistive | RobotPlan::RandomActions => {
                assert_eq!(practised, 0, "{strategy}")
            }
            RobotPlan::Practice => assert_eq!(practised, 5, "{strategy}"),
        }
    }
}
