"""FrameStackReplayBuffer vs SB3's ReplayBuffer on 3-frame 84x84 RGB stacks (9x84x84 uint8).

Both buffers are filled with the same stream (episodes of 500 steps that end by truncation, the
reset frame repeated to fill the stack), then measured side by side in this one run:

- bytes per stored transition: nbytes of the storage arrays / buffer size (what is allocated);
- peak memory while building and filling to full (tracemalloc, allocated bytes), and the growth
  of the resident set after filling 10% past full (pages actually touched; np.zeros allocates
  lazily);
- time of ``add()`` in the wrap-around part of the fill;
- time of ``sample(128)``, both buffers sampled alternately, median over the rounds.

    python benchmarks/bench_buffer.py            # 20K transitions, ~1 min, ~3 GB of RAM
    python benchmarks/bench_buffer.py --full     # 100K transitions, ~15 GB of RAM
"""

from __future__ import annotations

import argparse
import gc
import os
import time
import tracemalloc

import numpy as np
from gymnasium import spaces
from stable_baselines3.common.buffers import ReplayBuffer

from sb3_rap.buffers import FrameStackReplayBuffer

N_STACK, SIZE, EPISODE_STEPS, BATCH = 3, 84, 500, 128
OBS_SPACE = spaces.Box(0, 255, (3 * N_STACK, SIZE, SIZE), dtype=np.uint8)
ACTION_SPACE = spaces.Box(-1, 1, (6,), dtype=np.float32)


def stream(n_transitions: int, seed: int = 0):
    """(obs, next_obs, action, reward, done, infos) as SB3's loop passes them, for one env."""
    rng = np.random.default_rng(seed)
    palette = rng.integers(0, 256, (64, 3, SIZE, SIZE), dtype=np.uint8)
    for t in range(n_transitions):
        if t % EPISODE_STEPS == 0:
            stack = [palette[rng.integers(64)]] * N_STACK
        next_stack = stack[1:] + [palette[rng.integers(64)]]
        next_obs = np.concatenate(next_stack)[None]
        truncated = (t + 1) % EPISODE_STEPS == 0
        infos = [{"TimeLimit.truncated": True, "terminal_observation": next_obs[0]} if truncated else {}]
        action = rng.uniform(-1, 1, (1, 6)).astype(np.float32)
        yield np.concatenate(stack)[None], next_obs, action, rng.normal(size=1), np.array([truncated]), infos
        stack = next_stack


def resident_bytes() -> int:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


def build_and_fill(buffer_class, n_transitions: int):
    """Fill to full under tracemalloc, then 10% more (wrapping around, the steady state of a long
    run) untraced, timing add() there."""
    gc.collect()
    rss = resident_bytes()
    tracemalloc.start()
    buffer = buffer_class(n_transitions, OBS_SPACE, ACTION_SPACE, device="cpu")
    transitions = stream(n_transitions + n_transitions // 10)
    for _ in range(n_transitions):
        buffer.add(*next(transitions))
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    adding = 0.0
    for transition in transitions:
        start = time.perf_counter()
        buffer.add(*transition)
        adding += time.perf_counter() - start
    stored = sum(v.nbytes for v in vars(buffer).values() if isinstance(v, np.ndarray))
    return buffer, dict(
        bytes_per_transition=stored / n_transitions,
        peak=peak,
        rss=resident_bytes() - rss,
        add_us=adding / (n_transitions // 10) * 1e6,
    )


def time_sampling(buffers, rounds: int) -> list[float]:
    times = [[] for _ in buffers]
    for _ in range(rounds):
        for buffer, t in zip(buffers, times):
            start = time.perf_counter()
            buffer.sample(BATCH)
            t.append(time.perf_counter() - start)
    return [float(np.median(t)) * 1e3 for t in times]


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--full", action="store_true", help="100K transitions instead of 20K")
    parser.add_argument("--rounds", type=int, default=300, help="sample() calls per buffer")
    args = parser.parse_args()
    n = 100_000 if args.full else 20_000

    ours, ours_stats = build_and_fill(FrameStackReplayBuffer, n)
    sb3, sb3_stats = build_and_fill(ReplayBuffer, n)
    ours_ms, sb3_ms = time_sampling([ours, sb3], args.rounds)

    print(
        f"{n} transitions of {OBS_SPACE.shape} uint8, episodes of {EPISODE_STEPS} steps (truncated), "
        f"frame = {3 * SIZE * SIZE} B, stack = {OBS_SPACE.shape[0] * SIZE * SIZE} B"
    )
    print(f"{'':30}{'FrameStack':>14}{'SB3':>14}{'SB3 / ours':>12}")
    rows = [
        ("bytes per transition", "bytes_per_transition", 1, "{:14,.0f}"),
        ("peak traced memory (MB)", "peak", 1e6, "{:14,.1f}"),
        ("resident growth (MB)", "rss", 1e6, "{:14,.1f}"),
        ("add() (us)", "add_us", 1, "{:14,.1f}"),
    ]
    for label, key, scale, fmt in rows:
        a, b = ours_stats[key] / scale, sb3_stats[key] / scale
        print(f"{label:30}{fmt.format(a)}{fmt.format(b)}{b / a:12.2f}")
    print(f"{'sample(128) median (ms)':30}{ours_ms:14.2f}{sb3_ms:14.2f}{sb3_ms / ours_ms:12.2f}")
    print(
        f"sampling time ours / SB3: {ours_ms / sb3_ms:.2f} (target <= 1.2); "
        f"memory SB3 / ours: {sb3_stats['bytes_per_transition'] / ours_stats['bytes_per_transition']:.2f} (target >= 5)"
    )


if __name__ == "__main__":
    main()
