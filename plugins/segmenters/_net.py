"""The ``learned`` segmenter's network (imports torch: import this module lazily).

A small fully-convolutional residual network in the spirit of the paper's FCN ResNet
(Long et al. 2015), sized for CPU inference: a stride-8 encoder (three strided 3x3 conv blocks),
two residual blocks at 1/8 (the second dilated for context), and a decoder that upsamples
bilinearly and merges the 1/4 and 1/2 skip connections, then a refinement conv at the input
resolution that sees the input planes again (thin blades, sharp puddle edges) before a 1x1
classifier.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn

#: The architecture's name as stored in weight files.
ARCH = "tinyfcn-v1"


def _cbr(cin: int, cout: int, stride: int = 1, dilation: int = 1) -> nn.Sequential:
    return nn.Sequential(
        nn.Conv2d(cin, cout, 3, stride=stride, padding=dilation, dilation=dilation, bias=False),
        nn.BatchNorm2d(cout),
        nn.ReLU(inplace=True),
    )


class ResBlock(nn.Module):
    """Two 3x3 conv + BN layers with an identity shortcut (He et al. 2016)."""

    def __init__(self, ch: int, dilation: int = 1):
        super().__init__()
        self.conv1 = nn.Conv2d(ch, ch, 3, padding=dilation, dilation=dilation, bias=False)
        self.bn1 = nn.BatchNorm2d(ch)
        self.conv2 = nn.Conv2d(ch, ch, 3, padding=dilation, dilation=dilation, bias=False)
        self.bn2 = nn.BatchNorm2d(ch)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        y = F.relu(self.bn1(self.conv1(x)), inplace=True)
        y = self.bn2(self.conv2(y))
        return F.relu(x + y, inplace=True)


class TinyFCN(nn.Module):
    """in_channels (3 RGB or 4 RGB + depth) -> n_classes logits at the input resolution."""

    def __init__(self, in_channels: int = 4, n_classes: int = 3, width: int = 16):
        super().__init__()
        w = width
        self.in_channels, self.n_classes, self.width = in_channels, n_classes, width
        self.enc1 = _cbr(in_channels, w, stride=2)  # 1/2
        self.enc2 = nn.Sequential(_cbr(w, 2 * w, stride=2), _cbr(2 * w, 2 * w))  # 1/4
        self.enc3 = _cbr(2 * w, 4 * w, stride=2)  # 1/8
        self.res = nn.Sequential(ResBlock(4 * w), ResBlock(4 * w, dilation=2))
        self.dec2 = _cbr(4 * w + 2 * w, 2 * w)  # at 1/4
        self.dec1 = _cbr(2 * w + w, w)  # at 1/2
        self.refine = _cbr(w + in_channels, w // 2)  # at 1/1: sharp edges from the input planes
        self.head = nn.Conv2d(w // 2, n_classes, 1)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        size = x.shape[-2:]
        e1 = self.enc1(x)
        e2 = self.enc2(e1)
        e3 = self.res(self.enc3(e2))
        d2 = self.dec2(torch.cat([F.interpolate(e3, size=e2.shape[-2:], mode="bilinear", align_corners=False), e2], 1))
        d1 = self.dec1(torch.cat([F.interpolate(d2, size=e1.shape[-2:], mode="bilinear", align_corners=False), e1], 1))
        r = self.refine(torch.cat([F.interpolate(d1, size=size, mode="bilinear", align_corners=False), x], 1))
        return self.head(r)


def build(arch: str, **kwargs) -> nn.Module:
    if arch != ARCH:
        raise ValueError(f"unknown architecture {arch!r} (this version knows {ARCH!r})")
    return TinyFCN(**kwargs)


def fuse_bn(model: nn.Module) -> nn.Module:
    """Fold every BatchNorm that follows a conv into that conv (inference only, same outputs)."""
    model.eval()

    def fold(conv: nn.Conv2d, bn: nn.BatchNorm2d) -> nn.Conv2d:
        fused = nn.Conv2d(conv.in_channels, conv.out_channels, conv.kernel_size, conv.stride, conv.padding,
                          conv.dilation, conv.groups, bias=True)
        scale = bn.weight / torch.sqrt(bn.running_var + bn.eps)
        fused.weight.data = conv.weight.data * scale.reshape(-1, 1, 1, 1)
        bias = conv.bias.data if conv.bias is not None else torch.zeros_like(bn.running_mean)
        fused.bias.data = (bias - bn.running_mean) * scale + bn.bias
        return fused

    with torch.no_grad():
        for mod in list(model.modules()):
            if isinstance(mod, nn.Sequential):
                items = list(mod)
                for i in range(len(items) - 1):
                    if isinstance(items[i], nn.Conv2d) and isinstance(items[i + 1], nn.BatchNorm2d):
                        mod[i] = fold(items[i], items[i + 1])
                        mod[i + 1] = nn.Identity()
            if isinstance(mod, ResBlock):
                mod.conv1, mod.bn1 = fold(mod.conv1, mod.bn1), nn.Identity()
                mod.conv2, mod.bn2 = fold(mod.conv2, mod.bn2), nn.Identity()
    return model
