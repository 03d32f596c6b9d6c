"""DrQ's random shift (sb3_rap.nn.augment) by hand, and its wiring into DrQSAC."""

from __future__ import annotations

import numpy as np
import torch
import torch.nn.functional as F

from peers_helpers import make_pendulum, make_pixel_cartpole, tiny_kwargs
from sb3_rap import DrQSAC
from sb3_rap.nn.augment import random_shift, shift

IMAGE = torch.arange(16, dtype=torch.uint8).reshape(1, 1, 4, 4)
# [[ 0,  1,  2,  3],
#  [ 4,  5,  6,  7],
#  [ 8,  9, 10, 11],
#  [12, 13, 14, 15]]


def test_shift_by_hand():
    # pad 1, offset (dy, dx) = (0, 0): the top-left 4x4 of the replicate-padded 6x6 image
    top_left = torch.tensor([[0, 0, 1, 2], [0, 0, 1, 2], [4, 4, 5, 6], [8, 8, 9, 10]], dtype=torch.uint8)
    assert torch.equal(shift(IMAGE, torch.tensor([[0, 0]]), pad=1)[0, 0], top_left)
    # offset (2, 1): rows 1, 2, 3, 3 (the last replicated), columns unchanged
    down = torch.tensor([[4, 5, 6, 7], [8, 9, 10, 11], [12, 13, 14, 15], [12, 13, 14, 15]], dtype=torch.uint8)
    assert torch.equal(shift(IMAGE, torch.tensor([[2, 1]]), pad=1)[0, 0], down)
    # offset (pad, pad) is the identity
    assert torch.equal(shift(IMAGE, torch.tensor([[1, 1]]), pad=1), IMAGE)


def test_shift_is_replicate_pad_then_crop():
    torch.manual_seed(0)
    images = torch.randint(0, 256, (6, 3, 10, 12), dtype=torch.uint8)
    offsets = torch.randint(0, 9, (6, 2))
    out = shift(images, offsets, pad=4)
    padded = F.pad(images.float(), (4, 4, 4, 4), mode="replicate")
    for b, (dy, dx) in enumerate(offsets.tolist()):
        assert torch.equal(out[b].float(), padded[b, :, dy : dy + 10, dx : dx + 12])


def test_random_shift_shape_dtype_and_range():
    images = torch.randint(0, 256, (8, 9, 20, 20), dtype=torch.uint8)
    out = random_shift(images, pad=4)
    assert out.shape == images.shape and out.dtype == torch.uint8
    assert set(out.unique().tolist()) <= set(images.unique().tolist())


def test_random_shift_draws_one_offset_per_sample_shared_by_channels():
    torch.manual_seed(1)
    base = torch.arange(100, dtype=torch.int64).reshape(10, 10)
    channels = torch.stack([base, base + 100, base + 200])  # the same picture, offset per channel
    images = channels.expand(64, 3, 10, 10).contiguous()
    out = random_shift(images, pad=2)
    # every channel of a sample moved by the same offset
    assert torch.equal(out[:, 1] - 100, out[:, 0]) and torch.equal(out[:, 2] - 200, out[:, 0])
    # identical inputs, different offsets: 25 possible offsets, 64 samples
    assert len({tuple(img.flatten().tolist()) for img in out[:, 0]}) > 10
    # each output is the crop at one of the allowed offsets
    offsets = [torch.tensor([[dy, dx]]) for dy in range(5) for dx in range(5)]
    allowed = {tuple(shift(images[:1], o, 2)[0, 0].flatten().tolist()) for o in offsets}
    assert all(tuple(img.flatten().tolist()) in allowed for img in out[:, 0])


def test_drqsac_augments_images_only_and_uses_k_m_copies():
    model = DrQSAC("CnnPolicy", make_pixel_cartpole(size=32), n_augmentations=3, **tiny_kwargs(DrQSAC))
    assert model.n_augmentations == 3 and model.image_pad == 4
    torch.manual_seed(0)
    images = torch.arange(32 * 32, dtype=torch.int64).reshape(1, 1, 32, 32).expand(16, 3, 32, 32) % 256
    images = images.to(torch.uint8)
    out = model._augment(images)
    assert out.shape == images.shape and out.dtype == torch.uint8 and not torch.equal(out, images)

    calls = []
    original = model._augment
    model._augment = lambda obs: calls.append(obs.shape) or original(obs)
    model.learn(51)  # learning_starts 50: exactly one gradient step
    assert len(calls) == 2 * 3  # M observation copies + K next-observation copies

    vector = DrQSAC("MlpPolicy", make_pendulum(), **tiny_kwargs(DrQSAC, pixels=False))
    states = torch.as_tensor(np.random.default_rng(0).normal(size=(5, 3)), dtype=torch.float32)
    assert torch.equal(vector._augment(states), states)
