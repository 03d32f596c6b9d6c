"""The demo writes a result a newcomer can read: the return beside a random policy's, a curve, a clip."""

import json

from PIL import Image

from sb3_rap.experiments.demo import run_demo


def test_demo_writes_result_curve_and_clip(tmp_path, capsys):
    result = run_demo(
        env_id="PixelPendulum-natural-v0",
        timesteps=220,
        learning_starts=200,
        image_size=32,
        eval_episodes=1,
        bf16=False,
        out=tmp_path,
    )
    saved = json.loads((tmp_path / "result.json").read_text())
    assert saved == result and saved["agent_steps"] == 220
    assert saved["random_policy_return_mean"] < 0  # Pendulum pays a cost every step
    with Image.open(tmp_path / "curve.png") as curve:
        assert curve.size[0] > 300
    with Image.open(tmp_path / "episode.gif") as clip:
        assert clip.n_frames == 100 and clip.size == (32, 32)
    printed = capsys.readouterr().out
    assert "random policy" in printed and str(tmp_path / "episode.gif") in printed
