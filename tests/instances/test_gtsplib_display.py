"""DISPLAY_DATA_SECTION: explicit-cost instances keep their coordinates through write and read."""

import numpy as np
import pytest

from gtspbench.errors import FormatError
from gtspbench.instance import Instance
from gtspbench.instances.families import ROBOTICS, generate
from gtspbench.instances.gtsplib import format_gtsplib, parse_gtsplib

EXPLICIT_WITH_DISPLAY = """NAME : d
TYPE : AGTSP
DIMENSION : 3
GTSP_SETS : 2
EDGE_WEIGHT_TYPE : EXPLICIT
EDGE_WEIGHT_FORMAT : FULL_MATRIX
DISPLAY_DATA_TYPE : TWOD_DISPLAY
EDGE_WEIGHT_SECTION
0 5 7
4 0 2
9 3 0
DISPLAY_DATA_SECTION
{display}
GTSP_SET_SECTION
1 1 -1
2 2 3 -1
EOF
"""


def test_display_coordinates_are_read_in_vertex_order():
    inst = parse_gtsplib(EXPLICIT_WITH_DISPLAY.format(display="3 30 300\n1 10 100\n2 20 200"))
    assert inst.edge_weight_type == "EXPLICIT"
    assert inst.coords.tolist() == [[10, 100], [20, 200], [30, 300]]
    assert inst.costs[0, 1] == 5 and inst.costs[1, 0] == 4


def test_bad_display_ids_are_reported_with_their_line():
    text = EXPLICIT_WITH_DISPLAY.format(display="1 10 100\n1 20 200\n3 30 300")
    with pytest.raises(FormatError, match=r"^d.gtsp:13: DISPLAY_DATA_SECTION: node ids must be 1..3"):
        parse_gtsplib(text, "d.gtsp")


def test_explicit_instance_without_coordinates_writes_no_display_section():
    inst = Instance("x", np.array([0, 1, 1]), np.array([[0, 5, 7], [4, 0, 2], [9, 3, 0.0]]))
    text = format_gtsplib(inst)
    assert "DISPLAY_DATA" not in text and parse_gtsplib(text).coords is None


@pytest.mark.parametrize("family", ROBOTICS)
def test_robot_instances_round_trip_with_their_coordinates(family):
    inst = generate(family, 0)
    text = format_gtsplib(inst)
    assert "EDGE_WEIGHT_TYPE : EXPLICIT" in text and "DISPLAY_DATA_SECTION" in text
    back = parse_gtsplib(text)
    assert np.array_equal(back.costs, inst.costs) and np.array_equal(back.coords, inst.coords)
    assert np.array_equal(back.cluster_of, inst.cluster_of) and back.depot == 0
    assert format_gtsplib(back) == text


@pytest.mark.parametrize("family", ["n20-m4", "warehouse"])
def test_the_set_section_is_last_as_glns_jl_reads_it(family):
    """GLNS.jl takes every line with a digit between GTSP_SET_SECTION and EOF as set data, so
    a depot section there would be read as one more set: what follows GTSP_SET_SECTION must be
    exactly one line per cluster."""
    inst = generate(family, 0)
    lines = format_gtsplib(inst).splitlines()
    sets = lines[lines.index("GTSP_SET_SECTION") + 1 : lines.index("EOF")]
    assert len(sets) == inst.m and all(line.endswith(" -1") for line in sets)
    assert lines.index("DEPOT_SECTION") < lines.index("GTSP_SET_SECTION")
    assert parse_gtsplib("\n".join(lines)).depot == inst.depot
