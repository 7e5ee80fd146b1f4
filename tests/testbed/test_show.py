"""``testbed show`` writes PNGs in which the robot and the target can be seen."""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib import pyplot as plt

from plants.oscar import OscarPlant
from plants.parameters import NOMINAL
from testbed.show import DEFAULT_HEIGHT, default_target, write_show_images


def read_rgb(path) -> np.ndarray:
    """A PNG as H x W x 3 float RGB in [0, 1]."""
    return plt.imread(path)[:, :, :3].astype(float)


def red_mask(rgb: np.ndarray) -> np.ndarray:
    """Pixels of the target's red (bright red, little green or blue; any shading)."""
    r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    return (r > 0.3) & (g < 0.3 * r) & (b < 0.3 * r)


def orange_mask(rgb: np.ndarray) -> np.ndarray:
    """Pixels of the arm's orange: green about half of red, little blue (any shading)."""
    r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    return (r > 0.2) & (g > 0.35 * r) & (g < 0.7 * r) & (b < 0.3 * r)


@pytest.fixture(scope="module")
def default_images(tmp_path_factory):
    return write_show_images(tmp_path_factory.mktemp("show"))


def test_files_exist_and_are_images(default_images):
    assert set(default_images) >= {"wrist", "side"}
    for path in default_images.values():
        assert path.is_file() and path.suffix == ".png"
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    side = read_rgb(default_images["side"])
    assert side.shape == (480, 640, 3)
    # The wrist view is upscaled (nearest neighbour) from the camera's resolution.
    assert read_rgb(default_images["wrist"]).shape[0] % NOMINAL.image_height == 0


def test_wrist_image_shows_the_target_in_its_centre(default_images):
    red = red_mask(read_rgb(default_images["wrist"]))
    rows, cols = np.nonzero(red)
    assert rows.size > 0.02 * red.size  # a disc of ~20 % of the width, not a few pixels
    # The default pose puts the camera straight above the target.
    height, width = red.shape
    assert abs(rows.mean() - height / 2) < 0.05 * height
    assert abs(cols.mean() - width / 2) < 0.05 * width
    assert not orange_mask(read_rgb(default_images["wrist"])).any()


def test_side_image_shows_the_arm_and_the_target(default_images):
    side = read_rgb(default_images["side"])
    assert orange_mask(side).sum() > 5000  # the turret and two links
    assert red_mask(side).sum() > 10  # the 2 cm disc, far away


def test_label_image_marks_the_target(default_images):
    labels = read_rgb(default_images["labels"])
    assert red_mask(labels).sum() == pytest.approx(
        red_mask(read_rgb(default_images["wrist"])).sum(), rel=0.1
    )


def test_target_out_of_view_leaves_no_red_in_the_wrist_image(tmp_path):
    # The classifier must also be able to say "no target": the camera stays above the
    # default spot while the disc lies 0.3 m to the side (still on the table).
    q = OscarPlant(camera="fast").pose_above(default_target(), height=DEFAULT_HEIGHT)
    target = default_target() + np.array([0.0, 0.3, 0.0])
    paths = write_show_images(tmp_path, joint_positions=q, target=target)
    assert not red_mask(read_rgb(paths["wrist"])).any()
    assert red_mask(read_rgb(paths["side"])).sum() > 10


def test_invalid_input_raises_value_error(tmp_path):
    with pytest.raises(ValueError, match="forearm"):
        write_show_images(tmp_path, params=NOMINAL.replace(forearm=-0.1))
    with pytest.raises(ValueError, match="target"):
        write_show_images(tmp_path, target=[0.5, np.nan, 0.0])
