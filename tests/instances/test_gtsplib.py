import re

import numpy as np
import pytest

from gtspbench.errors import FormatError
from gtspbench.instances.distances import cost_matrix
from gtspbench.instances.gtsplib import format_gtsplib, parse_gtsplib, read_gtsplib
from gtspbench.paths import gtsplib_dir

FILES = sorted(gtsplib_dir().glob("*.gtsp"))


def test_all_103_shared_files_are_present(shared_gtsplib):
    assert len(list(shared_gtsplib.glob("*.gtsp"))) == 103


def test_the_test_copies_are_the_shared_files(gtsplib_path, shared_gtsplib):
    copies = sorted(gtsplib_path.glob("*.gtsp"))
    assert copies
    for copy in copies:
        assert copy.read_bytes() == (shared_gtsplib / copy.name).read_bytes(), copy.name


@pytest.mark.parametrize("path", FILES, ids=[p.stem for p in FILES])
def test_every_shared_file_parses_and_round_trips(path):
    inst = read_gtsplib(path)
    m_expected = int(re.match(r"\d+", path.stem).group())
    assert inst.m == m_expected, "the name's prefix is the number of clusters"
    assert inst.n == int(re.search(r"DIMENSION\s*:?\s*(\d+)", path.read_text()).group(1))
    again = parse_gtsplib(format_gtsplib(inst), "roundtrip")
    assert inst.name == path.stem and again.name == inst.name
    assert np.array_equal(again.cluster_of, inst.cluster_of)
    assert np.array_equal(again.costs, inst.costs)
    assert again.is_symmetric == inst.is_symmetric
    assert (again.coords is None) == (inst.coords is None)


def test_asymmetric_files_are_asymmetric(gtsplib_path):
    assert not read_gtsplib(gtsplib_path / "10ftv47.gtsp").is_symmetric
    assert read_gtsplib(gtsplib_path / "11berlin52.gtsp").is_symmetric


def test_geo_distances_match_tsplib_burma14(gtsplib_path):
    # the first row of burma14's distance matrix as TSPLIB publishes it
    inst = read_gtsplib(gtsplib_path / "3burma14.gtsp")
    assert list(inst.costs[0].astype(int)) == [0, 153, 510, 706, 966, 581, 455, 70, 160, 372, 157, 567, 342, 398]


def test_rounding_rules():
    pts = np.array([[0.0, 0.0], [3.0, 4.4], [10.0, 0.0]])
    assert cost_matrix(pts, "EUC_2D")[0, 1] == 5  # nint(5.38)
    assert cost_matrix(pts, "CEIL_2D")[0, 1] == 6
    assert cost_matrix(pts, "EXACT_2D")[0, 1] == pytest.approx(np.hypot(3.0, 4.4))
    # ATT: sqrt(100 / 10) = 3.1623 -> rounded up to 4
    assert cost_matrix(pts, "ATT")[0, 2] == 4


TINY = """NAME : tiny
TYPE{sep}GTSP
DIMENSION : 4
GTSP_SETS : 2
EDGE_WEIGHT_TYPE : EXPLICIT
EDGE_WEIGHT_FORMAT : {fmt}
EDGE_WEIGHT_SECTION
{weights}
GTSP_SET_SECTION
1 1 2 -1
2 3 4 -1
EOF
"""
FULL = np.array([[0, 1, 2, 3], [1, 0, 4, 5], [2, 4, 0, 6], [3, 5, 6, 0]], dtype=float)


@pytest.mark.parametrize(
    "fmt, weights",
    [
        ("FULL_MATRIX", "0 1 2 3\n1 0 4 5\n2 4 0 6\n3 5 6 0"),
        ("UPPER_ROW", "1 2 3\n4 5\n6"),
        ("LOWER_ROW", "1\n2 4\n3 5 6"),
        ("UPPER_DIAG_ROW", "0 1 2 3 0 4 5 0 6 0"),
        ("LOWER_DIAG_ROW", "0 1 0 2 4 0 3 5 6 0"),
        ("UPPER_COL", "1 2 4 3 5 6"),
        ("LOWER_DIAG_COL", "0 1 2 3 0 4 5 0 6 0"),
    ],
)
@pytest.mark.parametrize("sep", [" : ", ": ", "  ", ":  "])
def test_edge_weight_formats_and_header_spacing(fmt, weights, sep):
    inst = parse_gtsplib(TINY.format(fmt=fmt, weights=weights, sep=sep))
    assert np.array_equal(inst.costs, FULL)


def test_errors_name_file_line_and_problem():
    text = TINY.format(fmt="FULL_MATRIX", weights="0 1 2 3\n1 0 x 5\n2 4 0 6\n3 5 6 0", sep=" : ")
    with pytest.raises(FormatError, match=r"^t.gtsp:9: edge weight: word 3 of the line is not a number \("):
        parse_gtsplib(text, "t.gtsp")


def test_truncated_file_is_reported():
    text = TINY.format(fmt="FULL_MATRIX", weights="0 1 2 3\n1 0 4 5", sep=" : ")
    with pytest.raises(FormatError, match="expected 16 values, found 8"):
        parse_gtsplib(text.split("GTSP_SET_SECTION")[0], "t.gtsp")


def test_vertex_in_two_sets_is_reported():
    text = TINY.format(fmt="UPPER_ROW", weights="1 2 3\n4 5\n6", sep=" : ").replace("2 3 4 -1", "2 2 3 4 -1")
    with pytest.raises(FormatError, match=r"t.gtsp:13: vertex 2 is in set 1 and set 2"):
        parse_gtsplib(text, "t.gtsp")


def _full_matrix_text(costs: np.ndarray, rows: bool) -> str:
    n = len(costs)
    lines = [" ".join(str(int(v)) for v in row) for row in costs]
    weights = "\n".join(lines) if rows else " ".join(lines)
    return (
        f"NAME : big\nTYPE : AGTSP\nDIMENSION : {n}\nGTSP_SETS : 2\nEDGE_WEIGHT_TYPE : EXPLICIT\n"
        f"EDGE_WEIGHT_FORMAT : FULL_MATRIX\nEDGE_WEIGHT_SECTION\n{weights}\nGTSP_SET_SECTION\n"
        f"1 1 -1\n2 {' '.join(str(v) for v in range(2, n + 1))} -1\nEOF\n"
    )


def test_a_matrix_on_one_long_line_reads_as_the_same_matrix_in_rows():
    """A line over 1 MiB is converted in chunks (never split whole): same values."""
    rng = np.random.default_rng(0)
    costs = rng.integers(100000, 999999, size=(420, 420)).astype(float)
    np.fill_diagonal(costs, 0)
    one_line = _full_matrix_text(costs, rows=False)
    assert len(one_line) > (1 << 20)
    assert np.array_equal(parse_gtsplib(one_line).costs, parse_gtsplib(_full_matrix_text(costs, True)).costs)
    bad = one_line.replace(" 0 ", " 0x0 ", 1)
    with pytest.raises(FormatError, match=r"^t.gtsp:8: edge weight: word \d+ of the line is not a number"):
        parse_gtsplib(bad, "t.gtsp")


def test_tabs_separate_words_and_blank_lines_are_skipped():
    text = TINY.format(fmt="UPPER_ROW", weights="1\t2 3\n\n4\t\t5\n6", sep=" :\t")
    assert np.array_equal(parse_gtsplib(text).costs, FULL)


def test_a_dataset_file_has_a_family_only_when_loaded_as_a_verified_dataset():
    from gtspbench.instances import datasets

    inst = datasets.load("n20-m4", 0)
    assert (inst.family, inst.source["index"]) == ("n20-m4", 0)
    assert "family" not in read_gtsplib(datasets.instance_path("n20-m4", 0)).source
