"""A single observation is acted on with one CPU thread; batches and the thread count are left as they are."""

import numpy as np
import torch

from conftest import TINY_CNN_KWARGS, TinyImageEnv
from sb3_rap import RAPSAC


def test_single_observation_predicts_on_one_thread_with_the_same_action():
    model = RAPSAC(
        "CnnPolicy", TinyImageEnv(), buffer_size=100, policy_kwargs=TINY_CNN_KWARGS, seed=0, device="cpu"
    )
    seen = []
    model.policy.actor.register_forward_pre_hook(lambda module, inputs: seen.append(torch.get_num_threads()))
    obs = np.stack([model.observation_space.sample() for _ in range(3)])
    threads = torch.get_num_threads()
    torch.set_num_threads(2)
    try:
        batch, _ = model.predict(obs, deterministic=True)
        single = np.concatenate([model.predict(o[None], deterministic=True)[0] for o in obs])
        assert seen == [2, 1, 1, 1]
        assert torch.get_num_threads() == 2
    finally:
        torch.set_num_threads(threads)
    np.testing.assert_allclose(single, batch, rtol=1e-5, atol=1e-6)
