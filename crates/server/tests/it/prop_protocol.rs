//! Property tests of the protocol decoder (cargo-fuzz needs nightly; proptest runs on stable in CI):
//! any text, and any JSON built from the protocol's own field names, parses to a message or to an
//! error with one of the documented codes, without panicking; a message over the limit is always
//! `too_large`; the reply to a bad message is a valid `error` frame.

use proptest::prelude::*;
use server::protocol::{parse_client, ClientMsg};

const CODES: &[&str] = &[
    "bad_json",
    "bad_message",
    "bad_version",
    "unknown_type",
    "too_large",
    "bad_action",
];

fn json_value() -> impl Strategy<Value = serde_json::Value> {
    let leaf = prop_oneof![
        Just(serde_json::Value::Null),
        any::<bool>().prop_map(serde_json::Value::from),
        any::<i64>().prop_map(serde_json::Value::from),
        any::<f64>().prop_map(|f| serde_json::Number::from_f64(f)
            .map_or(serde_json::Value::Null, serde_json::Value::Number)),
        "[a-z_]{0,12}".prop_map(serde_json::Value::from),
        prop_oneof![
            Just("action"),
            Just("ping"),
            Just("pong"),
            Just("start"),
            Just("interact")
        ]
        .prop_map(serde_json::Value::from),
    ];
    leaf.prop_recursive(4, 32, 6, |inner| {
        prop_oneof![
            prop::collection::vec(inner.clone(), 0..4).prop_map(serde_json::Value::Array),
            prop::collection::vec(
                (
                    prop_oneof![
                        Just("type".to_string()),
                        Just("v".to_string()),
                        Just("seq".to_string()),
                        Just("action".to_string()),
                        Just("client_time".to_string()),
                        Just("id".to_string()),
                        "[a-z]{1,6}"
                    ],
                    inner
                ),
                0..6
            )
            .prop_map(|kv| serde_json::Value::Object(kv.into_iter().collect())),
        ]
    })
}

fn check(text: &str, limit: usize) -> Result<(), TestCaseError> {
    match parse_client(text, limit) {
        Ok(ClientMsg::Action { client_time, .. }) => prop_assert!(client_time.is_finite()),
        Ok(_) => {}
        Err(e) => {
            prop_assert!(
                CODES.contains(&e.code.as_str()),
                "undocumented code {}",
                e.code
            );
            let frame: serde_json::Value = serde_json::from_str(&e.to_frame()).unwrap();
            prop_assert_eq!(&frame["type"], "error");
            prop_assert!(
                frame["message"].as_str().unwrap().len() < 400,
                "long message"
            );
            if text.len() > limit {
                prop_assert_eq!(e.code.as_str(), "too_large");
            }
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn any_text_decodes_or_is_refused_with_a_code(text in "\\PC{0,300}") {
        check(&text, 256)?;
    }

    #[test]
    fn protocol_shaped_json_decodes_or_is_refused_with_a_code(v in json_value(), versioned in any::<bool>()) {
        let mut v = v;
        if versioned {
            if let Some(o) = v.as_object_mut() {
                o.insert("v".into(), 1.into());
            }
        }
        check(&v.to_string(), 4096)?;
    }

    #[test]
    fn deep_nesting_is_refused_not_a_stack_overflow(depth in 1usize..3000) {
        check(&"[".repeat(depth), 4096)?;
    }
}
