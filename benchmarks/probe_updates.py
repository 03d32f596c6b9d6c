"""Probe: what one pixel run does update by update, from a given step on (docs/learning.md section 1ad).

``bench_learning.py pixels --record-updates STEP`` installs :class:`UpdateRecorder` in each run. At agent
step STEP it takes the last 100 observations of the replay buffer (the run's own recent episodes) as a
fixed probe set; after that, at every step, it records SB3's training log of the last update (critic
loss, RAP loss, the fitted units, ...) and, on the probe set, the mean ``||z||^2``, the mean relative move
of ``z`` and the mean absolute move of the deterministic action since the previous step, the mean clipped
double Q, and the relative size of the encoder's last parameter step. It reads the buffer by index and
draws nothing, so the run's numerics are those of the same run without it. It writes
``<run>_updates.json`` beside the run's JSON.

Run alone, it summarises such files: the critic loss's blow-ups (an update whose critic loss is over 10
times the median of the 200 updates before it) and the updates around the largest one.

    python benchmarks/bench_learning.py pixels --out results/bench_learning/updates --methods rapsac \
        --seeds 24 --workers 1 --record-updates 3000
    python benchmarks/probe_updates.py results/bench_learning/updates/runs/*/*/seed24_updates.json
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import torch as th
from stable_baselines3.common.callbacks import BaseCallback

from sb3_rap.buffers import FrameStackReplayBuffer

PROBE_SIZE = 100
BLOW_UP = 10.0  # times the median critic loss of the WINDOW updates before
WINDOW = 200


def recent_observations(buffer, n: int) -> th.Tensor:
    """The last ``n`` observations added to a replay buffer, by index (no draw)."""
    index = np.arange(buffer.pos - n, buffer.pos) % buffer.buffer_size
    if isinstance(buffer, FrameStackReplayBuffer):  # it keeps frame numbers, not stacks
        return th.as_tensor(buffer.stacked_observations(buffer.obs_frames[index, 0]))
    return th.as_tensor(buffer.observations[index, 0])


class UpdateRecorder(BaseCallback):
    """Records a ``MetricSAC`` run update by update from agent step ``start`` on into ``path`` (JSON)."""

    def __init__(self, start: int, path: Path) -> None:
        super().__init__()
        self.start, self.path = start, path
        self.rows: list[dict] = []
        self.probe: th.Tensor | None = None
        self.previous: tuple[th.Tensor, th.Tensor, th.Tensor] | None = None

    def _on_step(self) -> bool:
        model = self.model
        if self.num_timesteps == self.start:
            self.probe = recent_observations(model.replay_buffer, PROBE_SIZE)
        if self.probe is None:
            return True
        policy = model.policy
        with th.no_grad():
            z = policy.embed(self.probe).float()
            action = policy._predict(self.probe, deterministic=True).float()
            q = policy.min_q(model.critic, z, action).squeeze(-1)
            encoder = th.cat([p.detach().flatten() for p in policy.encoder.parameters()])
        row = {
            "step": self.num_timesteps,
            "squared_norm": float(z.pow(2).sum(1).mean()),
            "q": float(q.mean()),
        }
        if self.previous is not None:
            z0, action0, encoder0 = self.previous
            row["z_move"] = float(((z - z0).norm(dim=1) / z0.norm(dim=1)).mean())
            row["action_move"] = float((action - action0).abs().mean())
            row["encoder_step"] = float((encoder - encoder0).norm() / encoder0.norm())
        self.previous = (z, action, encoder)
        logged = model.logger.name_to_value
        row.update({k.removeprefix("train/"): float(v) for k, v in logged.items() if k.startswith("train/")})
        self.rows.append(row)
        return True

    def _on_training_end(self) -> None:
        tmp = self.path.with_suffix(".tmp")
        tmp.write_text(json.dumps(self.rows))
        tmp.replace(self.path)


def blow_ups(critic_loss: np.ndarray) -> np.ndarray:
    """Indices of the updates whose critic loss is over BLOW_UP times the median of the WINDOW before."""
    return np.array(
        [
            t
            for t in range(WINDOW, len(critic_loss))
            if critic_loss[t] > BLOW_UP * np.median(critic_loss[t - WINDOW : t])
        ],
        dtype=int,
    )


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("records", nargs="+", type=Path, help="<run>_updates.json files")
    parser.add_argument("--around", type=int, default=6, help="updates shown before the first blow-up")
    parser.add_argument("--figure", type=Path, help="also plot each record's critic loss and z move here")
    args = parser.parse_args()
    records = {path: [r for r in json.loads(path.read_text()) if "critic_loss" in r] for path in args.records}
    columns = (
        "step",
        "critic_loss",
        "rap_loss",
        "z_move",
        "action_move",
        "encoder_step",
        "q",
        "squared_norm",
    )
    for path, rows in records.items():
        loss = np.array([r["critic_loss"] for r in rows])
        events = blow_ups(loss)
        moves = np.array([r.get("z_move", 0.0) for r in rows])
        print(
            f"{path}: {len(rows)} updates from step {rows[0]['step']}; critic loss median {np.median(loss):.1f}, "
            f"max {loss.max():.1f}; blow-ups (> {BLOW_UP:g}x the median of the {WINDOW} before) "
            f"{len(events)}, the first at step {rows[events[0]]['step'] if len(events) else '-'}; "
            f"largest z move {moves.max():.3f} (median {np.median(moves):.4f})"
        )
        if len(events):
            first = events[0]
            print("  " + " ".join(f"{c:>12}" for c in columns))
            for r in rows[max(first - args.around, 0) : first + args.around]:
                print("  " + " ".join(f"{r.get(c, float('nan')):12.4g}" for c in columns))
    if args.figure:
        print(figure(records, args.figure))


def figure(records: dict[Path, list[dict]], path: Path) -> Path:
    """The critic loss (log scale) and the probe's relative z move of each record, update by update."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (top, bottom) = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    for record, rows in records.items():
        label = f"{record.parent.name} {record.stem.removesuffix('_updates')}"
        steps = [r["step"] for r in rows]
        top.plot(steps, [r["critic_loss"] for r in rows], lw=0.7, label=label)
        bottom.plot(steps, [r.get("z_move", np.nan) for r in rows], lw=0.7, label=label)
    top.set(yscale="log", ylabel="critic loss (last update)")
    bottom.set(yscale="log", ylabel="relative move of z (probe set)", xlabel="agent step (one update each)")
    top.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


if __name__ == "__main__":
    main()
