"""`--snapshot`: the picture is drawn, north up and east right, with the vehicle where it was."""

import matplotlib.image as mpimg
import numpy as np
import pytest

from fcuemu.tools.view.logdir import load
from fcuemu.tools.view.snapshot import render

from .flights import write_log_dir


@pytest.fixture(scope="module")
def shots(tmp_path_factory):
    d = tmp_path_factory.mktemp("snap")
    flight = load(write_log_dir(str(d / "log")))
    out = {}
    for t in (2.0, 10.0, 20.0):
        png = str(d / f"t{t:g}.png")
        out[t] = (render(flight, png, t), mpimg.imread(png)[:, :, :3])
    return out


def _dark_near(img, xy, r=5) -> int:
    x, y = int(round(xy[0])), int(round(xy[1]))
    patch = img[max(0, y - r): y + r + 1, max(0, x - r): x + r + 1]
    return int(np.sum(np.all(patch < 0.35, axis=2)))


def test_the_picture_is_not_blank_and_has_the_size_asked_for(shots):
    info, img = shots[20.0]
    assert img.shape[:2] == (900, 1600) and info["size_px"] == (1600, 900)
    assert np.mean(np.any(img < 0.9, axis=2)) > 0.03  # lines, text, plots: not a blank page


def test_the_vehicle_is_drawn_where_it_flew_north_up_and_east_right(shots):
    (i2, img2), (i10, img10), (i20, img20) = shots[2.0], shots[10.0], shots[20.0]
    for info, img in ((i2, img2), (i10, img10), (i20, img20)):
        for view in ("vehicle_top_px", "vehicle_3d_px"):
            assert _dark_near(img, info[view]) >= 4, (info["t_s"], view)  # its black arms are there
    # From above: 8 m north moves it up the picture, 10 m east moves it right.
    x2, y2 = i2["vehicle_top_px"]
    x10, y10 = i10["vehicle_top_px"]
    x20, y20 = i20["vehicle_top_px"]
    assert y10 < y2 - 50 and abs(x10 - x2) < 3
    assert x20 > x10 + 50 and abs(y20 - y10) < 3
    # In 3D too it is somewhere else, and where it was at 2 s nothing of it is left at 20 s.
    assert np.hypot(*np.subtract(i20["vehicle_3d_px"], i2["vehicle_3d_px"])) > 30
    assert _dark_near(img20, i2["vehicle_top_px"]) == 0
