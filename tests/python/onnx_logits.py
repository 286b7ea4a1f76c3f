"""Runs an ONNX policy in onnxruntime: the independent check of coach's policy files.

Usage: onnx_logits.py MODEL.onnx INPUTS.json
INPUTS.json: {"shape": [N, ...], "data": [N * prod(...) floats, row-major]}
Prints one JSON object: {"input": name, "input_shape": [...declared, null for symbolic],
"output_shape": [...], "metadata": {key: value}, "logits": [[6 floats] * N]}.
"""

import json
import sys

import numpy as np
import onnxruntime as ort


def declared(shape):
    return [d if isinstance(d, int) else None for d in shape]


def main():
    if len(sys.argv) != 3:
        sys.exit("usage: onnx_logits.py MODEL.onnx INPUTS.json")
    model, inputs = sys.argv[1], sys.argv[2]
    with open(inputs) as f:
        spec = json.load(f)
    x = np.asarray(spec["data"], dtype=np.float32).reshape(spec["shape"])
    sess = ort.InferenceSession(model, providers=["CPUExecutionProvider"])
    ins, outs = sess.get_inputs(), sess.get_outputs()
    if len(ins) != 1 or len(outs) != 1:
        sys.exit(f"{model}: expected one input and one output, got {len(ins)} and {len(outs)}")
    (y,) = sess.run([outs[0].name], {ins[0].name: x})
    print(
        json.dumps(
            {
                "input": ins[0].name,
                "input_shape": declared(ins[0].shape),
                "output": outs[0].name,
                "output_shape": declared(outs[0].shape),
                "metadata": dict(sess.get_modelmeta().custom_metadata_map),
                "logits": [[float(v) for v in row] for row in y],
            }
        )
    )


if __name__ == "__main__":
    main()
