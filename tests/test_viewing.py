"""meshcat scenes: local server lifecycle, static HTML export, and a real headless-Chromium render."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from fracgrasp.robots import models as robots
from fracgrasp.robots import viewing


@pytest.fixture(scope="module")
def lwr():
    return robots.load_lwr()


def test_meshcat_server_is_local_and_stops(lwr):
    with viewing.meshcat_session() as vis:
        assert vis.window.zmq_url.startswith("tcp://127.0.0.1:")
        assert vis.window.web_url.startswith("http://127.0.0.1:")
        proc = vis.window.server_proc
        assert proc.poll() is None
    assert proc.poll() is not None, "meshcat server still running after the session"


def test_meshcat_server_stops_on_error():
    with pytest.raises(RuntimeError, match="boom"), viewing.meshcat_session() as vis:
        proc = vis.window.server_proc
        raise RuntimeError("boom")
    assert proc.poll() is not None


@pytest.fixture(scope="module")
def scenes(lwr, tmp_path_factory) -> dict[str, Path]:
    """The empty scene, the robot scene and the same animated, in turn from one meshcat server.

    The empty scene is the session with only its camera set, exported before anything is added.
    """
    out = tmp_path_factory.mktemp("scenes")
    files = {}
    with viewing.meshcat_session() as vis:
        viewing.set_camera(vis, [1.4, -1.2, 1.0])
        files["empty"] = viewing.export_html(vis, out / "empty.html")
        q = robots.neutral_configuration(lwr, 0.01, ready=True)
        origin = pin.SE3(np.eye(3), np.array([0.7, 0.0, 0.3]))
        scene = viewing.setup_scene(
            vis,
            lwr,
            q,
            origin,
            {"kind": "beam", "length": 0.1, "radius": 0.003},
            viewing.SceneOverlay(
                contact_forces=np.array([[-10.0, 0, 0], [10.0, 0, 0]]),
                force_scale=0.01,
                quality_points=np.array([[0.003, 0.0, 0.002], [-0.003, 0.0, 0.004]]),
                quality_values=np.array([0.2, 1.0]),
            ),
        )
        assert set(scene.object_nodes) == {"object/beam"}
        files["robot"] = viewing.export_html(vis, out / "robot.html")
        qs = [q + np.r_[np.full(7, a), 0, 0] for a in np.linspace(0, 0.3, 4)]
        viewing.animate_failure(
            scene, qs, np.linspace(0, 0.2, 4), np.array([0.0, 1.0, 0.0]), origin
        )
        files["animated"] = viewing.export_html(vis, out / "animated.html")
    return files


def test_static_html_is_standalone(scenes):
    html = scenes["animated"].read_text()
    assert "MeshCat.Viewer" in html and "<script>" in html
    # three.js is inlined, nothing is fetched from the server or the web.
    assert "127.0.0.1" not in html and "http://" not in html.split("<script>")[0]
    assert "set_animation" in html


def _side_by_side(left: Path, right: Path, path: Path, size: tuple[int, int]) -> Path:
    """A page showing ``left`` and ``right`` in two frames of ``size`` px, side by side."""
    w, h = size
    frame = "position:absolute;top:0;border:0;width:{w}px;height:{h}px;left:{x}px"
    frames = "".join(
        f'<iframe src="{page.as_uri()}" style="{frame.format(w=w, h=h, x=x)}"></iframe>'
        for page, x in ((left, 0), (right, w))
    )
    path.write_text(f'<html><body style="margin:0;overflow:hidden">{frames}</body></html>')
    return path


@pytest.mark.browser
def test_chromium_draws_the_robot(scenes, tmp_path):
    try:
        viewing.find_chromium()
    except FileNotFoundError as err:  # fail loudly: this test must not be skipped silently
        pytest.fail(str(err))
    from PIL import Image

    # one Chromium draws both scenes (each WebGL in its own frame), then the shot is cut in two
    size = (640, 480)
    pair = _side_by_side(scenes["robot"], scenes["empty"], tmp_path / "pair.html", size)
    pair_png = viewing.screenshot_html(pair, tmp_path / "pair.png", size=(2 * size[0], size[1]))
    with Image.open(pair_png) as shot:
        assert shot.size == (2 * size[0], size[1])
        shot.crop((0, 0, *size)).save(tmp_path / "robot.png")
        shot.crop((size[0], 0, 2 * size[0], size[1])).save(tmp_path / "empty.png")
    robot_png, empty_png = tmp_path / "robot.png", tmp_path / "empty.png"
    stats = viewing.image_stats(robot_png)
    assert (stats.width, stats.height) == (640, 480)
    assert stats.std > 5.0 and stats.n_colors > 50, f"blank screenshot: {stats}"
    empty_stats = viewing.image_stats(empty_png)
    assert empty_stats.std > 5.0, f"the empty scene's frame was not drawn: {empty_stats}"

    a = np.asarray(Image.open(robot_png).convert("RGB"), dtype=int)
    b = np.asarray(Image.open(empty_png).convert("RGB"), dtype=int)
    changed = np.mean(np.abs(a - b).max(axis=2) > 40)
    # The robot covers a few percent of the view; an undrawn scene changes nothing.
    assert changed > 0.01, (
        f"robot scene differs from the empty scene in only {changed:.2%} of the pixels"
    )
    # Robot orange (the links) appears in the robot scene; the empty one has
    # only a few such pixels (the red axis line).
    orange = (a[..., 0] > 200) & (a[..., 1] > 60) & (a[..., 1] < 160) & (a[..., 2] < 80)
    orange_empty = (b[..., 0] > 200) & (b[..., 1] > 60) & (b[..., 1] < 160) & (b[..., 2] < 80)
    assert orange.sum() > 10 * max(int(orange_empty.sum()), 20)


def test_arrow_transform_points_along_the_vector():
    for v in (
        np.array([1.0, 0, 0]),
        np.array([0, -2.0, 0]),
        np.array([0.3, 0.4, -1.0]),
        np.array([0, 1.0, 0]),
    ):
        T = viewing._arrow_transform(np.zeros(3), v, 0.5)
        y = T[:3, :3] @ np.array([0.0, 1.0, 0.0])
        np.testing.assert_allclose(y, v / np.linalg.norm(v), atol=1e-12)
        np.testing.assert_allclose(T[:3, 3], 0.25 * v / np.linalg.norm(v), atol=1e-12)
        np.testing.assert_allclose(T[:3, :3].T @ T[:3, :3], np.eye(3), atol=1e-12)


def test_tomato_scene_exports(tmp_path):
    with viewing.meshcat_session() as vis:
        nodes = viewing.add_tomato(
            vis, pin.SE3(np.eye(3), np.array([0.6, 0.0, 0.5])), 0.035, 0.0015, 0.01
        )
        assert set(nodes) == {"object/tomato/stem", "object/tomato/fruit"}
        # The fruit hangs below O by the stem length plus its radius.
        assert nodes["object/tomato/fruit"][2, 3] == pytest.approx(0.5 - 0.045)
        html = viewing.export_html(vis, tmp_path / "tomato.html").read_text()
    assert html.count("set_object") >= 3
