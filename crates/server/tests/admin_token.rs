//! An admin token from the environment (`admin.token_env`) must be as long as one in the study
//! file (`admin.token`, at least 16 characters): a 9-character `COACH_ADMIN_TOKEN` used to pass.

#[path = "it/study_support/mod.rs"]
mod study_support;

use study_support::*;

fn study_with_env(var: &str) -> study::StudyConfig {
    let text = study_toml(1, 10, 10).replace(
        &format!("token = \"{ADMIN}\""),
        &format!("token_env = \"{var}\""),
    );
    assert!(text.contains(var), "the study file names the variable");
    study::StudyConfig::parse("admin.toml", &text).unwrap()
}

#[tokio::test]
async fn a_short_token_from_the_environment_is_refused_at_start() {
    // Names of their own: no other test reads these variables.
    std::env::set_var("COACH_TEST_SHORT_ADMIN", "123456789");
    std::env::set_var("COACH_TEST_LONG_ADMIN", "0123456789abcdef");
    let short = server::study_web::start_study(
        server_config(&data_dir("admin-short")),
        study_with_env("COACH_TEST_SHORT_ADMIN"),
    )
    .await;
    let e = short.err().expect("refused").to_string();
    assert!(
        e.contains("COACH_TEST_SHORT_ADMIN") && e.contains("16"),
        "{e}"
    );
    let long = server::study_web::start_study(
        server_config(&data_dir("admin-long")),
        study_with_env("COACH_TEST_LONG_ADMIN"),
    )
    .await
    .expect("a 16-character token starts");
    assert!(long.study.admin_enabled());
    long.stop().await.unwrap();
}
