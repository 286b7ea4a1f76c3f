//! ONNX policies as robots ("ONNX robots are bots"): the contract is in docs/policies.md.
//!
//! - [`options`]: the `onnx:PATH?sample=argmax&temp=0.5&unstick=true` name.
//! - [`model`]: [`OnnxPolicy`], built from the file's *bytes* (this crate reads no files) and checked
//!   at load, so a bad file is refused before any game starts.
//! - [`agent`]: [`OnnxAgent`], which encodes the state (the `encodings` crate), runs the policy
//!   (tract, pure Rust) and samples from the RNG it is handed.
//!
//! The shell reads the file and hands the bytes over through [`crate::Resources`]
//! ([`crate::build_with`]); [`crate::Cached`] parses each file once and shares it in an `Arc`.

pub mod agent;
pub mod model;
pub mod options;

pub use agent::OnnxAgent;
pub use model::OnnxPolicy;
pub use options::{OnnxSpec, Sample};
