"""Reading other people's robots: meshes, the base read from the model's shapes, warnings."""

import math
import struct
import warnings

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st
from pydrake.geometry import Box, Cylinder, SceneGraph, Sphere
from pydrake.math import RotationMatrix
from pydrake.multibody.parsing import PackageMap
from pydrake.multibody.plant import MultibodyPlant

from stc_drake.config.robot import RobotDescription
from stc_drake.config.scenario import Scenario
from stc_drake.config.simulation import SimulationConfig
from stc_drake.errors import MeshError, ModelWarning
from stc_drake.geometry.hull import clockwise_hull
from stc_drake.geometry.support_polygon import SupportPolygon
from stc_drake.robots.base_from_model import lowest_points
from stc_drake.robots.meshes import obj_for, read_collada, read_stl, urdf_with_usable_meshes
from stc_drake.robots.model_files import add_robot, load_robot, models_directory
from stc_drake.robots.robot_model import RobotModel
from stc_drake.robots.synthetic import reference_model, write_model
from stc_drake.simulation.diagram import build_diagram
from stc_drake.simulation.resolve import resolve

TETRAHEDRON = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], dtype=float)
FACES = [(0, 2, 1), (0, 1, 3), (0, 3, 2), (1, 2, 3)]


def binary_stl(corners):
    triangles = np.asarray(corners, dtype=float).reshape(-1, 3, 3)
    records = b"".join(struct.pack("<3f9fH", 0, 0, 0, *t.ravel(), 0) for t in triangles)
    return b"\0" * 80 + struct.pack("<I", len(triangles)) + records


def ascii_stl(corners):
    triangles = np.asarray(corners, dtype=float).reshape(-1, 3, 3)
    facets = "".join("facet normal 0 0 0\nouter loop\n" + "".join(f"vertex {x} {y} {z}\n" for x, y, z in t)
                     + "endloop\nendfacet\n" for t in triangles)
    return f"solid s\n{facets}endsolid s\n".encode()


@pytest.mark.parametrize("writer", [binary_stl, ascii_stl])
def test_stl_files_are_read_with_their_triangles(writer):
    corners = TETRAHEDRON[np.array(FACES)].reshape(-1, 3)
    vertices, faces = read_stl(writer(corners))
    assert len(vertices) == 4  # shared corners merged
    np.testing.assert_allclose(vertices[faces].reshape(-1, 3), corners, atol=1e-7)


def test_a_collada_file_is_read_in_metres_with_its_node_matrices():
    positions = " ".join(f"{v}" for v in (TETRAHEDRON * 1000).ravel())  # millimetres
    triangles = " ".join(f"{i} 0" for face in FACES for i in face)  # VERTEX and NORMAL offsets
    text = f"""<?xml version="1.0"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset><unit meter="0.001"/><up_axis>Y_UP</up_axis></asset>
  <library_geometries><geometry id="g"><mesh>
    <source id="p"><float_array id="pa" count="12">{positions}</float_array></source>
    <source id="n"><float_array id="na" count="3">0 0 1</float_array></source>
    <vertices id="v"><input semantic="POSITION" source="#p"/></vertices>
    <triangles count="4"><input semantic="VERTEX" source="#v" offset="0"/>
      <input semantic="NORMAL" source="#n" offset="1"/><p>{triangles}</p></triangles>
  </mesh></geometry></library_geometries>
  <library_visual_scenes><visual_scene id="s"><node id="a">
    <matrix>1 0 0 100  0 1 0 0  0 0 1 0  0 0 0 1</matrix>
    <instance_geometry url="#g"/>
  </node></visual_scene></library_visual_scenes>
</COLLADA>"""
    vertices, faces = read_collada(text.encode())
    np.testing.assert_allclose(vertices, TETRAHEDRON + [0.1, 0, 0], atol=1e-12)  # 100 mm along x, in metres
    np.testing.assert_array_equal(faces, FACES)
    with pytest.raises(MeshError, match="<rotate>"):
        read_collada(text.replace("<matrix>", "<rotate>0 0 1 90</rotate><matrix>").encode())


def test_a_collada_file_s_lines_are_skipped_and_its_triangles_kept():
    """A Panda's visuals hold <lines> (edges drawn for a CAD look) beside their triangles; a
    geometry of lines alone adds nothing, and a file of lines alone has no mesh."""
    positions = " ".join(f"{v}" for v in TETRAHEDRON.ravel())
    triangles = " ".join(f"{i}" for face in FACES for i in face)
    geometry = """<geometry id="{id}"><mesh>
    <source id="p{id}"><float_array id="a{id}" count="12">{positions}</float_array></source>
    <vertices id="v{id}"><input semantic="POSITION" source="#p{id}"/></vertices>{primitives}
  </mesh></geometry>"""
    lines = '<lines count="2"><input semantic="VERTEX" source="#v{id}" offset="0"/><p>0 1 2 3</p></lines>'
    solid = (f'<triangles count="4"><input semantic="VERTEX" source="#v{{id}}" offset="0"/>'
             f'<p>{triangles}</p></triangles>')

    def collada(*parts):
        geometries = "".join(geometry.format(id=i, positions=positions, primitives=p.format(id=i))
                             for i, p in parts)
        instances = "".join(f'<instance_geometry url="#{i}"/>' for i, _ in parts)
        return f"""<?xml version="1.0"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <library_geometries>{geometries}</library_geometries>
  <library_visual_scenes><visual_scene id="s"><node id="n">{instances}</node></visual_scene></library_visual_scenes>
</COLLADA>""".encode()

    vertices, faces = read_collada(collada(("g", lines + solid), ("edges", lines)))
    np.testing.assert_allclose(vertices, TETRAHEDRON, atol=1e-12)
    np.testing.assert_array_equal(faces, FACES)
    with pytest.raises(MeshError, match="no triangles"):
        read_collada(collada(("edges", lines)))


def test_a_shape_whose_mesh_cannot_be_read_is_left_out_with_one_warning(tmp_path):
    (tmp_path / "part.stl").write_bytes(binary_stl(TETRAHEDRON[np.array(FACES)].reshape(-1, 3)))
    (tmp_path / "part.ply").write_text("ply\n")
    tree = reference_model()
    link = tree.getroot().find("link[@name='link3']")
    for name, file in (("readable", "part.stl"), ("unreadable", "part.ply")):
        collision = link.makeelement("collision", {"name": name})
        geometry = collision.makeelement("geometry", {})
        geometry.append(geometry.makeelement("mesh", {"filename": file}))
        collision.append(geometry)
        link.append(collision)
    model = write_model(tree, tmp_path / "robot.urdf")
    scene_graph = SceneGraph()
    with pytest.warns(ModelWarning, match=r"left out 1 shapes.*collision mesh of link 'link3' \(part.ply"):
        robot = load_robot(Scenario(model_url=model), scene_graph)
    inspector = scene_graph.model_inspector()
    names = {inspector.GetName(g) for g in robot.plant.GetCollisionGeometriesForBody(
        robot.plant.GetBodyByName("link3"))}
    assert names == {"stc_robot::link3", "stc_robot::readable"}
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the reference robot needs nothing changed, so no warning
        path, notes, converted = urdf_with_usable_meshes(models_directory() / "stc_robot.urdf", PackageMap())
    assert (notes, converted) == ([], []) and path == str(models_directory() / "stc_robot.urdf")


def test_a_converted_mesh_is_cached_by_its_content(tmp_path, monkeypatch):
    monkeypatch.setenv("STC_DRAKE_MESH_CACHE", str(tmp_path / "cache"))
    (tmp_path / "a.stl").write_bytes(binary_stl(TETRAHEDRON[np.array(FACES)].reshape(-1, 3)))
    first = obj_for(tmp_path / "a.stl")
    assert first.parent == tmp_path / "cache"

    def unread(data):
        raise AssertionError("read again, not taken from the cache")
    monkeypatch.setattr("stc_drake.robots.meshes.read_stl", unread)
    assert obj_for(tmp_path / "a.stl") == first
    monkeypatch.undo()
    monkeypatch.setenv("STC_DRAKE_MESH_CACHE", str(tmp_path / "cache"))
    (tmp_path / "b.stl").write_bytes(ascii_stl(TETRAHEDRON[np.array(FACES)].reshape(-1, 3) * 2))
    assert obj_for(tmp_path / "b.stl") != first
    with pytest.raises(MeshError, match="not an STL file"):
        (tmp_path / "c.stl").write_text("hello")
        obj_for(tmp_path / "c.stl")


def test_the_reference_robots_base_read_from_its_shapes_is_robot_md():
    robot = load_robot(Scenario())
    assert (robot.geometry.wheel_radius, robot.geometry.half_track, robot.geometry.axle_offset) == (0.05, 0.12, 0.07)
    assert robot.description.support_polygon == [[0.07, -0.12, -0.1], [-0.14, 0.0, -0.1], [0.07, 0.12, -0.1]]


def test_a_given_polygon_off_the_wheels_ground_is_refused():
    scenario = Scenario(robot=RobotDescription(support_polygon=[[0.07, -0.12, -0.09], [-0.14, 0, -0.09],
                                                               [0.07, 0.12, -0.09]]))
    with pytest.raises(ValueError, match="robot.support_polygon: its plane is at z = -0.09 m.*z = -0.1 m"):
        load_robot(scenario)


def test_a_wheel_turning_about_another_axis_is_refused(tmp_path):
    tree = reference_model()
    tree.getroot().find("joint[@name='left_wheel_joint']/axis").set("xyz", "0 -1 0")
    with pytest.raises(ValueError, match="left_wheel_joint' turns about .*0.0, -1.0, 0.0.* needs \\+y"):
        load_robot(Scenario(model_url=write_model(tree, tmp_path / "robot.urdf")))


def test_a_plant_without_a_scene_graph_needs_the_geometry_given():
    plant = MultibodyPlant(0.0)
    add_robot(plant)
    plant.Finalize()
    with pytest.raises(ValueError, match="robot.wheel_radius: not given, and the plant has no SceneGraph"):
        RobotModel(plant, RobotDescription())
    given = RobotDescription(wheel_radius=0.05, half_track=0.12, axle_offset=0.07,
                             support_polygon=[[0.07, -0.12, -0.1], [-0.14, 0, -0.1], [0.07, 0.12, -0.1]])
    assert RobotModel(plant, given).geometry.half_track == 0.12


@pytest.mark.parametrize("shape, pose, expected", [
    (Sphere(0.1), (RotationMatrix(), [0, 0, 0.5]), [[0, 0, 0.4]]),
    (Cylinder(0.1, 0.04), (RotationMatrix.MakeXRotation(math.pi / 2), [1, 2, 0.1]), [[1, 2, 0.0]]),  # a wheel
    (Cylinder(0.1, 0.04), (RotationMatrix.MakeXRotation(1.5708), [1, 2, 0.1]), [[1, 2, 0.0]]),  # rpy rounded
    (Cylinder(0.1, 0.04), (RotationMatrix.MakeXRotation(1.2), [0, 0, 0.5]),  # tilted: its lower end
     [[0, 0.02 * math.sin(1.2) - 0.1 * math.cos(1.2), 0.5 - 0.02 * math.cos(1.2) - 0.1 * math.sin(1.2)]]),
    (Box(0.2, 0.4, 0.1), (RotationMatrix(), [0, 0, 0.05]),
     [[-0.1, -0.2, 0], [-0.1, 0.2, 0], [0.1, -0.2, 0], [0.1, 0.2, 0]]),  # standing on its face
    (Box(0.2, 0.4, 0.1), (RotationMatrix.MakeXRotation(1e-6), [0, 0, 0.05]),  # and as good as
     [[-0.1, -0.2, 0], [-0.1, 0.2, 0], [0.1, -0.2, 0], [0.1, 0.2, 0]]),
])
def test_the_lowest_points_of_shapes(shape, pose, expected):
    R, p = pose
    points = lowest_points(shape, R.matrix(), np.array(p, dtype=float))
    np.testing.assert_allclose(sorted(map(tuple, points)), sorted(map(tuple, expected)), atol=1e-6)


@pytest.mark.slow
@settings(max_examples=200, deadline=None)
@given(st.lists(st.tuples(st.floats(-1, 1), st.floats(-1, 1)), min_size=3, max_size=30))
@example([(0.0, 0.0), (0.0, 0.5), (-1.0, 0.0), (-3.0105609348982154e-81, 1.0)])  # a vertex next to a near-line
@example([(0.0, 0.0), (0.0, 3.0507468869773965e-39), (1.0, 1.0)])  # three points nearly in a line: no polygon
@example([(0.0, 0.0), (0.0, 1.2975175485627224e-216), (1.2975175485627224e-216, 0.0)])  # a triangle of 1e-216 m
def test_the_hull_holds_every_point_and_runs_clockwise(points):
    points = np.array(points)
    hull = clockwise_hull(points)
    if len(hull) < 3:  # only for points in a line, as near as the polygon's test can tell
        spread = np.linalg.svd(points - points.mean(axis=0), compute_uv=False)
        # Flatness is measured on squared edge lengths, which underflow to 0 below about
        # 1e-154 m: there no triangle is told from a line, by the hull or by SupportPolygon.
        told_apart = spread[0] ** 2 >= np.finfo(float).tiny
        assert spread[1] <= 1e-5 * spread[0] or not told_apart
        if not told_apart:
            with pytest.raises(ValueError):
                SupportPolygon([[x, y, 0.0] for x, y in points[:3]])
        return
    for vertex in hull:  # made of the points themselves
        assert np.min(np.linalg.norm(points - vertex, axis=1)) == 0.0
    SupportPolygon([[x, y, 0.0] for x, y in hull])  # clockwise and strictly convex, as the planner needs
    edges = np.roll(hull, -1, axis=0) - hull
    turns = edges[:, 0] * np.roll(edges, -1, axis=0)[:, 1] - edges[:, 1] * np.roll(edges, -1, axis=0)[:, 0]
    assert np.all(turns < 0)
    for point in points:  # to the right of (or on) every edge
        offsets = point - hull
        assert np.all(edges[:, 0] * offsets[:, 1] - edges[:, 1] * offsets[:, 0] <= 1e-9)


def test_malformed_collada_is_one_clear_error():
    with pytest.raises(MeshError, match="COLLADA element is missing or malformed"):
        read_collada(b"""<COLLADA><library_geometries><geometry id="g"><mesh>
            <source id="p"><float_array>0 0 0 1 0 0 0 1 0</float_array></source>
            <vertices id="v"><input semantic="POSITION" source="#p"/></vertices>
            <triangles><input semantic="VERTEX" source="#v" offset="0"/></triangles></mesh></geometry>
            </library_geometries><library_visual_scenes><visual_scene id="s"><node>
            <instance_geometry url="#g"/></node></visual_scene></library_visual_scenes></COLLADA>""")
    with pytest.raises(MeshError, match="a face names a vertex the file lacks"):
        read_collada(b"""<COLLADA><library_geometries><geometry id="g"><mesh>
            <source id="p"><float_array>0 0 0 1 0 0 0 1 0</float_array></source>
            <vertices id="v"><input semantic="POSITION" source="#p"/></vertices>
            <triangles><input semantic="VERTEX" source="#v" offset="0"/><p>0 1 7</p></triangles></mesh></geometry>
            </library_geometries><library_visual_scenes><visual_scene id="s"><node>
            <instance_geometry url="#g"/></node></visual_scene></library_visual_scenes></COLLADA>""")


def test_the_geometry_given_stands_in_where_the_model_has_no_shape(tmp_path):
    tree = reference_model()
    base = tree.getroot().find("link[@name='base_link']")
    base.remove(base.find("collision[@name='caster']"))
    model = write_model(tree, tmp_path / "no_caster_shape.urdf")
    with pytest.raises(ValueError, match="span no polygon.*give robot.support_polygon"):
        load_robot(Scenario(model_url=model))
    given = RobotDescription(wheel_radius=0.05, half_track=0.12, axle_offset=0.07,
                             support_polygon=[[0.07, -0.12, -0.1], [-0.14, 0, -0.1], [0.07, 0.12, -0.1]])
    assert load_robot(Scenario(model_url=model, robot=given)).polygon.vertex_count == 3
    contact = Scenario(model_url=model, robot=given, simulation=SimulationConfig(mode="contact"))
    for build in (resolve, build_diagram):  # no shape to stand on, found when the scenario is resolved
        with pytest.raises(ValueError, match="vertex 1 .* touches no collision shape"):
            build(contact)


def test_a_joint_is_planned_or_held_and_gains_are_checked_in_every_mode():
    with pytest.raises(ValueError, match="robot.held_joints.arm_joint_3: also a wheel or arm joint"):
        load_robot(Scenario(robot=RobotDescription(held_joints={"arm_joint_3": 0.0})))
    with pytest.raises(ValueError, match=r"robot.actuator_gains.arm_joint_1: needs \[p, d\]"):
        load_robot(Scenario(robot=RobotDescription(actuator_gains={"arm_joint_1": [-1.0, 2.0, 3.0]})))
    with pytest.raises(ValueError, match="robot.actuator_gains.nosuch: not a wheel or arm joint"):
        load_robot(Scenario(robot=RobotDescription(actuator_gains={"nosuch": [1.0, 1.0]})))


def test_a_package_named_only_in_a_comment_is_not_required(tmp_path):
    text = (models_directory() / "stc_robot.urdf").read_text()
    text = text.replace("<robot ", "<!-- package://old_robot_description/meshes/gone.stl -->\n<robot ", 1)
    model = tmp_path / "commented.urdf"
    model.write_text(text)
    assert load_robot(Scenario(model_url=str(model))).polygon.vertex_count == 3
