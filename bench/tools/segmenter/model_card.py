"""Write MODEL_CARD.md for the shipped segmenter from train.py's results."""

import os


def _row(name, s):
    iou = s["per_class_iou"]
    cells = ["%.3f" % iou[c] if iou[c] is not None else "-" for c in iou]
    return "| %s | %d | %.3f | %.3f | %.3f | %.3f | %s |" % (
        name, s["images"], s["overall_acc"], s["mean_acc"], s["freqw_acc"], s["mean_iou"],
        " | ".join(cells))


def _grow_text(g):
    parts = []
    if any(g.get("res", [])):
        parts.append("residual blocks %s at 1/8, 1/16, 1/32 of the context branch, dilation %s" %
                     (g["res"], g.get("res_dilation", [1, 1, 1])))
    if g.get("refine4"):
        parts.append("a %d-channel 1/4-resolution refinement head" % g["refine4"])
    return "; ".join(parts) or str(g)


def write(path, info, config_path, root):
    cfg = info["config"]
    classes = cfg["classes"]
    train = ", ".join("seed %d (%d views, style %s, dataset seed %d)" %
                      (s["scene_seed"], s["views"], s["style"], s["seed"])
                      for s in cfg["train"] + [a for st in cfg["stages"]
                                               for a in st.get("add_train", [])])
    tests = ", ".join("%s: scene seed %d, %d views, style %s, dataset seed %d" %
                      (s["name"], s["scene_seed"], s["views"], s["style"], s["seed"])
                      for s in cfg["test"])
    def stage(si, st):
        images = info.get("stage_images", [info["train_images"]] * len(cfg["stages"]))[si]
        # A config whose early stages list no images (a fine-tune resumed from an exported model)
        # has no epochs to give for them.
        epochs = ("%.1f epochs of %d images" % (st["steps"] * st["batch"] / float(images), images)
                  if images else "no training images listed")
        text = "%dx%d, %d steps of batch %d (%s), lr %g, crop area %s" % (
            st["size"][0], st["size"][1], st["steps"], st["batch"], epochs, st["lr"],
            st["crop_area"])
        if st.get("add_train"):
            text += ", adds the data of scene seeds %s" % ", ".join(
                str(s["scene_seed"]) for s in st["add_train"])
        if "colour_strength" in st:
            text += ", colour-jitter strength %g" % st["colour_strength"]
        if st.get("class_colour"):
            text += ", per-class recolouring probability %g" % st["class_colour"]
        if st.get("class_pattern"):
            text += ", per-class surface patterns probability %g" % st["class_pattern"]
        if st.get("blur"):
            text += ", blur probability %g up to sigma %g px" % tuple(st["blur"])
        if st.get("class_weight"):
            text += ", class weights %s" % st["class_weight"]
        if st.get("reset_optimizer"):
            text += ", fresh optimizer"
        if st.get("new_lr_mult"):
            text += ", grown blocks at %g x the lr (own parameter group, fresh optimizer)" % (
                st["new_lr_mult"])
        if st.get("fold_bn"):
            text += ", BatchNorm folded first and frozen from here on (no batch statistics)"
        if st.get("native_scale"):
            text += ", crops at the images' own scale (zoom %g-%g) instead of area crops" % tuple(
                st["native_scale"])
        if st.get("warmup"):
            text += ", %d warm-up steps" % st["warmup"]
        if st.get("ema"):
            text += ", ends with the moving average of its weights (decay %g)" % st["ema"]
        if "aux_weight" in st:
            text += ", aux weight %g" % st["aux_weight"]
        if st.get("grow"):
            text += ", first grows the net (%s; new blocks start as identities, fresh optimizer)" % (
                _grow_text(st["grow"]))
        return text

    vals = ", ".join("%s: scene seed %d, %d views, style %s, dataset seed %d" %
                     (s["name"], s["scene_seed"], s["views"], s["style"], s["seed"])
                     for s in cfg.get("val", []))
    stages = "; ".join(stage(si, st) for si, st in enumerate(cfg["stages"]))
    lines = [
        "# shipyard_bisenet — model card",
        "",
        "A small two-branch BiSeNet-style segmenter (detail branch to 1/8; context branch to 1/16",
        "and 1/32 with attention refinement and global context; feature fusion; x8 bilinear",
        "upsampling) trained from scratch on the bench's own renders. Source:",
        "`bench/tools/segmenter/` (model.py, data.py, train.py, export.py, evaluate.py).",
    ] + ([
        "Grown during training (a stage's `grow` entry; the grown net starts out computing",
        "exactly what the smaller one did): %s. Shipped architecture: `%s`." % (
            "; ".join(_grow_text(st["grow"]) + " before stage %d" % (si + 1)
                      for si, st in enumerate(cfg["stages"]) if st.get("grow")),
            info.get("arch", cfg["arch"])),
    ] if any(st.get("grow") for st in cfg["stages"]) else []) + [
        "",
        "## Contract",
        "",
        "- `shipyard_bisenet.onnx`: opset 11, input `input` float 1x3x288x512, RGB,",
        "  `(x/255 - mean)/std` with mean %s, std %s; output `logits` float 1x%dx288x512" %
        (cfg["mean"], cfg["std"], len(classes)),
        "  (channel = class index below; apply softmax for probabilities).",
        "- classes: %s" % ", ".join("%d %s" % (i, c) for i, c in enumerate(classes)),
        "- sha256 `%s`, %d bytes, %d parameters (auxiliary training heads not exported)." %
        (info["sha256"], info["onnx_bytes"], info["params"]),
        "- `shipyard_bisenet.parity.json`: PyTorch logits on a formula input (every 1009th",
        "  value), so another runtime (OpenCV dnn in the onnx plugin) can be checked against it.",
        "",
        "## Data",
        "",
        "- Training: style A renders from `nbv-bench dataset` of shipyards generated by",
        "  `bench/tools/gen_shipyard.py` with %s; %d images in all (M3 rig: front, left, right;" %
        (train, info["train_images"]),
        "  data listed under a stage's `add_train` joins from that stage on).",
        "- Test (generator seed never used in training): %s." % tests,
    ] + ([
        "- Validation (another generator seed never used in training; it chose the stages",
        "  from stage 8 on, see the notes): %s." % vals,
    ] if vals else []) + [
        "- Augmentation: random crop (area fraction as below) + horizontal flip; per-class",
        "  recolouring (gain, brightness, saturation per class, where a stage asks); per-class",
        "  surface patterns (a class's texture smoothed away, then random panels/blocks with",
        "  joints and per-cell tint, stripes, stains or speckle multiplied into its region, and",
        "  soft shadows; where a stage asks); hue rotation,",
        "  channel permutation, saturation, contrast, brightness, per-channel gain, gamma,",
        "  grayscale, inversion, blur, Gaussian noise (data.py).",
        "",
        "## Training",
        "",
        "- Seed %d (torch.manual_seed; batch order and augmentation from seeded generators)," %
        cfg["seed"],
        "  CPU, %d compute thread(s) + %d augmentation worker(s), torch %s. AdamW (weight decay" %
        (cfg.get("threads", 1), cfg.get("workers", 1), info["torch"]),
        "  %g), poly learning rate restarted per stage." % cfg["weight_decay"],
        "- Loss: cross-entropy (eq. 4) + %g x cross-entropy of two auxiliary context heads." %
        cfg["aux_weight"],
        "- Stages, in order: %s." % stages,
        "- Training time: %.1f min on a shared 2-core machine (the time depends on the load)." %
        (info["train_seconds"] / 60.0),
        "",
        "## Metrics (PyTorch, full 288x512 images)",
        "",
        "FreqW Acc is the frequency-weighted IoU (as in the paper's Table 1 headers).",
        "",
        "| set | images | overall acc | mean acc | freqW acc | mean IoU | %s |" %
        " | ".join("IoU %s" % c for c in classes),
        "|---|---|---|---|---|---|%s" % ("---|" * len(classes)),
    ]
    for name, s in info.get("val_results", {}).items():
        lines.append(_row(name + " (validation)", s))
    for name, s in info["results"].items():
        lines.append(_row(name + " (test)", s))
    if not info["results"]:
        lines += ["", "(The test sets were not evaluated for this export.)"]
    lines += [
        "",
        "## Reproduce",
        "",
        "```",
        "cmake -S . -B build -G Ninja && cmake --build build --target nbv-bench",
        "/usr/bin/python3 bench/tools/segmenter/train.py --config %s" %
        os.path.relpath(os.path.abspath(config_path), root),
        "```",
        "",
        "(`--bench PATH` picks another nbv-bench binary.) It generates the shipyards and datasets",
        "under `%s`, trains (resuming after the last finished stage if a matching" % cfg["work"],
        "checkpoint is there), exports here and rewrites",
        "this card. Same seed and library versions give the same weights up to floating-point",
        "differences of the CPU kernels (thread scheduling in PyTorch's reductions).",
        "",
    ]
    if cfg.get("notes"):
        lines += ["## Notes", ""] + ["- " + n for n in cfg["notes"]] + [""]
    with open(path, "w") as f:
        f.write("\n".join(lines))
