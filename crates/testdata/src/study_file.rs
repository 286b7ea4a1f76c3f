//! The parts of the test studies' study files that every test study shares, so the server, e2e
//! and rehearsal tests do not each keep a copy.

/// A study file's closing sections: the three conditions (`student-aware`, `fully-assistive`,
/// `random`, each named after its teacher) and two survey items, a `scale`-point Likert
/// `helped` and an optional free-text `comments`.
pub fn conditions_and_survey(scale: u32) -> String {
    format!(
        r#"
[[conditions]]
name = "student-aware"
teacher = "thompson"

[[conditions]]
name = "fully-assistive"
teacher = "fully-assistive"

[[conditions]]
name = "random"
teacher = "random"

[[survey]]
id = "helped"
kind = "likert"
text = "The robot helped me."
scale = {scale}
anchors = ["no", "yes"]

[[survey]]
id = "comments"
kind = "text"
text = "Comments?"
required = false
"#
    )
}
