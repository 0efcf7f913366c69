"""A small two-branch BiSeNet-style segmenter (Yu et al. 2018, as in the paper's segmentation part).

Detail (spatial) branch: three conv-bn-relu blocks of stride 2, so 1/8 resolution features with a
small receptive field but precise spatial detail. Context (semantic) branch: a light backbone down to 1/16
and 1/32; attention refinement modules (ARM: global pool -> 1x1 conv -> bn -> sigmoid -> reweight)
on both; a global context vector from the 1/32 features added to the deepest ARM output. Feature
fusion module (FFM): concat, conv-bn-relu, then a squeeze-excitation style reweight plus residual.
Head: conv-bn-relu then 1x1 conv to K logits, upsampled x8 bilinear to the input size.

Only ops that OpenCV 4.6's ONNX importer handles are used: Conv, BatchNormalization (folded by
the exporter in eval mode), Relu, Sigmoid, Mul, Add, GlobalAveragePool, Resize (bilinear,
half-pixel, i.e. align_corners=False), Concat (+ the Shape/Slice the exporter adds for Resize
sizes). Broadcast adds of a 1x1 context vector are avoided (the importer is picky about them):
the vector is resized to the feature map first; the sigmoid gates use Mul, which broadcasts.

Growth (arch keys, all off by default so the stage-1..10 network is unchanged): `res` =
[n8, n16, n32] residual blocks (3x3 conv-bn-relu, 3x3 conv-bn, add, relu) after the context
branch's 1/8, 1/16 and 1/32 stages, `res_dilation` = [d8, d16, d32] their dilation; `refine4` =
channels of a 1/4-resolution refinement (the detail branch's 1/4 features concatenated with the
head's upsampled 1/8 features, 1x1 + 3x3 conv-bn-relu, 1x1 conv to K) whose logits, upsampled x4,
are added to the x8-upsampled 1/8 logits. Each new block's last BN gamma and the refinement's
output conv start at zero, so a grown net computes exactly what the net it grew from did (as
post-ReLU features are >= 0, relu(x + 0) = x); train.py checks this at the moment of growth.
"""

import torch
import torch.nn as nn
import torch.nn.functional as F


def conv_bn_relu(cin, cout, k=3, stride=1):
    return nn.Sequential(
        nn.Conv2d(cin, cout, k, stride, k // 2, bias=False),
        nn.BatchNorm2d(cout),
        nn.ReLU(inplace=True),
    )


def resize_to(x, size):
    return F.interpolate(x, size=size, mode="bilinear", align_corners=False)


def down(size, factor):
    """Size after log2(factor) 3x3 stride-2 convs with padding 1 (each one: ceil(n / 2))."""
    h, w = size
    while factor > 1:
        h, w, factor = (h + 1) // 2, (w + 1) // 2, factor // 2
    return (h, w)


class AttentionRefinement(nn.Module):
    def __init__(self, cin, cout):
        super().__init__()
        self.conv = conv_bn_relu(cin, cout, 3)
        self.attn = nn.Sequential(
            nn.Conv2d(cout, cout, 1, bias=False), nn.BatchNorm2d(cout), nn.Sigmoid())

    def forward(self, x):
        x = self.conv(x)
        return x * self.attn(F.adaptive_avg_pool2d(x, 1))


class FeatureFusion(nn.Module):
    def __init__(self, cin, cout):
        super().__init__()
        self.conv = conv_bn_relu(cin, cout, 1)
        self.attn = nn.Sequential(
            nn.Conv2d(cout, cout // 4, 1), nn.ReLU(inplace=True),
            nn.Conv2d(cout // 4, cout, 1), nn.Sigmoid())

    def forward(self, detail, context):
        x = self.conv(torch.cat([detail, context], dim=1))
        return x + x * self.attn(F.adaptive_avg_pool2d(x, 1))


class ResidualBlock(nn.Module):
    """relu(x + bn(conv(relu(bn(conv(x)))))); the last BN's gamma starts at zero, so a freshly
    inserted block passes its (post-ReLU, non-negative) input through unchanged."""

    def __init__(self, c, dilation=1):
        super().__init__()
        self.conv1 = nn.Sequential(
            nn.Conv2d(c, c, 3, 1, dilation, dilation=dilation, bias=False), nn.BatchNorm2d(c),
            nn.ReLU(inplace=True))
        self.conv2 = nn.Conv2d(c, c, 3, 1, dilation, dilation=dilation, bias=False)
        self.bn2 = nn.BatchNorm2d(c)
        nn.init.zeros_(self.bn2.weight)

    def forward(self, x):
        return F.relu(x + self.bn2(self.conv2(self.conv1(x))))


class Refine4(nn.Module):
    """1/4-resolution refinement: fuses 1/4 detail features with the upsampled 1/8 head features
    and predicts logits that are added to the 1/8 prediction (output conv zero at growth)."""

    def __init__(self, c4, c8, mid, num_classes):
        super().__init__()
        self.fuse = conv_bn_relu(c4 + c8, mid, 1)
        self.conv = conv_bn_relu(mid, mid, 3)
        self.out = nn.Conv2d(mid, num_classes, 1)
        nn.init.zeros_(self.out.weight)
        nn.init.zeros_(self.out.bias)

    def forward(self, f4, h8):
        return self.out(self.conv(self.fuse(torch.cat([f4, h8], dim=1))))


class ContextBackbone(nn.Module):
    """Conv stages (plus optional residual blocks at 1/8, 1/16, 1/32); returns the 1/16 and 1/32
    feature maps."""

    def __init__(self, w=(16, 32, 48, 96, 128), res=(0, 0, 0), res_dilation=(1, 1, 1)):
        super().__init__()
        self.s2 = conv_bn_relu(3, w[0], 3, 2)
        self.s4 = nn.Sequential(conv_bn_relu(w[0], w[1], 3, 2))
        self.s8 = nn.Sequential(conv_bn_relu(w[1], w[2], 3, 2), conv_bn_relu(w[2], w[2]))
        self.s16 = nn.Sequential(conv_bn_relu(w[2], w[3], 3, 2), conv_bn_relu(w[3], w[3]))
        self.s32 = nn.Sequential(conv_bn_relu(w[3], w[4], 3, 2), conv_bn_relu(w[4], w[4]))
        # Created only when asked for, so the state dict of the ungrown net keeps its keys.
        for name, n, c, d in zip(("r8", "r16", "r32"), res, w[2:], res_dilation):
            if n:
                setattr(self, name, nn.Sequential(*[ResidualBlock(c, d) for _ in range(n)]))

    def _res(self, name, x):
        return getattr(self, name)(x) if hasattr(self, name) else x

    def forward(self, x):
        x8 = self._res("r8", self.s8(self.s4(self.s2(x))))
        x16 = self._res("r16", self.s16(x8))
        return x16, self._res("r32", self.s32(x16))


class BiSeNetSmall(nn.Module):
    def __init__(self, num_classes=5, detail=(16, 32, 48), ctx=(16, 32, 48, 96, 128), mid=64,
                 aux=True, res=(0, 0, 0), res_dilation=(1, 1, 1), refine4=0):
        super().__init__()
        self.detail = nn.Sequential(
            conv_bn_relu(3, detail[0], 3, 2), conv_bn_relu(detail[0], detail[1], 3, 2),
            conv_bn_relu(detail[1], detail[2], 3, 2))
        self.backbone = ContextBackbone(ctx, tuple(res), tuple(res_dilation))
        self.arm16 = AttentionRefinement(ctx[3], mid)
        self.arm32 = AttentionRefinement(ctx[4], mid)
        self.global_ctx = conv_bn_relu(ctx[4], mid, 1)
        self.refine32 = conv_bn_relu(mid, mid, 3)
        self.refine16 = conv_bn_relu(mid, mid, 3)
        self.ffm = FeatureFusion(detail[2] + mid, mid)
        self.head = nn.Sequential(conv_bn_relu(mid, mid // 2, 3),
                                  nn.Conv2d(mid // 2, num_classes, 1))
        self.refine4 = Refine4(detail[1], mid // 2, refine4, num_classes) if refine4 else None
        # BiSeNet's auxiliary losses on the context path; unused at export.
        self.aux = aux
        self.static_size = None
        if aux:
            self.aux16 = nn.Conv2d(mid, num_classes, 1)  # on c16 and c32 (1/16, 1/32)
            self.aux32 = nn.Conv2d(mid, num_classes, 1)

    def forward(self, x):
        # Sizes as python ints: at export (static_size set) the Resize target H x W are constants
        # (the exporter still takes N and C from a Shape -> Slice -> Concat chain, which OpenCV
        # 4.6 folds, as the parity check shows).
        size = self.static_size or (int(x.shape[2]), int(x.shape[3]))
        h, w = size
        d4 = self.detail[1](self.detail[0](x))
        d = self.detail[2](d4)
        x16, x32 = self.backbone(x)
        g = self.global_ctx(F.adaptive_avg_pool2d(x32, 1))
        # Refine before upsampling: the 3x3 convs run on the small maps.
        c32 = self.refine32(self.arm32(x32) + resize_to(g, down(size, 32)))
        c16 = self.refine16(self.arm16(x16) + resize_to(c32, down(size, 16)))
        h8 = self.head[0](self.ffm(d, resize_to(c16, down(size, 8))))
        out = resize_to(self.head[1](h8), (h, w))
        if self.refine4 is not None:
            # Added at full size (not summed at 1/4 and upsampled once) so that at growth the
            # output equals the ungrown net's x8 upsampling exactly.
            out = out + resize_to(self.refine4(d4, resize_to(h8, down(size, 4))), (h, w))
        if self.training and self.aux:
            return out, resize_to(self.aux16(c16), (h, w)), resize_to(self.aux32(c32), (h, w))
        return out


def is_grown(name):
    """Whether parameter `name` belongs to a block that growth adds (train.py's new_lr_mult)."""
    return name.startswith(("backbone.r8.", "backbone.r16.", "backbone.r32.", "refine4."))


def count_params(model, exported_only=True):
    names = ("aux16", "aux32")
    return sum(p.numel() for n, p in model.named_parameters()
               if not (exported_only and n.split(".")[0] in names))
