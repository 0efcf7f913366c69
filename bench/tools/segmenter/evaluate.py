"""Segmentation metrics the paper reports (Table 1) plus eq. 19 per class, from a confusion matrix.

conf[g, p] counts pixels of ground-truth class g predicted as p. Definitions (those of the
common `runningScore` code the paper's table headers come from):
  overall acc = trace / total;  per-class acc = conf[i,i] / row_i;  mean acc = mean over classes
  present; IoU_i = conf[i,i] / (row_i + col_i - conf[i,i]); mean IoU over classes present;
  "FreqW Acc" = sum_i (row_i / total) * IoU_i (frequency-weighted IoU); mean IoU over classes
  with row_i + col_i > 0 (a class predicted but absent counts with IoU 0), as in
  bench/metrics/segmentation_metrics.h, so the C++ segeval gives the same figures.
"""

import argparse
import json

import numpy as np
import torch

import data
from model import BiSeNetSmall


def confusion(pred, gt, k):
    keep = gt < k
    return np.bincount(gt[keep].astype(np.int64) * k + pred[keep], minlength=k * k).reshape(k, k)


def scores(conf, classes):
    conf = conf.astype(np.float64)
    total = conf.sum()
    row, col, diag = conf.sum(1), conf.sum(0), np.diag(conf)
    present = row > 0
    acc = np.where(present, diag / np.maximum(row, 1), np.nan)
    union = row + col - diag
    iou = np.where(union > 0, diag / np.maximum(union, 1), np.nan)
    return {
        "overall_acc": float(diag.sum() / total),
        "mean_acc": float(np.nanmean(acc[present])),
        "freqw_acc": float(np.nansum((row / total)[present] * iou[present])),
        "mean_iou": float(np.nanmean(iou)),
        "per_class_iou": {c: (None if np.isnan(v) else float(v)) for c, v in zip(classes, iou)},
        "per_class_acc": {c: (None if np.isnan(v) else float(v)) for c, v in zip(classes, acc)},
        "pixels": int(total),
        "confusion": conf.astype(np.int64).tolist(),
    }


@torch.no_grad()
def evaluate(model, rgb, lab, classes, mean, std, batch=8):
    model.eval()
    k = len(classes)
    conf = np.zeros((k, k), dtype=np.int64)
    for i in range(0, len(rgb), batch):
        x, y = data.to_tensor(rgb[i:i + batch], lab[i:i + batch], mean, std)
        pred = model(x).argmax(1).numpy()
        conf += confusion(pred.ravel(), y.numpy().ravel(), k)
    return scores(conf, classes)


def format_scores(name, s):
    lines = ["%s: overall %.4f  mean acc %.4f  freqW %.4f  mIoU %.4f  (%d px)" %
             (name, s["overall_acc"], s["mean_acc"], s["freqw_acc"], s["mean_iou"], s["pixels"])]
    lines.append("  IoU " + "  ".join("%s %.4f" % (c, v if v is not None else float("nan"))
                                      for c, v in s["per_class_iou"].items()))
    return "\n".join(lines)


def main():
    parser = argparse.ArgumentParser(description="evaluate a checkpoint on dataset folders")
    parser.add_argument("checkpoint")
    parser.add_argument("datasets", nargs="+")
    args = parser.parse_args()
    torch.set_num_threads(2)
    ckpt = torch.load(args.checkpoint, map_location="cpu")
    model = BiSeNetSmall(num_classes=len(ckpt["classes"]), **ckpt.get("arch", {}))
    model.load_state_dict(ckpt["state_dict"])
    for d in args.datasets:
        rgb, lab, _, _ = data.load(d, ckpt["classes"])
        s = evaluate(model, rgb, lab, ckpt["classes"], ckpt["mean"], ckpt["std"])
        print(format_scores(d, s))
        print(json.dumps({k: v for k, v in s.items() if k != "confusion"}))


if __name__ == "__main__":
    main()
