#!/usr/bin/python3
"""One entry point for the shipped segmenter: render data with the bench, train, export, evaluate.

    /usr/bin/python3 bench/tools/segmenter/train.py --config bench/tools/segmenter/config.json

Steps (each skipped when its output already exists, so a rerun resumes; training resumes after
the last finished stage when the checkpoint's recipe matches the config):
 1. shipyards: bench/tools/gen_shipyard.py --seed S into WORK/scenes/sS (scene seed 1 is the
    shipped scenes/shipyard; it is regenerated too, the generator is byte-deterministic), each with
    a run.yaml copied from base_run;
 2. datasets: `nbv-bench dataset WORK/scenes/sS/run.yaml --views N --style A|B --seed D --out ..`;
 3. training (CPU, `threads` compute threads, torch.manual_seed(seed), seeded batch order and
    augmentation): stages of (input size, epochs, batch, lr) with AdamW and a poly learning rate,
    cross-entropy (eq. 4) on the main head plus aux_weight x the two auxiliary context heads;
    a stage's `grow` entry (model.py arch keys) first switches to a larger net holding the
    trained weights, whose new blocks start as identities (checked), and `new_lr_mult` trains
    those new blocks at that multiple of the stage's lr (their own AdamW parameter group);
    a stage's `fold_bn` folds every BatchNorm into its conv (fold.py) before it trains, and from
    then on the BNs stay in eval mode (no batch statistics, so any batch size); `native_scale`
    [lo, hi] takes crops of the stage's size at the images' own pixel scale (zoom jitter lo..hi)
    instead of downscaled area crops; `aux_weight` in a stage overrides the config's; `warmup`
    ramps the lr up linearly over that many steps; `val_every` logs the validation sets (and
    `fit_check`, the training-image fit) every that many steps; `ema` (needs fold_bn) ends the
    stage with the exponential moving average of its weights (that decay per step);
 4. export to ONNX + sidecars (export.py), evaluation on the test sets (evaluate.py), and
    MODEL_CARD.md beside the model.
"""

import argparse
import json
import os
import platform
import shutil
import subprocess
import sys
import time

import numpy as np
import torch
import torch.nn.functional as F

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import data  # noqa: E402
import evaluate  # noqa: E402
import export  # noqa: E402
import fold  # noqa: E402
from model import BiSeNetSmall, count_params, is_grown  # noqa: E402

ROOT = os.path.abspath(os.path.join(HERE, "..", "..", ".."))


def rooted(p):
    return p if os.path.isabs(p) else os.path.join(ROOT, p)


def log(msg):
    print(time.strftime("%H:%M:%S"), msg, flush=True)


def make_scene(work, base_run, seed):
    out = os.path.join(work, "scenes", "s%d" % seed)
    run = os.path.join(out, "run.yaml")
    if not os.path.isfile(run):
        subprocess.run([sys.executable, os.path.join(ROOT, "bench", "tools", "gen_shipyard.py"),
                        "--seed", str(seed), "--out", out], check=True)
        shutil.copyfile(base_run, run)  # its `scene: scene.yaml` is relative to the run file
    return run


def dataset_dir(work, spec):
    return os.path.join(work, "data", "s%d_%s_v%d_d%d" % (spec["scene_seed"], spec["style"],
                                                          spec["views"], spec["seed"]))


def make_dataset(cfg, spec):
    out = dataset_dir(cfg["work"], spec)
    if os.path.isfile(os.path.join(out, "dataset.json")):
        return out
    run = make_scene(cfg["work"], rooted(cfg["base_run"]), spec["scene_seed"])
    cmd = [rooted(cfg["bench"]), "dataset", run, "--views", str(spec["views"]), "--style",
           spec["style"], "--seed", str(spec["seed"]), "--out", out]
    log(" ".join(cmd))
    t = time.time()
    rc = subprocess.run(cmd, stdout=subprocess.DEVNULL).returncode
    if rc != 0:
        # Accept a crash after the last file was written (seen once at process exit), but only if
        # the folder is complete: dataset.json plus one manifest row per view and camera.
        done = os.path.isfile(os.path.join(out, "dataset.json"))
        if not done or len(data.image_names(out)) != spec["views"] * len(
                data.read_meta(out)["cameras"]):
            raise RuntimeError("%s failed with exit code %d" % (" ".join(cmd), rc))
        log("warning: exit code %d after a complete dataset; kept %s" % (rc, out))
    log("dataset %s in %.0f s" % (out, time.time() - t))
    return out


def poly(lr, step, total):
    return lr * (1.0 - step / max(1, total)) ** 0.9


def _recipe(cfg):
    """What a checkpoint's weights depend on besides its stages."""
    return {k: cfg[k] for k in ("seed", "arch", "classes", "mean", "std", "train", "aux_weight",
                                "weight_decay")}


def arch_at(cfg, n):
    """Architecture after the first n stages: cfg's `arch` updated by each earlier stage's `grow`
    entry (a stage with `grow` switches to the grown net before it trains)."""
    arch = dict(cfg["arch"])
    for st in cfg["stages"][:n]:
        arch.update(st.get("grow", {}))
    return arch


def grow(cfg, model, si):
    """The net of stage si's `grow` entry with model's weights loaded; its new blocks start so that
    it computes what model did (checked on a random input, eval mode)."""
    arch = arch_at(cfg, si + 1)
    # Own seed for the new blocks' initial weights, so a resumed run and a from-scratch run agree.
    torch.manual_seed(cfg["seed"] * 1000 + si)
    grown = BiSeNetSmall(num_classes=len(cfg["classes"]), **arch)
    missing, unexpected = grown.load_state_dict(model.state_dict(), strict=False)
    if unexpected:
        raise RuntimeError("stage %d grow %s: weights %s of the old net have no place in the grown "
                           "one; growth may only add blocks" % (si + 1, st_grow(cfg, si),
                                                                unexpected[:4]))
    model.eval()
    grown.eval()
    with torch.no_grad():
        x = torch.randn(2, 3, 144, 256, generator=torch.Generator().manual_seed(si))
        diff = (grown(x) - model(x)).abs().max().item()
    log("stage %d: grew %s -> %s (%d new tensors, %d -> %d parameters), max output change %.2e" %
        (si + 1, arch_at(cfg, si), arch, len(missing), count_params(model), count_params(grown),
         diff))
    if diff > 1e-4:
        raise RuntimeError("stage %d grow %s changed the output by %g; new blocks must start as "
                           "identities" % (si + 1, st_grow(cfg, si), diff))
    return grown


def frozen_at(cfg, n):
    """Whether the BNs are folded and frozen after the first n stages."""
    return any(st.get("fold_bn") for st in cfg["stages"][:n])


def fit_check(cfg, model, tag):
    """Validation sets, plus the training-image fit (`fit_check`: a training dataset's first
    `limit` images, no augmentation) if the config asks for it; logs and returns the scores."""
    out = {}
    specs = list(cfg.get("val", []))
    if cfg.get("fit_check"):
        specs.append(dict(cfg["fit_check"], name="fit"))
    for spec in specs:
        vrgb, vlab, _, _ = data.load(dataset_dir(cfg["work"], spec), cfg["classes"],
                                     limit=spec.get("limit"))
        sc = evaluate.evaluate(model, vrgb, vlab, cfg["classes"], cfg["mean"], cfg["std"])
        out[spec["name"]] = {k: v for k, v in sc.items() if k != "confusion"}
        log("%s: %s" % (tag, evaluate.format_scores(spec["name"], sc)))
    return out


def save_checkpoint(path, cfg, model, n, optimizer=None, history=(), seconds=0.0, **extra):
    """The checkpoint after the first n stages: weights, optimizer state, recipe and history."""
    torch.save(dict({"state_dict": model.state_dict(),
                     "optimizer": optimizer.state_dict() if optimizer else None,
                     "classes": cfg["classes"], "mean": cfg["mean"], "std": cfg["std"],
                     "arch": arch_at(cfg, n), "recipe": _recipe(cfg), "stages": cfg["stages"][:n],
                     "history": list(history), "train_seconds": seconds}, **extra), path)


def train_mode(model, frozen):
    """Training mode, with the BNs kept in eval mode once they are folded and frozen."""
    model.train()
    if frozen:
        fold.freeze_bn(model)


def init_from_onnx(cfg, ckpt_path, onnx_path, n, seconds):
    """Writes a checkpoint of the first n stages holding the weights of an exported model (folded,
    fold.load_onnx), for when the stage checkpoints behind a shipped model are gone; training
    then resumes after stage n, which must fold the BNs (the exported weights are folded)."""
    if not cfg["stages"][n].get("fold_bn"):
        raise RuntimeError("--init-onnx: stage %d must have fold_bn" % (n + 1))
    torch.manual_seed(cfg["seed"])
    model = BiSeNetSmall(num_classes=len(cfg["classes"]), **arch_at(cfg, n))
    fold.load_onnx(model, onnx_path)
    save_checkpoint(ckpt_path, cfg, model, n, seconds=seconds,
                    from_onnx=export.sha256_of(onnx_path))
    log("wrote %s: stages 1-%d from %s" % (ckpt_path, n, onnx_path))


def st_grow(cfg, si):
    return json.dumps(cfg["stages"][si].get("grow"))


def stage_specs(cfg, si):
    """Training datasets of stage si: the base `train` list plus every `add_train` list of the
    stages up to si (data added later in the recipe keeps the earlier stages reproducible)."""
    specs = list(cfg["train"])
    for st in cfg["stages"][:si + 1]:
        specs += st.get("add_train", [])
    return specs


def load_train(cfg, specs):
    parts = [data.load(dataset_dir(cfg["work"], s), cfg["classes"]) for s in specs]
    rgb = np.concatenate([p[0] for p in parts])
    lab = np.concatenate([p[1] for p in parts])
    log("train images %d from %d dataset(s)" % (len(rgb), len(specs)))
    return rgb, lab


def train(cfg, ckpt_path):
    """Runs cfg's stages; saves a checkpoint after each one and resumes from it when its recipe
    and finished stages match the config (so appending a stage trains only that stage)."""
    torch.manual_seed(cfg["seed"])
    model = BiSeNetSmall(num_classes=len(cfg["classes"]), **cfg["arch"])

    def new_opt(grouped=False):
        # grouped: the blocks added by growth in a second parameter group, so a stage's
        # new_lr_mult can train them faster than the weights they were added to.
        if not grouped:
            return torch.optim.AdamW(model.parameters(), lr=cfg["stages"][0]["lr"],
                                     weight_decay=cfg["weight_decay"])
        named = list(model.named_parameters())
        return torch.optim.AdamW(
            [{"params": [p for n, p in named if not is_grown(n)], "grown": False},
             {"params": [p for n, p in named if is_grown(n)], "grown": True}],
            lr=cfg["stages"][0]["lr"], weight_decay=cfg["weight_decay"])

    def grouped_at(n):
        return any("new_lr_mult" in st for st in cfg["stages"][:n])

    opt = new_opt()
    history, done, before = [], 0, 0.0
    if os.path.isfile(ckpt_path):
        ckpt = torch.load(ckpt_path, map_location="cpu")
        n = len(ckpt.get("stages", []))
        if ckpt.get("recipe") == _recipe(cfg) and ckpt["stages"] == cfg["stages"][:n]:
            if arch_at(cfg, n) != cfg["arch"]:
                model = BiSeNetSmall(num_classes=len(cfg["classes"]), **arch_at(cfg, n))
                opt = new_opt(grouped_at(n))
            model.load_state_dict(ckpt["state_dict"])
            if ckpt.get("optimizer"):
                opt.load_state_dict(ckpt["optimizer"])
            history, done, before = ckpt["history"], n, ckpt["train_seconds"]
            log("resuming after %d finished stage(s) from %s" % (n, ckpt_path))
    t0 = time.time() - before
    loaded_specs, rgb, lab = None, None, None
    for si, st in enumerate(cfg["stages"]):
        if si < done:
            continue
        if st.get("grow"):
            model = grow(cfg, model, si)
            opt = new_opt(grouped_at(si + 1))  # the grown net has new parameters
        if st.get("fold_bn"):
            model.eval()
            x = torch.randn(2, 3, 144, 256, generator=torch.Generator().manual_seed(si))
            with torch.no_grad():
                before_fold = model(x)
                fold.fold_bn(model)
                diff = (model(x) - before_fold).abs().max().item()
            log("stage %d: folded the BNs (max output change %.2e)" % (si + 1, diff))
            if diff > 1e-3:
                raise RuntimeError("stage %d: folding changed the output by %g" % (si + 1, diff))
        if st.get("reset_optimizer") or st.get("fold_bn") or (
                grouped_at(si + 1) and not grouped_at(si)):
            opt = new_opt(grouped_at(si + 1))
        frozen = frozen_at(cfg, si + 1)
        # Optional exponential moving average of the weights (`ema`: decay per step); the stage
        # ends with the averaged weights. Only with frozen BNs, whose buffers then never change.
        if st.get("ema") and not frozen:
            raise RuntimeError("stage %d: ema needs fold_bn (frozen BNs)" % (si + 1))
        params = list(model.parameters())
        ema = [p.detach().clone() for p in params] if st.get("ema") else None

        def swap_ema():
            if ema is not None:
                with torch.no_grad():
                    for p, e in zip(params, ema):
                        tmp = p.detach().clone()
                        p.copy_(e)
                        e.copy_(tmp)
        aux_w = st.get("aux_weight", cfg["aux_weight"])
        mult = st.get("new_lr_mult", 1.0)
        if loaded_specs != stage_specs(cfg, si):
            rgb = lab = None  # free the old arrays before loading the larger set
            loaded_specs = stage_specs(cfg, si)
            rgb, lab = load_train(cfg, loaded_specs)
        batches = data.Batches(rgb, lab, st["batch"], cfg["seed"] * 1000 + si, tuple(st["size"]),
                               cfg["mean"], cfg["std"], crop_area=tuple(st["crop_area"]),
                               workers=cfg.get("workers", 1),
                               colour_strength=st.get("colour_strength", 1.0),
                               blur=tuple(st.get("blur", (0.3, 1.5))),
                               class_colour=st.get("class_colour", 0.0),
                               class_pattern=st.get("class_pattern", 0.0),
                               native=st.get("native_scale"),
                               sky=cfg["classes"].index("Sky") if "Sky" in cfg["classes"]
                               else None)
        # Optional per-class loss weights (e.g. to lift the rare Unknown class).
        weight = torch.tensor(st["class_weight"]) if st.get("class_weight") else None

        def ce(logits, y):
            return F.cross_entropy(logits, y, weight=weight, ignore_index=data.IGNORE)

        total, step, epoch = st["steps"], 0, 0
        while step < total:
            train_mode(model, frozen)
            te, loss_sum, n = time.time(), 0.0, 0
            for x, y in batches:
                # Optional linear warm-up: a fresh Adam's first steps are ~lr on every weight.
                warm = min(1.0, (step + 1) / st["warmup"]) if st.get("warmup") else 1.0
                for group in opt.param_groups:
                    group["lr"] = warm * poly(st["lr"], step, total) * (
                        mult if group.get("grown") else 1.0)
                out, a16, a32 = model(x)
                loss = ce(out, y) + (aux_w * (ce(a16, y) + ce(a32, y)) if aux_w else 0.0)
                opt.zero_grad()
                loss.backward()
                opt.step()
                if ema is not None:
                    with torch.no_grad():
                        torch._foreach_mul_(ema, st["ema"])
                        torch._foreach_add_(ema, [p.detach() for p in params],
                                            alpha=1.0 - st["ema"])
                loss_sum += loss.item()
                n += 1
                step += 1
                if step % 50 == 0:
                    log("  step %d/%d loss %.4f (%.2f s/step)" % (step, total, loss.item(),
                                                                 (time.time() - te) / n))
                if st.get("val_every") and step % st["val_every"] == 0 and step < total:
                    # Informational only (the recipe keeps the stage's last weights).
                    swap_ema()  # the averaged weights are the ones the stage would keep
                    history.append({"stage": si, "step": step,
                                    "val": fit_check(cfg, model, "stage %d step %d%s" % (
                                        si + 1, step, " (ema)" if ema is not None else ""))})
                    swap_ema()
                    train_mode(model, frozen)
                if step >= total:
                    break
            row = {"stage": si, "epoch": epoch, "steps": n, "size": st["size"],
                   "loss": loss_sum / max(1, n), "seconds": time.time() - te}
            history.append(row)
            log("stage %d epoch %d size %s loss %.4f (%d steps, %.0f s, total %.0f s)" %
                (si, epoch, st["size"], row["loss"], n, row["seconds"], time.time() - t0))
            epoch += 1
        if ema is not None:
            swap_ema()
            log("stage %d: kept the moving average of the weights (decay %g)" % (si + 1,
                                                                                 st["ema"]))
        save_checkpoint(ckpt_path, cfg, model, si + 1, opt, history, time.time() - t0)
        # A copy per stage, so a stage that does worse on the validation set can be dropped from
        # the recipe and training resumed from the one before.
        shutil.copyfile(ckpt_path, os.path.join(os.path.dirname(ckpt_path),
                                                "checkpoint_stage%d.pt" % (si + 1)))
        fit_check(cfg, model, "after stage %d" % (si + 1))
        model.train()
    return model.eval(), history, time.time() - t0


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", default=os.path.join(HERE, "config.json"))
    parser.add_argument("--bench", help="nbv-bench binary (default: the config's 'bench')")
    parser.add_argument("--data-only", action="store_true", help="stop after the datasets")
    parser.add_argument("--skip-train", action="store_true",
                        help="use WORK/checkpoint.pt as it is (export and evaluate only)")
    parser.add_argument("--train-only", action="store_true",
                        help="stop after training (no export, no test-set evaluation)")
    parser.add_argument("--no-test", action="store_true",
                        help="evaluate only the validation sets (keeps the test sets unseen)")
    parser.add_argument("--init-onnx", metavar="ONNX",
                        help="with no WORK/checkpoint.pt: start after --init-stages stages from "
                             "this exported model's (folded) weights")
    parser.add_argument("--init-stages", type=int, help="stages the --init-onnx model finished")
    parser.add_argument("--init-minutes", type=float, default=0.0,
                        help="training time of those stages, for the card")
    args = parser.parse_args()
    with open(args.config) as f:
        cfg = json.load(f)
    cfg["work"] = rooted(cfg["work"])
    if args.bench:
        cfg["bench"] = os.path.abspath(args.bench)
    # One compute thread by default: with other jobs on the 2 cores, OpenMP's barriers make two
    # threads several times slower than one; augmentation runs in a worker process instead.
    torch.set_num_threads(cfg.get("threads", 1))
    os.makedirs(cfg["work"], exist_ok=True)

    all_train = stage_specs(cfg, len(cfg["stages"]) - 1)
    for s in all_train:
        make_dataset(cfg, s)
    test_dirs = [make_dataset(cfg, s) for s in cfg["test"]]
    val_dirs = [make_dataset(cfg, s) for s in cfg.get("val", [])]
    if args.data_only:
        return
    train_images = sum(len(data.image_names(dataset_dir(cfg["work"], s))) for s in all_train)

    ckpt_path = os.path.join(cfg["work"], "checkpoint.pt")
    if args.init_onnx and not os.path.isfile(ckpt_path):
        init_from_onnx(cfg, ckpt_path, rooted(args.init_onnx), args.init_stages,
                       args.init_minutes * 60.0)
    if args.skip_train:
        ckpt = torch.load(ckpt_path, map_location="cpu")
        model = BiSeNetSmall(num_classes=len(cfg["classes"]), **ckpt.get("arch", cfg["arch"]))
        model.load_state_dict(ckpt["state_dict"])
        history, seconds = ckpt["history"], ckpt["train_seconds"]
    else:
        model, history, seconds = train(cfg, ckpt_path)
        if args.train_only:
            return
    model.eval()

    out_dir = rooted(cfg["out"])
    onnx_path, digest = export.export(model, out_dir, cfg["stem"], cfg["classes"], cfg["mean"],
                                      cfg["std"])
    results, val_results = {}, {}
    for spec, d in zip(cfg.get("val", []), val_dirs):
        trgb, tlab, names, _ = data.load(d, cfg["classes"])
        s = evaluate.evaluate(model, trgb, tlab, cfg["classes"], cfg["mean"], cfg["std"])
        s["images"] = len(names)
        val_results[spec["name"]] = s
        log(evaluate.format_scores(spec["name"], s))
    for spec, d in zip(cfg["test"] if not args.no_test else [], test_dirs):
        trgb, tlab, names, _ = data.load(d, cfg["classes"])
        s = evaluate.evaluate(model, trgb, tlab, cfg["classes"], cfg["mean"], cfg["std"])
        s["images"] = len(names)
        results[spec["name"]] = s
        log(evaluate.format_scores(spec["name"], s))
    info = {"config": cfg, "train_images": int(train_images),
            "stage_images": [sum(len(data.image_names(dataset_dir(cfg["work"], s)))
                                 for s in stage_specs(cfg, si)) for si in range(len(cfg["stages"]))], "train_seconds": seconds,
            "history": history, "params": count_params(model),
            "arch": arch_at(cfg, len(cfg["stages"])),
            "onnx": os.path.relpath(onnx_path, ROOT),
            "onnx_bytes": os.path.getsize(onnx_path), "sha256": digest, "results": results,
            "val_results": val_results,
            "torch": torch.__version__, "python": platform.python_version()}
    with open(os.path.join(cfg["work"], "results.json"), "w") as f:
        json.dump(info, f, indent=1)
    import model_card
    model_card.write(os.path.join(out_dir, "MODEL_CARD.md"), info, args.config, ROOT)
    log("wrote %s (sha256 %s)" % (onnx_path, digest))


if __name__ == "__main__":
    main()
