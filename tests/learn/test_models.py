"""The model registry."""

from __future__ import annotations

import pytest

from ambit_lab.learn import MODEL_KINDS, LearnError, build_model, model_cfg


def test_every_kind_builds_with_its_defaults_and_overrides() -> None:
    """Each kind builds from its name, with defaults or a dict of overrides, and knows its
    kind and dimensions."""
    for kind in MODEL_KINDS:
        m = build_model(kind, 128, 201, {"hidden": 16})
        assert m.kind == kind and m.x_dims == 128 and m.c_dims == 201
        assert m.cfg.hidden == 16
        assert model_cfg(kind).to_dict()["hidden"] == 256


def test_unknown_kind_and_bad_config_name_what_is_valid() -> None:
    """An unknown kind lists the valid kinds; an unknown config field is refused."""
    with pytest.raises(LearnError, match="cvae, flow, fm, regressor"):
        build_model("diffusion", 128, 201)
    with pytest.raises(LearnError, match="bad config"):
        model_cfg("cvae", {"latent": 8})
