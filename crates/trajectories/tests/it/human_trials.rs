//! The real 2019 human-human trials (`../shared/reference/human/dummy_2019_hh_trials.csv`), read as
//! they are and replayed under the old dynamics.

use crate::common;

use common::reference_kitchen;
use kitchen::{State, StepInfo};
use trajectories::{
    check_human_layout, episode_from_human_game, human_trials_from_csv, reference_layout_name,
};

/// The state with the quirks of the 2019 data taken out: objects in position order.
fn canonical(s: &State) -> State {
    let mut c = s.clone();
    c.objects.sort_by_key(|o| (o.pos.y, o.pos.x));
    c
}

#[test]
fn every_real_trial_replays_from_its_first_state_under_the_old_dynamics() {
    let Some(path) = testdata::reference("human/dummy_2019_hh_trials.csv") else {
        return;
    };
    let text = std::fs::read_to_string(&path).unwrap();
    let games = human_trials_from_csv(&text).unwrap();
    let ids: Vec<(&str, &str, usize)> = games
        .iter()
        .map(|g| (g.trial_id.as_str(), g.layout_name.as_str(), g.steps.len()))
        .collect();
    assert_eq!(
        ids,
        [
            ("76", "asymmetric_advantages", 1199),
            ("103", "random3", 1204),
            ("110", "cramped_room", 1143)
        ]
    );
    let mut checked = 0;
    for game in &games {
        let name = reference_layout_name(&game.layout_name);
        let k = reference_kitchen(name, true).unwrap();
        // The recorded grid has the layout's terrain (start cells differ for random3).
        check_human_layout(&k, game).unwrap();
        assert!(game.steps.iter().all(|s| s.player_is_human == [true, true]));
        let ep = episode_from_human_game(&k, game).unwrap();
        let mut s = ep.states[0].clone();
        let mut info = StepInfo::default();
        for t in 0..ep.actions.len() {
            assert_eq!(
                canonical(&s),
                canonical(&ep.states[t]),
                "trial {} ({name}) state {t}",
                game.trial_id
            );
            k.step(&mut s, &ep.actions[t], &mut info);
            checked += 1;
        }
        // The recorded score is the sum of the replayed rewards... and the recorded rewards.
        let total: f64 = ep.rewards.iter().sum();
        assert_eq!(
            total,
            game.steps.last().unwrap().score,
            "trial {}",
            game.trial_id
        );
    }
    assert_eq!(checked, 3546);
}

#[test]
fn a_trial_on_other_terrain_is_refused() {
    let (Some(path), Some(k)) = (
        testdata::reference("human/dummy_2019_hh_trials.csv"),
        reference_kitchen("cramped_room", true),
    ) else {
        return;
    };
    let games = human_trials_from_csv(&std::fs::read_to_string(path).unwrap()).unwrap();
    let err = check_human_layout(&k, &games[0]).unwrap_err().to_string();
    assert!(err.starts_with("layout: trial 76 was played on"), "{err}");
    check_human_layout(&k, &games[2]).unwrap();
}

#[test]
fn writing_the_real_trials_gives_back_their_cells_as_written() {
    let Some(path) = testdata::reference("human/dummy_2019_hh_trials.csv") else {
        return;
    };
    let text = std::fs::read_to_string(&path).unwrap();
    let games = human_trials_from_csv(&text).unwrap();
    let written = trajectories::human_trials_to_csv(&games).unwrap();
    // One line per row in both files, so even the row numbers agree.
    assert_eq!(human_trials_from_csv(&written).unwrap(), games);
    let cells = |t: &str| -> Vec<csv::StringRecord> {
        csv::Reader::from_reader(t.as_bytes())
            .records()
            .map(Result::unwrap)
            .collect()
    };
    let (orig, ours) = (cells(&text), cells(&written));
    assert_eq!(orig.len(), ours.len());
    for (row, (a, b)) in orig.iter().zip(&ours).enumerate() {
        for (c, name) in trajectories::human::COLUMNS.iter().enumerate() {
            // The 2019 file's cur_gameloop went through a float column ("3.0"); coach writes "3".
            let (x, y) = (&a[c], &b[c]);
            if *name == "cur_gameloop" {
                assert_eq!(x.parse::<f64>().unwrap(), y.parse::<f64>().unwrap());
            } else {
                assert_eq!(x, y, "row {}, column {name}", row + 2);
            }
        }
    }
}
