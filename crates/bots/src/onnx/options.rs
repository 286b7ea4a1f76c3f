//! The `onnx:PATH?key=value&...` agent name.

use crate::BotError;

/// How an action is picked from the logits.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Sample {
    /// Draw from softmax(logits / temp) with one `f64` from the agent's RNG (the default).
    Softmax,
    /// The first action of largest logit; draws nothing from the RNG.
    Argmax,
}

/// Everything after `onnx:`.
#[derive(Debug, Clone, PartialEq)]
pub struct OnnxSpec {
    /// The model file's path, as written (the shell resolves it).
    pub path: String,
    /// `sample=softmax|argmax`.
    pub sample: Sample,
    /// `temp=T`: logits are divided by T (finite, > 0) before the softmax; default 1.
    pub temp: f64,
    /// `unstick=true`: the reference BC agent's rule (see [`crate::onnx::agent`]); default false.
    pub unstick: bool,
}

/// The keys [`parse`] accepts.
pub const KEYS: &str = "sample, temp, unstick";

/// Parses the part of an agent name after `onnx:`, e.g. `bc.onnx?sample=argmax&temp=0.5`.
pub fn parse(rest: &str) -> Result<OnnxSpec, BotError> {
    let (path, query) = match rest.split_once('?') {
        Some((p, q)) => (p, q),
        None => (rest, ""),
    };
    let agent = format!("onnx:{path}");
    if path.is_empty() {
        return Err(BotError::BadParam {
            agent,
            param: String::new(),
            why: "expected onnx:PATH (a model file)".into(),
        });
    }
    let mut spec = OnnxSpec {
        path: path.to_string(),
        sample: Sample::Softmax,
        temp: 1.0,
        unstick: false,
    };
    for p in query.split('&').filter(|p| !p.is_empty()) {
        let bad = |why: &str| BotError::BadParam {
            agent: agent.clone(),
            param: p.to_string(),
            why: why.to_string(),
        };
        let (k, v) = p.split_once('=').ok_or_else(|| bad("expected key=value"))?;
        match k {
            "sample" => {
                spec.sample = match v {
                    "softmax" => Sample::Softmax,
                    "argmax" => Sample::Argmax,
                    _ => return Err(bad("expected softmax or argmax")),
                }
            }
            "temp" => {
                let t: f64 = v.parse().map_err(|_| bad("not a number"))?;
                if !(t.is_finite() && t > 0.0) {
                    return Err(bad("must be a finite number > 0"));
                }
                spec.temp = t;
            }
            "unstick" => spec.unstick = v.parse().map_err(|_| bad("expected true or false"))?,
            _ => return Err(bad(&format!("known keys: {KEYS}"))),
        }
    }
    Ok(spec)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_path_and_options() {
        let s = parse("dir/bc.onnx?sample=argmax&temp=0.5&unstick=true").unwrap();
        assert_eq!(s.path, "dir/bc.onnx");
        assert_eq!(s.sample, Sample::Argmax);
        assert_eq!(s.temp, 0.5);
        assert!(s.unstick);
        let s = parse("m.onnx").unwrap();
        assert_eq!((s.sample, s.temp, s.unstick), (Sample::Softmax, 1.0, false));
    }

    #[test]
    fn refuses_bad_options_naming_them() {
        for (name, needle) in [
            ("m.onnx?temp=0", "temp=0"),
            ("m.onnx?temp=x", "not a number"),
            ("m.onnx?sample=top3", "softmax or argmax"),
            ("m.onnx?unstick=yes", "true or false"),
            ("m.onnx?speed=2", "known keys"),
            ("m.onnx?temp", "key=value"),
            ("", "onnx:PATH"),
        ] {
            let e = parse(name).unwrap_err().to_string();
            assert!(e.contains(needle), "{name}: {e}");
        }
    }
}
