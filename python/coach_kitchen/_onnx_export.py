"""The ONNX file of coach's ``onnx:`` contract (docs/policies.md), written in one place for every
trainer's policy (``sb3.export_onnx`` and ``rllib.export_onnx`` differ only in how they get logits)."""


def write_logits(logits_of, module, obs_shape, path, encoding, name):
    """Writes ``logits_of(module, obs)`` as an ONNX file: input ``obs`` ``[N, *obs_shape]`` float32
    with a dynamic batch axis, output ``logits`` ``[N, 6]``, opset 13, metadata ``coach.encoding``;
    the weights are named ``<name>.<module's own name>``, as each trainer's files always were.
    Returns ``path``."""
    import onnx
    import torch as th

    class Logits(th.nn.Module):
        def __init__(self, module):
            super().__init__()
            setattr(self, name, module)

        def forward(self, obs):
            return logits_of(getattr(self, name), obs)

    module = module.to("cpu").eval()
    with th.no_grad():
        th.onnx.export(
            Logits(module), th.zeros((1,) + tuple(obs_shape)), str(path),
            input_names=["obs"], output_names=["logits"],
            dynamic_axes={"obs": {0: "N"}, "logits": {0: "N"}}, opset_version=13, dynamo=False,
        )
    m = onnx.load(str(path))
    m.metadata_props.add(key="coach.encoding", value=encoding)
    onnx.save(m, str(path))
    return path
