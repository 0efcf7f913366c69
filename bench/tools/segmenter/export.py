"""Export a trained BiSeNetSmall to the shipped-model contract (briefs/dataset_format.md).

Writes <stem>.onnx (opset 11, static 1x3xHxW input "input", output "logits", BN folded into the
convs by the exporter in eval mode), <stem>.json (classes, input shape, mean/std, channel order,
sha256 of the .onnx) and <stem>.parity.json (a formula input and every 1009th logit from PyTorch,
so a C++ test can check OpenCV dnn against PyTorch without python).
"""

import argparse
import hashlib
import json
import os

import numpy as np
import torch

from model import BiSeNetSmall

PARITY_FORMULA = "x[c][y][x] = ((7*x + 13*y + 29*c) % 256) / 127.5 - 1"
PARITY_STRIDE = 1009


def parity_input(height, width):
    c = np.arange(3).reshape(3, 1, 1)
    y = np.arange(height).reshape(1, height, 1)
    x = np.arange(width).reshape(1, 1, width)
    v = ((7 * x + 13 * y + 29 * c) % 256).astype(np.float32) / np.float32(127.5) - np.float32(1)
    return torch.from_numpy(v[None].astype(np.float32))


def sha256_of(path):
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def export(model, out_dir, stem, classes, mean, std, height=288, width=512):
    import onnx
    model = model.eval()
    model.static_size = (height, width)
    os.makedirs(out_dir, exist_ok=True)
    onnx_path = os.path.join(out_dir, stem + ".onnx")
    dummy = torch.zeros(1, 3, height, width)
    with torch.no_grad():
        torch.onnx.export(model, dummy, onnx_path, opset_version=11, input_names=["input"],
                          output_names=["logits"], do_constant_folding=True,
                          training=torch.onnx.TrainingMode.EVAL)
    onnx.checker.check_model(onnx.load(onnx_path))
    digest = sha256_of(onnx_path)
    sidecar = {"classes": list(classes), "input": [1, 3, height, width],
               "mean": [float(v) for v in mean], "std": [float(v) for v in std],
               "channel_order": "RGB", "sha256": digest}
    with open(os.path.join(out_dir, stem + ".json"), "w") as f:
        json.dump(sidecar, f, indent=1)
        f.write("\n")
    with torch.no_grad():
        logits = model(parity_input(height, width)).numpy().reshape(-1)
    parity = {"input_formula": PARITY_FORMULA, "stride": PARITY_STRIDE,
              "logits": [round(float(v), 6) for v in logits[0::PARITY_STRIDE]]}
    with open(os.path.join(out_dir, stem + ".parity.json"), "w") as f:
        json.dump(parity, f)
        f.write("\n")
    model.static_size = None
    return onnx_path, digest


def main():
    parser = argparse.ArgumentParser(description="export a checkpoint to ONNX + sidecars")
    parser.add_argument("checkpoint")
    parser.add_argument("--out", default="plugins/segmenters/onnx/models")
    parser.add_argument("--stem", default="shipyard_bisenet")
    args = parser.parse_args()
    ckpt = torch.load(args.checkpoint, map_location="cpu")
    model = BiSeNetSmall(num_classes=len(ckpt["classes"]), **ckpt.get("arch", {}))
    model.load_state_dict(ckpt["state_dict"])
    path, digest = export(model, args.out, args.stem, ckpt["classes"], ckpt["mean"], ckpt["std"])
    print(path, digest)


if __name__ == "__main__":
    main()
