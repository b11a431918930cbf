"""Bad input raises ValueError, OSError or TypeError with the CLI's message; never a crash."""
import numpy as np
import pytest

import tetvr

PTS = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], float)
TET = np.array([[0, 1, 2, 3]])


def test_shapes():
    with pytest.raises(ValueError, match=r"points: expected shape \(n, 3\)"):
        tetvr.Mesh(PTS[:, :2], TET)
    with pytest.raises(ValueError, match=r"tets: expected shape \(n, 4\)"):
        tetvr.Mesh(PTS, TET[:, :3])
    with pytest.raises(ValueError, match="point data 's': 3 values for 4 points"):
        tetvr.Mesh(PTS, TET, point_data={"s": np.zeros(3)})


def test_index_out_of_range_and_nan():
    with pytest.raises(ValueError, match=r"point index 7 out of range \[0, 4\)"):
        tetvr.Mesh(PTS, np.array([[0, 1, 2, 7]]))
    with pytest.raises(ValueError, match="NaN"):
        tetvr.Mesh(np.where(PTS == 1, np.nan, PTS), TET)
    with pytest.raises(ValueError, match="NaN"):
        tetvr.Mesh(PTS, TET, point_data={"s": np.array([0, 1, np.nan, 2])})


def test_types():
    with pytest.raises(TypeError, match="expected numbers"):
        tetvr.Mesh(np.array([["a", "b", "c"]] * 4), TET)
    with pytest.raises(TypeError, match="unknown option 'colour'"):
        tetvr.Renderer(tetvr.Mesh(PTS, TET, point_data={"s": np.arange(4.0)}), colour="red")
    with pytest.raises(TypeError, match="expected a tetvr.Mesh"):
        tetvr.Renderer("mesh.vtk")
    with pytest.raises(TypeError, match="comm: expected an mpi4py communicator"):
        tetvr.Renderer(tetvr.Mesh(PTS, TET, point_data={"s": np.arange(4.0)}), comm=3)


def test_bad_options_name_the_setting():
    m = tetvr.Mesh(PTS, TET, point_data={"s": np.arange(4.0)})
    with pytest.raises(ValueError, match="interleave 'diagonal'"):
        tetvr.Renderer(m, interleave="diagonal")
    with pytest.raises(ValueError, match="regions must be at least 1"):
        tetvr.Renderer(m, regions=0)
    with pytest.raises(ValueError, match="size 0x10"):
        tetvr.render(m, size=(0, 10))
    with pytest.raises(ValueError, match="unknown view 'top'"):
        tetvr.render(m, view="top")
    with pytest.raises(ValueError, match="no point or cell array 'q'"):
        tetvr.render(m, field="q")
    with pytest.raises(ValueError, match="threads must lie in"):
        tetvr.render(m, threads=-2)


def test_files(tmp_path):
    with pytest.raises(FileNotFoundError, match="nope.vtk: cannot open"):
        tetvr.read(tmp_path / "nope.vtk")
    bad = tmp_path / "bad.vtk"
    bad.write_text("# vtk DataFile Version 3.0\nbroken\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 4 float\n0 0 0 1\n")
    with pytest.raises(ValueError, match="bad.vtk"):
        tetvr.read(bad)
    with pytest.raises(OSError):
        tetvr.render(tetvr.Mesh(PTS, TET, point_data={"s": np.arange(4.0)}), tf=str(tmp_path / "missing_tf.json"))
    badtf = tmp_path / "tf.json"
    badtf.write_text('{"colors": "red"}')
    with pytest.raises(ValueError, match="tf.json"):
        tetvr.render(tetvr.Mesh(PTS, TET, point_data={"s": np.arange(4.0)}), tf=str(badtf))
    with pytest.raises(ValueError, match="no-such-map.*(not a matplotlib colormap|need matplotlib)"):
        tetvr.render(tetvr.Mesh(PTS, TET, point_data={"s": np.arange(4.0)}), tf="no-such-map")


def test_degenerate_and_empty():
    flat = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]], float)
    with pytest.raises(ValueError, match="no cells with non-zero volume"):
        tetvr.render(tetvr.Mesh(flat, TET, point_data={"s": np.arange(4.0)}))
    with pytest.raises(ValueError):
        tetvr.render(tetvr.Mesh(np.zeros((0, 3)), np.zeros((0, 4), int), point_data={"s": np.zeros(0)}))


def test_camera_values_are_checked_by_name():
    """NaN, infinities and absurd magnitudes in a camera name the key; no JSON parser text reaches Python."""
    m = tetvr.Mesh(PTS, TET, point_data={"s": np.arange(4.0)})
    good = {"position": [3, 2, 1], "focal_point": [0, 0, 0], "view_up": [0, 0, 1]}
    for key, value in (("position", [np.nan, 0, 1]), ("focal_point", [0, float("inf"), 0]), ("view_up", [0, 0, np.nan]),
                       ("view_angle", float("nan")), ("parallel_scale", float("-inf"))):
        with pytest.raises(ValueError) as e:
            tetvr.render(m, camera=dict(good, **{key: value}), size=(8, 8))
        text = str(e.value)
        assert f'"{key}"' in text and "parse" not in text and "std::" not in text, text
    with pytest.raises(ValueError, match='"position" must be'):
        tetvr.Camera(position=(1, 2))
    with pytest.raises(TypeError, match='"view_angle" must be a number'):
        tetvr.Camera.from_dict(dict(good, view_angle="wide"))


def test_camera_far_away_says_so():
    m = tetvr.Mesh(PTS, TET, point_data={"s": np.arange(4.0)})
    for pos in ([1e300, 0, 0], [0, -1e300, 1e300], [1e101, 1, 1]):
        with pytest.raises(ValueError) as e:
            tetvr.render(m, camera={"position": pos, "focal_point": [0, 0, 0], "view_up": [0, 0, 1]}, size=(8, 8))
        text = str(e.value)
        assert '"position"' in text and "magnitude" in text and "parallel" not in text, text
    # Far but representable: drawn (nothing visible at that distance, but no error and no NaN).
    img = tetvr.render(m, camera={"position": [1e30, 0, 0], "focal_point": [0, 0, 0], "view_up": [0, 0, 1]}, size=(8, 8))
    assert np.isfinite(img).all()
    # A tiny but non-zero view_up is a direction, not "parallel".
    img = tetvr.render(m, camera={"position": [3, 2, 1], "focal_point": [0, 0, 0], "view_up": [0, 0, 1e-200]},
                       size=(8, 8))
    assert np.isfinite(img).all()
    with pytest.raises(ValueError, match="view_up must not be zero"):
        tetvr.render(m, camera={"position": [3, 2, 1], "focal_point": [0, 0, 0], "view_up": [0, 0, 0]}, size=(8, 8))
    with pytest.raises(ValueError, match="parallel to the view direction"):
        tetvr.render(m, camera={"position": [0, 0, 3], "focal_point": [0, 0, 0], "view_up": [0, 0, 1]}, size=(8, 8))


def test_tf_and_json_errors_are_plain():
    """NaN in a TF dict names its place; a malformed JSON file says where, without the JSON library's tags."""
    m = tetvr.Mesh(PTS, TET, point_data={"s": np.arange(4.0)})
    with pytest.raises(ValueError, match=r"tf\['opacity'\]\[1\]\[1\] is nan"):
        tetvr.render(m, tf={"colors": [[0, 0, 0, 1], [3, 1, 0, 0]], "opacity": [[0, 0], [3, float("nan")]]}, size=(8, 8))
    with pytest.raises(ValueError) as e:
        tetvr._tetvr.check_camera('{"position": [NaN, 0, 0], "focal_point": [0, 0, 0]}')
    assert "json.exception" not in str(e.value) and "line 1, column" in str(e.value), str(e.value)
