"""Readers and writers of the three map formats and two scenario formats, good and malformed."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import data_file
from paretoswarm import FormatError, load_map
from paretoswarm.formats import (
    detect_map_format,
    read_3dmap,
    read_3dscen,
    read_movingai_map,
    read_movingai_scen,
    read_thesis_map,
    save_map,
)

THESIS_MAPS = ["bump", "empty", "line_bump", "maze", "oval", "oval20", "random20", "small_maze"]


def write(tmp_path, name, text):
    path = tmp_path / name
    path.write_text(text)
    return path


def assert_format_error(reader, path, line, words):
    """``reader(path)`` fails with one FormatError naming the file, the line and ``words``."""
    with pytest.raises(FormatError) as info:
        reader(path)
    assert info.value.line == line
    assert words in str(info.value)
    assert str(path) in str(info.value)


# --- seed .map -----------------------------------------------------------------------------


def test_thesis_axes_follow_the_file(fixtures):
    world = read_thesis_map(fixtures / "tiny.map")
    assert world.dims == (5, 4, 2)
    assert world.format == "thesis"
    # plane z=0, line y=2 is "1,0,1,0,1": x=1 free, x=2 blocked
    assert not world.blocked[1, 2, 0] and world.blocked[2, 2, 0]
    # plane z=1, line y=2 is "1,0,0,1,1": x=2 free, x=3 blocked
    assert not world.blocked[2, 2, 1] and world.blocked[3, 2, 1]
    assert world.free_count == 5 + 5


def test_thesis_room_transform(fixtures):
    world = read_thesis_map(fixtures / "tiny.map")
    corners = world.to_world([(0, 0, 0), (4, 3, 1)])
    np.testing.assert_allclose(corners, [[-1.5, -3.0, 1.0], [1.5, 3.0, 2.0]])


@pytest.mark.parametrize("name", THESIS_MAPS)
def test_every_thesis_map_reads_and_round_trips(tmp_path, name):
    path = data_file("thesis-maps", f"{name}.map")
    world = read_thesis_map(path)
    assert world.free_count > 0
    save_map(world, tmp_path / "copy.map", "thesis")
    again = read_thesis_map(tmp_path / "copy.map")
    np.testing.assert_array_equal(world.blocked, again.blocked)


def test_oval20_dimensions():
    world = read_thesis_map(data_file("thesis-maps", "oval20.map"))
    assert world.dims == (16, 27, 7)


RING = "1,1,1\n1,0,1\n1,1,1\n"


@pytest.mark.parametrize(
    ("text", "line", "words"),
    [
        ("", None, "empty"),
        ("1,1,1\n1,0,1\n1,1\n", 3, "2 values, expected 3"),  # ragged row
        ("1,1,1\n1,0,0\n1,1,1\n", 2, "ring"),  # missing ring on the right
        ("1,1,1\n1,0,1\n1,0,1\n", 3, "ring"),  # missing ring at the bottom
        ("1,1,1\n1,2,1\n1,1,1\n", 2, "'2'"),  # bad character
        ("1,1,1\n1,a,1\n1,1,1\n", 2, "value 2 is text of 1 character"),
        ("1,1,1\n1,,1\n1,1,1\n", 2, "empty value"),
        (RING + "\n1,1,1\n1,0,1\n", 5, "2 rows"),  # truncated second plane
        ("1,1\n1,1\n", 1, "at least 3x3"),
    ],
)
def test_malformed_thesis_maps_name_file_and_line(tmp_path, text, line, words):
    assert_format_error(read_thesis_map, write(tmp_path, "bad.map", text), line, words)


def test_thesis_reader_accepts_crlf_and_extra_blank_lines(tmp_path):
    path = write(tmp_path, "crlf.map", (RING + "\n\n" + RING).replace("\n", "\r\n"))
    assert read_thesis_map(path).dims == (3, 3, 2)


# --- MovingAI 2D --------------------------------------------------------------------------


def test_movingai_terrain_letters(fixtures):
    world = read_movingai_map(fixtures / "tiny-movingai.map")
    assert world.dims == (4, 3, 1)
    assert world.blocked[2, 0, 0]  # '@'
    assert world.blocked[1, 1, 0]  # 'T'
    assert not world.blocked[0, 2, 0] and not world.blocked[3, 2, 0]  # 'G', 'S'
    assert detect_map_format(fixtures / "tiny-movingai.map") == "movingai"
    assert detect_map_format(fixtures / "tiny.map") == "thesis"


@pytest.mark.parametrize(
    ("text", "line", "words"),
    [
        ("type octile\nheight 2\nwidth 2\nmap\n..\n", 5, "ends after 1"),  # truncated
        ("type octile\nheight 2\nwidth 2\nmap\n..\n.\n", 6, "1 characters"),  # ragged
        ("type octile\nheight 2\nwidth 2\nmap\n..\n.x\n", 6, "unknown terrain at x=1"),
        ("type octile\nwidth 2\nheight 2\nmap\n..\n..\n", 2, "'height'"),  # wrong header order
        ("type octile\nheight two\nwidth 2\nmap\n", 2, "integer"),
        ("type octile\nheight 1\nwidth 1\nmap\n.\n.\n", 6, "after the 1 map rows"),
        ("", 1, "truncated header"),
    ],
)
def test_malformed_movingai_maps(tmp_path, text, line, words):
    assert_format_error(read_movingai_map, write(tmp_path, "bad.map", text), line, words)


def test_movingai_round_trip(tmp_path, fixtures):
    world = read_movingai_map(fixtures / "tiny-movingai.map")
    save_map(world, tmp_path / "out.map", "movingai")
    np.testing.assert_array_equal(read_movingai_map(tmp_path / "out.map").blocked, world.blocked)


def test_movingai_scen(fixtures):
    world = read_movingai_map(fixtures / "tiny-movingai.map")
    rows = read_movingai_scen(fixtures / "tiny.scen", world)
    assert [r.start for r in rows] == [(0, 0, 0), (0, 2, 0)]
    assert rows[1].goal == (3, 2, 0) and rows[1].line == 3


@pytest.mark.parametrize(
    ("text", "words"),
    [
        ("0\tm.map\t4\t3\t0\t0\t3\t0\t5.0\n", "version"),
        ("version 1\n0\tm.map\t4\t3\t0\t0\t3\n", "9 tab-separated"),
        ("version 1\n0\tm.map\t9\t3\t0\t0\t3\t0\t5\n", "9x3 map"),
        ("version 1\n0\tm.map\t4\t3\t0\t0\t7\t0\t5\n", "outside"),
        ("version 1\n0\tm.map\t4\t3\tx\t0\t3\t0\t5\n", "start x must be an integer"),
    ],
)
def test_malformed_scen(tmp_path, fixtures, text, words):
    world = read_movingai_map(fixtures / "tiny-movingai.map")
    with pytest.raises(FormatError, match=words):
        read_movingai_scen(write(tmp_path, "bad.scen", text), world)


@pytest.mark.parametrize(
    "name", ["empty-32-32", "maze-32-32-2", "random-32-32-20", "room-32-32-4", "warehouse-10-20-10-2-1"]
)
def test_movingai_maps_and_scens(name):
    world = load_map(data_file("movingai", f"{name}.map"))
    rows = read_movingai_scen(data_file("movingai", f"{name}-random-1.scen"), world)
    assert rows and all(world.is_free(r.start) and world.is_free(r.goal) for r in rows)


# --- MovingAI 3D --------------------------------------------------------------------------


def test_3dmap_and_3dscen(fixtures):
    world = read_3dmap(fixtures / "tiny.3dmap")
    assert world.dims == (3, 3, 2) and world.blocked[1, 1, 0] and world.blocked[1, 1, 1]
    name, rows = read_3dscen(fixtures / "tiny.3dscen", world)
    assert name == "tiny.3dmap" and rows[0].goal == (2, 2, 1)


@pytest.mark.parametrize(
    ("text", "line", "words"),
    [
        ("", None, "empty"),
        ("voxels 3 3 3\n", 1, "voxel X Y Z"),
        ("voxel 3 3\n", 1, "voxel X Y Z"),
        ("voxel 3 3 3\n1 1\n", 2, "got 2 values"),
        ("voxel 3 3 3\n1 1 3\n", 2, "outside"),
        ("voxel 3 3 3\n1 b 1\n", 2, "integer"),
    ],
)
def test_malformed_3dmap(tmp_path, text, line, words):
    assert_format_error(read_3dmap, write(tmp_path, "bad.3dmap", text), line, words)


def test_malformed_3dscen(tmp_path, fixtures):
    world = read_3dmap(fixtures / "tiny.3dmap")
    with pytest.raises(FormatError, match="8 values"):
        read_3dscen(write(tmp_path, "a.3dscen", "version 1\ntiny.3dmap\n0 0 0 1 1\n"), world)
    with pytest.raises(FormatError, match="outside"):
        read_3dscen(write(tmp_path, "b.3dscen", "version 1\ntiny.3dmap\n0 0 0 5 1 1 1 1\n"), world)
    with pytest.raises(FormatError, match="file name"):
        read_3dscen(write(tmp_path, "c.3dscen", "version 1\n"), world)


def test_voxel_3dmap():
    world = read_3dmap(data_file("movingai", "3d", "Simple.3dmap"))
    assert world.dims == (105, 132, 105)
    _, rows = read_3dscen(data_file("movingai", "3d", "Simple.3dmap.3dscen"), world)
    assert len(rows) > 1000


def test_unreadable_file_is_a_format_error(tmp_path):
    with pytest.raises(FormatError, match="cannot read"):
        load_map(tmp_path / "missing.map")
    (tmp_path / "bin.map").write_bytes(b"\xff\xfe\x00")
    with pytest.raises(FormatError, match="UTF-8"):
        read_thesis_map(tmp_path / "bin.map")
