//! The `Teacher` contract the tasks rely on (schedule, errors, labels) and the abstract experiment's
//! headline behaviours at a small scale.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use teacher::sim::{run_student, summarize, NoTimer, Scenario, SimConfig, SimTeacher};
use teacher::{EstimatorKind, Phase, Strategy, Teacher, TeacherConfig, TeacherError};

#[test]
fn bad_observations_and_configs_are_errors_not_panics() {
    let mut t = Teacher::new(TeacherConfig::new(2, Strategy::Thompson)).expect("valid");
    assert_eq!(
        t.observe(2, 0.5),
        Err(TeacherError::SkillOutOfRange {
            skill: 2,
            skills: 2
        })
    );
    assert!(matches!(
        t.observe(0, 1.01),
        Err(TeacherError::ValueOutOfRange(_))
    ));
    assert!(matches!(
        t.observe(0, f64::NAN),
        Err(TeacherError::ValueOutOfRange(_))
    ));
    assert_eq!(t.round(), 0, "rejected observations must not advance time");
    assert!(Teacher::new(TeacherConfig::new(0, Strategy::Thompson)).is_err());
    let mut cfg = TeacherConfig::new(2, Strategy::Drift);
    cfg.role_weights = vec![1.0];
    assert!(matches!(Teacher::new(cfg), Err(TeacherError::BadConfig(_))));
    let mut cfg = TeacherConfig::new(2, Strategy::Drift);
    cfg.priors.lambda = -1.0;
    assert!(matches!(Teacher::new(cfg), Err(TeacherError::BadConfig(_))));
    assert!("greedy".parse::<Strategy>().is_err());
    for s in Strategy::ALL {
        assert_eq!(s.name().parse::<Strategy>(), Ok(s));
    }
}

#[test]
fn initial_phase_interleaves_every_skill_then_hands_over() {
    for est in [EstimatorKind::Filter, EstimatorKind::Map] {
        let mut cfg = TeacherConfig::new(3, Strategy::Thompson);
        cfg.estimator = est;
        cfg.init_per_skill = 2;
        let mut t = Teacher::new(cfg).expect("valid");
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        for r in 0..6 {
            let d = t.decide(&mut rng);
            assert_eq!(
                (d.skill, d.phase),
                (r % 3, Phase::Initial),
                "{est:?} round {r}"
            );
            assert_eq!(d.p.len(), 3);
            t.observe(d.skill, 0.4).expect("valid");
        }
        assert_eq!(t.decide(&mut rng).phase, Phase::Adaptive);
    }
}

#[test]
fn round_robin_is_a_fixed_schedule() {
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let mut t = Teacher::new(TeacherConfig::new(2, Strategy::RoundRobin)).expect("valid");
    for r in 0..5 {
        let d = t.decide(&mut rng);
        assert_eq!((d.skill, d.phase), (r % 2, Phase::Fixed));
        t.observe(d.skill, 0.5).expect("valid");
    }
}

#[test]
fn the_labels_are_not_teacher_strategies() {
    for label in ["fully-assistive", "random-actions"] {
        assert!(label.parse::<Strategy>().is_err(), "{label}");
    }
    let who: SimTeacher = "fully-assistive:map".parse().expect("the sim's baseline");
    assert_eq!(who, SimTeacher::FullyAssistive(EstimatorKind::Map));
    assert_eq!(who.to_string(), "fully-assistive:map");
}

#[test]
fn estimates_follow_the_evidence() {
    for est in [EstimatorKind::Filter, EstimatorKind::Map] {
        let mut cfg = TeacherConfig::new(2, Strategy::RoundRobin);
        cfg.estimator = est;
        let mut t = Teacher::new(cfg).expect("valid");
        for _ in 0..10 {
            t.observe(0, 1.0).expect("valid");
            t.observe(1, 0.0).expect("valid");
        }
        let p = t.estimates();
        assert!(p[0] > 0.8 && p[1] < 0.2, "{est:?}: {p:?}");
    }
}

#[test]
fn sessions_are_deterministic_per_seed() {
    let cfg = SimConfig::default();
    let who: SimTeacher = "thompson:map".parse().expect("known");
    let a = run_student(Scenario::Hetero, who, &cfg, 42, &mut NoTimer).expect("runs");
    let b = run_student(Scenario::Hetero, who, &cfg, 42, &mut NoTimer).expect("runs");
    assert_eq!(a, b);
    assert!(
        "random-actions".parse::<SimTeacher>().is_err(),
        "no abstract model of random actions"
    );
}

/// The notes' headline (§4.3): the literal zero-drift rule spends most early rounds on the skill
/// that cannot be learned and ends far below round-robin; Thompson sampling does not.
#[test]
fn literal_paper_rule_fails_on_the_unlearnable_skill_and_thompson_does_not() {
    let cfg = SimConfig::default();
    let run = |name: &str| {
        let who: SimTeacher = name.parse().expect("known teacher");
        let runs: Vec<_> = (0..120)
            .map(|i| {
                run_student(Scenario::Unlearnable, who, &cfg, 10_000 + i, &mut NoTimer)
                    .expect("runs")
            })
            .collect();
        summarize(&runs)
    };
    let (paper, rr, ts) = (run("paper"), run("round-robin"), run("thompson"));
    assert!(
        paper.fast_share_early.expect("share") < 0.45,
        "paper fast%8 {:?}",
        paper.fast_share_early
    );
    assert!(
        paper.final_reward.mean < rr.final_reward.mean - 0.1,
        "paper {} vs round-robin {}",
        paper.final_reward.mean,
        rr.final_reward.mean
    );
    assert!(
        ts.final_reward.mean > rr.final_reward.mean,
        "thompson {} vs rr {}",
        ts.final_reward.mean,
        rr.final_reward.mean
    );
}
