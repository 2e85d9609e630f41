import pytest

from fcuemu.tools.airframes import model_params


def test_model_params_signs():
    v = model_params(1.0, (1e-2, 1e-2, 2e-2), [(0.1, 0.1, 0.0, 1, 1e-5, 2e-7), (0.1, -0.1, 0.0, -1, 1e-5, 2e-7)], 800.0, 80.0)
    assert v["CA_ROTOR0_KM"] == pytest.approx(0.02) and v["CA_ROTOR1_KM"] == pytest.approx(-0.02)
    assert v["CA_ROTOR0_CT"] == pytest.approx(6.4) and v["CA_MOT_IDLE"] == pytest.approx(0.1)
