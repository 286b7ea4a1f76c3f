//! `coach study check`, `coach study export` and `coach export --to csv` through the built binary.

use crate::common;

use common::{coach, ok, scratch, stderr};

const DEFAULT_STUDY: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../study/default-study.toml");

#[test]
fn the_default_study_file_checks_and_names_its_conditions() {
    let out = ok(&["study", "check", DEFAULT_STUDY]);
    assert!(out.contains(": ok: study"), "{out}");
    for condition in ["student-aware", "fully-assistive", "random"] {
        assert!(out.contains(condition), "{condition} missing from: {out}");
    }
}

#[test]
fn a_bad_study_file_is_refused_with_line_and_field() {
    let dir = scratch("study", "bad");
    let file = dir.join("study.toml");
    std::fs::write(&file, "[study]\nname = \"x\"\ntick = 5\n").unwrap();
    let out = coach(&["study", "check", file.to_str().unwrap()]);
    assert!(!out.status.success());
    let err = stderr(&out);
    assert!(err.contains("study.toml:3"), "no line number in: {err}");
    assert!(err.contains("study.tick"), "no field path in: {err}");
}

#[test]
fn study_check_finds_layouts_in_layouts_dir_and_keeps_the_old_spelling() {
    let dir = scratch("study", "layouts-dir");
    let layouts = dir.join("layouts");
    std::fs::create_dir_all(&layouts).unwrap();
    let repo_layouts = concat!(env!("CARGO_MANIFEST_DIR"), "/../../layouts");
    std::fs::copy(
        format!("{repo_layouts}/teaching_kitchen.layout"),
        layouts.join("shape_check_kitchen.layout"),
    )
    .unwrap();
    let text = std::fs::read_to_string(DEFAULT_STUDY).unwrap();
    assert!(text.contains("layout = \"teaching_kitchen\""));
    let file = dir.join("study.toml");
    std::fs::write(
        &file,
        text.replace(
            "layout = \"teaching_kitchen\"",
            "layout = \"shape_check_kitchen\"",
        ),
    )
    .unwrap();
    let (file, layouts) = (file.to_str().unwrap(), layouts.to_str().unwrap());
    let without = coach(&["study", "check", file]);
    assert!(!without.status.success());
    assert!(
        stderr(&without).contains("shape_check_kitchen"),
        "{}",
        stderr(&without)
    );
    for flag in ["--layouts-dir", "--layout-dir"] {
        let out = ok(&["study", "check", file, flag, layouts]);
        assert!(out.contains(": ok: study"), "{flag}: {out}");
    }
}

#[test]
fn both_export_commands_write_the_same_tables() {
    let data = scratch("study", "data");
    std::fs::create_dir_all(data.join("participants")).unwrap();
    let (a, b) = (scratch("study", "out-a"), scratch("study", "out-b"));
    ok(&[
        "study",
        "export",
        data.to_str().unwrap(),
        a.to_str().unwrap(),
    ]);
    ok(&[
        "export",
        "--to",
        "csv",
        data.to_str().unwrap(),
        b.to_str().unwrap(),
    ]);
    for table in ["participants", "games", "steps", "decisions", "surveys"] {
        let name = format!("{table}.csv");
        let (x, y) = (
            std::fs::read_to_string(a.join(&name)).unwrap(),
            std::fs::read_to_string(b.join(&name)).unwrap(),
        );
        assert_eq!(x, y, "{name} differs");
        assert!(x.starts_with("participant,"), "{name} has no header: {x}");
    }
}

#[test]
fn exporting_a_missing_data_directory_names_it() {
    let data = scratch("study", "missing").join("nope");
    let out = coach(&[
        "export",
        "--to",
        "csv",
        data.to_str().unwrap(),
        "/tmp/unused",
    ]);
    assert!(!out.status.success());
    let err = stderr(&out);
    assert!(err.contains("nope"), "path not named: {err}");
    assert_eq!(err.matches("os error").count(), 1, "cause repeated: {err}");
}

#[test]
fn export_carries_on_past_a_corrupt_record_and_lists_it() {
    let data = scratch("study", "corrupt");
    let good = data.join("participants/good");
    std::fs::create_dir_all(&good).unwrap();
    std::fs::create_dir_all(data.join("participants/bad")).unwrap();
    // A real record for `good`: the embedded study's, as a first visit leaves it.
    let config = std::sync::Arc::new(study::StudyConfig::embedded().unwrap());
    let store = study::StudyStore::open(&data, config).unwrap();
    let entry = study::Entry::from_query([("participant", "good")], &Default::default()).unwrap();
    store.enter(&entry, 1).unwrap();
    drop(store);
    std::fs::write(
        data.join("participants/bad/study.json"),
        "{\"participant\": \"ba",
    )
    .unwrap();
    let out_dir = scratch("study", "corrupt-out");
    let out = coach(&[
        "study",
        "export",
        data.to_str().unwrap(),
        out_dir.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("participants/bad/study.json"),
        "{}",
        stderr(&out)
    );
    let participants = std::fs::read_to_string(out_dir.join("participants.csv")).unwrap();
    assert!(participants.contains("\ngood,"), "{participants}");
    let errors = std::fs::read_to_string(out_dir.join("errors.csv")).unwrap();
    assert!(
        errors.contains("bad,participants/bad/study.json,"),
        "{errors}"
    );
}

/// `coach study link` signs the study's name and every parameter it prints (issue 22).
#[test]
fn study_links_sign_the_study_and_every_platform_parameter() {
    let dir = scratch("study", "links");
    let file = |name: &str| {
        let path = dir.join(format!("{name}.toml"));
        let text = std::fs::read_to_string(DEFAULT_STUDY).unwrap().replacen(
            "[completion]",
            "[links]\nsecret = \"a-test-secret-0123456789\"\nsigned = true\n\n[completion]",
            1,
        );
        let text = text.replacen("name = \"", &format!("name = \"{name}-"), 1);
        std::fs::write(&path, text).unwrap();
        path
    };
    let (a, b) = (file("a"), file("b"));
    let link = |f: &std::path::Path, extra: &[&str]| {
        let mut args = vec!["study", "link", "alice", "--study", f.to_str().unwrap()];
        args.extend_from_slice(extra);
        ok(&args).trim().to_string()
    };
    let plain = link(&a, &[]);
    assert!(plain.starts_with("participant=alice&sig=v2-"), "{plain}");
    assert_ne!(plain, link(&b, &[]), "another study's link differs");
    let prolific = link(&a, &["--study-id", "s1", "--session-id", "x1"]);
    assert!(
        prolific.starts_with("PROLIFIC_PID=alice&STUDY_ID=s1&SESSION_ID=x1&sig=v2-"),
        "{prolific}"
    );
    let other = link(&a, &["--study-id", "s1", "--session-id", "x2"]);
    assert_ne!(
        prolific.rsplit('=').next(),
        other.rsplit('=').next(),
        "SESSION_ID is signed"
    );
}

#[test]
fn strict_check_fails_on_each_launch_placeholder_and_plain_check_warns() {
    // Plain: ok, with a warning per placeholder on stderr.
    let out = coach(&["study", "check", DEFAULT_STUDY]);
    assert!(out.status.success());
    let err = stderr(&out);
    for field in [
        "texts.consent",
        "texts.researcher",
        "texts.contact",
        "texts.ethics",
        "completion.code",
        "completion.redirect_url",
    ] {
        assert!(
            err.contains(&format!("warning: {DEFAULT_STUDY}: {field}: ")),
            "{field}: {err}"
        );
    }
    assert!(err.contains("COACH-DONE"), "{err}");
    // Strict: refused, naming each one.
    let out = coach(&["study", "check", "--strict", DEFAULT_STUDY]);
    assert!(!out.status.success());
    let err = stderr(&out);
    assert!(err.contains("6 launch placeholder(s)"), "{err}");
    assert!(
        err.contains("texts.ethics") && err.contains("completion.redirect_url"),
        "{err}"
    );
    // A study file ready to launch passes --strict, and the summary tells pairing and the real
    // final partner.
    let dir = scratch("study", "strict");
    std::fs::write(dir.join("consent.md"), "**Our approved consent.**").unwrap();
    let text = std::fs::read_to_string(DEFAULT_STUDY)
        .unwrap()
        .replace(
            "code = \"COACH-DONE\"\nredirect_url = \"\"",
            "code = \"C1\"\nredirect_url = \"https://app.prolific.com/submissions/complete?cc={code}\"",
        )
        + "\n[[conditions]]\nname = \"pairs\"\nteacher = \"random\"\n[conditions.pairing]\nseats = [\"human\", \"human\"]\n\n\
           [texts]\nresearcher = \"Dr R\"\ncontact = \"r@x.example\"\nethics = \"Board 7\"\nconsent = { file = \"consent.md\" }\n";
    let file = dir.join("study.toml");
    std::fs::write(&file, text).unwrap();
    let out = ok(&["study", "check", "--strict", file.to_str().unwrap()]);
    assert!(
        out.contains("condition \"student-aware\": teacher thompson; final game with \"greedy\""),
        "{out}"
    );
    assert!(
        out.contains("condition \"pairs\": teacher random; final game with seats [human, human] (pairing: 2 people, wait 120 s, fallback robot:greedy, training alone)"),
        "{out}"
    );
}
