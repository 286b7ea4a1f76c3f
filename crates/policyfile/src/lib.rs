//! Writes ONNX policy files that meet coach's policy contract (docs/policies.md), so coach can
//! produce policies itself: BC training exports its MLP through [`mlp`], and tests and benchmarks use
//! [`conv`] (and [`fully_conv`], any grid size) and the seeded random weights of [`Dense::random`] / [`Conv2d::random`].
//!
//! The contract in short: one float32 input named `obs`, `[N, 96]` (featurized) or `[N, W, H, 26]`
//! (lossless), with a dynamic batch axis `N`; one float32 output `logits`, `[N, 6]`, in the order
//! north, south, east, west, stay, interact; the model's `metadata_props` key `coach.encoding` is
//! `featurized` or `lossless`.
//!
//! Files are built with the ONNX protobuf types `tract_onnx::pb` and encoded with `prost`, so what
//! we write is exactly what the loader (tract) parses. Opset 13, IR version 8.
//!
//! Layout of the crate: this one file. [`mlp`] and [`conv`] check their layers; [`mlp_graph`] and
//! [`model`] are the unchecked building blocks (tests use them to write files that break the
//! contract on purpose).

#![warn(missing_docs)]

use prost::Message;
pub use tract_onnx::pb;
use tract_onnx::pb::tensor_proto::DataType;
use tract_onnx::pb::{
    tensor_shape_proto, type_proto, AttributeProto, GraphProto, ModelProto, NodeProto,
    OperatorSetIdProto, StringStringEntryProto, TensorProto, TensorShapeProto, TypeProto,
    ValueInfoProto,
};

/// The input's name in every file we write.
pub const INPUT: &str = "obs";
/// The output's name in every file we write.
pub const OUTPUT: &str = "logits";
/// The metadata key that names the observation encoding.
pub const ENCODING_KEY: &str = "coach.encoding";
/// The number of actions (the output's width).
pub const ACTIONS: usize = 6;
/// Channels of the lossless encoding.
pub const LOSSLESS_CHANNELS: usize = 26;
/// The ONNX opset we write.
pub const OPSET: i64 = 13;
/// The ONNX IR version we write.
pub const IR_VERSION: i64 = 8;

/// A fully connected layer: `y = W x + b`.
#[derive(Debug, Clone, PartialEq)]
pub struct Dense {
    /// Input width.
    pub inputs: usize,
    /// Output width.
    pub outputs: usize,
    /// `outputs × inputs`, row-major.
    pub weights: Vec<f32>,
    /// `outputs` biases.
    pub bias: Vec<f32>,
}

impl Dense {
    /// A layer with weights uniform in ±1/√inputs and biases uniform in ±0.1, drawn from `rng`.
    pub fn random(inputs: usize, outputs: usize, rng: &mut impl rand::Rng) -> Dense {
        let scale = 1.0 / (inputs.max(1) as f32).sqrt();
        Dense {
            inputs,
            outputs,
            weights: (0..inputs * outputs)
                .map(|_| rng.gen_range(-scale..=scale))
                .collect(),
            bias: (0..outputs).map(|_| rng.gen_range(-0.1..=0.1)).collect(),
        }
    }
}

/// Random layers of the given widths, e.g. `[96, 64, 64, 6]` gives three layers.
pub fn random_mlp(widths: &[usize], rng: &mut impl rand::Rng) -> Vec<Dense> {
    widths
        .windows(2)
        .map(|w| Dense::random(w[0], w[1], rng))
        .collect()
}

/// A 2-D convolution over the lossless grid (`[N, 26, W, H]` after the transpose), stride 1, "same"
/// zero padding (the kernel is odd).
#[derive(Debug, Clone, PartialEq)]
pub struct Conv2d {
    /// Grid width W.
    pub width: usize,
    /// Grid height H.
    pub height: usize,
    /// Number of filters (output channels).
    pub filters: usize,
    /// Odd kernel side.
    pub kernel: usize,
    /// `filters × 26 × kernel × kernel`, row-major.
    pub weights: Vec<f32>,
    /// `filters` biases.
    pub bias: Vec<f32>,
}

impl Conv2d {
    /// A convolution with weights uniform in ±1/√(26·k²) and biases in ±0.1, drawn from `rng`.
    pub fn random(
        width: usize,
        height: usize,
        filters: usize,
        kernel: usize,
        rng: &mut impl rand::Rng,
    ) -> Conv2d {
        let fan_in = LOSSLESS_CHANNELS * kernel * kernel;
        let scale = 1.0 / (fan_in.max(1) as f32).sqrt();
        Conv2d {
            width,
            height,
            filters,
            kernel,
            weights: (0..filters * fan_in)
                .map(|_| rng.gen_range(-scale..=scale))
                .collect(),
            bias: (0..filters).map(|_| rng.gen_range(-0.1..=0.1)).collect(),
        }
    }

    /// Width of the flattened output: `filters × W × H`.
    pub fn flat_len(&self) -> usize {
        self.filters * self.width * self.height
    }
}

/// The observation encoding a policy reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Encoding {
    /// `[N, 96]` hand-made features (the reference's `featurize_state`).
    Featurized,
    /// `[N, W, H, 26]` planes (the reference's `lossless_state_encoding`).
    Lossless,
}

impl Encoding {
    /// The value of `coach.encoding`.
    pub fn name(self) -> &'static str {
        match self {
            Encoding::Featurized => "featurized",
            Encoding::Lossless => "lossless",
        }
    }
}

/// One axis of a declared input or output shape.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dim {
    /// The dynamic batch axis, named `N`.
    Batch,
    /// A fixed size.
    Fixed(usize),
    /// A symbolic size with this name (e.g. `W`, `H` of a fully convolutional policy).
    Named(&'static str),
}

/// Why a policy file could not be written.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PolicyFileError {
    /// A layer's sizes do not fit its weights or its neighbours.
    #[error("layer {index}: {why}")]
    BadLayer {
        /// The layer's index (the convolution is layer 0 of [`conv`]).
        index: usize,
        /// What is wrong.
        why: String,
    },
    /// The metadata is not acceptable.
    #[error("metadata: {why}")]
    BadMetadata {
        /// What is wrong.
        why: String,
    },
}

/// An MLP with ReLU between layers (none after the last) as ONNX bytes, input `[N, inputs]` named
/// "obs", output `[N, 6]` "logits", dynamic N, metadata coach.encoding and any extra `(key, value)`
/// pairs. An MLP reads a flat vector, so `encoding` must be [`Encoding::Featurized`]; for the lossless
/// grid use [`lossless_mlp`].
pub fn mlp(
    layers: &[Dense],
    encoding: Encoding,
    metadata: &[(&str, &str)],
) -> Result<Vec<u8>, PolicyFileError> {
    if encoding == Encoding::Lossless {
        return Err(PolicyFileError::BadLayer {
            index: 0,
            why: "a flat MLP input cannot read the lossless [N, W, H, 26] grid; use lossless_mlp"
                .into(),
        });
    }
    check_dense(layers, 0)?;
    let first = layers[0].inputs;
    let graph = mlp_graph(layers, &[Dim::Batch, Dim::Fixed(first)], false);
    model(graph, encoding, metadata)
}

/// An MLP over the flattened lossless grid: input `[N, width, height, 26]`, Flatten, then the layers
/// (the first must take `width × height × 26` inputs).
pub fn lossless_mlp(
    width: usize,
    height: usize,
    layers: &[Dense],
    metadata: &[(&str, &str)],
) -> Result<Vec<u8>, PolicyFileError> {
    check_dense(layers, 0)?;
    let want = width * height * LOSSLESS_CHANNELS;
    if layers[0].inputs != want {
        return Err(PolicyFileError::BadLayer {
            index: 0,
            why: format!(
                "takes {} inputs; a {width}×{height} grid flattens to {want}",
                layers[0].inputs
            ),
        });
    }
    let shape = [
        Dim::Batch,
        Dim::Fixed(width),
        Dim::Fixed(height),
        Dim::Fixed(LOSSLESS_CHANNELS),
    ];
    model(
        mlp_graph(layers, &shape, true),
        Encoding::Lossless,
        metadata,
    )
}

/// A small convolutional policy over the lossless grid: `[N, W, H, 26]` → transpose to NCHW → Conv +
/// ReLU → Flatten → the `head` layers (ReLU between them) → 6 logits.
pub fn conv(
    conv: &Conv2d,
    head: &[Dense],
    metadata: &[(&str, &str)],
) -> Result<Vec<u8>, PolicyFileError> {
    let bad = |why: String| PolicyFileError::BadLayer { index: 0, why };
    if conv.kernel % 2 != 1 {
        return Err(bad(format!("kernel {} must be odd", conv.kernel)));
    }
    if conv.width == 0 || conv.height == 0 || conv.filters == 0 {
        return Err(bad("width, height and filters must be positive".into()));
    }
    check_conv_weights(conv)?;
    check_dense(head, 1)?;
    if head[0].inputs != conv.flat_len() {
        return Err(PolicyFileError::BadLayer {
            index: 1,
            why: format!(
                "takes {} inputs; the convolution flattens to {}",
                head[0].inputs,
                conv.flat_len()
            ),
        });
    }
    let mut g = conv_trunk(conv, [Dim::Fixed(conv.width), Dim::Fixed(conv.height)]);
    g.node("Flatten", &["conv.relu"], "flat", vec![int("axis", 1)]);
    g.dense_chain("flat", head, "head");
    g.output(&[Dim::Batch, Dim::Fixed(ACTIONS)]);
    model(g.finish(), Encoding::Lossless, metadata)
}

/// A fully convolutional policy over a lossless grid of any size: input `[N, W, H, 26]` with `W`
/// and `H` symbolic → transpose to NCHW → Conv (zero "same" padding) + ReLU → GlobalAveragePool →
/// Flatten → the `head` layers (ReLU between them) → 6 logits. `conv.width`/`height` are ignored;
/// `head[0]` takes `conv.filters` inputs.
pub fn fully_conv(
    conv: &Conv2d,
    head: &[Dense],
    metadata: &[(&str, &str)],
) -> Result<Vec<u8>, PolicyFileError> {
    let bad = |why: String| PolicyFileError::BadLayer { index: 0, why };
    if conv.kernel % 2 != 1 || conv.filters == 0 {
        return Err(bad(format!(
            "kernel {} must be odd and filters ({}) positive",
            conv.kernel, conv.filters
        )));
    }
    check_conv_weights(conv)?;
    check_dense(head, 1)?;
    if head[0].inputs != conv.filters {
        return Err(PolicyFileError::BadLayer {
            index: 1,
            why: format!(
                "takes {} inputs; the pooled convolution gives {}",
                head[0].inputs, conv.filters
            ),
        });
    }
    let mut g = conv_trunk(conv, [Dim::Named("W"), Dim::Named("H")]);
    g.node("GlobalAveragePool", &["conv.relu"], "pool", vec![]);
    g.node("Flatten", &["pool"], "flat", vec![int("axis", 1)]);
    g.dense_chain("flat", head, "head");
    g.output(&[Dim::Batch, Dim::Fixed(ACTIONS)]);
    model(g.finish(), Encoding::Lossless, metadata)
}

/// Refuses `conv` (layer 0) unless it holds `filters × 26 × kernel²` weights and `filters` biases.
fn check_conv_weights(conv: &Conv2d) -> Result<(), PolicyFileError> {
    let fan_in = LOSSLESS_CHANNELS * conv.kernel * conv.kernel;
    if conv.weights.len() != conv.filters * fan_in || conv.bias.len() != conv.filters {
        return Err(PolicyFileError::BadLayer {
            index: 0,
            why: format!(
                "expected {} weights and {} biases, got {} and {}",
                conv.filters * fan_in,
                conv.filters,
                conv.weights.len(),
                conv.bias.len()
            ),
        });
    }
    Ok(())
}

/// The lossless input `[N, W, H, 26]` (W and H as given), transposed to NCHW, through `conv`
/// ("same" zero padding) and a ReLU, whose output is named `conv.relu`.
fn conv_trunk(conv: &Conv2d, [width, height]: [Dim; 2]) -> Graph {
    let k = conv.kernel as i64;
    let pad = (conv.kernel / 2) as i64;
    let mut g = Graph::default();
    g.input(&[Dim::Batch, width, height, Dim::Fixed(LOSSLESS_CHANNELS)]);
    g.node(
        "Transpose",
        &[INPUT],
        "nchw",
        vec![ints("perm", &[0, 3, 1, 2])],
    );
    let w = g.init(
        "conv.weight",
        &[conv.filters, LOSSLESS_CHANNELS, conv.kernel, conv.kernel],
        &conv.weights,
    );
    let b = g.init("conv.bias", &[conv.filters], &conv.bias);
    g.node(
        "Conv",
        &["nchw", &w, &b],
        "conv",
        vec![
            ints("kernel_shape", &[k, k]),
            ints("pads", &[pad, pad, pad, pad]),
            ints("strides", &[1, 1]),
        ],
    );
    g.node("Relu", &["conv"], "conv.relu", vec![]);
    g
}

/// The graph of an MLP (Gemm, ReLU between layers) from input `obs` of `input_shape` to output
/// `logits`, declared `[N, last.outputs]`; `flatten` inserts a Flatten(axis 1) first. No checks: tests
/// use it to write files that break the contract.
pub fn mlp_graph(layers: &[Dense], input_shape: &[Dim], flatten: bool) -> GraphProto {
    let mut g = Graph::default();
    g.input(input_shape);
    let mut x = INPUT.to_string();
    if flatten {
        g.node("Flatten", &[INPUT], "flat", vec![int("axis", 1)]);
        x = "flat".into();
    }
    g.dense_chain(&x, layers, "fc");
    let outputs = layers.last().map_or(0, |l| l.outputs);
    g.output(&[Dim::Batch, Dim::Fixed(outputs)]);
    g.finish()
}

/// A graph wrapped as a model (opset 13, IR 8, producer `coach`) with `coach.encoding` and the extra
/// metadata, encoded as bytes.
pub fn model(
    graph: GraphProto,
    encoding: Encoding,
    metadata: &[(&str, &str)],
) -> Result<Vec<u8>, PolicyFileError> {
    let mut props = vec![StringStringEntryProto {
        key: ENCODING_KEY.into(),
        value: encoding.name().into(),
    }];
    for (k, v) in metadata {
        if props.iter().any(|p| p.key == *k) {
            return Err(PolicyFileError::BadMetadata {
                why: format!("key `{k}` given twice (`{ENCODING_KEY}` comes from the encoding)"),
            });
        }
        props.push(StringStringEntryProto {
            key: (*k).into(),
            value: (*v).into(),
        });
    }
    Ok(model_with_props(graph, props))
}

/// A graph wrapped as a model with exactly these metadata pairs (none added), encoded as bytes.
pub fn model_with_props(graph: GraphProto, props: Vec<StringStringEntryProto>) -> Vec<u8> {
    let m = ModelProto {
        ir_version: IR_VERSION,
        opset_import: vec![OperatorSetIdProto {
            domain: String::new(),
            version: OPSET,
        }],
        producer_name: "coach".into(),
        producer_version: env!("CARGO_PKG_VERSION").into(),
        graph: Some(graph),
        metadata_props: props,
        ..Default::default()
    };
    m.encode_to_vec()
}

fn check_dense(layers: &[Dense], first_index: usize) -> Result<(), PolicyFileError> {
    if layers.is_empty() {
        return Err(PolicyFileError::BadLayer {
            index: first_index,
            why: "no layers".into(),
        });
    }
    for (i, l) in layers.iter().enumerate() {
        let bad = |why: String| PolicyFileError::BadLayer {
            index: first_index + i,
            why,
        };
        if l.inputs == 0 || l.outputs == 0 {
            return Err(bad("inputs and outputs must be positive".into()));
        }
        if l.weights.len() != l.inputs * l.outputs {
            return Err(bad(format!(
                "{}×{} needs {} weights, got {}",
                l.outputs,
                l.inputs,
                l.inputs * l.outputs,
                l.weights.len()
            )));
        }
        if l.bias.len() != l.outputs {
            return Err(bad(format!(
                "needs {} biases, got {}",
                l.outputs,
                l.bias.len()
            )));
        }
        if let Some(next) = layers.get(i + 1) {
            if next.inputs != l.outputs {
                return Err(bad(format!(
                    "gives {} outputs but the next layer takes {}",
                    l.outputs, next.inputs
                )));
            }
        }
        if l.weights.iter().chain(&l.bias).any(|w| !w.is_finite()) {
            return Err(bad("weights must be finite".into()));
        }
    }
    let last = layers.last().expect("not empty");
    if last.outputs != ACTIONS {
        return Err(PolicyFileError::BadLayer {
            index: first_index + layers.len() - 1,
            why: format!(
                "the last layer gives {} outputs; a policy gives {ACTIONS} logits",
                last.outputs
            ),
        });
    }
    Ok(())
}

#[derive(Default)]
struct Graph {
    g: GraphProto,
}

impl Graph {
    fn input(&mut self, shape: &[Dim]) {
        self.g.input.push(value_info(INPUT, shape));
    }

    fn output(&mut self, shape: &[Dim]) {
        self.g.output.push(value_info(OUTPUT, shape));
    }

    fn init(&mut self, name: &str, dims: &[usize], data: &[f32]) -> String {
        self.g.initializer.push(TensorProto {
            dims: dims.iter().map(|&d| d as i64).collect(),
            data_type: DataType::Float as i32,
            float_data: data.to_vec(),
            name: name.into(),
            ..Default::default()
        });
        name.to_string()
    }

    fn node(&mut self, op: &str, inputs: &[&str], output: &str, attribute: Vec<AttributeProto>) {
        self.g.node.push(NodeProto {
            input: inputs.iter().map(|s| s.to_string()).collect(),
            output: vec![output.into()],
            name: output.into(),
            op_type: op.into(),
            attribute,
            ..Default::default()
        });
    }

    /// Gemm layers (ReLU between) from `x`; the last writes [`OUTPUT`].
    fn dense_chain(&mut self, x: &str, layers: &[Dense], prefix: &str) {
        let mut x = x.to_string();
        for (i, l) in layers.iter().enumerate() {
            let w = self.init(
                &format!("{prefix}{i}.weight"),
                &[l.outputs, l.inputs],
                &l.weights,
            );
            let b = self.init(&format!("{prefix}{i}.bias"), &[l.outputs], &l.bias);
            let last = i + 1 == layers.len();
            let y = if last {
                OUTPUT.to_string()
            } else {
                format!("{prefix}{i}")
            };
            self.node("Gemm", &[&x, &w, &b], &y, vec![int("transB", 1)]);
            x = y;
            if !last {
                let r = format!("{prefix}{i}.relu");
                self.node("Relu", &[&x], &r, vec![]);
                x = r;
            }
        }
    }

    fn finish(mut self) -> GraphProto {
        self.g.name = "coach_policy".into();
        self.g
    }
}

/// A float32 tensor value declaration.
pub fn value_info(name: &str, shape: &[Dim]) -> ValueInfoProto {
    let dim = shape
        .iter()
        .map(|d| tensor_shape_proto::Dimension {
            denotation: String::new(),
            value: Some(match d {
                Dim::Batch => tensor_shape_proto::dimension::Value::DimParam("N".into()),
                Dim::Fixed(n) => tensor_shape_proto::dimension::Value::DimValue(*n as i64),
                Dim::Named(name) => tensor_shape_proto::dimension::Value::DimParam((*name).into()),
            }),
        })
        .collect();
    ValueInfoProto {
        name: name.into(),
        r#type: Some(TypeProto {
            denotation: String::new(),
            value: Some(type_proto::Value::TensorType(type_proto::Tensor {
                elem_type: DataType::Float as i32,
                shape: Some(TensorShapeProto { dim }),
            })),
        }),
        doc_string: String::new(),
    }
}

fn int(name: &str, i: i64) -> AttributeProto {
    AttributeProto {
        name: name.into(),
        r#type: pb::attribute_proto::AttributeType::Int as i32,
        i,
        ..Default::default()
    }
}

fn ints(name: &str, v: &[i64]) -> AttributeProto {
    AttributeProto {
        name: name.into(),
        r#type: pb::attribute_proto::AttributeType::Ints as i32,
        ints: v.to_vec(),
        ..Default::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn rng() -> rand_chacha::ChaCha8Rng {
        rand_chacha::ChaCha8Rng::seed_from_u64(7)
    }

    #[test]
    fn writes_a_decodable_mlp_with_metadata() {
        let layers = random_mlp(&[96, 64, 64, 6], &mut rng());
        let bytes = mlp(&layers, Encoding::Featurized, &[("coach.trained_on", "x")]).unwrap();
        let m = ModelProto::decode(&*bytes).unwrap();
        let g = m.graph.unwrap();
        assert_eq!(g.input[0].name, INPUT);
        assert_eq!(g.output[0].name, OUTPUT);
        assert_eq!(g.initializer.len(), 6);
        assert_eq!(m.metadata_props[0].key, ENCODING_KEY);
        assert_eq!(m.metadata_props[0].value, "featurized");
        assert_eq!(m.metadata_props[1].value, "x");
    }

    #[test]
    fn refuses_mismatched_layers() {
        let mut r = rng();
        let layers = vec![Dense::random(96, 64, &mut r), Dense::random(32, 6, &mut r)];
        let err = mlp(&layers, Encoding::Featurized, &[]).unwrap_err();
        assert!(err.to_string().contains("layer 0"), "{err}");
        let layers = random_mlp(&[96, 5], &mut r);
        let err = mlp(&layers, Encoding::Featurized, &[]).unwrap_err();
        assert!(err.to_string().contains("6 logits"), "{err}");
        let layers = random_mlp(&[96, 6], &mut r);
        assert!(mlp(&layers, Encoding::Lossless, &[]).is_err());
        let err = mlp(&layers, Encoding::Featurized, &[(ENCODING_KEY, "lossless")]).unwrap_err();
        assert!(err.to_string().contains("twice"), "{err}");
    }

    #[test]
    fn random_weights_follow_the_seed() {
        assert_eq!(
            random_mlp(&[4, 6], &mut rng()),
            random_mlp(&[4, 6], &mut rng())
        );
        let c = Conv2d::random(5, 4, 8, 3, &mut rng());
        assert_eq!(c.weights.len(), 8 * 26 * 9);
        assert!(conv(&c, &random_mlp(&[c.flat_len(), 6], &mut rng()), &[]).is_ok());
    }
}
