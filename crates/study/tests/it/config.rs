//! The study file: the embedded default is valid, and each kind of bad file is rejected with the
//! field path and the reason.

use study::{StudyConfig, DEFAULT_TOML};

#[test]
fn embedded_default_is_valid_and_as_documented() {
    let c = StudyConfig::embedded().unwrap();
    assert_eq!(
        c.condition_names(),
        ["student-aware", "fully-assistive", "random"]
    );
    use teaching::Curriculum;
    assert_eq!(
        c.conditions[0].teacher.0,
        Curriculum::Teach(teacher::Strategy::Thompson)
    );
    assert_eq!(c.conditions[1].teacher.0, Curriculum::FullyAssistive);
    assert_eq!(
        c.conditions[2].teacher.0,
        Curriculum::Teach(teacher::Strategy::Random)
    );
    assert_eq!((c.training.games, c.evaluation.games), (5, 1));
    assert_eq!(c.training_rounds(), 10);
    assert_eq!(c.evaluation.partner, "greedy");
    assert!(c.survey.iter().any(|i| i.kind == study::ItemKind::Text));
    assert!(c
        .survey
        .iter()
        .any(|i| i.kind == study::ItemKind::Likert && i.scale == Some(7)));
}

#[test]
fn minimal_file_takes_section_defaults() {
    let c = StudyConfig::parse(
        "min.toml",
        "[[conditions]]\nname = \"rr\"\nteacher = \"round-robin\"\n",
    )
    .unwrap();
    assert_eq!(c.training.games, 5);
    assert_eq!(
        c.conditions[0].robots(),
        ["expert-delivery", "expert-ingredients"]
    );
    assert!(c.survey.is_empty());
    assert_eq!(
        c.completion.code, "COACH-DONE",
        "the documented default code, also without [completion]"
    );
}

#[test]
fn a_layout_over_the_size_bound_is_refused_naming_the_field() {
    let dir = std::env::temp_dir().join(format!("coach-big-layout-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("huge.layout");
    std::fs::write(&path, big_layout(40, 40)).unwrap();
    let text = DEFAULT_TOML.replacen(
        "layout = \"teaching_kitchen\"\ngames = 5",
        &format!("layout = {:?}\ngames = 5", path.display().to_string()),
        1,
    );
    let e = StudyConfig::parse("big.toml", &text)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("training.layout") && e.contains("1600 cells"),
        "{e}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// An open `w`×`h` kitchen: counters around, a pot, onions, dishes and a serving spot on the edge.
pub fn big_layout(w: usize, h: usize) -> String {
    let mut rows = Vec::new();
    for y in 0..h {
        let row: String = (0..w)
            .map(|x| match (x, y) {
                (1, 0) => 'P',
                (2, 0) => 'O',
                (3, 0) => 'D',
                (4, 0) => 'S',
                (1, 1) => '1',
                (2, 1) => '2',
                _ if x == 0 || y == 0 || x == w - 1 || y == h - 1 => 'X',
                _ => ' ',
            })
            .collect();
        rows.push(row);
    }
    format!(
        "{{\n\"grid\": \"\"\"{}\"\"\",\n\"start_all_orders\": [{{\"ingredients\": [\"onion\", \"onion\", \"onion\"]}}],\n}}\n",
        rows.join("\n")
    )
}

/// (what to replace in the default, replacement, expected text of the error)
const BAD: &[(&str, &str, &str)] = &[
    ("teacher = \"fully-assistive\"", "teacher = \"thomson\"", "conditions[1].teacher: unknown teacher \"thomson\"; use one of thompson,"),
    ("tick_ms = 150", "tick_ms = 150\ntick = 3", "study.tick: unknown field `tick`"),
    ("name = \"random\"\nteacher = \"random\"", "name = \"random\"\nteacher = \"random\"\nestimator = \"kalman\"", "conditions[2].estimator: unknown estimator \"kalman\""),
    ("tick_ms = 150", "tick_ms = 5", "study.tick_ms: 5 ms; use 20 to 2000"),
    ("games = 5", "games = \"five\"", "training.games: invalid type: string \"five\""),
    ("layout = \"teaching_kitchen\"\ngames = 5", "layout = \"no_such_kitchen\"\ngames = 5", "training.layout: no layout named 'no_such_kitchen'"),
    ("robot = \"stay\"", "robot = \"robbie\"", "tutorial.robot: unknown agent `robbie`"),
    ("partner = \"greedy\"", "partner = \"expert-delivery\"", "evaluation.partner: \"expert-delivery\" is a training robot of conditions[0]"),
    ("partner = \"greedy\"", "partner = \"stay\"", "evaluation.partner: \"stay\" is also the tutorial robot"),
    ("human = 0\n\n[evaluation]", "human = 2\n\n[evaluation]", "training.human: player index 2"),
    ("name = \"random\"", "name = \"student-aware\"", "conditions[2].name: \"student-aware\" is used by an earlier condition"),
    ("scale = 7\nanchors = [\"Strongly disagree\", \"Strongly agree\"]\n\n[[survey]]\nid = \"roles_clear\"", "anchors = [\"Strongly disagree\", \"Strongly agree\"]\n\n[[survey]]\nid = \"roles_clear\"", "survey[0].scale: a likert item needs a scale"),
    ("max_chars = 2000", "max_chars = 2000\nscale = 5", "survey[3].scale: only likert items take a scale"),
    ("redirect_url = \"\"", "redirect_url = \"ftp://example.org\"", "completion.redirect_url: \"ftp://example.org\" is not an http(s) URL"),
    ("code = \"COACH-DONE\"\n", "code = \"\"\n", "__prolific_required__"),
    ("token_env = \"COACH_ADMIN_TOKEN\"", "token = \"short\"", "admin.token: shorter than 16 characters"),
    ("[[conditions]]\nname = \"student-aware\"", "[[conditions]]\nnam = \"student-aware\"", "conditions[0].nam: unknown field `nam`"),
];

#[test]
fn bad_files_name_field_and_reason() {
    for (from, to, want) in BAD {
        assert!(
            DEFAULT_TOML.contains(from),
            "test case anchor {from:?} not in the default file"
        );
        let mut text = DEFAULT_TOML.replacen(from, to, 1);
        let want = if *want == "__prolific_required__" {
            text = text.replacen("required = false", "required = true", 1);
            "completion: a Prolific study needs completion.code or completion.redirect_url"
        } else {
            want
        };
        let err = StudyConfig::parse("study.toml", &text)
            .expect_err(want)
            .to_string();
        assert!(err.starts_with("study.toml"), "{err}");
        assert!(err.contains(want), "expected {want:?} in:\n{err}");
    }
}

#[test]
fn syntax_errors_give_the_line() {
    let text = DEFAULT_TOML.replacen("seed = 20221214", "seed = = 3", 1);
    let line = DEFAULT_TOML
        .lines()
        .position(|l| l.starts_with("seed ="))
        .unwrap()
        + 1;
    let err = StudyConfig::parse("study.toml", &text).unwrap_err();
    assert_eq!(err.line, Some(line), "{err}");
    assert!(
        err.to_string().starts_with(&format!("study.toml:{line}:")),
        "{err}"
    );
}

#[test]
fn missing_conditions_are_rejected() {
    let err = StudyConfig::parse("s.toml", "[study]\nname = \"x\"\n")
        .unwrap_err()
        .to_string();
    assert!(err.contains("conditions"), "{err}");
    let err = StudyConfig::parse("s.toml", "conditions = []\n")
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("conditions: a study needs at least one condition"),
        "{err}"
    );
}

#[test]
fn admin_token_from_file_or_environment() {
    let c = StudyConfig::embedded().unwrap();
    assert_eq!(
        c.admin_token(|k| (k == "COACH_ADMIN_TOKEN").then(|| "s3cret-s3cret-s3cret".to_string()))
            .as_deref(),
        Some("s3cret-s3cret-s3cret")
    );
    assert_eq!(c.admin_token(|_| None), None);
    assert_eq!(c.admin_token(|_| Some("  ".into())), None);
    let text = DEFAULT_TOML.replacen(
        "token_env = \"COACH_ADMIN_TOKEN\"",
        "token = \"0123456789abcdef\"",
        1,
    );
    let c = StudyConfig::parse("s.toml", &text).unwrap();
    assert_eq!(c.admin_token(|_| None).as_deref(), Some("0123456789abcdef"));
}
