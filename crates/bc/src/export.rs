//! The trained network as policy-file layers and ONNX bytes (`policyfile::mlp`, featurized input).

use crate::model::Mlp;
use crate::BcError;

/// The network's layers as `policyfile::Dense` (`outputs × inputs` row-major, `y = W x + b`).
pub fn dense_layers(model: &Mlp) -> Result<Vec<policyfile::Dense>, BcError> {
    model
        .layers()
        .iter()
        .map(|l| {
            let dims = l.weight.dims();
            Ok(policyfile::Dense {
                inputs: dims[1],
                outputs: dims[0],
                weights: l.weight.as_tensor().flatten_all()?.to_vec1::<f32>()?,
                bias: l.bias.as_tensor().to_vec1::<f32>()?,
            })
        })
        .collect()
}

/// The ONNX policy file of `model` (input `obs` `[N, inputs]`, output `logits` `[N, 6]`,
/// `coach.encoding` = `featurized`) with the extra `metadata` pairs.
pub fn onnx(model: &Mlp, metadata: &[(&str, &str)]) -> Result<Vec<u8>, BcError> {
    let layers = dense_layers(model)?;
    Ok(policyfile::mlp(
        &layers,
        policyfile::Encoding::Featurized,
        metadata,
    )?)
}
