"""Read `nbv-bench dataset` folders (contract: briefs/dataset_format.md) and augment batches.

A dataset folder holds dataset.json, manifest.csv, rgb/<image>.png and labels/<image>.png. Labels
are class ids into the dataset's "classes"; load() maps them onto the model's class list by name,
so a dataset with a different class order still trains the same channels.

Augmentation runs on whole batches in torch, drawn from a torch.Generator, so a seed fixes it:
random scaled crop (or a native-scale crop with mild zoom jitter) and horizontal flip (geometry,
labels follow with nearest sampling), optional per-class recolouring (class_colour) and per-class
surface patterns (class_pattern), then a heavy colour chain for crossing the style gap (brightness,
contrast, saturation, hue rotation, channel permutation, grayscale, inversion, gamma, per-channel
gain, blur, noise).
"""

import csv
import json
import math
import os

import numpy as np
import torch
import torch.nn.functional as F

FORMAT = "nbv-dataset/1"
IGNORE = 255  # label value for pixels outside a crop (never produced by the bench)


def _read_png(path):
    from PIL import Image
    with Image.open(path) as im:
        return np.array(im)


def read_meta(folder):
    path = os.path.join(folder, "dataset.json")
    if not os.path.isfile(path):
        raise FileNotFoundError("%s: no dataset.json; expected a folder written by "
                                "`nbv-bench dataset ... --out DIR`" % folder)
    with open(path) as f:
        meta = json.load(f)
    if meta.get("format") != FORMAT:
        raise ValueError("%s: format %r; expected %r" % (path, meta.get("format"), FORMAT))
    return meta


def image_names(folder):
    path = os.path.join(folder, "manifest.csv")
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows or "image" not in rows[0]:
        raise ValueError("%s: expected a header with an 'image' column and one row per image" %
                         path)
    return [r["image"] for r in rows]


def class_map(dataset_classes, model_classes, where):
    """Lookup table dataset id -> model id (by name)."""
    lut = np.full(256, IGNORE, dtype=np.uint8)
    for i, name in enumerate(dataset_classes):
        if name not in model_classes:
            raise ValueError("%s: class %r is not one of the model's classes %s" %
                             (where, name, model_classes))
        lut[i] = model_classes.index(name)
    return lut


def load(folder, model_classes, limit=None):
    """Returns (rgb uint8 N x H x W x 3, labels uint8 N x H x W, names, meta)."""
    meta = read_meta(folder)
    lut = class_map(meta["classes"], list(model_classes), folder)
    names = image_names(folder)[:limit]
    h, w = int(meta["height"]), int(meta["width"])
    rgb = np.empty((len(names), h, w, 3), dtype=np.uint8)
    lab = np.empty((len(names), h, w), dtype=np.uint8)
    for i, name in enumerate(names):
        img = _read_png(os.path.join(folder, "rgb", name + ".png"))
        if img.ndim != 3 or img.shape[2] < 3 or img.shape[:2] != (h, w):
            raise ValueError("%s/rgb/%s.png: shape %s; expected %dx%dx3" %
                             (folder, name, img.shape, h, w))
        rgb[i] = img[:, :, :3]
        lb = _read_png(os.path.join(folder, "labels", name + ".png"))
        if lb.shape != (h, w):
            raise ValueError("%s/labels/%s.png: shape %s; expected %dx%d, 1 channel" %
                             (folder, name, lb.shape, h, w))
        if lb.max() >= len(meta["classes"]):
            raise ValueError("%s/labels/%s.png: class id %d; dataset has %d classes" %
                             (folder, name, lb.max(), len(meta["classes"])))
        lab[i] = lut[lb]
    return rgb, lab, names, meta


def to_tensor(rgb, lab, mean, std):
    """uint8 NHWC / NHW -> normalised float NCHW and int64 NHW."""
    x = torch.from_numpy(rgb).permute(0, 3, 1, 2).float().div_(255.0)
    x = (x - torch.tensor(mean).view(1, 3, 1, 1)) / torch.tensor(std).view(1, 3, 1, 1)
    return x, torch.from_numpy(lab).long()


def _u(g, n, lo, hi):
    return lo + (hi - lo) * torch.rand(n, generator=g)


def geometric(x, y, out_size, g, scale=(0.25, 1.0), native=None):
    """Random crop of area fraction `scale` (keeps aspect), resized to out_size, and horizontal
    flip. x float N3HW in [0,1], y long NHW. With `native` = (lo, hi), the crop is instead
    out_size / z with the zoom z log-uniform in [lo, hi] (1: image pixels at their own scale, so
    objects keep their test-time size; clipped to the image)."""
    n, _, h, w = x.shape
    xs, ys = [], []
    if native is None:
        s = _u(g, n, scale[0], scale[1]).sqrt()
    else:
        s = torch.exp(-_u(g, n, math.log(native[0]), math.log(native[1])))
    fx, fy = torch.rand(n, generator=g), torch.rand(n, generator=g)
    flip = torch.rand(n, generator=g) < 0.5
    for i in range(n):
        if native is None:
            ch, cw = max(8, int(round(h * s[i].item()))), max(8, int(round(w * s[i].item())))
        else:
            ch = min(h, max(8, int(round(out_size[0] * s[i].item()))))
            cw = min(w, max(8, int(round(out_size[1] * s[i].item()))))
        y0, x0 = int(fy[i].item() * (h - ch)), int(fx[i].item() * (w - cw))
        xi = x[i:i + 1, :, y0:y0 + ch, x0:x0 + cw]
        yi = y[i:i + 1, y0:y0 + ch, x0:x0 + cw]
        xi = F.interpolate(xi, size=out_size, mode="bilinear", align_corners=False,
                           antialias=True)
        yi = F.interpolate(yi[:, None].float(), size=out_size, mode="nearest")[:, 0].long()
        if flip[i]:
            xi, yi = xi.flip(-1), yi.flip(-1)
        xs.append(xi)
        ys.append(yi)
    return torch.cat(xs), torch.cat(ys)


def _gray(x):
    return (0.299 * x[:, 0:1] + 0.587 * x[:, 1:2] + 0.114 * x[:, 2:3])


def _hue_rotate(x, angle):
    """Rotate hue by `angle` (radians, per sample) about the gray axis (a linear map)."""
    c, s = torch.cos(angle), torch.sin(angle)
    k = 1.0 / 3.0
    sq = math.sqrt(1.0 / 3.0)
    # Rodrigues rotation about (1,1,1)/sqrt(3).
    m = torch.zeros(x.shape[0], 3, 3)
    for i in range(3):
        for j in range(3):
            base = c * (1.0 if i == j else 0.0) + (1 - c) * k
            if i != j:
                sign = 1.0 if (j - i) % 3 == 2 else -1.0
                base = base + sign * sq * s
            m[:, i, j] = base
    return torch.einsum("nij,njhw->nihw", m, x)


def _blur(x, sigma):
    # Radius 2 up to sigma 1.5 (the original kernel, so older recipes replay exactly).
    r = 2 if sigma <= 1.5 else int(math.ceil(2.0 * sigma))
    t = torch.arange(-r, r + 1, dtype=torch.float32)
    k = torch.exp(-0.5 * (t / sigma) ** 2)
    k = k / k.sum()
    c = x.shape[1]
    x = F.conv2d(F.pad(x, (r, r, 0, 0), mode="replicate"), k.view(1, 1, 1, -1).repeat(c, 1, 1, 1),
                 groups=c)
    return F.conv2d(F.pad(x, (0, 0, r, r), mode="replicate"),
                    k.view(1, 1, -1, 1).repeat(c, 1, 1, 1), groups=c)


def colour(x, g, strength=1.0, blur=(0.3, 1.5)):
    """Heavy photometric jitter on x float N3HW in [0,1]; per sample, seeded by g. blur:
    (probability, largest sigma in px); a strong blur hides the joint pattern of tiles, blocks
    and panels, which differs between the styles, so the net leans on shape and layout."""
    n = x.shape[0]
    out = []
    for i in range(n):
        xi = x[i:i + 1]
        r = torch.rand(12, generator=g)
        if r[0] < 0.8 * strength:  # hue rotation, any angle
            xi = _hue_rotate(xi, (2 * math.pi * torch.rand(1, generator=g)))
        if r[1] < 0.5 * strength:  # channel permutation
            xi = xi[:, torch.randperm(3, generator=g)]
        if r[2] < 0.8:  # saturation
            gr = _gray(xi)
            xi = gr + (xi - gr) * _u(g, 1, 0.0, 2.0).item()
        if r[3] < 0.8:  # contrast
            m = xi.mean()
            xi = m + (xi - m) * _u(g, 1, 0.5, 1.6).item()
        if r[4] < 0.8:  # brightness
            xi = xi * _u(g, 1, 0.5, 1.5).item()
        if r[5] < 0.5:  # per-channel gain (white balance)
            xi = xi * _u(g, 3, 0.75, 1.25).view(1, 3, 1, 1)
        xi = xi.clamp(0, 1)
        if r[6] < 0.5:  # gamma
            xi = xi.clamp_min(1e-4) ** _u(g, 1, 0.6, 1.6).item()
        if r[7] < 0.15 * strength:  # grayscale
            xi = _gray(xi).repeat(1, 3, 1, 1)
        if r[8] < 0.1 * strength:  # inversion
            xi = 1.0 - xi
        if r[9] < blur[0]:  # blur
            xi = _blur(xi, _u(g, 1, 0.4, blur[1]).item())
        if r[10] < 0.5:  # noise
            sigma = _u(g, 1, 0.0, 0.06).item()
            xi = xi + sigma * torch.randn(xi.shape, generator=g)
        out.append(xi.clamp(0, 1))
    return torch.cat(out)


def class_colour(x, y, g, prob, k=8):
    """With probability `prob` per sample, recolours each class on its own (per-channel gain,
    brightness, saturation, drawn per class id < k): style B gives every class another palette,
    so the net must not learn which colour goes with which class. x float N3HW in [0,1]."""
    out = []
    for i in range(x.shape[0]):
        xi = x[i:i + 1]
        if torch.rand(1, generator=g).item() < prob:
            yi = y[i:i + 1].clamp(max=k - 1)  # IGNORE shares the last, unused slot
            gain = _u(g, 3 * k, 0.6, 1.5).view(k, 3) * _u(g, k, 0.7, 1.3).view(k, 1)
            sat = _u(g, k, 0.3, 1.6)
            gr = _gray(xi)
            xi = gr + (xi - gr) * sat[yi][:, None]
            xi = (xi * gain[yi].permute(0, 3, 1, 2)).clamp(0, 1)
        out.append(xi)
    return torch.cat(out)


def _smoothstep(e0, e1, t):
    t = ((t - e0) / (e1 - e0)).clamp(0, 1)
    return t * t * (3 - 2 * t)


def _lowres_noise(h, w, g, cells):
    """Smooth noise in [0, 1]: a random grid of about `cells` cells across, upsampled bicubically
    (the stand-in for the renderer's value/gradient noise at a random scale)."""
    gh = max(2, int(round(cells * h / w)))
    gw = max(2, int(round(cells)))
    n = torch.rand(1, 1, gh + 1, gw + 1, generator=g)
    n = F.interpolate(n, size=(h, w), mode="bicubic", align_corners=True)
    lo, hi = n.amin(), n.amax()
    return (n - lo) / (hi - lo).clamp_min(1e-6)


def _pattern(h, w, g):
    """One random multiplicative pattern 1xHxW around 1: panels/blocks/tiles with joints and
    per-cell tint (any size, stacked or bonded, slightly rotated), stripes, blotches (stains,
    streaks) or speckle. Style B swaps A's small masonry blocks, small tiles and value noise for
    large stacked panels, large slabs and gradient noise; drawing the pattern at random says
    that none of these belongs to a class."""
    kind = int(torch.randint(0, 4, (1,), generator=g).item())
    yy = torch.arange(h, dtype=torch.float32).view(h, 1).expand(h, w)
    xx = torch.arange(w, dtype=torch.float32).view(1, w).expand(h, w)
    theta = _u(g, 1, -0.35, 0.35).item() if torch.rand(1, generator=g).item() < 0.5 else 0.0
    c, s = math.cos(theta), math.sin(theta)
    u, v = xx * c + yy * s, -xx * s + yy * c
    if kind == 0:  # panels / blocks / tiles
        cw = math.exp(_u(g, 1, math.log(8.0), math.log(200.0)).item())
        chh = cw * math.exp(_u(g, 1, math.log(0.25), math.log(1.5)).item())
        vr = (v + _u(g, 1, 0, chh).item()) / chh
        row = torch.floor(vr)
        ur = (u + _u(g, 1, 0, cw).item()) / cw
        if torch.rand(1, generator=g).item() < 0.5:  # running bond
            ur = ur + 0.5 * torch.remainder(row, 2)
        col = torch.floor(ur)
        fu, fv = ur - col, vr - row
        dist = torch.minimum(torch.minimum(fu, 1 - fu) * cw, torch.minimum(fv, 1 - fv) * chh)
        joint = torch.where(dist < _u(g, 1, 0.5, 3.0).item(), _u(g, 1, 0.4, 0.95).item(), 1.0)
        table = torch.rand(997, generator=g)
        cell = torch.remainder(row * 31 + col * 17, 997).long()
        tint = 1.0 + _u(g, 1, 0.0, 0.3).item() * (2 * table[cell] - 1)
        p = joint * tint
    elif kind == 1:  # stripes (seams, formwork, corrugation)
        period = math.exp(_u(g, 1, math.log(3.0), math.log(120.0)).item())
        phi = _u(g, 1, 0, math.pi).item()
        t = (xx * math.cos(phi) + yy * math.sin(phi)) * (2 * math.pi / period)
        wave = torch.sin(t)
        if torch.rand(1, generator=g).item() < 0.5:
            wave = torch.sign(wave)
        p = 1.0 + _u(g, 1, 0.05, 0.35).item() * wave
    elif kind == 2:  # blotches and streaks (dirt, rust, water stains)
        cells = math.exp(_u(g, 1, math.log(2.0), math.log(40.0)).item())
        n = _lowres_noise(h, w, g, cells)[0, 0]
        if torch.rand(1, generator=g).item() < 0.5:  # stretched vertically like runs of water
            n = F.interpolate(_lowres_noise(h, max(2, w // 8), g, cells / 2), size=(h, w),
                              mode="bilinear", align_corners=False)[0, 0]
        lo = _u(g, 1, 0.3, 0.7).item()
        stain = _smoothstep(lo, min(1.0, lo + _u(g, 1, 0.05, 0.4).item()), n)
        p = 1.0 - _u(g, 1, 0.2, 0.6).item() * stain
    else:  # speckle / mottle
        cells = math.exp(_u(g, 1, math.log(w / 8.0), math.log(w / 1.5)).item())
        n = _lowres_noise(h, w, g, cells)[0, 0]
        p = 1.0 + _u(g, 1, 0.05, 0.3).item() * (2 * n - 1)
    return p.view(1, h, w)


def _masked_smooth(x, m, factor):
    """Average of x over the mask m in blocks of `factor` px, upsampled: wipes out a class's own
    fine texture (its style cue) while keeping its mean colour and shading."""
    h, w = x.shape[-2:]
    num = F.avg_pool2d(x * m, factor, ceil_mode=True)
    den = F.avg_pool2d(m, factor, ceil_mode=True)
    sm = F.interpolate(num / den.clamp_min(1e-6), size=(h, w), mode="bilinear",
                       align_corners=False)
    return torch.where(F.interpolate(den, size=(h, w), mode="nearest") > 0, sm, x)


def class_pattern(x, y, g, prob, per_class=0.6, shadow=0.3, sky=None, k=8):
    """With probability `prob` per sample, gives each class present (each with probability
    `per_class`, the sky excepted) a new surface: optionally its texture smoothed away, then one or two random
    patterns (_pattern) multiplied into its region; with probability `shadow`, a random soft
    shadow over everything but the sky (style B's lower sun casts longer shadows). x float N3HW
    in [0,1], y long NHW; ids >= k (IGNORE) are left alone."""
    out = []
    h, w = x.shape[-2:]
    for i in range(x.shape[0]):
        xi = x[i:i + 1]
        if torch.rand(1, generator=g).item() < prob:
            yi = y[i]
            for cid in range(k):
                r = torch.rand(4, generator=g)  # drawn for every id, so classes stay in sync
                m = (yi == cid).float().view(1, 1, h, w)
                # The sky is left plain: both styles render it as a smooth gradient.
                if cid == sky or r[0] >= per_class or m.sum().item() < 16:
                    continue
                if r[1] < 0.5:
                    f = int(torch.randint(4, 17, (1,), generator=g).item())
                    xi = xi + m * (_masked_smooth(xi, m, f) - xi) * _u(g, 1, 0.5, 1.0).item()
                p = _pattern(h, w, g)
                if r[2] < 0.4:
                    p = p * _pattern(h, w, g)
                xi = xi * (1 + m * (p.view(1, 1, h, w) - 1))
            if torch.rand(1, generator=g).item() < shadow:
                cells = math.exp(_u(g, 1, math.log(1.5), math.log(8.0)).item())
                n = _lowres_noise(h, w, g, cells)
                sh = _smoothstep(0.5, 0.5 + _u(g, 1, 0.02, 0.2).item(), n)
                keep = (yi != sky).float().view(1, 1, h, w) if sky is not None else 1.0
                xi = xi * (1 - keep * sh * _u(g, 1, 0.2, 0.6).item())
            xi = xi.clamp(0, 1)
        out.append(xi)
    return torch.cat(out)


def normalise(x, mean, std):
    return (x - torch.tensor(mean).view(1, 3, 1, 1)) / torch.tensor(std).view(1, 3, 1, 1)


def _batch_seed(seed, epoch, index):
    return (seed * 1000003 + epoch * 10007 + index) % (2 ** 63)


class _EpochBatches(torch.utils.data.Dataset):
    """Batch `index` of one epoch; its augmentation has its own generator, so results do not
    depend on how many worker processes build the batches or in which order."""

    def __init__(self, owner, order, epoch):
        self.o, self.order, self.epoch = owner, order, epoch

    def __len__(self):
        return len(self.o)

    def __getitem__(self, b):
        o = self.o
        idx = np.sort(self.order[b * o.batch:(b + 1) * o.batch])
        x = torch.from_numpy(o.rgb[idx]).permute(0, 3, 1, 2).float().div_(255.0)
        y = torch.from_numpy(o.lab[idx]).long()
        if o.augment:
            g = torch.Generator().manual_seed(_batch_seed(o.seed, self.epoch, b))
            x, y = geometric(x, y, o.out_size, g, o.crop_area, o.native)
            if o.class_colour > 0:
                x = class_colour(x, y, g, o.class_colour)
            if o.class_pattern > 0:
                x = class_pattern(x, y, g, o.class_pattern, sky=o.sky)
            x = colour(x, g, o.colour_strength, o.blur)
        elif tuple(x.shape[2:]) != tuple(o.out_size):
            x = F.interpolate(x, size=o.out_size, mode="bilinear", align_corners=False,
                              antialias=True)
            y = F.interpolate(y[:, None].float(), size=o.out_size, mode="nearest")[:, 0].long()
        return normalise(x, o.mean, o.std), y


class Batches:
    """Epochs of augmented batches, fully determined by `seed` (order and augmentation), built
    in `workers` background processes (0: in the caller) so augmentation overlaps training."""

    def __init__(self, rgb, lab, batch, seed, out_size, mean, std, augment=True,
                 crop_area=(0.25, 1.0), workers=1, colour_strength=1.0, blur=(0.3, 1.5),
                 class_colour=0.0, class_pattern=0.0, sky=None, native=None):
        self.native = tuple(native) if native else None
        self.class_colour, self.class_pattern, self.sky = class_colour, class_pattern, sky
        self.rgb, self.lab, self.colour_strength, self.blur = rgb, lab, colour_strength, blur
        self.batch, self.out_size, self.mean, self.std = batch, out_size, mean, std
        self.augment, self.crop_area, self.seed, self.workers = augment, crop_area, seed, workers
        self.epoch = 0

    def __len__(self):
        return len(self.rgb) // self.batch

    def __iter__(self):
        g = torch.Generator().manual_seed(_batch_seed(self.seed, self.epoch, 999999))
        order = torch.randperm(len(self.rgb), generator=g).numpy()
        ds = _EpochBatches(self, order, self.epoch)
        self.epoch += 1
        loader = torch.utils.data.DataLoader(ds, batch_size=None, shuffle=False,
                                             num_workers=self.workers,
                                             prefetch_factor=4 if self.workers else 2)
        for x, y in loader:
            yield x, y
