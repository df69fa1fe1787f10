"""Light groups from the builder: which emitters form which layer, what is refused, and that
the report's per-group means add up to each object's mean."""

import numpy as np
import pytest

import radiosity


def room(builder: radiosity.SceneBuilder) -> None:
    """A closed unit cube of grey walls, wound to face its inside."""
    grey = builder.material("grey", reflectance=(0.5, 0.5, 0.5))
    v = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], dtype=np.float64)
    faces = [[0, 1, 3, 2], [4, 6, 7, 5], [0, 4, 5, 1], [2, 3, 7, 6], [0, 2, 6, 4], [1, 5, 7, 3]]
    builder.mesh("room", v, faces, grey)


def test_each_light_and_the_emissive_surfaces_are_groups_unless_named_together():
    b = radiosity.SceneBuilder("groups")
    room(b)
    b.point_light("left", (0.3, 0.5, 0.5), (0.2, 0.2, 0.2))
    b.point_light("right", (0.7, 0.5, 0.5), (0.1, 0.2, 0.3), group="warm")
    b.spot_light("spot", (0.5, 0.9, 0.5), (0, -1, 0), (1, 1, 1), 10, 20, group="warm")
    scene = b.build()
    assert scene.groups == ["left", "warm"]
    assert [l["group"] for l in scene.lights] == [None, "warm", "warm"]

    session = radiosity.Session(scene, elements=600, stop=0.01)
    session.solve()
    report = session.report()
    assert [g["name"] for g in report["solver"]["groups"]] == ["left", "warm"]
    for o in report["objects"]:
        total = np.sum([g["radiosity"] for g in o["groups"].values()], axis=0)
        assert np.allclose(total, o["radiosity"], rtol=1e-9, atol=0.0)


def test_one_group_keeps_no_layers_and_blank_names_are_refused():
    b = radiosity.SceneBuilder("one")
    room(b)
    b.point_light("a", (0.3, 0.5, 0.5), (0.2, 0.2, 0.2), group="all")
    b.point_light("b", (0.7, 0.5, 0.5), (0.2, 0.2, 0.2), group="all")
    scene = b.build()
    assert scene.groups == []
    session = radiosity.Session(scene, elements=600, stop=0.05)
    session.solve()
    assert "groups" not in session.report()["solver"]
    with pytest.raises(ValueError, match="must not be empty"):
        radiosity.SceneBuilder("blank").point_light("a", (0, 0, 0), (1, 1, 1), group=" ")
    with pytest.raises(ValueError, match="must not be empty"):
        radiosity.SceneBuilder("blank").material("m", emission=(1, 1, 1), group="")
