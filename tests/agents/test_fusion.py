"""VLG fusion: shapes, masking of padded boxes and grasps, ablation modes, positional encoding."""

from __future__ import annotations

import pytest
import torch as th

from vlgrasp_agents.common.positional import NeRFPositionalEncoding
from vlgrasp_agents.fusion import FUSION_MODES, VLGFusion

B, N, K, D = 3, 5, 7, 16


def _inputs(seed: int = 0) -> dict[str, th.Tensor]:
    g = th.Generator().manual_seed(seed)
    box_mask = th.ones(B, N, dtype=th.bool)
    box_mask[0, 3:] = False
    box_mask[1, 1:] = False
    grasp_mask = th.ones(B, K, dtype=th.bool)
    grasp_mask[0, 4:] = False
    grasp_mask[2, 0] = False
    return {
        "box_features": th.randn(B, N, D, generator=g),
        "text_feature": th.randn(B, D, generator=g),
        "box_positions": th.rand(B, N, 3, generator=g) * 0.4 + th.tensor([0.3, -0.2, 0.0]),
        "box_mask": box_mask,
        "grasps": th.randn(B, K, 7, generator=g) * 0.1 + 0.4,
        "grasp_mask": grasp_mask,
    }


def _fusion(mode: str = "vlg") -> VLGFusion:
    th.manual_seed(0)
    return VLGFusion(D, width=32, heads=4, layers=1, grasp_hidden=32, position_hidden=32, mode=mode).eval()  # type: ignore[arg-type]


def test_positional_encoding_dims_and_input_passthrough() -> None:
    pe = NeRFPositionalEncoding(3, multires=5)
    x = th.rand(4, 3)
    out = pe(x)
    assert pe.output_dim == 33 and out.shape == (4, 33)
    assert th.equal(out[:, :3], x)
    assert NeRFPositionalEncoding(3, 5, include_input=False)(x).shape == (4, 30)


@pytest.mark.parametrize("mode", FUSION_MODES)
def test_shapes_and_attention_respect_masks(mode: str) -> None:
    inp = _inputs()
    out = _fusion(mode)(**inp, need_weights=True)
    assert out.features.shape == (B, K, 32)
    assert out.attention is not None and out.attention.shape == (B, K, N)
    assert th.all(out.features[~inp["grasp_mask"]] == 0)
    # padded boxes get no attention; valid grasps spread all of it over valid boxes
    assert th.all(out.attention.permute(0, 2, 1)[~inp["box_mask"]] == 0)
    sums = out.attention.sum(-1)
    assert th.allclose(sums[inp["grasp_mask"]], th.ones(()), atol=1e-5)
    assert th.all(sums[~inp["grasp_mask"]] == 0)


@pytest.mark.parametrize("mode", FUSION_MODES)
def test_padded_boxes_and_grasps_do_not_change_valid_outputs(mode: str) -> None:
    fusion = _fusion(mode)
    inp = _inputs()
    ref = fusion(**inp).features
    noisy = {k: v.clone() for k, v in inp.items()}
    noisy["box_features"][~inp["box_mask"]] = 100.0
    noisy["box_positions"][~inp["box_mask"]] = -5.0
    noisy["grasps"][~inp["grasp_mask"]] = 50.0
    out = fusion(**noisy).features
    valid = inp["grasp_mask"]
    assert th.allclose(out[valid], ref[valid], atol=1e-5)


def test_output_depends_on_instruction_and_box_position() -> None:
    fusion = _fusion()
    inp = _inputs()
    ref = fusion(**inp).features
    other_text = dict(inp, text_feature=-inp["text_feature"])
    moved = dict(inp, box_positions=inp["box_positions"] + 0.05)
    valid = inp["grasp_mask"]
    assert not th.allclose(fusion(**other_text).features[valid], ref[valid])
    assert not th.allclose(fusion(**moved).features[valid], ref[valid])


def test_query_position_encoding_option_keeps_masks() -> None:
    th.manual_seed(0)
    fusion = VLGFusion(
        D, width=32, heads=4, grasp_hidden=32, position_hidden=32, query_position_encoding=True
    )
    assert fusion.query_mlp[0].in_features == 33 + 4
    inp = _inputs()
    noisy = dict(
        inp, grasps=th.where(inp["grasp_mask"].unsqueeze(-1), inp["grasps"], th.full_like(inp["grasps"], 9.0))
    )
    valid = inp["grasp_mask"]
    assert th.allclose(fusion.eval()(**noisy).features[valid], fusion(**inp).features[valid], atol=1e-5)


def test_owner_attention_reads_only_the_grasps_own_box() -> None:
    th.manual_seed(0)
    fusion = VLGFusion(D, width=32, heads=4, grasp_hidden=32, position_hidden=32, owner_attention=True).eval()
    inp = _inputs()
    bgm = th.zeros(B, N, K)
    bgm[0, 1, 0] = 1.0  # grasp 0 of state 0 lies on box 1; its other grasps on no box
    bgm[2, 4, :] = 1.0  # every grasp of state 2 lies on box 4
    out = fusion(**inp, box_grasp_map=bgm, need_weights=True)
    assert out.attention is not None and th.isfinite(out.features).all()
    assert th.allclose(out.attention[0, 0], th.nn.functional.one_hot(th.tensor(1), N).float())
    # a grasp without a box attends to every valid box, never to padding
    assert out.attention[0, 1, 3:].sum() == 0 and out.attention[0, 1, :3].sum() > 0.99
    # other boxes' appearance cannot change a grasp that owns a box
    changed = dict(inp, box_features=inp["box_features"].clone())
    changed["box_features"][2, :4] += 5.0
    again = fusion(**changed, box_grasp_map=bgm)
    assert th.allclose(again.features[2], out.features[2], atol=1e-5)
    with pytest.raises(ValueError, match="box_grasp_map"):
        fusion(**inp)


def test_state_without_boxes_is_finite_and_zero() -> None:
    inp = _inputs()
    inp["box_mask"][2] = False
    out = _fusion()(**inp, need_weights=True)
    assert th.isfinite(out.features).all()
    assert th.all(out.features[2] == 0)


def test_bad_configuration_is_refused() -> None:
    with pytest.raises(ValueError, match="fusion mode"):
        VLGFusion(D, mode="concat")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="divisible"):
        VLGFusion(D, width=30, heads=4)
    with pytest.raises(ValueError, match="feature dim"):
        _fusion()(**dict(_inputs(), text_feature=th.zeros(B, D + 1)))
