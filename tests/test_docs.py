"""The pages generated from the code stay what the code says."""

from __future__ import annotations

from fishway._scene_doc import scene_keys_markdown, undocumented_keys

from .conftest import ROOT


def test_every_scene_key_has_a_docstring():
    assert undocumented_keys() == []


def test_the_scene_keys_page_is_the_schemas():
    """docs/scenes.md is ``python -m fishway scene-keys``'s output: regenerate it after a schema change."""
    assert (ROOT / "docs" / "scenes.md").read_text() == scene_keys_markdown()


def test_the_series_page_is_the_gauge_schemas():
    """docs/series.md is ``python -m fishway series-columns``'s output (fishway.SERIES_COLUMNS)."""
    from fishway import series_columns_markdown

    assert (ROOT / "docs" / "series.md").read_text() == series_columns_markdown()


def test_readme_is_short_and_its_status_is_generated():
    """README.md: at most 300 lines, its "Where it stands" table the one ``python -m compare.status
    readme`` writes from the committed JSON (never typed by hand)."""
    from compare.status import BEGIN, END, current_table

    text = (ROOT / "README.md").read_text()
    assert len(text.splitlines()) <= 300
    assert BEGIN + text.split(BEGIN, 1)[1].split(END, 1)[0] + END == current_table()


def test_the_speed_page_table_is_the_recorded_bench():
    """docs/speed.md's bench table is the one ``python -m bench.bench_dam_break --table`` writes from
    bench/results.json (never typed by hand)."""
    import json

    from bench.bench_dam_break import TABLE_BEGIN, TABLE_END, markdown_table

    text = (ROOT / "docs" / "speed.md").read_text()
    table = TABLE_BEGIN + text.split(TABLE_BEGIN, 1)[1].split(TABLE_END, 1)[0] + TABLE_END
    assert table == markdown_table(json.loads((ROOT / "bench" / "results.json").read_text()))


def test_every_documentation_link_points_at_a_file():
    import re

    for page in [ROOT / "README.md", *(ROOT / "docs").glob("*.md")]:
        for target in re.findall(r"\]\(([^)#]+)\)", page.read_text()):
            if "://" not in target:
                assert (page.parent / target).exists(), (page.name, target)
