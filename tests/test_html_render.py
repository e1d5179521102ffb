"""The --html animation renders in a real browser (headless chromium) with its overlays drawn.

The page is opened by Debian's ``chromium`` (``.ci/run`` installs it when it is missing); the
screenshot must show the robot on its footprints: pixels of the left and right footprint
colours, and a scene that is not a blank page. Skipped, saying so, only when no browser is
installed.
"""

import shutil
import subprocess

import numpy as np
import pytest
from matplotlib import image

from mpcwalk.body.meshcat_export import OVERLAY_COLOURS, write_walk_html
from mpcwalk.body.robots import half_sitting_configuration, load_model, robot_description
from mpcwalk.body.wholebody import JointTrajectory
from mpcwalk.com.pipeline import generate, plan_from_steps
from mpcwalk.params import WalkingParameters
from mpcwalk.steps.reference import zmp_reference

BROWSER = next((shutil.which(name) for name in ("chromium", "chromium-browser", "google-chrome")
                if shutil.which(name)), None)


def _page(path):
    """A short walk of hrp2like standing in half-sitting (no IK: the page, not the motion, is tested)."""
    params = WalkingParameters(final_phase_time=0.5)
    plan = plan_from_steps("0 0.095 0 0.2 -0.19 0 0.2 0.19 0 0 -0.19 0", params)
    walk = generate(zmp_reference(plan, params), params)
    description = robot_description("hrp2like")
    model = load_model(description)
    count = 40
    q = np.tile(half_sitting_configuration(description, model), (count, 1))
    joints = JointTrajectory(walk.time[:count], q, tuple(model.names[2:]), "hrp2like",
                             params.sampling_period, np.zeros((count, 3)), np.zeros((count, 2)),
                             np.zeros((count, 2)), np.zeros(count), np.zeros(count))
    soles = [(step.sole(params.foot_length, params.foot_width), step.side.value)
             for step in (plan.left_start, plan.right_start, *plan.supports[1:])]
    return write_walk_html(path, description, joints, walk=walk, footprints=soles,
                           zmp_multibody=walk.zmp)


def test_page_holds_a_looping_animation_and_the_overlays(tmp_path):
    html = _page(tmp_path / "walk.html").read_text()
    assert html.count("handle_command_bytearray") > 20
    for text in ("left footprints", "right footprints", "ZMP reference", "CoM", "multibody ZMP",
                 "loops"):
        assert text in html


def _pixels_near(picture, colour, tolerance=12):
    rgb = np.array([(colour >> 16) & 255, (colour >> 8) & 255, colour & 255])
    return int(np.sum(np.all(np.abs(picture - rgb) <= tolerance, axis=-1)))


@pytest.mark.skipif(BROWSER is None, reason="no headless browser installed (apt-get install chromium; "
                    ".ci/run installs it)")
def test_page_renders_in_headless_chromium(tmp_path):
    page = _page(tmp_path / "walk.html")
    shot = tmp_path / "shot.png"
    subprocess.run([BROWSER, "--headless", "--no-sandbox", "--disable-gpu", "--enable-unsafe-swiftshader",
                    "--use-angle=swiftshader", "--window-size=900,650", "--virtual-time-budget=8000",
                    f"--screenshot={shot}", page.resolve().as_uri()],
                   check=True, capture_output=True, timeout=120, cwd=tmp_path)
    picture = (image.imread(shot)[:480, :, :3] * 255).round()  # above the legend's swatches
    # The footprints are drawn unlit in their exact colours; the canvas is not a blank page.
    assert _pixels_near(picture, OVERLAY_COLOURS["left"]) > 30
    assert _pixels_near(picture, OVERLAY_COLOURS["right"]) > 30
    assert len(np.unique(picture.reshape(-1, 3), axis=0)) > 500
