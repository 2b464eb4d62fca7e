"""The assays' shared plumbing, and the paper's numbers they quote."""

import pandas as pd
import pytest

from activetissue import _checks, paper
from activetissue.assays import common, compression, fusion
from activetissue.errors import UserError
from activetissue.model.state import Tissue


def test_parse_formats_reads_text_and_lists():
    assert common.parse_formats("PNG, .svg,") == ("png", "svg")
    assert common.parse_formats([".pdf"]) == ("pdf",)
    with pytest.raises(UserError, match="formats: 'gif' is not one of png, svg, pdf"):
        common.parse_formats("png,gif")


def test_write_csv_atomic_leaves_only_the_table(tmp_path):
    path = tmp_path / "t.csv"
    common.write_csv_atomic(path, pd.DataFrame({"a": [1.0 / 3.0], "b": [2]}))
    assert path.read_text() == "a,b\n0.333333333333,2\n"
    assert [p.name for p in tmp_path.iterdir()] == ["t.csv"]


def test_load_droplet_copies_a_tissue_and_refuses_other_things():
    tissue = Tissue([[0.0, 0.0, 0.0], [2.0, 0.0, 0.0]], [1.0, 1.0])
    copy, source = common.load_droplet(tissue)
    assert source == "tissue" and copy is not tissue
    with pytest.raises(UserError, match="droplet: expected a GSD file or a Tissue, got int"):
        common.load_droplet(3)


def test_old_names_still_import():
    with pytest.warns(DeprecationWarning, match="activetissue._checks.positive"):
        assert compression.positive_number is _checks.positive
    with pytest.warns(DeprecationWarning, match="activetissue.assays.common.load_droplet"):
        assert compression.load_droplet is common.load_droplet
    with pytest.warns(DeprecationWarning):
        assert compression.write_csv_atomic is common.write_csv_atomic
    with pytest.warns(DeprecationWarning):
        assert compression.Progress is fusion.Progress


def test_paper_constants_come_from_the_values_file():
    assert compression.PAPER_COMPRESSION == paper.compression_values()
    assert fusion.PAPER_FUSION == paper.fusion_values()
    c = paper.paper_values()["simulation"]["compression"]
    assert compression.PAPER_COMPRESSION["relaxation_time_tau"] == [
        c["relaxation_time"]["value"],
        c["relaxation_time"]["error"],
    ]
    assert isinstance(fusion.PAPER_FUSION["cells_per_droplet"], int)
