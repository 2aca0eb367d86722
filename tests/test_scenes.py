"""MuJoCo scenes: load cleanly, name everything, carry the paper's LED sets, render calibrated images."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest

from evlc_sim.calibration import CameraCalibration, default_calibration
from evlc_sim.errors import EvlcError
from evlc_sim.geometry import look_at
from evlc_sim.scene.markers import APRILGRID, ARUCO_A1, TEXTURES, aruco_board, board_image, board_to_sheet
from evlc_sim.scene.mujoco import MujocoScene, load_model, scene_names, scenes_dir, unnamed_objects
from evlc_sim.scene.wall import led_id_table

mujoco = pytest.importorskip("mujoco")


def _gl_available() -> bool:
    try:
        ctx = mujoco.GLContext(8, 8)
        ctx.make_current()
        ctx.free()
        return True
    except Exception:
        return False


needs_gl = pytest.mark.skipif(not _gl_available(), reason="no OpenGL (MUJOCO_GL=egl) context available")


@pytest.mark.parametrize("name", scene_names())
def test_scene_loads_without_warnings_and_names_everything(name):
    model, data = load_model(scenes_dir() / name / "scene.xml")
    assert unnamed_objects(model) == []
    for _ in range(50):  # a second of nothing moving must not warn either
        mujoco.mj_step(model, data)
    assert all(data.warning[i].number == 0 for i in range(len(data.warning)))
    for cam in ("event_cam", "frame_cam"):
        assert mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, cam) >= 0


def test_scene_set_matches_the_paper():
    assert scene_names() == ["floor_markers", "objects", "wall_markers"]
    table = set(led_id_table(16).tolist())
    all_ids = set()
    for name, n_leds, mcus in (("wall_markers", 4, {0}), ("floor_markers", 4, {0}),
                               ("objects", 35, set(range(1, 8)))):
        s = MujocoScene(name, 16)
        ids = [l.led_id for l in s.leds]
        assert len(ids) == n_leds == len(set(ids))
        assert {l.mcu for l in s.leds} == mcus
        assert set(ids) <= table
        assert np.allclose(np.linalg.norm(s.normals, axis=1), 1.0)
        all_ids |= set(ids)
    # 8 MCUs x 5 LEDs with unique IDs; the boards use 4 of MCU 0's, the objects 35.
    assert len(all_ids) == 39 and len(table) == 40


def test_unknown_scene_lists_the_shipped_ones():
    with pytest.raises(EvlcError, match="available: floor_markers, objects, wall_markers"):
        MujocoScene("nope", 16)


def test_unnamed_object_is_refused(tmp_path):
    p = tmp_path / "bad.xml"
    p.write_text('<mujoco><worldbody><geom type="sphere" size="0.1"/></worldbody></mujoco>')
    with pytest.raises(EvlcError, match="geom 0 has no name"):
        load_model(p)


@pytest.mark.parametrize("fname", sorted(TEXTURES))
def test_committed_textures_are_the_generated_ones(fname):
    committed = cv2.imread(str(scenes_dir() / "assets" / fname), cv2.IMREAD_GRAYSCALE)
    assert np.array_equal(committed, board_image(TEXTURES[fname]))


@pytest.mark.parametrize("spec", [ARUCO_A1, APRILGRID])
def test_textures_hold_36_detectable_markers(spec):
    img = cv2.resize(board_image(spec), None, fx=0.25, fy=0.25, interpolation=cv2.INTER_AREA)
    det = cv2.aruco.ArucoDetector(cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, spec.dictionary)))
    _, ids, _ = det.detectMarkers(img)
    assert ids is not None and sorted(ids.ravel().tolist()) == list(range(36))


def _small_cam(width=320, height=180, f=400.0, dist=(0.0,) * 5) -> CameraCalibration:
    return CameraCalibration(width, height, f, f, (width - 1) / 2, (height - 1) / 2, dist)


@needs_gl
def test_render_is_lux_calibrated_and_linear(tmp_path):
    """A white plane facing the light renders 1.0; tilted by a, 0.5 + 0.5 cos(a); grey albedo scales it."""
    common = scenes_dir() / "common"
    xml = f"""<mujoco>
      <include file="{common / 'visual.xml'}"/>
      <asset><material name="white" rgba="1 1 1 1" specular="0" shininess="0" reflectance="0"/>
             <material name="grey" rgba="0.4 0.4 0.4 1" specular="0" shininess="0" reflectance="0"/></asset>
      <worldbody>
        <light name="sun" directional="true" dir="0 0 -1" diffuse="0.5 0.5 0.5" specular="0 0 0" castshadow="false"/>
        <geom name="flat" type="box" pos="0 0 0" size="1 1 0.01" material="white" contype="0" conaffinity="0"/>
        <geom name="tilted" type="box" pos="5 0 0" size="1 1 0.01" euler="0 60 0" material="white" contype="0" conaffinity="0"/>
        <geom name="grey" type="box" pos="-5 0 0" size="1 1 0.01" material="grey" contype="0" conaffinity="0"/>
        <camera name="event_cam" pos="0 0 3"/>
      </worldbody></mujoco>"""
    p = tmp_path / "cal.xml"
    p.write_text(xml)
    s = MujocoScene(str(p), 16)
    r = s.renderer(_small_cam(64, 48, 200.0))
    vals = {}
    for name, x in (("flat", 0.0), ("tilted", 5.0), ("grey", -5.0)):
        v = r.render(look_at(np.array([x, 0.0, 3.0]), np.array([x, 0.0, 0.0]), up=np.array([0.0, 1.0, 0.0])))
        vals[name] = float(np.median(v.value))
        assert abs(float(np.median(v.depth_m)) - (3.0 - 0.01 if name != "tilted" else 3.0)) < 0.05
    assert vals["flat"] == pytest.approx(1.0, abs=0.01)
    assert vals["tilted"] == pytest.approx(0.5 + 0.5 * math.cos(math.radians(60)), abs=0.01)
    assert vals["grey"] == pytest.approx(0.4, abs=0.01)


@needs_gl
def test_rendered_board_lands_where_the_calibration_projects_it():
    """ArUco corners detected in the distorted event-camera render match the projected 3D corners.

    This checks the texture orientation, the board geometry, the pinhole render and the distortion remap
    together. OpenCV puts detected corners on the border pixels (about half a pixel inside the edge), so
    the per-corner error has a median of about 0.65 px with no mean offset.
    """
    s = MujocoScene("wall_markers", 16)
    cal = default_calibration().event  # with lens distortion
    r = s.renderer(cal)
    c = s.site_pose("aruco_center")[:3, 3]
    T = look_at(c + np.array([-2.5, 0.3, 0.2]), c)
    view = r.render(T)
    img = np.clip(view.value / view.value.max() * 255, 0, 255).astype(np.uint8)
    det = cv2.aruco.ArucoDetector(cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_6X6_250))
    corners, ids, _ = det.detectMarkers(img)
    assert ids is not None and len(ids) == 36
    board = aruco_board(ARUCO_A1)
    T_w_grid = s.body_pose("aruco_board") @ board_to_sheet(ARUCO_A1)
    obj = {int(i): np.asarray(p, float) for i, p in zip(board.getIds().ravel(), board.getObjPoints())}
    d = []
    for cs, i in zip(corners, ids.ravel()):
        pw = obj[int(i)] @ T_w_grid[:3, :3].T + T_w_grid[:3, 3]
        pc = (pw - T[:3, 3]) @ T[:3, :3]
        d.append(cs.reshape(4, 2) - cal.project(pc))
    d = np.concatenate(d)
    assert np.median(np.linalg.norm(d, axis=1)) < 0.8
    assert np.all(np.abs(d.mean(axis=0)) < 0.1)


@needs_gl
def test_depth_test_finds_hidden_leds():
    """Objects scene: LEDs on the far side of a box are occluded, those facing the camera are not."""
    s = MujocoScene("objects", 16)
    r = s.renderer(_small_cam(320, 180, 300.0))
    names = s.led_sites
    box = s.body_pose("box_1")
    eye = box[:3, 3] + box[:3, :3] @ np.array([2.5, 0.0, 0.4])  # in front of the +x face
    T = look_at(eye, box[:3, 3])
    occ = r.occluded(s.positions, T, r.render(T).depth_m)
    front = [names.index(f"led_m1_c{c}") for c in (0, 1)]
    back = names.index("led_m1_c2")  # on the -x face, behind the box
    assert not occ[front].any()
    assert occ[back]


def test_framebuffer_error_says_how_to_fix(tmp_path):
    p = tmp_path / "small.xml"
    p.write_text('<mujoco><visual><global offwidth="64" offheight="64"/></visual><worldbody>'
                 '<camera name="event_cam" pos="0 0 1"/></worldbody></mujoco>')
    s = MujocoScene(str(p), 16)
    with pytest.raises(EvlcError, match='<visual><global offwidth="320" offheight="180"/></visual>'):
        s.renderer(_small_cam())


def test_unrenderable_intrinsics_are_refused():
    s = MujocoScene("wall_markers", 16)
    with pytest.raises(EvlcError, match="square pixels"):
        s.renderer(CameraCalibration(64, 48, 100.0, 110.0, 31.5, 23.5))
    with pytest.raises(EvlcError, match="principal point"):
        s.renderer(CameraCalibration(64, 48, 100.0, 100.0, 30.0, 23.5))
