"""evaluate._report: the marked sections of docs/results.md that the benchmarks' ``--results`` rewrite."""

import sys
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # the repo root, for `evaluate`

from evaluate._report import (  # noqa: E402
    RESULTS_MD,
    command_line,
    markdown_table,
    replace_section,
    write_results_section,
)
from evlc_sim.errors import EvlcError  # noqa: E402

DOC = """# Results

Hand-written text before.

<!-- BEGIN alpha -->
old alpha table
<!-- END alpha -->

Between the sections.

<!-- BEGIN beta -->
old beta table
<!-- END beta -->

After.
"""


def test_replace_section_changes_only_its_own_section():
    new = replace_section(DOC, "alpha", "| a |\n|---|\n| 1 |\n")
    assert "old alpha table" not in new
    assert "<!-- BEGIN alpha -->\n| a |\n|---|\n| 1 |\n<!-- END alpha -->" in new
    # everything outside the alpha markers is byte for byte the same
    i, j = DOC.index("<!-- BEGIN alpha -->"), DOC.index("<!-- END alpha -->")
    k, m = new.index("<!-- BEGIN alpha -->"), new.index("<!-- END alpha -->")
    assert new[:k] == DOC[:i] and new[m:] == DOC[j:]
    assert "old beta table" in new


def test_replace_section_appends_a_missing_section_and_is_idempotent():
    new = replace_section(DOC, "gamma", "g")
    assert new.startswith(DOC) and new.endswith("<!-- BEGIN gamma -->\ng\n<!-- END gamma -->\n")
    assert replace_section(new, "gamma", "g") == new
    assert replace_section("", "gamma", "g") == "<!-- BEGIN gamma -->\ng\n<!-- END gamma -->\n"


@pytest.mark.parametrize("bad", [
    DOC.replace("<!-- END alpha -->", ""),                               # no end
    DOC + "<!-- BEGIN alpha -->\n",                                      # two begins
    "<!-- END alpha -->\nx\n<!-- BEGIN alpha -->\n",                      # wrong order
])
def test_replace_section_refuses_broken_markers(bad):
    with pytest.raises(EvlcError, match="alpha"):
        replace_section(bad, "alpha", "x")


def test_section_names_are_checked():
    with pytest.raises(EvlcError, match="section name"):
        replace_section(DOC, "Alpha -->", "x")


_TEXT = st.text(st.characters(blacklist_categories=("Cs",)), max_size=60).filter(lambda s: "<!--" not in s)


@given(before=_TEXT, after=_TEXT, b1=_TEXT, b2=_TEXT)
def test_replace_twice_is_replace_once_and_keeps_the_outside(before, after, b1, b2):
    doc = replace_section(before, "s", "first")
    doc = doc + after
    once = replace_section(doc, "s", b2)
    twice = replace_section(replace_section(doc, "s", b1), "s", b2)
    assert once == twice
    assert once.startswith(before) and once.endswith("<!-- END s -->\n" + after)
    assert once.count("<!-- BEGIN s -->") == 1


def test_markdown_table_escapes_pipes_and_checks_row_length():
    t = markdown_table(["a", "b"], [(1, "x|y")])
    assert t == "| a | b |\n|---|---|\n| 1 | x\\|y |\n"
    with pytest.raises(ValueError, match="cells"):
        markdown_table(["a", "b"], [(1,)])


def test_write_results_section_stamps_command_and_date(tmp_path):
    path = tmp_path / "docs" / "results.md"
    table = markdown_table(["figure", "value"], [("decoder", "175 M events/s")])
    cmd = command_line("python -m evaluate.bench", ["--quick", "--out", "a dir"])
    assert cmd == "python -m evaluate.bench --quick --out 'a dir'"
    write_results_section("bench", table, cmd, path=path, date="2026-12-16", announce=False)
    text = path.read_text()
    assert "Measured 2026-12-16" in text and f"```\n{cmd}\n```" in text and table in text
    path.write_text("# Results\n\nkept by hand\n\n" + text)
    write_results_section("bench", "| new |\n|---|\n", cmd, note="noisy", path=path, date="2026-12-17",
                          announce=False)
    text = path.read_text()
    assert text.startswith("# Results\n\nkept by hand\n\n")
    assert "2026-12-16" not in text and "175 M" not in text
    assert "Measured 2026-12-17" in text and "| new |" in text and "noisy" in text
    assert text.count("<!-- BEGIN bench -->") == 1


def test_a_benchmark_refreshes_its_own_section(tmp_path):
    """``python -m evaluate.bench_trajectory --results`` (tiny sizes) writes its section, not the repo's file."""
    from evaluate import bench_trajectory

    path = tmp_path / "results.md"
    path.write_text(DOC)
    argv = ["--n", "200", "--repeat", "1", "--out", str(tmp_path), "--results", "--results-file", str(path)]
    assert bench_trajectory.main(argv) == 0
    text = path.read_text()
    assert text.startswith(DOC)  # a new section is appended, the others are untouched
    section = text[text.index("<!-- BEGIN bench-trajectory -->"):text.index("<!-- END bench-trajectory -->")]
    assert "python -m evaluate.bench_trajectory --n 200 --repeat 1" in section
    for kind in ("translation-z", "translation-xyz", "rotation", "dynamic"):
        assert f"| {kind} |" in section
    assert bench_trajectory.main(argv) == 0
    assert path.read_text().count("<!-- BEGIN bench-trajectory -->") == 1


def test_the_repository_results_file_has_well_formed_sections():
    """Every section of docs/results.md has one BEGIN and one END, in that order, and a measuring command."""
    import re

    text = RESULTS_MD.read_text()
    names = re.findall(r"<!-- BEGIN ([a-z0-9.-]+) -->", text)
    assert names and len(names) == len(set(names))
    for name in names:
        body = replace_section(text, name, "x")  # raises on broken markers
        assert body.count(f"<!-- END {name} -->") == 1
        part = text[text.index(f"<!-- BEGIN {name} -->"):text.index(f"<!-- END {name} -->")]
        assert "Measured " in part and "python -m evaluate." in part, name
