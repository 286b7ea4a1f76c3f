//! The session-log format end to end: write with the Recorder, read, verify, and catch tampering.

use crate::common;

use common::{kitchen, random_log};
use serde_json::{json, Value};
use sessionlog::{read, verify, Divergence, EndRecord, Place, Record, Writer};

fn lines(text: &str) -> Vec<Value> {
    text.lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

fn unlines(vs: &[Value]) -> String {
    vs.iter().map(|v| format!("{v}\n")).collect()
}

/// The line index of step `t` (header is line 0, a note follows step 3).
fn step_line(vs: &[Value], t: u64) -> usize {
    vs.iter()
        .position(|v| v["type"] == "step" && v["t"] == t)
        .unwrap()
}

fn divergence(text: &str) -> Divergence {
    let log = read(text).expect("tampered log still parses");
    verify(&log).expect_err("tampering must be caught")
}

#[test]
fn a_recorded_game_reads_back_and_verifies() {
    let text = random_log(1, 400, 400, 1, true);
    let log = read(&text).unwrap();
    assert_eq!(log.steps.len(), 400);
    assert_eq!(log.notes.len(), 1);
    assert_eq!(log.notes[0].t, 4);
    assert!(log.is_complete());
    let s = verify(&log).unwrap();
    assert_eq!((s.steps, s.states_checked), (400, 400));
    assert!(s.complete());
    let end = log.end.as_ref().unwrap();
    assert_eq!(end.shaped_by_agent, s.tally.shaped_by_agent);
    assert_eq!(end.reason, sessionlog::EndReason::Horizon);
    // Random play on cramped_room pots onions now and then: the check covers non-zero rewards.
    assert!(s.tally.shaped_by_agent.iter().sum::<f64>() > 0.0);
}

#[test]
fn every_line_is_one_record_in_order() {
    let text = random_log(2, 20, 20, 1, true);
    assert!(text.ends_with('\n'));
    let vs = lines(&text);
    let kinds: Vec<&str> = vs.iter().map(|v| v["type"].as_str().unwrap()).collect();
    assert_eq!(kinds[0], "header");
    assert_eq!(kinds[5], "note");
    assert_eq!(*kinds.last().unwrap(), "end");
    assert_eq!(kinds.iter().filter(|k| **k == "step").count(), 20);
    // Every line is also a valid `Record` on its own.
    for l in text.lines() {
        let _: Record = serde_json::from_str(l).unwrap();
    }
    assert_eq!(vs[0]["format"], "coach-session-log");
    assert_eq!(vs[0]["version"], 1);
    assert_eq!(vs[0]["layout"]["name"], "cramped_room");
    assert_eq!(
        vs[1]["sparse_r_by_agent"],
        json!([0, 0]),
        "whole rewards are integers"
    );
}

#[test]
fn state_every_k_keeps_states_on_due_steps_and_the_last() {
    let text = random_log(3, 50, 50, 7, true);
    let log = read(&text).unwrap();
    let with_state: Vec<u32> = log
        .steps
        .iter()
        .filter(|s| s.state.is_some())
        .map(|s| s.t)
        .collect();
    assert_eq!(with_state, vec![6, 13, 20, 27, 34, 41, 48, 49]);
    assert_eq!(verify(&log).unwrap().states_checked, 8);

    // A due state that goes missing is named.
    let mut vs = lines(&text);
    let i = step_line(&vs, 13);
    vs[i].as_object_mut().unwrap().remove("state");
    let d = divergence(&unlines(&vs));
    assert_eq!(d.place, Place::Step(13));
    assert_eq!(d.field, "state");
}

#[test]
fn hand_edits_are_caught_at_the_right_step_and_field() {
    let text = random_log(4, 60, 60, 1, true);
    let base = lines(&text);

    let mut vs = base.clone();
    let i = step_line(&vs, 17);
    vs[i]["sparse_r_by_agent"][0] = json!(20);
    assert_eq!(
        divergence(&unlines(&vs)).to_string(),
        "step 17: sparse_r_by_agent[0]: log has 20, replay gives 0"
    );

    let mut vs = base.clone();
    let i = step_line(&vs, 23);
    let shaped = vs[i]["shaped_r_by_agent"][1].as_f64().unwrap();
    vs[i]["shaped_r_by_agent"][1] = json!(shaped + 3.0);
    let d = divergence(&unlines(&vs));
    assert_eq!(
        (d.place, d.field.as_str()),
        (Place::Step(23), "shaped_r_by_agent[1]")
    );

    let mut vs = base.clone();
    let i = step_line(&vs, 30);
    let pos = vs[i]["state"]["players"][1]["position"].clone();
    let moved = json!([pos[0].as_u64().unwrap() + 7, pos[1]]);
    vs[i]["state"]["players"][1]["position"] = moved.clone();
    assert_eq!(
        divergence(&unlines(&vs)).to_string(),
        format!("step 30: state.players[1].position: log has {moved}, replay gives {pos}")
    );

    let mut vs = base.clone();
    let i = step_line(&vs, 9);
    vs[i]["events_by_agent"][1] = json!(["soup_delivery"]);
    let d = divergence(&unlines(&vs));
    assert_eq!(
        (d.place, d.field.as_str()),
        (Place::Step(9), "events_by_agent[1]")
    );

    let mut vs = base.clone();
    vs.remove(step_line(&vs, 17));
    let d = divergence(&unlines(&vs));
    assert_eq!((d.place, d.field.as_str()), (Place::Step(17), "t"));

    let mut vs = base.clone();
    let last = vs.len() - 1;
    vs[last]["sparse_total"] = json!(999);
    let d = divergence(&unlines(&vs));
    assert_eq!((d.place, d.field.as_str()), (Place::End, "sparse_total"));

    let mut vs = base.clone();
    let last = vs.len() - 1;
    vs[last]["soups"] = json!(3);
    let d = divergence(&unlines(&vs));
    assert_eq!((d.place, d.field.as_str()), (Place::End, "soups"));
}

#[test]
fn an_edited_action_is_caught_at_its_own_step() {
    let text = random_log(5, 60, 60, 1, true);
    let base = lines(&text);
    let k = kitchen();
    // Pick, at step 25, an action for player 0 that really changes the next state.
    let t = 25;
    let before = k
        .state_from_json(&base[step_line(&base, t - 1)]["state"])
        .unwrap();
    let i = step_line(&base, t);
    let logged = &base[i]["joint_action"];
    let p1 = kitchen::action_from_json(&logged[1]).unwrap();
    let recorded_after = base[i]["state"].clone();
    let changed = kitchen::Action::ALL.into_iter().find(|a| {
        let mut s = before.clone();
        k.step(&mut s, &[*a, p1], &mut Default::default());
        k.state_to_json(&s) != recorded_after
    });
    let alt = changed.expect("some action changes the state");
    let mut vs = base.clone();
    vs[i]["joint_action"][0] = kitchen::action_to_json(alt);
    let d = divergence(&unlines(&vs));
    // Whatever the edit changes first (an event, a reward, the state), it is named at step 25.
    assert_eq!(d.place, Place::Step(t as u32), "{d}");
}

#[test]
fn a_cut_off_last_line_is_incomplete_not_corrupt() {
    let text = random_log(6, 30, 30, 1, true);
    let end_start = text.trim_end_matches('\n').rfind('\n').unwrap() + 1;
    let total_lines = text.lines().count();
    for cut in [end_start + 1, end_start + 10, text.len() - 2] {
        let log = read(&text[..cut]).unwrap_or_else(|e| panic!("cut at {cut}: {e}"));
        let tr = log.truncated.clone().expect("reported as truncated");
        assert_eq!(tr.line, total_lines);
        assert!(log.end.is_none());
        assert!(!log.is_complete());
        let s = verify(&log).unwrap();
        assert_eq!(s.steps, 30);
        assert!(!s.complete());
    }
    // Cut inside the last step line: that step is dropped, the rest verifies.
    let without_end = &text[..end_start];
    let cut = without_end.len() - 40;
    let log = read(&without_end[..cut]).unwrap();
    assert_eq!(log.steps.len(), 29);
    assert!(log.truncated.is_some());
    verify(&log).unwrap();
    // A complete final line that only lacks its newline is accepted as is.
    let log = read(text.trim_end_matches('\n')).unwrap();
    assert!(log.is_complete());
}

#[test]
fn a_log_without_an_end_record_reads_and_verifies() {
    let text = random_log(7, 400, 40, 1, false);
    let log = read(&text).unwrap();
    assert!(log.end.is_none() && log.truncated.is_none());
    let s = verify(&log).unwrap();
    assert_eq!(s.steps, 40);
    assert!(!s.complete());
}

#[test]
fn malformed_records_name_the_line_and_field() {
    let text = random_log(8, 10, 10, 1, true);
    let base = lines(&text);
    type Edit = fn(&mut Vec<Value>);
    let cases: Vec<(&str, Edit, usize, Option<&str>, &str)> = vec![
        (
            "missing horizon",
            |v| drop(v[0].as_object_mut().unwrap().remove("horizon")),
            1,
            Some("horizon"),
            "missing field",
        ),
        (
            "seed not a number",
            |v| v[0]["seed"] = json!("abc"),
            1,
            Some("seed"),
            "invalid type",
        ),
        (
            "newer version",
            |v| v[0]["version"] = json!(2),
            1,
            Some("version"),
            "unsupported version 2",
        ),
        (
            "wrong format",
            |v| v[0]["format"] = json!("other"),
            1,
            Some("format"),
            "expected",
        ),
        (
            "layout source not text",
            |v| v[0]["layout"]["source"] = json!(5),
            1,
            Some("layout.source"),
            "invalid type",
        ),
        (
            "missing start state",
            |v| drop(v[0].as_object_mut().unwrap().remove("start_state")),
            1,
            Some("start_state"),
            "missing field",
        ),
        (
            "no header first",
            |v| drop(v.remove(0)),
            1,
            Some("type"),
            "must be the header",
        ),
        (
            "bad action",
            |v| v[2]["joint_action"][1] = json!([2, 0]),
            3,
            Some("joint_action"),
            "action of agent 1",
        ),
        (
            "unknown event",
            |v| v[2]["events_by_agent"][0] = json!(["carrot_pickup"]),
            3,
            Some("events_by_agent"),
            "carrot_pickup",
        ),
        (
            "reward not a number",
            |v| v[3]["sparse_r_by_agent"][1] = json!(true),
            4,
            Some("sparse_r_by_agent[1]"),
            "invalid type",
        ),
        (
            "unknown type",
            |v| v[4]["type"] = json!("stpe"),
            5,
            Some("type"),
            "unknown record type",
        ),
        (
            "missing type",
            |v| drop(v[4].as_object_mut().unwrap().remove("type")),
            5,
            Some("type"),
            "missing",
        ),
        (
            "note without kind",
            |v| drop(v[5].as_object_mut().unwrap().remove("kind")),
            6,
            Some("kind"),
            "missing field",
        ),
        (
            "second header",
            |v| {
                let h = v[0].clone();
                v.insert(3, h)
            },
            4,
            None,
            "second header",
        ),
        (
            "record after end",
            |v| {
                let s = v[1].clone();
                v.push(s)
            },
            14,
            None,
            "after the end record",
        ),
    ];
    for (what, edit, line, field, needle) in cases {
        let mut vs = base.clone();
        edit(&mut vs);
        let e = read(&unlines(&vs)).expect_err(what);
        assert_eq!(e.line, line, "{what}: {e}");
        assert_eq!(e.field.as_deref(), field, "{what}: {e}");
        assert!(e.to_string().contains(needle), "{what}: {e}");
    }
    // A broken line in the middle (it has its newline) is corruption, not truncation.
    let mut ls: Vec<&str> = text.lines().collect();
    ls[4] = "{\"type\": \"step\", \"t\": 3";
    let e = read(&(ls.join("\n") + "\n")).unwrap_err();
    assert_eq!(e.line, 5);
    assert!(e.message.contains("not valid JSON"), "{e}");
    // A cut-off header is not a log at all.
    let e = read(&text[..30]).unwrap_err();
    assert_eq!(e.line, 1);
    assert!(read("").is_err());
}

#[test]
fn a_header_whose_game_cannot_be_set_up_is_a_header_divergence() {
    let text = random_log(9, 10, 10, 1, true);
    let mut vs = lines(&text);
    vs[0]["layout"]["source"] = json!("{\"grid\": \"XXX\"}");
    let d = divergence(&unlines(&vs));
    assert_eq!(
        (d.place, d.field.as_str()),
        (Place::Header, "layout.source")
    );

    let mut vs = lines(&text);
    vs[0]["start_state"]["players"][0]["position"] = json!([0, 0]);
    let d = divergence(&unlines(&vs));
    assert_eq!((d.place, d.field.as_str()), (Place::Header, "start_state"));

    let mut vs = lines(&text);
    vs[0]["agents"] = json!(["random"]);
    let d = divergence(&unlines(&vs));
    assert_eq!((d.place, d.field.as_str()), (Place::Header, "agents"));
}

#[test]
fn the_writer_refuses_records_after_the_end() {
    let k = kitchen();
    let h = common::header(&k, 5, 1);
    let mut w = Writer::new(Vec::new(), &h).unwrap();
    let end = EndRecord {
        steps: 0,
        reason: sessionlog::EndReason::Aborted,
        sparse_total: f64::INFINITY,
        sparse_by_agent: vec![f64::INFINITY, 0.0],
        shaped_by_agent: vec![0.5, -1.0],
        soups: 0,
        extra: Default::default(),
    };
    w.end(&end).unwrap();
    assert!(w.end(&end).is_err());
    // Non-finite and fractional rewards survive the round trip.
    let text = String::from_utf8(w.into_inner()).unwrap();
    assert!(text.contains("\"sparse_total\":\"inf\""), "{text}");
    let log = read(&text).unwrap();
    assert_eq!(log.end.unwrap(), end);
}

#[test]
fn server_extras_and_notes_survive_and_do_not_affect_replay() {
    use kitchen::{Action, StepInfo};
    use sessionlog::{Map, Recorder};
    let k = kitchen();
    let mut h = common::header(&k, 3, 1);
    h.agents = vec!["human".into(), "greedy".into()];
    h.meta.insert("participant".into(), json!("P07"));
    h.meta.insert("condition".into(), json!("coach"));
    let mut rec = Recorder::new(Vec::new(), &h).unwrap();
    let mut state = k.start_state();
    let mut info = StepInfo::default();
    for t in 0..3u32 {
        let joint = [Action::North, Action::West];
        k.step(&mut state, &joint, &mut info);
        let mut extra = Map::new();
        extra.insert("ack_seq".into(), json!(t * 2));
        extra.insert("rtt_ms".into(), json!(31.5));
        rec.step_with_extra(&k, &joint, &info, &state, extra)
            .unwrap();
        if t == 1 {
            let mut extra = Map::new();
            extra.insert("server_time".into(), json!("2026-01-01T00:00:00Z"));
            rec.note("disconnect", None, extra).unwrap();
        }
    }
    let mut extra = Map::new();
    extra.insert("wall_seconds".into(), json!(0.45));
    let (out, end) = rec
        .finish_with_extra(sessionlog::EndReason::Horizon, extra)
        .unwrap();
    let log = read(&String::from_utf8(out).unwrap()).unwrap();
    assert_eq!(log.header.meta["participant"], "P07");
    assert_eq!(log.steps[2].extra["ack_seq"], 4);
    assert_eq!(log.notes[0].kind, "disconnect");
    assert_eq!(log.notes[0].t, 2);
    assert_eq!(log.end.as_ref().unwrap(), &end);
    assert_eq!(end.extra["wall_seconds"], 0.45);
    verify(&log).unwrap();
}

#[test]
fn typed_server_extras_write_the_bytes_the_old_maps_wrote_and_read_back() {
    use kitchen::{Action, StepInfo};
    use sessionlog::input::{KeyRecord, RttRecord};
    use sessionlog::{EndExtra, Map, NoteExtra, Recorder, RobotMiss, StepExtra};
    fn map(v: Value) -> Map {
        v.as_object().cloned().unwrap()
    }
    let k = kitchen();
    let h = common::header(&k, 4, 2);
    let key = KeyRecord {
        player: None,
        seq: 7,
        client_time: 1.5,
        recv_ms: 2.25,
        conn: 3,
        superseded: 1,
    };
    // Each step's extra as the server spelled it in a JSON map before it was typed, and typed.
    let steps: Vec<(Value, StepExtra)> = vec![
        (
            json!({"wall_ms": 1.5, "late_ms": 0.25, "key": key, "think_us": [1.5, 2.0], "rtt_ms": [31.5]}),
            StepExtra {
                wall_ms: Some(1.5),
                late_ms: Some(0.25),
                key: Some(key.clone()),
                think_us: Some(vec![1.5, 2.0]),
                rtt_ms: Some(vec![31.5]),
                ..StepExtra::default()
            },
        ),
        (
            json!({"wall_ms": 2.5, "late_ms": 0.0, "robot": "late"}),
            StepExtra {
                wall_ms: Some(2.5),
                late_ms: Some(0.0),
                robot: Some(RobotMiss::Late),
                ..StepExtra::default()
            },
        ),
        (
            json!({"wall_ms": 3.5, "late_ms": 1.0,
                   "keys": [{"player": 0, "seq": 7, "client_time": 1.5, "recv_ms": 2.25, "conn": 3, "superseded": 1}],
                   "think_us": [], "robot_failures": ["robot 1: why"],
                   "rtts": [{"player": 1, "ms": [12.0]}]}),
            StepExtra {
                wall_ms: Some(3.5),
                late_ms: Some(1.0),
                keys: vec![KeyRecord {
                    player: Some(0),
                    ..key.clone()
                }],
                think_us: Some(vec![]),
                robot_failures: vec!["robot 1: why".into()],
                rtts: vec![RttRecord {
                    player: 1,
                    ms: vec![12.0],
                }],
                ..StepExtra::default()
            },
        ),
        (json!({}), StepExtra::default()),
    ];
    let note_map = json!({"conn": 3, "player": 0, "grace_ms": 5000, "wall_ms": 9.5});
    let note = NoteExtra {
        conn: Some(3),
        player: Some(0),
        grace_ms: Some(5000),
        wall_ms: Some(9.5),
        ..NoteExtra::default()
    };
    let end_map = json!({"game_id": "g1", "wall_ms": 10.5, "robot_late": 1, "frames_dropped": 0,
                         "disconnects": 1, "paused_ms": 250.125, "left": [1]});
    let end = EndExtra {
        game_id: Some("g1".into()),
        wall_ms: Some(10.5),
        robot_late: Some(1),
        frames_dropped: Some(0),
        disconnects: Some(1),
        paused_ms: Some(250.125),
        left: vec![1],
    };
    let mut old = Recorder::new(Vec::new(), &h).unwrap();
    let mut new = Recorder::new(Vec::new(), &h).unwrap();
    let mut state = k.start_state();
    let mut info = StepInfo::default();
    for (i, (m, typed)) in steps.iter().enumerate() {
        let joint = [Action::North, Action::Interact];
        k.step(&mut state, &joint, &mut info);
        let json = k.state_to_json(&state);
        old.step_with_state(&joint, &info, || json.clone(), map(m.clone()))
            .unwrap();
        let typed = (!typed.is_empty()).then_some(typed);
        new.step_typed(&joint, &info, || json.clone(), typed)
            .unwrap();
        if i == 1 {
            old.note("disconnect", Some("gone".into()), map(note_map.clone()))
                .unwrap();
            new.note_typed("disconnect", Some("gone".into()), Some(&note))
                .unwrap();
        }
    }
    let reason = sessionlog::EndReason::Horizon;
    let (old, _) = old.finish_with_extra(reason, map(end_map)).unwrap();
    let (new, _) = new.finish_typed(reason, Some(&end)).unwrap();
    let (old, new) = (
        String::from_utf8(old).unwrap(),
        String::from_utf8(new).unwrap(),
    );
    assert_eq!(old, new, "the typed extras changed the bytes on disk");
    let log = read(&new).unwrap();
    verify(&log).unwrap();
    for (rec, (_, typed)) in log.steps.iter().zip(&steps) {
        assert_eq!(&StepExtra::of(&rec.extra).unwrap(), typed);
    }
    assert_eq!(NoteExtra::of(&log.notes[0].extra).unwrap(), note);
    assert_eq!(EndExtra::of(&log.end.unwrap().extra).unwrap(), end);
    // A bad field is named.
    let bad = map(json!({"think_us": "slow"}));
    assert!(StepExtra::of(&bad)
        .unwrap_err()
        .to_string()
        .contains("`think_us`"));
}
