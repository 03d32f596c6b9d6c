"""mixed_precision="auto": bf16 autocast where the device computes bf16 natively, fp32 elsewhere."""

import pytest
import torch

from conftest import TinyImageEnv
from sb3_rap import RAPSAC
from sb3_rap.nn import precision
from sb3_rap.nn.precision import native_bf16, uses_bf16

CPU = torch.device("cpu")


@pytest.mark.parametrize(
    ("amx", "avx512_bf16", "native"),
    [(False, False, False), (True, False, True), (False, True, True), (True, True, True)],
)
def test_a_cpu_is_native_with_amx_or_avx512_bf16(monkeypatch, amx, avx512_bf16, native):
    monkeypatch.setattr(precision.torch.cpu, "_is_amx_tile_supported", lambda: amx)
    monkeypatch.setattr(precision.torch.cpu, "_is_avx512_bf16_supported", lambda: avx512_bf16)
    assert native_bf16(CPU) is native
    assert uses_bf16("auto", CPU) is native
    assert uses_bf16(True, CPU) and not uses_bf16(False, CPU)  # explicit settings are kept


def test_other_devices_are_not_native():
    assert not native_bf16(torch.device("mps"))
    if not torch.cuda.is_available():
        assert not native_bf16(torch.device("cuda"))


@pytest.mark.parametrize("native", [False, True])
def test_auto_autocasts_the_update_only_where_bf16_is_native(monkeypatch, tmp_path, native):
    monkeypatch.setattr(precision, "native_bf16", lambda device: native)
    model = RAPSAC(
        "CnnPolicy",
        TinyImageEnv(),
        buffer_size=100,
        learning_starts=10,
        batch_size=8,
        mixed_precision="auto",
        seed=0,
        device="cpu",
    )
    assert model.bf16_autocast is native
    with model._autocast():
        assert torch.is_autocast_enabled("cpu") is native
    model.save(tmp_path / "m.zip")
    loaded = RAPSAC.load(tmp_path / "m.zip", device="cpu")
    assert loaded.mixed_precision == "auto"  # decided again where it is loaded
    monkeypatch.setattr(precision, "native_bf16", lambda device: not native)
    assert loaded.bf16_autocast is (not native)
