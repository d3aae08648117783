"""`make report`: a quick build in a temporary folder, its contents, and failed builds."""

from __future__ import annotations

import re
import subprocess
import sys
import unicodedata
from pathlib import Path

import pytest

from reports import build as rb
from reports import markup
from reports.build import SECTION_TITLES, Options, build
from reports.context import Context, file_sha256
from reports.markup import ReportError, Section
from toolkit.core.units import DEG

#: one pytest-xdist worker runs this module (tests/conftest.py): the quick build its tests
#  read is a module fixture
ONE_WORKER = True

ROOT = Path(__file__).resolve().parents[2]

#: Every piece of the toolkit exists, so the default (strict) build is what is tested.
ALLOW_MISSING = False

#: The figures of the document: the paper's Figs. 2 and 4-10 and the document's own.
PAPER_FIGURES = (2, 4, 5, 6, 7, 8, 9, 10)
#: + the limit cycle, the design chart, the parity plot, the robustness study and the
#: error budget's parts against the dither amplitude (the quick build's axis is dithered)
N_FIGURES = len(PAPER_FIGURES) + 5


def _text(pdf: Path) -> str:
    import pypdf

    reader = pypdf.PdfReader(pdf)
    text = "\n".join(p.extract_text() for p in reader.pages)
    return unicodedata.normalize("NFKC", text)


def _user_model(folder: Path) -> Path:
    """A user's model file: the built-in one observing at 30 deg elevation."""
    text = (ROOT / "toolkit" / "models" / "data" / "gbt.toml").read_text()
    head, tail = text.split("[elevation]\nvalue = 45.0", 1)
    path = folder / "my-telescope.toml"
    path.write_text(head + "[elevation]\nvalue = 30.0" + tail)
    return path


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    """A quick build (shortened runs) for a user's model file, as ``make report CONFIG=``
    (10 s: the tests that read it are marked slow)."""
    folder = tmp_path_factory.mktemp("report")
    config = _user_model(folder)
    result = build(Options(config=config, out=folder / "out", quick=True,
                           allow_missing=ALLOW_MISSING), progress=lambda s: None)
    return result, _text(result.path), config


@pytest.mark.slow
def test_quick_build_writes_a_pdf_with_every_section(quick):
    result, text, config = quick
    # a model of the user's is named after the axis (its name: the file's stem here),
    # and a quick build says so
    assert result.path.name == "my-telescope_quick.pdf" and result.path.stat().st_size > 10_000
    for i, title in enumerate(SECTION_TITLES, start=1):
        assert f"{i} {title}" in text, title
    if not ALLOW_MISSING:
        assert not result.missing
        assert "Not yet available" not in text and "INCOMPLETE" not in text
    else:  # a partial document says so on its first page
        assert not result.missing or "Incomplete document" in text


@pytest.mark.slow
def test_printed_amplitude_is_what_select_dither_returns(quick):
    from toolkit.core.units import DEG, MDEG
    from toolkit.design.selection import select_dither
    from toolkit.models.telescope import from_toml

    _, text, config = quick
    m = from_toml(config)
    d = select_dither(m, m.friction, rate=0.3 * MDEG)
    assert d.feasible
    shown = markup.plain(markup.num(d.amplitude, "deg/s", factor=DEG, digits=4))
    assert f"amplitude {shown}" in " ".join(text.split()), shown
    shown = markup.plain(markup.num(d.frequency, "Hz", digits=4))
    assert f"frequency {shown}" in " ".join(text.split())


@pytest.mark.slow
def test_every_figure_is_present(quick):
    result, text, config = quick
    flat = " ".join(text.split())
    for k in range(1, N_FIGURES + 1):
        assert f"Figure {k}:" in flat, k
    assert f"Figure {N_FIGURES + 1}:" not in flat
    for n in PAPER_FIGURES:
        assert f"(Fig. {n} of the paper)" in flat, n
    # each figure was drawn (a non-trivial SVG, kept beside the PDF) and placed in the
    # typeset source, one image per figure
    out = result.path.parent
    svgs = sorted((out / "my-telescope_quick.figures").glob("*.svg"))
    assert len(svgs) == N_FIGURES
    source = (out / "my-telescope_quick.typ").read_text()
    for svg in svgs:
        assert svg.stat().st_size > 5_000 and "<path" in svg.read_text()
        assert source.count(f'image("{svg.name}"') == 1, svg.name


def test_unchanged_rebuild_reads_simulations_from_the_cache(tmp_path):
    opts = Options(out=tmp_path, quick=True)
    first = Context(opts, progress=lambda s: None)
    a = first.run_off
    assert first.cache.misses == 1 and first.cache.hits == 0
    second = Context(opts, progress=lambda s: None)
    b = second.run_off
    assert second.cache.hits == 1 and second.cache.misses == 0
    assert (a.t == b.t).all() and (a["cross_elevation_error"] == b["cross_elevation_error"]).all()


@pytest.mark.slow
def test_equations_are_printed_from_theory(quick):
    _, text, _ = quick
    flat = "".join(text.split())
    for tag in ("(eq.6)", "(eq.7)", "(eq.12)", "(eq.15)"):
        assert tag in flat, tag
    # the sine's smooth image, the Gaussian's, and the elliptic-integral describing function
    assert "arcsin(v/d0)" in flat and "erf(" in flat
    assert "K((A/d0)2)" in flat and "D((A/d0)2)" in flat


def test_allow_missing_marks_the_document_incomplete(tmp_path, monkeypatch):
    def missing(ctx):
        raise ReportError("needs toolkit.nothing, which is not available")

    monkeypatch.setattr(rb, "_sections", _only(missing))
    result = build(Options(out=tmp_path, quick=True, allow_missing=True),
                   progress=lambda s: None)
    text = _text(result.path)
    assert result.missing == ["section 1 (Summary): needs toolkit.nothing, which is not "
                              "available"]
    assert "INCOMPLETE" in text and "Not yet available" in text and "toolkit.nothing" in text


@pytest.mark.slow
def test_no_temporary_files_are_left(quick):
    result, _, _ = quick
    leftovers = [p.name for p in result.path.parent.iterdir()
                 if p.name.startswith(".build-") or p.suffix == ".tmp"]
    assert leftovers == []


@pytest.mark.slow
def test_reproducibility_facts_are_printed(quick):
    _, text, config = quick
    assert "toolkit version" in text and "parameter file SHA-256" in text
    assert "rebuild with" in text and "python -m reports.build --config" in text
    assert config.name in text
    sha = file_sha256(config)
    assert sha != file_sha256(ROOT / "toolkit" / "models" / "data" / "gbt.toml")
    # the hash may be broken across lines by the table cell; compare without whitespace
    assert sha in "".join(text.split())


@pytest.mark.slow
def test_model_section_prints_parameters_with_provenance(quick):
    _, text, _ = quick
    assert "moving mass" in text and "published" in text and "assumed" in text
    assert "Stability margins" in text
    assert "30 deg" in text  # the user's elevation, not the built-in 45 deg
    assert "my-telescope.toml" in text


@pytest.mark.slow
def test_broken_configuration_fails_with_a_clear_message_and_no_pdf(tmp_path):
    good = (ROOT / "toolkit" / "models" / "data" / "gbt.toml").read_text()
    bad = tmp_path / "bad.toml"
    bad.write_text(good.replace("value = 7.7e6", "value = -7.7e6", 1))
    assert bad.read_text() != good
    out = tmp_path / "out"
    out.mkdir()
    stale = out / "bad_quick.pdf"  # this axis's quick document (named after the file's stem)
    stale.write_bytes(b"%PDF-1.7 an older build")
    gbt_doc = out / "dither-design.pdf"  # another axis's: it stays
    gbt_doc.write_bytes(b"%PDF-1.7 the GBT document")
    proc = subprocess.run([sys.executable, "-m", "reports.build", "--config", str(bad),
                           "--out", str(out), "--quick"], cwd=ROOT, capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode == 1
    assert "report build FAILED" in proc.stderr and "moving_mass" in proc.stderr
    assert "Traceback" not in proc.stderr
    assert not stale.exists()  # the older document is gone, not left looking current
    assert [p.name for p in out.glob("*.pdf")] == ["dither-design.pdf"]


@pytest.mark.slow
def test_bad_command_line_is_refused(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "reports.build", "--rate", "0.3 parsec",
                           "--out", str(tmp_path)], cwd=ROOT, capture_output=True, text=True,
                          timeout=60)
    assert proc.returncode == 2 and "--rate" in proc.stderr


def _only(section_fn, title="Summary"):
    return lambda: [("1", title, section_fn)]


def test_failed_typesetting_leaves_no_pdf(tmp_path, monkeypatch):
    monkeypatch.setattr(rb, "_sections", _only(
        lambda ctx: Section("Summary", "#this-function-does-not-exist()")))
    out = tmp_path / "out"
    out.mkdir()
    (out / "dither-design_quick.pdf").write_bytes(b"%PDF-1.7 an older build")
    with pytest.raises(ReportError, match="typesetting failed.*unknown variable"):
        build(Options(out=out, quick=True), progress=lambda s: None)
    assert not (out / "dither-design_quick.pdf").exists()
    assert (out / "dither-design_quick.failed.typ").exists()  # the source, to find the fault


def test_a_failing_section_fails_the_strict_build(tmp_path, monkeypatch):
    def broken(ctx):
        raise ReportError("the number of the day is missing")

    monkeypatch.setattr(rb, "_sections", _only(broken))
    with pytest.raises(ReportError, match=r"section 1 \(Summary\): the number of the day"):
        build(Options(out=tmp_path, quick=True), progress=lambda s: None)
    assert not (tmp_path / "dither-design_quick.pdf").exists()


def test_an_exception_inside_a_section_is_reported_with_its_place(tmp_path, monkeypatch):
    def broken(ctx):
        return {}["no such result"]

    monkeypatch.setattr(rb, "_sections", _only(broken))
    with pytest.raises(ReportError, match=r"section 1 \(Summary\): KeyError.*test_report_build"):
        build(Options(out=tmp_path, quick=True), progress=lambda s: None)
    assert not (tmp_path / "dither-design_quick.pdf").exists()


def test_numbers_never_print_nan():
    with pytest.raises(ReportError, match="not finite"):
        markup.num(float("nan"), "mdeg", what="the error")
    with pytest.raises(ReportError, match="missing"):
        markup.num(None, "mdeg", what="the error")
    # number and unit in one box: a line never breaks between them, nor after "deg/"
    assert markup.num(0.18 * DEG, "deg/s", factor=DEG) == "#box[0.18 deg/s]"
    assert markup.plain(markup.num(0.18 * DEG, "deg/s", factor=DEG)) == "0.18 deg/s"
    assert markup.fmt(9.9996e8, 3) == "1 × 10#super[9]"  # never "10 × 10^8"
    assert markup.fmt(999.96, 3) == "1000"
    assert markup.fmt(51785.58, 4) == "51786"
    assert markup.fmt(-0.0123, 3) == "−0.0123"
    assert markup.fmt(4.0e7, 3) == "4 × 10#super[7]"


def _flat(text: str) -> str:
    return " ".join(text.split()).replace("−", "-")


@pytest.mark.slow
def test_limit_cycle_is_compared_over_one_settled_orbit(quick):
    """The printed exact-vs-simulated period error is that of one whole settled orbit.

    Measured over the last events_per_period stick onsets of a run of several orbits the
    two agree to the simulator's step error (~1e-4, README.md, limit-cycle section); the
    design requirement is 2 %. The interval between consecutive stick onsets (about a
    sixth of the period on this model) must not be taken for the period."""
    _, text, _ = quick
    flat = _flat(text)
    # (without its first word: a figure placed at the page's end may split the sentence
    # in the extracted text)
    m = re.search(r"exact period differs from the settled simulation.s by "
                  r"([-+]?[\d.]+) %", flat)
    assert m, "the exact-vs-simulated period error is not printed"
    assert abs(float(m.group(1))) < 2.0
    # the DF error is stated against the same orbit, and the window statistic is labelled
    # as a different one
    # (a line may break in "cross-elevation" after its hyphen)
    assert re.search(r"is off by [-+]?[\d.]+ % in period and [-+]?[\d.]+ % in peak-to-peak "
                     r"cross- ?elevation error against the same orbit", flat)
    assert "a different statistic" in flat
    assert re.search(r"measured over its last \d+ stick onsets", flat)


@pytest.mark.slow
def test_dithered_runs_use_the_validation_step(quick):
    """Figs. 6, 8, 9 and 10 state the step toolkit.design.validation uses by default
    (STEPS_PER_PERIOD steps per dither period), not the 1 ms of the undithered runs."""
    from toolkit.core.units import MDEG
    from toolkit.design.selection import select_dither
    from toolkit.design.validation import STEPS_PER_PERIOD
    from toolkit.models.telescope import from_toml

    _, text, config = quick
    m = from_toml(config)
    d = select_dither(m, m.friction, rate=0.3 * MDEG)
    dt = min(1e-3, 1.0 / (STEPS_PER_PERIOD * d.frequency))
    shown = markup.plain(markup.num(dt * 1e3, "ms", digits=3))
    flat = _flat(text)
    assert f"simulated sweep (step {shown})" in flat  # Fig. 8
    assert flat.count(f"Step {shown}.") >= 2  # Figs. 6 and 9
    assert f"steps 1 ms and {shown}" in flat  # Fig. 10: without and with dither


def test_document_names_follow_the_axis(tmp_path):
    assert rb.slug("70-m Azimuth (site B)") == "70-m-azimuth-site-b"
    assert rb.document_stem(None) == "dither-design"  # the built-in model's stable name
    cfg = tmp_path / "file-stem.toml"
    cfg.write_text('name = "70m-azimuth"\nbase = "gbt"\n')
    assert rb.document_stem(cfg) == "70m-azimuth"  # read without building the model
    cfg.write_text('name = "70-m azimuth"\nbase = "gbt"\n')  # the slug loses the space
    assert rb.document_stem(cfg) == "70-m-azimuth-a78e0e7a"
    assert rb.document_stem(tmp_path / "nosuch.toml") == "nosuch"
    for name in ("dither design", "dither-design"):  # never the GBT's
        (tmp_path / "x.toml").write_text(f'name = "{name}"\n')
        assert rb.document_stem(tmp_path / "x.toml").startswith("dither-design-")


@pytest.mark.slow
def test_missing_config_removes_only_its_own_stale_outputs(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    mine = [out / "nosuch_quick.pdf", out / "nosuch_quick.typ"]
    other = [out / "dither-design.pdf", out / "dither-design.typ", out / "other-axis.pdf"]
    for p in mine + other:
        p.write_text("an older build")
    proc = subprocess.run([sys.executable, "-m", "reports.build", "--config",
                           str(tmp_path / "nosuch.toml"), "--out", str(out), "--quick"],
                          cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    assert len(proc.stderr.strip().splitlines()) == 1 and "nosuch.toml" in proc.stderr
    assert not any(p.exists() for p in mine)
    assert all(p.exists() for p in other)  # a build never removes another axis's document


def test_failed_model_removes_the_stale_source_too(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "Bad axis"\nbase = "gbt"\n[parameters]\nmoving_mass = "-1 kg"\n')
    out = tmp_path / "out"
    out.mkdir()
    stem = rb.document_name(bad, quick=True)  # "bad-axis-", the name's hash, "_quick"
    for name in (f"{stem}.pdf", f"{stem}.typ", "bad-axis.pdf", "dither-design.pdf"):
        (out / name).write_text("an older build")
    with pytest.raises(ReportError, match="moving_mass"):
        build(Options(config=bad, out=out, quick=True), progress=lambda s: None)
    assert not (out / f"{stem}.pdf").exists() and not (out / f"{stem}.typ").exists()
    assert (out / "bad-axis.pdf").exists()  # the document of the axis named "bad-axis"
    assert (out / "dither-design.pdf").exists()


@pytest.mark.slow
@pytest.mark.parametrize("where", ["file", "unwritable"])
def test_unwritable_output_folder_is_bad_input(tmp_path, where):
    if where == "file":
        target = tmp_path / "a-file"
        target.write_text("not a folder")
    else:
        target = Path("/proc/dither-report")  # no one, not even root, creates files here
    proc = subprocess.run([sys.executable, "-m", "reports.build", "--out", str(target),
                           "--quick"], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and "--out" in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1 and "Traceback" not in proc.stderr


@pytest.mark.slow
def test_layout_no_part_empty_page_and_no_text_on_a_curve(quick):
    # measured, not by rule (tests/report_layout.py): every page but the last filled to
    # MIN_FILL of its body, and no panel label, annotation or legend of a figure over a
    # data line as drawn
    from tests.report_layout import (
        MIN_FILL,
        body_fill,
        document_figures,
        render_pages,
        text_line_overlaps,
    )

    result, _, config = quick
    fills = [body_fill(page) for page in render_pages(result.path)]
    assert all(f >= MIN_FILL for f in fills[:-1]), fills
    figures = document_figures(Options(config=config, out=result.path.parent, quick=True))
    assert len(figures) == N_FIGURES
    found = {name: text_line_overlaps(fig) for name, fig in figures.items()}
    assert not any(found.values()), found
