"""The bench runs and prints the tables it documents (tiny sizes: a smoke test of the code, not
of the speed; the speed figures are in docs/python.md)."""

import re

from coach_kitchen import bench


def test_partner_table_prints_medians_and_the_ratio_range(capsys):
    assert bench.main(["--table", "partner", "--sizes", "4", "--threads", "1,2", "--seconds", "0.01",
                       "--repeat", "3", "--no-reference"]) == 0
    out = capsys.readouterr().out
    rows = [line for line in out.splitlines() if re.match(r"\| 4 \| [12] \|", line)]
    assert len(rows) == 2, out
    for row in rows:
        cells = [c.strip() for c in row.strip("|").split("|")]
        # Ratios: the median, then the range over the three rounds, low to high.
        for ratio in (cells[4], cells[7]):
            m = re.fullmatch(r"([\d.]+)x \(([\d.]+)-([\d.]+)\)", ratio)
            assert m, ratio
            med, lo, hi = map(float, m.groups())
            assert 0 < lo <= med <= hi


def test_ratio_cell_is_the_median_with_its_range():
    assert bench.ratio_cell([3.0]) == "3.0x"
    assert bench.ratio_cell([4.0, 1.0, 2.5]) == "2.5x (1.0-4.0)"
