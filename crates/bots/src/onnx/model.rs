//! A policy network loaded from ONNX bytes and checked against the contract (docs/policies.md).
//!
//! [`OnnxPolicy::from_bytes`] refuses, naming the file and the problem, anything that is not ONNX,
//! has no input or more than one, a non-float32 input, an input shape that is neither `[N, 96]`
//! (featurized; generally `[N, 20·pots + 56]`) nor `[N, W, H, 26]` (lossless), a `coach.encoding` that
//! is unknown or disagrees with the shape, not exactly one output, a declared output other than
//! `[N, 6]`, an operator tract cannot run, or a test inference (all-zero input) that does not give six
//! finite logits. After that, [`OnnxPolicy::logits`] on an input of the checked shape does not fail in
//! practice; it still returns an error rather than panicking.
//!
//! **Dynamic spatial axes.** A lossless policy may leave W and H symbolic (`[N, W, H, 26]`, a fully
//! convolutional network): it is then *unbound* until [`OnnxPolicy::for_grid`] binds W and H to a
//! layout's size, compiling (and test-running) a plan for that size; bound plans are kept per size,
//! so a policy trained across layouts plays on any of them and each size is compiled once.

use crate::BotError;
use encodings::Kind;
use prost::Message;
use std::collections::HashMap;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::{Arc, Mutex};
use tract_onnx::pb;
use tract_onnx::prelude::{
    tvec, DatumType, Framework, InferenceFact, InferenceModelExt, Tensor, TypedModel,
    TypedRunnableModel,
};

/// The metadata key that names the encoding.
pub const ENCODING_KEY: &str = "coach.encoding";
/// Channels of the lossless encoding.
const LOSSLESS_CHANNELS: usize = 26;

/// A loaded, checked policy: one float32 input, six logits out. Share it with an `Arc`; it is
/// `Send + Sync` and every call runs independently.
pub struct OnnxPolicy {
    file: String,
    encoding: Kind,
    /// One observation's shape (no batch axis): `[F]` or `[W, H, 26]`; 0 for a symbolic axis.
    obs_shape: Vec<usize>,
    /// `[1, ...obs_shape]`.
    batch_shape: Vec<usize>,
    metadata: Vec<(String, String)>,
    /// The runnable plan, or (W or H symbolic) the model kept to compile one per grid size.
    plan: Plan,
}

/// A policy's compiled plan, or what it is compiled from once its grid size is known.
enum Plan {
    /// Every axis but the batch is fixed.
    Ready(Box<TypedRunnableModel<TypedModel>>),
    /// W or H is symbolic: the model, and the policies bound so far by `(W, H)`.
    Unbound {
        proto: Box<pb::ModelProto>,
        bound: Mutex<HashMap<(usize, usize), Arc<OnnxPolicy>>>,
    },
}

impl std::fmt::Debug for OnnxPolicy {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("OnnxPolicy")
            .field("file", &self.file)
            .field("encoding", &self.encoding)
            .field("obs_shape", &self.obs_shape)
            .finish_non_exhaustive()
    }
}

fn dtype_name(t: i32) -> String {
    pb::tensor_proto::DataType::from_i32(t)
        .map(|d| format!("{d:?}").to_lowercase())
        .unwrap_or_else(|| format!("type {t}"))
}

/// A declared dimension: `Some(n)` fixed, `None` symbolic or absent.
fn dims(v: &pb::ValueInfoProto) -> Option<(i32, Vec<Option<i64>>)> {
    let pb::type_proto::Value::TensorType(t) = v.r#type.as_ref()?.value.as_ref()?;
    let shape = t.shape.as_ref()?;
    let d = shape
        .dim
        .iter()
        .map(|d| match d.value {
            Some(pb::tensor_shape_proto::dimension::Value::DimValue(n)) if n > 0 => Some(n),
            _ => None,
        })
        .collect();
    Some((t.elem_type, d))
}

fn show(d: &[Option<i64>]) -> String {
    let parts: Vec<String> = d
        .iter()
        .map(|x| x.map_or("?".to_string(), |n| n.to_string()))
        .collect();
    format!("[{}]", parts.join(", "))
}

/// The pot count of a featurized width (`20·pots + 56`), if it is one.
pub fn pots_of_width(width: usize) -> Option<usize> {
    let pots = width.saturating_sub(56) / 20;
    (pots > 0 && 20 * pots + 56 == width).then_some(pots)
}

impl OnnxPolicy {
    /// Parses and checks `bytes`, naming `file` in every error.
    pub fn from_bytes(file: &str, bytes: &[u8]) -> Result<OnnxPolicy, BotError> {
        let err = |why: String| BotError::Policy {
            file: file.to_string(),
            why,
        };
        match catch_unwind(AssertUnwindSafe(|| Self::load(file, bytes))) {
            Ok(r) => r.map_err(err),
            Err(_) => Err(err("the ONNX loader panicked on this file".into())),
        }
    }

    fn load(file: &str, bytes: &[u8]) -> Result<OnnxPolicy, String> {
        let proto = pb::ModelProto::decode(bytes)
            .map_err(|e| format!("not an ONNX model (protobuf: {e})"))?;
        let graph = match &proto.graph {
            Some(g) if !g.node.is_empty() => g,
            _ => return Err("not an ONNX model (no graph)".into()),
        };
        let inits: Vec<&str> = graph.initializer.iter().map(|t| t.name.as_str()).collect();
        let inputs: Vec<&pb::ValueInfoProto> = graph
            .input
            .iter()
            .filter(|i| !inits.contains(&i.name.as_str()))
            .collect();
        let input = match inputs.as_slice() {
            [one] => *one,
            [] => return Err("the model has no input; a policy has one (the observation)".into()),
            many => {
                let names: Vec<&str> = many.iter().map(|i| i.name.as_str()).collect();
                return Err(format!(
                    "the model has {} inputs ({}); a policy has one (the observation)",
                    many.len(),
                    names.join(", ")
                ));
            }
        };
        let name = &input.name;
        let (elem, d) = dims(input)
            .ok_or_else(|| format!("input `{name}` declares no tensor type and shape"))?;
        if elem != pb::tensor_proto::DataType::Float as i32 {
            return Err(format!(
                "input `{name}` is {}; expected float32",
                dtype_name(elem)
            ));
        }
        let expected = "expected [N, 96] (featurized) or [N, W, H, 26] (lossless)";
        if d.len() != 2 && d.len() != 4 {
            return Err(format!(
                "input `{name}` has rank {} {}; {expected}",
                d.len(),
                show(&d)
            ));
        }
        if let Some(b) = d[0] {
            if b != 1 {
                return Err(format!(
                    "input `{name}` fixes the batch axis to {b} {}; make it dynamic",
                    show(&d)
                ));
            }
        }
        let mut obs_shape = Vec::new();
        for (axis, x) in d.iter().enumerate().skip(1) {
            match x {
                Some(n) => obs_shape.push(*n as usize),
                // A lossless grid's W and H may be symbolic: bound to the layout by `for_grid`.
                None if d.len() == 4 && axis < 3 => obs_shape.push(0),
                None => {
                    return Err(format!(
                        "input `{name}` {}: axis {axis} is not fixed; only the batch axis{} may be \
                         dynamic",
                        show(&d),
                        if d.len() == 4 { " and W, H" } else { "" }
                    ))
                }
            }
        }
        let shape_kind = if d.len() == 2 {
            if pots_of_width(obs_shape[0]).is_none() {
                return Err(format!(
                    "input `{name}` {} is not a featurized width (20·pots + 56: 96 for two pots); {expected}",
                    show(&d)
                ));
            }
            Kind::Featurized
        } else {
            if obs_shape[2] != LOSSLESS_CHANNELS {
                return Err(format!(
                    "input `{name}` {} has {} channels; {expected}",
                    show(&d),
                    obs_shape[2]
                ));
            }
            Kind::Lossless
        };
        let metadata: Vec<(String, String)> = proto
            .metadata_props
            .iter()
            .map(|p| (p.key.clone(), p.value.clone()))
            .collect();
        if let Some((_, v)) = metadata.iter().find(|(k, _)| k == ENCODING_KEY) {
            let meta_kind = match v.as_str() {
                "featurized" => Kind::Featurized,
                "lossless" => Kind::Lossless,
                other => {
                    return Err(format!(
                        "metadata {ENCODING_KEY} is `{other}`; expected featurized or lossless"
                    ))
                }
            };
            if meta_kind != shape_kind {
                return Err(format!(
                    "metadata {ENCODING_KEY} says {v} but input `{name}` {} is {}",
                    show(&d),
                    shape_kind.name()
                ));
            }
        }
        match graph.output.as_slice() {
            [out] => {
                if let Some((elem, od)) = dims(out) {
                    if elem != pb::tensor_proto::DataType::Float as i32 {
                        return Err(format!(
                            "output `{}` is {}; expected float32 logits",
                            out.name,
                            dtype_name(elem)
                        ));
                    }
                    if od.len() != 2 || od[1].is_some_and(|n| n != 6) {
                        return Err(format!(
                            "output `{}` has shape {}; expected [N, 6] logits",
                            out.name,
                            show(&od)
                        ));
                    }
                }
            }
            outs => {
                return Err(format!(
                    "the model has {} outputs; a policy has one ([N, 6] logits)",
                    outs.len()
                ))
            }
        }
        if obs_shape.contains(&0) {
            // Parse it now so a file tract cannot read is refused at load, not at binding.
            tract_onnx::onnx()
                .model_for_proto_model(&proto)
                .map_err(|e| format!("cannot be run: {e:#}"))?;
            let mut batch_shape = vec![1usize];
            batch_shape.extend(&obs_shape);
            return Ok(OnnxPolicy {
                file: file.to_string(),
                encoding: shape_kind,
                obs_shape,
                batch_shape,
                metadata,
                plan: Plan::Unbound {
                    proto: Box::new(proto),
                    bound: Mutex::new(HashMap::new()),
                },
            });
        }
        Self::compile(file.to_string(), shape_kind, obs_shape, metadata, &proto)
    }

    /// Compiles `proto` for observations of `obs_shape` (all fixed) and test-runs it.
    fn compile(
        file: String,
        encoding: Kind,
        obs_shape: Vec<usize>,
        metadata: Vec<(String, String)>,
        proto: &pb::ModelProto,
    ) -> Result<OnnxPolicy, String> {
        let mut batch_shape = vec![1usize];
        batch_shape.extend(&obs_shape);
        let fact = InferenceFact::dt_shape(DatumType::F32, batch_shape.clone());
        let plan = tract_onnx::onnx()
            .model_for_proto_model(proto)
            .and_then(|m| m.with_input_fact(0, fact))
            .and_then(|m| m.into_optimized())
            .and_then(|m| m.into_runnable())
            .map_err(|e| format!("cannot be run: {e:#}"))?;
        let policy = OnnxPolicy {
            file,
            encoding,
            obs_shape,
            batch_shape,
            metadata,
            plan: Plan::Ready(Box::new(plan)),
        };
        let zeros = vec![0f32; policy.obs_len()];
        let logits = policy
            .logits(&zeros)
            .map_err(|e| format!("a test inference failed: {e}"))?;
        if logits.iter().any(|x| !x.is_finite()) {
            return Err(format!(
                "a test inference (all-zero input) gave non-finite logits {logits:?}"
            ));
        }
        Ok(policy)
    }

    /// The file name errors are reported under.
    pub fn file(&self) -> &str {
        &self.file
    }

    /// Which encoding the policy reads.
    pub fn encoding(&self) -> Kind {
        self.encoding
    }

    /// One observation's shape, without the batch axis: `[96]` or `[W, H, 26]` (W or H 0 while
    /// symbolic: see [`for_grid`](Self::for_grid)).
    pub fn obs_shape(&self) -> &[usize] {
        &self.obs_shape
    }

    /// Values in one observation.
    pub fn obs_len(&self) -> usize {
        self.obs_shape.iter().product()
    }

    /// Whether W or H is symbolic and not yet bound ([`for_grid`](Self::for_grid) binds them).
    pub fn is_unbound(&self) -> bool {
        matches!(self.plan, Plan::Unbound { .. })
    }

    /// This policy for a `width × height` grid: itself when its grid is fixed (an error, naming
    /// the file, when that is another size), else the policy with W and H bound to this size,
    /// compiled and test-run once per size and kept.
    pub fn for_grid(
        self: &Arc<Self>,
        width: usize,
        height: usize,
    ) -> Result<Arc<OnnxPolicy>, BotError> {
        let err = |why: String| BotError::Policy {
            file: self.file.clone(),
            why,
        };
        let fits = |fixed: usize, want: usize| fixed == 0 || fixed == want;
        if self.encoding != Kind::Lossless {
            return Ok(Arc::clone(self));
        }
        let s = &self.obs_shape;
        if !fits(s[0], width) || !fits(s[1], height) {
            let axis = |n: usize, name: &str| {
                if n == 0 {
                    name.to_string()
                } else {
                    n.to_string()
                }
            };
            return Err(err(format!(
                "reads a {}×{} grid but the layout is {width}×{height}",
                axis(s[0], "W"),
                axis(s[1], "H")
            )));
        }
        let Plan::Unbound { proto, bound } = &self.plan else {
            return Ok(Arc::clone(self));
        };
        let mut bound = bound.lock().unwrap_or_else(|p| p.into_inner());
        if let Some(p) = bound.get(&(width, height)) {
            return Ok(Arc::clone(p));
        }
        let shape = vec![width, height, LOSSLESS_CHANNELS];
        let compiled = catch_unwind(AssertUnwindSafe(|| {
            Self::compile(
                self.file.clone(),
                self.encoding,
                shape,
                self.metadata.clone(),
                proto,
            )
        }))
        .unwrap_or_else(|_| Err("the ONNX loader panicked on this file".into()))
        .map_err(|e| err(format!("bound to a {width}×{height} grid: {e}")))?;
        let p = Arc::new(compiled);
        bound.insert((width, height), Arc::clone(&p));
        Ok(p)
    }

    /// The model's metadata pairs, in file order.
    pub fn metadata(&self) -> &[(String, String)] {
        &self.metadata
    }

    /// The six logits for one observation of [`obs_len`](Self::obs_len) values.
    pub fn logits(&self, obs: &[f32]) -> Result<[f32; 6], String> {
        let Plan::Ready(plan) = &self.plan else {
            return Err("W and H are symbolic: bind them to a layout with for_grid first".into());
        };
        if obs.len() != self.obs_len() {
            return Err(format!(
                "observation has {} values; the model reads {}",
                obs.len(),
                self.obs_len()
            ));
        }
        let run = || -> Result<[f32; 6], String> {
            let input = Tensor::from_shape(&self.batch_shape, obs).map_err(|e| format!("{e:#}"))?;
            let out = plan
                .run(tvec!(input.into()))
                .map_err(|e| format!("{e:#}"))?;
            let [y] = out.as_slice() else {
                return Err(format!("gave {} outputs; expected one", out.len()));
            };
            if y.shape() != [1, 6] {
                return Err(format!("gave shape {:?}; expected [1, 6]", y.shape()));
            }
            let v = y
                .as_slice::<f32>()
                .map_err(|_| format!("gave {:?}; expected float32", y.datum_type()))?;
            let mut l = [0f32; 6];
            l.copy_from_slice(v);
            Ok(l)
        };
        catch_unwind(AssertUnwindSafe(run)).unwrap_or_else(|_| Err("inference panicked".into()))
    }
}
