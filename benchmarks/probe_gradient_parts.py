"""Probe: what each loss asks of a trained pixel model's encoder, on one replay batch after another.

Loads models a ``bench_learning.py pixels`` grid saved (``seed<k>.zip``), fills a fresh replay buffer
with the policy's own 2000 steps on the training footage (as ``probe_policy_churn.py``), and on
``--batches`` sampled batches takes the encoder's gradient of each part of the loss that steps it: the
TD loss, and for a metric method each weighted term of its objective on its own (RAP's
``rap_coef * L_RAP``, ``reward_coef * L_r``, ``dynamics_coef * L_P``). It prints each part's gradient
norm and its cosine with the TD loss's gradient, averaged over the batches (docs/learning.md 1n); with
``--per-parameter`` also for each of the encoder's parameter tensors (section 1u). The objective is read in
eval mode, so the fitted units are used as the model saved them and not moved. A model saved early (a
``bench_learning.py pixels`` run with a short ``--steps``) shows what the parts ask at the start.

    python benchmarks/probe_gradient_parts.py results/probe_end/*/runs/PixelPendulum-natural-v0/*/seed4.zip
"""

from __future__ import annotations

from collections import defaultdict

import numpy as np
import torch as th

from bench_learning import saved_models_parser
from probe_policy_churn import with_fresh_buffer

PARTS = {"RAP": "rap_coef", "reward NLL": "reward_coef", "dynamics NLL": "dynamics_coef"}


def encoder_gradient(loss: th.Tensor, parameters: list[th.nn.Parameter]) -> th.Tensor:
    grads = th.autograd.grad(loss, parameters, retain_graph=True, allow_unused=True)
    return th.cat([(g if g is not None else th.zeros_like(p)).flatten() for g, p in zip(grads, parameters)])


def part_gradients(model, batch_size: int) -> dict[str, th.Tensor]:
    """The encoder gradient of the TD loss and of each objective term alone, on one batch."""
    encoder = list(model.policy.encoder.parameters())
    data = model.replay_buffer.sample(batch_size)
    ent_coef = th.exp(model.log_ent_coef.detach())
    objective = model.objective
    weights = {name: getattr(objective, attr) for name, attr in PARTS.items()} if objective else {}
    state = th.get_rng_state()  # the same augmentation and pairs for every part
    grads = {}
    for name in ["TD", *weights]:
        th.set_rng_state(state)
        for other, attr in PARTS.items():
            if other in weights:
                setattr(objective, attr, weights[other] if other == name else 0.0)
        _, _, critic_loss, aux_loss = model._losses(data, ent_coef, defaultdict(list))
        grads[name] = encoder_gradient(critic_loss if name == "TD" else aux_loss, encoder)
    for name, attr in PARTS.items():
        if name in weights:
            setattr(objective, attr, weights[name])
    return grads


def main() -> None:
    parser = saved_models_parser(__doc__)
    parser.add_argument("--batches", type=int, default=8)
    parser.add_argument("--per-parameter", action="store_true", help="also each encoder parameter tensor")
    args = parser.parse_args()
    th.set_num_threads(1)
    print("| model | part | encoder parameters | gradient norm | cosine with the TD gradient |")
    print("| --- | --- | --- | --- | --- |")
    for path in args.models:
        model = with_fresh_buffer(path, 2000)
        model.policy.set_training_mode(True)
        if model.objective is not None:
            model.objective.eval()
        named = list(model.policy.encoder.named_parameters())
        tensors = [("all", slice(None))]
        if args.per_parameter:
            ends = np.cumsum([p.numel() for _, p in named])
            tensors += [(n, slice(end - p.numel(), end)) for (n, p), end in zip(named, ends)]
        norms, cosines = defaultdict(list), defaultdict(list)
        for _ in range(args.batches):
            grads = part_gradients(model, model.batch_size)
            for name, grad in grads.items():
                for tensor, part in tensors:
                    norms[name, tensor].append(float(grad[part].norm()))
                    cosine = th.nn.functional.cosine_similarity(grad[part], grads["TD"][part], dim=0)
                    cosines[name, tensor].append(float(cosine))
        for name, tensor in norms:
            print(
                f"| {path.parent.name} seed {path.stem.removeprefix('seed')} | {name} | {tensor} "
                f"| {np.mean(norms[name, tensor]):.4g} | {np.mean(cosines[name, tensor]):.3f} |",
                flush=True,
            )


if __name__ == "__main__":
    main()
