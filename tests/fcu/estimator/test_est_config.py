"""Estimator parameters: defined once, read only through EstimatorConfig.from_params."""

import math

import pytest

from fcuemu.fcu.estimator import EstimatorConfig
from fcuemu.fcu.estimator.config import PARAM_NAMES
from fcuemu.fcu.params import ParamRegistry
from fcuemu.fcu.params.registry import all_definitions


def test_every_config_field_has_a_documented_parameter():
    defs = all_definitions()
    for name in PARAM_NAMES:
        d = defs[name]
        assert d.description and d.min <= d.default <= d.max
        assert name.startswith(("EKF2_", "ATT_"))
    assert len(set(PARAM_NAMES)) == len(PARAM_NAMES)


def test_defaults_match_the_registry():
    assert EstimatorConfig.from_params(ParamRegistry()) == EstimatorConfig.default()


def test_conversions_and_changes():
    reg = ParamRegistry()
    reg.set("ATT_MAG_DECL", 10.0)
    reg.set("EKF2_NOAID_TOUT", 2500000)
    reg.set("EKF2_REQ_EPH", 2.0)
    reg.set("ATT_ACC_COMP", 0)
    cfg = EstimatorConfig.from_params(reg)
    assert cfg.mag_decl_rad == pytest.approx(math.radians(10.0))
    assert cfg.noaid_timeout_s == pytest.approx(2.5)
    assert cfg.req_eph_m == 2.0
    assert cfg.acc_comp is False


def test_plain_dict_works():
    values = {n: d.default for n, d in all_definitions().items()}
    values["ATT_W_ACC"] = 0.5
    assert EstimatorConfig.from_params(values).w_acc == 0.5
