"""BatchNorm folding for fine-tuning without batch statistics, and loading an exported ONNX back.

fold_bn(model) moves every BatchNorm's eval-mode affine map into the convolution before it: the
conv weight is scaled by gamma / sqrt(var + eps), and the BN keeps only a bias (gamma = 1,
running_mean = 0, running_var = 1 - eps, beta = the folded bias), so eval-mode BN is exactly "+ bias"
and the network computes what it did before; by default each channel's weights are then brought
back to He-initialisation size with the factor kept as the BN's gamma (a per-channel scale).
Trained afterwards with the BNs in eval mode (freeze_bn), the net has no batch statistics at all,
so the batch size no longer matters and the exporter folds the BNs again as before.

load_onnx(model, path) fills a BiSeNetSmall of the exported architecture from the ONNX file's
folded weights (matched by the module names the exporter writes into the node names), in the
same folded form. It is how a fine-tuning stage starts from a shipped model whose checkpoints are
gone; the auxiliary heads (not exported) keep their initial weights.
"""

import torch
import torch.nn as nn


def conv_bn_pairs(model):
    """(conv name, conv, bn or None) for every Conv2d: the BN that follows it directly (the next
    entry of its Sequential, or ResidualBlock's bn2 after conv2)."""
    mods = dict(model.named_modules())
    out = []
    for name, m in mods.items():
        if not isinstance(m, nn.Conv2d):
            continue
        parent, _, leaf = name.rpartition(".")
        bn = None
        if leaf.isdigit():
            nxt = mods.get((parent + "." if parent else "") + str(int(leaf) + 1))
            bn = nxt if isinstance(nxt, nn.BatchNorm2d) else None
        elif leaf == "conv2":
            nxt = mods.get(parent + ".bn2")
            bn = nxt if isinstance(nxt, nn.BatchNorm2d) else None
        out.append((name, m, bn))
    nbn = sum(isinstance(m, nn.BatchNorm2d) for m in mods.values())
    if sum(b is not None for _, _, b in out) != nbn:
        raise RuntimeError("fold: not every BatchNorm follows a convolution")
    return out


def _set_bias_only(bn, bias):
    bn.weight.data.fill_(1.0)
    bn.bias.data.copy_(bias)
    bn.running_mean.data.zero_()
    bn.running_var.data.fill_(1.0 - bn.eps)


@torch.no_grad()
def fold_bn(model, normalise=True):
    """In place; returns model. Conv(bias=False)+BN -> conv weight scaled, BN = + bias. With
    `normalise`, each output channel's folded weights are then rescaled to the RMS of He
    initialisation, sqrt(2 / fan_in), and the factor goes into the BN's gamma (eval-mode BN =
    gamma * x + beta, still exact). Without it, Adam's fixed-size steps would swamp the channels
    whose folded weights are tiny (the grown residual blocks' second convs: RMS ~1e-4)."""
    for _, conv, bn in conv_bn_pairs(model):
        if bn is None:
            continue
        scale = bn.weight / torch.sqrt(bn.running_var + bn.eps)
        bias = bn.bias - bn.running_mean * scale
        if conv.bias is not None:
            bias = bias + conv.bias * scale
            conv.bias.data.zero_()
        conv.weight.data.mul_(scale.view(-1, 1, 1, 1))
        _set_bias_only(bn, bias)
        if normalise:
            w = conv.weight.data
            rms = w.flatten(1).pow(2).mean(1).sqrt()
            gain = torch.where(rms > 0, rms / (2.0 / w[0].numel()) ** 0.5, torch.ones_like(rms))
            w.div_(gain.view(-1, 1, 1, 1))
            bn.weight.data.copy_(gain)
    return model


def freeze_bn(model):
    """BatchNorms to eval mode (no batch statistics, running ones not updated); call after
    model.train()."""
    for m in model.modules():
        if isinstance(m, nn.BatchNorm2d):
            m.eval()
    return model


def _module_name(node_name):
    """Module path from an exporter node name: /backbone/s8/s8.0/s8.0.0/Conv -> backbone.s8.0.0
    (each scope repeats its parent's last part as a prefix)."""
    parts = node_name.strip("/").split("/")[:-1]
    out, prev = [], None
    for p in parts:
        out.append(p[len(prev) + 1:] if prev is not None and p.startswith(prev + ".") else p)
        prev = p
    return ".".join(out)


@torch.no_grad()
def load_onnx(model, path):
    """Copies the folded conv weights of the ONNX file at `path` into model (see module doc).
    Every exported conv must find its module and shape; returns the names loaded."""
    import onnx
    from onnx import numpy_helper
    g = onnx.load(path).graph
    init = {t.name: torch.from_numpy(numpy_helper.to_array(t).copy()) for t in g.initializer}
    pairs = {name: (conv, bn) for name, conv, bn in conv_bn_pairs(model)}
    loaded = []
    for node in g.node:
        if node.op_type != "Conv":
            continue
        name = _module_name(node.name)
        if name not in pairs:
            raise RuntimeError("load_onnx: conv node %r has no module %r" % (node.name, name))
        conv, bn = pairs[name]
        w = init[node.input[1]]
        b = init[node.input[2]] if len(node.input) > 2 else torch.zeros(w.shape[0])
        if tuple(w.shape) != tuple(conv.weight.shape):
            raise RuntimeError("load_onnx: %s weight %s vs %s" % (name, tuple(w.shape),
                                                                   tuple(conv.weight.shape)))
        conv.weight.data.copy_(w)
        if bn is not None:
            _set_bias_only(bn, b)
        else:
            conv.bias.data.copy_(b)
        loaded.append(name)
    exported = [n for n in pairs if not n.startswith(("aux16", "aux32"))]
    missing = sorted(set(exported) - set(loaded))
    if missing:
        raise RuntimeError("load_onnx: modules without an exported conv: %s" % missing)
    return loaded
